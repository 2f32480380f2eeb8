//! Every shipped hand plans and verifies on coarse sample grids too: the checks that read the
//! exported table (derivative consistency by finite differences, quadrature against
//! re-integration) must not refuse a correct plan because the grid is coarse, and the planners'
//! integral variables must stay accurate there (the Hermite quadrature subdivides coarse grids).

mod common;

use common::{hand, plan_and_report};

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
        for samples in [9, 11, 21, 51] {
            let coarse = text
                .lines()
                .map(|line| {
                    if line.trim_start().starts_with("samples") {
                        format!("samples = {samples}")
                    } else {
                        line.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            let (_, plan, report) = plan_and_report(&hand(&coarse));
            assert_eq!(plan.trajectory.rows(), samples, "{name}");
            let failed: Vec<_> = report
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| {
                    format!(
                        "{} = {:.3e} (tolerance {:.0e})",
                        c.name, c.relative, c.tolerance
                    )
                })
                .collect();
            assert!(report.passed, "{name} with {samples} samples: {failed:?}");
            if let Some(q) = report.check("quadrature") {
                assert!(
                    q.relative <= 1e-12,
                    "{name}, {samples} samples: {}",
                    q.relative
                );
            }
        }
    }
}
