//! Every shipped hand plans and verifies on coarse sample grids too: the checks that read the
//! exported table (derivative consistency by finite differences, quadrature against
//! re-integration) must not refuse a correct plan because the grid is coarse, the planners'
//! integral variables must stay accurate there (the Hermite quadrature subdivides coarse grids),
//! and a wrong derivative must still fail where the grid resolves the motion.

mod common;

use common::{assert_fails, hand, plan_and_report, with_column, ByName};

/// The hand file's text with `samples = n`.
fn with_samples(text: &str, samples: usize) -> String {
    text.lines()
        .map(|line| {
            if line.trim_start().starts_with("samples") {
                format!("samples = {samples}")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_hand_verifies_on_coarse_grids() {
    let directory = format!("{}/hands", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<_> = std::fs::read_dir(&directory)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml") && !n.contains("infeasible"))
        .collect();
    names.sort();
    assert!(
        names.len() >= 8,
        "the hands directory lost files: {names:?}"
    );
    for name in &names {
        let text = std::fs::read_to_string(format!("{directory}/{name}")).unwrap();
        let (_, fine, _) = plan_and_report(&hand(&with_samples(&text, 1001)));
        for samples in [9, 11, 21, 51] {
            let coarse = hand(&with_samples(&text, samples));
            if name == "sphere_plane_full.toml" {
                // the rolls to a full goal refuse a grid that cannot resolve them, naming the
                // samples they need (docs/spheres.md, "The full configuration")
                let error = flathand::structures::build(&coarse).err().expect("refused");
                assert_eq!(error.exit_code(), 2);
                assert!(error.to_string().contains("motion.samples"), "{error}");
                continue;
            }
            let (_, plan, report) = plan_and_report(&coarse);
            assert_eq!(plan.trajectory.rows(), samples, "{name}");
            let failed: Vec<_> = report
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| format!("{} = {:.3e}", c.name, c.relative))
                .collect();
            assert!(report.passed, "{name} with {samples} samples: {failed:?}");
            // the integral variables at the goal agree with the 1001-sample plan's: the
            // quadrature is subdivided on coarse grids, not coarsened
            for column in ["x_c", "y_c", "y_c1", "z_c1", "z_c2"] {
                let (Some(coarse), Some(reference)) = (
                    plan.trajectory.column(column),
                    fine.trajectory.column(column),
                ) else {
                    continue;
                };
                let (a, b) = (coarse[samples - 1], reference[reference.len() - 1]);
                assert!(
                    (a - b).abs() <= 1e-14 + 1e-12 * b.abs(),
                    "{name}, {samples} samples, {column} at the goal: {a} vs {b}"
                );
            }
        }
    }
}

/// Where the grid resolves the motion the derivative check still catches a wrong derivative:
/// with 51 samples a halved rate fails, and so does a rate shifted by a tenth of its largest value.
#[test]
fn a_wrong_derivative_fails_on_a_coarse_grid_that_resolves_it() {
    let path = format!(
        "{}/hands/sphere_three_planes.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = with_samples(&std::fs::read_to_string(path).unwrap(), 51);
    let (structure, plan, report) = plan_and_report(&hand(&text));
    assert!(report.passed);
    let largest = plan
        .trajectory
        .expect("x_o_dot")
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    for wrong in [
        with_column(&plan, "x_o_dot", |v| 0.5 * v),
        with_column(&plan, "x_o_dot", |v| v + 0.1 * largest),
    ] {
        assert_fails(&structure.verify(&wrong).unwrap(), "derivatives");
    }
}
