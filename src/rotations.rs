//! Rotations and the geometry of the roll–pitch–yaw (RPY) chart.
//!
//! The idea: every structure of flathand describes orientation either by one angle (planar
//! structures, a rotation about +y in the xz-plane) or by the RPY angles (φ, θ, ψ) of the seed's
//! (79), Ω = R_z(φ) R_y(θ) R_x(ψ). This module is the single place where those matrices, the
//! *spatial* angular velocity (10) ω = E(φ, θ, ψ)·(φ̇, θ̇, ψ̇) (so that [ω×] = Ω̇ Ωᵀ, seed (80)),
//! its time derivative and its inverse are written down, so that every planner and the
//! verification use the same signs (see `docs/output-contract.md`).
//!
//! Everything here is analytic; nothing is differentiated numerically. Angles are in radians,
//! rates in rad/s, accelerations in rad/s², angular velocities in rad/s (in the base frame K_b).
//!
//! The RPY chart is singular where cos θ = 0 (θ = ±π/2, "gimbal lock"): there E loses rank and the
//! rates cannot be recovered from ω. [`check_chart`] and [`rates_from_angular_velocity`] refuse to
//! compute within [`CHART_TOLERANCE`] of it and return [`Error::Singular`] naming the time.

use nalgebra::{Matrix2, Matrix3, Vector3};

use crate::jet::Jet;
use crate::{Error, Result};

/// Smallest |cos θ| at which the RPY chart is still used (dimensionless).
///
/// The inverse map E⁻¹ from ω to the RPY rates has entries 1/cos θ and tan θ, so it amplifies an
/// error δω by up to ≈ 1/|cos θ|. With |cos θ| ≥ 10⁻⁶ an ω known to rounding (≈ 10⁻¹⁶ relative)
/// yields rates good to ≈ 10⁻¹⁰ relative, still inside the verification tolerances of the plans;
/// closer to θ = ±π/2 the rates (and the planned joint motion) become both inaccurate and huge
/// (ψ̇ grows like |ω|/|cos θ|), so the plan is refused instead. In angle, 10⁻⁶ is a margin of
/// ≈ 10⁻⁶ rad (0.2 arc seconds) around θ = ±π/2.
pub const CHART_TOLERANCE: f64 = 1e-6;

/// Planar rotation Ω(φ) = [[cos φ, sin φ], [−sin φ, cos φ]] (φ in rad).
///
/// Planar structures live in the xz-plane of K_b and φ is a right-handed rotation about +y, so this
/// is the xz-block of [`rotation_y`]`(φ)` (seed (26), (36)): a point with object coordinates
/// (x, z) is at Ω(φ)·(x, z) in K_b. Its derivative is dΩ/dφ = Ω(φ)·[[0, 1], [−1, 0]].
pub fn planar_rotation(phi: f64) -> Matrix2<f64> {
    let (s, c) = phi.sin_cos();
    Matrix2::new(c, s, -s, c)
}

/// Elementary rotation R_x(a) about +x by the angle a (rad), right-handed.
pub fn rotation_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Elementary rotation R_y(a) about +y by the angle a (rad), right-handed.
pub fn rotation_y(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Elementary rotation R_z(a) about +z by the angle a (rad), right-handed.
pub fn rotation_z(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// RPY orientation matrix Ω = R_z(φ) R_y(θ) R_x(ψ) of seed (79), for `angles` = (φ, θ, ψ) in rad.
///
/// Ω maps object-frame coordinates to K_b: a point p^o of the object is at p + Ω p^o.
pub fn rpy_matrix(angles: &Vector3<f64>) -> Matrix3<f64> {
    rpy_matrix_from(
        angles[0].sin_cos(),
        angles[1].sin_cos(),
        angles[2].sin_cos(),
    )
}

/// [`rpy_matrix`] from the sines and cosines of φ, θ and ψ, for a planner that has them already
/// (evaluated once per time for Ω, ω and ω̇, or followed along a plan).
#[inline]
pub fn rpy_matrix_from(
    (sf, cf): (f64, f64),
    (st, ct): (f64, f64),
    (sp, cp): (f64, f64),
) -> Matrix3<f64> {
    Matrix3::new(
        cf * ct,
        cf * st * sp - sf * cp,
        cf * st * cp + sf * sp,
        sf * ct,
        sf * st * sp + cf * cp,
        sf * st * cp - cf * sp,
        -st,
        ct * sp,
        ct * cp,
    )
}

/// Matrix E(φ, θ, ψ) of the spatial angular velocity (10): ω = E·(φ̇, θ̇, ψ̇).
///
/// ```text
///     | 0   −sin φ   cos φ cos θ |
/// E = | 0    cos φ   sin φ cos θ |
///     | 1    0      −sin θ       |
/// ```
///
/// The columns are the rotation axes in K_b: e_z, R_z(φ) e_y and R_z(φ) R_y(θ) e_x. E does not depend
/// on ψ; det E = −cos θ, so E is singular at θ = ±π/2.
pub fn angular_velocity_matrix(angles: &Vector3<f64>) -> Matrix3<f64> {
    let (sf, cf) = angles[0].sin_cos();
    let (st, ct) = angles[1].sin_cos();
    Matrix3::new(0.0, -sf, cf * ct, 0.0, cf, sf * ct, 1.0, 0.0, -st)
}

/// Time derivative Ė of [`angular_velocity_matrix`] along a motion with RPY `rates` (rad/s).
///
/// ```text
///     | 0   −φ̇ cos φ   −φ̇ sin φ cos θ − θ̇ cos φ sin θ |
/// Ė = | 0   −φ̇ sin φ    φ̇ cos φ cos θ − θ̇ sin φ sin θ |
///     | 0    0         −θ̇ cos θ                       |
/// ```
pub fn angular_velocity_matrix_derivative(
    angles: &Vector3<f64>,
    rates: &Vector3<f64>,
) -> Matrix3<f64> {
    let (sf, cf) = angles[0].sin_cos();
    let (st, ct) = angles[1].sin_cos();
    let (df, dt) = (rates[0], rates[1]);
    Matrix3::new(
        0.0,
        -df * cf,
        -df * sf * ct - dt * cf * st,
        0.0,
        -df * sf,
        df * cf * ct - dt * sf * st,
        0.0,
        0.0,
        -dt * ct,
    )
}

/// Spatial angular velocity ω (rad/s, in K_b) of the RPY motion, seed (10):
///
/// ω = (−θ̇ sin φ + ψ̇ cos φ cos θ,  θ̇ cos φ + ψ̇ sin φ cos θ,  φ̇ − ψ̇ sin θ),
///
/// for `angles` = (φ, θ, ψ) and `rates` = (φ̇, θ̇, ψ̇). It satisfies [ω×] = Ω̇ Ωᵀ (seed (80)).
pub fn angular_velocity(angles: &Vector3<f64>, rates: &Vector3<f64>) -> Vector3<f64> {
    angular_velocity_from(angles[0].sin_cos(), angles[1].sin_cos(), rates)
}

/// [`angular_velocity`] from the sines and cosines of φ and θ.
#[inline]
pub fn angular_velocity_from(
    (sf, cf): (f64, f64),
    (st, ct): (f64, f64),
    rates: &Vector3<f64>,
) -> Vector3<f64> {
    Vector3::from(angular_velocity_of(
        (sf, cf),
        (st, ct),
        [rates[0], rates[1], rates[2]],
    ))
}

/// [`angular_velocity_from`] on arrays.
#[inline(always)]
pub fn angular_velocity_of(
    (sf, cf): (f64, f64),
    (st, ct): (f64, f64),
    [df, dt, dp]: [f64; 3],
) -> [f64; 3] {
    [
        -dt * sf + dp * cf * ct,
        dt * cf + dp * sf * ct,
        df - dp * st,
    ]
}

/// [`angular_velocity`] (10) carried as jets ([`crate::jet`]): from the jets of $(\sin\varphi,
/// \cos\varphi)$, $(\sin\theta, \cos\theta)$ and the rates $(\dot\varphi, \dot\theta, \dot\psi)$
/// about one time, the jets of $(\omega_x, \omega_y, \omega_z)$ — ω and its first N − 1
/// derivatives at once, exactly. The rates are jets, or plain numbers where they are constant
/// (e.g. the travels of angles linear in the variable of the jets), which saves the products
/// with their zero coefficients.
#[inline(always)]
pub fn angular_velocity_jet<const N: usize, R>(
    (sf, cf): (Jet<N>, Jet<N>),
    (st, ct): (Jet<N>, Jet<N>),
    [df, dt, dp]: [R; 3],
) -> [Jet<N>; 3]
where
    R: Copy + Into<Jet<N>>,
    Jet<N>: std::ops::Mul<R, Output = Jet<N>> + std::ops::Mul<Jet<N>, Output = Jet<N>>,
{
    let dp_ct = ct * dp;
    [
        dp_ct * cf - sf * dt,
        cf * dt + dp_ct * sf,
        df.into() - st * dp,
    ]
}

/// Spatial angular acceleration ω̇ = E ẍ + Ė ẋ (rad/s², in K_b), the exact time derivative of
/// [`angular_velocity`] for `angles` x, `rates` ẋ and `accelerations` ẍ (rad/s²):
///
/// ```text
/// ω̇_x = −θ̈ sφ − φ̇θ̇ cφ + ψ̈ cφ cθ − φ̇ψ̇ sφ cθ − θ̇ψ̇ cφ sθ
/// ω̇_y =  θ̈ cφ − φ̇θ̇ sφ + ψ̈ sφ cθ + φ̇ψ̇ cφ cθ − θ̇ψ̇ sφ sθ
/// ω̇_z =  φ̈ − ψ̈ sθ − θ̇ψ̇ cθ
/// ```
pub fn angular_acceleration(
    angles: &Vector3<f64>,
    rates: &Vector3<f64>,
    accelerations: &Vector3<f64>,
) -> Vector3<f64> {
    angular_acceleration_from(
        angles[0].sin_cos(),
        angles[1].sin_cos(),
        rates,
        accelerations,
    )
}

/// [`angular_acceleration`] from the sines and cosines of φ and θ.
#[inline]
pub fn angular_acceleration_from(
    (sf, cf): (f64, f64),
    (st, ct): (f64, f64),
    rates: &Vector3<f64>,
    accelerations: &Vector3<f64>,
) -> Vector3<f64> {
    let (df, dt, dp) = (rates[0], rates[1], rates[2]);
    let (ddf, ddt, ddp) = (accelerations[0], accelerations[1], accelerations[2]);
    Vector3::new(
        -ddt * sf - dt * df * cf + ddp * cf * ct - dp * df * sf * ct - dp * dt * cf * st,
        ddt * cf - dt * df * sf + ddp * sf * ct + dp * df * cf * ct - dp * dt * sf * st,
        ddf - ddp * st - dp * dt * ct,
    )
}

/// Checks that the pitch θ (rad) at `time` (s) is inside the RPY chart: |cos θ| ≥
/// [`CHART_TOLERANCE`].
///
/// # Errors
/// [`Error::Singular`] with `time` when |cos θ| < [`CHART_TOLERANCE`] (or θ is not finite); the
/// reason states that the RPY chart is singular at cos θ = 0 (θ = ±π/2) and how to stay away
/// from it.
pub fn check_chart(theta: f64, time: f64) -> Result<()> {
    let c = theta.cos().abs();
    // Written so that a NaN θ fails the test as well.
    if c >= CHART_TOLERANCE {
        return Ok(());
    }
    let reason = if theta.is_finite() {
        format!(
            "the RPY chart Ω = R_z(φ) R_y(θ) R_x(ψ) is singular at cos θ = 0 (θ = ±π/2, gimbal \
             lock): at t = {time} s the pitch is θ = {theta:.12} rad, |cos θ| = {c:.3e} < \
             CHART_TOLERANCE = {CHART_TOLERANCE:.0e}, so the RPY rates cannot be recovered from ω; \
             keep |θ| below π/2 along the whole plan (change the boundary orientations or the \
             duration so the pitch stays away from ±90°)"
        )
    } else {
        format!(
            "the pitch θ is not finite ({theta}) at t = {time} s; the RPY chart \
             (singular at cos θ = 0, θ = ±π/2) cannot be evaluated"
        )
    };
    Err(Error::Singular { time, reason })
}

/// Inverse of [`angular_velocity_matrix`]: (φ̇, θ̇, ψ̇) = E⁻¹ ω, for use at `time` (s).
///
/// ```text
///       | cos φ tan θ   sin φ tan θ   1 |
/// E⁻¹ = | −sin φ        cos φ         0 |
///       | cos φ / cos θ  sin φ / cos θ  0 |
/// ```
///
/// # Errors
/// [`Error::Singular`] from [`check_chart`] when |cos θ| < [`CHART_TOLERANCE`].
pub fn angular_velocity_matrix_inverse(angles: &Vector3<f64>, time: f64) -> Result<Matrix3<f64>> {
    check_chart(angles[1], time)?;
    let (sf, cf) = angles[0].sin_cos();
    let (st, ct) = angles[1].sin_cos();
    let t = st / ct;
    Ok(Matrix3::new(
        cf * t,
        sf * t,
        1.0,
        -sf,
        cf,
        0.0,
        cf / ct,
        sf / ct,
        0.0,
    ))
}

/// RPY rates (φ̇, θ̇, ψ̇) (rad/s) of the spatial angular velocity `omega` (rad/s, K_b) at `angles`,
/// the inverse of (10) (cf. the corrected (65) in the conventions):
///
/// θ̇ = −ω_x sin φ + ω_y cos φ,  ψ̇ = (ω_x cos φ + ω_y sin φ)/cos θ,  φ̇ = ω_z + ψ̇ sin θ.
///
/// # Errors
/// [`Error::Singular`] with `time` (s) when |cos θ| < [`CHART_TOLERANCE`] (see [`check_chart`]).
pub fn rates_from_angular_velocity(
    angles: &Vector3<f64>,
    omega: &Vector3<f64>,
    time: f64,
) -> Result<Vector3<f64>> {
    check_chart(angles[1], time)?;
    let (sf, cf) = angles[0].sin_cos();
    let (st, ct) = angles[1].sin_cos();
    let psi_dot = (omega[0] * cf + omega[1] * sf) / ct;
    let theta_dot = -omega[0] * sf + omega[1] * cf;
    let phi_dot = omega[2] + psi_dot * st;
    Ok(Vector3::new(phi_dot, theta_dot, psi_dot))
}

/// Cross-product matrix [v×] (skew-symmetric), so that [v×] w = v × w.
///
/// ```text
///        |  0   −v_z   v_y |
/// [v×] = |  v_z   0   −v_x |
///        | −v_y  v_x   0   |
/// ```
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ω jet carries (10) and its derivative: its coefficients 0 and 1 are
    /// [`angular_velocity`] and [`angular_acceleration`] of the same motion, with jet or constant
    /// rates; and the `_from` forms are the angle forms bit for bit.
    #[test]
    fn angular_velocity_jet_is_omega_and_its_derivative() {
        let angles = Vector3::new(0.7, -0.4, 1.9);
        let rates = Vector3::new(-0.3, 1.1, 0.6);
        let accelerations = Vector3::new(0.8, -1.4, 0.25);
        let jet = |i: usize| Jet::<3>::from_derivatives(&[angles[i], rates[i], accelerations[i]]);
        let rate = |i: usize| Jet::<3>::from_derivatives(&[rates[i], accelerations[i], 0.0]);
        let omega = angular_velocity_jet(jet(0).sin_cos(), jet(1).sin_cos(), [0, 1, 2].map(rate));
        let w = angular_velocity(&angles, &rates);
        let w_dot = angular_acceleration(&angles, &rates, &accelerations);
        for i in 0..3 {
            assert!((omega[i].coefficients[0] - w[i]).abs() < 1e-15, "ω_{i}");
            assert!((omega[i].coefficients[1] - w_dot[i]).abs() < 1e-14, "ω̇_{i}");
        }
        // constant rates: ω̇ = Ė ẋ only
        let fixed = [rates[0], rates[1], rates[2]];
        let frozen = |i: usize| Jet::<3>::from_derivatives(&[angles[i], rates[i], 0.0]);
        let omega = angular_velocity_jet(frozen(0).sin_cos(), frozen(1).sin_cos(), fixed);
        let w_dot = angular_acceleration(&angles, &rates, &Vector3::zeros());
        for i in 0..3 {
            assert!(
                (omega[i].coefficients[1] - w_dot[i]).abs() < 1e-14,
                "ω̇_{i}, constant rates"
            );
        }
        let sc = [0, 1, 2].map(|i| angles[i].sin_cos());
        assert_eq!(rpy_matrix_from(sc[0], sc[1], sc[2]), rpy_matrix(&angles));
        assert_eq!(angular_velocity_from(sc[0], sc[1], &rates), w);
    }

    /// Tiny deterministic generator (xorshift64*) for reproducible random points.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
        fn vec(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
            Vector3::new(
                self.uniform(lo, hi),
                self.uniform(lo, hi),
                self.uniform(lo, hi),
            )
        }
        /// RPY angles with |θ| ≤ 1.4 (inside the chart).
        fn angles(&mut self) -> Vector3<f64> {
            Vector3::new(
                self.uniform(-3.2, 3.2),
                self.uniform(-1.4, 1.4),
                self.uniform(-3.2, 3.2),
            )
        }
    }

    fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
        Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
    }

    #[test]
    fn planar_rotation_is_xz_block_of_ry() {
        let mut rng = Rng(7);
        for _ in 0..100 {
            let phi = rng.uniform(-7.0, 7.0);
            let o = planar_rotation(phi);
            let ry = rotation_y(phi);
            for (i, ri) in [0usize, 2].into_iter().enumerate() {
                for (j, rj) in [0usize, 2].into_iter().enumerate() {
                    assert_eq!(o[(i, j)], ry[(ri, rj)]);
                }
            }
            assert!((o.transpose() * o - Matrix2::identity()).norm() < 1e-15);
            assert!((o.determinant() - 1.0).abs() < 1e-15);
        }
        // Right-handed about +y: the x axis goes towards −z.
        let o = planar_rotation(0.5);
        assert!(
            (o * nalgebra::Vector2::new(1.0, 0.0)
                - nalgebra::Vector2::new(0.5f64.cos(), -0.5f64.sin()))
            .norm()
                < 1e-16
        );
    }

    #[test]
    fn rpy_is_orthonormal_and_composition() {
        let mut rng = Rng(11);
        for _ in 0..1000 {
            let a = rng.angles();
            let r = rpy_matrix(&a);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 4e-15);
            assert!((r.determinant() - 1.0).abs() < 4e-15);
            let composed = rotation_z(a[0]) * rotation_y(a[1]) * rotation_x(a[2]);
            assert!((r - composed).norm() < 4e-15);
        }
        // Elementary checks of the right-handedness.
        let rz = rpy_matrix(&Vector3::new(0.3, 0.0, 0.0));
        assert!((rz * Vector3::x() - Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0)).norm() < 1e-16);
    }

    #[test]
    fn skew_is_cross_product() {
        let mut rng = Rng(3);
        for _ in 0..100 {
            let v = rng.vec(-2.0, 2.0);
            let w = rng.vec(-2.0, 2.0);
            assert!((skew(&v) * w - v.cross(&w)).norm() < 1e-15);
            assert_eq!(skew(&v).transpose(), -skew(&v));
        }
    }

    /// [ω×] = Ω̇ Ωᵀ with Ω̇ by central finite difference, comparing all three components of ω, so a
    /// flipped sign anywhere in (10) fails.
    #[test]
    fn angular_velocity_matches_finite_difference() {
        let mut rng = Rng(2024);
        // Fourth-order central difference along x(t) = a + r t: truncation ≈ h⁴|r|⁵ ≈ 3e-11,
        // rounding ≈ 1e-16/h ≈ 1e-13.
        let h = 1e-3;
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let a = rng.angles();
            let r = rng.vec(-2.0, 2.0);
            let om = |s: f64| rpy_matrix(&(a + r * s));
            let dot = (om(-2.0 * h) - om(2.0 * h) + (om(h) - om(-h)) * 8.0) / (12.0 * h);
            let w_fd = dot * rpy_matrix(&a).transpose();
            // Ω̇Ωᵀ must be skew-symmetric.
            assert!((w_fd + w_fd.transpose()).norm() < 1e-9);
            let omega = angular_velocity(&a, &r);
            assert!((angular_velocity_matrix(&a) * r - omega).norm() < 1e-14);
            let err = (vee(&w_fd) - omega).abs().max();
            worst = worst.max(err);
            // Component-wise: each of ω_x, ω_y, ω_z must agree.
            for k in 0..3 {
                assert!(
                    (vee(&w_fd)[k] - omega[k]).abs() < 1e-9,
                    "component {k}: {err}"
                );
            }
            assert!((skew(&omega) - w_fd).norm() < 2e-9);
        }
        println!("[ω×] = Ω̇Ωᵀ: worst component deviation from 4th-order FD {worst:.2e}");
        assert!(worst < 1e-9, "worst FD error {worst}");
    }

    /// ω̇ against a fourth-order central difference of ω along the quadratic path
    /// x(t) = a + r t + acc t²/2.
    #[test]
    fn angular_acceleration_matches_finite_difference() {
        let mut rng = Rng(99);
        let h = 1e-3;
        for _ in 0..1000 {
            let a = rng.angles();
            let r = rng.vec(-2.0, 2.0);
            let acc = rng.vec(-3.0, 3.0);
            let w = |t: f64| angular_velocity(&(a + r * t + acc * (0.5 * t * t)), &(r + acc * t));
            let fd = (w(-2.0 * h) - w(2.0 * h) + (w(h) - w(-h)) * 8.0) / (12.0 * h);
            let exact = angular_acceleration(&a, &r, &acc);
            for k in 0..3 {
                assert!(
                    (fd[k] - exact[k]).abs() < 1e-9,
                    "component {k}: fd {} exact {}",
                    fd[k],
                    exact[k]
                );
            }
            let e_dot = angular_velocity_matrix_derivative(&a, &r);
            let via_e = angular_velocity_matrix(&a) * acc + e_dot * r;
            assert!((via_e - exact).norm() < 1e-13);
            // Ė by finite difference too.
            let e_fd = (angular_velocity_matrix(&(a + r * 1e-6))
                - angular_velocity_matrix(&(a - r * 1e-6)))
                / 2e-6;
            assert!((e_fd - e_dot).norm() < 1e-8);
        }
    }

    #[test]
    fn inverse_map_round_trip() {
        let mut rng = Rng(5);
        for _ in 0..1000 {
            let a = rng.angles();
            let rates = rng.vec(-3.0, 3.0);
            let omega = angular_velocity(&a, &rates);
            let back = rates_from_angular_velocity(&a, &omega, 0.0).unwrap();
            let scale = 1.0 / a[1].cos().abs();
            assert!((back - rates).norm() < 1e-13 * scale, "{back} vs {rates}");
            let omega2 = rng.vec(-3.0, 3.0);
            let r2 = rates_from_angular_velocity(&a, &omega2, 0.0).unwrap();
            assert!((angular_velocity(&a, &r2) - omega2).norm() < 1e-13 * scale);
            let inv = angular_velocity_matrix_inverse(&a, 0.0).unwrap();
            assert!(
                (inv * angular_velocity_matrix(&a) - Matrix3::identity()).norm() < 1e-13 * scale
            );
            assert!((inv * omega2 - r2).norm() < 1e-13 * scale);
        }
    }

    #[test]
    fn singular_chart_is_refused_with_time() {
        let a = Vector3::new(0.2, std::f64::consts::FRAC_PI_2, -0.1);
        let err = rates_from_angular_velocity(&a, &Vector3::new(1.0, 0.0, 0.0), 2.5).unwrap_err();
        match &err {
            Error::Singular { time, reason } => {
                assert_eq!(*time, 2.5);
                assert!(reason.contains("cos θ = 0"), "{reason}");
                assert!(reason.contains("±π/2"), "{reason}");
                assert!(reason.contains("t = 2.5 s"), "{reason}");
                assert!(reason.contains("keep |θ| below π/2"), "{reason}");
            }
            other => panic!("unexpected error {other:?}"),
        }
        let text = err.to_string();
        assert!(text.contains("t = 2.500000 s"), "{text}");
        assert!(check_chart(-std::f64::consts::FRAC_PI_2, 1.0).is_err());
        assert!(angular_velocity_matrix_inverse(&a, 1.0).is_err());
        assert!(check_chart(f64::NAN, 3.0).is_err());
        // Just inside and just outside the tolerance.
        let inside = std::f64::consts::FRAC_PI_2 - 2.0 * CHART_TOLERANCE;
        let outside = std::f64::consts::FRAC_PI_2 - 0.5 * CHART_TOLERANCE;
        assert!(check_chart(inside, 0.0).is_ok());
        assert!(check_chart(outside, 0.0).is_err());
        assert!(check_chart(1.4, 0.0).is_ok());
    }
}
