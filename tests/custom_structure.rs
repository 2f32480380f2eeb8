//! The structure defined outside the crate in `examples/custom_structure.rs` (a cylinder rolling
//! between two plates) plans, passes the library's checks, is written in the output contract and
//! re-verifies from disk through `verify_dir_with`; a flipped force fails Newton–Euler (issue 21,
//! item 9).

#[allow(dead_code)]
#[path = "../examples/custom_structure.rs"]
mod custom_structure;

#[test]
fn a_structure_defined_outside_the_crate_plans_writes_and_verifies_from_disk() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cylinder");
    let (report, flipped) = custom_structure::run(&out).unwrap();
    assert!(report.passed, "{report:?}");
    for name in [
        "newton_euler_force",
        "newton_euler_moment",
        "rolling_tangential",
        "contact_normal_velocity",
        "work_energy",
        "reintegration",
        "boundary",
        "derivatives",
        "sample_times",
    ] {
        let check = report
            .check(name)
            .unwrap_or_else(|| panic!("no check {name}"));
        assert!(check.relative <= check.tolerance, "{check}");
    }
    for file in [
        "trajectory.csv",
        "plan.json",
        "report.json",
        ".flathand-plan.json",
    ] {
        assert!(out.join(file).is_file(), "{file} written");
    }
    assert!(
        !out.join("torques.csv").exists(),
        "no torque columns, no torques.csv"
    );
    assert!(!flipped.passed);
    assert!(!flipped.check("newton_euler_force").unwrap().passed);
    assert!(!flipped.check("newton_euler_moment").unwrap().passed);
    // plan.json names the structure, and verify_dir_with refuses a plan of another structure
    let text = std::fs::read_to_string(out.join("plan.json")).unwrap();
    assert!(text.contains("\"structure\": \"cylinder_between_plates\""));
    std::fs::write(
        out.join("plan.json"),
        text.replace("cylinder_between_plates", "planar_disc"),
    )
    .unwrap();
    let error = flathand::verify_dir_with::<custom_structure::CylinderBetweenPlates>(
        &out,
        &Default::default(),
    )
    .unwrap_err();
    assert_eq!(error.exit_code(), 2);
    assert!(error.to_string().contains("planar_disc"), "{error}");
}
