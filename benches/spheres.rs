//! The sphere structures: planning 1001 samples in memory with each planner (sphere on a plane: no
//! pivoting, flat output, rest to rest, no pivoting to a full five-dimensional goal; sphere between
//! three planes), and verifying them (`benches/README.md`); and the full-configuration survey:
//! 10,000 seeded random goals (φ, ψ anywhere, |θ| ≤ 1.2 at both ends, the contact point moved by
//! up to 10 R in any direction), each planned with 1001 samples, with the success rate, the worst
//! terminal error of the plans and the median and 99th-percentile planning time.

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::structures::sphere_plane::SpherePlane;
use flathand::structures::sphere_three_planes::SphereThreePlanes;
use flathand::{Hand, Structure};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

const SPHERE_PLANE: &str = include_str!("../hands/sphere_plane.toml");
const THREE_INPUTS: &str = include_str!("../hands/sphere_plane_three_inputs.toml");
const THREE_PLANES: &str = include_str!("../hands/sphere_three_planes.toml");
const FULL: &str = include_str!("../hands/sphere_plane_full.toml");

/// Uniform numbers in [a, b) from a SplitMix64 sequence.
fn uniform(state: &mut u64, a: f64, b: f64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    a + (b - a) * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64)
}

/// The angle of $\Omega_a^{\mathsf T}\Omega_b$, rad.
fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let m = a.transpose() * b;
    let sine = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        )
        .norm();
    sine.atan2(0.5 * (m.trace() - 1.0))
}

/// The survey of full-configuration goals (module documentation), printed once.
fn full_configuration_survey() {
    let mut hand = sphere_plane_hand(FULL);
    let radius = hand.object.radius;
    let mut state = 2026;
    let goals = 10_000;
    let (mut planned, mut worst_angle, mut worst_contact) = (0, 0.0_f64, 0.0_f64);
    let mut times = Vec::with_capacity(goals);
    for _ in 0..goals {
        let mut angles = [0.0; 6];
        for (i, angle) in angles.iter_mut().enumerate() {
            let range = if i % 3 == 1 { 1.2 } else { PI };
            *angle = uniform(&mut state, -range, range);
        }
        let (direction, distance) = (uniform(&mut state, -PI, PI), uniform(&mut state, 0.0, 10.0));
        let (start, goal) = (&mut hand.start, &mut hand.goal);
        (start.phi.0, start.theta.0, start.psi.0) = (angles[0], angles[1], angles[2]);
        (goal.phi.0, goal.theta.0, goal.psi.0) = (angles[3], angles[4], angles[5]);
        goal.x_c = Some(radius * distance * direction.cos());
        goal.y_c = Some(radius * distance * direction.sin());
        let clock = Instant::now();
        let plan = SpherePlane::new(black_box(&hand)).and_then(|s| s.plan());
        times.push(clock.elapsed().as_secs_f64());
        let Ok(plan) = plan else { continue };
        planned += 1;
        let table = &plan.trajectory;
        let last = table.row(table.rows() - 1);
        let value = |name: &str| last[table.index(name).unwrap()];
        let rpy = |phi, theta, psi| flathand::rotations::rpy_matrix(&Vector3::new(phi, theta, psi));
        let reached = rpy(value("phi"), value("theta"), value("psi"));
        let wanted = rpy(angles[3], angles[4], angles[5]);
        worst_angle = worst_angle.max(rotation_angle(&wanted, &reached));
        let miss = (value("x_c") - hand.goal.x_c.unwrap())
            .abs()
            .max((value("y_c") - hand.goal.y_c.unwrap()).abs());
        worst_contact = worst_contact.max(miss / radius);
    }
    times.sort_by(f64::total_cmp);
    let micro = |q: f64| times[((goals - 1) as f64 * q) as usize] * 1e6;
    println!(
        "sphere_plane/full_configuration/survey: {planned} of {goals} goals planned ({:.2} %), \
         worst terminal error {worst_angle:.2e} rad, {worst_contact:.2e} R; planning time for 1001 \
         samples: median {:.1} µs, 99th percentile {:.1} µs, largest {:.1} µs",
        100.0 * planned as f64 / goals as f64,
        micro(0.5),
        micro(0.99),
        micro(1.0)
    );
}

fn sphere_plane_hand(text: &str) -> flathand::hand::SpherePlaneHand {
    let Hand::SpherePlane(hand) = Hand::from_toml_str(text, "bench").unwrap() else {
        panic!("a sphere_plane hand")
    };
    hand
}

fn spheres(c: &mut Criterion) {
    let rest_to_rest = SPHERE_PLANE.replace("\"no_pivoting\"", "\"rest_to_rest\"");
    full_configuration_survey();
    for (name, text) in [
        ("no_pivoting", SPHERE_PLANE),
        ("full_configuration", FULL),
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
