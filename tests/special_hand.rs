//! The hand with special morphology (Examples 4 and 6 of seed 003) planned end to end and checked
//! with the shared harness; reference values that follow from the physics in closed form; and
//! mutations of the exported columns that each named check must catch.

mod common;

use common::*;
use flathand::figures::{self, Format, PlanFiles};
use flathand::forces::{min_norm, spatial_block};
use flathand::schema::Schema;
use flathand::structures::special_hand::{verify_table, SpecialHand, SpecialHandColumns};
use flathand::{Error, Hand, Plan};
use nalgebra::{SMatrix, SVector, Vector3};
use std::f64::consts::PI;

const G: f64 = 9.81;

/// The checks every special-hand plan must pass, beyond [`DYNAMIC_CHECKS`].
const SPECIAL_CHECKS: &[(&str, f64)] = &[
    ("contact_geometry", 1e-12),
    ("finger_power", 1e-9),
    ("contact_cosines", 1e-12),
    ("reintegration", 1e-9),
    ("roller_quadrature", 1e-9),
];

fn example_6_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/special_hand.toml"
    ))
    .unwrap()
}

fn value(plan: &Plan, row: usize, name: &str) -> f64 {
    let table = &plan.trajectory;
    table.row(row)[table
        .index(name)
        .unwrap_or_else(|| panic!("no column {name}"))]
}

/// A copy of `plan` with whole columns replaced.
fn with_columns(plan: &Plan, replaced: &[(String, Vec<f64>)]) -> Plan {
    let table = &plan.trajectory;
    let indices: Vec<usize> = replaced
        .iter()
        .map(|(n, _)| table.index(n).unwrap())
        .collect();
    let mut mutated = flathand::Table::with_capacity(table.names().to_vec(), table.rows());
    for i in 0..table.rows() {
        let mut row = table.row(i).to_vec();
        for (j, (_, values)) in indices.iter().zip(replaced) {
            row[*j] = values[i];
        }
        mutated.push_row(&row);
    }
    Plan {
        trajectory: mutated,
        ..plan.clone()
    }
}

#[test]
fn example_6_plans_and_verifies() {
    let hand = hand_file("special_hand.toml");
    let (_, plan, report) = plan_and_report(&hand);
    for check in &report.checks {
        println!(
            "{:<24} {:.3e} (tolerance {:.0e})",
            check.name, check.relative, check.tolerance
        );
    }
    assert_eq!(plan.trajectory.rows(), 1001);
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(&report, SPECIAL_CHECKS);
    // the goal is reached
    let last = plan.trajectory.rows() - 1;
    assert_eq!(value(&plan, last, "z_o"), 0.2);
    assert!((value(&plan, last, "phi") - PI / 6.0).abs() < 1e-15);
    assert!((value(&plan, last, "sigma1_2") + PI / 2.0).abs() < 1e-15);
}

/// docs/output-contract.md: the `special_hand` column contract, in its order, and 15 joint torques.
#[test]
fn columns_follow_the_contract_and_torques_csv_has_15_torques() {
    let (_, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let mut contract = vec!["t".to_string()];
    let pose = ["x_o", "y_o", "z_o", "phi", "theta", "psi"];
    for suffix in ["", "_dot", "_ddot"] {
        contract.extend(pose.iter().map(|c| format!("{c}{suffix}")));
    }
    for suffix in ["", "_dot"] {
        for i in 1..=3 {
            for j in 1..=2 {
                contract.push(format!("sigma{i}_{j}{suffix}"));
            }
        }
    }
    for suffix in ["", "_dot", "_ddot"] {
        for i in 1..=3 {
            for j in 1..=5 {
                contract.push(format!("q{i}_{j}{suffix}"));
            }
        }
    }
    for prefix in ["c", "f"] {
        for i in 1..=3 {
            for a in ["x", "y", "z"] {
                contract.push(format!("{prefix}{i}_{a}"));
            }
        }
    }
    let mut torques = Vec::new();
    for i in 1..=3 {
        for j in 1..=5 {
            torques.push(format!("tau{i}_{j}"));
        }
    }
    contract.extend(torques.iter().cloned());
    contract.extend((1..=3).map(|i| format!("cos_{i}")));
    assert_eq!(&plan.trajectory.names()[..contract.len()], &contract[..]);
    // the schema declares exactly the planner's header
    let (_, declared) = SpecialHandColumns::declare(&3).unwrap();
    assert_eq!(&declared[..], plan.trajectory.names());
    assert_eq!(plan.torque_columns(), torques);
    let csv = flathand::output::torques_csv(&plan.trajectory).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 16);
    assert_eq!(header[0], "t");
    assert_eq!(text.lines().count(), 1002);
}

/// Misprint 9: at t = 0 of Example 6 the contact vectors sum to zero, so the minimum-norm forces are
/// m g/3 upward on every finger; finger 3 (on top) pulls along the whole plan and the report says so.
#[test]
fn example_6_minimum_norm_forces_at_rest_and_the_pulling_finger() {
    let (_, plan, report) = plan_and_report(&hand_file("special_hand.toml"));
    let (mass, tip_radius) = (0.2, 0.02);
    let weight_share = mass * G / 3.0;
    for i in 1..=3 {
        assert!(value(&plan, 0, &format!("f{i}_x")).abs() < 1e-14);
        assert!(value(&plan, 0, &format!("f{i}_y")).abs() < 1e-14);
        assert!((value(&plan, 0, &format!("f{i}_z")) - weight_share).abs() < 1e-14);
    }
    // the sum of the contact vectors vanishes at t = 0 (Example 6's start)
    let mut sum = Vector3::zeros();
    for i in 1..=3 {
        let c = Vector3::new(
            value(&plan, 0, &format!("c{i}_x")),
            value(&plan, 0, &format!("c{i}_y")),
            value(&plan, 0, &format!("c{i}_z")),
        );
        sum += c - Vector3::new(0.1, 0.1, 0.1);
    }
    assert!(sum.norm() < 1e-16, "{sum}");
    // Figure 13: cos_1 = cos_2 = 0.5 (the normals of fingers 1, 2 rise at 30°), cos_3 = −1
    assert!((value(&plan, 0, "cos_1") - 0.5).abs() < 1e-14);
    assert!((value(&plan, 0, "cos_2") - 0.5).abs() < 1e-14);
    assert!((value(&plan, 0, "cos_3") + 1.0).abs() < 1e-14);
    let third = &report.contact_forces[2];
    assert!(!third.pushes_everywhere, "finger 3 pulls: (25) fails");
    assert!(third.min_normal_force < -0.5);
    let cos_3 = plan.trajectory.expect("cos_3");
    assert!(cos_3.iter().all(|c| *c < 0.0), "finger 3 pulls throughout");
    // torques at rest (docs/output-contract.md): τ_i1 = M_i1 g + m g/3, τ_i2 = τ_i3 = 0, and the rollers hold
    // the moment of the contact force about the tip centre, t × f = r (m g/3) n × e_z
    let carried = 0.3 + 0.2 + 0.1 + 0.05;
    let contacts = [(7.0 * PI / 6.0, -PI / 4.0), (11.0 * PI / 6.0, -PI / 4.0)];
    for (i, (s1, s2)) in contacts.iter().enumerate() {
        let i = i + 1;
        let n = -Vector3::new(s1.cos() * s2.cos(), s1.cos() * s2.sin(), s1.sin());
        assert!(
            (value(&plan, 0, &format!("tau{i}_1")) - (carried * G + weight_share)).abs() < 1e-13
        );
        assert!(value(&plan, 0, &format!("tau{i}_2")).abs() < 1e-14);
        assert!(value(&plan, 0, &format!("tau{i}_3")).abs() < 1e-14);
        let moment = tip_radius * weight_share * n.cross(&Vector3::z());
        assert!((value(&plan, 0, &format!("tau{i}_4")) - moment.x).abs() < 1e-15);
        assert!((value(&plan, 0, &format!("tau{i}_5")) - moment.y).abs() < 1e-15);
    }
    assert!(value(&plan, 0, "tau3_4").abs() < 1e-15 && value(&plan, 0, "tau3_5").abs() < 1e-15);
    let json = report.to_json();
    assert!(json.contains("\"pushes_everywhere\": false"));
}

/// A tip rolling over a ball at rest along a meridian (σ₂ = 0, below the equator) with rollers about
/// x and y: rolling without slipping gives r ω_tip × u = (R + r) σ̇₁ ∂u/∂σ₁, so ω_tip =
/// −(R + r)/r σ̇₁ e_y: q̇₄ = 0 and q₅(T) − q₅(0) = −(R + r)/r Δσ₁. A sign slip in (69) flips it.
#[test]
fn a_tip_rolling_over_a_resting_ball_turns_by_the_radius_ratio() {
    let text = example_6_text()
        .replace(
            "orientation = [\"pi/6\", \"pi/8\", \"-pi/8\"]",
            "orientation = [0.0, 0.0, 0.0]",
        )
        .replace("position = [0.15, 0.15, 0.2]", "position = [0.1, 0.1, 0.1]")
        .replace(
            "contacts = [[\"7pi/6\", \"-pi/4\"], [\"11pi/6\", \"-pi/4\"], [\"pi/2\", \"-pi/4\"]]",
            "contacts = [[\"-pi/3\", 0.0], [\"11pi/6\", \"3pi/4\"], [\"pi/2\", \"-pi/4\"]]",
        )
        .replace(
            "contacts = [[\"7pi/6\", \"-pi/2\"], [\"11pi/6\", \"-pi/4\"], [\"pi/2\", \"-pi/4\"]]",
            "contacts = [[\"-pi/6\", 0.0], [\"11pi/6\", \"3pi/4\"], [\"pi/2\", \"-pi/4\"]]",
        );
    let (_, plan, report) = plan_and_report(&hand(&text));
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(&report, SPECIAL_CHECKS);
    let last = plan.trajectory.rows() - 1;
    let (radius, tip) = (0.1, 0.02);
    let expected = -(radius + tip) / tip * (PI / 6.0);
    assert!(
        (value(&plan, last, "q1_5") - expected).abs() < 1e-12,
        "{}",
        value(&plan, last, "q1_5")
    );
    for q in plan.trajectory.expect("q1_4") {
        assert!(q.abs() < 1e-14);
    }
    // the other fingers do not move
    for name in ["q2_4", "q2_5", "q3_4", "q3_5", "q2_1_dot", "q3_3_dot"] {
        assert!(
            plan.trajectory.expect(name).iter().all(|v| v.abs() < 1e-14),
            "{name}"
        );
    }
}

/// A pure translation with fixed contacts: the tips translate with the ball and do not turn.
#[test]
fn a_translated_ball_needs_no_rolling() {
    let text = example_6_text()
        .replace(
            "orientation = [\"pi/6\", \"pi/8\", \"-pi/8\"]",
            "orientation = [0.0, 0.0, 0.0]",
        )
        .replace(
            "contacts = [[\"7pi/6\", \"-pi/2\"]",
            "contacts = [[\"7pi/6\", \"-pi/4\"]",
        );
    let (_, plan, report) = plan_and_report(&hand(&text));
    assert_checks(&report, DYNAMIC_CHECKS);
    for i in 1..=3 {
        for j in [4, 5] {
            let q = plan.trajectory.expect(&format!("q{i}_{j}_dot"));
            assert!(q.iter().all(|v| v.abs() < 1e-14));
        }
        // q̇_i1 = ż_o: the tip centre moves with the ball
        let (a, b) = (
            plan.trajectory.expect(&format!("q{i}_1_dot")),
            plan.trajectory.expect("z_o_dot"),
        );
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-15));
    }
}

fn four_fingers() -> Hand {
    hand_file("special_hand_four_fingers.toml")
}

#[test]
fn a_four_finger_hand_plans_and_verifies() {
    let (_, plan, report) = plan_and_report(&four_fingers());
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(&report, SPECIAL_CHECKS);
    assert_eq!(plan.torque_columns().len(), 20);
    assert_eq!(report.contact_forces.len(), 4);
}

/// Two antipodal fingers on the equator, the ball turning about z only: B (6×6) has rank 5, the
/// required wrench has no moment about the grasp axis, and the pseudo-inverse gives the
/// minimum-norm forces.
const TWO_FINGERS: &str = r#"
structure = "special_hand"
[motion]
duration = 1.0
samples = 401
[object]
mass = 0.2
radius = 0.1
[[fingers]]
base = [-0.2, 0.1, 0.0]
tip_radius = 0.02
segment_masses = [0.3, 0.2, 0.1]
tip_mass = 0.05
roller_axes = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[[fingers]]
base = [0.4, 0.1, 0.0]
tip_radius = 0.02
segment_masses = [0.3, 0.2, 0.1]
tip_mass = 0.05
roller_axes = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[start]
position = [0.1, 0.1, 0.1]
orientation = [0.0, 0.0, 0.0]
contacts = [[0.0, 0.0], [0.0, "pi"]]
[goal]
position = [0.12, 0.08, 0.15]
orientation = ["pi/6", 0.0, 0.0]
contacts = [[0.0, 0.2], [0.0, "pi + 0.2"]]
"#;

#[test]
fn a_two_finger_hand_plans_and_verifies() {
    let text = TWO_FINGERS.replace("\"pi + 0.2\"", &format!("{:?}", PI + 0.2));
    let (_, plan, report) = plan_and_report(&hand(&text));
    assert_checks(&report, DYNAMIC_CHECKS);
    assert_checks(&report, SPECIAL_CHECKS);
    assert_eq!(plan.torque_columns().len(), 10);
    // no squeeze: the forces have no component along the grasp axis
    for k in [0, 200, 400] {
        let axis = Vector3::new(
            value(&plan, k, "c1_x") - value(&plan, k, "c2_x"),
            value(&plan, k, "c1_y") - value(&plan, k, "c2_y"),
            value(&plan, k, "c1_z") - value(&plan, k, "c2_z"),
        );
        let f1 = Vector3::new(
            value(&plan, k, "f1_x"),
            value(&plan, k, "f1_y"),
            value(&plan, k, "f1_z"),
        );
        let f2 = Vector3::new(
            value(&plan, k, "f2_x"),
            value(&plan, k, "f2_y"),
            value(&plan, k, "f2_z"),
        );
        assert!((f1 - f2).dot(&axis).abs() < 1e-12);
    }
}

/// Two fingers cannot twist the ball about the line through their contacts: refused with the time.
#[test]
fn a_two_finger_twist_about_the_grasp_axis_is_refused() {
    let text = TWO_FINGERS
        .replace("\"pi + 0.2\"", &format!("{:?}", PI))
        .replace("contacts = [[0.0, 0.2]", "contacts = [[0.0, 0.0]")
        .replace(
            "orientation = [\"pi/6\", 0.0, 0.0]",
            "orientation = [0.0, 0.0, \"pi/6\"]",
        );
    let structure = flathand::structures::build(&hand(&text)).unwrap();
    match structure.plan() {
        Err(Error::Singular { time, reason }) => {
            assert!(time > 0.0 && time < 1.0);
            assert!(reason.contains("line through them"), "{reason}");
        }
        other => panic!("expected a singular wrench, got {:?}", other.map(|_| ())),
    }
}

/// Loss of rank in (69): finger 3 touches the top of the ball (n = −e_z) and its rollers turn about
/// x and z, so the normal lies in the roller plane.
#[test]
fn rollers_in_the_plane_of_the_normal_are_refused_naming_the_finger() {
    let text = example_6_text();
    let mut count = 0;
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("roller_axes") {
                count += 1;
                if count == 3 {
                    return "roller_axes = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]".to_string();
                }
            }
            l.to_string()
        })
        .collect::<Vec<_>>()
        .join("\n");
    let structure = flathand::structures::build(&hand(&text)).unwrap();
    match structure.plan() {
        Err(Error::Singular { time, reason }) => {
            assert_eq!(time, 0.0);
            assert!(
                reason.contains("finger 3") && reason.contains("(69)"),
                "{reason}"
            );
        }
        other => panic!(
            "expected a singular rolling system, got {:?}",
            other.map(|_| ())
        ),
    }
}

#[test]
fn bad_hands_are_refused_naming_the_field() {
    let text = example_6_text();
    let cases = [
        (
            text.replace(
                "roller_axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]   # MODEL",
                "roller_axes = [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]   #",
            ),
            "fingers[0].roller_axes",
        ),
        (
            text.replace("contacts = [[\"7pi/6\", \"-pi/2\"], ", "contacts = ["),
            "goal.contacts",
        ),
        (
            text.replace("radius = 0.1 ", "radius = 0.0 "),
            "object.radius",
        ),
        (
            text.replace(
                "tip_radius = 0.02                # r",
                "tip_radius = -1.0 #",
            ),
            "fingers[0].tip_radius",
        ),
        (
            text.replace("[\"pi/2\", \"-pi/4\"]]   #", "[\"7pi/6\", \"-pi/4\"]]   #"),
            "start.contacts",
        ),
    ];
    for (bad, field) in cases {
        assert_ne!(bad, text, "the edit for {field} did not apply");
        match Hand::from_toml_str(&bad, "bad.toml") {
            Err(e) => assert!(e.to_string().contains(field), "{e} should name {field}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    // one finger is not a hand
    let one = TWO_FINGERS
        .replace("\"pi + 0.2\"", "3.3")
        .replacen("[[fingers]]\nbase = [0.4, 0.1, 0.0]\ntip_radius = 0.02\nsegment_masses = [0.3, 0.2, 0.1]\ntip_mass = 0.05\nroller_axes = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n", "", 1);
    let e = Hand::from_toml_str(&one, "one.toml").unwrap_err();
    assert!(e.to_string().contains("at least two fingers"), "{e}");
}

// ---- the checks catch sign slips: each mutation of the exported columns must fail a named check ----

#[test]
fn a_flipped_roller_rate_fails_rolling() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    for name in ["q1_4_dot", "q1_5_dot", "q2_4_dot", "q3_5_dot"] {
        let report = structure.verify(&with_column(&plan, name, |v| -v)).unwrap();
        assert_fails(&report, "rolling_tangential");
    }
    // both rates of a finger flipped: (69) with the sign of its right-hand side slipped
    let flipped = with_column(&with_column(&plan, "q1_4_dot", |v| -v), "q1_5_dot", |v| -v);
    let report = structure.verify(&flipped).unwrap();
    assert_fails(&report, "rolling_tangential");
    assert_fails(&report, "derivatives");
    // (the finger's power balance holds joint by joint for the rollers, (τ − I q̈ − a·(t×f)) q̇ = 0,
    // so it cannot see a rate sign: rolling and the derivative check do)
}

#[test]
fn a_wrong_roller_angle_fails_the_reintegration() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let report = structure
        .verify(&with_column(&plan, "q2_5", |v| -v))
        .unwrap();
    assert_fails(&report, "roller_quadrature");
}

#[test]
fn a_flipped_prismatic_velocity_fails_rolling() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let report = structure
        .verify(&with_column(&plan, "q2_3_dot", |v| -v))
        .unwrap();
    assert_fails(&report, "rolling_tangential");
    assert_fails(&report, "derivatives");
}

#[test]
fn a_flipped_torque_fails_the_torque_and_power_checks() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    for name in ["tau1_1", "tau1_2", "tau2_3", "tau1_4", "tau3_5", "tau2_5"] {
        let report = structure.verify(&with_column(&plan, name, |v| -v)).unwrap();
        assert_fails(&report, "joint_torques");
        assert_fails(&report, "finger_power");
    }
}

#[test]
fn a_flipped_force_fails_newton_euler() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    for name in ["f1_x", "f2_y", "f3_z"] {
        let report = structure.verify(&with_column(&plan, name, |v| -v)).unwrap();
        assert_fails(&report, "newton_euler_force");
    }
}

/// Forces computed with wrong moment rows of B — [−r_i×] (a sign slip) or object-frame contact
/// vectors (misprint 5) — still balance the force rows but not the moments.
#[test]
fn forces_from_wrong_moment_rows_fail_newton_euler_moment() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let table = &plan.trajectory;
    let rows = table.rows();
    for mutation in ["sign", "object frame"] {
        let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
        for i in 1..=3 {
            for a in ["x", "y", "z"] {
                columns.push((format!("f{i}_{a}"), vec![0.0; rows]));
            }
        }
        for k in 0..rows {
            let p = Vector3::new(
                value(&plan, k, "x_o"),
                value(&plan, k, "y_o"),
                value(&plan, k, "z_o"),
            );
            let angles = Vector3::new(
                value(&plan, k, "phi"),
                value(&plan, k, "theta"),
                value(&plan, k, "psi"),
            );
            let rotation = flathand::rotations::rpy_matrix(&angles);
            let blocks: Vec<SMatrix<f64, 6, 3>> = (1..=3)
                .map(|i| {
                    let c = Vector3::new(
                        value(&plan, k, &format!("c{i}_x")),
                        value(&plan, k, &format!("c{i}_y")),
                        value(&plan, k, &format!("c{i}_z")),
                    );
                    let r = c - p;
                    match mutation {
                        "sign" => spatial_block(&-r),
                        _ => spatial_block(&(rotation.transpose() * r)),
                    }
                })
                .collect();
            // the true wrench, recomputed from the exported forces with the correct B
            let mut wrench = SVector::<f64, 6>::zeros();
            for i in 1..=3 {
                let f = Vector3::new(
                    value(&plan, k, &format!("f{i}_x")),
                    value(&plan, k, &format!("f{i}_y")),
                    value(&plan, k, &format!("f{i}_z")),
                );
                let c = Vector3::new(
                    value(&plan, k, &format!("c{i}_x")),
                    value(&plan, k, &format!("c{i}_y")),
                    value(&plan, k, &format!("c{i}_z")),
                );
                wrench += spatial_block(&(c - p)) * f;
            }
            let mut forces = [Vector3::zeros(); 3];
            min_norm(&blocks, &wrench, &mut forces).unwrap();
            for (i, f) in forces.iter().enumerate() {
                for a in 0..3 {
                    columns[3 * i + a].1[k] = f[a];
                }
            }
        }
        let report = structure.verify(&with_columns(&plan, &columns)).unwrap();
        assert_fails(&report, "newton_euler_moment");
        assert!(
            report.check("newton_euler_force").unwrap().passed,
            "{mutation}: force rows stay right"
        );
    }
}

#[test]
fn a_moved_contact_fails_geometry_and_the_moment_balance() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let report = structure
        .verify(&with_column(&plan, "c2_y", |v| v + 1e-3))
        .unwrap();
    assert_fails(&report, "contact_geometry");
    assert_fails(&report, "newton_euler_moment");
    let report = structure
        .verify(&with_column(&plan, "sigma1_2", |v| -v))
        .unwrap();
    assert_fails(&report, "contact_geometry");
}

#[test]
fn a_wrong_cosine_fails() {
    let (structure, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let report = structure
        .verify(&with_column(&plan, "cos_3", |v| -v))
        .unwrap();
    assert_fails(&report, "contact_cosines");
}

#[test]
fn every_kappa_plans_and_verifies() {
    let text = example_6_text();
    for kappa in [1, 2, 3, 6] {
        let text = text
            .replace("kappa = 4 ", &format!("kappa = {kappa} "))
            .replace("samples = 1001", "samples = 501");
        let (_, _, report) = plan_and_report(&hand(&text));
        assert_checks(&report, DYNAMIC_CHECKS);
        assert_checks(&report, SPECIAL_CHECKS);
    }
}

/// The roller angles are integrated on a subdivided grid when few samples are written, so a coarse
/// plan is as accurate as a fine one (the rule on the 10 sample intervals alone would miss by ≈ 1e-7):
/// at the coarse plan's times its roller angles are the 1001-sample plan's.
#[test]
fn a_coarse_plan_keeps_accurate_roller_angles() {
    let text = example_6_text().replace("kappa = 4 ", "kappa = 8 ");
    let (_, fine, _) = plan_and_report(&hand(&text));
    let text = text.replace("samples = 1001", "samples = 11");
    let (_, plan, report) = plan_and_report(&hand(&text));
    assert_eq!(plan.trajectory.rows(), 11);
    for i in 1..=3 {
        for j in [4, 5] {
            let name = format!("q{i}_{j}");
            let (coarse, reference) =
                (plan.trajectory.expect(&name), fine.trajectory.expect(&name));
            for k in 0..11 {
                let (a, b) = (coarse[k], reference[100 * k]);
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "{name} at row {k}: {a} vs {b}"
                );
            }
        }
    }
    assert!(report.check("roller_quadrature").unwrap().passed);
    // (the harness's finite-difference check of the derivatives is not meant for 11 samples)
    for name in [
        "reintegration",
        "rolling_tangential",
        "newton_euler_moment",
        "joint_torques",
    ] {
        assert!(report.check(name).unwrap().passed, "{name}");
    }
}

/// The schema: 1 + 21 + 40 m columns, each named once; a reader of a table without the derived
/// columns (or the not-checked ones) gets `None` for them, and a missing required column is an
/// error naming it.
#[test]
fn the_schema_resolves_tables_without_their_derived_columns() {
    for m in [2, 3, 7] {
        let (written, names) = SpecialHandColumns::declare(&m).unwrap();
        assert_eq!(names.len(), 22 + 40 * m);
        let last = written.fingers[m - 1].torques[4];
        assert_eq!(names[last.index()], format!("tau{m}_5"));
        let derived = |n: &str| n.starts_with("cos_") || n.starts_with('d') || n.starts_with('n');
        let kept: Vec<String> = names.iter().filter(|n| !derived(n)).cloned().collect();
        let read = SpecialHandColumns::resolve(&kept, &m).unwrap();
        for f in &read.fingers {
            assert!(f.cosine.is_none() && f.tip.is_none() && f.normal.is_none());
            assert!(f.contact.is_some() && f.squared_force.is_some());
        }
        assert_eq!(read.fingers[0].force, written.fingers[0].force);
        let without_y = &names[..names.len() - 1];
        let read = SpecialHandColumns::resolve(without_y, &m).unwrap();
        assert!(read.fingers[m - 1].squared_force.is_none());
        let without_sigma: Vec<String> =
            names.iter().filter(|n| *n != "sigma2_1").cloned().collect();
        let error = SpecialHandColumns::resolve(&without_sigma, &m).unwrap_err();
        assert!(
            matches!(&error, Error::Column { column, .. } if column == "sigma2_1"),
            "{error}"
        );
    }
}

/// The defaults are resolved from the current values: a hand loaded from its file and then given
/// twice the mass is planned with the inertia (2/5)(2m)R² of the new mass. Checked from the
/// columns: the plan balances the moments with that inertia, and the same columns checked with the
/// inertia of the old mass (what a default filled in at loading would give) fail the moment
/// balance while the forces still balance.
#[test]
fn a_loaded_hand_edited_in_code_uses_the_defaults_of_its_new_values() {
    let Hand::SpecialHand(mut hand) = hand_file("special_hand.toml") else {
        panic!("a special hand")
    };
    assert_eq!(hand.object.inertia, None, "loading fills no default in");
    let (mass, radius) = (hand.object.mass, hand.object.radius);
    hand.object.mass = 2.0 * mass;
    let resolved = hand.resolve().unwrap();
    let expected = 0.4 * (2.0 * mass) * radius * radius;
    assert_eq!(resolved.object.inertia, [expected; 3]);
    let hand = Hand::SpecialHand(hand);
    let (structure, plan, report) = plan_and_report(&hand);
    assert_checks(&report, DYNAMIC_CHECKS);
    let Hand::SpecialHand(written) = &plan.hand else {
        panic!("a special hand")
    };
    assert_eq!(written.object.inertia, Some([expected; 3]));
    assert_eq!(written.object.mass, 2.0 * mass);
    // the same plan held to the old mass's inertia
    let mut stale = written.clone();
    stale.object.inertia = Some([0.4 * mass * radius * radius; 3]);
    let report = verify_table(&stale, &plan.trajectory).unwrap();
    assert_fails(&report, "newton_euler_moment");
    assert!(report.check("newton_euler_force").unwrap().passed);
    // and the structure's own check of it passes
    assert!(structure.verify(&plan).unwrap().passed);
}

/// `description()` writes every default out, and resolving it gives the same resolved hand,
/// also for roller axes that are normalised on reading.
#[test]
fn a_resolved_description_resolves_to_itself() {
    let tilted = example_6_text().replacen(
        "roller_axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]   # MODEL",
        "roller_axes = [[1.0, 1.0, 0.0], [-3.0, 3.0, 0.5]]   #",
        1,
    );
    assert_ne!(tilted, example_6_text());
    for hand in [
        hand_file("special_hand.toml"),
        hand_file("special_hand_four_fingers.toml"),
        hand_file("special_hand_friction.toml"),
        common::hand(&tilted),
    ] {
        let Hand::SpecialHand(hand) = hand else {
            panic!("a special hand")
        };
        let resolved = hand.resolve().unwrap();
        let description = resolved.description();
        assert!(description.object.inertia.is_some());
        assert!(description.fingers.iter().all(|f| f.tip_inertia.is_some()));
        assert!(description.start.roller_angles.is_some());
        assert_eq!(description.resolve().unwrap(), resolved);
        // through plan.json's text too
        let json = Hand::SpecialHand(description).to_json();
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        let mut value = value.as_object().unwrap().clone();
        value.remove("structure");
        let read: SpecialHand = serde_json::from_value(value.into()).unwrap();
        assert_eq!(read.resolve().unwrap(), resolved);
    }
    let Hand::SpecialHand(hand) = common::hand(&tilted) else {
        panic!("a special hand")
    };
    let axes = hand.resolve().unwrap().fingers[0].roller_axes;
    let half = std::f64::consts::FRAC_1_SQRT_2;
    assert!((axes[0][0] - half).abs() < 1e-15 && (axes[0][1] - half).abs() < 1e-15);
    for axis in axes {
        let length = axis.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((length - 1.0).abs() <= 4.0 * f64::EPSILON);
    }
}

/// Figure 13 and the animation of a plan whose table lacks the derived columns (contact points,
/// cosines, normals, tip centres) recompute them: the pictures are those of the full plan.
#[test]
fn pictures_of_a_plan_without_its_derived_columns_are_the_same() {
    let (_, plan, _) = plan_and_report(&hand_file("special_hand.toml"));
    let parameters: serde_json::Value = serde_json::from_str(&plan.hand.to_json()).unwrap();
    let full = &plan.trajectory;
    let derived = |n: &str| {
        ["c", "cos_", "n", "d"].iter().any(|p| {
            n.strip_prefix(p)
                .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
        })
    };
    let keep: Vec<usize> = (0..full.columns())
        .filter(|&j| !derived(&full.names()[j]))
        .collect();
    assert_eq!(keep.len(), full.columns() - 30);
    let names = keep.iter().map(|&j| full.names()[j].clone()).collect();
    let mut thin = flathand::Table::with_capacity(names, full.rows());
    for k in 0..full.rows() {
        thin.push_row(&keep.iter().map(|&j| full.row(k)[j]).collect::<Vec<_>>());
    }
    let dir = std::path::Path::new("special_hand");
    let [full, thin] =
        [full.clone(), thin].map(|table| PlanFiles::new(dir, parameters.clone(), table).unwrap());
    let list = figures::figures(&full).unwrap();
    let cosines = list
        .iter()
        .find(|f| f.name == "figure13_force_normal_cosines")
        .unwrap();
    assert_eq!(
        figures::render(&thin, cosines, Format::Svg).unwrap(),
        figures::render(&full, cosines, Format::Svg).unwrap()
    );
    assert_eq!(
        figures::animation_svg(&thin).unwrap(),
        figures::animation_svg(&full).unwrap()
    );
}

/// ∫_a^b f by an n-point Gauss–Legendre rule, one value per finger and roller.
fn gauss_legendre(n: usize, a: f64, b: f64, mut f: impl FnMut(f64) -> Vec<f64>) -> Vec<f64> {
    let rule = flathand::quadrature::GaussLegendre::new(n);
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum: Vec<f64> = Vec::new();
    for (x, w) in rule.nodes().iter().zip(rule.weights()) {
        let values = f(mid + half * x);
        sum.resize(values.len(), 0.0);
        for (s, v) in sum.iter_mut().zip(values) {
            *s += w * v;
        }
    }
    sum.iter().map(|s| s * half).collect()
}

/// Whether a column depends on the contact forces (`f{i}_*`, `tau{i}_*`, `cos_{i}`, `y{i}`).
fn is_force_column(name: &str) -> bool {
    let digit_after = |prefix: &str| {
        name.strip_prefix(prefix)
            .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
    };
    digit_after("f") || digit_after("tau") || digit_after("y") || name.starts_with("cos_")
}

/// A plan of the special hand is a function of time (issue 21, item 11), for Example 6, the
/// four-finger hand, the friction-cone hand and Example 6 on an 11-sample grid (where the roller
/// quadrature takes 20 sub-intervals per sample interval):
/// * `Plan::at(t_k)` is row k in every column: bit for bit, except the force-dependent columns of
///   the friction-cone hand (one cone program at t_k alone against the plan's batch, whose
///   solvers are reused from sample to sample), whose forces agree to 5e-6 of the largest force
///   component (measured 1.8e-6: the solver's tolerance, the spread between the batch solved with
///   reused and with fresh solvers) and the torques, `y{i}` and `cos_{i}` to that propagated;
/// * between samples the pose `x_o … psi` and the contact coordinates `sigma{i}_j` with their
///   rates are their rest-to-rest polynomials (70), evaluated here with `Polynomial`;
/// * the roller angles `q{i}_4`, `q{i}_5` between samples are row k's plus a 16-point
///   Gauss–Legendre quadrature of the rate columns `q{i}_4_dot`, `q{i}_5_dot` evaluated through
///   `at()` (the rates (69) at each node, independent of any quadrature) over [t_k, t], to 1e-14 of
///   the largest roller angle of the plan: the planner's Hermite–Lobatto rule (exact to degree 5,
///   error ≈ h⁷ max|f⁽⁶⁾|/604800 on sub-intervals h ≤ T/200) and the 16-point rule (exact to degree
///   31) both truncate far below that on a sub-interval, so what remains is rounding of a sum of
///   angles of that scale (~45 ulp); mid-plan the increment is ≥ 1e3 times the tolerance, so a
///   flipped sign of the continuation fails;
/// * t outside [t_I, t_F] is `Error::OutsidePlan` (exit 2), a NaN time is refused, and a table
///   that is not a plan of the hand is `Error::Column` (exit 2).
#[test]
fn a_plan_is_a_function_of_time_equal_to_its_rows_on_the_grid() {
    use flathand::interpolation::Polynomial;
    let example_6 = example_6_text();
    let cases = [
        ("special_hand", hand(&example_6)),
        ("four_fingers", four_fingers()),
        ("friction", hand_file("special_hand_friction.toml")),
        (
            "special_hand, 11 samples",
            hand(&example_6.replace("samples = 1001", "samples = 11")),
        ),
    ];
    for (name, hand) in cases {
        let (_, plan, _) = plan_and_report(&hand);
        let table = &plan.trajectory;
        let Hand::SpecialHand(description) = &plan.hand else {
            unreachable!()
        };
        let resolved = description.resolve().unwrap();
        let friction = name == "friction";
        let evaluator = plan.evaluator().unwrap();
        let at = |t: f64| evaluator.at(t).unwrap();
        let column = |n: &str| {
            table
                .index(n)
                .unwrap_or_else(|| panic!("{name}: no column {n}"))
        };
        // at the samples: row k
        let scales: Vec<f64> = (0..table.columns())
            .map(|j| (0..table.rows()).fold(0.0, |m: f64, k| m.max(table.row(k)[j].abs())))
            .collect();
        // friction cones: the forces to 5e-6 of the largest force component F (the cone programs
        // are solved to Clarabel's default tolerances: the planner's own batch solved with fresh
        // instead of reused solvers moves the forces by 1.8e-6 F, and so does one program at t_k
        // alone), and what is computed from them to that change propagated: τ_i1..3 add f_i,
        // τ_i4,5 add a·(t_i × f_i) with |t_i| = r, y_i = |f_i|², cos_i = f_i·n_i/|f_i|
        let force_scale = (1..=resolved.fingers.len())
            .flat_map(|i| ["x", "y", "z"].map(|a| scales[column(&format!("f{i}_{a}"))]))
            .fold(0.0_f64, f64::max);
        let force_tolerance = 5e-6 * force_scale;
        let sensitivity = |column_name: &str, row: &[f64]| -> f64 {
            let finger: usize = column_name
                .trim_start_matches(|c: char| !c.is_ascii_digit())
                .split('_')
                .next()
                .and_then(|d| d.parse().ok())
                .unwrap();
            let norm = ["x", "y", "z"]
                .map(|a| row[column(&format!("f{finger}_{a}"))])
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt();
            let r = resolved.fingers[finger - 1].tip_radius;
            let delta = 3f64.sqrt() * force_tolerance;
            if column_name.starts_with("cos_") {
                2.0 * delta / norm
            } else if column_name.starts_with('y') {
                (2.0 * norm + delta) * delta
            } else if column_name.ends_with("_4") || column_name.ends_with("_5") {
                r * delta
            } else {
                force_tolerance
            }
        };
        let mut worst_force = 0.0_f64;
        for k in 0..table.rows() {
            let row = at(table.row(k)[0]);
            for (j, (a, b)) in row.iter().zip(table.row(k)).enumerate() {
                let column_name = &table.names()[j];
                if friction && is_force_column(column_name) {
                    if column_name.starts_with('f') {
                        worst_force = worst_force.max((a - b).abs() / force_scale);
                    }
                    assert!(
                        (a - b).abs() <= sensitivity(column_name, table.row(k)),
                        "{name} {column_name} at row {k}: {a} vs {b}"
                    );
                } else {
                    assert_eq!(a.to_bits(), b.to_bits(), "{name} {column_name} at row {k}");
                }
            }
        }
        // between samples
        let motion = &resolved.motion;
        let (t0, duration) = (motion.start_time, motion.duration);
        let h = duration / (motion.samples - 1) as f64;
        let rest_to_rest = |from: f64, to: f64| {
            Polynomial::rest_to_rest(t0, duration, from, to, motion.kappa).unwrap()
        };
        let (start, goal) = (&resolved.start, &resolved.goal);
        let mut flat: Vec<(String, Polynomial)> = Vec::new();
        for (i, n) in ["x_o", "y_o", "z_o"].iter().enumerate() {
            flat.push((
                n.to_string(),
                rest_to_rest(start.position[i], goal.position[i]),
            ));
        }
        for (i, n) in ["phi", "theta", "psi"].iter().enumerate() {
            let (from, to) = (
                start.orientation[i].radians(),
                goal.orientation[i].radians(),
            );
            flat.push((n.to_string(), rest_to_rest(from, to)));
        }
        for (i, (from, to)) in start.contacts.iter().zip(&goal.contacts).enumerate() {
            for j in 0..2 {
                let p = rest_to_rest(from[j].radians(), to[j].radians());
                flat.push((format!("sigma{}_{}", i + 1, j + 1), p));
            }
        }
        let fingers = resolved.fingers.len();
        let rollers: Vec<(usize, usize)> = (1..=fingers)
            .flat_map(|i| {
                [4, 5].map(|j| {
                    (
                        column(&format!("q{i}_{j}")),
                        column(&format!("q{i}_{j}_dot")),
                    )
                })
            })
            .collect();
        let roller_scale = rollers
            .iter()
            .fold(0.0_f64, |m, &(angle, _)| m.max(scales[angle]));
        let tolerance = 1e-14 * roller_scale;
        let mut worst = 0.0_f64;
        let last = motion.samples - 1;
        for fraction in [0.137, 0.5, 0.861] {
            for k in [0, last / 3, last / 2, last - 1] {
                let t_k = table.row(k)[0];
                let t = t_k + fraction * h;
                let row = at(t);
                assert_eq!(row[0], t, "{name}: t");
                for (n, p) in &flat {
                    let (value, rate) = (row[column(n)], row[column(&format!("{n}_dot"))]);
                    assert!(
                        (value - p.value(t)).abs() <= 1e-14 * (1.0 + value.abs()),
                        "{name} {n} at {t}: {value} vs {}",
                        p.value(t)
                    );
                    assert!(
                        (rate - p.derivative(t, 1)).abs() <= 1e-13 * (1.0 + rate.abs()),
                        "{name} {n}_dot at {t}"
                    );
                }
                let increments = gauss_legendre(16, t_k, t, |tau| {
                    let r = at(tau);
                    rollers.iter().map(|&(_, rate)| r[rate]).collect()
                });
                let mut largest_increment = 0.0_f64;
                for (&(angle, _), increment) in rollers.iter().zip(&increments) {
                    let error = row[angle] - (table.row(k)[angle] + increment);
                    worst = worst.max(error.abs() / roller_scale);
                    assert!(
                        error.abs() <= tolerance,
                        "{name} {} at {t}: {error:e} rad (increment {increment:e})",
                        table.names()[angle]
                    );
                    largest_increment = largest_increment.max(increment.abs());
                }
                if k == last / 3 || k == last / 2 {
                    assert!(
                        largest_increment >= 1e3 * tolerance,
                        "{name}: increment {largest_increment:e} rad"
                    );
                }
            }
        }
        eprintln!(
            "{name}: roller continuation within {worst:.1e} of the largest angle, \
             forces at the samples within {worst_force:.1e} of the largest"
        );
        let end = motion.end_time();
        assert_refused_outside_the_plan(name, &plan);
        if !friction {
            assert_eq!(plan.at(end).unwrap(), table.row(table.rows() - 1));
        }
        // the roller angles continue from the table: one that is not this hand's plan is refused
        let mut other = plan.clone();
        other.trajectory = flathand::Table::with_capacity(vec!["t".into(), "x_o".into()], 1);
        let error = other.at(0.5 * (t0 + end)).unwrap_err();
        assert!(matches!(error, Error::Column { .. }), "{name}: {error}");
        assert_eq!(error.exit_code(), 2);
    }
}
