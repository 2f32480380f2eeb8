//! The verification harness every structure's tests call: plan a hand, verify it with the structure's
//! own checks, and assert the physics figures that every structure must report.
#![allow(dead_code)]

use flathand::plan::Structure;
use flathand::{structures, Hand, Plan, Report};

/// Checks every dynamic structure must report, with the tolerance the tests demand of them.
pub const DYNAMIC_CHECKS: &[(&str, f64)] = &[
    ("newton_euler_force", 1e-9),
    ("newton_euler_moment", 1e-9),
    ("rolling_tangential", 1e-9),
    ("contact_normal_velocity", 1e-9),
    ("joint_torques", 1e-9),
    ("boundary", 1e-12),
    ("derivatives", 1e-7),
];

/// Checks every kinematic structure (no forces) must report, with the tolerance the tests demand.
pub const KINEMATIC_CHECKS: &[(&str, f64)] = &[
    ("rolling_tangential", 1e-9),
    ("contact_normal_velocity", 1e-9),
    ("reintegration", 1e-9),
    ("boundary", 1e-12),
    ("derivatives", 1e-7),
];

/// Parses a hand from TOML text (panics with the error message if it is refused).
pub fn hand(text: &str) -> Hand {
    Hand::from_toml_str(text, "<test>").unwrap_or_else(|e| panic!("hand refused: {e}"))
}

/// Reads a hand file of the repository's `hands/` directory.
pub fn hand_file(name: &str) -> Hand {
    let path = format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"));
    Hand::from_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Plans and verifies a hand with its structure; returns the plan and the report.
pub fn plan_and_report(hand: &Hand) -> (Box<dyn Structure>, Plan, Report) {
    let structure = structures::build(hand).unwrap_or_else(|e| panic!("build: {e}"));
    let plan = structure.plan().unwrap_or_else(|e| panic!("plan: {e}"));
    let report = structure
        .verify(&plan)
        .unwrap_or_else(|e| panic!("verify: {e}"));
    (structure, plan, report)
}

/// Asserts that the report has every named check and that each meets the given tolerance, and that
/// the report as a whole passed.
pub fn assert_checks(report: &Report, required: &[(&str, f64)]) {
    for (name, tolerance) in required {
        let check = report
            .check(name)
            .unwrap_or_else(|| panic!("the report has no check `{name}`"));
        assert!(
            check.relative <= *tolerance,
            "{name}: {:.3e} > {tolerance:.0e} at t = {}",
            check.relative,
            check.at_time
        );
    }
    assert!(report.passed, "report failed: {:#?}", report.checks);
}

/// Asserts that a check exists and fails.
pub fn assert_fails(report: &Report, name: &str) {
    let check = report
        .check(name)
        .unwrap_or_else(|| panic!("the report has no check `{name}`"));
    assert!(
        !check.passed,
        "{name} should fail but is {:.3e} ≤ {:.0e}",
        check.relative, check.tolerance
    );
    assert!(!report.passed);
}

/// A copy of a plan with one column transformed (to show that the checks catch a wrong sign).
pub fn with_column(plan: &Plan, name: &str, f: impl Fn(f64) -> f64) -> Plan {
    let table = &plan.trajectory;
    let j = table
        .index(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let mut mutated = flathand::Table::with_capacity(table.names().to_vec(), table.rows());
    for i in 0..table.rows() {
        let mut row = table.row(i).to_vec();
        row[j] = f(row[j]);
        mutated.push_row(&row);
    }
    Plan {
        trajectory: mutated,
        ..plan.clone()
    }
}

/// The normalised time τ where the rest-to-rest profile (70) of κ = 4,
/// s(τ) = τ⁵(126 − 420τ + 540τ² − 315τ³ + 70τ⁴), reaches `value` in [0, 1] (bisection: s
/// increases), computed from the paper's polynomial rather than the planner's.
pub fn profile_inverse(value: f64) -> f64 {
    let s = |t: f64| t.powi(5) * (126.0 + t * (-420.0 + t * (540.0 + t * (-315.0 + t * 70.0))));
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if s(mid) < value {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Columns of a plan's table by name, for tests (a missing column fails the test).
pub trait ByName {
    /// The column `name`.
    fn expect(&self, name: &str) -> Vec<f64>;
    /// The `t` column.
    fn times(&self) -> Vec<f64> {
        self.expect("t")
    }
}

impl ByName for flathand::Table {
    fn expect(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .unwrap_or_else(|| panic!("the plan has no column `{name}`"))
    }
}

/// `Plan::at` at every sample time is that row of the table, bit for bit in every column.
pub fn assert_at_samples_is_the_table(name: &str, plan: &Plan) {
    let table = &plan.trajectory;
    let evaluator = plan.evaluator().unwrap();
    for k in 0..table.rows() {
        let row = evaluator.at(table.row(k)[0]).unwrap();
        for (j, (a, b)) in row.iter().zip(table.row(k)).enumerate() {
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{name} {} at row {k}",
                table.names()[j]
            );
        }
    }
}

/// `Plan::at` refuses a time outside [t_I, t_F] (1 ms before and after, ±∞) with
/// `Error::OutsidePlan`, exit code 2, and a NaN time.
pub fn assert_refused_outside_the_plan(name: &str, plan: &Plan) {
    let motion = plan.hand.motion();
    let (start, end) = (motion.start_time, motion.end_time());
    for outside in [end + 1e-3, start - 1e-3, f64::INFINITY, f64::NEG_INFINITY] {
        let error = plan.at(outside).unwrap_err();
        assert!(
            matches!(error, flathand::Error::OutsidePlan { .. }),
            "{name}: {error}"
        );
        assert_eq!(error.exit_code(), 2);
    }
    assert!(plan.at(f64::NAN).is_err());
}
