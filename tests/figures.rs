//! Pictures: every figure of every structure renders as a valid PNG and SVG of the expected size; the
//! animation is a well-formed SVG that headless Chromium loads and draws (skipped without Chromium);
//! bad plan directories are clear errors; the CLI's `plot` and `animate` work and fail cleanly.

mod common;

use flathand::figures::{self, Figure, FigureKind, Format, PlanFiles};
use flathand::schema::Schema;
use flathand::structures::sphere_plane::{SpherePlaneColumns, SpherePlanePlanner};
use flathand::structures::sphere_three_planes::ThreePlanesColumns;
use flathand::{output, plan_and_verify, Table};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Plans `hands/planar_disc.toml` through the library and writes it into `dir/planar_disc`.
fn planar_disc_plan(dir: &Path) -> PathBuf {
    let verified = plan_and_verify(&common::hand_file("planar_disc.toml")).unwrap();
    let out = dir.join("planar_disc");
    output::write_plan(&out, &verified).unwrap();
    out
}

/// A synthetic plan directory of `structure` with the contract's `columns`: smooth made-up values,
/// made geometrically coherent where the pictures show geometry (the object moves a few centimetres,
/// contact points lie on the sphere, the planes' positions follow (15)).
fn synthetic_plan(dir: &Path, structure: &str, columns: &[String]) -> PathBuf {
    let mut names = vec!["t".to_string()];
    names.extend(columns.iter().cloned());
    let rows = 201;
    let radius = 0.05;
    let mut table = Table::with_capacity(names.clone(), rows);
    for k in 0..rows {
        let t = k as f64 / (rows - 1) as f64;
        let mut values: std::collections::HashMap<&str, f64> = names
            .iter()
            .enumerate()
            .map(|(j, name)| {
                let j = j as f64;
                let v = if name.starts_with("cos_") {
                    (3.0 * t + j).cos()
                } else {
                    0.3 * (1.0 + j * 0.1) * (2.0 * t + 0.7 * j).sin() + 0.01 * j
                };
                (name.as_str(), v)
            })
            .collect();
        values.insert("t", t);
        let p = [0.03 * t, 0.02 * t * t, 0.1 + 0.02 * t];
        for (axis, v) in ["x_o", "y_o", "z_o"].iter().zip(p) {
            values.insert(axis, v);
        }
        values.insert("x_c", 0.2 * (1.5 * t).sin());
        values.insert("y_c", 0.1 * (1.0 - (2.0 * t).cos()));
        for i in 1..=3 {
            let angle = 2.1 * i as f64 + t;
            let d = [angle.cos() * 0.8, angle.sin() * 0.8, 0.6 - 0.4 * i as f64];
            let norm = dir_norm(&d);
            for (a, axis) in ["x", "y", "z"].iter().enumerate() {
                let name = format!("c{i}_{axis}");
                if let Some(key) = names.iter().find(|n| **n == name) {
                    values.insert(key.as_str(), p[a] + radius * d[a] / norm);
                }
            }
        }
        // sphere_three_planes: in-plane contact coordinates and the planes' positions by (15).
        let (c1, c2, c3) = (
            (0.01 * t, 0.02 * t),
            (0.015 * t, -0.01 * t),
            (-0.01 * t, 0.02 * t),
        );
        values.insert("y_c1", c1.0);
        values.insert("z_c1", c1.1);
        values.insert("x_c2", c2.0);
        values.insert("z_c2", c2.1);
        values.insert("x_c3", c3.0);
        values.insert("y_c3", c3.1);
        let planes = [
            ("x_d1", p[0] - radius),
            ("y_d1", p[1] - c1.0),
            ("z_d1", p[2] - c1.1),
            ("x_d2", p[0] - c2.0),
            ("y_d2", p[1] + radius),
            ("z_d2", p[2] - c2.1),
            ("x_d3", p[0] - c3.0),
            ("y_d3", p[1] - c3.1),
            ("z_d3", p[2] - radius),
        ];
        for (name, v) in planes {
            values.insert(name, v);
        }
        let row: Vec<f64> = names.iter().map(|n| values[n.as_str()]).collect();
        table.push_row(&row);
    }
    let out = dir.join(structure);
    std::fs::create_dir_all(&out).unwrap();
    let mut csv = Vec::new();
    output::write_csv(&table, None, &mut csv).unwrap();
    std::fs::write(out.join("trajectory.csv"), csv).unwrap();
    let json = serde_json::json!({
        "structure": structure,
        "object": {"radius": radius, "mass": 0.2},
        "fingers": [{"tip_radius": 0.01}, {"tip_radius": 0.01}, {"tip_radius": 0.012}],
    });
    std::fs::write(out.join("plan.json"), json.to_string()).unwrap();
    out
}

fn dir_norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `names` with every suffix appended (`x` → `x`, `x_dot`, …).
fn with_suffixes(names: &[&str], suffixes: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for suffix in suffixes {
        out.extend(names.iter().map(|n| format!("{n}{suffix}")));
    }
    out
}

/// The contract's columns (docs/output-contract.md) of the structures not in this branch.
fn contract_columns(structure: &str) -> Vec<String> {
    let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    match structure {
        // the columns of the structures' schemas (every planner of the sphere on a plane writes
        // those of no_pivoting), after `t`
        "sphere_plane" => SpherePlaneColumns::declare(&SpherePlanePlanner::NoPivoting)
            .unwrap()
            .1[1..]
            .to_vec(),
        "sphere_three_planes" => ThreePlanesColumns::declare(&()).unwrap().1[1..].to_vec(),
        "special_hand" => {
            let mut c = with_suffixes(
                &["x_o", "y_o", "z_o", "phi", "theta", "psi"],
                &["", "_dot", "_ddot"],
            );
            let sigmas: Vec<String> = (1..=3)
                .flat_map(|i| (1..=2).map(move |j| format!("sigma{i}_{j}")))
                .collect();
            let sigma_refs: Vec<&str> = sigmas.iter().map(String::as_str).collect();
            c.extend(with_suffixes(&sigma_refs, &["", "_dot", "_ddot"]));
            let joints: Vec<String> = (1..=3)
                .flat_map(|i| (1..=5).map(move |j| format!("q{i}_{j}")))
                .collect();
            let joint_refs: Vec<&str> = joints.iter().map(String::as_str).collect();
            c.extend(with_suffixes(&joint_refs, &["", "_dot", "_ddot"]));
            for prefix in ["c", "f"] {
                for i in 1..=3 {
                    for axis in ["x", "y", "z"] {
                        c.push(format!("{prefix}{i}_{axis}"));
                    }
                }
            }
            c.extend((1..=3).flat_map(|i| (1..=5).map(move |j| format!("tau{i}_{j}"))));
            c.extend(strings(&["cos_1", "cos_2", "cos_3"]));
            c
        }
        other => panic!("no contract for {other}"),
    }
}

/// Asserts a PNG: signature, IHDR first, and the expected width and height.
fn assert_png(bytes: &[u8], width: u32, height: u32, what: &str) {
    assert!(bytes.len() > 1000, "{what}: PNG of {} bytes", bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{what}: not a PNG");
    assert_eq!(
        &bytes[12..16],
        b"IHDR",
        "{what}: IHDR is not the first chunk"
    );
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), (width, height), "{what}: PNG size");
    let colours = distinct_colours(bytes);
    assert!(colours > 16, "{what}: only {colours} colours: blank?");
}

/// Number of distinct RGB colours of a PNG (decoded with the `png` crate).
fn distinct_colours(bytes: &[u8]) -> usize {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("decodes");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let channels = info.color_type.samples();
    let mut seen = std::collections::HashSet::new();
    for pixel in buf[..info.buffer_size()].chunks(channels) {
        seen.insert(pixel[..channels.min(3)].to_vec());
    }
    seen.len()
}

/// Asserts an SVG document: well-formed tags (every element closed, in order), an `<svg` root
/// with the expected width and height.
fn assert_svg(text: &str, width: u32, height: u32, what: &str) {
    let start = text
        .find("<svg")
        .unwrap_or_else(|| panic!("{what}: no <svg"));
    let root_tag = &text[start..start + text[start..].find('>').unwrap()];
    assert!(
        root_tag.contains(&format!("width=\"{width}\"")),
        "{what}: {root_tag}"
    );
    assert!(
        root_tag.contains(&format!("height=\"{height}\"")),
        "{what}: {root_tag}"
    );
    assert!(text.trim_end().ends_with("</svg>"), "{what}: not closed");
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    let mut elements = 0;
    while let Some(open) = rest.find('<') {
        let close = rest[open..]
            .find('>')
            .unwrap_or_else(|| panic!("{what}: `<` unclosed"));
        let tag = &rest[open + 1..open + close];
        rest = &rest[open + close + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack
                .pop()
                .unwrap_or_else(|| panic!("{what}: stray </{name}>"));
            assert_eq!(top, name.trim(), "{what}: </{name}> closes <{top}>");
        } else {
            elements += 1;
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        assert!(!tag.contains('<'), "{what}: `<` inside a tag");
    }
    assert!(stack.is_empty(), "{what}: unclosed {stack:?}");
    assert!(elements > 10, "{what}: only {elements} elements");
}

fn check_every_figure(dir: &Path, expected: &[FigureKind]) -> Vec<Figure> {
    let plan = PlanFiles::read(dir).unwrap();
    let list = figures::figures(&plan).unwrap();
    let kinds: Vec<FigureKind> = list.iter().map(|f| f.kind).collect();
    assert_eq!(kinds, expected, "{}", plan.structure);
    // FLATHAND_KEEP_FIGURES=DIR keeps the pictures (to look at them).
    let keep = std::env::var_os("FLATHAND_KEEP_FIGURES").map(PathBuf::from);
    for figure in &list {
        let what = format!("{} {}", plan.structure, figure.name);
        let png = figures::render(&plan, figure, Format::Png).unwrap();
        if let Some(keep) = &keep {
            std::fs::create_dir_all(keep).unwrap();
            let name = format!("{}_{}.png", plan.structure, figure.name);
            std::fs::write(keep.join(name), &png).unwrap();
        }
        assert_png(&png, figure.width, figure.height, &what);
        let svg = String::from_utf8(figures::render(&plan, figure, Format::Svg).unwrap()).unwrap();
        assert_svg(&svg, figure.width, figure.height, &what);
    }
    let svg = figures::animation_svg(&plan).unwrap();
    if let Some(keep) = &keep {
        std::fs::write(keep.join(format!("{}_animation.svg", plan.structure)), &svg).unwrap();
    }
    assert_svg(
        &svg,
        figures::animate::WIDTH,
        figures::animate::HEIGHT,
        &format!("{} animation", plan.structure),
    );
    assert!(svg.contains("<animate "), "the animation does not move");
    assert!(
        !svg.contains("<script"),
        "the animation must not need a script"
    );
    list
}

/// Every figure of every shipped hand that plans, in every format: a PNG of the figure's size (and
/// of twice it at 192 dpi) that is not blank, an SVG of its size, a PDF with a page of its size in
/// points (0.75 pt a layout pixel).
#[test]
fn every_figure_of_every_shipped_hand_renders_in_every_format() {
    let root = tempfile::tempdir().unwrap();
    let hands = Path::new(env!("CARGO_MANIFEST_DIR")).join("hands");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&hands)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut drawn = 0;
    for file in files {
        let stem = file.file_stem().unwrap().to_string_lossy().to_string();
        let hand = flathand::Hand::from_file(&file).unwrap();
        let Ok(verified) = plan_and_verify(&hand) else {
            assert!(stem.contains("infeasible"), "{stem} does not plan");
            continue;
        };
        let dir = root.path().join(&stem);
        output::write_plan(&dir, &verified).unwrap();
        let plan = PlanFiles::read(&dir).unwrap();
        for figure in figures::figures(&plan).unwrap() {
            let what = format!("{stem} {}", figure.name);
            let png = figures::render(&plan, &figure, Format::Png).unwrap();
            assert_png(&png, figure.width, figure.height, &what);
            let sharp = figures::render_at(&plan, &figure, Format::Png, 192.0).unwrap();
            assert_png(&sharp, 2 * figure.width, 2 * figure.height, &what);
            let svg = figures::render(&plan, &figure, Format::Svg).unwrap();
            assert_svg(
                &String::from_utf8(svg).unwrap(),
                figure.width,
                figure.height,
                &what,
            );
            let pdf = figures::render(&plan, &figure, Format::Pdf).unwrap();
            assert!(pdf.starts_with(b"%PDF-") && pdf.len() > 5000, "{what}: PDF");
            let text = String::from_utf8_lossy(&pdf);
            let page = format!(
                "/MediaBox [0 0 {} {}]",
                0.75 * f64::from(figure.width),
                0.75 * f64::from(figure.height)
            );
            assert!(text.contains(&page), "{what}: no {page}");
            drawn += 1;
        }
    }
    assert!(drawn >= 15, "only {drawn} figures");
}

#[test]
fn planar_disc_figures_render() {
    let root = tempfile::tempdir().unwrap();
    let dir = planar_disc_plan(root.path());
    let list = check_every_figure(
        &dir,
        &[
            FigureKind::PlanarConfigurations,
            FigureKind::ContactForces,
            FigureKind::Torques,
        ],
    );
    let sizes: Vec<(&str, u32, u32)> = list.iter().map(|f| (f.name, f.width, f.height)).collect();
    assert_eq!(
        sizes,
        [
            ("figure8_configurations", 1260, 844),
            ("figure8_forces", 940, 444),
            ("torques", 940, 444),
        ]
    );
}

#[test]
fn sphere_plane_figures_render() {
    let root = tempfile::tempdir().unwrap();
    let dir = synthetic_plan(
        root.path(),
        "sphere_plane",
        &contract_columns("sphere_plane"),
    );
    check_every_figure(&dir, &[FigureKind::SpherePlane]);
}

#[test]
fn sphere_three_planes_figures_render() {
    let root = tempfile::tempdir().unwrap();
    let dir = synthetic_plan(
        root.path(),
        "sphere_three_planes",
        &contract_columns("sphere_three_planes"),
    );
    check_every_figure(&dir, &[FigureKind::Orientation, FigureKind::PlaneContacts]);
}

#[test]
fn special_hand_figures_render() {
    let root = tempfile::tempdir().unwrap();
    let dir = synthetic_plan(
        root.path(),
        "special_hand",
        &contract_columns("special_hand"),
    );
    let list = check_every_figure(
        &dir,
        &[
            FigureKind::ContactForces,
            FigureKind::ForceNormalCosines,
            FigureKind::Torques,
        ],
    );
    // One panel per force component (x, y, z) in a row; torques: one panel per joint, five
    // panels in two rows of three.
    assert_eq!((list[0].width, list[0].height), (1410, 444));
    assert_eq!((list[2].width, list[2].height), (1410, 844));
}

#[test]
fn plot_directory_writes_png_and_svg() {
    let root = tempfile::tempdir().unwrap();
    let dir = planar_disc_plan(root.path());
    let out = root.path().join("figures");
    let written = figures::plot_directory(&dir, &out).unwrap();
    assert_eq!(written.len(), 6);
    for path in written {
        assert!(path.starts_with(&out) && std::fs::metadata(&path).unwrap().len() > 1000);
    }
    let svg = figures::animate_directory(&dir, &root.path().join("a.svg")).unwrap();
    assert!(std::fs::read_to_string(svg).unwrap().contains("<animate "));
}

#[test]
fn bad_plan_directories_are_clear_errors() {
    let root = tempfile::tempdir().unwrap();
    let missing = root.path().join("nothing-here");
    let e = PlanFiles::read(&missing).unwrap_err().to_string();
    assert!(
        e.contains("nothing-here") && e.contains("not a plan directory"),
        "{e}"
    );

    let empty = root.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let e = PlanFiles::read(&empty).unwrap_err().to_string();
    assert!(e.contains("empty") && e.contains("trajectory.csv"), "{e}");

    let dir = planar_disc_plan(root.path());
    std::fs::remove_file(dir.join("plan.json")).unwrap();
    let e = PlanFiles::read(&dir).unwrap_err().to_string();
    assert!(e.contains("plan.json") && e.contains("missing"), "{e}");

    std::fs::write(dir.join("plan.json"), r#"{"structure": "octopus"}"#).unwrap();
    let plan = PlanFiles::read(&dir).unwrap();
    let e = figures::figures(&plan).unwrap_err().to_string();
    assert!(e.contains("octopus") && e.contains("plan.json"), "{e}");
    let e = figures::animation_svg(&plan).unwrap_err().to_string();
    assert!(e.contains("octopus"), "{e}");

    std::fs::write(dir.join("plan.json"), r#"{"object": {}}"#).unwrap();
    let e = PlanFiles::read(&dir).unwrap_err().to_string();
    assert!(e.contains("structure"), "{e}");

    std::fs::write(dir.join("plan.json"), "not json").unwrap();
    let e = PlanFiles::read(&dir).unwrap_err().to_string();
    assert!(e.contains("plan.json") && e.contains("JSON"), "{e}");

    // A planar disc whose table lacks a column its figures need.
    let columns: Vec<String> = ["x_o", "z_o", "phi_o"].map(String::from).to_vec();
    let thin = synthetic_plan(root.path(), "planar_disc", &columns);
    let plan = PlanFiles::read(&thin).unwrap();
    let list = figures::figures(&plan).unwrap();
    let e = figures::render(&plan, &list[0], Format::Png)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("trajectory.csv") && e.contains("`x_o_dot`"),
        "{e}"
    );
    let e = figures::animation_svg(&plan).unwrap_err().to_string();
    assert!(e.contains("`x_o_dot`"), "{e}");

    // A missing geometry parameter names plan.json and the field.
    let dir = planar_disc_plan(&root.path().join("again").tap_create());
    std::fs::write(dir.join("plan.json"), r#"{"structure": "planar_disc"}"#).unwrap();
    let plan = PlanFiles::read(&dir).unwrap();
    let e = figures::animation_svg(&plan).unwrap_err().to_string();
    assert!(
        e.contains("plan.json") && e.contains("object.radius"),
        "{e}"
    );
}

trait TapCreate {
    fn tap_create(self) -> Self;
}

impl TapCreate for PathBuf {
    fn tap_create(self) -> Self {
        std::fs::create_dir_all(&self).unwrap();
        self
    }
}

#[test]
fn cli_plot_and_animate() {
    let root = tempfile::tempdir().unwrap();
    let dir = planar_disc_plan(root.path());
    let bin = env!("CARGO_BIN_EXE_flathand");
    let out = root.path().join("figs");
    let run = Command::new(bin)
        .arg("plot")
        .arg(&dir)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.join("figure8_configurations.png").is_file());
    assert!(out.join("torques.svg").is_file());
    let run = Command::new(bin).arg("animate").arg(&dir).output().unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(dir.join("animation.svg").is_file());

    for command in ["plot", "animate"] {
        let run = Command::new(bin)
            .arg(command)
            .arg(root.path().join("no-such-plan"))
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2), "{command}");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(stderr.lines().count(), 1, "{command}: {stderr}");
        assert!(stderr.contains("no-such-plan"), "{command}: {stderr}");
    }
}

/// Runs `command` with a deadline; kills it (by its own pid) when the deadline passes.
fn run_with_deadline(mut command: Command, deadline: Duration) -> Option<std::process::ExitStatus> {
    let mut child = command
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .ok()?;
    let start = Instant::now();
    loop {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// A headless Chromium screenshot of `file`, at load or after `budget_ms` of virtual time. (A budget
/// of 0 never returns on an indefinitely repeating animation: leave it out instead.)
fn screenshot(chromium: &Path, file: &Path, png: &Path, budget_ms: Option<u32>) -> Vec<u8> {
    let profile = tempfile::tempdir().unwrap();
    let mut command = Command::new(chromium);
    command
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(budget_ms.map(|ms| format!("--virtual-time-budget={ms}")))
        .arg(format!("--screenshot={}", png.display()))
        .arg(format!(
            "--window-size={},{}",
            figures::animate::WIDTH,
            figures::animate::HEIGHT
        ))
        .arg(format!("file://{}", file.display()));
    let status = run_with_deadline(command, Duration::from_secs(90));
    assert!(
        status.is_some_and(|s| s.success()),
        "chromium failed: {status:?}"
    );
    std::fs::read(png).expect("chromium wrote no screenshot")
}

#[test]
fn animation_loads_in_headless_chromium() {
    let chromium = Path::new("/usr/bin/chromium");
    // CI installs Chromium and sets FLATHAND_REQUIRE_CHROMIUM: there a missing browser fails
    assert!(
        chromium.exists() || std::env::var_os("FLATHAND_REQUIRE_CHROMIUM").is_none(),
        "/usr/bin/chromium is absent and FLATHAND_REQUIRE_CHROMIUM is set (apt-get install -y \
         chromium)"
    );
    if !chromium.exists() {
        println!(
            "SKIPPED animation_loads_in_headless_chromium: /usr/bin/chromium is absent \
             (apt-get install -y chromium)"
        );
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let dir = planar_disc_plan(root.path());
    let file = figures::animate_directory(&dir, &root.path().join("animation.svg")).unwrap();
    let start = screenshot(chromium, &file, &root.path().join("start.png"), None);
    assert_png(
        &start,
        figures::animate::WIDTH,
        figures::animate::HEIGHT,
        "screenshot",
    );
    // Two seconds later the disc has moved: the SMIL animation runs.
    let later = screenshot(chromium, &file, &root.path().join("later.png"), Some(2000));
    assert_ne!(
        decoded(&start),
        decoded(&later),
        "the animation did not move in 2 s"
    );
}

fn decoded(bytes: &[u8]) -> Vec<u8> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    buf
}
