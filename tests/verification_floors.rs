//! Verification that refuses only wrong plans (issue 16, item 2): rounding noise of a constant
//! column passes, the checks do not depend on the start time, and a wrong derivative still fails.

mod common;

use common::{assert_fails, hand, plan_and_report, with_column, ByName};

fn shipped(name: &str) -> String {
    std::fs::read_to_string(format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Example 6's grasp, lifted 5 cm and turned 45° about z in 2 s with the contacts kept: finger 3's
/// q3_2 and q3_3 stay constant, and their `_dot`, `_ddot` columns are rounding noise (≈ 1e-17).
/// The derivative check judged that noise against its own size and refused the plan (figure 1.0 at
/// t = 0.83 s); with the scale floored by the column's own magnitude over the duration it passes.
#[test]
fn constant_columns_with_rounding_noise_pass() {
    let text = shipped("special_hand.toml")
        .replace("duration = 1.0 ", "duration = 2.0 ")
        .replace(
            "position = [0.15, 0.15, 0.2]",
            "position = [0.1, 0.1, 0.15]",
        )
        .replace(
            "orientation = [\"pi/6\", \"pi/8\", \"-pi/8\"]",
            "orientation = [\"pi/4\", 0.0, 0.0]",
        )
        .replace(
            "contacts = [[\"7pi/6\", \"-pi/2\"], [\"11pi/6\", \"-pi/4\"], [\"pi/2\", \"-pi/4\"]]",
            "contacts = [[\"7pi/6\", \"-pi/4\"], [\"11pi/6\", \"-pi/4\"], [\"pi/2\", \"-pi/4\"]]",
        );
    let (structure, plan, report) = plan_and_report(&hand(&text));
    let q = plan.trajectory.expect("q3_2");
    assert!(
        q.iter().all(|v| (v - q[0]).abs() < 1e-12),
        "the reproducer keeps q3_2 constant"
    );
    let check = report.check("derivatives").unwrap();
    assert!(check.passed, "{check}");
    // a genuinely wrong derivative of a moving column still fails
    let largest = plan
        .trajectory
        .expect("z_o_dot")
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    for wrong in [
        with_column(&plan, "z_o_dot", |v| 1.01 * v),
        with_column(&plan, "q1_1_dot", |v| v + 1e-4 * largest),
    ] {
        assert_fails(&structure.verify(&wrong).unwrap(), "derivatives");
    }
}

/// Every shipped hand plans and verifies at start times 10⁴, 10⁶ and 1.7·10⁹ s (a Unix time) with
/// the figures of the plan at 0: the checks measure time from the first sample.
#[test]
fn the_checks_do_not_depend_on_the_start_time() {
    for name in [
        "planar_disc.toml",
        "sphere_plane.toml",
        "sphere_plane_three_inputs.toml",
        "sphere_three_planes.toml",
        "special_hand.toml",
    ] {
        let text = shipped(name);
        let (_, _, reference) = plan_and_report(&hand(&text));
        for start in ["1e4", "1e6", "1.7e9"] {
            let shifted = text.replacen("duration", &format!("start_time = {start}\nduration"), 1);
            let (_, plan, report) = plan_and_report(&hand(&shifted));
            assert!(plan.trajectory.times()[0] >= 1e4);
            let failed: Vec<String> = report
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| c.to_string())
                .collect();
            assert!(failed.is_empty(), "{name} at {start} s: {failed:?}");
            for check in ["reintegration", "rolling_tangential"] {
                let (a, b) = (
                    report.check(check).unwrap().relative,
                    reference.check(check).unwrap().relative,
                );
                // the start time moves the figures by rounding only (the sample times are
                // rounded to the resolution of t), never towards the tolerance
                assert!(
                    a <= 1e-10 && a <= 1e4 * b.max(1e-16),
                    "{name} {start} {check}: {a:e} vs {b:e}"
                );
            }
        }
    }
}

/// A failed check names its column and time.
#[test]
fn a_failure_names_the_column_and_the_time() {
    let (structure, plan, _) = plan_and_report(&hand(&shipped("sphere_three_planes.toml")));
    let report = structure
        .verify(&with_column(&plan, "theta_dot", |v| 1.01 * v))
        .unwrap();
    let check = report.check("derivatives").unwrap();
    assert!(!check.passed);
    assert_eq!(check.at_column.as_deref(), Some("theta_dot"), "{check}");
    let line = check.to_string();
    assert!(
        line.contains("theta_dot") && line.contains("at t = "),
        "{line}"
    );
    let error = report.ensure_passed().unwrap_err().to_string();
    assert!(error.contains("at t = "), "{error}");
}
