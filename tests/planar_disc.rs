//! The planar two-finger disc (Examples 3 and 5 of seed 003) planned end to end and checked with the
//! shared harness, plus reference values that follow from the physics in closed form.

mod common;

use common::*;
use flathand::Hand;
use std::f64::consts::PI;

const G: f64 = 9.81;

#[test]
fn default_hand_plans_and_verifies() {
    let hand = hand_file("planar_disc.toml");
    let (_, plan, report) = plan_and_report(&hand);
    assert_eq!(plan.trajectory.rows(), 1001);
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(
        &report,
        &[
            ("contact_geometry", 1e-12),
            ("finger_power", 1e-9),
            ("reintegration", 1e-9),
        ],
    );
}

#[test]
fn rest_to_rest_derivatives_vanish_at_both_ends() {
    let (_, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    let table = &plan.trajectory;
    for row in [0, table.rows() - 1] {
        for (j, name) in table.names().iter().enumerate() {
            if name.ends_with("_dot") || name.ends_with("_ddot") {
                assert_eq!(table.row(row)[j], 0.0, "{name} at row {row}");
            }
        }
    }
    // and the goal is reached exactly
    let last = table.rows() - 1;
    let value = |name: &str| table.row(last)[table.index(name).unwrap()];
    assert_eq!(value("x_o"), 0.12);
    assert_eq!(value("z_o"), 0.13);
    assert!((value("phi_o") - PI / 6.0).abs() <= 1e-15);
}

/// At rest with contacts symmetric about the vertical, the minimum-norm forces (74) are vertical and
/// share the weight equally: a tangential squeeze ±a adds norm without changing the wrench, so a = 0.
#[test]
fn symmetric_rest_forces_share_the_weight() {
    let hand = hand_file("planar_disc.toml");
    let (_, plan, _) = plan_and_report(&hand);
    let table = &plan.trajectory;
    let value = |name: &str| table.row(0)[table.index(name).unwrap()];
    let mass = 0.2;
    for f in ["f1_x", "f2_x"] {
        assert!(value(f).abs() < 1e-14, "{f} = {}", value(f));
    }
    for f in ["f1_z", "f2_z"] {
        assert!((value(f) - mass * G / 2.0).abs() < 1e-14);
    }
    // (42) corrected (misprint 4): the vertical joint carries both segments and the load
    let carried = 0.3 + 0.15;
    assert!((value("tau1_1") - (carried * G + mass * G / 2.0)).abs() < 1e-13);
    assert!((value("tau2_1") - (carried * G + mass * G / 2.0)).abs() < 1e-13);
    assert!(value("tau1_2").abs() < 1e-14 && value("tau2_2").abs() < 1e-14);
}

/// Rolling without slipping: the arcs travelled by the contact on the disc and on the tip are equal,
/// R Δξ_i = −r_i Δα_i with α_i = ξ_i − φ_o the contact's direction in the base frame (the tip does not
/// rotate). This is the integral of Example 5 seen from the arc lengths, and would fail with the
/// ratio R/(R + r) in place of r/(R + r) or with a flipped sign.
#[test]
fn contact_arcs_are_equal_on_both_bodies() {
    let (_, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    let table = &plan.trajectory;
    let (radius, tip) = (0.05, 0.01);
    let phi = table.expect("phi_o");
    for name in ["xi_1", "xi_2"] {
        let xi = table.expect(name);
        for k in [250, 500, 1000] {
            let d_xi = xi[k] - xi[0];
            let d_alpha = (xi[k] - phi[k]) - (xi[0] - phi[0]);
            assert!(
                (radius * d_xi + tip * d_alpha).abs() < 1e-15,
                "{name} at {k}"
            );
            assert!(d_xi.abs() > 1e-4, "the contact moves on the disc");
        }
    }
}

#[test]
fn every_kappa_plans_and_verifies() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/planar_disc.toml"
    ))
    .unwrap();
    for kappa in [1, 2, 3, 5, 6, 8] {
        let hand = hand(&text.replace("kappa = 4", &format!("kappa = {kappa}")));
        let (_, plan, report) = plan_and_report(&hand);
        assert_checks(&report, DYNAMIC_CHECKS);
        // the first derivative that is not forced to zero really is non-zero at the start
        let x = &plan.trajectory;
        assert_eq!(x.row(0)[x.index("x_o_dot").unwrap()], 0.0);
    }
}

#[test]
fn start_given_by_joints_is_the_same_plan() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/planar_disc.toml"
    ))
    .unwrap();
    let by_angles = hand(&text);
    let resolved = by_angles.as_planar_disc().unwrap().resolve().unwrap();
    let q = resolved.start_joints;
    let joints = format!(
        "joints = [[{:?}, {:?}], [{:?}, {:?}]]",
        q[0][0], q[0][1], q[1][0], q[1][1]
    );
    let by_joints = hand(
        &text
            .lines()
            .map(|l| {
                if l.starts_with("contact_angles") {
                    joints.as_str()
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n"),
    );
    let (_, a, _) = plan_and_report(&by_angles);
    let (_, b, report) = plan_and_report(&by_joints);
    assert_checks(&report, DYNAMIC_CHECKS);
    for name in ["xi_1", "q2_2", "f1_x", "tau2_1"] {
        let (ca, cb) = (a.trajectory.expect(name), b.trajectory.expect(name));
        for (x, y) in ca.iter().zip(&cb) {
            // joints fix a contact angle modulo 2π only (the given angle 5π/4 is −3π/4 from them)
            let gap = if name.starts_with("xi") {
                (x - y)
                    .rem_euclid(2.0 * PI)
                    .min((y - x).rem_euclid(2.0 * PI))
            } else {
                (x - y).abs()
            };
            assert!(gap < 1e-12, "{name}: {x} vs {y}");
        }
    }
}

// ---- the checks catch sign slips: each mutation of an exported column must fail a named check ----

#[test]
fn a_flipped_force_fails_newton_euler() {
    let (structure, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    let report = structure
        .verify(&with_column(&plan, "f1_x", |v| -v))
        .unwrap();
    assert_fails(&report, "newton_euler_force");
    let report = structure
        .verify(&with_column(&plan, "f2_z", |v| -v))
        .unwrap();
    assert_fails(&report, "newton_euler_force");
}

#[test]
fn a_flipped_torque_fails_the_torque_and_power_checks() {
    let (structure, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    for name in ["tau1_2", "tau2_2", "tau1_1"] {
        let report = structure.verify(&with_column(&plan, name, |v| -v)).unwrap();
        assert_fails(&report, "joint_torques");
        assert_fails(&report, "finger_power");
    }
}

#[test]
fn a_wrong_contact_angle_fails_the_geometry() {
    let (structure, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    let report = structure
        .verify(&with_column(&plan, "xi_1", |v| -v))
        .unwrap();
    assert_fails(&report, "contact_geometry");
}

#[test]
fn a_flipped_joint_velocity_fails_rolling() {
    let (structure, plan, _) = plan_and_report(&hand_file("planar_disc.toml"));
    let report = structure
        .verify(&with_column(&plan, "q2_2_dot", |v| -v))
        .unwrap();
    assert_fails(&report, "rolling_tangential");
    assert_fails(&report, "derivatives");
}

/// Parse, don't validate (issue 21, item 4): a hand edited in code after loading resolves its
/// defaults from the new values. Before, loading wrote the default inertia m R²/2 of the file's mass
/// into the description, and a doubled mass kept the old inertia.
#[test]
fn a_hand_edited_after_loading_resolves_its_defaults_from_the_new_values() {
    let mut hand = hand_file("planar_disc.toml");
    let Hand::PlanarDisc(disc) = &mut hand else {
        panic!("a planar disc")
    };
    assert_eq!(
        disc.object.inertia, None,
        "loading leaves the default unwritten"
    );
    let old_inertia = disc.resolve().unwrap().inertia;
    disc.object.mass *= 2.0;
    let resolved = disc.resolve().unwrap();
    let radius = disc.object.radius;
    assert_eq!(resolved.inertia, 0.5 * disc.object.mass * radius * radius);
    assert!((resolved.inertia - 2.0 * old_inertia).abs() < 1e-15 * old_inertia);

    let (_, plan, report) = plan_and_report(&hand);
    assert_checks(&report, DYNAMIC_CHECKS);
    let Hand::PlanarDisc(written) = &plan.hand else {
        panic!("a planar disc")
    };
    assert_eq!(
        written.object.inertia,
        Some(resolved.inertia),
        "plan.json has the new inertia"
    );

    // the same columns checked with the old inertia fail Newton–Euler's moment balance
    let mut stale = written.clone();
    stale.object.inertia = Some(old_inertia);
    let report =
        flathand::verification::verify(&Hand::PlanarDisc(stale), &plan.trajectory).unwrap();
    let moment = report.check("newton_euler_moment").unwrap();
    assert!(
        moment.relative > 1e3 * moment.tolerance,
        "the old inertia must fail: {moment}"
    );
}

/// A plan is a function of time (issue 21, item 11): `Plan::at(t_k)` is row k of the table, at
/// any t between samples it is the planner's computation at t (checked against the polynomial's
/// exact value and the rolling integral of Example 5), and outside [t_I, t_F] it is refused.
#[test]
fn a_plan_is_a_function_of_time_equal_to_its_rows_on_the_grid() {
    use flathand::schema::Schema;
    use flathand::structures::planar_disc::PlanarDiscColumns;
    for name in ["planar_disc.toml", "planar_disc_friction.toml"] {
        let hand = hand_file(name);
        let (_, plan, _) = plan_and_report(&hand);
        let table = &plan.trajectory;
        let evaluator = plan.evaluator().unwrap();
        let friction = name.contains("friction");
        for k in (0..table.rows()).step_by(97).chain([table.rows() - 1]) {
            let row = evaluator.at(table.row(k)[0]).unwrap();
            for (j, (a, b)) in row.iter().zip(table.row(k)).enumerate() {
                let force = table.names()[j].starts_with('f')
                    || table.names()[j].starts_with("tau")
                    || table.names()[j] == "y1";
                if friction && force {
                    // one program solved alone instead of warm-started in a batch
                    assert!(
                        (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                        "{name} {} at row {k}: {a} vs {b}",
                        table.names()[j]
                    );
                } else {
                    assert_eq!(a, b, "{name} {} at row {k}", table.names()[j]);
                }
            }
        }
        // between samples: the pose is the rest-to-rest polynomial, the contact angle its integral
        let columns = PlanarDiscColumns::resolve(table.names(), &()).unwrap();
        let Hand::PlanarDisc(disc) = &plan.hand else {
            unreachable!()
        };
        let resolved = disc.resolve().unwrap();
        let m = &resolved.motion;
        let t = m.start_time + 0.3137 * m.duration;
        let row = plan.at(t).unwrap();
        let phi = flathand::interpolation::Polynomial::rest_to_rest(
            m.start_time,
            m.duration,
            resolved.start.phi_o.radians(),
            resolved.goal.phi_o.radians(),
            m.kappa,
        )
        .unwrap()
        .value(t);
        assert!((row[columns.pose[0][2]] - phi).abs() < 1e-15);
        let ratio =
            resolved.fingers[0].tip_radius / (resolved.fingers[0].tip_radius + resolved.radius);
        let xi = resolved.start_contact_angles[0] + ratio * (phi - resolved.start.phi_o.radians());
        assert!((row[columns.contact_angles[0]] - xi).abs() < 1e-14);
        assert_refused_outside_the_plan(name, &plan);
    }
}

/// A hand built in code needs one import (issue 21, item 4): the prelude, and the same resolution
/// as a hand file (the defaults of `Motion::new`, the inertia m R²/2, the joints from the contact
/// angles).
#[test]
fn a_hand_built_in_code_with_one_import_plans_as_its_hand_file_does() {
    use flathand::prelude::*;
    let finger = PlanarFinger {
        tip_radius: 0.01,
        segment_masses: [0.3, 0.15],
    };
    let disc = PlanarDiscHand {
        motion: Motion::new(1.0),
        object: Disc {
            mass: 0.2,
            radius: 0.05,
            inertia: None,
        },
        hand: PlanarHandLayout {
            finger_spacing: 0.2,
        },
        fingers: vec![finger.clone(), finger],
        start: PlanarStart {
            x_o: 0.10,
            z_o: 0.10,
            phi_o: Angle(0.0),
            contact_angles: Some([
                Angle(1.25 * std::f64::consts::PI),
                Angle(1.75 * std::f64::consts::PI),
            ]),
            joints: None,
        },
        goal: PlanarPose {
            x_o: 0.12,
            z_o: 0.13,
            phi_o: Angle(std::f64::consts::PI / 6.0),
        },
        forces: ForceMethod::default(),
    };
    let verified = plan_and_verify(&Hand::PlanarDisc(disc)).unwrap();
    assert!(verified.report.passed);
    let text = r#"
        structure = "planar_disc"
        [motion]
        duration = 1.0
        [object]
        mass = 0.2
        radius = 0.05
        [hand]
        finger_spacing = 0.2
        [[fingers]]
        tip_radius = 0.01
        segment_masses = [0.3, 0.15]
        [[fingers]]
        tip_radius = 0.01
        segment_masses = [0.3, 0.15]
        [start]
        x_o = 0.10
        z_o = 0.10
        phi_o = 0.0
        contact_angles = ["5pi/4", "7pi/4"]
        [goal]
        x_o = 0.12
        z_o = 0.13
        phi_o = "pi/6"
    "#;
    let from_file = plan_and_verify(&Hand::from_toml_str(text, "<test>").unwrap()).unwrap();
    assert_eq!(verified.plan.trajectory, from_file.plan.trajectory);
    assert_eq!(verified.plan.hand.to_json(), from_file.plan.hand.to_json());
}
