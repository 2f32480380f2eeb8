//! Contact forces inside friction cones (Clarabel): feasible grasps verify with every force in its
//! cone, infeasible ones are refused naming the time and the finger, and minimum-norm plans are
//! unchanged.

mod common;

use common::*;
use flathand::forces::{distribute_with, Execution, ForceSamples};
use flathand::{Error, Hand};

fn text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn side_grasp_verifies_inside_the_cones() {
    let (_, plan, report) = plan_and_report(&hand_file("planar_disc_friction.toml"));
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(
        &report,
        &[("friction_cone", 1e-7), ("min_normal_force", 1e-7)],
    );
    // every force pushes at least f_min and stays in its cone, sample by sample
    let (mu, f_min) = (0.8, 1.0);
    let table = &plan.trajectory;
    for i in 1..=2 {
        let fx = table.expect(&format!("f{i}_x"));
        let fz = table.expect(&format!("f{i}_z"));
        let nx = table.expect(&format!("n{i}_x"));
        let nz = table.expect(&format!("n{i}_z"));
        for k in 0..table.rows() {
            let normal = fx[k] * nx[k] + fz[k] * nz[k];
            let tangential = -fx[k] * nz[k] + fz[k] * nx[k];
            assert!(normal >= f_min - 1e-7, "f{i}·n = {normal} at row {k}");
            assert!(
                tangential.abs() <= mu * normal + 1e-7,
                "outside the cone at row {k}"
            );
        }
    }
    let counts = report.force_solver.as_ref().unwrap();
    assert_eq!(counts.method, "friction_cone");
    assert_eq!(counts.solved + counts.almost_solved, 1001);
}

/// The same grasp with minimum-norm forces: no squeeze, so the normal forces nearly vanish while the
/// weight hangs on tangential force — the friction the plan needs is far above any real μ.
#[test]
fn min_norm_side_grasp_would_slide() {
    let t = text("planar_disc_friction.toml");
    let start = t.find("[forces]").unwrap();
    let min_norm = format!("{}[forces]\nmethod = \"min_norm\"\n", &t[..start]);
    let (_, _, report) = plan_and_report(&Hand::from_toml_str(&min_norm, "<test>").unwrap());
    assert_checks(&report, DYNAMIC_CHECKS);
    assert!(report.check("friction_cone").is_none());
    let needed = report
        .contact_forces
        .iter()
        .map(|c| c.max_tangential_ratio)
        .fold(0.0, f64::max);
    assert!(needed > 5.0, "min-norm side grasp needs μ = {needed}");
}

#[test]
fn too_little_friction_names_the_time_and_the_finger() {
    let hand = hand_file("planar_disc_infeasible.toml");
    let structure = flathand::structures::build(&hand).unwrap();
    match structure.plan() {
        Err(Error::Infeasible {
            time,
            contact,
            reason,
        }) => {
            assert!(time > 0.3 && time < 0.7, "t = {time}");
            assert_eq!(contact, 1);
            assert!(
                reason.contains("μ = 0.3") && reason.contains("finger 1"),
                "{reason}"
            );
        }
        other => panic!("expected an infeasibility error, got {other:?}"),
    }
    // with enough friction the same plan holds
    let held = text("planar_disc_infeasible.toml").replace("friction = 0.3", "friction = 0.9");
    let (_, _, report) = plan_and_report(&Hand::from_toml_str(&held, "<test>").unwrap());
    assert_checks(
        &report,
        &[("friction_cone", 1e-7), ("newton_euler_force", 1e-9)],
    );
}

#[test]
fn every_infeasible_interval_can_be_listed() {
    let all = text("planar_disc_infeasible.toml").replace(
        "friction = 0.3",
        "friction = 0.3\nreport_all_infeasible = true",
    );
    let hand = Hand::from_toml_str(&all, "<test>").unwrap();
    let error = flathand::structures::build(&hand)
        .unwrap()
        .plan()
        .unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("infeasible on [") && message.contains("(finger 1)"),
        "{message}"
    );
    assert_eq!(error.exit_code(), 2);
}

#[test]
fn bad_friction_settings_are_refused() {
    let t = text("planar_disc_friction.toml");
    for (from, to, field) in [
        ("friction = 0.8", "friction = -0.1", "forces.friction"),
        (
            "min_normal_force = 1.0",
            "min_normal_force = -1.0",
            "forces.min_normal_force",
        ),
        (
            "# weights = [1.0, 1.0]",
            "weights = [1.0]",
            "forces.weights",
        ),
        (
            "# weights = [1.0, 1.0]",
            "weights = [1.0, 0.0]",
            "forces.weights[1]",
        ),
        (
            "# reference = [[0.0, 0.0], [0.0, 0.0]]",
            "reference = [[0.0, 0.0], [0.0]]",
            "forces.reference[1]",
        ),
    ] {
        assert!(t.contains(from), "{from}");
        let error = Hand::from_toml_str(&t.replace(from, to), "<test>").unwrap_err();
        assert!(error.to_string().contains(field), "{field}: {error}");
    }
}

/// Fresh solvers, reused solvers, serial and parallel execution give the same forces (to the
/// solver's tolerance), and the parallel result does not depend on the thread count (fixed chunks).
#[test]
fn execution_strategies_agree() {
    let hand = hand_file("planar_disc_friction.toml");
    let method = hand.force_method().unwrap();
    // a small set of problems: the disc at rest with the side grasp, under growing loads
    let mut samples = ForceSamples::<3, 2>::with_capacity(2, 200);
    for k in 0..200 {
        let r = [
            nalgebra::Vector2::new(-0.05, 0.0),
            nalgebra::Vector2::new(0.05, 0.0),
        ];
        samples.times.push(k as f64);
        samples
            .blocks
            .extend(r.iter().map(flathand::forces::planar_block));
        samples.normals.extend([
            nalgebra::Vector2::new(1.0, 0.0),
            nalgebra::Vector2::new(-1.0, 0.0),
        ]);
        samples.wrenches.push(nalgebra::Vector3::new(
            0.01 * k as f64,
            1.962,
            1e-4 * k as f64,
        ));
    }
    let run = |reuse_solver, parallel| {
        distribute_with(
            method,
            &samples,
            Execution {
                reuse_solver,
                parallel,
                fast: false,
            },
        )
        .unwrap()
        .0
    };
    let reference = run(false, false);
    for (reuse, parallel) in [(true, false), (true, true), (false, true)] {
        let forces = run(reuse, parallel);
        for (a, b) in reference.iter().zip(&forces) {
            assert!((a - b).norm() < 1e-6, "{a} vs {b}");
        }
    }
    assert_eq!(run(true, true), run(true, false));
}

/// Example 6 under friction cones: every finger pushes at least f_min inside its cone (finger 3, on
/// top of the ball, pulls with minimum-norm forces), and Newton–Euler holds to 1e-9.
#[test]
fn example_6_inside_friction_cones() {
    let (_, plan, report) = plan_and_report(&hand_file("special_hand_friction.toml"));
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(
        &report,
        &[("friction_cone", 1e-7), ("min_normal_force", 1e-7)],
    );
    let (mu, f_min) = (0.5, 0.5);
    let table = &plan.trajectory;
    for i in 1..=3 {
        let f = ["x", "y", "z"].map(|c| table.expect(&format!("f{i}_{c}")));
        let n = ["x", "y", "z"].map(|c| table.expect(&format!("n{i}_{c}")));
        for k in 0..table.rows() {
            let fv = nalgebra::Vector3::new(f[0][k], f[1][k], f[2][k]);
            let nv = nalgebra::Vector3::new(n[0][k], n[1][k], n[2][k]);
            let normal = fv.dot(&nv);
            let tangential = (fv - normal * nv).norm();
            assert!(
                normal >= f_min - 1e-7,
                "finger {i}: f·n = {normal} at row {k}"
            );
            assert!(
                tangential <= mu * normal + 1e-7,
                "finger {i} outside its cone at row {k}"
            );
        }
    }
    assert!(report.contact_forces.iter().all(|c| c.pushes_everywhere));
    // the minimum-norm plan of the same hand pulls with finger 3 (docs/output-contract.md, misprint 9)
    let (_, _, min_norm) = plan_and_report(&hand_file("special_hand.toml"));
    assert!(!min_norm.contact_forces[2].pushes_everywhere);
}
