//! The two-input sphere on a plane steered to a full five-dimensional goal (orientation and contact
//! point) by straight rolls: the hand file, seeded random goals that must all plan and verify, an
//! independent re-integration of the exported inputs to the goal, the errors, and mutations that
//! the named checks must catch.

mod common;

use common::*;
use flathand::integrate::{integrate, OdeSettings};
use flathand::rotations::rpy_matrix;
use flathand::structures::sphere_plane::{SpherePlane, SpherePlaneHand};
use flathand::{Hand, Structure};
use nalgebra::{Matrix3, SVector, Vector3};
use std::f64::consts::PI;

/// A deterministic generator (SplitMix64) of uniform numbers in [0, 1).
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }
}

/// A random full-configuration goal of the distribution: φ, ψ anywhere, |θ| ≤ 1.2 at both
/// ends, the contact point moved by up to 10 R in any direction; R = 1 cm, 10 s.
fn random_hand(random: &mut Random, samples: usize) -> String {
    let mut angles = || {
        [
            random.between(-PI, PI),
            random.between(-1.2, 1.2),
            random.between(-PI, PI),
        ]
    };
    let (start, goal) = (angles(), angles());
    let (direction, distance) = (random.between(-PI, PI), random.between(0.0, 10.0));
    let radius = 0.01;
    let (x, y) = (
        0.02 + radius * distance * direction.cos(),
        -0.01 + radius * distance * direction.sin(),
    );
    format!(
        "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
         [motion]\nduration = 10.0\nsamples = {samples}\nkappa = 4\n\
         [object]\nradius = {radius:e}\n\
         [start]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\nx_c = 0.02\ny_c = -0.01\n\
         [goal]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\nx_c = {x:e}\ny_c = {y:e}\n",
        start[0], start[1], start[2], goal[0], goal[1], goal[2]
    )
}

fn sphere_plane(text: &str) -> SpherePlaneHand {
    let Hand::SpherePlane(hand) = hand(text) else {
        panic!("a sphere_plane hand")
    };
    hand
}

/// The angle of $\Omega_a^{\mathsf T}\Omega_b$ (rad), from the trace.
fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let m = a.transpose() * b;
    let sine = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        )
        .norm();
    sine.atan2(0.5 * (m.trace() - 1.0))
}

/// The exported inputs re-integrated from the exported start, independently of the planner and of
/// the RPY chart: $\dot\Omega = [\omega]\Omega$ with $\omega = (-u_2, u_1, 0)/R$ (rolling without
/// pivoting, docs/spheres.md) on the nine entries of Ω, and $\dot c = u$, by DOP853 (rtol 1e-13),
/// the inputs between samples by the Lagrange polynomial of degree 9 through the ten samples
/// around the time. Returns the final rotation and contact point (m).
fn reintegrate(plan: &flathand::Plan, radius: f64) -> (Matrix3<f64>, [f64; 2]) {
    let table = &plan.trajectory;
    let (t, u1, u2) = (table.times(), table.expect("u1"), table.expect("u2"));
    let first = table.row(0);
    let angle = |name: &str| first[table.index(name).unwrap()];
    let start = rpy_matrix(&Vector3::new(angle("phi"), angle("theta"), angle("psi")));
    let n = t.len();
    let h = (t[n - 1] - t[0]) / (n - 1) as f64;
    let input = |time: f64| {
        let k = (((time - t[0]) / h).floor() as isize - 4).clamp(0, n as isize - 10) as usize;
        let mut value = [0.0; 2];
        for j in k..k + 10 {
            let mut weight = 1.0;
            for i in k..k + 10 {
                if i != j {
                    weight *= (time - t[i]) / (t[j] - t[i]);
                }
            }
            value[0] += weight * u1[j];
            value[1] += weight * u2[j];
        }
        value
    };
    let mut y0 = SVector::<f64, 11>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            y0[3 * i + j] = start[(i, j)];
        }
    }
    y0[9] = first[table.index("x_c").unwrap()];
    y0[10] = first[table.index("y_c").unwrap()];
    let rhs = |time: f64, y: &SVector<f64, 11>| {
        let [v1, v2] = input(time);
        let omega = Vector3::new(-v2 / radius, v1 / radius, 0.0);
        let m = Matrix3::from_fn(|i, j| y[3 * i + j]);
        let d = omega.cross_matrix() * m;
        let mut dy = SVector::<f64, 11>::zeros();
        for i in 0..3 {
            for j in 0..3 {
                dy[3 * i + j] = d[(i, j)];
            }
        }
        dy[9] = v1;
        dy[10] = v2;
        dy
    };
    let settings = OdeSettings {
        rtol: 1e-13,
        atol: 1e-15,
        ..OdeSettings::default()
    };
    let mut out = Vec::new();
    integrate(rhs, &[t[0], t[n - 1]], y0, &settings, &mut out).unwrap();
    let y = out[out.len() - 1];
    (Matrix3::from_fn(|i, j| y[3 * i + j]), [y[9], y[10]])
}

/// The goal rotation and contact point of a hand.
fn goal(hand: &SpherePlaneHand) -> (Matrix3<f64>, [f64; 2]) {
    let g = &hand.goal;
    (
        rpy_matrix(&Vector3::new(g.phi.0, g.theta.0, g.psi.0)),
        [g.x_c.unwrap(), g.y_c.unwrap()],
    )
}

#[test]
fn the_full_configuration_hand_file_verifies_and_reaches_its_goal() {
    let hand = hand_file("sphere_plane_full.toml");
    let (_, plan, report) = plan_and_report(&hand);
    assert_checks(&report, KINEMATIC_CHECKS);
    let Hand::SpherePlane(h) = &hand else {
        panic!()
    };
    let table = &plan.trajectory;
    let last = table.rows() - 1;
    let value = |name: &str| table.row(last)[table.index(name).unwrap()];
    // the contact point is met exactly, the orientation as a rotation
    assert_eq!((value("x_c"), value("y_c")), (0.05, -0.03));
    let (rotation, _) = goal(h);
    let final_rotation = rpy_matrix(&Vector3::new(value("phi"), value("theta"), value("psi")));
    assert!(rotation_angle(&rotation, &final_rotation) < 1e-14);
    // u3 ≡ 0: ω_z = φ̇ − ψ̇ sin θ of the exported rates vanishes
    let (phi_dot, psi_dot, theta) = (
        table.expect("phi_dot"),
        table.expect("psi_dot"),
        table.expect("theta"),
    );
    for k in 0..table.rows() {
        assert!((phi_dot[k] - psi_dot[k] * theta[k].sin()).abs() < 1e-12);
        assert!(theta[k].cos().abs() >= 1e-3);
    }
    let (reached, contact) = reintegrate(&plan, 0.01);
    assert!(rotation_angle(&rotation, &reached) <= 1e-10);
    assert!((contact[0] - 0.05).abs().max((contact[1] + 0.03).abs()) <= 1e-10 * 0.01);
    assert_at_samples_is_the_table("sphere_plane_full", &plan);
}

/// 1,000 seeded random goals of the distribution all plan, pass every check of the
/// planner, and the exported inputs re-integrated independently reach the goal contact point to
/// 1e-10 R and the goal orientation to 1e-10 rad.
#[test]
fn a_thousand_random_full_goals_plan_verify_and_are_reached() {
    let mut random = Random(20);
    let (mut worst_contact, mut worst_angle) = (0.0_f64, 0.0_f64);
    let radius = 0.01;
    for i in 0..1000 {
        let text = random_hand(&mut random, 1001);
        let hand = sphere_plane(&text);
        let structure = SpherePlane::new(&hand).unwrap_or_else(|e| panic!("goal {i}: {e}\n{text}"));
        let plan = structure
            .plan()
            .unwrap_or_else(|e| panic!("goal {i}: {e}\n{text}"));
        let report = structure.verify(&plan).unwrap();
        assert!(report.passed, "goal {i}: {:#?}\n{text}", report.checks);
        let (rotation, contact) = goal(&hand);
        let (reached, reached_contact) = reintegrate(&plan, radius);
        let angle = rotation_angle(&rotation, &reached);
        let miss = (reached_contact[0] - contact[0])
            .abs()
            .max((reached_contact[1] - contact[1]).abs())
            / radius;
        assert!(
            angle <= 1e-10,
            "goal {i}: orientation missed by {angle:e} rad\n{text}"
        );
        assert!(
            miss <= 1e-10,
            "goal {i}: contact missed by {miss:e} R\n{text}"
        );
        worst_angle = worst_angle.max(angle);
        worst_contact = worst_contact.max(miss);
    }
    println!(
        "1000 of 1000 random full goals: re-integrated worst {worst_angle:.2e} rad, \
         {worst_contact:.2e} R"
    );
}

/// A start on the other branch of the RPY chart (cos θ < 0) stays on it; an equal start and goal
/// pitch and a pure reorientation in place plan; start = goal is a plan at rest.
#[test]
fn special_goals_plan_and_verify() {
    let base = std::fs::read_to_string(format!(
        "{}/hands/sphere_plane_full.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (start, goal) in [
        (
            ("theta = \"pi/4\"", "theta = 2.5"),
            ("x_c = 0.05 ", "x_c = 0.05 "),
        ),
        (
            ("theta = \"pi/4\"", "theta = 0.0"),
            ("x_c = 0.05 ", "x_c = 0.05 "),
        ),
        (("x_c = 0.0 ", "x_c = 0.05 "), ("y_c = -0.03", "y_c = 0.0")),
    ] {
        let text = base.replacen(start.0, start.1, 1).replace(goal.0, goal.1);
        let (_, plan, report) = plan_and_report(&hand(&text));
        assert_checks(&report, KINEMATIC_CHECKS);
        let theta = plan.trajectory.expect("theta");
        if text.contains("theta = 2.5") {
            assert!(theta.iter().all(|t| t.cos() <= -1e-3));
        }
    }
    let text = base
        .replace("phi = \"pi/4\"", "phi = \"pi/3\"")
        .replace("theta = 0.0", "theta = \"pi/4\"")
        .replace("psi = \"pi/3\"", "psi = 0.0")
        .replace("x_c = 0.05", "x_c = 0.0")
        .replace("y_c = -0.03", "y_c = 0.0");
    let (_, plan, report) = plan_and_report(&hand(&text));
    assert_checks(&report, KINEMATIC_CHECKS);
    assert!(plan.trajectory.expect("u1").iter().all(|u| *u == 0.0));
}

#[test]
fn a_half_given_final_contact_and_a_far_goal_are_refused_with_exit_2() {
    let base = std::fs::read_to_string(format!(
        "{}/hands/sphere_plane_full.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    for (text, field) in [
        (base.replace("y_c = -0.03", ""), "goal.y_c"),
        (
            base.replace("\"no_pivoting\"", "\"rest_to_rest\""),
            "goal.x_c",
        ),
        (base.replace("x_c = 0.05", "x_c = 3.0"), "goal"),
    ] {
        let error = match Hand::from_toml_str(&text, "<test>") {
            Err(e) => e,
            Ok(hand) => flathand::structures::build(&hand).err().expect("refused"),
        };
        assert_eq!(error.exit_code(), 2, "{error}");
        assert!(error.to_string().contains(field), "{error}");
    }
}

/// The checks catch a wrong sign: the plane's velocity, an input, the pitch rate, the goal
/// contact point.
#[test]
fn mutations_are_caught_by_named_checks() {
    let hand = hand_file("sphere_plane_full.toml");
    let (structure, plan, _) = plan_and_report(&hand);
    for (column, check) in [
        ("x_d_dot", "rolling_tangential"),
        ("u2", "rolling_tangential"),
        ("theta_dot", "derivatives"),
        ("psi_dot", "angular_velocity"),
    ] {
        let mutated = with_column(&plan, column, |v| -v);
        let report = structure.verify(&mutated).unwrap();
        assert_fails(&report, check);
    }
    let mutated = with_column(&plan, "y_c", |v| v + 1e-6);
    assert_fails(&structure.verify(&mutated).unwrap(), "boundary");
}

/// `Plan::at` between samples evaluates the same plan: every column at a time between two samples
/// against the Lagrange polynomial of degree 9 through the ten samples around it (relative to the
/// column's largest value), u3 ≡ 0 by (12) and rolling ($u = R(\omega_y, -\omega_x)$, ω by (10)
/// of the row's angles and rates) there; outside the plan it is refused.
#[test]
fn the_plan_between_samples_is_the_same_plan() {
    let hand = hand_file("sphere_plane_full.toml");
    let (_, plan, _) = plan_and_report(&hand);
    let table = &plan.trajectory;
    let evaluator = plan.evaluator().unwrap();
    let t = table.times();
    let n = t.len();
    for k in [3, 100, 250, 333, 500, 667, 800, 995] {
        for fraction in [0.137, 0.5, 0.861] {
            let time = t[k] + fraction * (t[k + 1] - t[k]);
            let row = evaluator.at(time).unwrap();
            let first = k.saturating_sub(4).min(n - 10);
            for (j, name) in table.names().iter().enumerate().skip(1) {
                let column = table.expect(name);
                let largest = column.iter().fold(1e-300_f64, |m, v| m.max(v.abs()));
                let mut interpolated = 0.0;
                for a in first..first + 10 {
                    let mut weight = 1.0;
                    for b in first..first + 10 {
                        if a != b {
                            weight *= (time - t[b]) / (t[a] - t[b]);
                        }
                    }
                    interpolated += weight * column[a];
                }
                assert!(
                    (row[j] - interpolated).abs() <= 1e-7 * largest,
                    "{name} at {time}: {} vs {interpolated}",
                    row[j]
                );
            }
            let value = |name: &str| row[table.index(name).unwrap()];
            let angles = Vector3::new(value("phi"), value("theta"), value("psi"));
            let rates = Vector3::new(value("phi_dot"), value("theta_dot"), value("psi_dot"));
            let omega = flathand::rotations::angular_velocity(&angles, &rates);
            let scale = omega.norm().max(1e-300);
            assert!(omega[2].abs() <= 1e-14 * scale.max(1.0));
            assert!((value("u1") - 0.01 * omega[1]).abs() <= 1e-14 * scale);
            assert!((value("u2") + 0.01 * omega[0]).abs() <= 1e-14 * scale);
        }
    }
    assert_refused_outside_the_plan("sphere_plane_full", &plan);
}

/// Coarse grids: a random full goal with 51 samples is either refused naming `motion.samples` and
/// the number it needs (more than 51), or plans and passes every check.
#[test]
fn coarse_grids_are_refused_with_the_samples_needed_or_verify() {
    let mut random = Random(51);
    let mut refused = 0;
    for i in 0..40 {
        let text = random_hand(&mut random, 51);
        match SpherePlane::new(&sphere_plane(&text)) {
            Ok(structure) => {
                let plan = structure.plan().unwrap();
                let report = structure.verify(&plan).unwrap();
                assert!(report.passed, "goal {i}: {:#?}\n{text}", report.checks);
            }
            Err(e) => {
                assert_eq!(e.exit_code(), 2);
                let message = e.to_string();
                assert!(message.contains("motion.samples"), "{message}");
                let needed: usize = message
                    .split("at least ")
                    .nth(1)
                    .and_then(|rest| rest.split(' ').next())
                    .and_then(|n| n.parse().ok())
                    .unwrap_or_else(|| panic!("{message}"));
                assert!(needed > 51, "{message}");
                refused += 1;
            }
        }
    }
    assert!(refused > 0);
}
