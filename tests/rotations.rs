//! Cross-checks of the RPY geometry by integration: the spatial angular velocity (10) of a planned
//! orientation, re-integrated as Ω̇ = [ω×] Ω and as RPY rates E⁻¹ω, reproduces the orientation.

use flathand::integrate::{integrate, OdeSettings};
use flathand::rotations::{
    angular_velocity, rates_from_angular_velocity, rpy_matrix, skew, CHART_TOLERANCE,
};
use nalgebra::{Matrix3, SVector, Vector3};

/// A smooth orientation path with |θ| < 1.2, as a planner would produce.
fn angles(t: f64) -> Vector3<f64> {
    Vector3::new(
        0.3 + 1.5 * (0.7 * t).sin(),
        1.2 * (0.5 * t).sin(),
        -0.4 + 0.8 * t,
    )
}

fn rates(t: f64) -> Vector3<f64> {
    Vector3::new(1.05 * (0.7 * t).cos(), 0.6 * (0.5 * t).cos(), 0.8)
}

fn grid() -> Vec<f64> {
    (0..=200).map(|k| k as f64 * 0.05).collect()
}

/// Ω̇ = [ω×] Ω integrated from Ω(0) with ω from (10) stays within 1e-10 of Ω(angles(t)) (max entry)
/// over 10 s: this fails if any sign of (10) is wrong or ω were the body angular velocity.
#[test]
fn spatial_angular_velocity_reintegrates_the_orientation() {
    let rhs = |t: f64, y: &SVector<f64, 9>| {
        let o = Matrix3::from_column_slice(y.as_slice());
        let w = angular_velocity(&angles(t), &rates(t));
        SVector::<f64, 9>::from_column_slice((skew(&w) * o).as_slice())
    };
    let y0 = SVector::<f64, 9>::from_column_slice(rpy_matrix(&angles(0.0)).as_slice());
    let g = grid();
    let mut out = Vec::new();
    integrate(rhs, &g, y0, &OdeSettings::default(), &mut out).unwrap();
    let mut worst: f64 = 0.0;
    for (t, y) in g.iter().zip(&out) {
        let o = Matrix3::from_column_slice(y.as_slice());
        worst = worst.max((o - rpy_matrix(&angles(*t))).abs().max());
    }
    println!("Ω̇ = [ω×]Ω re-integration: worst entry error {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// The RPY rates recovered by the inverse map, integrated, give back the angles (≤ 1e-10 rad).
#[test]
fn inverse_map_reintegrates_the_angles() {
    let rhs = |t: f64, a: &Vector3<f64>| {
        let w = angular_velocity(&angles(t), &rates(t));
        rates_from_angular_velocity(a, &w, t).unwrap()
    };
    let g = grid();
    let mut out = Vec::new();
    integrate(rhs, &g, angles(0.0), &OdeSettings::default(), &mut out).unwrap();
    let mut worst: f64 = 0.0;
    for (t, a) in g.iter().zip(&out) {
        worst = worst.max((a - angles(*t)).abs().max());
    }
    println!("E⁻¹ω re-integration: worst angle error {worst:.2e} rad");
    assert!(worst < 1e-10, "{worst:e}");
    const { assert!(CHART_TOLERANCE > 0.0 && CHART_TOLERANCE < 1e-3) };
}
