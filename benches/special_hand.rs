//! The special-morphology hand of Example 6: planning 1001 samples in memory (flat output, contact
//! geometry, joints (44), roller rates (69) and their quadrature, minimum-norm forces, torques), and
//! verifying them (including the DOP853 re-integration).

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::structures::special_hand::SpecialHandStructure;
use flathand::{Hand, Structure};
use std::hint::black_box;

const HAND: &str = include_str!("../hands/special_hand.toml");

fn special_hand(c: &mut Criterion) {
    let Hand::SpecialHand(hand) = Hand::from_toml_str(HAND, "special_hand.toml").unwrap() else {
        panic!("special_hand.toml is a special hand")
    };
    assert_eq!(hand.motion.samples, 1001);
    c.bench_function("special_hand/plan_1001_min_norm", |b| {
        b.iter(|| {
            let structure = SpecialHandStructure::new(black_box(&hand)).unwrap();
            black_box(structure.plan().unwrap())
        })
    });
    let structure = SpecialHandStructure::new(&hand).unwrap();
    let plan = structure.plan().unwrap();
    c.bench_function("special_hand/object_state", |b| {
        b.iter(|| black_box(structure.object_state(black_box(0.37)).unwrap()))
    });
    let object = structure.object_state(0.37).unwrap();
    c.bench_function("special_hand/finger_state", |b| {
        b.iter(|| black_box(structure.finger_state(1, black_box(0.37), &object).unwrap()))
    });
    c.bench_function("special_hand/verify_1001", |b| {
        b.iter(|| black_box(structure.verify(black_box(&plan)).unwrap()))
    });
}

criterion_group!(benches, special_hand);
criterion_main!(benches);
