//! Integration tests of the nonholonomy toolkit against the seeds' published answers.
//!
//! Seeds: MLS = Murray, Li, Sastry ch. 7–8 (seed 002); Oriolo slides (seed 001); Bona slides
//! (seed 000); the paper = Kiss, Lévine, Lantos 2002 (seed 003) with docs/output-contract.md.

use flathand::nonholonomy::catalogue::{self, *};
use flathand::nonholonomy::cli::analyze;
use flathand::nonholonomy::dual::{Jet, JetSpace, Scalar};
use flathand::nonholonomy::fields::{jacobian, lie_bracket, DynVectorFields, VectorFields};
use flathand::nonholonomy::filtration::{
    filtration, rank, regularity, Filtration, FiltrationOptions,
};
use flathand::nonholonomy::hall::{witt_dimension, HallBasis};
use flathand::nonholonomy::pfaffian::{
    derived_flag, frobenius, integral, pfaffian_derived_flag, NullSpace, PfaffianSystem,
};
use flathand::Error;

const TOL: f64 = 1e-8;

fn growth(system: &dyn DynVectorFields, q: &[f64]) -> Filtration {
    filtration(system, q, &FiltrationOptions::default()).unwrap()
}

fn assert_growth(system: &dyn DynVectorFields, points: &[Vec<f64>], expected: &[usize]) {
    for q in points {
        let f = growth(system, q);
        assert_eq!(f.growth_vector(), expected, "growth vector at {q:?}");
        assert!(f.rank_condition(), "rank condition at {q:?}");
        assert_eq!(f.degree_of_nonholonomy(), expected.len(), "degree at {q:?}");
        let reg = regularity(system, q, &FiltrationOptions::default(), 4, 1e-3).unwrap();
        assert!(reg.regular, "regular near {q:?}: {:?}", reg.samples);
    }
}

fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{a:?} vs {b:?}");
    }
}

/// Deterministic "generic" points of dimension n: a few spread-out values per coordinate.
fn points(n: usize, scale: f64) -> Vec<Vec<f64>> {
    let seeds = [0.3, -0.7, 1.1, -1.9, 2.6];
    (0..4)
        .map(|p| {
            (0..n)
                .map(|i| scale * seeds[(i + 2 * p) % 5] * (1.0 + 0.1 * p as f64))
                .collect()
        })
        .collect()
}

// ---------------------------------------------------------------- jets (forward-mode AD)

#[test]
fn jets_give_exact_higher_derivatives() {
    // f(x, y) = sin(x) exp(y) / (1 + x^2) + ln(2 + y) sqrt(3 + x): compare derivatives with
    // central finite differences (an extra check; the toolkit itself never uses them).
    fn f<S: Scalar>(x: S, y: S) -> S {
        x.sin() * y.exp() / (x.clone() * x.clone() + 1.0) + (y + 2.0).ln() * (x + 3.0).sqrt()
    }
    let (x0, y0) = (0.4, -0.3);
    let space = JetSpace::new(2, 3);
    let vars = space.variables_at(&[x0, y0]);
    let jet = f(vars[0].clone(), vars[1].clone());
    assert!((jet.value() - f(x0, y0)).abs() < 1e-15);
    let h = 1e-5;
    let fx = (f(x0 + h, y0) - f(x0 - h, y0)) / (2.0 * h);
    let fy = (f(x0, y0 + h) - f(x0, y0 - h)) / (2.0 * h);
    assert!((jet.gradient(0) - fx).abs() < 1e-8);
    assert!((jet.gradient(1) - fy).abs() < 1e-8);
    // Second mixed derivative via derivative of derivative.
    let fxy = jet.derivative(0).derivative(1).value();
    let h = 1e-4;
    let fd = (f(x0 + h, y0 + h) - f(x0 + h, y0 - h) - f(x0 - h, y0 + h) + f(x0 - h, y0 - h))
        / (4.0 * h * h);
    assert!((fxy - fd).abs() < 1e-6, "{fxy} vs {fd}");
    // Exact polynomial check: d^3/dx^3 of x^3 y is 6 y.
    let p = vars[0].powi(3) * vars[1].clone();
    let d3 = p.derivative(0).derivative(0).derivative(0).value();
    assert!((d3 - 6.0 * y0).abs() < 1e-14);
    // Constants survive: derivative of a constant jet is zero.
    assert_eq!(Jet::from_constant(2.0).derivative(0).value(), 0.0);
}

#[test]
fn jacobian_of_car_field_is_exact() {
    // MLS (7.14): g1 = (cos θ, sin θ, tan φ / l, 0); ∂/∂θ and ∂/∂φ by hand.
    let car = CarRearDrive { length: 2.0 };
    let q = [0.1, 0.2, 0.7, 0.4];
    let j = jacobian(&car, 0, &q).unwrap();
    assert!((j[0][2] + 0.7f64.sin()).abs() < 1e-15);
    assert!((j[1][2] - 0.7f64.cos()).abs() < 1e-15);
    assert!((j[2][3] - 1.0 / (2.0 * 0.4f64.cos().powi(2))).abs() < 1e-14);
    assert_eq!(j[3], vec![0.0; 4]);
}

// ---------------------------------------------------------------- Philip Hall basis

#[test]
fn hall_basis_sizes_match_witt_formula() {
    // MLS Chapter 7 Exercise 14 (Witt's formula); known values for m = 2: 2, 1, 2, 3, 6, 9, 18, 30.
    let expected_m2 = [2, 1, 2, 3, 6, 9, 18, 30];
    for (l, &e) in expected_m2.iter().enumerate() {
        assert_eq!(witt_dimension(2, l + 1), e);
    }
    for (m, max) in [(2, 9), (3, 6), (4, 5), (5, 4)] {
        let basis = HallBasis::new(m, max);
        for l in 1..=max {
            assert_eq!(
                basis.count_of_length(l),
                witt_dimension(m, l),
                "m = {m}, l = {l}"
            );
        }
    }
    // MLS Example 7.12: Philip Hall basis of order 3 on g1, g2, g3 has 3 + 3 + 8 = 14 elements,
    // and [g1, [g2, g3]] is not among them (Jacobi identity).
    let basis = HallBasis::new(3, 3);
    assert_eq!(basis.len(), 14);
    let names: Vec<String> = (0..basis.len()).map(|i| basis.name(i)).collect();
    assert!(names.contains(&"[g1, [g1, g2]]".to_string()));
    assert!(names.contains(&"[g2, [g1, g3]]".to_string()));
    assert!(!names.contains(&"[g1, [g2, g3]]".to_string()));
}

// ---------------------------------------------------------------- growth vectors

#[test]
fn unicycle_growth_2_3_everywhere() {
    // Oriolo (controllability of the unicycle, dim C̄ = 3 for all q); Bona "Example: the unicycle".
    assert_growth(&Unicycle, &points(3, 1.0), &[2, 3]);
}

#[test]
fn car_rear_drive_growth_2_3_4_away_from_singularity() {
    // MLS Example 7.10: r = (2, 3, 4), regular away from φ = ±π/2, where g1 is undefined.
    let car = CarRearDrive { length: 1.5 };
    let pts: Vec<Vec<f64>> = [0.0, 0.4, -1.2, 1.5]
        .iter()
        .map(|&phi| vec![0.3, -0.2, 0.9, phi])
        .collect();
    assert_growth(&car, &pts, &[2, 3, 4]);
    // MLS Example 7.10: g3 = [g1, g2] = (0, 0, −1/(l cos²φ), 0), g4 = [g1, g3] =
    // (−sin θ/(l cos²φ), cos θ/(l cos²φ), 0, 0).
    let q = [0.3, -0.2, 0.9, 0.4];
    let c2 = 1.5 * 0.4f64.cos().powi(2);
    let g3 = lie_bracket(&car, 0, 1, &q).unwrap();
    assert_close(&g3, &[0.0, 0.0, -1.0 / c2, 0.0], 1e-14);
    let f = growth(&car, &q);
    let g4 = &f
        .brackets
        .iter()
        .find(|b| b.name == "[g1, [g1, g2]]")
        .unwrap()
        .value;
    assert_close(
        g4,
        &[-0.9f64.sin() / c2, 0.9f64.cos() / c2, 0.0, 0.0],
        1e-14,
    );
    // At φ = π/2 the model is singular: an error naming the point, not a panic.
    let singular = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2];
    assert!(matches!(
        filtration(&car, &singular, &FiltrationOptions::default()),
        Err(Error::InvalidField { .. })
    ));
}

#[test]
fn car_front_drive_growth_2_3_4_everywhere() {
    // Oriolo (FD): "no singularities in this case", dim C̄ = 4 for all q.
    let car = CarFrontDrive { length: 0.8 };
    let mut pts = points(4, 1.0);
    pts.push(vec![0.0, 0.0, 0.5, std::f64::consts::FRAC_PI_2]);
    pts.push(vec![1.0, 2.0, -0.5, -std::f64::consts::FRAC_PI_2]);
    assert_growth(&car, &pts, &[2, 3, 4]);
}

#[test]
fn bicycle_constraints_null_space_and_derived_flag() {
    // Bona "Example: the bicycle": A(q) G(q) = 0; the distribution is the car's, growth (2, 3, 4).
    let bike = Bicycle { length: 1.2 };
    for q in points(4, 0.5) {
        let g = NullSpace(bike.clone()).eval(&q);
        let a = bike.eval(&q);
        for field in &g {
            for row in &a {
                let dot: f64 = row.iter().zip(field).map(|(x, y)| x * y).sum();
                assert!(dot.abs() < 1e-14);
            }
        }
        let f = growth(&NullSpace(bike.clone()), &q);
        assert_eq!(f.growth_vector(), vec![2, 3, 4]);
        // Derived flag of the two constraints: I0 = 2, I1 = ann(Δ + [Δ, Δ]) = 1, I2 = 0.
        assert_eq!(
            pfaffian_derived_flag(&bike, &q, TOL).unwrap().dimensions,
            vec![2, 1, 0]
        );
    }
}

#[test]
fn rolling_disk_growth_2_3_4_for_all_q() {
    // MLS Example 7.9: for all q, growth vector (2, 3, 4); g3 = (ρ sin θ, −ρ cos θ, 0, 0),
    // g4 = [g2, g3] = (ρ cos θ, ρ sin θ, 0, 0).
    let disk = RollingDisk { radius: 0.25 };
    assert_growth(&disk, &points(4, 1.0), &[2, 3, 4]);
    for q in points(4, 1.0) {
        let t = q[2];
        let g3 = lie_bracket(&disk, 0, 1, &q).unwrap();
        assert_close(&g3, &[0.25 * t.sin(), -0.25 * t.cos(), 0.0, 0.0], 1e-14);
        let f = growth(&disk, &q);
        let g4 = &f
            .brackets
            .iter()
            .find(|b| b.name == "[g2, [g1, g2]]")
            .unwrap()
            .value;
        assert_close(g4, &[0.25 * t.cos(), 0.25 * t.sin(), 0.0, 0.0], 1e-14);
    }
}

#[test]
fn hopping_robot_growth_2_3_near_l_zero() {
    // MLS Example 7.7: near l = 0, growth vector (2, 3);
    // g3 = [g1, g2] = (0, 0, 2 I m (l + d) / (I + m (l + d)^2)^2).
    let hopper = HoppingRobot {
        inertia: 2.0,
        mass: 0.5,
        upper_leg: 0.7,
    };
    let pts: Vec<Vec<f64>> = [0.0, 0.05, -0.05, 0.2]
        .iter()
        .map(|&l| vec![0.3, l, -0.4])
        .collect();
    assert_growth(&hopper, &pts, &[2, 3]);
    for q in &pts {
        let s = q[1] + 0.7;
        let expected = 2.0 * 2.0 * 0.5 * s / (2.0 + 0.5 * s * s).powi(2);
        assert_close(
            &lie_bracket(&hopper, 0, 1, q).unwrap(),
            &[0.0, 0.0, expected],
            1e-14,
        );
    }
}

#[test]
fn fingertip_on_plane_growth_2_3_5_near_zero() {
    // MLS Example 7.11: in a neighbourhood of q = 0 (not containing q1 = π/2), growth (2, 3, 5).
    let pts: Vec<Vec<f64>> = vec![
        vec![0.0; 5],
        vec![0.1, -0.2, 0.3, 0.05, -0.1],
        vec![-0.3, 0.4, -0.1, 0.2, 0.6],
        vec![0.5, 0.0, 0.0, 0.0, 1.0],
    ];
    assert_growth(&FingertipPlane, &pts, &[2, 3, 5]);
    // The fields (7.19) annihilate the rolling constraints (7.17) of MLS Example 7.6, and the
    // null space of those constraints has the same growth vector.
    for q in &pts {
        for field in FingertipPlane.eval(q) {
            for row in FingertipConstraints.eval(q) {
                let dot: f64 = row.iter().zip(&field).map(|(x, y)| x * y).sum();
                assert!(dot.abs() < 1e-14, "A g = {dot} at {q:?}");
            }
        }
        assert_eq!(
            growth(&NullSpace(FingertipConstraints), q).growth_vector(),
            vec![2, 3, 5]
        );
    }
    // MLS Example 7.11 lists sec² q1 in the last component of g3 = [g1, g2]; by (7.4),
    // [g1, g2]_5 = ∂g2_5/∂q · g1 − ∂g1_5/∂q · g2 = 0 − (−sec² q1)(−1) = −sec² q1.
    let g3 = lie_bracket(&FingertipPlane, 0, 1, &[0.2, 0.0, 0.0, 0.0, 0.3]).unwrap();
    assert!((g3[4] + 1.0 / 0.2f64.cos().powi(2)).abs() < 1e-14, "{g3:?}");
}

#[test]
fn brockett_growth_2_3_and_bracket() {
    // MLS Section 8.2.1: [g1, g2] = (0, 0, 2), growth (2, 3), maximally nonholonomic.
    assert_growth(&Brockett, &points(3, 1.0), &[2, 3]);
    for q in points(3, 1.0) {
        assert_close(
            &lie_bracket(&Brockett, 0, 1, &q).unwrap(),
            &[0.0, 0.0, 2.0],
            1e-15,
        );
    }
}

#[test]
fn engel_growth_2_3_4_and_bracket() {
    // MLS Example 8.4: growth vector (2, 3, 4), [g1, g2] = (0, 0, 2, 2 q1).
    assert_growth(&Engel, &points(4, 1.0), &[2, 3, 4]);
    for q in points(4, 1.0) {
        assert_close(
            &lie_bracket(&Engel, 0, 1, &q).unwrap(),
            &[0.0, 0.0, 2.0, 2.0 * q[0]],
            1e-14,
        );
    }
}

#[test]
fn chained_form_growth_2_to_n() {
    // MLS Section 8.2.2: the (2, n) chained form has growth vector (2, 3, …, n).
    for n in 2..=8 {
        let expected: Vec<usize> = (2..=n).collect();
        assert_growth(
            &ChainedForm { dimension: n },
            &points(n, 0.5)[..2],
            &expected,
        );
    }
}

#[test]
fn n_trailer_growth_2_to_n_plus_4_degree_n_plus_3() {
    // MLS Chapter 7 Exercises 6 and 15; Oriolo "N-trailer system (n = N + 4): dim C̄ = n".
    // Computed: growth (2, 3, …, N + 4), i.e. degree of nonholonomy N + 3 — not N + 2 as Exercise 15
    // states: N = 0 is the car, whose degree is 3 (MLS Example 7.10).
    for trailers in 0..=4 {
        let system = NTrailer {
            trailers,
            length: 1.0,
            hitch: 0.8,
        };
        let expected: Vec<usize> = (2..=trailers + 4).collect();
        let mut pts = vec![];
        for p in 0..2 {
            let mut q = vec![0.2, -0.1, 0.3 - 0.5 * p as f64, 0.4];
            for i in 0..trailers {
                q.push(0.4 - 0.3 * (i + 1) as f64 + 0.2 * p as f64);
            }
            pts.push(q);
        }
        assert_growth(&system, &pts, &expected);
        let f = growth(&system, &pts[0]);
        assert_eq!(f.degree_of_nonholonomy(), trailers + 3);
        assert_ne!(f.degree_of_nonholonomy(), trailers + 2);
        assert_eq!(
            &f.relative_growth_vector()[1..],
            vec![1; trailers + 2].as_slice()
        );
    }
    // N = 0 is the rear-drive car (same fields, coordinates ordered (x, y, φ, θ)).
    let q = [0.2, -0.1, 0.3, 0.4];
    let car = growth(&CarRearDrive { length: 1.0 }, &[0.2, -0.1, 0.4, 0.3]);
    let trailer0 = growth(
        &NTrailer {
            trailers: 0,
            length: 1.0,
            hitch: 1.0,
        },
        &q,
    );
    assert_eq!(car.growth_vector(), trailer0.growth_vector());
}

#[test]
fn firetruck_is_controllable() {
    // MLS Chapter 7 Exercise 7: "show that it represents a controllable system". Computed growth
    // vector (3, 5, 6).
    let truck = Firetruck {
        cab_length: 1.0,
        trailer_length: 2.0,
    };
    assert_growth(&truck, &points(6, 0.4), &[3, 5, 6]);
}

#[test]
fn space_robot_irregular_at_equal_arm_angles_yet_controllable() {
    // MLS Example 7.8: g3 = [g1, g2] = (0, 0, 2 m² l² r (−l sin ψ1 − r sin(ψ1 − ψ2) + l sin ψ2) /
    // a33²); g3 vanishes at ψ1 = ψ2 so the filtration is not regular there; higher brackets give
    // Δ = T R³ near q = 0.
    let robot = SpaceRobot {
        inertia: 3.0,
        arm_mass: 0.5,
        joint_offset: 0.4,
        arm_length: 0.9,
    };
    let (m, r, l, i) = (0.5, 0.4, 0.9, 3.0);
    for q in points(3, 0.5) {
        let (p1, p2) = (q[0], q[1]);
        let a33 = i + 2.0 * m * l * l + 2.0 * m * r * r + 2.0 * m * r * l * (p1.cos() + p2.cos());
        let expected =
            2.0 * m * m * l * l * r * (-l * p1.sin() - r * (p1 - p2).sin() + l * p2.sin())
                / (a33 * a33);
        assert_close(
            &lie_bracket(&robot, 0, 1, &q).unwrap(),
            &[0.0, 0.0, expected],
            1e-13,
        );
    }
    for q in [
        vec![0.0, 0.0, 0.0],
        vec![0.3, 0.3, 1.0],
        vec![-0.2, -0.2, 0.5],
    ] {
        let g3 = lie_bracket(&robot, 0, 1, &q).unwrap();
        assert!(g3.iter().all(|x| x.abs() < 1e-15), "g3 = {g3:?} at {q:?}");
        let f = growth(&robot, &q);
        assert_eq!(f.ranks[..2], [2, 2], "rank Δ2 = 2 at ψ1 = ψ2");
        assert!(f.rank_condition(), "higher brackets span R³ at {q:?}");
        let reg = regularity(&robot, &q, &FiltrationOptions::default(), 4, 1e-3).unwrap();
        assert!(!reg.regular, "irregular at {q:?}");
    }
    // Near 0, away from ψ1 = ψ2: regular with growth (2, 3).
    let near: Vec<Vec<f64>> = vec![
        vec![0.1, -0.1, 0.0],
        vec![0.05, 0.0, 0.2],
        vec![-0.1, 0.08, -0.3],
    ];
    assert_growth(&robot, &near, &[2, 3]);
}

// ---------------------------------------------------------------- the paper's kinematics

#[test]
fn paper_lemma_1_derived_flags() {
    // Paper Lemma 1: derived flag of I1 = {ϖ1, ϖ2} has dimensions {2, 0}, of I2 = {ϖ1, ϖ2, ϖ3}
    // {3, 2, 0}; both fully nonholonomic; closures dim 7 − 2 + 2 = 7 and 7 − 3 + 1 + 2 = 7.
    for radius in [1.0, 0.05] {
        let rolling = SpherePlaneConstraints {
            radius,
            nonpivoting: false,
        };
        let nonpivoting = SpherePlaneConstraints {
            radius,
            nonpivoting: true,
        };
        for q in points(7, 0.5) {
            let flag1 = pfaffian_derived_flag(&rolling, &q, TOL).unwrap();
            assert_eq!(flag1.dimensions, vec![2, 0]);
            assert!(flag1.fully_nonholonomic());
            let flag2 = pfaffian_derived_flag(&nonpivoting, &q, TOL).unwrap();
            assert_eq!(flag2.dimensions, vec![3, 2, 0]);
            assert!(flag2.fully_nonholonomic());
            assert!(growth(&NullSpace(rolling.clone()), &q).rank_condition());
            assert!(growth(&NullSpace(nonpivoting.clone()), &q).rank_condition());
        }
    }
}

#[test]
fn paper_lemma_2_derived_flag() {
    // Paper Lemma 2: the derived flag of (20) has dimensions {3, 0}; closure dim 9 − 3 + 3 = 9.
    let system = SphereThreePlanesConstraints { radius: 0.1 };
    for q in points(9, 0.5) {
        let flag = pfaffian_derived_flag(&system, &q, TOL).unwrap();
        assert_eq!(flag.dimensions, vec![3, 0]);
        assert!(flag.fully_nonholonomic());
        assert!(growth(&NullSpace(system.clone()), &q).rank_condition());
    }
}

fn annihilates(rows: &[Vec<f64>], fields: &[Vec<f64>]) {
    for field in fields {
        for row in rows {
            let dot: f64 = row.iter().zip(field).map(|(x, y)| x * y).sum();
            assert!(dot.abs() < 1e-13, "ϖ(g) = {dot}");
        }
    }
}

#[test]
fn sphere_kinematics_satisfy_the_paper_constraints() {
    // (63) and (64) satisfy (11) [and (12) for (64)]; (65) corrected (docs/output-contract.md misprint 2)
    // satisfies (19)/(20). Coordinates embedded into the manifolds of Lemmas 1 and 2.
    let radius = 0.3;
    for q in points(5, 0.5) {
        let (phi, theta, psi, x, y) = (q[0], q[1], q[2], q[3], q[4]);
        let big = [x, y, 0.0, 0.0, phi, theta, psi];
        let embed = |g: &Vec<f64>| vec![g[3], g[4], 0.0, 0.0, g[0], g[1], g[2]];
        let three: Vec<Vec<f64>> = SpherePlaneThreeInputs { radius }
            .eval(&q)
            .iter()
            .map(embed)
            .collect();
        annihilates(
            &SpherePlaneConstraints {
                radius,
                nonpivoting: false,
            }
            .eval(&big),
            &three,
        );
        let two: Vec<Vec<f64>> = SpherePlaneTwoInputs { radius }
            .eval(&q)
            .iter()
            .map(embed)
            .collect();
        annihilates(
            &SpherePlaneConstraints {
                radius,
                nonpivoting: true,
            }
            .eval(&big),
            &two,
        );
    }
    for q in points(6, 0.5) {
        let big = [q[3], q[4], q[5], 0.0, 0.0, 0.0, q[0], q[1], q[2]];
        let embed = |g: &Vec<f64>| vec![g[3], g[4], g[5], 0.0, 0.0, 0.0, g[0], g[1], g[2]];
        let fields: Vec<Vec<f64>> = SphereThreePlanes { radius }
            .eval(&q)
            .iter()
            .map(embed)
            .collect();
        annihilates(&SphereThreePlanesConstraints { radius }.eval(&big), &fields);
    }
}

#[test]
fn sphere_kinematics_growth_vectors() {
    // Computed (the paper states controllability via Lemmas 1, 2 and flatness, not growth vectors):
    // (63): (3, 5); (64): (2, 3, 5); (65): (3, 6) — all satisfy the rank condition, consistent with
    // the Lemmas' "fully nonholonomic".
    assert_growth(
        &SpherePlaneThreeInputs { radius: 0.2 },
        &points(5, 0.5),
        &[3, 5],
    );
    assert_growth(
        &SpherePlaneTwoInputs { radius: 0.2 },
        &points(5, 0.5),
        &[2, 3, 5],
    );
    assert_growth(&SphereThreePlanes { radius: 0.2 }, &points(6, 0.5), &[3, 6]);
    // Singular chart cos θ = 0: an error, not a number.
    let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
    assert!(filtration(
        &SpherePlaneTwoInputs { radius: 0.2 },
        &q,
        &FiltrationOptions::default()
    )
    .is_err());
}

// ---------------------------------------------------------------- single forms (Bona)

#[test]
fn bona_example_1_is_holonomic_with_integral() {
    // Bona Example 1: ∂a1/∂y = ∂a2/∂x = cos y − e^(−x): holonomic, h = x² + x sin y + y e^(−x) + sin y
    // (the slide's "x sin x" is a misprint).
    for q in points(2, 1.0) {
        let test = frobenius(&BonaExample1, &q, TOL).unwrap();
        assert!(test.closed && test.integrable, "{test:?}");
        let h = integral(&BonaExample1, &[0.0, 0.0], &q, TOL).unwrap();
        let exact = BonaExample1::integral(q[0], q[1]) - BonaExample1::integral(0.0, 0.0);
        assert!((h - exact).abs() < 1e-12, "{h} vs {exact}");
        // The slide's printed h with x sin x is not an integral of the form.
        let misprint = q[0] * q[0] + q[0] * q[0].sin() + q[1] * (-q[0]).exp() + q[1].sin();
        assert!((h - misprint).abs() > 1e-3);
    }
    let flag = pfaffian_derived_flag(&BonaExample1, &[0.3, 0.4], TOL).unwrap();
    assert!(flag.holonomic());
    assert_eq!(flag.dimensions, vec![1]);
}

#[test]
fn bona_example_2_is_nonholonomic() {
    // Bona Example 2: sin θ dx − cos θ dy = 0 is nonholonomic (no integrating factor).
    for q in points(3, 1.0) {
        let test = frobenius(&BonaExample2, &q, TOL).unwrap();
        assert!(!test.integrable && !test.closed, "{test:?}");
        assert!((test.wedge - 1.0).abs() < 1e-14, "a ∧ da = −dx∧dy∧dθ");
        assert_eq!(
            pfaffian_derived_flag(&BonaExample2, &q, TOL)
                .unwrap()
                .dimensions,
            vec![1, 0]
        );
        assert!(integral(&BonaExample2, &[0.0; 3], &q, TOL).is_err());
    }
}

// ---------------------------------------------------------------- ranks, derived flag of fields

#[test]
fn rank_tolerance_is_relative() {
    // Scale-invariant: a long vector at an angle 1e-5 from the first counts; at 1e-9 it does not.
    assert_eq!(rank(&[vec![1.0, 0.0], vec![1e3, 1e-2]], 1e-8), 2);
    assert_eq!(rank(&[vec![1.0, 0.0], vec![1e6, 1e-3]], 1e-8), 1);
    assert_eq!(rank(&[vec![1e-6, 0.0], vec![0.0, 1e-6]], 1e-8), 2);
    assert_eq!(rank(&[vec![1.0, 0.0], vec![2.0, 1e-12]], 1e-8), 1);
    assert_eq!(rank(&[vec![1.0, 0.0], vec![1e-17, 1e-17]], 1e-8), 1);
    assert_eq!(rank(&[vec![0.0, 0.0]], 1e-8), 0);
}

#[test]
fn derived_flag_of_fields_matches_growth_for_two_inputs() {
    // Δ^(1) = Δ_2 always; for the chained form n = 4: Δ^(0) = 2, Δ^(1) = 3, Δ^(2) = Δ_2 + [Δ_2, Δ_2]:
    // [g1, g2] and [g1,[g1,g2]] are in it, so 4: codistribution dims {2, 1, 0}.
    let flag = derived_flag(&ChainedForm { dimension: 4 }, &[0.1, 0.2, 0.3, 0.4], TOL).unwrap();
    assert_eq!(flag.dimensions, vec![2, 1, 0]);
}

// ---------------------------------------------------------------- catalogue and CLI

#[test]
fn every_catalogue_system_analyzes() {
    for name in catalogue::names() {
        let report = analyze(name, &[], None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(report.contains("growth vector: ("), "{name}");
        assert!(report.contains("rank condition (Chow): "), "{name}");
        assert!(
            report.contains("[g1, g2]") || report.contains("g1"),
            "{name}"
        );
    }
    assert_eq!(catalogue::names().len(), catalogue::ENTRIES.len());
}

#[test]
fn analyze_report_contents() {
    let report = analyze(
        "n_trailer",
        &["trailers=1".into(), "hitch=0.5".into()],
        Some("0,0,0.1,0.2,0.3"),
    )
    .unwrap();
    assert!(report.contains("growth vector: (2, 3, 4, 5)"), "{report}");
    assert!(report.contains("degree of nonholonomy: 4"));
    assert!(report.contains("rank condition (Chow): holds"));
    let report = analyze("sphere_plane_nonpivoting", &[], None).unwrap();
    assert!(report.contains("{3, 2, 0}"));
    let report = analyze("bona_example_1", &[], Some("0.5,-1")).unwrap();
    assert!(report.contains("holonomic"));
    let h = BonaExample1::integral(0.5, -1.0) - BonaExample1::integral(0.0, 0.0);
    assert!(report.contains(&format!("{h:.12}")), "{report}");
    let report = analyze("space_robot", &[], Some("0,0,0")).unwrap();
    assert!(report.contains("regular near q: NO"));
    assert!(report.contains("rank condition (Chow): holds"));
}

fn field_of(error: Error) -> String {
    match error {
        Error::InvalidField { field, .. } => field,
        other => panic!("unexpected error {other}"),
    }
}

#[test]
fn analyze_rejects_bad_input_with_named_fields() {
    let unknown = analyze("unicylce", &[], None).unwrap_err();
    assert!(
        unknown.to_string().contains("unicycle, car_rear_drive"),
        "lists the systems"
    );
    assert_eq!(field_of(unknown), "SYSTEM");
    assert_eq!(
        field_of(analyze("n_trailer", &["wheels=2".into()], None).unwrap_err()),
        "--param wheels"
    );
    assert_eq!(
        field_of(analyze("n_trailer", &["trailers=2.5".into()], None).unwrap_err()),
        "--param trailers"
    );
    assert_eq!(
        field_of(analyze("n_trailer", &["trailers".into()], None).unwrap_err()),
        "--param"
    );
    assert_eq!(
        field_of(analyze("n_trailer", &["hitch=-1".into()], None).unwrap_err()),
        "--param hitch"
    );
    assert_eq!(
        field_of(analyze("n_trailer", &["hitch=nan".into()], None).unwrap_err()),
        "--param hitch"
    );
    assert_eq!(
        field_of(analyze("unicycle", &[], Some("1,2")).unwrap_err()),
        "--at"
    );
    assert_eq!(
        field_of(analyze("unicycle", &[], Some("1,2,x")).unwrap_err()),
        "--at"
    );
    assert_eq!(
        field_of(analyze("unicycle", &[], Some("1,2,inf")).unwrap_err()),
        "--at"
    );
    assert_eq!(
        field_of(analyze("car_rear_drive", &[], Some("0,0,0,1.5707963267948966")).unwrap_err()),
        "--at"
    );
    assert!(filtration(&Unicycle, &[0.0, 0.0], &FiltrationOptions::default()).is_err());
    // A request whose jets would be too large is refused, not attempted.
    let options = FiltrationOptions {
        max_level: Some(20),
        ..FiltrationOptions::default()
    };
    let err = filtration(&ChainedForm { dimension: 10 }, &[0.1; 10], &options).unwrap_err();
    assert_eq!(field_of(err), "max_level");
}

// ---------------------------------------------------------------- sinusoidal steering

/// The test's own integrator (independent of the library's): RK4 with a different step count.
fn integrate_chained(
    z0: &[f64],
    plan: &flathand::nonholonomy::steering::SinusoidalPlan,
    steps: usize,
) -> Vec<f64> {
    let n = z0.len();
    let rate = |z: &[f64], u: [f64; 2]| -> Vec<f64> {
        (0..n)
            .map(|i| match i {
                0 => u[0],
                1 => u[1],
                _ => z[i - 1] * u[0],
            })
            .collect()
    };
    let mut z = z0.to_vec();
    let total = steps * plan.segments.len();
    let h = plan.duration() / total as f64;
    for s in 0..total {
        // Stay inside one segment per step: evaluate the segment's own inputs.
        let seg = &plan.segments[s / steps];
        let t = (s % steps) as f64 * h;
        let add = |z: &[f64], k: &[f64], c: f64| -> Vec<f64> {
            z.iter().zip(k).map(|(a, b)| a + c * b).collect()
        };
        let k1 = rate(&z, seg.inputs(t));
        let k2 = rate(&add(&z, &k1, h / 2.0), seg.inputs(t + h / 2.0));
        let k3 = rate(&add(&z, &k2, h / 2.0), seg.inputs(t + h / 2.0));
        let k4 = rate(&add(&z, &k3, h), seg.inputs(t + h));
        for i in 0..n {
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    z
}

#[test]
fn sinusoidal_steering_reaches_the_goal() {
    // MLS Section 8.2.3, Algorithm 3 / Proposition 8.3: u1 = a sin 2πt, u2 = b cos 2πkt moves only
    // z_{k+2} (by a^k b / ((4π)^k k!)) among z_1..z_{k+2}.
    use flathand::nonholonomy::steering::{simulate, steer_chained_form, Segment};
    let a = 4.0 * std::f64::consts::PI;
    let segment = Segment {
        frequency: 2,
        a,
        b: 3.0,
    };
    let z = simulate(&[0.1, 0.2, 0.3, 0.4, 0.5], &segment, 3000);
    let expected_change = a * a * 3.0 / ((4.0 * std::f64::consts::PI).powi(2) * 2.0);
    assert_close(&z[..3], &[0.1, 0.2, 0.3], 1e-10);
    assert!((z[3] - 0.4 - expected_change).abs() < 1e-9, "{z:?}");
    for n in 3..=6 {
        let start: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
        let goal: Vec<f64> = (0..n)
            .map(|i| 0.7 - 0.2 * (i * i) as f64 / n as f64)
            .collect();
        let plan = steer_chained_form(&start, &goal, a).unwrap();
        assert_eq!(plan.segments.len(), n - 1);
        let reached = integrate_chained(&start, &plan, 5000);
        for (r, g) in reached.iter().zip(&goal) {
            assert!(
                (r - g).abs() < 1e-7,
                "n = {n}: reached {reached:?}, goal {goal:?}"
            );
        }
    }
    assert!(steer_chained_form(&[0.0; 3], &[0.0; 4], a).is_err());
    assert!(steer_chained_form(&[0.0; 3], &[0.0; 3], 0.0).is_err());
}

#[test]
fn bona_bicycle_chained_form_coordinates() {
    // Bona "Chained form: the bicycle": z1 = x, z2 = sec³θ tan φ / ℓ, z3 = tan θ, z4 = y turns the
    // rear-drive model into ż3 = z2 ż1, ż4 = z3 ż1 along both fields. The slide prints z3 = tan φ,
    // which fails (a misprint). Push-forward dz = (∂z/∂q) g computed with jets.
    let l = 1.3;
    let car = CarRearDrive { length: l };
    let transform = |q: &[Jet], z3_from_phi: bool| -> Vec<Jet> {
        let sec = q[2].sec();
        vec![
            q[0].clone(),
            sec.clone() * sec.clone() * sec * q[3].tan() / l,
            if z3_from_phi { q[3].tan() } else { q[2].tan() },
            q[1].clone(),
        ]
    };
    for q in points(4, 0.4) {
        let space = JetSpace::new(4, 1);
        let vars = space.variables_at(&q);
        for misprint in [false, true] {
            let z = transform(&vars, misprint);
            let mut chained = true;
            for g in car.eval(&q) {
                let dz: Vec<f64> = z
                    .iter()
                    .map(|c| (0..4).map(|j| c.gradient(j) * g[j]).sum())
                    .collect();
                let e3 = dz[2] - z[1].value() * dz[0];
                let e4 = dz[3] - z[2].value() * dz[0];
                chained &= e3.abs() < 1e-12 && e4.abs() < 1e-12;
            }
            assert_eq!(
                chained,
                !misprint,
                "z3 = tan {} at {q:?}",
                if misprint { "φ" } else { "θ" }
            );
        }
    }
}
