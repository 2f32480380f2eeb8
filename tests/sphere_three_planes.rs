//! The sphere between three planes (Example 2, Proposition 5, Section 4.3 of seed 003): the paper's
//! case with R = 1 cm, closed-form integral variables, errors, and mutations caught by named checks.

mod common;

use common::*;
use flathand::{Error, Hand};
use std::f64::consts::PI;

fn text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/sphere_three_planes.toml"
    ))
    .unwrap()
}

const THREE_PLANE_CHECKS: &[(&str, f64)] = &[
    ("quadrature", 1e-12),
    ("contact_geometry", 1e-12),
    ("inputs", 1e-12),
];

#[test]
fn paper_case_verifies() {
    let hand = hand_file("sphere_three_planes.toml");
    let Hand::SphereThreePlanes(h) = &hand else {
        panic!("wrong structure")
    };
    // Section 4.3: "a sphere of radius R = 1cm"
    assert_eq!(h.object.radius, 0.01);
    let (_, plan, report) = plan_and_report(&hand);
    assert_eq!(plan.trajectory.rows(), 1001);
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(&report, THREE_PLANE_CHECKS);
    let mut contract = vec!["t"];
    contract.extend(["x_o", "y_o", "z_o", "phi", "theta", "psi"]);
    contract.extend([
        "x_o_dot",
        "y_o_dot",
        "z_o_dot",
        "phi_dot",
        "theta_dot",
        "psi_dot",
    ]);
    contract.extend(["u1", "u2", "u3"]);
    contract.extend(["y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3"]);
    contract.extend([
        "x_d1", "y_d1", "z_d1", "x_d2", "y_d2", "z_d2", "x_d3", "y_d3", "z_d3",
    ]);
    assert_eq!(&plan.trajectory.names()[..contract.len()], &contract[..]);
    // misprint 8: each plane translates in all three directions
    for plane in 1..=3 {
        for axis in ["x", "y", "z"] {
            let c = plan.trajectory.expect(&format!("{axis}_d{plane}"));
            assert!((c[c.len() - 1] - c[0]).abs() > 1e-4, "{axis}_d{plane}");
        }
    }
}

/// With θ and φ fixed and only ψ moving, ω = ψ̇ (cos φ cos θ, sin φ cos θ, −sin θ), so (19) with
/// misprint 2 integrates in closed form: y_C1 = −R sin θ Δψ, z_C1 = −R sin φ cos θ Δψ,
/// z_C2 = −R cos φ cos θ Δψ; and (18) with misprint 1 gives the others.
#[test]
#[allow(clippy::needless_range_loop)]
fn integral_variables_match_the_closed_form() {
    let t = text()
        .replace("phi = \"pi/4\"", "phi = \"pi/3\"")
        .replace("theta = 0.0", "theta = \"pi/4\"")
        .replace("y_c1 = 0.0", "y_c1 = 0.001")
        .replace("z_c2 = 0.0", "z_c2 = -0.002")
        .replace("x_c3 = 0.0", "x_c3 = 0.003");
    let (_, plan, report) = plan_and_report(&hand(&t));
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(&report, THREE_PLANE_CHECKS);
    let r = 0.01;
    let (phi, theta) = (PI / 3.0, PI / 4.0);
    let col = |n: &str| plan.trajectory.expect(n);
    let psi = col("psi");
    let exact = |k: usize| {
        let d = psi[k] - psi[0];
        let y_c1 = 0.001 - r * theta.sin() * d;
        let z_c1 = -r * phi.sin() * theta.cos() * d;
        let z_c2 = -0.002 - r * phi.cos() * theta.cos() * d;
        // (18), misprint 1
        [y_c1, z_c1, y_c1 - 0.001, z_c2, 0.003 - z_c1, z_c2 + 0.002]
    };
    let names = ["y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3"];
    let columns = names.map(col);
    for k in 0..psi.len() {
        let e = exact(k);
        for i in 0..6 {
            assert!(
                (columns[i][k] - e[i]).abs() <= 1e-12 * r,
                "{} at {k}: {} vs {}",
                names[i],
                columns[i][k],
                e[i]
            );
        }
    }
}

/// Only φ moving: ω = φ̇ e_z, the sphere spins about the vertical, so it rolls on planes 1 and 2
/// only: y_C1 = x_C2 = R Δφ, and plane 3 (below) sees pure pivoting.
#[test]
fn a_pure_yaw_rolls_on_the_vertical_planes_only() {
    let t = text()
        .replace("theta = \"pi/4\"", "theta = 0.0")
        .replace("psi = \"pi/3\"", "psi = 0.0");
    let (_, plan, report) = plan_and_report(&hand(&t));
    assert_checks(&report, THREE_PLANE_CHECKS);
    let col = |n: &str| plan.trajectory.expect(n);
    let (phi, y_c1, x_c2) = (col("phi"), col("y_c1"), col("x_c2"));
    for k in 0..phi.len() {
        let arc = 0.01 * (phi[k] - phi[0]);
        assert!((y_c1[k] - arc).abs() < 1e-15 && (x_c2[k] - arc).abs() < 1e-15);
    }
    for n in ["z_c1", "z_c2", "x_c3", "y_c3"] {
        assert!(col(n).iter().all(|v| v.abs() < 1e-17), "{n}");
    }
}

/// θ from 1.4 to 1.8 in 10 s: θ = 1.4 + 0.4 s(t) passes π/2 between the samples at 4.70 s and
/// 4.71 s. Before: `Error::Singular` at t = 4.71 s, the later sample. Now exit code 2 with
/// `Error::SingularSet` naming cos θ at the time where s(τ) = (π/2 − 1.4)/0.4 (from (70)), to
/// 1e-9 s, the same for 101 and 1001 samples.
#[test]
fn a_pitch_through_half_pi_is_refused_at_the_crossing_time() {
    let t = text()
        .replace("theta = \"pi/4\"", "theta = 1.4")
        .replace("theta = 0.0", "theta = 1.8");
    let refusal = |text: &str| {
        let structure = flathand::structures::build(&hand(text)).unwrap();
        match structure.plan().map(|_| ()).unwrap_err() {
            ref e @ Error::SingularSet {
                time, ref quantity, ..
            } => {
                assert_eq!((e.exit_code(), quantity.as_str()), (2, "cos θ"), "{e}");
                time
            }
            other => panic!("expected a singular set between samples, got {other}"),
        }
    };
    let time = refusal(&t);
    let crossing = 10.0 * profile_inverse((std::f64::consts::FRAC_PI_2 - 1.4) / 0.4);
    assert!((time - crossing).abs() < 1e-9, "{time} against {crossing}");
    assert!(time > 4.7 && time < 4.71, "{time}");
    let coarse = refusal(&t.replace("samples = 1001", "samples = 101"));
    assert!((coarse - time).abs() < 1e-12, "{coarse} against {time}");
}

#[test]
fn a_goal_in_gimbal_lock_is_refused() {
    let t = text().replace("theta = 0.0", "theta = \"pi/2\"");
    let e = Hand::from_toml_str(&t, "<test>").unwrap_err();
    assert!(matches!(e, Error::InvalidField { .. }));
    assert!(e.to_string().contains("goal.theta"), "{e}");
}

/// A value that is not a number, in each of the three groups of fields, is refused by its name.
#[test]
fn a_field_that_is_not_finite_is_refused_by_name() {
    for (from, to, field) in [
        ("psi = 0.0", "psi = nan", "start.psi"),
        ("z_c2 = 0.0", "z_c2 = inf", "start.z_c2"),
        ("y_o = 0.02", "y_o = -inf", "goal.y_o"),
    ] {
        let t = text().replacen(from, to, 1);
        let e = Hand::from_toml_str(&t, "<test>").unwrap_err();
        assert!(matches!(e, Error::InvalidField { .. }), "{e}");
        let message = e.to_string();
        assert!(
            message.contains(field) && message.contains("finite"),
            "{message}"
        );
    }
}

#[test]
fn an_unknown_field_is_refused_with_its_line() {
    let t = text().replace("radius = 0.01", "radius = 0.01\ncolour = 1");
    let e = Hand::from_toml_str(&t, "<test>").unwrap_err();
    assert!(e.to_string().contains("colour"), "{e}");
}

#[test]
fn flipped_columns_fail_named_checks() {
    let (structure, plan, _) = plan_and_report(&hand_file("sphere_three_planes.toml"));
    let cases: &[(&str, &[&str])] = &[
        ("z_c1", &["reintegration", "quadrature", "contact_geometry"]),
        ("x_c3", &["reintegration", "contact_geometry"]),
        ("u2", &["inputs"]),
        ("psi_dot", &["rolling_tangential", "derivatives", "inputs"]),
        ("x_d3_dot", &["rolling_tangential", "derivatives"]),
        ("z_d2", &["contact_geometry", "derivatives"]),
        ("theta", &["reintegration", "derivatives"]),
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

/// The description written to plan.json resolves back to the same hand, and a hand edited in code
/// after loading (radius, a start contact point) plans and verifies with its new values: plane 1
/// sits R from the centre, (15).
#[test]
fn a_hand_edited_after_loading_plans_with_its_new_values() {
    let Hand::SphereThreePlanes(mut h) = hand_file("sphere_three_planes.toml") else {
        panic!("wrong structure")
    };
    let resolved = h.resolve().unwrap();
    assert_eq!(resolved.description().resolve().unwrap(), resolved);
    h.object.radius = 0.03;
    h.start.y_c1 = 0.002;
    let (_, plan, report) = plan_and_report(&Hand::SphereThreePlanes(h.clone()));
    assert_checks(&report, KINEMATIC_CHECKS);
    assert_checks(&report, THREE_PLANE_CHECKS);
    let value = |name: &str| plan.trajectory.expect(name)[0];
    assert_eq!(value("x_d1"), value("x_o") - 0.03);
    assert_eq!(value("y_c1"), 0.002);
    let Hand::SphereThreePlanes(description) = &plan.hand else {
        panic!("wrong structure")
    };
    assert_eq!(description, &h);
}

/// A plan is a function of time (issue 21, item 11), on the shipped hand and on an 11-sample grid
/// (100 quadrature sub-intervals per sample interval):
/// * `Plan::at(t_k)` is row k of the table in every column, bit for bit;
/// * between samples the centre and the angles (with their rates) are the rest-to-rest
///   polynomials (70), evaluated here with `Polynomial`; the inputs are u = (ω_z, −ω_y, −ω_x)
///   (misprint 2) with ω of (10) written out here; (18) and (15) hold;
/// * the integral variables (y_C1, z_C1, z_C2) are row k's plus a 16-point Gauss–Legendre
///   quadrature of R u (u from the rows at its nodes) over [t_k, t], to 1e-14 of
///   max(R, |contact|): the planner's Hermite rule is of order six on sub-intervals of at most
///   T/1000, whose truncation is far below that, so the figure is rounding; mid-plan the
///   increment is ≥ 1e3 times the tolerance (a flipped sign fails);
/// * t outside [t_I, t_F] is `Error::OutsidePlan` (exit 2), NaN is refused, and a table that is
///   not a plan of the hand is `Error::Column`.
#[test]
fn a_plan_is_a_function_of_time_equal_to_its_rows_on_the_grid() {
    use flathand::interpolation::Polynomial;
    let coarse = text().replace("samples = 1001", "samples = 11");
    let mut worst = 0.0_f64;
    for (name, text) in [("shipped", text()), ("11 samples", coarse)] {
        let (_, plan, _) = plan_and_report(&hand(&text));
        let table = &plan.trajectory;
        let column = |n: &str| table.index(n).unwrap();
        assert_at_samples_is_the_table(name, &plan);
        let evaluator = plan.evaluator().unwrap();
        let Hand::SphereThreePlanes(description) = &plan.hand else {
            unreachable!()
        };
        let resolved = description.resolve().unwrap();
        let (m, radius) = (&resolved.motion, resolved.radius);
        let (t0, duration, samples) = (m.start_time, m.duration, m.samples);
        let h = duration / (samples - 1) as f64;
        let pose = ["x_o", "y_o", "z_o", "phi", "theta", "psi"].map(column);
        let pose_rates = [
            "x_o_dot",
            "y_o_dot",
            "z_o_dot",
            "phi_dot",
            "theta_dot",
            "psi_dot",
        ]
        .map(column);
        let contacts = ["y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3"].map(column);
        let at = |t: f64| evaluator.at(t).unwrap();
        // R u with u = (ω_z, −ω_y, −ω_x), ω of (10) for Ω = R_z(φ) R_y(θ) R_x(ψ)
        let rolling = |row: &[f64]| {
            let [phi, theta] = [row[pose[3]], row[pose[4]]];
            let [df, dt, dp] = [row[pose_rates[3]], row[pose_rates[4]], row[pose_rates[5]]];
            let omega = [
                -dt * phi.sin() + dp * phi.cos() * theta.cos(),
                dt * phi.cos() + dp * phi.sin() * theta.cos(),
                df - dp * theta.sin(),
            ];
            [radius * omega[2], -radius * omega[1], -radius * omega[0]]
        };
        let scale = contacts
            .iter()
            .flat_map(|&c| (0..table.rows()).map(move |k| table.row(k)[c]))
            .fold(radius, |m, v| m.max(v.abs()));
        let c0 = table.row(0);
        let rule = flathand::quadrature::GaussLegendre::new(16);
        for fraction in [0.137, 0.5, 0.861] {
            for k in [1, (samples - 1) / 3, (samples - 1) / 2, samples - 2] {
                let t_k = table.row(k)[0];
                let t = t_k + fraction * h;
                let row = at(t);
                assert_eq!(row[0], t);
                for i in 0..6 {
                    let p = Polynomial::rest_to_rest(
                        t0,
                        duration,
                        resolved.start[i],
                        resolved.goal[i],
                        m.kappa,
                    )
                    .unwrap();
                    assert!(
                        (row[pose[i]] - p.value(t)).abs() <= 1e-14,
                        "{name} pose {i} at {t}"
                    );
                    assert!(
                        (row[pose_rates[i]] - p.derivative(t, 1)).abs() <= 1e-14,
                        "{name} rate {i}"
                    );
                }
                let ru = rolling(&row);
                for (i, input) in ["u1", "u2", "u3"].into_iter().enumerate() {
                    assert!(
                        (radius * row[column(input)] - ru[i]).abs() <= 1e-15,
                        "{name} {input} at {t}"
                    );
                }
                // (18), misprint 1
                let c = contacts.map(|j| row[j]);
                let d = |i: usize| c[i] - c0[contacts[i]];
                assert!((d(2) - d(0)).abs() <= 1e-17, "{name} x_c2 at {t}");
                assert!((d(4) + d(1)).abs() <= 1e-17, "{name} x_c3 at {t}");
                assert!((d(5) - d(3)).abs() <= 1e-17, "{name} y_c3 at {t}");
                // (15), misprint 8: plane 1 at p_o − (R, y_C1, z_C1)
                let plane_1 = ["x_d1", "y_d1", "z_d1"].map(|n| row[column(n)]);
                let centre = [row[pose[0]], row[pose[1]], row[pose[2]]];
                assert_eq!(
                    plane_1,
                    [centre[0] - radius, centre[1] - c[0], centre[2] - c[1]]
                );
                // the integral variables: row k's plus a fine quadrature of R u
                let (mid, half) = (0.5 * (t_k + t), 0.5 * (t - t_k));
                let mut increment = [0.0; 3];
                for (x, w) in rule.nodes().iter().zip(rule.weights()) {
                    let r = rolling(&at(mid + half * x));
                    for i in 0..3 {
                        increment[i] += w * r[i] * half;
                    }
                }
                let tolerance = 1e-14 * scale;
                let moving = k == (samples - 1) / 3 || k == (samples - 1) / 2;
                for (i, j) in [0, 1, 3].into_iter().enumerate() {
                    let error = c[j] - (table.row(k)[contacts[j]] + increment[i]);
                    worst = worst.max(error.abs() / scale);
                    assert!(
                        error.abs() <= tolerance,
                        "{name} {} at {t}: {error:e} m",
                        table.names()[contacts[j]]
                    );
                    assert!(
                        !moving || increment[i].abs() >= 1e3 * tolerance,
                        "{name}: increment {i} is {:e} m",
                        increment[i]
                    );
                }
            }
        }
        let end = m.end_time();
        assert_refused_outside_the_plan(name, &plan);
        let mut other = plan.clone();
        other.trajectory = flathand::Table::with_capacity(vec!["t".into()], 1);
        let error = other.at(0.5 * (t0 + end)).unwrap_err();
        assert!(matches!(error, Error::Column { .. }), "{name}: {error}");
        assert_eq!(error.exit_code(), 2);
    }
    println!("integral variables between samples: worst {worst:.2e} of max(R, |contact|)");
}
