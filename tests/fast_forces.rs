//! The reduced friction-cone method (internal forces, closed form or semismooth Newton) against
//! Clarabel, the reference: on every sample of every shipped hand with friction cones and on
//! seeded random grasps, the forces agree to 1e-7 relative and the infeasible samples are the same.

use flathand::forces::{
    friction_cone_each, planar_block, spatial_block, Execution, ForceSamples, FrictionCone,
    SampleSolution,
};
use flathand::hand::ForceMethod;
use flathand::structures::planar_disc::PlanarDisc;
use flathand::structures::special_hand::SpecialHandStructure;
use flathand::Hand;
use nalgebra::{SVector, Vector2, Vector3};

/// Largest allowed difference of the fast forces from Clarabel's, relative to the largest force.
const AGREEMENT: f64 = 1e-7;

/// What a comparison found.
#[derive(Debug, Default)]
struct Comparison {
    /// Largest relative difference of the samples that agree to [`AGREEMENT`].
    largest: f64,
    /// Samples where Clarabel's forces are further than [`AGREEMENT`] from the fast ones, and the
    /// fast ones are certified better.
    clarabel_off: usize,
    /// Largest relative difference of those.
    largest_off: f64,
    /// Feasible samples solved by the reduced method.
    by_fast: usize,
    /// Feasible samples.
    feasible: usize,
    /// Infeasible samples (for both).
    infeasible: usize,
}

impl Comparison {
    fn add(&mut self, other: Comparison) {
        self.largest = self.largest.max(other.largest);
        self.largest_off = self.largest_off.max(other.largest_off);
        self.clarabel_off += other.clarabel_off;
        self.by_fast += other.by_fast;
        self.feasible += other.feasible;
        self.infeasible += other.infeasible;
    }
}

/// Compares the two solutions sample by sample.
fn compare<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    what: &str,
) -> Comparison {
    let fast = friction_cone_each(settings, samples, Execution::default());
    let reference = friction_cone_each(settings, samples, Execution::CLARABEL);
    let mut found = Comparison::default();
    let Comparison {
        largest,
        clarabel_off,
        largest_off,
        by_fast,
        feasible,
        infeasible,
    } = &mut found;
    for (k, (a, b)) in fast.iter().zip(&reference).enumerate() {
        match (a, b) {
            (
                SampleSolution::Solved { forces, fast },
                SampleSolution::Solved {
                    forces: expected, ..
                },
            ) => {
                let scale = expected.iter().map(|f| f.norm()).fold(0.0, f64::max);
                let difference = forces
                    .iter()
                    .zip(expected)
                    .map(|(f, e)| (f - e).norm())
                    .fold(0.0, f64::max);
                let relative = difference / scale;
                if relative > AGREEMENT {
                    // Clarabel's forces are accurate to about the square root of its tolerance
                    // where a constraint is weakly active, its objective to the tolerance itself:
                    // accept a larger difference only where the fast forces are admissible to
                    // 1e-12 and their objective is below Clarabel's or above it by at most 1e-10
                    // relative (Clarabel's tolerance, 1e-11, cannot tell such points apart)
                    let (fast_objective, fast_violation) =
                        objective_and_violation(settings, samples, k, forces);
                    let (objective, violation) =
                        objective_and_violation(settings, samples, k, expected);
                    assert!(
                        fast_violation <= 1e-12 * scale
                            && fast_objective - objective <= 1e-10 * objective.abs(),
                        "{what}, sample {k}: fast {forces:?} vs Clarabel {expected:?} \
                         ({relative:.3e}; objectives {fast_objective:.15e} and {objective:.15e}, \
                         violations {fast_violation:.3e} and {violation:.3e})"
                    );
                    *clarabel_off += 1;
                    *largest_off = largest_off.max(relative);
                } else {
                    *largest = largest.max(relative);
                }
                *feasible += 1;
                *by_fast += usize::from(*fast);
            }
            (SampleSolution::Infeasible { .. }, SampleSolution::Infeasible { .. }) => {
                *infeasible += 1
            }
            (a, b) => panic!("{what}, sample {k}: fast {a:?} but Clarabel {b:?}"),
        }
    }
    found
}

fn objective_and_violation<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    k: usize,
    forces: &[SVector<f64, K>],
) -> (f64, f64) {
    let m = samples.contacts;
    let data = settings.cone_data::<K>(m);
    let (mut objective, mut violation) = (0.0, 0.0_f64);
    for (i, f) in forces.iter().enumerate() {
        let n = samples.normals[k * m + i];
        objective += data.weights[i] * (f - data.reference[i]).norm_squared();
        let normal = f.dot(&n);
        let tangential = (f - n * normal).norm();
        violation = violation
            .max(data.min_normal_force - normal)
            .max(tangential - data.friction[i] * normal);
    }
    (objective, violation)
}

fn settings(hand: &Hand) -> Option<FrictionCone> {
    match hand.force_method()? {
        ForceMethod::FrictionCone(c) => Some(c.clone()),
        ForceMethod::MinNorm {} => None,
    }
}

/// Every sample of every shipped hand with friction cones (the infeasible side grasp included).
#[test]
fn shipped_hands_agree_with_clarabel() {
    let directory = format!("{}/hands", env!("CARGO_MANIFEST_DIR"));
    let mut hands = 0;
    for entry in std::fs::read_dir(&directory).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let hand = Hand::from_file(&path).unwrap();
        let Some(cone) = settings(&hand) else {
            continue;
        };
        let found = match &hand {
            Hand::PlanarDisc(_) => {
                let structure = PlanarDisc::new(hand.as_planar_disc().unwrap()).unwrap();
                compare(&cone, &structure.force_samples().unwrap(), &name)
            }
            Hand::SpecialHand(h) => {
                let structure = SpecialHandStructure::new(h).unwrap();
                compare(&cone, &structure.force_samples().unwrap(), &name)
            }
            _ => panic!("{name}: friction cones on a structure without forces"),
        };
        eprintln!("{name}: {found:?}");
        // the reduced method solves every feasible sample itself
        assert_eq!(found.by_fast, found.feasible, "{name}");
        if name.contains("infeasible") {
            assert!(found.infeasible > 0, "{name} has no infeasible sample");
        } else {
            assert_eq!(found.infeasible, 0, "{name}");
        }
        // Clarabel is the one off the optimum on a few samples, never more than 5 %
        assert!(
            found.clarabel_off * 20 <= found.feasible,
            "{name}: {found:?}"
        );
        hands += 1;
    }
    assert!(hands >= 3, "only {hands} hands with friction cones");
}

/// A small seeded generator (xorshift64*), so that the random grasps are the same on every run.
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.next()
    }
}

fn random_settings(random: &mut Random, contacts: usize, components: usize) -> FrictionCone {
    let weighted = random.next() < 0.5;
    let referenced = random.next() < 0.3;
    let mut settings = FrictionCone {
        friction: random.between(0.1, 1.2),
        min_normal_force: if random.next() < 0.2 {
            0.0
        } else {
            random.between(0.05, 2.0)
        },
        weights: if weighted {
            (0..contacts).map(|_| random.between(0.2, 5.0)).collect()
        } else {
            Vec::new()
        },
        reference: if referenced {
            (0..contacts)
                .map(|_| (0..components).map(|_| random.between(-1.0, 1.0)).collect())
                .collect()
        } else {
            Vec::new()
        },
        report_all_infeasible: false,
        margin: if random.next() < 0.3 {
            random.between(0.0, 0.5)
        } else {
            0.0
        },
    };
    settings.validate("forces", contacts, components).unwrap();
    settings
}

/// 1,200 random spatial grasps — three or four point contacts on a sphere, inward normals, a random
/// wrench — and 1,000 random planar two-finger grasps, each sample on its own (cold start).
#[test]
fn random_grasps_agree_with_clarabel() {
    let mut random = Random(0x5eed_f00d_1234_5678);
    let mut spatial = Comparison::default();
    for trial in 0..1200 {
        let m = 3 + trial % 2;
        let radius = random.between(0.03, 0.2);
        let settings = random_settings(&mut random, m, 3);
        let mut samples = ForceSamples::<6, 3>::with_capacity(m, 1);
        for _ in 0..m {
            // a point on the sphere, with its inward normal
            let z = random.between(-0.9, 0.9);
            let angle = random.between(0.0, std::f64::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            let u = Vector3::new(s * angle.cos(), s * angle.sin(), z);
            samples.blocks.push(spatial_block(&(radius * u)));
            samples.normals.push(-u);
        }
        let mass = random.between(0.05, 1.0);
        let w = SVector::<f64, 6>::from_fn(|k, _| {
            let force = if k == 2 { mass * 9.81 } else { 0.0 };
            let size = if k < 3 {
                mass * 3.0
            } else {
                mass * radius * radius
            };
            force + random.between(-size, size)
        });
        samples.times.push(trial as f64);
        samples.wrenches.push(w);
        spatial.add(compare(
            &settings,
            &samples,
            &format!("spatial grasp {trial}"),
        ));
    }
    eprintln!("spatial: {spatial:?}");
    assert!(
        spatial.feasible >= 300 && spatial.infeasible >= 100,
        "{spatial:?}"
    );
    assert!(
        spatial.by_fast * 100 >= spatial.feasible * 95,
        "{spatial:?}"
    );

    let mut planar = Comparison::default();
    for trial in 0..1000 {
        let radius = random.between(0.02, 0.1);
        let settings = random_settings(&mut random, 2, 2);
        let mut samples = ForceSamples::<3, 2>::with_capacity(2, 1);
        let first = random.between(0.0, std::f64::consts::TAU);
        for angle in [first, first + random.between(0.5, 5.8)] {
            let u = Vector2::new(angle.cos(), angle.sin());
            samples.blocks.push(planar_block(&(radius * u)));
            samples.normals.push(-u);
        }
        let mass = random.between(0.05, 1.0);
        let w = nalgebra::Vector3::new(
            random.between(-2.0, 2.0) * mass,
            mass * 9.81 + random.between(-2.0, 2.0) * mass,
            random.between(-1.0, 1.0) * mass * radius * radius,
        );
        samples.times.push(trial as f64);
        samples.wrenches.push(w);
        planar.add(compare(
            &settings,
            &samples,
            &format!("planar grasp {trial}"),
        ));
    }
    eprintln!("planar: {planar:?}");
    assert!(
        planar.feasible >= 200 && planar.infeasible >= 100,
        "{planar:?}"
    );
    assert_eq!(
        planar.by_fast, planar.feasible,
        "the closed form solves every feasible sample"
    );
    assert_eq!(planar.clarabel_off, 0, "{planar:?}");
}

/// Replaces the `friction = …` line of a hand file's `[forces]` table.
fn with_friction(text: &str, friction: f64) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("friction =") {
            out.push_str(&format!("friction = {friction:e}\n"));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// Example 6 needs μ* ≈ 0.221, binding near the goal at finger 3 (issue 17): planning with μ 0.1 %
/// above μ* succeeds and 0.1 % below is refused, at a time and finger named.
#[test]
fn friction_needed_is_the_boundary_of_feasibility() {
    let path = format!(
        "{}/hands/special_hand_friction.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let hand = Hand::from_toml_str(&text, "special_hand_friction.toml").unwrap();
    let verified = flathand::plan_and_verify(&hand).unwrap();
    let needed = verified.report.friction_needed.clone().unwrap();
    assert!((needed.value - 0.221).abs() < 1e-3, "{needed:?}");
    assert_eq!(needed.contact, Some(3));
    assert!(needed.at_time.unwrap() > 0.9, "{needed:?}");
    // per contact, finger 3 needs the plan's μ* (to the bisection's accuracy near the boundary,
    // where the feasibility decisions are Clarabel's, about 1e-6); the others less
    let contacts: Vec<_> = verified
        .report
        .contact_forces
        .iter()
        .map(|c| c.friction_needed.clone().unwrap().value)
        .collect();
    assert!(
        (contacts[2] - needed.value).abs() <= 1e-5 * needed.value,
        "{contacts:?}"
    );
    assert!(contacts[0] < needed.value && contacts[1] < needed.value);
    let json = verified.report.to_json();
    assert!(json.contains("\"friction_needed\""), "{json}");

    let above = with_friction(&text, needed.value * 1.001);
    let hand = Hand::from_toml_str(&above, "above.toml").unwrap();
    let report = flathand::plan_and_verify(&hand).unwrap().report;
    assert!(report.passed);
    let below = with_friction(&text, needed.value * 0.999);
    let hand = Hand::from_toml_str(&below, "below.toml").unwrap();
    match flathand::plan_and_verify(&hand) {
        Err(flathand::Error::Infeasible { time, contact, .. }) => {
            // the first sample of the infeasible interval around the binding one
            assert!(
                time > 0.8 && time <= needed.at_time.unwrap(),
                "refused at t = {time}"
            );
            assert!((1..=3).contains(&contact));
        }
        other => panic!(
            "μ below μ* was not refused: {:?}",
            other.map(|v| v.report.passed)
        ),
    }
}

/// A margin δ keeps every force inside the cone of (1 − δ) μ: the verification checks that cone, and
/// a margin that leaves too little friction is refused like too small a μ.
#[test]
fn margin_keeps_the_forces_inside_the_smaller_cone() {
    let path = format!(
        "{}/hands/special_hand_friction.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    // [forces] is the file's last table
    let with_margin = |margin: f64| format!("{text}\nmargin = {margin}\n");
    let hand = Hand::from_toml_str(&with_margin(0.3), "margin.toml").unwrap();
    let verified = flathand::plan_and_verify(&hand).unwrap();
    let largest = verified
        .report
        .contact_forces
        .iter()
        .map(|c| c.max_tangential_ratio)
        .fold(0.0, f64::max);
    assert!(largest <= 0.35 * (1.0 + 1e-9), "largest ratio {largest}");
    assert!(
        largest > 0.349,
        "the cone of 0.35 binds somewhere: {largest}"
    );
    // 0.5 (1 − 0.6) = 0.2 < μ* ≈ 0.221: refused
    let hand = Hand::from_toml_str(&with_margin(0.6), "margin.toml").unwrap();
    assert!(matches!(
        flathand::plan_and_verify(&hand),
        Err(flathand::Error::Infeasible { .. })
    ));
    // the range
    for bad in [-0.1, 0.95, f64::NAN] {
        let text = with_margin(bad).replace("margin = NaN", "margin = nan");
        let error = Hand::from_toml_str(&text, "margin.toml")
            .unwrap_err()
            .to_string();
        assert!(error.contains("forces.margin"), "{bad}: {error}");
    }
}
