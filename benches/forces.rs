//! Force distribution over 1001 samples — the planar disc's side grasp and Example 6 — by minimum norm
//! and by friction cones: the reduced method (`cone_fast`, one core, warm-started along the samples)
//! and Clarabel alone with a fresh solver per sample or a reused one, serial or parallel.

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::forces::{distribute_with, Execution, ForceSamples};
use flathand::structures::planar_disc::PlanarDisc;
use flathand::{Hand, Structure};
use std::hint::black_box;

const HAND: &str = include_str!("../hands/planar_disc_friction.toml");
const EXAMPLE_6: &str = include_str!("../hands/special_hand_friction.toml");

fn planar_problems() -> (Hand, ForceSamples<3, 2>) {
    let hand = Hand::from_toml_str(HAND, "planar_disc_friction.toml").unwrap();
    let structure = PlanarDisc::new(hand.as_planar_disc().unwrap()).unwrap();
    let samples = structure.force_samples().unwrap();
    (hand, samples)
}

fn forces(c: &mut Criterion) {
    let (hand, samples) = planar_problems();
    let cone = hand.force_method().unwrap();
    let min_norm = flathand::hand::ForceMethod::MinNorm {};
    let mut group = c.benchmark_group("planar_forces_1001");
    group.sample_size(20);
    group.bench_function("min_norm", |b| {
        b.iter(|| distribute_with(&min_norm, black_box(&samples), Execution::default()).unwrap())
    });
    for (name, reuse_solver, parallel, fast) in [
        ("cone_fast", true, false, true),
        ("cone_fresh_serial", false, false, false),
        ("cone_reused_serial", true, false, false),
        ("cone_fresh_parallel", false, true, false),
        ("cone_reused_parallel", true, true, false),
    ] {
        let execution = Execution {
            reuse_solver,
            parallel,
            fast,
        };
        group.bench_function(name, |b| {
            b.iter(|| distribute_with(cone, black_box(&samples), execution).unwrap())
        });
    }
    group.finish();
    let structure = PlanarDisc::new(hand.as_planar_disc().unwrap()).unwrap();
    c.bench_function("planar_disc_friction/plan_1001", |b| {
        b.iter(|| black_box(structure.plan().unwrap()))
    });

    // Example 6: 3 contacts, 9 force components, second-order cones
    let hand = Hand::from_toml_str(EXAMPLE_6, "special_hand_friction.toml").unwrap();
    let structure = flathand::structures::build(&hand).unwrap();
    let Some(flathand::hand::ForceMethod::FrictionCone(_)) = hand.force_method() else {
        panic!("special_hand_friction.toml uses friction cones")
    };
    let samples = match &hand {
        Hand::SpecialHand(h) => flathand::structures::special_hand::SpecialHandStructure::new(h)
            .unwrap()
            .force_samples()
            .unwrap(),
        _ => unreachable!(),
    };
    let cone = hand.force_method().unwrap();
    let mut group = c.benchmark_group("example6_forces_1001");
    group.sample_size(10);
    group.bench_function("min_norm", |b| {
        b.iter(|| distribute_with(&min_norm, black_box(&samples), Execution::default()).unwrap())
    });
    for (name, reuse_solver, parallel, fast) in [
        ("cone_fast", true, false, true),
        ("cone_fresh_serial", false, false, false),
        ("cone_reused_serial", true, false, false),
        ("cone_fresh_parallel", false, true, false),
        ("cone_reused_parallel", true, true, false),
    ] {
        let execution = Execution {
            reuse_solver,
            parallel,
            fast,
        };
        group.bench_function(name, |b| {
            b.iter(|| distribute_with(cone, black_box(&samples), execution).unwrap())
        });
    }
    group.finish();
    let mut group = c.benchmark_group("example6_friction");
    group.sample_size(10);
    group.bench_function("plan_1001", |b| {
        b.iter(|| black_box(structure.plan().unwrap()))
    });
    group.finish();
}

criterion_group!(benches, forces);
criterion_main!(benches);
