//! The sphere structures: planning 1001 samples in memory with each planner (sphere on a plane: no
//! pivoting, flat output, rest to rest; sphere between three planes), and verifying them
//! (`benches/README.md`).

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::structures::sphere_plane::SpherePlane;
use flathand::structures::sphere_three_planes::SphereThreePlanes;
use flathand::{Hand, Structure};
use std::hint::black_box;

const SPHERE_PLANE: &str = include_str!("../hands/sphere_plane.toml");
const THREE_INPUTS: &str = include_str!("../hands/sphere_plane_three_inputs.toml");
const THREE_PLANES: &str = include_str!("../hands/sphere_three_planes.toml");

fn sphere_plane_hand(text: &str) -> flathand::hand::SpherePlaneHand {
    let Hand::SpherePlane(hand) = Hand::from_toml_str(text, "bench").unwrap() else {
        panic!("a sphere_plane hand")
    };
    hand
}

fn spheres(c: &mut Criterion) {
    let rest_to_rest = SPHERE_PLANE.replace("\"no_pivoting\"", "\"rest_to_rest\"");
    for (name, text) in [
        ("no_pivoting", SPHERE_PLANE),
        ("flat_output", THREE_INPUTS),
        ("rest_to_rest", rest_to_rest.as_str()),
    ] {
        let hand = sphere_plane_hand(text);
        c.bench_function(&format!("sphere_plane/{name}/plan_1001"), |b| {
            b.iter(|| {
                let structure = SpherePlane::new(black_box(&hand)).unwrap();
                black_box(structure.plan().unwrap())
            })
        });
        let structure = SpherePlane::new(&hand).unwrap();
        let plan = structure.plan().unwrap();
        c.bench_function(&format!("sphere_plane/{name}/verify_1001"), |b| {
            b.iter(|| black_box(structure.verify(black_box(&plan)).unwrap()))
        });
    }
    let Hand::SphereThreePlanes(hand) = Hand::from_toml_str(THREE_PLANES, "bench").unwrap() else {
        panic!("a sphere_three_planes hand")
    };
    c.bench_function("sphere_three_planes/plan_1001", |b| {
        b.iter(|| {
            let structure = SphereThreePlanes::new(black_box(&hand)).unwrap();
            black_box(structure.plan().unwrap())
        })
    });
    let structure = SphereThreePlanes::new(&hand).unwrap();
    let plan = structure.plan().unwrap();
    c.bench_function("sphere_three_planes/verify_1001", |b| {
        b.iter(|| black_box(structure.verify(black_box(&plan)).unwrap()))
    });
}

criterion_group!(benches, spheres);
criterion_main!(benches);
