//! Input that is refused, and resource limits (issue 16, "Limits" and "Silent acceptance"): every
//! case is refused up front, with exit code 2 and one short line naming the field, instead of being
//! truncated, accepted with a wrong value, aborting, hanging or failing later with exit code 1.
//! The last tests are properties over random valid hands: each plans and verifies or is refused
//! with exit code 2.

use flathand::{plan_and_verify, Error, Hand};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn flathand() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flathand"))
}

fn hand_text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// `text` with the first occurrence of `from` replaced by `to` (which must occur).
fn replaced(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "`{from}` is not in the hand file");
    text.replacen(from, to, 1)
}

/// Parses and expects a refusal (exit code 2) whose single line contains every fragment.
fn refused(text: &str, fragments: &[&str]) -> Error {
    let error = match Hand::from_toml_str(text, "hand.toml") {
        Ok(_) => panic!("accepted, but should be refused for {fragments:?}"),
        Err(e) => e,
    };
    let message = error.to_string();
    for fragment in fragments {
        assert!(message.contains(fragment), "`{message}` lacks `{fragment}`");
    }
    assert!(!message.contains('\n'), "one line: {message}");
    assert!(message.chars().count() < 700, "short: {message}");
    assert_eq!(error.exit_code(), 2, "{message}");
    error
}

/// Runs the command and returns its output, asserting exit code 2, one line on stderr containing
/// every fragment, and an answer within `limit`.
fn cli_refuses(command: &mut Command, fragments: &[&str], limit: Duration) -> Output {
    let start = Instant::now();
    let output = command.output().unwrap();
    let elapsed = start.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert_eq!(output.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(stderr.len() < 1000, "short: {} bytes", stderr.len());
    for fragment in fragments {
        assert!(stderr.contains(fragment), "`{stderr}` lacks `{fragment}`");
    }
    assert!(elapsed < limit, "answered after {elapsed:?}");
    output
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

// ---- hand files that are too large or not files -------------------------------------------------

#[test]
fn a_device_is_refused_at_once() {
    let error = Hand::from_file("/dev/zero").unwrap_err();
    assert!(matches!(error, Error::Read { .. }), "{error}");
    assert!(error.to_string().contains("not a regular file"), "{error}");
    cli_refuses(
        flathand().args(["plan", "/dev/zero"]),
        &["/dev/zero", "not a regular file"],
        Duration::from_secs(5),
    );
}

#[test]
fn a_directory_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let error = Hand::from_file(dir.path()).unwrap_err();
    assert!(error.to_string().contains("a directory"), "{error}");
    assert_eq!(error.exit_code(), 2);
}

#[test]
fn a_file_over_one_mebibyte_is_refused_and_one_below_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let base = hand_text("planar_disc.toml");
    // padding by a comment: the content stays a valid hand
    let pad = |total: usize| {
        let mut text = base.clone();
        text.push('#');
        while text.len() < total - 1 {
            text.push('x');
        }
        text.push('\n');
        text
    };
    let limit = flathand::hand::MAX_HAND_FILE_BYTES as usize;
    let at_limit = write(dir.path(), "at.toml", &pad(limit));
    assert_eq!(std::fs::metadata(&at_limit).unwrap().len() as usize, limit);
    Hand::from_file(&at_limit).unwrap();
    let over = write(dir.path(), "over.toml", &pad(limit + 1));
    let error = Hand::from_file(&over).unwrap_err();
    assert!(error.to_string().contains("1 MiB"), "{error}");
    assert_eq!(error.exit_code(), 2);
    // the same text from memory is refused before parsing
    let error = Hand::from_toml_str(&pad(limit + 1), "<string>").unwrap_err();
    assert!(error.to_string().contains("1 MiB"), "{error}");
}

#[test]
fn a_file_that_is_not_utf8_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("latin1.toml");
    let mut bytes = hand_text("planar_disc.toml").into_bytes();
    bytes.extend_from_slice(b"# caf\xe9\n");
    std::fs::write(&path, bytes).unwrap();
    let error = Hand::from_file(&path).unwrap_err();
    assert!(error.to_string().contains("UTF-8"), "{error}");
}

// ---- arrays of the wrong length -----------------------------------------------------------------

#[test]
fn too_long_segment_masses_of_the_planar_disc() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "segment_masses = [0.3, 0.15]",
        "segment_masses = [0.3, 0.15, 0.1]",
    );
    refused(
        &text,
        &[
            "fingers[0].segment_masses",
            "has 3 entries; expected exactly 2",
        ],
    );
}

#[test]
fn too_short_segment_masses_of_the_planar_disc() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "segment_masses = [0.3, 0.15]",
        "segment_masses = [0.3]",
    );
    refused(
        &text,
        &[
            "fingers[0].segment_masses",
            "has 1 entries; expected exactly 2",
        ],
    );
}

#[test]
fn too_long_contact_angles_of_the_planar_disc() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        r#"contact_angles = ["5pi/4", "7pi/4"]"#,
        r#"contact_angles = ["5pi/4", "7pi/4", "pi"]"#,
    );
    refused(&text, &["start.contact_angles", "expected exactly 2"]);
}

#[test]
fn joints_with_a_third_coordinate() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        r#"contact_angles = ["5pi/4", "7pi/4"]"#,
        "joints = [[0.1, 0.2, 0.3], [0.1, 0.2]]",
    );
    refused(
        &text,
        &["start.joints", "has 3 entries; expected exactly 2"],
    );
}

#[test]
fn a_base_with_four_numbers() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        "base = [0.3, 0.0, 0.0]",
        "base = [0.3, 0.0, 0.0, 1.0]",
    );
    refused(
        &text,
        &["fingers[1].base", "has 4 entries; expected exactly 3"],
    );
}

#[test]
fn a_base_with_two_numbers() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        "base = [0.3, 0.0, 0.0]",
        "base = [0.3, 0.0]",
    );
    refused(
        &text,
        &["fingers[1].base", "has 2 entries; expected exactly 3"],
    );
}

#[test]
fn a_contact_pair_with_three_angles() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        r#"["pi/2", "-pi/4"]]   # (sigma_i1"#,
        r#"["pi/2", "-pi/4", "pi"]]   # (sigma_i1"#,
    );
    refused(
        &text,
        &["start.contacts", "has 3 entries; expected exactly 2"],
    );
}

#[test]
fn too_many_contact_pairs() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        r#"["pi/2", "-pi/4"]]   # (sigma_i1"#,
        r#"["pi/2", "-pi/4"], [0, 0]]   # (sigma_i1"#,
    );
    refused(&text, &["start.contacts", "4 pairs", "3 fingers"]);
}

#[test]
fn roller_axes_with_three_vectors_and_an_orientation_with_four_angles() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        "roller_axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]   # MODEL",
        "roller_axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]   # MODEL",
    );
    refused(
        &text,
        &[
            "fingers[0].roller_axes",
            "has 3 entries; expected exactly 2",
        ],
    );
    let text = replaced(
        &hand_text("special_hand.toml"),
        r#"orientation = ["pi/6", "pi/8", "-pi/8"]"#,
        r#"orientation = ["pi/6", "pi/8", "-pi/8", 0]"#,
    );
    refused(
        &text,
        &["goal.orientation", "has 4 entries; expected exactly 3"],
    );
}

#[test]
fn sphere_rates_with_four_numbers() {
    let text = replaced(
        &hand_text("sphere_plane_three_inputs.toml"),
        "rates = [0.3, 0.1, 0.2]",
        "rates = [0.3, 0.1, 0.2, 0.4]",
    );
    refused(&text, &["start.rates", "has 4 entries; expected exactly 3"]);
}

// ---- angles that are not finite -----------------------------------------------------------------

#[test]
fn angle_expressions_that_are_not_finite() {
    for angle in [
        r#""pi/inf""#,
        r#""1e400""#,
        r#""inf""#,
        r#""nan deg""#,
        "inf",
        "nan",
    ] {
        let text = replaced(
            &hand_text("planar_disc.toml"),
            "phi_o = 0.0 ",
            &format!("phi_o = {angle} "),
        );
        refused(&text, &["start.phi_o"]);
    }
}

#[test]
fn an_angle_of_a_million_radians_is_refused() {
    let text = replaced(
        &hand_text("sphere_plane.toml"),
        r#"psi = "pi/3""#,
        "psi = 1e6",
    );
    refused(&text, &["goal.psi", "1e3 rad"]);
}

// ---- values outside their physical range --------------------------------------------------------

#[test]
fn a_duration_of_1e_minus_308_is_a_range_error() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "duration = 1.0 ",
        "duration = 1e-308 ",
    );
    refused(&text, &["motion.duration", "[1e-3, 1e5] s"]);
}

#[test]
fn a_mass_of_1e308_is_a_range_error() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "mass = 0.2 ",
        "mass = 1e308 ",
    );
    refused(&text, &["object.mass", "[1e-6, 1e4] kg"]);
    let text = replaced(
        &hand_text("special_hand.toml"),
        "tip_mass = 0.05                  # MODEL, kg",
        "tip_mass = 1e308",
    );
    refused(&text, &["fingers[0].tip_mass", "[0, 1e4] kg"]);
}

#[test]
fn start_time_1e300_is_a_range_error_with_a_short_time() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "duration = 1.0 ",
        "start_time = 1e300\nduration = 1.0 ",
    );
    let error = refused(&text, &["motion.start_time", "1e10 s"]);
    assert!(error.to_string().len() < 200, "{error}");
}

#[test]
fn sample_spacing_below_the_time_resolution_is_refused_and_a_unix_time_is_not() {
    let motion = |start_time: &str, samples: &str| {
        replaced(
            &hand_text("sphere_plane.toml"),
            "duration = 10.0     # T, s (Figure 9: t_I = 0, t_F = 10)\nsamples = 1001",
            &format!("start_time = {start_time}\nduration = 10.0\nsamples = {samples}"),
        )
    };
    // 1e9 s: resolution 2.2e-7 s, spacing 1e-5 s, less than 1000 times it
    refused(
        &motion("1e9", "1000001"),
        &["motion.start_time", "resolution"],
    );
    // a Unix time with the default samples: spacing 1e-2 s, resolution 3.8e-7 s
    Hand::from_toml_str(&motion("1.7e9", "1001"), "<test>").unwrap();
}

#[test]
fn lengths_and_positions_outside_their_range() {
    for (from, to, field) in [
        ("radius = 0.05 ", "radius = 1e-9 ", "object.radius"),
        (
            "finger_spacing = 0.2 ",
            "finger_spacing = 1e5 ",
            "hand.finger_spacing",
        ),
        ("x_o = 0.12", "x_o = 1e200", "goal.x_o"),
    ] {
        let text = replaced(&hand_text("planar_disc.toml"), from, to);
        refused(&text, &[field, "outside the accepted range"]);
    }
    let text = replaced(
        &hand_text("special_hand.toml"),
        "position = [0.15, 0.15, 0.2]",
        "position = [0.15, 1e300, 0.2]",
    );
    refused(&text, &["goal.position[1]", "[-1e3, 1e3] m"]);
    let text = replaced(
        &hand_text("sphere_three_planes.toml"),
        "y_c3 = 0.0",
        "y_c3 = -1e6",
    );
    refused(&text, &["start.y_c3", "[-1e3, 1e3] m"]);
}

/// `[forces]` numbers outside their ranges (docs/hand-format.md, "Accepted ranges") are refused at
/// validation naming the field and the range: μ above 100, a smallest normal force or a reference
/// force component beyond 10⁶ N, a weight outside [10⁻⁶, 10⁶] (before: accepted, and handed to the
/// cone program); non-finite ones are refused as before. The ends of the ranges are accepted.
#[test]
fn forces_outside_their_ranges_are_refused_naming_the_field() {
    let planar = hand_text("planar_disc_friction.toml");
    let special = hand_text("special_hand_friction.toml");
    let weights = "# weights = [1.0, 1.0]";
    let reference = "# reference = [[0.0, 0.0], [0.0, 0.0]]";
    for (text, from, to, fragments) in [
        (
            &planar,
            "friction = 0.8",
            "friction = 100.1",
            &["forces.friction", "[0, 1e2]"][..],
        ),
        (
            &special,
            "friction = 0.5",
            "friction = 1e3",
            &["forces.friction", "[0, 1e2]"],
        ),
        (
            &planar,
            "friction = 0.8",
            "friction = inf",
            &["forces.friction", "finite"],
        ),
        (
            &special,
            "friction = 0.5",
            "friction = nan",
            &["forces.friction", "finite"],
        ),
        (
            &planar,
            "min_normal_force = 1.0",
            "min_normal_force = 2e6",
            &["forces.min_normal_force", "[0, 1e6] N"],
        ),
        (
            &special,
            "min_normal_force = 0.5",
            "min_normal_force = 1e300",
            &["forces.min_normal_force", "[0, 1e6] N"],
        ),
        (
            &planar,
            weights,
            "weights = [1.0, 1e7]",
            &["forces.weights[1]", "[1e-6, 1e6]"],
        ),
        (
            &planar,
            weights,
            "weights = [1e-7, 1.0]",
            &["forces.weights[0]", "[1e-6, 1e6]"],
        ),
        (
            &planar,
            weights,
            "weights = [1.0, inf]",
            &["forces.weights[1]", "finite"],
        ),
        (
            &planar,
            reference,
            "reference = [[0.0, 0.0], [0.0, -1e7]]",
            &["forces.reference[1][1]", "[-1e6, 1e6] N"],
        ),
        (
            &planar,
            reference,
            "reference = [[nan, 0.0], [0.0, 0.0]]",
            &["forces.reference[0][0]", "finite"],
        ),
    ] {
        refused(&replaced(text, from, to), fragments);
    }
    // the ends of the ranges are accepted and plan
    let text = replaced(
        &replaced(&planar, "friction = 0.8", "friction = 100"),
        weights,
        "weights = [1e-6, 1e6]",
    )
    .replace("samples = 1001", "samples = 51");
    let hand = Hand::from_toml_str(&text, "hand.toml").unwrap();
    assert!(plan_and_verify(&hand).unwrap().report.passed);
    let text = replaced(&planar, "min_normal_force = 1.0", "min_normal_force = 0")
        .replace(reference, "reference = [[1e6, -1e6], [-1e6, 1e6]]")
        .replace("samples = 1001", "samples = 51");
    Hand::from_toml_str(&text, "hand.toml").unwrap();
}

#[test]
fn every_shipped_hand_is_within_the_ranges() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/hands")).unwrap() {
        let path = entry.unwrap().path();
        Hand::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

// ---- bounded memory and work --------------------------------------------------------------------

#[test]
fn ten_million_samples_are_refused_up_front_with_the_memory_they_need() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "samples = 1001 ",
        "samples = 10000000 ",
    );
    refused(
        &text,
        &[
            "motion.samples",
            "GiB of memory",
            "limit of 2 GiB",
            "at most",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "big.toml", &text);
    cli_refuses(
        flathand()
            .args(["plan"])
            .arg(&path)
            .arg("--out")
            .arg(dir.path().join("out")),
        &["motion.samples", "GiB"],
        Duration::from_secs(5),
    );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn a_million_samples_of_the_special_hand_are_refused_up_front() {
    let text = replaced(
        &hand_text("special_hand.toml"),
        "samples = 1001 ",
        "samples = 1000000 ",
    );
    refused(&text, &["motion.samples", "142 columns", "5.3 GiB"]);
}

/// More samples than the integrator's default step bound (10⁶): the re-integration of the
/// verification needs one step per sample interval at least, and the bound now scales with the
/// grid instead of failing with exit code 1 ("more than 1000000 steps").
#[test]
fn sphere_plane_with_more_samples_than_the_step_bound_plans() {
    let text = replaced(
        &hand_text("sphere_plane.toml"),
        "samples = 1001",
        "samples = 1000002",
    );
    let hand = Hand::from_toml_str(&text, "<test>").unwrap();
    match plan_and_verify(&hand) {
        Ok(verified) => assert_eq!(verified.plan.trajectory.rows(), 1_000_002),
        Err(e) => panic!("exit {}: {e}", e.exit_code()),
    }
}

#[test]
fn analyze_far_away_answers_at_once() {
    cli_refuses(
        flathand().args(["analyze", "bona_example_1", "--at", "1e10,1e10"]),
        &["--at", "1e4"],
        Duration::from_secs(1),
    );
    // within the bound the integral is still that of Bona's Example 1
    let output = flathand()
        .args(["analyze", "bona_example_1", "--at", "3000,-2000"])
        .output()
        .unwrap();
    assert!(output.status.success());
    let stdout = String::from_utf8(output.stdout).unwrap();
    let line = stdout
        .lines()
        .find(|l| l.starts_with("integral h(q) - h(0) = "))
        .unwrap();
    let value: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    use flathand::nonholonomy::catalogue::BonaExample1;
    let exact = BonaExample1::integral(3000.0, -2000.0) - BonaExample1::integral(0.0, 0.0);
    assert!(
        (value - exact).abs() <= 1e-9 * exact.abs(),
        "{value} vs {exact}"
    );
}

// ---- messages -----------------------------------------------------------------------------------

#[test]
fn a_50_megabyte_samples_string_gives_a_short_line() {
    let huge = "x".repeat(50_000_000);
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "samples = 1001 ",
        &format!("samples = \"{huge}\" "),
    );
    let error = refused(&text, &["1 MiB"]);
    assert!(error.to_string().len() < 200, "{}", error.to_string().len());
    // below the file limit, the parser's message quotes the value, cut
    let long = "x".repeat(500_000);
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "samples = 1001 ",
        &format!("samples = \"{long}\" "),
    );
    refused(&text, &["motion.samples", "invalid type", "…"]);
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "long.toml", &text);
    cli_refuses(
        flathand().arg("plan").arg(&path),
        &["motion.samples"],
        Duration::from_secs(5),
    );
}

#[test]
fn newlines_in_names_stay_on_one_line() {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        r#"structure = "planar_disc""#,
        r#"structure = "planar\ndisc\u001b[2J""#,
    );
    refused(&text, &["structure", r"planar\ndisc\u{1b}[2J"]);
    let output = flathand()
        .args(["analyze", "unicycle", "--param", "a\nb=1"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

/// A hand file, an output directory or a plan directory whose name holds a newline and an escape
/// sequence is named on one line, escaped: the hand-file prefix of a validation error (before: the
/// name printed raw over two lines), a refused `--out`, a plan directory `flathand verify` cannot
/// read, and the failure line of `flathand verify` (exit code 1).
#[test]
fn file_and_directory_names_with_newlines_stay_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let odd = r"bad\nname\u{1b}[2J";
    let hand = write(
        dir.path(),
        "bad\nname\u{1b}[2J.toml",
        &replaced(&hand_text("planar_disc.toml"), "mass = 0.2 ", "mass = -1 "),
    );
    let out = dir.path().join("out");
    cli_refuses(
        flathand().arg("plan").arg(&hand).arg("--out").arg(&out),
        &[&format!("{odd}.toml: invalid `object.mass`")],
        Duration::from_secs(10),
    );
    // a foreign, non-empty --out
    let foreign = dir.path().join("d\nx");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("thesis.tex"), "x").unwrap();
    cli_refuses(
        flathand()
            .arg("plan")
            .arg(format!(
                "{}/hands/sphere_plane.toml",
                env!("CARGO_MANIFEST_DIR")
            ))
            .arg("--out")
            .arg(&foreign),
        &["refusing to write", "d\\nx"],
        Duration::from_secs(10),
    );
    // a plan directory without plan.json
    cli_refuses(
        flathand().arg("verify").arg(&foreign),
        &["d\\nx/plan.json"],
        Duration::from_secs(10),
    );
    // a plan whose velocity column is off by 1 %: verify fails with exit code 1, on one line
    let plan = dir.path().join("p\nq");
    let status = flathand()
        .arg("plan")
        .arg(format!(
            "{}/hands/sphere_plane.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .arg("--out")
        .arg(&plan)
        .output()
        .unwrap()
        .status;
    assert!(status.success());
    let csv = std::fs::read_to_string(plan.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let column = header.split(',').position(|c| c == "theta_dot").unwrap();
    let mut corrupted = format!("{header}\n");
    for line in lines {
        let mut values: Vec<String> = line.split(',').map(str::to_string).collect();
        let v: f64 = values[column].parse().unwrap();
        values[column] = format!("{:e}", v * 1.01);
        corrupted += &values.join(",");
        corrupted.push('\n');
    }
    std::fs::write(plan.join("trajectory.csv"), corrupted).unwrap();
    let output = flathand().arg("verify").arg(&plan).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("p\\nq fails"), "{stderr}");
}

#[test]
fn clap_usage_errors_are_one_line_with_exit_code_2() {
    cli_refuses(
        flathand().arg("--bogus"),
        &["flathand: error:", "--bogus", "--help"],
        Duration::from_secs(5),
    );
    cli_refuses(
        flathand().arg("plan"),
        &["flathand: error:", "<HAND>"],
        Duration::from_secs(5),
    );
    cli_refuses(
        flathand().args(["frobnicate", "x\ny"]),
        &["frobnicate"],
        Duration::from_secs(5),
    );
    // help is still help
    let output = flathand().arg("--help").output().unwrap();
    assert!(output.status.success());
    assert!(String::from_utf8_lossy(&output.stdout).contains("Usage:"));
}

// ---- plot and animate -----------------------------------------------------------------------------

/// A plan of the planar disc written by `flathand plan` into `dir/plan` (201 samples).
fn planned(dir: &Path) -> PathBuf {
    let text = replaced(
        &hand_text("planar_disc.toml"),
        "samples = 1001 ",
        "samples = 201 ",
    );
    let hand = write(dir, "hand.toml", &text);
    let out = dir.join("plan");
    let output = flathand()
        .arg("plan")
        .arg(&hand)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    out
}

#[test]
fn plot_and_animate_refuse_an_all_nan_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let plan = planned(dir.path());
    let csv = plan.join("trajectory.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let columns = header.split(',').count();
    let mut nan = header + "\n";
    for _ in lines {
        nan.push_str(&vec!["NaN"; columns].join(","));
        nan.push('\n');
    }
    std::fs::write(&csv, nan).unwrap();
    for command in ["plot", "animate"] {
        cli_refuses(
            flathand().arg(command).arg(&plan),
            &["trajectory.csv", "non-finite", "column `t`", "row 1"],
            Duration::from_secs(10),
        );
    }
    assert!(!plan.join("figures").exists());
    assert!(!plan.join("animation.svg").exists());
}

#[test]
fn plot_and_animate_refuse_a_negative_or_zero_radius() {
    let dir = tempfile::tempdir().unwrap();
    let plan = planned(dir.path());
    let json_path = plan.join("plan.json");
    let original: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    for (pointer, value, field) in [
        ("/object/radius", -0.05, "object.radius"),
        ("/fingers/1/tip_radius", 0.0, "fingers[1].tip_radius"),
    ] {
        let mut json = original.clone();
        *json.pointer_mut(pointer).unwrap() = serde_json::json!(value);
        std::fs::write(&json_path, json.to_string()).unwrap();
        for command in ["plot", "animate"] {
            cli_refuses(
                flathand().arg(command).arg(&plan),
                &["plan.json", field, "positive"],
                Duration::from_secs(10),
            );
        }
    }
    assert!(!plan.join("figures").exists());
    assert!(!plan.join("animation.svg").exists());
}

// ---- properties ---------------------------------------------------------------------------------

/// Plans and verifies `text`: a refusal must have exit code 2 (never 1, never a panic, which fails
/// the property by itself). `Ok(true)` when it planned and verified.
fn plans_or_refused_with_exit_2(text: &str) -> std::result::Result<bool, TestCaseError> {
    let hand = match Hand::from_toml_str(text, "<random>") {
        Ok(hand) => hand,
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "{} in\n{}", e, text);
            return Ok(false);
        }
    };
    match plan_and_verify(&hand) {
        Ok(verified) => {
            prop_assert!(verified.report.passed);
            Ok(true)
        }
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "{} in\n{}", e, text);
            Ok(false)
        }
    }
}

/// Runs the property over `cases` hands of `strategy` (fixed seed, so that a failure reproduces)
/// and asserts that at least `min_planned` of them planned: the property is not met by refusing
/// everything.
fn check_property(strategy: impl Strategy<Value = String>, cases: u32, min_planned: usize) {
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let planned = std::cell::Cell::new(0usize);
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(16),
        ..Config::default()
    });
    runner
        .run(&strategy, |text| {
            if plans_or_refused_with_exit_2(&text)? {
                planned.set(planned.get() + 1);
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "{} of {cases} random hands planned and verified",
        planned.get()
    );
    assert!(
        planned.get() >= min_planned,
        "only {} of {cases} random hands planned",
        planned.get()
    );
}

/// A log-uniform value between `low` and `high`.
fn log_uniform(low: f64, high: f64) -> impl Strategy<Value = f64> {
    (low.ln()..high.ln()).prop_map(f64::exp)
}

fn planar_disc_hand() -> impl Strategy<Value = String> {
    (
        (
            log_uniform(1e-2, 1e2),
            log_uniform(1e-3, 1.0),
            log_uniform(0.1, 10.0),
        ),
        (
            log_uniform(1e-2, 1.0),
            log_uniform(1e-2, 1.0),
            log_uniform(1e-2, 10.0),
        ),
        (log_uniform(1e-3, 10.0), log_uniform(1e-3, 10.0)),
        (0.15..1.4f64, 0.15..1.4f64, -3.0..3.0f64),
        (-2.0..2.0f64, -2.0..2.0f64, -1.5..1.5f64),
    )
        .prop_map(
            |((mass, radius, duration), (tip1, tip2, spacing), (m1, m2), start, goal)| {
                let (xi1, xi2, phi0) = start;
                let (dx, dz, phi1) = goal;
                format!(
                    "structure = \"planar_disc\"\n\
                     [motion]\nduration = {duration:e}\nsamples = 51\n\
                     [object]\nmass = {mass:e}\nradius = {radius:e}\n\
                     [hand]\nfinger_spacing = {spacing:e}\n\
                     [[fingers]]\ntip_radius = {r1:e}\nsegment_masses = [{m1:e}, {m2:e}]\n\
                     [[fingers]]\ntip_radius = {r2:e}\nsegment_masses = [{m2:e}, {m1:e}]\n\
                     [start]\nx_o = 0.0\nz_o = 0.0\nphi_o = {phi0:e}\n\
                     contact_angles = [{a1:e}, {a2:e}]\n\
                     [goal]\nx_o = {gx:e}\nz_o = {gz:e}\nphi_o = {phi1:e}\n",
                    r1 = tip1 * radius,
                    r2 = tip2 * radius,
                    // ξ1 below-left and ξ2 below-right of the centre, in the object frame
                    a1 = std::f64::consts::PI + xi1 + phi0,
                    a2 = 2.0 * std::f64::consts::PI - xi2 + phi0,
                    gx = dx * radius,
                    gz = dz * radius,
                )
            },
        )
}

fn sphere_plane_hand() -> impl Strategy<Value = String> {
    (
        (1usize..3, log_uniform(1e-4, 10.0), log_uniform(1e-2, 1e3)),
        (-3.0..3.0f64, -1.3..1.3f64, -3.0..3.0f64),
        (-3.0..3.0f64, -1.3..1.3f64, -3.0..3.0f64),
        (0.05..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
        (-1.0..1.0f64, -1.0..1.0f64),
    )
        .prop_map(
            |((planner, radius, duration), start, goal, rates, contact)| {
                let planner = ["no_pivoting", "rest_to_rest", "flat_output"][planner];
                let flat = planner == "flat_output";
                let rates_line = |scale: f64| {
                    if flat {
                        format!(
                            "rates = [{:e}, {:e}, {:e}]\n",
                            rates.0 * scale,
                            rates.1 * scale,
                            rates.2 * scale
                        )
                    } else {
                        String::new()
                    }
                };
                let goal_contact = if flat {
                    format!(
                        "x_c = {:e}\ny_c = {:e}\n",
                        contact.0 * radius,
                        contact.1 * radius
                    )
                } else {
                    String::new()
                };
                format!(
                    "structure = \"sphere_plane\"\nplanner = \"{planner}\"\n\
                     [motion]\nduration = {duration:e}\nsamples = 51\n\
                     [object]\nradius = {radius:e}\n\
                     [start]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\n{}\
                     [goal]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\n{goal_contact}{}",
                    start.0,
                    start.1,
                    start.2,
                    rates_line(1.0 / duration),
                    goal.0,
                    goal.1,
                    goal.2,
                    rates_line(0.8 / duration),
                )
            },
        )
}

#[test]
fn random_planar_disc_hands_plan_or_are_refused_with_exit_2() {
    check_property(planar_disc_hand(), 64, 16);
}

#[test]
fn random_sphere_plane_hands_plan_or_are_refused_with_exit_2() {
    check_property(sphere_plane_hand(), 64, 16);
}
