//! The `flathand` command: the output contract of docs/output-contract.md, exit codes, and no partial output.

use std::path::Path;
use std::process::Command;

fn flathand() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flathand"))
}

fn hands(name: &str) -> String {
    format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn header(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .next()
        .unwrap()
        .split(',')
        .map(String::from)
        .collect()
}

/// The columns docs/output-contract.md fixes for `planar_disc`, in its order.
fn planar_disc_contract() -> Vec<String> {
    let mut columns = vec!["t".to_string()];
    let pose = ["x_o", "z_o", "phi_o"];
    for suffix in ["", "_dot", "_ddot"] {
        columns.extend(pose.iter().map(|c| format!("{c}{suffix}")));
    }
    columns.extend(["xi_1", "xi_2", "c1_x", "c1_z", "c2_x", "c2_z"].map(String::from));
    let joints = ["q1_1", "q1_2", "q2_1", "q2_2"];
    for suffix in ["", "_dot", "_ddot"] {
        columns.extend(joints.iter().map(|c| format!("{c}{suffix}")));
    }
    columns.extend(["f1_x", "f1_z", "f2_x", "f2_z"].map(String::from));
    columns.extend(["tau1_1", "tau1_2", "tau2_1", "tau2_2"].map(String::from));
    columns
}

#[test]
fn plan_writes_the_four_files_of_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan");
    let status = flathand()
        .args(["plan", &hands("planar_disc.toml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let trajectory = header(&out.join("trajectory.csv"));
    let contract = planar_disc_contract();
    assert_eq!(&trajectory[..contract.len()], &contract[..]);
    assert_eq!(
        header(&out.join("torques.csv")),
        ["t", "tau1_1", "tau1_2", "tau2_1", "tau2_2"]
    );
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 1001);
    for row in &rows {
        let fields: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(fields.len(), trajectory.len());
        assert!(fields.iter().all(|v| v.is_finite()));
    }
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["structure"], "planar_disc");
    // defaults are filled in: the inertia of a uniform disc, m R²/2
    let inertia = plan["object"]["inertia"].as_f64().unwrap();
    assert!((inertia - 0.5 * 0.2 * 0.05 * 0.05).abs() < 1e-18);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["passed"], true);
    assert_eq!(report["contact_forces"].as_array().unwrap().len(), 2);
    assert!(report["contact_forces"][0]["min_normal_force"].is_number());
    let stdout = String::from_utf8(status.stdout).unwrap();
    assert!(stdout.contains("newton_euler_force") && stdout.contains("min f·n"));
}

#[test]
fn without_arguments_the_default_hand_goes_to_out() {
    let dir = tempfile::tempdir().unwrap();
    let status = flathand().current_dir(dir.path()).output().unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    for file in ["trajectory.csv", "torques.csv", "plan.json", "report.json"] {
        assert!(dir.path().join("out").join(file).is_file(), "{file}");
    }
    // Example 6 with minimum-norm forces: finger 3 pulls, so no friction coefficient holds it and
    // its ratio is null (JSON has no infinity); the other two push with a finite ratio
    let text = std::fs::read_to_string(dir.path().join("out").join("report.json")).unwrap();
    let report: serde_json::Value = serde_json::from_str(&text).unwrap();
    let contacts = report["contact_forces"].as_array().unwrap();
    assert_eq!(contacts.len(), 3);
    for (i, contact) in contacts.iter().enumerate() {
        let pushes = contact["pushes_everywhere"].as_bool().unwrap();
        assert_eq!(pushes, i != 2, "contact {}", i + 1);
        assert_eq!(contact["max_tangential_ratio"].is_null(), !pushes);
        assert!(contact["min_normal_force"].as_f64().unwrap() > 0.0 || !pushes);
    }
}

#[test]
fn bad_input_exits_with_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(hands("planar_disc.toml")).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("radius = 0.05", "radius = -0.05")).unwrap();
    let out = dir.path().join("out");
    let result = flathand()
        .arg("plan")
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("object.radius") && stderr.contains("bad.toml"),
        "{stderr}"
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "no stray files"
    );
}

#[test]
fn a_missing_file_and_a_bad_output_path_exit_with_2() {
    let result = flathand().args(["plan", "no/such.toml"]).output().unwrap();
    assert_eq!(result.status.code(), Some(2));
    // an output path under a regular file (missing parents are created, but not through a file)
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("file"), "x").unwrap();
    let out = dir.path().join("file").join("out");
    let result = flathand()
        .args(["plan", &hands("planar_disc.toml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert_eq!(std::fs::read(dir.path().join("file")).unwrap(), b"x");
}

#[test]
fn every_hand_file_plans() {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/hands")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            let expect_failure = name.contains("infeasible");
            let result = flathand()
                .arg("plan")
                .arg(&path)
                .arg("--out")
                .arg(dir.path().join(&name))
                .output()
                .unwrap();
            assert_eq!(
                result.status.success(),
                !expect_failure,
                "{name}: {}",
                String::from_utf8_lossy(&result.stderr)
            );
        }
    }
}
