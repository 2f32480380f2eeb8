//! Properties over random *valid* hands of every structure (issue 16, item 6): each hand plans and
//! verifies, or is refused with exit code 2 (a singular configuration, infeasible forces, a range
//! error) — never a panic, and never exit code 1 (a plan that fails its own verification) except on
//! a grid that does not resolve the motion, when the same hand plans and verifies at 1001 samples:
//! the known false refusals of the checks between samples (docs/reliability.md), counted, printed,
//! and at most 1 % of the planned hands. Each property also asserts that at least a quarter of its
//! hands plan, so that it is not met by refusing everything.
//!
//! The seed is fixed (`FLATHAND_PROPERTY_SEED` overrides it); a failure prints the seed and the hand
//! file that failed, so it reproduces with `FLATHAND_PROPERTY_SEED=… cargo test --release --test
//! properties`. `FLATHAND_PROPERTY_CASES` multiplies the number of cases of every property (the
//! longer run of `.ci/run`).
//!
//! The planar disc and the `rest_to_rest`/`flat_output` sphere on a plane are in
//! `tests/strict_input.rs`; this file covers the others.

use flathand::{plan_and_verify, Hand};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::f64::consts::PI;

/// The default seed of every property here.
const DEFAULT_SEED: u64 = 16;

fn seed() -> u64 {
    std::env::var("FLATHAND_PROPERTY_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SEED)
}

/// The number of cases of a property: `cases` times `FLATHAND_PROPERTY_CASES` (default 1).
fn scaled(cases: u32) -> u32 {
    let factor = std::env::var("FLATHAND_PROPERTY_CASES")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(1)
        .max(1);
    cases.saturating_mul(factor)
}

/// What became of one random hand.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Outcome {
    Planned,
    /// Refused with exit code 2, with the message.
    Refused(String),
    /// Refused with exit code 1 on a grid coarser than [`FINE_SAMPLES`], where the same hand plans
    /// and verifies: a known false refusal of the checks between samples (docs/reliability.md).
    CoarseGrid(String),
}

/// The grid on which a hand refused with exit code 1 is planned again.
const FINE_SAMPLES: usize = 1001;

/// Largest share of the planned hands that may be [`Outcome::CoarseGrid`].
const MAX_COARSE_GRID_SHARE: f64 = 0.01;

/// Plans and verifies `text`: a refusal must have exit code 2 — or 1 on a coarse grid when the
/// hand verifies at [`FINE_SAMPLES`] samples (a panic fails the property by itself).
fn plans_or_refused_with_exit_2(text: &str) -> Result<Outcome, TestCaseError> {
    let hand = match Hand::from_toml_str(text, "<random>") {
        Ok(hand) => hand,
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "{} in\n{}", e, text);
            return Ok(Outcome::Refused(e.to_string()));
        }
    };
    match plan_and_verify(&hand) {
        Ok(verified) => {
            prop_assert!(
                verified.report.passed,
                "a plan that did not pass:\n{}",
                text
            );
            Ok(Outcome::Planned)
        }
        Err(e) if e.exit_code() == 1 => {
            let mut fine = hand.clone();
            let samples = match &mut fine {
                Hand::PlanarDisc(h) => &mut h.motion.samples,
                Hand::SpherePlane(h) => &mut h.motion.samples,
                Hand::SphereThreePlanes(h) => &mut h.motion.samples,
                Hand::SpecialHand(h) => &mut h.motion.samples,
            };
            let coarse = *samples;
            *samples = FINE_SAMPLES;
            let fine = plan_and_verify(&fine);
            prop_assert!(
                coarse < FINE_SAMPLES && fine.is_ok(),
                "exit code 1 at {} samples ({}), and at {} samples: {:?} in\n{}",
                coarse,
                e,
                FINE_SAMPLES,
                fine.err().map(|e| e.to_string()),
                text
            );
            Ok(Outcome::CoarseGrid(format!("{coarse} samples: {e}")))
        }
        Err(e) => {
            prop_assert_eq!(e.exit_code(), 2, "{} in\n{}", e, text);
            Ok(Outcome::Refused(e.to_string()))
        }
    }
}

/// Runs the property over `cases` hands of `strategy` and asserts that at least a quarter of them
/// planned and that coarse-grid refusals are rare; prints how many planned and why the others
/// were refused (`cargo test -- --nocapture`).
fn check_property(name: &str, strategy: impl Strategy<Value = String>, cases: u32) {
    let cases = scaled(cases);
    let seed = seed();
    let planned = std::cell::Cell::new(0u32);
    let coarse = std::cell::RefCell::new(Vec::<String>::new());
    let refusals = std::cell::RefCell::new(std::collections::BTreeMap::<String, u32>::new());
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        // a failing hand is printed as generated: shrinking would re-plan hundreds of hands
        max_shrink_iters: 32,
        ..Config::default()
    });
    let start = std::time::Instant::now();
    runner
        .run(&strategy, |text| {
            match plans_or_refused_with_exit_2(&text)? {
                Outcome::Planned => planned.set(planned.get() + 1),
                Outcome::CoarseGrid(refusal) => coarse.borrow_mut().push(refusal),
                Outcome::Refused(message) => {
                    // the message without its figures, cut: one entry per kind of refusal
                    let reason = message.split(" s: ").nth(1).unwrap_or(&message);
                    let kind: String = reason
                        .chars()
                        .map(|c| if c.is_ascii_digit() { '#' } else { c })
                        .take(110)
                        .collect();
                    *refusals.borrow_mut().entry(kind).or_default() += 1;
                }
            }
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{name} (FLATHAND_PROPERTY_SEED={seed}): {e}"));
    let coarse = coarse.into_inner();
    eprintln!(
        "{name}: {} of {cases} random hands planned and verified in {:.2} s (seed {seed}); {} \
         refused with exit code 1 on a coarse grid and verified at {FINE_SAMPLES} samples{}; \
         refused: {:?}",
        planned.get(),
        start.elapsed().as_secs_f64(),
        coarse.len(),
        if coarse.is_empty() {
            String::new()
        } else {
            format!(" ({})", coarse.join("; "))
        },
        refusals.borrow()
    );
    assert!(
        4 * planned.get() >= cases,
        "{name}: only {} of {cases} random hands planned (seed {seed})",
        planned.get()
    );
    assert!(
        coarse.len() as f64 <= MAX_COARSE_GRID_SHARE * (planned.get() as f64 + 1.0),
        "{name}: {} coarse-grid refusals of {} planned hands (seed {seed})",
        coarse.len(),
        planned.get()
    );
}

/// A log-uniform value between `low` and `high`.
fn log_uniform(low: f64, high: f64) -> impl Strategy<Value = f64> {
    (low.ln()..high.ln()).prop_map(f64::exp)
}

/// Numbers of a TOML array, `[a, b, c]`, each written so that it reads back to the same f64.
fn array(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
    format!("[{}]", items.join(", "))
}

// ---- sphere on a plane ---------------------------------------------------------------------------

/// `no_pivoting` (two inputs, Section 4.2): random radius, duration, start and goal angles with
/// θ in (−1.3, 1.3) rad and the goal's θ at least 0.01 rad from the start's (the planner refuses an
/// unchanged θ); κ 2 to 6; 101 samples (at 51, 0.6 % of the plans, those whose ψ turns fastest, are
/// refused by the re-integration or derivative check although they verify at 1001 samples:
/// `tests/property_findings.rs`, `no_pivoting_at_51_samples_whose_inputs_the_grid_does_not_resolve`).
fn no_pivoting_hand() -> impl Strategy<Value = String> {
    (
        (log_uniform(1e-4, 10.0), log_uniform(1e-2, 1e3), 2u32..7),
        (-3.0..3.0f64, -1.3..1.3f64, -3.0..3.0f64),
        (-3.0..3.0f64, 0.01..2.0f64, any::<bool>(), -3.0..3.0f64),
        (-1.0..1.0f64, -1.0..1.0f64),
    )
        .prop_map(
            |((radius, duration, kappa), start, (phi, dtheta, up, psi), contact)| {
                let theta = if up && start.1 + dtheta < 1.3 || start.1 - dtheta < -1.3 {
                    start.1 + dtheta
                } else {
                    start.1 - dtheta
                };
                format!(
                    "structure = \"sphere_plane\"\nplanner = \"no_pivoting\"\n\
                     [motion]\nduration = {duration:e}\nsamples = 101\nkappa = {kappa}\n\
                     [object]\nradius = {radius:e}\n\
                     [start]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\nx_c = {:e}\ny_c = {:e}\n\
                     [goal]\nphi = {phi:e}\ntheta = {theta:e}\npsi = {psi:e}\n",
                    start.0,
                    start.1,
                    start.2,
                    contact.0 * radius,
                    contact.1 * radius,
                )
            },
        )
}

/// `flat_output` (three inputs, Proposition 3), wider than `tests/strict_input.rs`: φ travels
/// 0.3–3 rad in either direction, θ up to ±0.6 rad (within ±1.2 rad) and ψ up to ±2 rad, with
/// boundary rates of the same sign as the travel of their angle, 0–2 times its mean rate (the yaw
/// rate 0.3–2 times: a yaw rate through zero with θ̇ = 0 meets the flat output's singular set,
/// which is refused, not a plan); goal contact points up to 2 radii away; start times up to ±10⁶ s.
fn three_inputs_hand() -> impl Strategy<Value = String> {
    (
        (
            log_uniform(1e-4, 10.0),
            log_uniform(1e-2, 1e3),
            prop_oneof![Just(0.0), -1e6..1e6f64],
        ),
        (-3.0..3.0f64, -1.2..1.2f64, -3.0..3.0f64),
        (0.3..3.0f64, any::<bool>(), -0.6..0.6f64, -2.0..2.0f64),
        (
            (0.3..2.0f64, 0.0..2.0f64, 0.0..2.0f64),
            (0.3..2.0f64, 0.0..2.0f64, 0.0..2.0f64),
        ),
        (-2.0..2.0f64, -2.0..2.0f64),
    )
        .prop_map(
            |(
                (radius, duration, start_time),
                start,
                (travel, negative, pitch, roll),
                rates,
                contact,
            )| {
                let yaw = if negative { -travel } else { travel };
                let theta = (start.1 + pitch).clamp(-1.2, 1.2);
                let pitch = theta - start.1;
                let rate = |(a, b, c): (f64, f64, f64)| {
                    [
                        a * yaw / duration,
                        b * pitch / duration,
                        c * roll / duration,
                    ]
                };
                format!(
                    "structure = \"sphere_plane\"\nplanner = \"flat_output\"\n\
                     [motion]\nduration = {duration:e}\nstart_time = {start_time:e}\nsamples = 51\n\
                     [object]\nradius = {radius:e}\n\
                     [start]\nphi = {:e}\ntheta = {:e}\npsi = {:e}\nrates = {}\n\
                     [goal]\nphi = {:e}\ntheta = {theta:e}\npsi = {:e}\nx_c = {:e}\ny_c = {:e}\n\
                     rates = {}\n",
                    start.0,
                    start.1,
                    start.2,
                    array(&rate(rates.0)),
                    start.0 + yaw,
                    start.2 + roll,
                    contact.0 * radius,
                    contact.1 * radius,
                    array(&rate(rates.1)),
                )
            },
        )
}

#[test]
fn random_no_pivoting_sphere_plane_hands_plan_or_are_refused_with_exit_2() {
    check_property("sphere_plane no_pivoting", no_pivoting_hand(), 96);
}

#[test]
fn random_three_input_sphere_plane_hands_plan_or_are_refused_with_exit_2() {
    check_property("sphere_plane flat_output", three_inputs_hand(), 96);
}

// ---- sphere between three planes -----------------------------------------------------------------

/// Random radius, duration, centre displacement (up to 10 radii), start and goal angles with θ in
/// (−1.3, 1.3) rad, start contact points up to 10 radii from the origin, κ 2 to 6.
fn three_planes_hand() -> impl Strategy<Value = String> {
    (
        (log_uniform(1e-4, 10.0), log_uniform(1e-2, 1e3), 2u32..7),
        (
            prop::array::uniform3(-10.0..10.0f64),
            prop::array::uniform3(-10.0..10.0f64),
        ),
        (-3.0..3.0f64, -1.3..1.3f64, -3.0..3.0f64),
        (-3.0..3.0f64, -1.3..1.3f64, -3.0..3.0f64),
        prop::array::uniform6(-10.0..10.0f64),
    )
        .prop_map(
            |((radius, duration, kappa), (p0, p1), start, goal, contacts)| {
                let p0 = p0.map(|v| v * radius);
                let p1 = p1.map(|v| v * radius);
                let c = contacts.map(|v| v * radius);
                format!(
                    "structure = \"sphere_three_planes\"\n\
                     [motion]\nduration = {duration:e}\nsamples = 51\nkappa = {kappa}\n\
                     [object]\nradius = {radius:e}\n\
                     [start]\nx_o = {:e}\ny_o = {:e}\nz_o = {:e}\n\
                     phi = {:e}\ntheta = {:e}\npsi = {:e}\n\
                     y_c1 = {:e}\nz_c1 = {:e}\nx_c2 = {:e}\nz_c2 = {:e}\nx_c3 = {:e}\ny_c3 = {:e}\n\
                     [goal]\nx_o = {:e}\ny_o = {:e}\nz_o = {:e}\n\
                     phi = {:e}\ntheta = {:e}\npsi = {:e}\n",
                    p0[0],
                    p0[1],
                    p0[2],
                    start.0,
                    start.1,
                    start.2,
                    c[0],
                    c[1],
                    c[2],
                    c[3],
                    c[4],
                    c[5],
                    p1[0],
                    p1[1],
                    p1[2],
                    goal.0,
                    goal.1,
                    goal.2,
                )
            },
        )
}

#[test]
fn random_sphere_three_planes_hands_plan_or_are_refused_with_exit_2() {
    check_property("sphere_three_planes", three_planes_hand(), 96);
}

// ---- special hand --------------------------------------------------------------------------------

/// One finger of a random special hand: where it touches the ball at the start and the goal
/// (σ_1 latitude, σ_2 longitude), its base, tip radius, masses and roller axes.
#[derive(Debug, Clone)]
struct RandomFinger {
    start: [f64; 2],
    goal: [f64; 2],
    base: [f64; 3],
    tip_radius: f64,
    masses: [f64; 4],
    axes: [[f64; 3]; 2],
}

/// A unit vector from two angles.
fn direction(polar: f64, azimuth: f64) -> [f64; 3] {
    [
        polar.sin() * azimuth.cos(),
        polar.sin() * azimuth.sin(),
        polar.cos(),
    ]
}

/// Two orthogonal unit axes: `a` from (polar, azimuth), `b` = a × c normalised for a second
/// direction c, so that their cosine is rounding.
fn orthogonal_axes(a: (f64, f64), c: (f64, f64)) -> [[f64; 3]; 2] {
    let a = direction(a.0, a.1);
    let c = direction(c.0, c.1);
    let b = [
        a[1] * c[2] - a[2] * c[1],
        a[2] * c[0] - a[0] * c[2],
        a[0] * c[1] - a[1] * c[0],
    ];
    let norm = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    if norm < 1e-3 {
        // a and c nearly parallel: the default pair
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    }
    [a, b.map(|v| v / norm)]
}

/// A finger whose contacts lie near `longitude` (radians about the ball's z axis), between
/// latitudes −1.2 and 0.6 rad (mostly below the equator, where a finger carries the weight), moved
/// by up to 0.3 rad between start and goal; the roller axes are horizontal (the default) in half
/// the fingers and random in the others.
fn random_finger(longitude: f64) -> impl Strategy<Value = RandomFinger> {
    (
        (-1.2..0.6f64, -0.4..0.4f64),
        (-0.3..0.3f64, -0.3..0.3f64),
        (prop::array::uniform3(-0.5..0.5f64), log_uniform(0.02, 0.5)),
        prop::array::uniform4(log_uniform(1e-3, 1.0)),
        prop_oneof![
            Just(None),
            ((0.0..PI, 0.0..2.0 * PI), (0.0..PI, 0.0..2.0 * PI)).prop_map(Some)
        ],
    )
        .prop_map(
            move |((latitude, dlon), (dlat, dlon_goal), (base, tip), masses, axes)| RandomFinger {
                start: [latitude, longitude + dlon],
                goal: [latitude + dlat, longitude + dlon + dlon_goal],
                base,
                tip_radius: tip,
                masses,
                axes: match axes {
                    None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    Some((a, c)) => orthogonal_axes(a, c),
                },
            },
        )
}

/// How the special hand's forces are chosen in a random hand.
#[derive(Debug, Clone, Copy)]
enum Forces {
    MinNorm,
    /// Friction cones with a random μ (0.3–2) and minimum normal force (0–2 N per kg of the ball).
    FrictionCone,
}

/// A random special hand of `fingers` fingers spread around the ball (longitudes 2πk/m plus up to
/// ±0.4 rad): random mass (log-uniform 0.01–10 kg), radius (1 cm–1 m), tip radii relative to it,
/// segment and tip masses, a displacement up to one radius and a turn up to 0.6 rad about each
/// axis in 0.1–10 s; 51 samples.
fn special_hand(fingers: usize, forces: Forces) -> impl Strategy<Value = String> {
    let finger_strategies: Vec<_> = (0..fingers)
        .map(|k| random_finger(2.0 * PI * k as f64 / fingers as f64))
        .collect();
    (
        (
            log_uniform(1e-2, 10.0),
            log_uniform(1e-2, 1.0),
            log_uniform(0.1, 10.0),
        ),
        (
            prop::array::uniform3(-1.0..1.0f64),
            prop::array::uniform3(-0.6..0.6f64),
            prop::array::uniform3(-0.6..0.6f64),
        ),
        finger_strategies,
        (0.3..2.0f64, 0.0..2.0f64),
    )
        .prop_map(
            move |((mass, radius, duration), (shift, start_angles, turn), fingers, cone)| {
                let mut text = format!(
                    "structure = \"special_hand\"\n\
                     [motion]\nduration = {duration:e}\nsamples = 51\n\
                     [object]\nmass = {mass:e}\nradius = {radius:e}\n"
                );
                for f in &fingers {
                    text += &format!(
                        "[[fingers]]\nbase = {}\ntip_radius = {:e}\nsegment_masses = {}\n\
                         tip_mass = {:e}\nroller_axes = [{}, {}]\n",
                        array(&f.base.map(|v| v * radius)),
                        f.tip_radius * radius,
                        array(&f.masses[..3]),
                        f.masses[3] * 0.1,
                        array(&f.axes[0]),
                        array(&f.axes[1]),
                    );
                }
                let pairs = |pick: &dyn Fn(&RandomFinger) -> [f64; 2]| -> String {
                    let items: Vec<String> = fingers.iter().map(|f| array(&pick(f))).collect();
                    format!("[{}]", items.join(", "))
                };
                let centre = [0.1, 0.1, 0.5].map(|v| v * radius * 4.0);
                let goal_centre = [
                    centre[0] + shift[0] * radius,
                    centre[1] + shift[1] * radius,
                    centre[2] + shift[2] * radius,
                ];
                let goal_angles = [
                    start_angles[0] + turn[0],
                    start_angles[1] + turn[1],
                    start_angles[2] + turn[2],
                ];
                text += &format!(
                    "[start]\nposition = {}\norientation = {}\ncontacts = {}\n\
                     [goal]\nposition = {}\norientation = {}\ncontacts = {}\n",
                    array(&centre),
                    array(&start_angles),
                    pairs(&|f| f.start),
                    array(&goal_centre),
                    array(&goal_angles),
                    pairs(&|f| f.goal),
                );
                match forces {
                    Forces::MinNorm => text += "[forces]\nmethod = \"min_norm\"\n",
                    Forces::FrictionCone => {
                        text += &format!(
                            "[forces]\nmethod = \"friction_cone\"\nfriction = {:e}\n\
                             min_normal_force = {:e}\n",
                            cone.0,
                            cone.1 * mass
                        )
                    }
                }
                text
            },
        )
}

#[test]
fn random_three_finger_special_hands_plan_or_are_refused_with_exit_2() {
    check_property(
        "special_hand, 3 fingers, min_norm",
        special_hand(3, Forces::MinNorm),
        64,
    );
}

#[test]
fn random_four_finger_special_hands_plan_or_are_refused_with_exit_2() {
    check_property(
        "special_hand, 4 fingers, min_norm",
        special_hand(4, Forces::MinNorm),
        48,
    );
}

#[test]
fn random_friction_cone_special_hands_plan_or_are_refused_with_exit_2() {
    check_property(
        "special_hand, 3 fingers, friction_cone",
        special_hand(3, Forces::FrictionCone),
        16,
    );
}

/// The ranges above keep every hand valid in the sense of validation: sanity of the generators
/// (a generator that only produced refused hand files would make the properties vacuous).
#[test]
fn the_generators_produce_hands_that_validate() {
    let mut runner = TestRunner::new(Config {
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed()),
        ..Config::default()
    });
    let strategies: Vec<(&str, BoxedStrategy<String>)> = vec![
        ("no_pivoting", no_pivoting_hand().boxed()),
        ("flat_output", three_inputs_hand().boxed()),
        ("sphere_three_planes", three_planes_hand().boxed()),
        ("special_hand", special_hand(3, Forces::MinNorm).boxed()),
        (
            "special_hand friction",
            special_hand(4, Forces::FrictionCone).boxed(),
        ),
    ];
    for (name, strategy) in strategies {
        let mut valid = 0;
        for _ in 0..20 {
            let text = strategy.new_tree(&mut runner).unwrap().current();
            if Hand::from_toml_str(&text, "<random>").is_ok() {
                valid += 1;
            }
        }
        assert!(valid >= 10, "{name}: only {valid} of 20 hands validate");
    }
}
