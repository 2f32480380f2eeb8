//! The object's surface, seen through its surface coordinates σ = (σ₁, σ₂).
//!
//! The special-morphology hand needs, at every contact, the contact point on the object, the inward
//! unit normal there and their first and second derivatives along the motion of the contact on the
//! surface. Everything else — tip centres, joints, roller rates, forces — is built from these in the
//! object-independent code of the parent module. A smooth convex object other than the sphere is a
//! new implementation of [`Surface`]: a parametrisation, its normal, and the closest-point map the
//! verification uses (its [`Surface::Track`] may be `()`).
//!
//! All quantities here are in the **object frame** (the frame of $p^o_{C_i}$ in (44)); the planner
//! rotates them into $K_b$ with $\Omega(\varphi_o)$.

use nalgebra::{Vector2, Vector3};

/// A vector field on the surface with its first and second derivatives with respect to the surface
/// coordinates σ (object frame): `first[k]` $= \partial v/\partial\sigma_{k+1}$,
/// `second[k][l]` $= \partial^2 v/\partial\sigma_{k+1}\partial\sigma_{l+1}$ (symmetric).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceJet {
    /// The value $v(\sigma)$.
    pub value: Vector3<f64>,
    /// $\partial v / \partial \sigma_1$, $\partial v / \partial \sigma_2$.
    pub first: [Vector3<f64>; 2],
    /// The Hessian $\partial^2 v / \partial\sigma_k \partial\sigma_l$.
    pub second: [[Vector3<f64>; 2]; 2],
}

impl SurfaceJet {
    /// The value and its first two time derivatives along a motion σ(t) with rates `rate` = σ̇ and
    /// accelerations `acceleration` = σ̈ (chain rule):
    /// $\dot v = \sum_k v_{,k}\dot\sigma_k$, $\ddot v = \sum_k v_{,k}\ddot\sigma_k +
    /// \sum_{k,l} v_{,kl}\dot\sigma_k\dot\sigma_l$.
    #[inline]
    pub fn along(&self, rate: &Vector2<f64>, acceleration: &Vector2<f64>) -> [Vector3<f64>; 3] {
        let velocity = self.first[0] * rate[0] + self.first[1] * rate[1];
        let mut accel = self.first[0] * acceleration[0] + self.first[1] * acceleration[1];
        for k in 0..2 {
            for l in 0..2 {
                accel += self.second[k][l] * (rate[k] * rate[l]);
            }
        }
        [self.value, velocity, accel]
    }

    /// The jet of `factor · v`.
    #[inline]
    pub fn scaled(&self, factor: f64) -> SurfaceJet {
        SurfaceJet {
            value: self.value * factor,
            first: self.first.map(|v| v * factor),
            second: self.second.map(|row| row.map(|v| v * factor)),
        }
    }
}

/// A smooth, strictly convex object surface in its own frame, parametrised by two surface
/// coordinates σ (seed 003, (3)–(4) and (77)).
pub trait Surface {
    /// What the planner keeps of one contact from one evaluation of
    /// [`Surface::point_and_normal_along`] or [`Surface::point_and_normal_rates`] to the next
    /// (they come in time order along the motion), for the implementation to reuse work (the
    /// sphere: anchors of the sines and cosines of its angles); `()` for nothing. The values must
    /// not depend on what the track evaluated before, so that a plan evaluated at one time
    /// ([`crate::plan::Plan::at`]) gets the bits of its samples.
    type Track: Default + Clone + Copy + std::fmt::Debug;

    /// The surface point $p^o_C(\sigma)$ (m, object frame) with its σ-derivatives.
    fn point(&self, sigma: &Vector2<f64>) -> SurfaceJet;

    /// The inward unit normal $n^o(\sigma)$ at $p^o_C(\sigma)$ (object frame) with its σ-derivatives.
    fn inward_normal(&self, sigma: &Vector2<f64>) -> SurfaceJet;

    /// Both jets at once ([`Surface::point`], [`Surface::inward_normal`]); an implementation may
    /// share their work (the sphere's normal is its scaled point).
    fn point_and_normal(&self, sigma: &Vector2<f64>) -> (SurfaceJet, SurfaceJet) {
        (self.point(sigma), self.inward_normal(sigma))
    }

    /// The point and the inward normal with their first two time derivatives along a motion σ(t),
    /// `sigma` = $(\sigma, \dot\sigma, \ddot\sigma)$: `([p, ṗ, p̈], [n, ṅ, n̈])` (object frame), as
    /// [`Surface::point_and_normal`] followed by [`SurfaceJet::along`]; this is what the planner's
    /// samples need, and an implementation may share the work of the two (and use the contact's
    /// `track`; the default ignores it).
    fn point_and_normal_along(
        &self,
        sigma: &[Vector2<f64>; 3],
        _track: &mut Self::Track,
    ) -> ([Vector3<f64>; 3], [Vector3<f64>; 3]) {
        let (point, normal) = self.point_and_normal(&sigma[0]);
        (
            point.along(&sigma[1], &sigma[2]),
            normal.along(&sigma[1], &sigma[2]),
        )
    }

    /// The point and the inward normal with their first time derivatives along a motion σ(t) with
    /// rates `rate` = σ̇: `([p, ṗ], [n, ṅ])` (object frame). This is all the roller rates need (the
    /// quadrature nodes of the planner), so an implementation may skip the Hessians (and use the
    /// contact's `track`; the default ignores it).
    fn point_and_normal_rates(
        &self,
        sigma: &Vector2<f64>,
        rate: &Vector2<f64>,
        _track: &mut Self::Track,
    ) -> ([Vector3<f64>; 2], [Vector3<f64>; 2]) {
        let (point, normal) = self.point_and_normal(sigma);
        let along = |jet: &SurfaceJet| [jet.value, jet.first[0] * rate[0] + jet.first[1] * rate[1]];
        (along(&point), along(&normal))
    }

    /// The point of the surface closest to `point` (object frame, m), for a point outside the object
    /// (a fingertip centre). Used by the verification's re-integration, which follows the tip centre
    /// and must find its contact without the surface coordinates.
    fn closest_point(&self, point: &Vector3<f64>) -> Vector3<f64>;

    /// A length that sets the scale of the object (m): residuals of positions are relative to it.
    fn size(&self) -> f64;
}

/// One angle's sine and cosine along a motion without a [`f64::sin_cos`] per evaluation: the
/// anchor angle $x_0$ is the multiple of [`SinCosAnchor::SPACING`] nearest to $x$, whose
/// [`f64::sin_cos`] the anchor keeps while the angle stays in its cell (evaluations in time order
/// move the angle little), and $x$ is turned from it by angle addition
/// ([`SinCosAnchor::turned`], $|x - x_0| \le$ [`SinCosAnchor::REACH`]). So every value is one turn
/// from an anchor computed afresh: it equals [`f64::sin_cos`] to a few units in the last place
/// (test `turned_is_sin_cos`: 4e-16), the rounding does not accumulate along a plan, and — the
/// anchor being a function of $x$ alone — the value is the same whatever was evaluated before (a
/// plan evaluated at one time, [`crate::plan::Plan::at`], gets the bits of its samples). A plan
/// needs one [`f64::sin_cos`] per cell an angle enters, 64 per radian it travels.
#[derive(Debug, Clone, Copy)]
pub struct SinCosAnchor {
    /// $(x_0 / \text{SPACING}, \sin x_0, \cos x_0)$; NaN before the first evaluation.
    anchor: (f64, f64, f64),
}

impl Default for SinCosAnchor {
    fn default() -> Self {
        SinCosAnchor {
            anchor: (f64::NAN, f64::NAN, f64::NAN),
        }
    }
}

impl SinCosAnchor {
    /// Spacing of the anchor angles $x_0$ (rad): a power of two, so the multiples are exact.
    pub const SPACING: f64 = 1.0 / 64.0;

    /// Largest step $|x - x_0|$ from the anchor taken by [`SinCosAnchor::turned`] (rad): half the
    /// spacing.
    pub const REACH: f64 = 0.5 * Self::SPACING;

    /// $(\sin x, \cos x)$, turned from the multiple $x_0$ of [`SinCosAnchor::SPACING`] nearest to
    /// `x` (its [`f64::sin_cos`] computed when `x` enters a new cell). NaN gives NaN.
    #[inline]
    pub fn sin_cos(&mut self, x: f64) -> (f64, f64) {
        let cell = (x * (1.0 / Self::SPACING)).round();
        let (anchored, s0, c0) = self.anchor;
        if cell == anchored {
            return Self::turned(x - cell * Self::SPACING, s0, c0);
        }
        let (s0, c0) = (cell * Self::SPACING).sin_cos();
        self.anchor = (cell, s0, c0);
        Self::turned(x - cell * Self::SPACING, s0, c0)
    }

    /// The anchor angle $x_0$ (NaN before the first evaluation).
    pub fn anchor(&self) -> f64 {
        self.anchor.0 * Self::SPACING
    }

    /// $(\sin x, \cos x)$ for $x = x_0 + \delta$ from the sine `s0` and cosine `c0` of $x_0$ by
    /// angle addition, $\sin x = s_0\cos\delta + c_0\sin\delta$,
    /// $\cos x = c_0\cos\delta - s_0\sin\delta$, with $\sin\delta$ and $\cos\delta$ from their
    /// Taylor series to the terms in $\delta^7$ and $\delta^6$: for $|\delta| \le$
    /// [`SinCosAnchor::REACH`] the first omitted terms are below 1e-19.
    #[inline]
    pub fn turned(delta: f64, s0: f64, c0: f64) -> (f64, f64) {
        let d2 = delta * delta;
        let sin_d = delta
            * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
        let cos_d = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
        (s0 * cos_d + c0 * sin_d, c0 * cos_d - s0 * sin_d)
    }
}

/// The sphere of radius $R$ centred on the object frame's origin in the polar coordinates of (77):
/// $$p^o_C(\sigma) = R\,(\cos\sigma_1\cos\sigma_2,\ \cos\sigma_1\sin\sigma_2,\ \sin\sigma_1),
/// \qquad n^o(\sigma) = -p^o_C(\sigma)/R.$$
/// σ₁ is the latitude, σ₂ the longitude. The parametrisation is singular at the poles
/// (cos σ₁ = 0, where $\partial p/\partial\sigma_2 = 0$), but the point, the normal and all their
/// derivatives stay smooth there, and the planner never uses $\partial p/\partial\sigma_2$ as a
/// tangent direction, so the poles are harmless (Example 6 keeps finger 3 on the north pole).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Radius $R$, m.
    pub radius: f64,
}

impl Sphere {
    /// The unit direction $u(\sigma) = p^o_C(\sigma)/R$ with its σ-derivatives.
    #[inline]
    fn direction(sigma: &Vector2<f64>) -> SurfaceJet {
        Self::direction_of(sigma[0].sin_cos(), sigma[1].sin_cos())
    }

    /// [`Sphere::direction`] from the sines and cosines of σ₁ and σ₂.
    #[inline]
    fn direction_of((s1, c1): (f64, f64), (s2, c2): (f64, f64)) -> SurfaceJet {
        let value = Vector3::new(c1 * c2, c1 * s2, s1);
        let d1 = Vector3::new(-s1 * c2, -s1 * s2, c1);
        let d2 = Vector3::new(-c1 * s2, c1 * c2, 0.0);
        let d11 = Vector3::new(-c1 * c2, -c1 * s2, -s1);
        let d12 = Vector3::new(s1 * s2, -s1 * c2, 0.0);
        let d22 = Vector3::new(-c1 * c2, -c1 * s2, 0.0);
        SurfaceJet {
            value,
            first: [d1, d2],
            second: [[d11, d12], [d12, d22]],
        }
    }
}

impl Surface for Sphere {
    /// Anchors of the sines and cosines of σ₁ and σ₂ ([`SinCosAnchor`]): along a motion they are
    /// `sin_cos` to rounding, without a `sin_cos` per evaluation.
    type Track = [SinCosAnchor; 2];

    fn point(&self, sigma: &Vector2<f64>) -> SurfaceJet {
        Self::direction(sigma).scaled(self.radius)
    }

    fn inward_normal(&self, sigma: &Vector2<f64>) -> SurfaceJet {
        Self::direction(sigma).scaled(-1.0)
    }

    #[inline]
    fn point_and_normal(&self, sigma: &Vector2<f64>) -> (SurfaceJet, SurfaceJet) {
        let direction = Self::direction(sigma);
        (direction.scaled(self.radius), direction.scaled(-1.0))
    }

    /// The unit direction $u = p^o_C/R$ is differentiated along σ(t) once; the point is $Ru$ and
    /// the normal $-u$ with their derivatives (equal to the default to rounding).
    #[inline]
    fn point_and_normal_along(
        &self,
        sigma: &[Vector2<f64>; 3],
        track: &mut Self::Track,
    ) -> ([Vector3<f64>; 3], [Vector3<f64>; 3]) {
        let [angles, rate, acceleration] = sigma;
        let direction =
            Self::direction_of(track[0].sin_cos(angles[0]), track[1].sin_cos(angles[1]));
        let u = direction.along(rate, acceleration);
        (u.map(|v| v * self.radius), u.map(|v| -v))
    }

    /// The first-order jets without the Hessians, with the same arithmetic as
    /// [`Surface::point_and_normal`] followed by [`SurfaceJet::along`], the sines and cosines from
    /// the track's anchors (equal to rounding).
    #[inline]
    fn point_and_normal_rates(
        &self,
        sigma: &Vector2<f64>,
        rate: &Vector2<f64>,
        track: &mut Self::Track,
    ) -> ([Vector3<f64>; 2], [Vector3<f64>; 2]) {
        let (s1, c1) = track[0].sin_cos(sigma[0]);
        let (s2, c2) = track[1].sin_cos(sigma[1]);
        let value = Vector3::new(c1 * c2, c1 * s2, s1);
        let d1 = Vector3::new(-s1 * c2, -s1 * s2, c1);
        let d2 = Vector3::new(-c1 * s2, c1 * c2, 0.0);
        let scaled = |factor: f64| {
            [
                value * factor,
                d1 * factor * rate[0] + d2 * factor * rate[1],
            ]
        };
        (scaled(self.radius), scaled(-1.0))
    }

    fn closest_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
        point * (self.radius / point.norm())
    }

    fn size(&self) -> f64 {
        self.radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Angle addition gives `sin_cos` to rounding up to `REACH`; an anchor follows an angle
    /// without accumulating rounding and renews when the angle moves away.
    #[test]
    fn turned_is_sin_cos() {
        for k in 0..400 {
            let x0 = -7.0 + 0.037 * k as f64;
            let (s0, c0) = x0.sin_cos();
            for j in -8..=8 {
                let x = x0 + SinCosAnchor::REACH * j as f64 / 8.0;
                let (s, c) = SinCosAnchor::turned(x - x0, s0, c0);
                let (es, ec) = x.sin_cos();
                assert!(
                    (s - es).abs() <= 4e-16 && (c - ec).abs() <= 4e-16,
                    "{x0} {x}"
                );
            }
        }
        let mut anchor = SinCosAnchor::default();
        let mut renewed = 0;
        for k in 0..=10_000 {
            // 1.63 rad forth, then 0.13 rad back
            let x = 0.3 + 2.0 * (k as f64 * 1e-4).powi(2) - 0.5 * (k as f64 * 1e-4).powi(20);
            let before = anchor.anchor();
            let (s, c) = anchor.sin_cos(x);
            renewed += usize::from(before.to_bits() != anchor.anchor().to_bits());
            let (es, ec) = x.sin_cos();
            assert!((s - es).abs() <= 4e-16 && (c - ec).abs() <= 4e-16, "{k}");
        }
        // 1.75 rad travelled: an anchor per cell entered (64 per radian), the first included
        assert!((108..=116).contains(&renewed), "{renewed}");
        // at an anchor angle it is sin_cos itself; NaN passes through
        assert_eq!(SinCosAnchor::default().sin_cos(0.75), 0.75f64.sin_cos());
        assert!(SinCosAnchor::default().sin_cos(f64::NAN).0.is_nan());
        // the value depends on the angle alone, not on what the anchor evaluated before
        for k in 0..2000 {
            let x = -3.0 + 0.0031 * k as f64;
            let mut used = SinCosAnchor::default();
            used.sin_cos(x - 0.004);
            used.sin_cos(x + 0.011);
            let fresh = SinCosAnchor::default().sin_cos(x);
            assert_eq!(used.sin_cos(x), fresh, "{x}");
            assert!((used.anchor() - x).abs() <= SinCosAnchor::REACH);
        }
    }

    /// The analytic σ-derivatives of the sphere against central differences.
    #[test]
    fn sphere_derivatives_match_finite_differences() {
        let sphere = Sphere { radius: 0.1 };
        let h = 1e-5;
        for sigma in [
            Vector2::new(0.3, -0.7),
            Vector2::new(std::f64::consts::FRAC_PI_2, 0.4),
            Vector2::new(-2.0, 3.0),
        ] {
            for jet_of in [
                |s: &Sphere, x: &Vector2<f64>| s.point(x),
                |s: &Sphere, x: &Vector2<f64>| s.inward_normal(x),
            ] {
                let jet = jet_of(&sphere, &sigma);
                for k in 0..2 {
                    let mut e = Vector2::zeros();
                    e[k] = h;
                    let plus = jet_of(&sphere, &(sigma + e));
                    let minus = jet_of(&sphere, &(sigma - e));
                    let first = (plus.value - minus.value) / (2.0 * h);
                    assert!((first - jet.first[k]).norm() < 1e-9);
                    for l in 0..2 {
                        let second = (plus.first[l] - minus.first[l]) / (2.0 * h);
                        assert!((second - jet.second[k][l]).norm() < 1e-9);
                    }
                }
            }
            let p = sphere.point(&sigma).value;
            let n = sphere.inward_normal(&sigma).value;
            let (both_p, both_n) = sphere.point_and_normal(&sigma);
            assert_eq!(
                (both_p, both_n),
                (sphere.point(&sigma), sphere.inward_normal(&sigma))
            );
            // the first-order jets agree with the full ones to rounding (the trigonometry turned from
            // an anchor), and the default method's bit for bit
            let rate = Vector2::new(0.7, -1.3);
            let along = |jet: &SurfaceJet| jet.along(&rate, &Vector2::zeros());
            let expected = (along(&both_p), along(&both_n));
            let expected = (
                [expected.0[0], expected.0[1]],
                [expected.1[0], expected.1[1]],
            );
            let (p_rates, n_rates) =
                sphere.point_and_normal_rates(&sigma, &rate, &mut Default::default());
            for k in 0..2 {
                assert!((p_rates[k] - expected.0[k]).norm() < 1e-16);
                assert!((n_rates[k] - expected.1[k]).norm() < 1e-15);
            }
            struct Generic(Sphere);
            impl Surface for Generic {
                type Track = ();
                fn point(&self, sigma: &Vector2<f64>) -> SurfaceJet {
                    self.0.point(sigma)
                }
                fn inward_normal(&self, sigma: &Vector2<f64>) -> SurfaceJet {
                    self.0.inward_normal(sigma)
                }
                fn closest_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
                    self.0.closest_point(point)
                }
                fn size(&self) -> f64 {
                    self.0.size()
                }
            }
            assert_eq!(
                Generic(sphere).point_and_normal_rates(&sigma, &rate, &mut ()),
                expected
            );
            // the jets along a motion: the sphere's shared form and the default agree to rounding
            let sigmas = [sigma, rate, Vector2::new(-0.4, 2.1)];
            let (p_along, n_along) =
                sphere.point_and_normal_along(&sigmas, &mut Default::default());
            let (p_default, n_default) = Generic(sphere).point_and_normal_along(&sigmas, &mut ());
            for k in 0..3 {
                assert!((p_along[k] - p_default[k]).norm() < 1e-16);
                assert!((n_along[k] - n_default[k]).norm() < 1e-15);
            }
            // with a track anchored nearby, to rounding
            let mut track = <Sphere as Surface>::Track::default();
            sphere.point_and_normal_rates(&(sigma - Vector2::new(0.01, -0.012)), &rate, &mut track);
            let (p_tracked, n_tracked) = sphere.point_and_normal_along(&sigmas, &mut track);
            let fresh = sphere.point_and_normal_along(&sigmas, &mut Default::default());
            assert_eq!((p_tracked, n_tracked), fresh);
            for k in 0..3 {
                assert!((p_tracked[k] - p_along[k]).norm() < 1e-16);
                assert!((n_tracked[k] - n_along[k]).norm() < 2e-15);
            }
            assert!((p.norm() - 0.1).abs() < 1e-16);
            assert!((n + p / 0.1).norm() < 1e-15);
            assert!((sphere.closest_point(&(p * 1.2)) - p).norm() < 1e-16);
        }
    }
}
