//! The sphere on a plane (Example 1, Propositions 3 and 4, Section 4.2 of seed 003): the paper's
//! two-input case, the three-input flat planner reaching a five-dimensional state, the flat output's
//! round trip, the errors, and mutations that the named checks must catch.

mod common;

use common::*;
use flathand::structures::sphere_plane::{
    flat_output, flat_output_derivatives, state_from_flat_output, SpherePlane, SpherePlaneEnds,
    SpherePlanePlanner,
};
use flathand::{Error, Hand, Structure};
use nalgebra::{Matrix4, Vector3, Vector4};
use std::f64::consts::{FRAC_PI_2, PI};

fn text(name: &str) -> String {
    std::fs::read_to_string(format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn refused(text: &str) -> Error {
    match Hand::from_toml_str(text, "<test>") {
        Err(e) => e,
        Ok(hand) => match flathand::structures::build(&hand) {
            Err(e) => e,
            Ok(s) => s.plan().expect_err("the plan should be refused"),
        },
    }
}

fn value(plan: &flathand::Plan, row: usize, name: &str) -> f64 {
    let t = &plan.trajectory;
    t.row(row)[t.index(name).unwrap()]
}

#[test]
fn paper_case_verifies() {
    let (_, plan, report) = plan_and_report(&hand_file("sphere_plane.toml"));
    assert_eq!(plan.trajectory.rows(), 1001);
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(
        &report,
        &[
            ("quadrature", 1e-12),
            ("pivoting", 1e-12),
            ("angular_velocity", 1e-12),
        ],
    );
    // the contract of docs/output-contract.md, in its order; no u3 without a pivoting input
    let contract = [
        "t",
        "phi",
        "theta",
        "psi",
        "phi_dot",
        "theta_dot",
        "psi_dot",
        "x_c",
        "y_c",
        "u1",
        "u2",
        "omega_x",
        "omega_y",
        "omega_z",
    ];
    assert_eq!(&plan.trajectory.names()[..contract.len()], &contract);
    assert!(plan.trajectory.index("u3").is_none());
}

/// Section 4.2, Figure 9 (seed 003): (φ, θ, ψ) from (π/3, π/4, 0) to (π/4, 0, π/3) in 10 s, with ψ
/// a cubic in θ satisfying ψ''(θ_F) = 0 and the non-pivoting constraint (12) along the way.
#[test]
fn paper_case_is_the_section_4_2_construction() {
    let (_, plan, _) = plan_and_report(&hand_file("sphere_plane.toml"));
    let last = plan.trajectory.rows() - 1;
    // boundary values of Figure 9
    for (name, start, goal) in [
        ("phi", PI / 3.0, PI / 4.0),
        ("theta", PI / 4.0, 0.0),
        ("psi", 0.0, PI / 3.0),
    ] {
        assert!((value(&plan, 0, name) - start).abs() < 1e-15, "{name}");
        assert!((value(&plan, last, name) - goal).abs() < 1e-14, "{name}");
    }
    // ψ lies on one cubic in θ: fit it through four samples, check every other sample
    let theta = plan.trajectory.expect("theta");
    let psi = plan.trajectory.expect("psi");
    let pick = [100, 300, 600, 900];
    let vandermonde = Matrix4::from_fn(|i, j| theta[pick[i]].powi(j as i32));
    let a = vandermonde
        .lu()
        .solve(&Vector4::from_fn(|i, _| psi[pick[i]]))
        .unwrap();
    for k in (0..theta.len()).step_by(50) {
        let cubic = a[0] + theta[k] * (a[1] + theta[k] * (a[2] + theta[k] * a[3]));
        assert!((cubic - psi[k]).abs() < 1e-9, "sample {k}");
    }
    // ψ''(θ_F) = 2 a2 + 6 a3 θ_F = 0 with θ_F = 0
    assert!(a[2].abs() < 1e-8, "a2 = {}", a[2]);
    // no pivoting: φ̇ = ψ̇ sin θ (12)
    let phi_dot = plan.trajectory.expect("phi_dot");
    let psi_dot = plan.trajectory.expect("psi_dot");
    for k in 0..theta.len() {
        assert!((phi_dot[k] - psi_dot[k] * theta[k].sin()).abs() < 1e-15);
    }
    // the contact point moved (it is the result of the quadrature, Remark 6)
    assert!(value(&plan, last, "x_c").abs() + value(&plan, last, "y_c").abs() > 1e-3);
}

#[test]
fn equal_start_and_goal_pitch_is_refused() {
    let t = text("sphere_plane.toml").replace("theta = 0.0", "theta = \"pi/4\"");
    let e = refused(&t);
    let message = e.to_string();
    assert!(
        message.contains("goal.theta") && message.contains("θ must change"),
        "{message}"
    );
}

#[test]
fn a_half_prescribed_final_contact_is_refused() {
    // no_pivoting reaches a final contact point given in full (tests/sphere_plane_full.rs)
    let t = text("sphere_plane.toml").replace("psi = \"pi/3\"", "psi = \"pi/3\"\nx_c = 0.01");
    assert!(refused(&t).to_string().contains("goal.y_c"));
}

#[test]
fn a_pitch_outside_the_rpy_chart_is_refused() {
    let t = text("sphere_plane.toml").replace("theta = \"pi/4\"", "theta = \"pi/2\"");
    assert!(refused(&t).to_string().contains("start.theta"));
}

/// The refusal of a plan, which must be a singular set met between two samples (exit code 2, one
/// line): its time, quantity and value.
fn singular_set(text: &str) -> (f64, String, f64) {
    match refused(text) {
        ref e @ Error::SingularSet {
            time,
            finger,
            ref quantity,
            value,
            ..
        } => {
            assert_eq!((e.exit_code(), finger), (2, 0));
            assert!(!e.to_string().contains('\n'), "{e}");
            (time, quantity.clone(), value)
        }
        other => panic!("expected a singular set between samples, got {other}"),
    }
}

/// `text` with `samples = n`.
fn with_samples(text: &str, n: usize) -> String {
    text.replace("samples = 1001", &format!("samples = {n}"))
}

/// Both boundary pitches are inside the chart but on either side of π/2, θ from 1.4 to 1.8 in 10 s:
/// θ = 1.4 + 0.4 s(t) passes π/2 between two samples. Before: `Error::Singular` at the sample after
/// the crossing (a time of the grid). Now `Error::SingularSet` naming cos θ at the time where
/// s(τ) = (π/2 − 1.4)/0.4 (computed here from (70)), to 1e-9 s, whatever the sample grid.
#[test]
fn a_plan_through_gimbal_lock_is_refused_at_the_crossing_time() {
    let crossing = 10.0 * profile_inverse((FRAC_PI_2 - 1.4) / 0.4);
    for planner in ["no_pivoting", "rest_to_rest"] {
        let t = text("sphere_plane.toml")
            .replace("\"no_pivoting\"", &format!("\"{planner}\""))
            .replace("theta = \"pi/4\"", "theta = 1.4")
            .replace("theta = 0.0", "theta = 1.8");
        let (time, quantity, value) = singular_set(&t);
        assert_eq!(quantity, "cos θ");
        assert!(value.abs() < 1e-15, "{value}");
        assert!(
            (time - crossing).abs() < 1e-9,
            "{planner}: {time} against {crossing}"
        );
        let (coarse, _, _) = singular_set(&with_samples(&t, 101));
        assert!(
            (coarse - time).abs() < 1e-12,
            "{planner}: {coarse} against {time}"
        );
        // strictly between two samples of either grid
        assert!(((time - 4.7) / 0.01).fract().abs() > 1e-6 && ((time / 0.1).fract()) > 1e-6);
    }
}

/// The same through the command line: exit code 2, one line naming cos θ and the time, no plan
/// directory written.
#[test]
fn the_command_line_exits_2_on_a_pitch_through_half_pi() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("through.toml");
    let t = text("sphere_plane.toml")
        .replace("theta = \"pi/4\"", "theta = 1.4")
        .replace("theta = 0.0", "theta = 1.8");
    std::fs::write(&file, t).unwrap();
    let out = dir.path().join("plan");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_flathand"))
        .arg("plan")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("cos θ") && stderr.contains("t = 4.7019"),
        "{stderr}"
    );
    assert!(!out.exists());
}

/// A pitch that overshoots π/2 on a Hermite path of the flat planner (not monotone: the crossing
/// is not known in advance) is refused at the time where θ = π/2, found between two samples
/// independently of the grid; the samples around it are inside the chart. Before: `Error::Singular`
/// at the sample after the crossing.
#[test]
fn a_flat_plan_through_gimbal_lock_is_refused_at_the_crossing_time() {
    // h(t) = cos θ (cos φ, sin φ) runs on a circle through the origin (curvature ≠ 0, away from
    // the flat output's singular set) while θ passes π/2.
    let t = text("sphere_plane_three_inputs.toml")
        .replace("phi = 0.0", "phi = 1.3")
        .replace("theta = 0.1", "theta = 1.3277")
        .replace("rates = [0.3, 0.1, 0.2]", "rates = [0.15, 0.134, 0.0]")
        .replace("phi = 1.0", "phi = 1.85")
        .replace("theta = 0.3", "theta = 1.821")
        .replace("rates = [0.25, -0.05, 0.1]", "rates = [0.15, 0.134, 0.0]");
    let (time, quantity, _) = singular_set(&t);
    assert_eq!(quantity, "cos θ");
    for n in [101, 1003] {
        let (other, _, _) = singular_set(&with_samples(&t, n));
        assert!(
            (other - time).abs() < 1e-12,
            "{n} samples: {other} against {time}"
        );
    }
    let Hand::SpherePlane(h) = hand(&t) else {
        panic!("a sphere on a plane")
    };
    let structure = SpherePlane::new(&h).unwrap();
    let theta = |t: f64| structure.kinematics(t).angles[1];
    assert!((theta(time) - FRAC_PI_2).abs() < 1e-12, "{}", theta(time));
    assert!((theta(time - 1e-6) - FRAC_PI_2) * (theta(time + 1e-6) - FRAC_PI_2) < 0.0);
    let step = 4.0 / 1000.0;
    let before = (time / step).floor() * step;
    assert!(theta(before).cos() > 1e-5 && theta(before + step).cos() < -1e-5);
}

#[test]
fn rest_is_on_the_singular_set_of_the_flat_output() {
    let t = text("sphere_plane_three_inputs.toml")
        .replace("rates = [0.3, 0.1, 0.2]", "rates = [0.0, 0.0, 0.0]");
    match refused(&t) {
        Error::Singular { time, reason } => {
            assert_eq!(time, 0.0);
            assert!(reason.contains("(58)"), "{reason}");
        }
        other => panic!("expected the flat output's singular set, got {other}"),
    }
}

/// φ̇ > 0 at the start and φ̇ < 0 at the goal: with θ small the determinant of (58)/(60) is
/// ≈ φ̇ (φ̇² + θ̇²), so the plan must cross the singular set somewhere inside. Before:
/// `Error::Singular` at the sample after the crossing. Now `Error::SingularSet` naming pb − qa at
/// its root, the same for every grid; the determinant recomputed here from the planned rates —
/// p, q by their definition in (58), (ṗ, q̇) by central differences — changes sign there.
#[test]
fn a_plan_across_the_singular_set_is_refused_at_the_crossing_time() {
    let t = text("sphere_plane_three_inputs.toml")
        .replace("rates = [0.25, -0.05, 0.1]", "rates = [-0.25, -0.05, 0.1]");
    let (time, quantity, value) = singular_set(&t);
    assert_eq!(quantity, "pb − qa");
    assert!(value.abs() < 1e-12, "{value}");
    for n in [101, 1003] {
        let (other, _, _) = singular_set(&with_samples(&t, n));
        assert!(
            (other - time).abs() < 1e-12,
            "{n} samples: {other} against {time}"
        );
    }
    let Hand::SpherePlane(h) = hand(&t) else {
        panic!("a sphere on a plane")
    };
    let structure = SpherePlane::new(&h).unwrap();
    let pq = |t: f64| {
        let k = structure.kinematics(t);
        let ((sf, cf), (st, ct)) = (k.angles[0].sin_cos(), k.angles[1].sin_cos());
        let (df, dt) = (k.rates[0], k.rates[1]);
        (df * sf * ct + dt * cf * st, -df * cf * ct + dt * sf * st)
    };
    let determinant = |t: f64| {
        let h = 1e-5;
        let ((p, q), (p1, q1), (p0, q0)) = (pq(t), pq(t + h), pq(t - h));
        p * (q1 - q0) / (2.0 * h) - q * (p1 - p0) / (2.0 * h)
    };
    assert!(determinant(time - 1e-3) * determinant(time + 1e-3) < 0.0);
    assert!(determinant(time).abs() < 1e-6 * determinant(0.0).abs());
}

#[test]
fn three_input_planner_reaches_the_five_dimensional_state() {
    let (_, plan, report) = plan_and_report(&hand_file("sphere_plane_three_inputs.toml"));
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(&report, &[("flat_output", 1e-9), ("pivoting", 1e-12)]);
    let radius = 0.01;
    let last = plan.trajectory.rows() - 1;
    // hands/sphere_plane_three_inputs.toml
    let goal = [
        ("phi", 1.0),
        ("theta", 0.3),
        ("psi", 0.5),
        ("phi_dot", 0.25),
        ("theta_dot", -0.05),
        ("psi_dot", 0.1),
    ];
    for (name, v) in goal {
        assert!((value(&plan, last, name) - v).abs() < 1e-9, "{name}");
    }
    assert!((value(&plan, last, "x_c") - 0.004).abs() < 1e-9 * radius);
    assert!((value(&plan, last, "y_c") + 0.002).abs() < 1e-9 * radius);
    let start = [
        ("phi", 0.0),
        ("theta", 0.1),
        ("psi", 0.0),
        ("x_c", 0.0),
        ("y_c", 0.0),
    ];
    for (name, v) in start {
        assert!((value(&plan, 0, name) - v).abs() < 1e-12, "{name}");
    }
    // the three inputs are not zero and u3 = ω_z (63)
    let u3 = plan.trajectory.expect("u3");
    assert!(u3.iter().any(|v| v.abs() > 0.1));
}

/// Tiny deterministic generator (xorshift64*).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let bits = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        lo + (hi - lo) * (bits as f64 / (1u64 << 53) as f64)
    }
}

/// State and inputs → Y and its derivatives (58) → state and inputs ((60), (61), misprint 7), at
/// random points away from the singular set.
#[test]
fn flat_output_round_trip_at_random_points() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut tested = 0;
    for _ in 0..200 {
        let radius = rng.uniform(0.005, 0.2);
        let state = [
            rng.uniform(-PI, PI),
            rng.uniform(-1.2, 1.2),
            rng.uniform(-PI, PI),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.1, 0.1),
        ];
        let inputs = Vector3::new(
            radius * rng.uniform(-1.0, 1.0),
            radius * rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let y = flat_output_derivatives(&state, &inputs, radius);
        let back = state_from_flat_output(&y, radius);
        if back.check_regular(0.0).is_err() {
            continue;
        }
        tested += 1;
        let zeta = flat_output(&state, &inputs, radius, 0.0).unwrap();
        assert!((zeta[2] - y[2][0]).abs() <= 1e-12 * (1.0 + zeta[2].abs()));
        let k = back.kinematics;
        let scale = 1.0 + state.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for i in 0..3 {
            assert!(
                (k.angles[i] - state[i]).abs() < 1e-9 * scale,
                "angle {i}: {state:?}"
            );
        }
        assert!((k.contact[0] - state[3]).abs() < 1e-9 * radius * scale);
        assert!((k.contact[1] - state[4]).abs() < 1e-9 * radius * scale);
        for i in 0..2 {
            assert!(
                (k.inputs[i] - inputs[i]).abs() < 1e-9 * radius,
                "u{}",
                i + 1
            );
        }
        assert!((k.inputs[2] - inputs[2]).abs() < 1e-9, "u3");
    }
    assert!(tested > 150, "only {tested} regular points");
}

#[test]
fn rest_to_rest_three_input_planner_verifies() {
    let t = text("sphere_plane.toml").replace("\"no_pivoting\"", "\"rest_to_rest\"");
    let (_, plan, report) = plan_and_report(&hand(&t));
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(&report, &[("quadrature", 1e-12), ("pivoting", 1e-12)]);
    // all three angles are rest-to-rest polynomials: here u3 = φ̇ − ψ̇ sin θ does not vanish
    assert!(plan.trajectory.expect("u3").iter().any(|v| v.abs() > 1e-3));
}

/// With φ and θ fixed and only ψ moving, (62) integrates in closed form:
/// x_C = R sin φ cos θ Δψ, y_C = −R cos φ cos θ Δψ.
#[test]
fn quadrature_matches_the_closed_form() {
    let t = text("sphere_plane.toml")
        .replace("\"no_pivoting\"", "\"rest_to_rest\"")
        .replace("phi = \"pi/4\"", "phi = \"pi/3\"")
        .replace("theta = 0.0", "theta = \"pi/4\"")
        .replace("x_c = 0.0", "x_c = 0.003");
    let (_, plan, report) = plan_and_report(&hand(&t));
    assert_checks(&report, KINEMATIC_CHECKS);
    let radius = 0.01;
    let (phi, theta) = (PI / 3.0, PI / 4.0);
    let psi = plan.trajectory.expect("psi");
    let x = plan.trajectory.expect("x_c");
    let y = plan.trajectory.expect("y_c");
    for k in 0..psi.len() {
        let dpsi = psi[k] - psi[0];
        let x_exact = 0.003 + radius * phi.sin() * theta.cos() * dpsi;
        let y_exact = -radius * phi.cos() * theta.cos() * dpsi;
        assert!((x[k] - x_exact).abs() <= 1e-12 * radius, "x at {k}");
        assert!((y[k] - y_exact).abs() <= 1e-12 * radius, "y at {k}");
    }
}

// ---- mutations: each flipped column must fail a named check ----

#[test]
fn flipped_columns_fail_named_checks() {
    let (structure, plan, _) = plan_and_report(&hand_file("sphere_plane.toml"));
    let cases: &[(&str, &[&str])] = &[
        (
            "psi_dot",
            &["rolling_tangential", "derivatives", "pivoting"],
        ),
        ("theta_dot", &["rolling_tangential", "derivatives"]),
        ("u1", &["rolling_tangential"]),
        ("u2", &["rolling_tangential"]),
        ("x_d_dot", &["rolling_tangential", "derivatives"]),
        ("x_c", &["reintegration", "quadrature"]),
        ("y_c", &["reintegration", "quadrature"]),
        ("psi", &["reintegration", "derivatives"]),
        ("omega_y", &["angular_velocity"]),
    ];
    for (column, checks) in cases {
        let report = structure
            .verify(&with_column(&plan, column, |v| -v))
            .unwrap();
        for check in *checks {
            assert_fails(&report, check);
        }
    }
}

#[test]
fn flipped_columns_of_the_flat_planner_fail_named_checks() {
    let (structure, plan, _) = plan_and_report(&hand_file("sphere_plane_three_inputs.toml"));
    let cases: &[(&str, &[&str])] = &[
        ("u3", &["pivoting", "flat_output"]),
        ("zeta", &["flat_output", "derivatives"]),
        ("x_c", &["reintegration", "flat_output", "boundary"]),
        // φ̇ enters ω_z only: the rolling check cannot see it, the pivoting and boundary checks do
        ("phi_dot", &["pivoting", "boundary", "derivatives"]),
    ];
    for (column, checks) in cases {
        let report = structure
            .verify(&with_column(&plan, column, |v| -v))
            .unwrap();
        for check in *checks {
            assert_fails(&report, check);
        }
    }
}

/// p and q of (58) at t from the planned angles and rates (their definition), and the determinant
/// p q̇ − q ṗ of (58)/(60) by central differences.
fn rows_58(structure: &SpherePlane, t: f64) -> (f64, f64, f64) {
    let pq = |t: f64| {
        let k = structure.kinematics(t);
        let ((sf, cf), (st, ct)) = (k.angles[0].sin_cos(), k.angles[1].sin_cos());
        let (df, dt) = (k.rates[0], k.rates[1]);
        (df * sf * ct + dt * cf * st, -df * cf * ct + dt * sf * st)
    };
    let h = 1e-5;
    let ((p, q), (p1, q1), (p0, q0)) = (pq(t), pq(t + h), pq(t - h));
    (p, q, (p * (q1 - q0) - q * (p1 - p0)) / (2.0 * h))
}

/// Random `flat_output` plans on a grid of 21 samples, checked between the samples on a grid 400
/// times finer with this test's own formulas: a plan that is not refused keeps |cos θ| ≥ 1e-6,
/// |(p, q)|/|(φ̇, θ̇)| ≥ 1e-6 and a determinant of one sign everywhere; a plan refused between
/// samples names a quantity that changes sign, or is below its tolerance, at the time given; one
/// refused at a sample names a sample time.
#[test]
fn random_flat_plans_are_refused_exactly_where_a_singular_set_is_met() {
    let mut rng = Rng(0x5eed_0000_f1a7_0002);
    let (mut planned, mut between) = (0, 0);
    for _ in 0..120 {
        let mut u = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let state = |u: &mut dyn FnMut(f64, f64) -> f64| {
            format!(
                "phi = {:?}\ntheta = {:?}\npsi = {:?}\nx_c = 0.0\ny_c = 0.0\nrates = [{:?}, {:?}, {:?}]\n",
                u(-3.0, 3.0),
                u(-1.4, 1.4),
                u(-3.0, 3.0),
                u(-0.6, 0.6),
                u(-0.6, 0.6),
                u(-0.6, 0.6)
            )
        };
        let (start, goal) = (state(&mut u), state(&mut u));
        let text = format!(
            "structure = \"sphere_plane\"\nplanner = \"flat_output\"\n[motion]\nduration = 4.0\n\
             samples = 21\n[object]\nradius = 0.01\n[start]\n{start}[goal]\n{goal}"
        );
        let Hand::SpherePlane(h) = hand(&text) else {
            panic!("a sphere on a plane")
        };
        let Ok(structure) = SpherePlane::new(&h) else {
            continue; // a boundary state on the singular set
        };
        let scale = rows_58(&structure, 0.0).2.abs().max(1e-3);
        match structure.plan() {
            Ok(_) => {
                planned += 1;
                let sign = rows_58(&structure, 0.0).2.signum();
                for k in 0..=8000 {
                    let t = 4.0 * k as f64 / 8000.0;
                    let kinematics = structure.kinematics(t);
                    let (p, q, det) = rows_58(&structure, t);
                    let rates = kinematics.rates[0].hypot(kinematics.rates[1]);
                    assert!(kinematics.angles[1].cos().abs() >= 1e-6, "{text}\nt = {t}");
                    assert!(p.hypot(q) >= 1e-6 * rates, "{text}\nt = {t}");
                    assert!(det * sign > -1e-9 * scale, "{text}\nt = {t}: {det}");
                }
            }
            Err(Error::SingularSet { time, quantity, .. }) => {
                between += 1;
                let kinematics = structure.kinematics(time);
                let (p, q, _) = rows_58(&structure, time);
                let rates = kinematics.rates[0].hypot(kinematics.rates[1]);
                let det = |t: f64| rows_58(&structure, t).2;
                match quantity.as_str() {
                    "cos θ" => assert!(kinematics.angles[1].cos().abs() < 1e-6, "{text}"),
                    "pb − qa" => assert!(
                        det(time - 1e-4) * det(time + 1e-4) < 0.0 || det(time).abs() < 1e-6 * scale,
                        "{text}"
                    ),
                    "|(p, q)|" => assert!(p.hypot(q) < 1e-6 * rates, "{text}"),
                    other => panic!("{other}"),
                }
            }
            Err(Error::Singular { time, .. }) => {
                assert!(
                    ((time / 0.2).round() * 0.2 - time).abs() < 1e-12,
                    "{text}: {time}"
                );
            }
            Err(other) => panic!("{text}\n{other}"),
        }
    }
    assert!(
        planned >= 10 && between >= 10,
        "{planned} planned, {between} refused between samples"
    );
}

/// Parse, don't validate: loading leaves the hand as written (the start contact point stays "not
/// given"; before, validation wrote 0 into it), a hand edited in code after loading resolves from
/// its new values, and the description written to plan.json resolves back to the same values.
#[test]
fn a_hand_edited_after_loading_resolves_from_its_new_values() {
    let t = text("sphere_plane.toml").replace(
        "x_c = 0.0           # contact point on the plane (plane frame), m\ny_c = 0.0\n",
        "",
    );
    let Hand::SpherePlane(mut h) = hand(&t) else {
        panic!("a sphere on a plane")
    };
    assert_eq!((h.start.x_c, h.start.y_c), (None, None));
    let SpherePlaneEnds::NoPivoting(ends) = h.resolve().unwrap().ends else {
        panic!("no_pivoting")
    };
    assert_eq!(ends.contact, [0.0, 0.0]);
    let before = SpherePlane::new(&h).unwrap().plan().unwrap();
    // edited in code: the start contact point and the radius
    h.start.x_c = Some(0.003);
    h.object.radius = 0.02;
    let plan = SpherePlane::new(&h).unwrap().plan().unwrap();
    assert_eq!(value(&plan, 0, "x_c"), 0.003);
    let last = plan.trajectory.rows() - 1;
    for (name, k) in [("u1", 500), ("u2", 500), ("x_d_dot", 300)] {
        // the inputs are R times functions of the angles, which do not depend on R
        assert_eq!(
            value(&plan, k, name),
            2.0 * value(&before, k, name),
            "{name}"
        );
    }
    let travel = value(&plan, last, "x_c") - 0.003;
    assert!(
        (travel - 2.0 * value(&before, last, "x_c")).abs() < 1e-15,
        "{travel}"
    );
    let Hand::SpherePlane(description) = &plan.hand else {
        panic!("a sphere on a plane")
    };
    assert_eq!(
        (description.start.x_c, description.start.y_c),
        (Some(0.003), Some(0.0))
    );
    assert_eq!(description.resolve().unwrap(), h.resolve().unwrap());
    // another planner resolves the same hand again: flat_output needs the rates
    h.planner = SpherePlanePlanner::FlatOutput;
    let e = h.validate().unwrap_err().to_string();
    assert!(e.contains("start.rates"), "{e}");
}

/// Every planner's description (plan.json) resolves back to the same resolved hand.
#[test]
fn the_description_resolves_to_the_same_hand() {
    let rest = text("sphere_plane.toml").replace("\"no_pivoting\"", "\"rest_to_rest\"");
    for t in [
        text("sphere_plane.toml"),
        text("sphere_plane_three_inputs.toml"),
        rest,
    ] {
        let Hand::SpherePlane(h) = hand(&t) else {
            panic!("a sphere on a plane")
        };
        let resolved = h.resolve().unwrap();
        assert_eq!(resolved.description().resolve().unwrap(), resolved);
    }
}

// ---- a plan is a function of time (issue 21, item 11) ----

/// ω of (10) for Ω = R_z(φ) R_y(θ) R_x(ψ), written out here (not the library's): ω = φ̇ e_z +
/// θ̇ R_z(φ) e_y + ψ̇ R_z(φ) R_y(θ) e_x.
fn omega_of(angles: [f64; 3], rates: [f64; 3]) -> [f64; 3] {
    let ([phi, theta, _], [df, dt, dp]) = (angles, rates);
    [
        -dt * phi.sin() + dp * phi.cos() * theta.cos(),
        dt * phi.cos() + dp * phi.sin() * theta.cos(),
        df - dp * theta.sin(),
    ]
}

/// ∫_a^b f by an n-point Gauss–Legendre rule (exact to rounding for the smooth integrands here
/// on a sample interval).
fn gauss(n: usize, a: f64, b: f64, mut f: impl FnMut(f64) -> [f64; 2]) -> [f64; 2] {
    let rule = flathand::quadrature::GaussLegendre::new(n);
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum = [0.0; 2];
    for (x, w) in rule.nodes().iter().zip(rule.weights()) {
        let v = f(mid + half * x);
        sum[0] += w * v[0];
        sum[1] += w * v[1];
    }
    [sum[0] * half, sum[1] * half]
}

/// A plan is a function of time (issue 21, item 11), for every sphere-on-a-plane planner (the
/// shipped `no_pivoting` and `flat_output` hands, `rest_to_rest` on the first, and the integral
/// planners on an 11-sample grid, where the quadrature takes 100 sub-intervals per sample
/// interval):
/// * `Plan::at(t_k)` is row k of the table in every column, bit for bit (the same code at the
///   same time; the contact point is row k's);
/// * between samples the flat output is its polynomial, evaluated here with `Polynomial`: θ (and
///   for `rest_to_rest` φ, ψ) the rest-to-rest polynomial (70); for `no_pivoting` ψ the cubic (75)
///   in θ through four rows of the table and φ − φ_I = ∫ sin s ψ′(s) ds (76) by Gauss–Legendre;
///   for `flat_output` (φ, θ, ζ) the Hermite polynomials of the boundary derivatives, and ζ of the
///   inverse map (58) of the row;
/// * the inputs are (62) of the row's angles and rates, the plane (x_d, y_d) = −(x_C, y_C);
/// * the contact point between samples is row k's plus a 16-point Gauss–Legendre quadrature of
///   R(ω_y, −ω_x) (ω from the rows at its nodes by (10) written out here) over [t_k, t], to
///   1e-14 max(R, |x_C|): the planner's Hermite rule is of order six on sub-intervals of at most
///   T/1000 (`quadrature::hermite_substeps`), whose truncation is far below that, so the figure
///   is rounding; the increment itself is ≥ 1e3 times the tolerance mid-plan (a flipped sign
///   fails);
/// * t outside [t_I, t_F] is `Error::OutsidePlan` (exit 2), NaN is refused, and a table that is
///   not a plan of the hand is `Error::Column`.
#[test]
fn a_plan_is_a_function_of_time_equal_to_its_rows_on_the_grid() {
    use flathand::interpolation::Polynomial;
    use flathand::structures::sphere_plane::inputs_from_rates;
    let no_pivoting = text("sphere_plane.toml");
    let rest_to_rest = no_pivoting.replace("\"no_pivoting\"", "\"rest_to_rest\"");
    let cases = [
        ("no_pivoting", no_pivoting.clone()),
        ("rest_to_rest", rest_to_rest.clone()),
        ("flat_output", text("sphere_plane_three_inputs.toml")),
        ("no_pivoting, 11 samples", with_samples(&no_pivoting, 11)),
        ("rest_to_rest, 11 samples", with_samples(&rest_to_rest, 11)),
    ];
    let mut worst_quadrature = 0.0_f64;
    for (name, text) in cases {
        let (_, plan, _) = plan_and_report(&hand(&text));
        let table = &plan.trajectory;
        let column = |n: &str| table.index(n).unwrap();
        assert_at_samples_is_the_table(name, &plan);
        let evaluator = plan.evaluator().unwrap();
        let Hand::SpherePlane(description) = &plan.hand else {
            unreachable!()
        };
        let resolved = description.resolve().unwrap();
        let (m, radius) = (&resolved.motion, resolved.radius);
        let (t0, duration) = (m.start_time, m.duration);
        let h = duration / (m.samples - 1) as f64;
        let angles = ["phi", "theta", "psi"].map(column);
        let rates = ["phi_dot", "theta_dot", "psi_dot"].map(column);
        let at = |t: f64| evaluator.at(t).unwrap();
        let get = |row: &[f64], c: [usize; 3]| c.map(|j| row[j]);
        let flat = matches!(resolved.ends, SpherePlaneEnds::FlatOutput(_));
        // the scale of the contact point, m
        let scale = ["x_c", "y_c"]
            .iter()
            .flat_map(|n| table.expect(n))
            .fold(radius, |m, v| m.max(v.abs()));
        for fraction in [0.137, 0.5, 0.861] {
            for interval in [1, (m.samples - 1) / 3, (m.samples - 1) / 2, m.samples - 2] {
                let k = interval;
                let t_k = table.row(k)[0];
                let t = t_k + fraction * h;
                let row = at(t);
                assert_eq!(row[0], t, "{name}: t");
                let (phi, theta, psi) = (row[angles[0]], row[angles[1]], row[angles[2]]);
                // the flat output and its rates against their polynomials
                match &resolved.ends {
                    SpherePlaneEnds::RestToRest(e) | SpherePlaneEnds::NoPivoting(e) => {
                        let polynomial = |i: usize| {
                            Polynomial::rest_to_rest(t0, duration, e.start[i], e.goal[i], m.kappa)
                                .unwrap()
                        };
                        let independent: Vec<usize> = if name.starts_with("rest_to_rest") {
                            vec![0, 1, 2]
                        } else {
                            vec![1]
                        };
                        for i in independent {
                            let p = polynomial(i);
                            let (value, rate) = (row[angles[i]], row[rates[i]]);
                            assert!(
                                (value - p.value(t)).abs() <= 1e-14,
                                "{name} angle {i} at {t}"
                            );
                            assert!(
                                (rate - p.derivative(t, 1)).abs() <= 1e-14,
                                "{name} rate {i}"
                            );
                        }
                        if name.starts_with("no_pivoting") {
                            // ψ = P(θ), the cubic (75) through four rows of the table, and
                            // φ − φ_I = ∫ sin s P′(s) ds from θ_I (76) by Gauss–Legendre
                            let rows = [0, m.samples / 4, m.samples / 2, m.samples - 1];
                            let nodes =
                                rows.map(|r| (table.row(r)[angles[1]], table.row(r)[angles[2]]));
                            let vandermonde = Matrix4::from_fn(|i, j| nodes[i].0.powi(j as i32));
                            let a = vandermonde
                                .lu()
                                .solve(&Vector4::from(nodes.map(|n| n.1)))
                                .unwrap();
                            let cubic = |x: f64| a[0] + x * (a[1] + x * (a[2] + x * a[3]));
                            let slope = |x: f64| a[1] + x * (2.0 * a[2] + x * 3.0 * a[3]);
                            assert!((psi - cubic(theta)).abs() <= 1e-12, "{name} ψ(θ) at {t}");
                            let [increment, _] =
                                gauss(24, e.start[1], theta, |s| [s.sin() * slope(s), 0.0]);
                            assert!(
                                (phi - e.start[0] - increment).abs() <= 1e-12,
                                "{name} φ(θ) at {t}: {} vs {increment}",
                                phi - e.start[0]
                            );
                            // no pivoting (12): ω_z = φ̇ − ψ̇ sin θ = 0
                            let omega = omega_of(get(&row, angles), get(&row, rates));
                            assert!(omega[2].abs() <= 1e-15, "{name} ω_z at {t}");
                        }
                    }
                    // the full configuration between samples: tests/sphere_plane_full.rs
                    SpherePlaneEnds::FullConfiguration(_) => {}
                    SpherePlaneEnds::FlatOutput(states) => {
                        let y = states.clone().map(|s| {
                            let angles = Vector3::from(s.angles);
                            let u = inputs_from_rates(&angles, &Vector3::from(s.rates), radius);
                            let x = [
                                s.angles[0],
                                s.angles[1],
                                s.angles[2],
                                s.contact[0],
                                s.contact[1],
                            ];
                            flat_output_derivatives(&x, &u, radius)
                        });
                        let hermite = |i: usize, n: usize| {
                            Polynomial::hermite(t0, duration, &y[0][i][..n], &y[1][i][..n]).unwrap()
                        };
                        let (p_phi, p_theta, p_zeta) =
                            (hermite(0, 5), hermite(1, 5), hermite(2, 4));
                        assert!((phi - p_phi.value(t)).abs() <= 1e-14, "{name} φ at {t}");
                        assert!((theta - p_theta.value(t)).abs() <= 1e-14, "{name} θ at {t}");
                        let zeta = row[column("zeta")];
                        assert!(
                            (zeta - p_zeta.value(t)).abs() <= 1e-14 * (1.0 + zeta.abs()),
                            "{name} ζ"
                        );
                        let zeta_dot = row[column("zeta_dot")];
                        assert!(
                            (zeta_dot - p_zeta.derivative(t, 1)).abs()
                                <= 1e-13 * (1.0 + zeta_dot.abs()),
                            "{name} ζ̇"
                        );
                        // the inverse map (58) of the row's state and inputs gives the same ζ
                        let state = [phi, theta, psi, row[column("x_c")], row[column("y_c")]];
                        let u =
                            Vector3::new(row[column("u1")], row[column("u2")], row[column("u3")]);
                        let back = flat_output(&state, &u, radius, t).unwrap()[2];
                        assert!(
                            (back - zeta).abs() <= 1e-9 * zeta.abs().max(1.0),
                            "{name} ζ of (58): {back} vs {zeta}"
                        );
                    }
                }
                // the inputs are (62) of the row's angles and rates, the plane −(x_C, y_C)
                let omega = omega_of(get(&row, angles), get(&row, rates));
                let (u1, u2) = (row[column("u1")], row[column("u2")]);
                assert!((u1 - radius * omega[1]).abs() <= 1e-15, "{name} u1 at {t}");
                assert!((u2 + radius * omega[0]).abs() <= 1e-15, "{name} u2 at {t}");
                assert_eq!(row[column("x_d")], -row[column("x_c")]);
                assert_eq!(row[column("y_d")], -row[column("y_c")]);
                if flat {
                    continue;
                }
                // the contact point: row k's plus a fine quadrature of the rolling velocity
                let [dx, dy] = gauss(16, t_k, t, |tau| {
                    let r = at(tau);
                    let w = omega_of(get(&r, angles), get(&r, rates));
                    [radius * w[1], -radius * w[0]]
                });
                let from = table.row(k);
                let (x_c, y_c) = (row[column("x_c")], row[column("y_c")]);
                let errors = [
                    x_c - (from[column("x_c")] + dx),
                    y_c - (from[column("y_c")] + dy),
                ];
                // the rule's truncation on a sub-interval of h ≤ 0.01 s is h⁷ max|f⁽⁶⁾|/100800
                // (order six), below 1e-20 m for these plans: what remains is rounding, and
                // 1e-14 of the scale is ~45 ulp of it
                let tolerance = 1e-14 * scale;
                for (error, increment) in errors.into_iter().zip([dx, dy]) {
                    worst_quadrature = worst_quadrature.max(error.abs() / scale);
                    assert!(
                        error.abs() <= tolerance,
                        "{name}: contact at {t}: {error:e} m"
                    );
                    // (near the ends the sphere is nearly at rest: the increment vanishes)
                    let moving = interval == (m.samples - 1) / 3 || interval == (m.samples - 1) / 2;
                    assert!(
                        !moving || increment.abs() >= 1e3 * tolerance,
                        "{name}: increment {increment:e} m"
                    );
                }
            }
        }
        let end = m.end_time();
        assert_refused_outside_the_plan(name, &plan);
        assert_eq!(plan.at(end).unwrap(), table.row(table.rows() - 1));
        // integral variables continue from the table: one that is not this hand's plan is refused
        // (flat_output reads nothing from it)
        let mut other = plan.clone();
        other.trajectory = flathand::Table::with_capacity(vec!["t".into(), "phi".into()], 1);
        match other.at(0.5 * (t0 + end)) {
            Ok(row) => {
                assert!(flat, "{name}");
                assert_eq!(row, evaluator.at(0.5 * (t0 + end)).unwrap());
            }
            Err(error) => {
                assert!(matches!(error, Error::Column { .. }), "{name}: {error}");
                assert_eq!(error.exit_code(), 2);
            }
        }
    }
    println!("contact point between samples: worst {worst_quadrature:.2e} of max(R, |x_C|)");
}
