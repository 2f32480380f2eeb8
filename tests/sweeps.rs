//! The command line of sweeps and its details: `plan --set`, several hand files with `--out
//! DIR/{name}`, `sweep` and its `sweep.csv`, `analyze --list` and the README's analyze examples, the
//! peak joint torques of `report.json`.

use std::path::Path;
use std::process::{Command, Output};

fn flathand(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flathand"))
        .args(args)
        .output()
        .unwrap()
}

fn hands(name: &str) -> String {
    format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Asserts exit code 2 with one line on stderr containing `needle`.
fn assert_refused(run: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(needle), "{needle}: {stderr}");
}

/// The largest |value| of column `name` of a CSV file, read from the file alone.
fn peak_of_column(csv: &Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(at).unwrap().parse::<f64>().unwrap().abs())
        .fold(0.0, f64::max)
}

#[test]
fn plan_set_changes_the_hand_and_a_bad_key_writes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("runs/long");
    let run = flathand(&[
        "plan",
        &hands("special_hand.toml"),
        "--set",
        "motion.duration=2",
        "--set",
        "object.mass=0.5",
        "--out",
        path(&out),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(json["motion"]["duration"], 2.0);
    assert_eq!(json["object"]["mass"], 0.5);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("over [0, 2] s"), "{stdout}");

    let bad = root.path().join("bad");
    let run = flathand(&[
        "plan",
        &hands("special_hand.toml"),
        "--set",
        "object.mas=0.5",
        "--out",
        path(&bad),
    ]);
    assert_refused(&run, "--set object.mas");
    assert!(!bad.exists(), "a refused --set wrote {}", bad.display());
    let run = flathand(&["plan", &hands("special_hand.toml"), "--set", "object.mass"]);
    assert_refused(&run, "--set");
}

#[test]
fn several_hand_files_go_to_out_name() {
    let root = tempfile::tempdir().unwrap();
    let pattern = root.path().join("runs/{name}");
    let two = [hands("planar_disc.toml"), hands("sphere_plane.toml")];
    let run = flathand(&["plan", &two[0], &two[1], "--out", path(&pattern)]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for name in ["planar_disc", "sphere_plane"] {
        let dir = root.path().join("runs").join(name);
        assert!(dir.join("trajectory.csv").is_file(), "{}", dir.display());
        let json = std::fs::read_to_string(dir.join("plan.json")).unwrap();
        assert!(json.contains(&format!("\"{name}\"")), "{json}");
    }
    // without {name}: refused before anything is written
    let single = root.path().join("one");
    let run = flathand(&["plan", &two[0], &two[1], "--out", path(&single)]);
    assert_refused(&run, "{name}");
    assert!(!single.exists());
    // a bad file among good ones: nothing is written at all
    let other = root.path().join("other/{name}");
    let missing = hands("no_such_hand.toml");
    let run = flathand(&["plan", &two[0], &missing, "--out", path(&other)]);
    assert_refused(&run, "no_such_hand.toml");
    assert!(!root.path().join("other").exists());
}

#[test]
fn a_mass_sweep_of_example_6_with_friction_cones_writes_ten_plans_and_sweep_csv() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("sweep");
    let run = flathand(&[
        "sweep",
        &hands("special_hand_friction.toml"),
        "--set",
        "object.mass=0.1:1.0:10",
        "--out",
        path(&out),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 11, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        header[..5],
        [
            "value",
            "feasible",
            "plan",
            "min_normal_force_N",
            "friction_needed"
        ]
    );
    assert!(header.contains(&"peak_tau3_5_Nm") && header.contains(&"peak_tau1_1_N"));
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut previous_peak = 0.0;
    for (k, line) in lines[1..].iter().enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let mass: f64 = fields[0].parse().unwrap();
        assert!((mass - 0.1 * (k + 1) as f64).abs() < 1e-12, "{line}");
        assert_eq!(fields[1], "true", "{line}");
        // the friction cones hold: f·n ≥ 0.5 N and |f_t| ≤ 0.5 f·n (to the solver's accuracy)
        let normal: f64 = fields[column("min_normal_force_N")].parse().unwrap();
        let friction: f64 = fields[column("friction_needed")].parse().unwrap();
        assert!(normal >= 0.5 - 1e-6 && friction <= 0.5 + 1e-6, "{line}");
        // the peak agrees with the plan's own torques.csv, read independently
        let dir = out.join(fields[2]);
        for joint in ["tau1_1", "tau2_4", "tau3_5"] {
            let unit = if joint.ends_with("_4") || joint.ends_with("_5") {
                "Nm"
            } else {
                "N"
            };
            let recorded: f64 = fields[column(&format!("peak_{joint}_{unit}"))]
                .parse()
                .unwrap();
            let from_file = peak_of_column(&dir.join("torques.csv"), joint);
            assert!(
                (recorded - from_file).abs() <= 1e-9 * from_file.max(1.0),
                "{joint} at m = {mass}: {recorded} vs {from_file}"
            );
        }
        // a heavier ball needs a larger vertical joint force
        let peak: f64 = fields[column("peak_tau1_1_N")].parse().unwrap();
        assert!(peak > previous_peak, "{line}");
        previous_peak = peak;
    }
    // a second sweep into the same directory is allowed; a foreign directory is not
    let again = flathand(&[
        "sweep",
        &hands("special_hand_friction.toml"),
        "--set",
        "object.mass=0.1:0.2:2",
        "--out",
        path(&out),
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let foreign = root.path().join("thesis");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let run = flathand(&[
        "sweep",
        &hands("special_hand_friction.toml"),
        "--set",
        "object.mass=0.1:0.2:2",
        "--out",
        path(&foreign),
    ]);
    assert_refused(&run, "thesis");
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
}

#[test]
fn infeasible_values_are_rows_not_failures() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("mu");
    // hands/planar_disc_infeasible.toml: μ = 0.3 cannot hold the disc, μ = 0.8 can
    let run = flathand(&[
        "sweep",
        &hands("planar_disc_infeasible.toml"),
        "--set",
        "forces.friction=0.2:1.0:5",
        "--out",
        path(&out),
    ]);
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 5);
    let feasible: Vec<&str> = rows.iter().map(|r| r[1]).collect();
    assert_eq!(
        feasible,
        ["false", "false", "false", "true", "true"],
        "{csv}"
    );
    for row in &rows {
        if row[1] == "false" {
            assert!(
                row[2].is_empty() && row.last().unwrap().contains("infeasible"),
                "{row:?}"
            );
        } else {
            assert!(out.join(row[2]).join("trajectory.csv").is_file(), "{row:?}");
        }
    }
    // bad input to a sweep: no range, two ranges, a bad key — exit 2, nothing written
    for (set, needle) in [
        (vec!["object.mass=0.3"], "range"),
        (
            vec!["object.mass=0.1:1:3", "object.radius=0.1:0.2:3"],
            "ranges",
        ),
        (vec!["object.mas=0.1:1:3"], "--set object.mas"),
        (vec!["object.mass=-1:1:3"], "--set object.mass"),
    ] {
        let dir = root.path().join("refused");
        let mut argv: Vec<String> = vec!["sweep".into(), hands("planar_disc.toml")];
        for s in &set {
            argv.push("--set".into());
            argv.push(s.to_string());
        }
        argv.push("--out".into());
        argv.push(path(&dir).into());
        let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
        assert_refused(&flathand(&argv), needle);
        assert!(!dir.exists(), "{set:?}");
    }
}

#[test]
fn report_json_has_the_peak_torque_of_every_joint_with_its_unit() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("plan");
    let run = flathand(&["plan", &hands("special_hand.toml"), "--out", path(&out)]);
    assert!(run.status.success());
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains(" N·m") && stdout.contains("τ5 = "),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let peaks = report["peak_joint_torques"].as_array().unwrap();
    assert_eq!(peaks.len(), 15);
    for peak in peaks {
        let column = peak["column"].as_str().unwrap();
        let joint = peak["joint"].as_u64().unwrap();
        let unit = if joint >= 4 { "N·m" } else { "N" };
        assert_eq!(peak["unit"], unit, "{peak}");
        let from_file = peak_of_column(&out.join("torques.csv"), column);
        let recorded = peak["peak"].as_f64().unwrap();
        assert!(
            (recorded - from_file).abs() <= 1e-12 * from_file.max(1.0),
            "{peak}"
        );
    }
    // the sphere on a plane has no joints: no entry
    let out = root.path().join("sphere");
    assert!(
        flathand(&["plan", &hands("sphere_plane.toml"), "--out", path(&out)])
            .status
            .success()
    );
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    assert!(!report.contains("peak_joint_torques"));
}

#[test]
fn analyze_list_names_every_system_and_each_analyzes_at_its_dimension() {
    let run = flathand(&["analyze", "--list"]);
    assert!(run.status.success());
    let text = String::from_utf8(run.stdout).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert!(rows.len() >= 20, "{text}");
    for row in rows {
        let fields: Vec<&str> = row.split_whitespace().collect();
        let (name, n) = (fields[0], fields[1].parse::<usize>().unwrap());
        let point: Vec<String> = (1..=n)
            .map(|k| format!("{}", 0.1 * k as f64 + 0.05))
            .collect();
        let run = flathand(&["analyze", name, "--at", &point.join(",")]);
        let stdout = String::from_utf8_lossy(&run.stdout);
        assert!(
            run.status.success(),
            "{name} at {n} coordinates: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(
            stdout.contains(&format!("dimension n = {n}")),
            "{name}: {stdout}"
        );
    }
    assert_refused(&flathand(&["analyze"]), "SYSTEM");
}

#[test]
fn the_readme_analyze_examples_work() {
    let readme =
        std::fs::read_to_string(format!("{}/README.md", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let mut examples = 0;
    for piece in readme.split('`') {
        let piece = piece.replace('\n', " ");
        let Some(args) = piece.strip_prefix("flathand analyze ") else {
            continue;
        };
        if args.contains('[') || args.contains('…') {
            continue; // the usage line, not an example
        }
        let args: Vec<&str> = std::iter::once("analyze")
            .chain(args.split_whitespace())
            .collect();
        let run = flathand(&args);
        assert!(
            run.status.success(),
            "{piece}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        examples += 1;
    }
    assert!(
        examples >= 3,
        "the README shows {examples} analyze examples"
    );
}
