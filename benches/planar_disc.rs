//! Planar two-finger disc: planning 1001 samples in memory (flat output, geometry, joints, minimum-norm
//! forces, torques), verifying them, and writing the CSV files.

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::structures::planar_disc::PlanarDisc;
use flathand::{output, Hand, Structure};
use std::hint::black_box;

const HAND: &str = include_str!("../hands/planar_disc.toml");

fn planar_disc(c: &mut Criterion) {
    let Hand::PlanarDisc(hand) = Hand::from_toml_str(HAND, "planar_disc.toml").unwrap() else {
        panic!("planar_disc.toml is a planar disc")
    };
    c.bench_function("planar_disc/plan_1001", |b| {
        b.iter(|| {
            let structure = PlanarDisc::new(black_box(&hand)).unwrap();
            black_box(structure.plan().unwrap())
        })
    });
    let structure = PlanarDisc::new(&hand).unwrap();
    let plan = structure.plan().unwrap();
    c.bench_function("planar_disc/verify_1001", |b| {
        b.iter(|| black_box(structure.verify(black_box(&plan)).unwrap()))
    });
    c.bench_function("planar_disc/write_csv_1001", |b| {
        b.iter(|| {
            let trajectory = output::trajectory_csv(black_box(&plan.trajectory));
            let torques = output::torques_csv(&plan.trajectory);
            black_box((trajectory, torques))
        })
    });
}

criterion_group!(benches, planar_disc);
criterion_main!(benches);
