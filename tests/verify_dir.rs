//! `flathand verify DIR`: a plan directory re-verified from its files alone (no planner), as a
//! user checks a plan written by another tool.
//!
//! Every shipped hand is planned by the CLI and verified from disk; copies with one column
//! corrupted (a flipped force sign, a velocity scaled by 1.01, a contact angle shifted, a rolling
//! input off by a percent) fail with exit 1, naming the check; a missing required column or an
//! unusable file is exit 2 naming it; extra columns, reordered columns and absent derived columns
//! change nothing; `--tol-scale` accepts a plan written to a looser precision.

use std::path::{Path, PathBuf};
use std::process::Command;

fn flathand() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flathand"))
}

fn hand_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("hands")
        .join(name)
}

/// Plans a shipped hand with the CLI into `dir`.
fn plan(name: &str, dir: &Path) {
    let out = flathand()
        .arg("plan")
        .arg(hand_path(name))
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `flathand verify DIR [args]`: exit code, stdout, stderr.
fn verify(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = flathand()
        .arg("verify")
        .arg(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Rewrites `file` of `dir` (a CSV) through `edit(header, rows) -> (header, rows)`.
fn edit_csv(
    dir: &Path,
    file: &str,
    edit: impl FnOnce(Vec<String>, Vec<Vec<String>>) -> (Vec<String>, Vec<Vec<String>>),
) {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let (header, rows) = edit(header, rows);
    let mut out = header.join(",");
    out.push('\n');
    for row in rows {
        out.push_str(&row.join(","));
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

/// Applies `f` to every value of column `name` of `trajectory.csv`.
fn map_column(dir: &Path, name: &str, f: impl Fn(f64) -> f64) {
    edit_csv(dir, "trajectory.csv", |header, mut rows| {
        let j = header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        for row in &mut rows {
            let value: f64 = row[j].parse().unwrap();
            row[j] = format!("{:?}", f(value));
        }
        (header, rows)
    });
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

const SHIPPED: [&str; 8] = [
    "planar_disc.toml",
    "planar_disc_friction.toml",
    "special_hand.toml",
    "special_hand_four_fingers.toml",
    "special_hand_friction.toml",
    "sphere_plane.toml",
    "sphere_plane_three_inputs.toml",
    "sphere_three_planes.toml",
];

#[test]
fn every_plan_the_cli_writes_verifies_from_disk() {
    let root = tempfile::tempdir().unwrap();
    for name in SHIPPED {
        let dir = root.path().join(name);
        plan(name, &dir);
        let (code, stdout, stderr) = verify(&dir, &[]);
        assert_eq!(code, 0, "{name}: {stdout}{stderr}");
        assert!(stdout.contains("every check passed"), "{name}: {stdout}");
        for check in ["reintegration", "boundary", "derivatives", "sample_times"] {
            assert!(stdout.contains(check), "{name}: no {check} in {stdout}");
        }
    }
}

/// One corrupted column: the check that sees it fails, exit 1, and stderr names it.
#[test]
fn a_corrupted_column_fails_naming_the_check() {
    let root = tempfile::tempdir().unwrap();
    /// hand file, column, corruption, the checks of which one must fail
    type Case = (
        &'static str,
        &'static str,
        fn(f64) -> f64,
        &'static [&'static str],
    );
    let cases: [Case; 6] = [
        // a flipped force sign breaks Newton's law of the disc
        ("planar_disc.toml", "f1_x", |v| -v, &["newton_euler_force"]),
        // a velocity 1 % too large: the finite difference of x_o and the rolling disagree
        (
            "planar_disc.toml",
            "x_o_dot",
            |v| 1.01 * v,
            &["derivatives", "rolling_tangential"],
        ),
        // a contact angle shifted by 0.01 rad: the contact no longer lies where ξ says
        (
            "planar_disc.toml",
            "xi_1",
            |v| v + 0.01,
            &["contact_geometry"],
        ),
        // a rolling input 1 % off: the re-integrated contact point drifts from the exported one
        ("sphere_plane.toml", "u1", |v| 1.01 * v, &["reintegration"]),
        // a roller rate 1 % off: the re-integrated roller angle and tip leave the plan
        (
            "special_hand.toml",
            "q1_4_dot",
            |v| 1.01 * v,
            &["roller_quadrature", "rolling_tangential"],
        ),
        // a flipped force sign on the three-finger hand
        ("special_hand.toml", "f2_z", |v| -v, &["newton_euler_force"]),
    ];
    for (k, (hand, column, f, expected)) in cases.into_iter().enumerate() {
        let dir = root.path().join(format!("case{k}"));
        plan(hand, &dir);
        map_column(&dir, column, f);
        let (code, stdout, stderr) = verify(&dir, &[]);
        assert_eq!(code, 1, "{hand} {column}: {stdout}{stderr}");
        assert!(
            expected.iter().any(|check| stderr.contains(check)),
            "{hand} {column}: expected one of {expected:?} in {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains("at t = "), "{stderr}");
    }
}

#[test]
fn extra_reordered_and_absent_derived_columns_change_nothing() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("special");
    plan("special_hand.toml", &dir);
    edit_csv(&dir, "trajectory.csv", |header, rows| {
        // drop the derived columns, reverse the order of the rest, add a column of our own
        let keep: Vec<usize> = (0..header.len())
            .filter(|&j| {
                let h = &header[j];
                !(h.starts_with("c1_") || h.starts_with("cos_") || h.starts_with("d2_"))
            })
            .rev()
            .collect();
        let mut new_header: Vec<String> = keep.iter().map(|&j| header[j].clone()).collect();
        new_header.push("my_solver_cost".into());
        let new_rows = rows
            .iter()
            .map(|row| {
                let mut r: Vec<String> = keep.iter().map(|&j| row[j].clone()).collect();
                r.push("42".into());
                r
            })
            .collect();
        (new_header, new_rows)
    });
    let (code, stdout, stderr) = verify(&dir, &[]);
    assert_eq!(code, 0, "{stdout}{stderr}");

    // torques only in torques.csv: read from there
    let dir = root.path().join("disc");
    plan("planar_disc.toml", &dir);
    edit_csv(&dir, "trajectory.csv", |header, rows| {
        let keep: Vec<usize> = (0..header.len())
            .filter(|&j| !header[j].starts_with("tau"))
            .collect();
        (
            keep.iter().map(|&j| header[j].clone()).collect(),
            rows.iter()
                .map(|r| keep.iter().map(|&j| r[j].clone()).collect())
                .collect(),
        )
    });
    let (code, stdout, stderr) = verify(&dir, &[]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("joint_torques"), "{stdout}");
}

#[test]
fn unusable_directories_are_refused_naming_what_is_wrong() {
    let root = tempfile::tempdir().unwrap();
    let base = root.path().join("base");
    plan("sphere_three_planes.toml", &base);

    // a required column missing
    let dir = root.path().join("missing_column");
    copy_dir(&base, &dir);
    edit_csv(&dir, "trajectory.csv", |header, rows| {
        let j = header.iter().position(|h| h == "u2").unwrap();
        let drop = |mut v: Vec<String>| {
            v.remove(j);
            v
        };
        (drop(header), rows.into_iter().map(drop).collect())
    });
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("`u2`"), "{stderr}");

    // a column named twice
    let dir = root.path().join("duplicate");
    copy_dir(&base, &dir);
    edit_csv(&dir, "trajectory.csv", |mut header, rows| {
        let j = header.iter().position(|h| h == "u3").unwrap();
        header[j] = "u1".into();
        (header, rows)
    });
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("`u1`") && stderr.contains("twice"),
        "{stderr}"
    );

    // no plan.json; a number that is not one; not a directory
    let dir = root.path().join("no_hand");
    copy_dir(&base, &dir);
    std::fs::remove_file(dir.join("plan.json")).unwrap();
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("plan.json"), "{stderr}");
    let dir = root.path().join("bad_number");
    copy_dir(&base, &dir);
    edit_csv(&dir, "trajectory.csv", |header, mut rows| {
        rows[3][2] = "zero".into();
        (header, rows)
    });
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("trajectory.csv") && stderr.contains("zero"),
        "{stderr}"
    );
    let (code, _, stderr) = verify(&dir.join("plan.json"), &[]);
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

/// A plan written to eight digits (as a tool printing `%.8e` would) fails the default tolerances and
/// passes with `--tol-scale` large enough; a wrong one fails whatever the scale.
#[test]
fn tolerance_scale_accepts_a_looser_precision_only() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("rounded");
    plan("planar_disc.toml", &dir);
    for file in ["trajectory.csv", "torques.csv"] {
        edit_csv(&dir, file, |header, mut rows| {
            for row in &mut rows {
                for value in row.iter_mut().skip(1) {
                    *value = format!("{:.8e}", value.parse::<f64>().unwrap());
                }
            }
            (header, rows)
        });
    }
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(
        code, 1,
        "eight digits pass the default tolerances: {stderr}"
    );
    let (code, stdout, stderr) = verify(&dir, &["--tol-scale", "1e5"]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    map_column(&dir, "f2_z", |v| -v);
    let (code, _, stderr) = verify(&dir, &["--tol-scale", "1e5"]);
    assert_eq!(code, 1, "{stderr}");
    let (code, _, stderr) = verify(&dir, &["--tol-scale=-1"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--tol-scale"), "{stderr}");
}

/// What a review found passing that must not: a plan cut to its first and last rows, a torques.csv
/// that contradicts trajectory.csv, a NaN where only the wider stencil sees it.
#[test]
fn short_contradictory_or_nan_plans_do_not_pass() {
    let root = tempfile::tempdir().unwrap();
    let base = root.path().join("base");
    plan("planar_disc.toml", &base);

    let dir = root.path().join("two_rows");
    copy_dir(&base, &dir);
    for file in ["trajectory.csv", "torques.csv"] {
        edit_csv(&dir, file, |header, rows| {
            let last = rows.last().unwrap().clone();
            (header, vec![rows[0].clone(), last])
        });
    }
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("`t`") && stderr.contains("2 samples"),
        "{stderr}"
    );

    let dir = root.path().join("flipped_torques");
    copy_dir(&base, &dir);
    edit_csv(&dir, "torques.csv", |header, mut rows| {
        for row in &mut rows {
            for value in row.iter_mut().skip(1) {
                *value = format!("{:?}", -value.parse::<f64>().unwrap());
            }
        }
        (header, rows)
    });
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("torques.csv") && stderr.contains("differs"),
        "{stderr}"
    );

    let dir = root.path().join("nan");
    plan("sphere_plane.toml", &dir);
    edit_csv(&dir, "trajectory.csv", |header, mut rows| {
        let j = header.iter().position(|h| h == "x_d").unwrap();
        rows[1][j] = "NaN".into();
        (header, rows)
    });
    let (code, _, stderr) = verify(&dir, &[]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("derivatives"), "{stderr}");
}
