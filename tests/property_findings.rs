//! Reproducers of the false refusals the random-hand properties (`tests/properties.rs`) found: valid
//! hands whose plans failed their own verification (exit code 1). Each test fails on the flathand
//! before its fix.

use flathand::{plan_and_verify, Hand};

fn plan(text: &str) -> flathand::VerifiedPlan {
    let hand = Hand::from_toml_str(text, "<finding>").unwrap_or_else(|e| panic!("refused: {e}"));
    plan_and_verify(&hand).unwrap_or_else(|e| panic!("exit {}: {e}", e.exit_code()))
}

/// The value of column `name` at the last sample.
fn last(verified: &flathand::VerifiedPlan, name: &str) -> f64 {
    let column = verified.plan.trajectory.column(name).unwrap();
    column[column.len() - 1]
}

/// A `flat_output` plan whose end time t_I + T is not an f64 (t_I ≈ −9.9·10⁵ s): the last sample is
/// at fl(t_I + T), where the planner evaluated its polynomials 6·10⁻¹¹ s before the goal; with rates
/// of 0.4 rad/s and accelerations of 10² rad/s² at the end, the goal was missed by 2·10⁻⁸ (before:
/// exit 1, `boundary = 7.6e-9`). The duration is now rounded to fl(t_I + T) − t_I, and the last
/// sample *is* the goal.
#[test]
fn a_flat_output_plan_whose_end_time_is_not_an_f64_meets_its_goal() {
    let verified = plan(
        "structure = \"sphere_plane\"\nplanner = \"flat_output\"\n\
         [motion]\nduration = 1.125277998367456\nstart_time = -9.885830643291736e5\nsamples = 51\n\
         [object]\nradius = 1.0\n\
         [start]\nphi = 0.0\ntheta = 0.9861219629816611\npsi = 0.0\n\
         rates = [2.658496160529267, -1.3531028311782147, 0.0]\n\
         [goal]\nphi = 2.4730621707616267\ntheta = 0.0\npsi = 0.0\nx_c = 0.0\ny_c = 0.0\n\
         rates = [0.43954688074405174, 0.0, 0.0]\n",
    );
    assert!(verified.report.passed);
    let boundary = verified.report.check("boundary").unwrap();
    assert!(boundary.relative < 1e-14, "{boundary}");
    assert!((last(&verified, "phi") - 2.4730621707616267).abs() < 1e-15);
    assert!((last(&verified, "phi_dot") - 0.43954688074405174).abs() < 1e-15);
    assert!(last(&verified, "psi_dot").abs() < 1e-13);
    // the last sample time is the hand's t_I + T, the duration rounded to the time grid
    let Hand::SpherePlane(hand) = &verified.plan.hand else {
        panic!("a sphere-plane hand")
    };
    let motion = &hand.motion;
    assert_eq!(last(&verified, "t"), motion.start_time + motion.duration);
    assert!((motion.duration - 1.125277998367456).abs() < 1e-10);
}

/// The same with κ = 0 (a linear ramp, rates not zero at the goal) for the structures whose plans
/// are rest-to-rest otherwise: the planar disc and the special hand at t_I = 987654.321 s with a
/// duration of 1.0317 s (before: exit 1, `boundary = 1.1e-11` and `6.7e-12`).
#[test]
fn kappa_zero_plans_at_a_large_start_time_meet_their_goal() {
    for (name, goal_column, goal) in [
        ("planar_disc.toml", "z_o", 0.13),
        ("special_hand.toml", "z_o", 0.2),
    ] {
        let text = std::fs::read_to_string(format!("{}/hands/{name}", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .replace(
                "duration = 1.0",
                "duration = 1.0317\nstart_time = 987654.321",
            )
            .replace("kappa = 4", "kappa = 0")
            .replace("samples = 1001", "samples = 101");
        let verified = plan(&text);
        assert!(verified.report.passed, "{name}");
        assert_eq!(last(&verified, goal_column), goal, "{name}");
    }
}

/// `no_pivoting` with a small pitch change: θ from 0 to −0.01 rad while φ turns by −2.2 rad. The
/// cubic ψ(θ) then turns ψ by 340 rad and back; the seed's closed form F(θ) − F(θ_I) of φ(θ)
/// cancelled to 3·10⁹ and missed φ_F by 1.8·10⁻⁷ rad (before: exit 1, `boundary = 7.9e-8`). In the
/// pitch travelled, φ_F is met to rounding.
#[test]
fn no_pivoting_with_a_small_pitch_change_meets_its_goal() {
    let text = "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
                [motion]\nduration = 1.0\nsamples = 51\nkappa = 2\n\
                [object]\nradius = 1.0\n\
                [start]\nphi = 0.0\ntheta = 0.0\npsi = 0.0\n\
                [goal]\nphi = -2.204949203787475\ntheta = -1e-2\npsi = 0.0\n";
    let verified = plan(text);
    assert!(verified.report.passed);
    assert_eq!(verified.report.check("boundary").unwrap().relative, 0.0);
    assert!((last(&verified, "phi") + 2.204949203787475).abs() < 1e-15);
    let psi = verified.plan.trajectory.column("psi").unwrap();
    let travel = psi.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(travel > 300.0 && travel < 400.0, "ψ travels {travel} rad");
}

/// A pitch change too small for the yaw change asked: the cubic would turn ψ by more than the
/// 1000 rad any angle may have (here 3.4·10³ to 3.4·10¹² rad), and the plan is refused with exit
/// code 2 naming `goal.theta` and the turn (before: exit 1 at the boundary check, or a plan of
/// angles that sin and cos no longer resolve).
#[test]
fn no_pivoting_with_too_small_a_pitch_change_is_refused_naming_goal_theta() {
    for delta in ["1e-3", "1e-6", "1e-12"] {
        let text = format!(
            "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
             [motion]\nduration = 1.0\nsamples = 51\n\
             [object]\nradius = 1.0\n\
             [start]\nphi = 0.0\ntheta = 0.0\npsi = 0.0\n\
             [goal]\nphi = -2.2\ntheta = -{delta}\npsi = 0.0\n"
        );
        let hand = Hand::from_toml_str(&text, "<finding>").unwrap();
        let error = plan_and_verify(&hand).unwrap_err();
        let message = error.to_string();
        assert_eq!(error.exit_code(), 2, "{message}");
        assert!(message.contains("goal.theta"), "{message}");
        assert!(message.contains("would turn ψ by about"), "{message}");
        assert!(!message.contains('\n'));
    }
}

/// `no_pivoting` with a pitch change of 0.03 rad: ψ turns by 65 rad, the inputs u1, u2 reach
/// 175 m/s while θ̇ = (u1 cos φ + u2 sin φ)/R stays below 0.01 rad/s. The interpolation errors of
/// u1 and u2 cancel in θ̇ for the lower-order interpolant, so the allowance of the re-integration
/// (the difference of the two interpolants' right-hand sides) missed the higher-order one's error
/// (before: exit 1, `reintegration = 1.151e-9` at θ, 101 samples). The allowance now adds the
/// inputs' effects one by one (`verification::sampled::reintegrate_inputs`).
#[test]
fn no_pivoting_whose_inputs_cancel_in_the_pitch_rate_verifies() {
    let verified = plan(
        "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
         [motion]\nduration = 9.585242435067888\nsamples = 101\nkappa = 4\n\
         [object]\nradius = 6.0880598930222\n\
         [start]\nphi = -2.0594063894220476\ntheta = -0.3260650972563081\n\
         psi = 1.8667194747273224\nx_c = 0.2057661800917381\ny_c = 6.022850282555332\n\
         [goal]\nphi = -2.204949203787475\ntheta = -0.2944634029011434\n\
         psi = -1.7886668586164303\n",
    );
    let check = verified.report.check("reintegration").unwrap();
    assert!(check.passed, "{check}");
}

/// A `flat_output` plan that passes near the flat output's singular set (|ḣ| small): ψ of (61)
/// turns by 1.3·10⁴ rad with rates of 10⁸ rad/s between two samples, which the verification's
/// integrator could not follow (before: exit 1, `integration failed … more than 100000 steps`).
/// A plan whose ψ turns by more than the 1000 rad of any angle is refused with exit code 2, naming
/// the time and ψ.
#[test]
fn flat_output_near_its_singular_set_is_refused_naming_psi() {
    let text = "structure = \"sphere_plane\"\nplanner = \"flat_output\"\n\
                [motion]\nduration = 1.1351091977788526e-2\nsamples = 101\n\
                [object]\nradius = 0.2115267129851016\n\
                [start]\nphi = -2.2702138464659116\ntheta = -0.16528607648692004\n\
                psi = 1.9739119067943514\n\
                rates = [326.43730997469856, 82.25214328104866, 127.09356619668665]\n\
                [goal]\nphi = 0.17244158520167296\ntheta = 0.9116423522651182\n\
                psi = -1.2761753793412298\nx_c = 1.4530658717535272\ny_c = 1.0700507150572445\n\
                rates = [309.3536914756832, 70.6663957735678, 55.752540425951814]\n";
    let hand = Hand::from_toml_str(text, "<finding>").unwrap();
    let error = plan_and_verify(&hand).unwrap_err();
    let message = error.to_string();
    assert_eq!(error.exit_code(), 2, "{message}");
    assert!(
        matches!(error, flathand::Error::Singular { .. }),
        "{message}"
    );
    assert!(message.contains("ψ of (61) has turned by"), "{message}");
    assert!(
        message.contains("singular set of the flat output"),
        "{message}"
    );
}

/// The planar disc far from the origin of its coordinates: the disc at x = 999 m, or the fingers
/// 999 m apart, or a tip of radius 1000 m (found by `tests/fuzz.rs`). The contact geometry's
/// residuals are differences of coordinates of 10³ m, rounded to 10⁻¹³ m, against a tolerance of
/// 10⁻¹² of R = 5 cm (before: exit 1, `contact_geometry = 2.0e-12`). The check's scale is now at
/// least 16 ulps of the coordinates over the tolerance; a contact angle off by 10⁻⁹ rad (5·10⁻¹¹ m
/// at the contact) still fails.
#[test]
fn the_planar_disc_far_from_its_origin_verifies_and_a_wrong_contact_angle_still_fails() {
    let text = std::fs::read_to_string(format!(
        "{}/hands/planar_disc.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("samples = 1001", "samples = 51");
    for (from, to) in [
        ("x_o = 0.10 ", "x_o = 999.0 "),
        ("finger_spacing = 0.2 ", "finger_spacing = 999.0 "),
    ] {
        assert!(text.contains(from));
        let mut text = text.replacen(from, to, 1);
        if from.starts_with("x_o") {
            text = text.replacen("x_o = 0.12", "x_o = 999.02", 1);
        }
        let verified = plan(&text);
        assert!(verified.report.passed, "{to}");
        // the same plan with ξ_1 off by 1e-9 rad
        let mut plan = verified.plan.clone();
        let column = plan.trajectory.index("xi_1").unwrap();
        for k in 0..plan.trajectory.rows() {
            plan.trajectory.row_mut(k)[column] += 1e-9;
        }
        let report = flathand::verification::verify_plan(&plan).unwrap();
        let geometry = report.check("contact_geometry").unwrap();
        assert!(!geometry.passed, "{to}: {geometry}");
    }
    let friction = std::fs::read_to_string(format!(
        "{}/hands/planar_disc_friction.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("samples = 1001", "samples = 51")
    .replacen("tip_radius = 0.01", "tip_radius = 1000.0", 1);
    assert!(plan(&friction).report.passed);
}

/// The sphere between three planes with a contact point 1000 m out in its plane (`z_c2 = 1000`,
/// found by `tests/fuzz.rs`): the contact point in K_b is the sum of coordinates of 10³ m, rounded
/// to 10⁻¹³ m, against 10⁻¹² of R = 1 cm (before: exit 1, `contact_geometry = 5.5e-12`).
#[test]
fn three_planes_with_a_contact_point_far_out_in_its_plane_verifies() {
    let text = std::fs::read_to_string(format!(
        "{}/hands/sphere_three_planes.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("samples = 1001", "samples = 51")
    .replacen("z_c2 = 0.0", "z_c2 = 1000.0", 1);
    let verified = plan(&text);
    assert!(verified.report.check("contact_geometry").unwrap().passed);
}

/// The special hand with a fingertip of radius 1000 m on the 10 cm ball (found by `tests/fuzz.rs`):
/// the tip centre, 1000 m from the contact, is rounded to 10⁻¹³ m against 10⁻¹² of R (before:
/// exit 1, `contact_geometry = 4.6e-12`, at 51 and 1001 samples). A contact angle off by 10⁻⁹ rad
/// still fails.
#[test]
fn the_special_hand_with_a_fingertip_of_1000_m_verifies_and_a_wrong_contact_angle_still_fails() {
    let text = std::fs::read_to_string(format!(
        "{}/hands/special_hand.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("samples = 1001", "samples = 51")
    .replacen("tip_radius = 0.02 ", "tip_radius = 1000.0 ", 1);
    let verified = plan(&text);
    assert!(verified.report.check("contact_geometry").unwrap().passed);
    let mut plan = verified.plan.clone();
    let column = plan.trajectory.index("sigma2_1").unwrap();
    for k in 0..plan.trajectory.rows() {
        plan.trajectory.row_mut(k)[column] += 1e-9;
    }
    let report = flathand::verification::verify_plan(&plan).unwrap();
    assert!(!report.check("contact_geometry").unwrap().passed);
}

/// Not yet right: a `no_pivoting` plan (κ = 5, ψ turned by 2 rad while θ changes by 0.15 rad) on 51
/// samples is refused with exit code 1 (`reintegration = 3.1e-9` at y_c, t = 0.06 s) although it
/// verifies at 101 samples (4e-10) and its quadrature is exact. The input u2 grows tenfold from one
/// sample to the next near the start; there the six-point Lagrange interpolant (primary) and the
/// linear one (secondary) miss ∫ u2 by about the same 5·10⁻⁶, so their difference, the allowance,
/// is ten times too small and the grid's failure to resolve the input is not detected. A remedy
/// needs a second error estimate that does not share the secondary's blind spot (another window,
/// or the primary against a Lagrange interpolant of four points); see docs/reliability.md.
#[test]
#[ignore = "known false refusal of the re-integration check on coarse grids (docs/reliability.md)"]
fn no_pivoting_at_51_samples_whose_inputs_the_grid_does_not_resolve() {
    let verified = plan(
        "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
         [motion]\nduration = 1.0\nsamples = 51\nkappa = 5\n\
         [object]\nradius = 1.0\n\
         [start]\nphi = -1.5759730153892069\ntheta = -0.977212934315017\npsi = 0.0\n\
         [goal]\nphi = -1.3833994033582226\ntheta = -1.1245953903583406\n\
         psi = 2.029574384671595\n",
    );
    assert!(verified.report.passed);
}

/// Not yet right: the planar disc turned by 1000 rad in 1 s (`start.phi_o = 1000`, found by
/// `tests/fuzz.rs`) at 51 samples is refused with exit code 1 (`derivatives = 4.4e-7` at
/// q1_2_ddot, t = 0.86 s) although it verifies at 101 and 1001 samples: the contacts go round the
/// disc 26 times, two samples a turn, and where the step-h and step-2h finite differences agree
/// by aliasing the derivative check takes the grid for one that resolves the motion. The fuzz test
/// counts such coarse-grid refusals (docs/reliability.md).
#[test]
#[ignore = "known false refusal of the derivative check on coarse grids (docs/reliability.md)"]
fn the_planar_disc_turned_by_1000_rad_at_51_samples() {
    let text = std::fs::read_to_string(format!(
        "{}/hands/planar_disc.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("samples = 1001", "samples = 51")
    .replacen("phi_o = 0.0 ", "phi_o = 1000.0 ", 1);
    assert!(plan(&text).report.passed);
}
