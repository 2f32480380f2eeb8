//! Sines and cosines along a motion, without a `sin_cos` per evaluation.
//!
//! The planner evaluates the same angles (the RPY angles of (79), the polar contact coordinates of
//! (77)) at every sample and quadrature node, in time order, and they move little from one
//! evaluation to the next. A [`SinCosAnchor`] keeps an *anchor* angle with its exact `sin_cos`
//! and turns it by angle addition to every angle within [`SinCosAnchor::REACH`] of it
//! ([`turned`]); a farther angle gets `sin_cos` and becomes the new anchor. Every value is thus
//! one turn from an exact one: it equals `sin_cos` to a few units in the last place, and the
//! rounding does not accumulate along a plan. A plan needs about 64 anchors per radian an angle
//! travels, instead of one `sin_cos` per evaluation.

/// $(\sin x, \cos x)$ for $x = x_0 + \delta$ from the sine `s0` and cosine `c0` of $x_0$ and the
/// step `delta` by angle addition, $\sin x = s_0\cos\delta + c_0\sin\delta$,
/// $\cos x = c_0\cos\delta - s_0\sin\delta$, with $\sin\delta$ and $\cos\delta$ from their Taylor
/// series to the terms in $\delta^7$ and $\delta^6$. For $|\delta| \le$ [`SinCosAnchor::REACH`]
/// the first omitted terms are below 1e-19, so the result is `x.sin_cos()` to rounding (a few
/// units in the last place, test `turned_is_sin_cos`).
#[inline]
pub fn turned(delta: f64, s0: f64, c0: f64) -> (f64, f64) {
    let d2 = delta * delta;
    let sin_d =
        delta * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
    let cos_d = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
    (s0 * cos_d + c0 * sin_d, c0 * cos_d - s0 * sin_d)
}

/// One angle's sine and cosine along a motion (see the module documentation). The default has no
/// anchor: its first evaluation is `sin_cos` itself.
#[derive(Debug, Clone, Copy)]
pub struct SinCosAnchor {
    /// $(x_0, \sin x_0, \cos x_0)$; NaN before the first evaluation.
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
    /// Largest step $|x - x_0|$ from the anchor that is taken by [`turned`] (rad).
    pub const REACH: f64 = 1.0 / 64.0;

    /// $(\sin x, \cos x)$: turned from the anchor when `x` is within [`SinCosAnchor::REACH`] of
    /// it, otherwise `x.sin_cos()`, which becomes the anchor (so also for NaN).
    #[inline]
    pub fn sin_cos(&mut self, x: f64) -> (f64, f64) {
        let (x0, s0, c0) = self.anchor;
        let delta = x - x0;
        if delta.abs() <= Self::REACH {
            turned(delta, s0, c0)
        } else {
            let (s, c) = x.sin_cos();
            self.anchor = (x, s, c);
            (s, c)
        }
    }

    /// The anchor angle $x_0$ (NaN before the first evaluation).
    pub fn anchor(&self) -> f64 {
        self.anchor.0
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
                let (s, c) = turned(x - x0, s0, c0);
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
        // 1.75 rad travelled: an anchor per REACH (64 per radian), the first included
        assert!((108..=116).contains(&renewed), "{renewed}");
        // a fresh anchor is sin_cos itself; NaN passes through
        assert_eq!(SinCosAnchor::default().sin_cos(0.7), 0.7f64.sin_cos());
        assert!(SinCosAnchor::default().sin_cos(f64::NAN).0.is_nan());
    }
}
