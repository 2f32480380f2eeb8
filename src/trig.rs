//! Sine and cosine for the planners' inner loops.
//!
//! A plan of 1001 samples evaluates the sines and cosines of two or three angles at every sample;
//! with the C library's `sincos` (about 110 instructions, a call that the compiler cannot inline or
//! schedule around) that alone is a third of a sphere planner's time. [`sin_cos`] computes the same
//! pair inline, in about 40 instructions and without a call, by the method of fdlibm (Sun
//! Microsystems' freely distributable libm, also the basis of musl and of Rust's `libm` crate):
//!
//! 1. **Reduction.** $x = n\frac\pi2 + r$ with $n = \operatorname{round}(x \cdot \frac2\pi)$ and
//!    $|r| \le \frac\pi4$ (slightly more near the rounding boundary). The product $n\frac\pi2$ is
//!    subtracted in three pieces (Cody–Waite): $\frac\pi2 \approx P_1 + P_2 + P_3$, the leading
//!    33, next 33 and next 33 bits of π/2 (fdlibm's `pio2_1`, `pio2_2`, `pio2_3`; with trailing
//!    zeros, so each has at most 33 significant bits), so that every $n P_i$ is exact for
//!    $|n| < 2^{20}$, $x - nP_1$ is exact by Sterbenz's lemma and the remaining subtractions round
//!    once each; the last piece is $P_3 + P_{3t}$ rounded to a double. r carries an absolute error
//!    of about one ulp of r plus $|n|\,2^{-122}$ — within 1 ulp of the result except for results
//!    below about $|n|\,10^{-21}$ in magnitude, i.e. x within that distance of a multiple of π/2
//!    (there the error stays below $10^{-36}$ absolute).
//! 2. **Kernels.** On $|r| \le \frac\pi4$, fdlibm's minimax polynomials $\sin r = r + r^3 P(r^2)$
//!    (`__kernel_sin`, coefficients $S_1..S_6$, error below $2^{-58}$) and
//!    $\cos r = 1 - \frac{r^2}2 + r^4 Q(r^2)$ (`__kernel_cos`, $C_1..C_6$, error below $2^{-58}$,
//!    with its compensated sum of $1 - r^2/2$).
//! 3. **Quadrant.** $n \bmod 4$ swaps and negates, without a branch:
//!    $(\sin x, \cos x) = (s, c), (c, -s), (-s, -c), (-c, s)$.
//!
//! The result is within about 1 ulp of the correctly rounded value, so it differs from the C
//! library's by at most 2 ulps; `tests` compare the two over a million arguments. Arguments
//! with $|x| \ge 2^{19}\pi$ (far beyond any planned angle), infinities and NaN are passed to
//! [`f64::sin_cos`]. The verification module keeps using [`f64::sin_cos`], so the physics checks
//! do not share this code with the planners.
//!
//! [`sin_cos_lanes`] does the same for the four or eight samples of a [`crate::lanes::Lanes`] or
//! [`crate::lanes::Lanes8`] (the sphere planners): the reduction and the kernels are lane
//! arithmetic, bit for bit [`sin_cos`] in every lane. [`sin_cos_lanes_in_registers`] also takes the
//! last step, the quadrant, in AVX-512 registers on eight lanes (the three planes).
//!
//! # Along a motion
//! A planner evaluates the same angles (RPY angles, contact coordinates) at every sample, in time
//! order, and they move little from one evaluation to the next. A [`SinCosAnchor`] keeps an
//! *anchor* angle with its [`sin_cos`] and turns it by angle addition to every angle within
//! [`SinCosAnchor::REACH`] of it ([`turned`], about 15 instructions); a farther angle gets
//! [`sin_cos`] and becomes the new anchor. Every value is thus one turn from an anchor computed
//! afresh: it equals the C library's `sin_cos` to a few units in the last place (tested to 4e-16),
//! and the rounding does not accumulate along a plan.
//! A plan needs about 64 anchors per radian an angle travels.

// The constants are fdlibm's decimal literals, kept verbatim (they round to fdlibm's bit patterns).
#![allow(clippy::excessive_precision)]

use crate::lanes::{LaneBlock, Real};

/// The first 33 bits of $\frac\pi2$ (fdlibm's `pio2_1`).
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
/// The next 33 bits of $\frac\pi2$ (`pio2_2`).
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
/// The third 33 bits of $\frac\pi2$ (`pio2_3`).
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
/// $\frac\pi2 - P_1 - P_2 - P_3$ (`pio2_3t`), the error of the three pieces.
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
/// $\frac2\pi$.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// $1.5 \cdot 2^{52}$: adding and subtracting it rounds a double of magnitude below $2^{51}$ to the
/// nearest integer (ties to even).
const TO_INT: f64 = 6_755_399_441_055_744.0;
/// Largest |x| reduced here ($2^{19}\pi$, so $|n| \le 2^{20}$); beyond, [`f64::sin_cos`].
pub const REDUCTION_LIMIT: f64 = 1_647_099.329_165_285_5;

/// Coefficients of fdlibm's `__kernel_sin`: $\sin r \approx r + S_1 r^3 + \dots + S_6 r^{13}$.
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-01,
    8.333_333_333_322_489_461_24e-03,
    -1.984_126_982_985_794_931_34e-04,
    2.755_731_370_707_006_767_89e-06,
    -2.505_076_025_340_686_341_95e-08,
    1.589_690_995_211_550_102_21e-10,
];

/// Coefficients of fdlibm's `__kernel_cos`: $\cos r \approx 1 - r^2/2 + C_1 r^4 + \dots + C_6 r^{14}$.
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-02,
    -1.388_888_888_887_410_957_49e-03,
    2.480_158_728_947_672_941_78e-05,
    -2.755_731_435_139_066_330_35e-07,
    2.087_572_321_298_174_827_90e-09,
    -1.135_964_755_778_819_482_65e-11,
];

/// $(\sin x, \cos x)$ within about 1 ulp (see the module documentation for the method); the same
/// contract as [`f64::sin_cos`], inlined, and for |x| < [`REDUCTION_LIMIT`] with selects only
/// (no data-dependent jump once compiled).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let in_range = x.abs() < REDUCTION_LIMIT; // false for infinities and NaN
    if !in_range {
        return x.sin_cos();
    }
    let (shifted, r, s, c) = kernels(x);
    quadrant(shifted, r, s, c)
}

/// [`sin_cos`] of every lane of a block of samples ([`crate::lanes::Lanes`] or
/// [`crate::lanes::Lanes8`]): the reduction and the kernels as lane arithmetic (one vector
/// instruction per step), the quadrant lane by lane; a block with a lane outside the reduction's
/// range takes [`sin_cos`] lane by lane. Every lane is bit for bit [`sin_cos`] of its value.
#[inline(always)]
pub fn sin_cos_lanes<L: LaneBlock>(x: L) -> (L, L) {
    if !x.all_abs_below(REDUCTION_LIMIT) {
        return L::from_pairs(|i| sin_cos(x.lane(i)));
    }
    let (shifted, r, s, c) = kernels(x);
    L::from_pairs(|i| quadrant(shifted.lane(i), r.lane(i), s.lane(i), c.lane(i)))
}

/// [`sin_cos_lanes`] with the quadrant in vector registers where the block type and the
/// processor allow it ([`LaneBlock::quadrant_in_registers`]: eight lanes with AVX-512), else
/// lane by lane — bit for bit the same. Measured per planner (docs/spheres.md §5, session 7),
/// once the table's lines were prefetched: 17–19 % less time for the sphere between three planes
/// (7–10 % in session 6, when its stores waited for the table), but 4–9 % more for
/// `no_pivoting` and `rest_to_rest` (and no change for `flat_output`), where the compiler's code
/// around it changes for the worse; so only the three planes take it.
///
/// (It repeats [`sin_cos_lanes`]' two fallbacks rather than sharing one body with it: the shared
/// body, a constant flag at both calls, changed the compiler's code for `flat_output` and
/// `no_pivoting`, which do not call this — 7–9 % more time for the first, paired.)
#[inline(always)]
pub fn sin_cos_lanes_in_registers<L: LaneBlock>(x: L) -> (L, L) {
    if !x.all_abs_below(REDUCTION_LIMIT) {
        return L::from_pairs(|i| sin_cos(x.lane(i)));
    }
    let (shifted, r, s, c) = kernels(x);
    if let Some(pair) = L::quadrant_in_registers(shifted, r, s, c) {
        return pair;
    }
    L::from_pairs(|i| quadrant(shifted.lane(i), r.lane(i), s.lane(i), c.lane(i)))
}

/// Steps 1 and 2 of the method for |x| < [`REDUCTION_LIMIT`]: $n + 1.5\cdot 2^{52}$ (whose low
/// bits are n), r, and the kernels' $\sin r$, $\cos r$.
#[inline(always)]
fn kernels<T: Real>(x: T) -> (T, T, T, T) {
    // 1. x = n π/2 + r
    let shifted = x * INV_PIO2 + TO_INT;
    let n = shifted - TO_INT;
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * (PIO2_3 + PIO2_3T);
    // 2. fdlibm's kernels on |r| ≤ π/4 (tail zero)
    let z = r * r;
    let w = z * z;
    let p = (z * (z * S[3] + S[2]) + S[1]) + z * w * (z * S[5] + S[4]);
    let s = r + z * r * (z * p + S[0]);
    let q = z * (z * (z * C[2] + C[1]) + C[0]) + w * w * (z * (z * C[5] + C[4]) + C[3]);
    let hz = z * 0.5;
    let one_minus = T::from(1.0) - hz;
    let c = one_minus + (((T::from(1.0) - one_minus) - hz) + z * q);
    (shifted, r, s, c)
}

/// Step 3: n mod 4 (the low bits of `shifted`) swaps and negates, without a branch:
/// odd n swaps, bit 1 of n (of n + 1) negates the sine (the cosine). A zero r (x = ±0 or tiny)
/// keeps its sign and value: its sine is r itself.
#[inline(always)]
pub(crate) fn quadrant(shifted: f64, r: f64, s: f64, c: f64) -> (f64, f64) {
    let s = if r == 0.0 { r } else { s };
    let n = shifted.to_bits();
    let (a, b) = if n & 1 == 0 { (s, c) } else { (c, s) };
    let sign = |bits: u64| (bits & 2) << 62;
    (
        f64::from_bits(a.to_bits() ^ sign(n)),
        f64::from_bits(b.to_bits() ^ sign(n.wrapping_add(1))),
    )
}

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
/// anchor: its first evaluation is [`sin_cos`] itself.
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
    /// it, otherwise [`sin_cos`] (inlined: no call in the planner's loop), which becomes the
    /// anchor (so also for NaN).
    #[inline]
    pub fn sin_cos(&mut self, x: f64) -> (f64, f64) {
        let (x0, s0, c0) = self.anchor;
        let delta = x - x0;
        if delta.abs() <= Self::REACH {
            turned(delta, s0, c0)
        } else {
            let (s, c) = sin_cos(x);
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

    /// Distance in units in the last place of `reference` (at least the smallest normal's ulp).
    fn ulps(value: f64, reference: f64) -> f64 {
        let ulp = f64::EPSILON * reference.abs().max(f64::MIN_POSITIVE);
        (value - reference).abs() / ulp
    }

    fn assert_close(x: f64) {
        let (s, c) = sin_cos(x);
        let (rs, rc) = x.sin_cos();
        // both are within 1 ulp of the truth: they differ by at most 2 ulps
        assert!(ulps(s, rs) <= 2.0, "sin({x:e}) = {s:e}, libm {rs:e}");
        assert!(ulps(c, rc) <= 2.0, "cos({x:e}) = {c:e}, libm {rc:e}");
    }

    #[test]
    fn agrees_with_the_c_library_over_a_million_arguments() {
        // a 64-bit LCG over several ranges of magnitude
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for &range in &[1e-6, 0.8, 4.0, 50.0, 1e3, 1e6] {
            for _ in 0..200_000 {
                assert_close((2.0 * uniform() - 1.0) * range);
            }
        }
    }

    #[test]
    fn near_multiples_of_half_pi_and_special_values() {
        for k in (-2000i32..=2000).filter(|&k| k != 0) {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
            for step in -3i64..=3 {
                let near = f64::from_bits((x.to_bits() as i64 + step) as u64);
                let (s, c) = sin_cos(near);
                let (rs, rc) = near.sin_cos();
                // near a zero the result is tiny: compare absolutely (1e-16 of 1 is far finer
                // than any planner needs) and, for the large component, in ulps
                assert!(
                    (s - rs).abs() <= 1e-16 && (c - rc).abs() <= 1e-16,
                    "x = {near:e}"
                );
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, f64::MIN_POSITIVE] {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), x.to_bits(), "sin of tiny {x:e} is x");
            assert_eq!(c, 1.0);
        }
        for x in [REDUCTION_LIMIT * 1.5, 1e300, -1e12] {
            assert_eq!(sin_cos(x), x.sin_cos(), "fallback at {x:e}");
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        assert_close(REDUCTION_LIMIT * 0.999_999);
    }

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
        assert_eq!(SinCosAnchor::default().sin_cos(0.7), sin_cos(0.7));
        assert!(SinCosAnchor::default().sin_cos(f64::NAN).0.is_nan());
    }
}
