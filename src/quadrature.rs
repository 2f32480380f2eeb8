//! Quadrature of the integral variables of the plans.
//!
//! The idea: several outputs of a flat plan are *integral variables* — e.g. the contact coordinates
//! x_c(t) = ∫ u1 dt of the sphere on a plane, or roller angles of the special-morphology hand — whose
//! integrand is an analytic function of time (a composition of the planned polynomials with sin,
//! cos, …). They are computed here as plain quadratures, interval by interval over the sample grid,
//! with rules of fixed order: no ODE solver, no finite differences. Two families:
//! * **Hermite** ([`hermite_increment`], [`HermiteIntegral`]): the integrand and its first two
//!   time derivatives at the sample times themselves, for planners that get those derivatives
//!   exactly from jets while writing the rows (one pass, no evaluation between samples) — the
//!   sphere structures.
//! * **Gauss–Legendre** ([`GaussLegendre`], [`cumulative`], [`cumulative_vector`],
//!   [`cumulative_pieces`]): the integrand alone, evaluated at the rule's nodes inside each
//!   interval — for integrands without derivatives at hand (the line integrals of
//!   [`crate::nonholonomy`], the library's users).
//!
//! The Gauss–Legendre rule is computed, not tabulated ([`GaussLegendre::new`]): the nodes are the roots of the
//! Legendre polynomial P_n found by Newton's method from Tricomi's initial guesses, the weights are
//! w_i = 2 / ((1 − x_i²) P_n'(x_i)²).
//!
//! # Accuracy
//! An n-point rule integrates polynomials of degree < 2n exactly (up to rounding, a few ulps of
//! the integral's magnitude). For an analytic integrand the error on an interval of length h is
//! ≈ h^{2n+1} f^{(2n)} (n!)⁴ / ((2n+1) ((2n)!)³). With the default [`DEFAULT_POINTS`] = 8 and the
//! grids of the plans (1001 samples over 1–10 s, h ≤ 0.01 s) the truncation error is far below
//! rounding; the tests measure ≤ 3e-13 relative for ∫ cos(φ(t)) φ̇(t) dt with φ a degree-9
//! rest-to-rest polynomial (1001, 101 and even 11 samples over 10 s — the figure is the rounding
//! of evaluating φ itself, whose monomial terms cancel from ~10³ to ~1) and ≤ 1e-13 for
//! exp/sin/cos compositions; the documented guarantee is ≤ 1e-12 relative. The running sum over the intervals is compensated (Neumaier), so
//! rounding does not grow with the number of samples.

use nalgebra::SVector;

use crate::{Error, Result};

/// Number of nodes of the default rule ([`GaussLegendre::default`]): 8 points, exact for
/// polynomials of degree ≤ 15 on each interval.
pub const DEFAULT_POINTS: usize = 8;

/// An n-point Gauss–Legendre rule on [−1, 1]: nodes (ascending) and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

/// Values (P_n(x), P_n'(x)) of the Legendre polynomial of degree n ≥ 1 by the three-term
/// recurrence (k+1) P_{k+1} = (2k+1) x P_k − k P_{k−1} and P_n' = n (x P_n − P_{n−1}) / (x² − 1).
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = x;
    for k in 1..n {
        let kf = k as f64;
        let p2 = ((2.0 * kf + 1.0) * x * p1 - kf * p0) / (kf + 1.0);
        p0 = p1;
        p1 = p2;
    }
    let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, dp)
}

impl GaussLegendre {
    /// Computes the n-point rule (n ≥ 1).
    ///
    /// For i = 1..⌈n/2⌉ the root x_i of P_n is refined by Newton's method from Tricomi's guess
    /// cos(π (i − 1/4) / (n + 1/2)) until the correction is below 10⁻¹⁶ (then once more); the
    /// weight is w_i = 2 / ((1 − x_i²) P_n'(x_i)²). Nodes and weights are then mirrored, so the rule is
    /// exactly symmetric (and for odd n the middle node is exactly 0).
    ///
    /// # Panics
    /// If n = 0; use [`GaussLegendre::try_new`] for a checked constructor.
    pub fn new(n: usize) -> Self {
        match Self::try_new(n) {
            Ok(rule) => rule,
            Err(e) => panic!("{e}"),
        }
    }

    /// Checked version of [`GaussLegendre::new`].
    ///
    /// # Errors
    /// [`Error::InvalidField`] (field `quadrature.points`) when n = 0.
    pub fn try_new(n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::field(
                "quadrature.points",
                "must be at least 1 (a Gauss–Legendre rule needs one node or more)",
            ));
        }
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let nf = n as f64;
        for i in 0..n.div_ceil(2) {
            // Root number i (from the right end), x in (0, 1].
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut converged = false;
            for _ in 0..100 {
                let (p, dp) = legendre(n, x);
                let dx = p / dp;
                x -= dx;
                if converged {
                    break;
                }
                if dx.abs() <= 1e-16 {
                    converged = true; // one more step, at the converged point
                }
            }
            if 2 * i + 1 == n {
                x = 0.0; // middle node of an odd rule
            }
            let (_, dp) = legendre(n, x);
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[n - 1 - i] = x;
            nodes[i] = -x;
            weights[n - 1 - i] = w;
            weights[i] = w;
        }
        Ok(Self { nodes, weights })
    }

    /// Number of nodes n.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false: a rule has at least one node (provided for API completeness).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Nodes x_i on [−1, 1], ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Weights w_i of the nodes on [−1, 1]; they sum to 2.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// ∫_a^b f(t) dt by the rule mapped to [a, b]: (b − a)/2 · Σ w_i f((a + b)/2 + (b − a)/2 · x_i).
    /// Also valid for b < a (the integral changes sign) and b = a (zero). Units: those of f times
    /// those of t.
    pub fn integrate<F: FnMut(f64) -> f64>(&self, mut f: F, a: f64, b: f64) -> f64 {
        let mid = 0.5 * (a + b);
        let half = 0.5 * (b - a);
        let mut sum = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += w * f(mid + half * x);
        }
        sum * half
    }

    /// Vector version of [`GaussLegendre::integrate`] for N integrands evaluated together.
    pub fn integrate_vector<const N: usize, F: FnMut(f64) -> SVector<f64, N>>(
        &self,
        mut f: F,
        a: f64,
        b: f64,
    ) -> SVector<f64, N> {
        let mid = 0.5 * (a + b);
        let half = 0.5 * (b - a);
        let mut sum = SVector::<f64, N>::zeros();
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += f(mid + half * x) * *w;
        }
        sum * half
    }
}

impl GaussLegendre {
    /// [`GaussLegendre::integrate_vector`] for an integrand that shares work done once per interval
    /// at its midpoint m = (a + b)/2: `at_midpoint(m)` returns a context and f(m); `near(t, &context)`
    /// returns f(t) at the other nodes (e.g. sines and cosines by the addition theorem from their
    /// values at m). The middle node of an odd rule (x = 0) reuses f(m); the sum is formed exactly as
    /// in [`GaussLegendre::integrate_vector`], so with `near` = f the two give the same bits.
    pub fn integrate_vector_about_midpoint<const N: usize, C, M, F>(
        &self,
        mut at_midpoint: M,
        mut near: F,
        a: f64,
        b: f64,
    ) -> SVector<f64, N>
    where
        M: FnMut(f64) -> (C, SVector<f64, N>),
        F: FnMut(f64, &C) -> SVector<f64, N>,
    {
        let mid = 0.5 * (a + b);
        let half = 0.5 * (b - a);
        let (context, value) = at_midpoint(mid);
        let mut sum = SVector::<f64, N>::zeros();
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            let f = if *x == 0.0 {
                value
            } else {
                near(mid + half * x, &context)
            };
            sum += f * *w;
        }
        sum * half
    }
}

impl Default for GaussLegendre {
    /// The rule with [`DEFAULT_POINTS`] nodes.
    fn default() -> Self {
        Self::new(DEFAULT_POINTS)
    }
}

/// Neumaier's compensated addition: adds `x` to `sum`, accumulating the lost low-order part in
/// `comp`; the compensated total is `sum + comp`.
///
/// The lost part $e = (s + x) - \mathrm{fl}(s + x)$ is formed by Knuth's TwoSum, which is exact
/// for any magnitudes — so it is the same number as Neumaier's branch on $|s| \ge |x|$ (two
/// Fast2Sum forms, each exact on its side), without the comparison: the running sum then carries
/// one addition per piece from one piece to the next, and the compiler needs no mask or blend.
#[inline(always)]
fn neumaier(sum: &mut f64, comp: &mut f64, x: f64) {
    let t = *sum + x;
    let z = t - *sum;
    *comp += (*sum - (t - z)) + (x - z);
    *sum = t;
}

/// Cumulative integral over a grid: `out[k] = initial + ∫_{grid[0]}^{grid[k]} integrand(t) dt`,
/// applying `rule` on each interval `[grid[k−1], grid[k]]` and summing the intervals with
/// compensation (so `out[0] = initial`).
///
/// The grid is normally increasing (the plan's sample times, s) but any order works (an interval
/// with `grid[k] < grid[k−1]` contributes with negative sign). The integrand is called exactly
/// `rule.len() · (grid.len() − 1)` times, strictly inside the intervals (never at a grid point).
/// Nothing is allocated. An empty grid leaves `out` untouched.
///
/// # Panics
/// If `out.len() != grid.len()`.
pub fn cumulative<F: FnMut(f64) -> f64>(
    rule: &GaussLegendre,
    mut integrand: F,
    grid: &[f64],
    initial: f64,
    out: &mut [f64],
) {
    assert_eq!(
        out.len(),
        grid.len(),
        "cumulative: output length {} differs from grid length {}",
        out.len(),
        grid.len()
    );
    if grid.is_empty() {
        return;
    }
    let mut sum = initial;
    let mut comp = 0.0;
    out[0] = initial;
    for k in 1..grid.len() {
        let piece = rule.integrate(&mut integrand, grid[k - 1], grid[k]);
        neumaier(&mut sum, &mut comp, piece);
        out[k] = sum + comp;
    }
}

/// Vector version of [`cumulative`] for N integrands evaluated together (e.g. the two roller
/// angles of a finger, or several contact coordinates): `out[k] = initial + ∫_{grid[0]}^{grid[k]}
/// integrand(t) dt` component-wise, with the same rule, compensation and guarantees.
///
/// # Panics
/// If `out.len() != grid.len()`.
pub fn cumulative_vector<const N: usize, F: FnMut(f64) -> SVector<f64, N>>(
    rule: &GaussLegendre,
    mut integrand: F,
    grid: &[f64],
    initial: SVector<f64, N>,
    out: &mut [SVector<f64, N>],
) {
    cumulative_pieces(
        |a, b| rule.integrate_vector(&mut integrand, a, b),
        grid,
        initial,
        out,
    );
}

/// Cumulative sum of per-interval integrals: `out[k] = initial + Σ_{j<k} piece(grid[j], grid[j+1])`,
/// with the compensated summation of [`cumulative_vector`] (which it equals bit for bit when
/// `piece` is `|a, b| rule.integrate_vector(f, a, b)`). For integrands that share work within an
/// interval, e.g. with [`GaussLegendre::integrate_vector_about_midpoint`]. Nothing is allocated.
///
/// # Panics
/// If `out.len() != grid.len()`.
pub fn cumulative_pieces<const N: usize, F: FnMut(f64, f64) -> SVector<f64, N>>(
    mut piece: F,
    grid: &[f64],
    initial: SVector<f64, N>,
    out: &mut [SVector<f64, N>],
) {
    assert_eq!(
        out.len(),
        grid.len(),
        "cumulative_pieces: output length {} differs from grid length {}",
        out.len(),
        grid.len()
    );
    if grid.is_empty() {
        return;
    }
    let mut sum = initial;
    let mut comp = SVector::<f64, N>::zeros();
    out[0] = initial;
    for k in 1..grid.len() {
        let p = piece(grid[k - 1], grid[k]);
        for i in 0..N {
            neumaier(&mut sum[i], &mut comp[i], p[i]);
        }
        out[k] = sum + comp;
    }
}

// ---------------------------------------------------------------------------------------------
// The Hermite rule: quadrature from the samples themselves
// ---------------------------------------------------------------------------------------------

/// An integrand sampled with its first two time derivatives, $(f, \dot f, \ddot f)$: what a planner
/// gets for free when it evaluates the flat output with two more derivatives than the integrand
/// needs (jets, [`crate::jet`]).
pub type HermiteSample<const N: usize> = [SVector<f64, N>; 3];

/// Fewest quadrature intervals over a plan for [`hermite_increment`]: a planner whose grid has
/// fewer sample intervals evaluates its integrand at `substeps − 1` equally spaced points inside
/// each interval ([`hermite_substeps`]), so that the quadrature is as accurate on a coarse grid as
/// on the 1001-sample one.
pub const MIN_HERMITE_INTERVALS: usize = 1000;

/// Fewest quadrature intervals per radian of the largest travel of an angle inside the integrand:
/// the integrands oscillate as sin and cos of the planned angles, and the rule's error grows as
/// (travel / intervals)⁶. With 100 per radian (and at least [`MIN_HERMITE_INTERVALS`]) the tests
/// measure ≤ 2e-14 on $\int\cos\varphi\,\dot\varphi\,dt$ for travels of 2.5 and 12 rad and
/// κ ≤ 4 (≤ 3e-13 for 12 rad with κ = 8, the rounding floor of the degree-17 polynomial).
pub const HERMITE_INTERVALS_PER_RADIAN: f64 = 100.0;

/// Sub-intervals per sample interval for a grid of `samples` samples and an integrand whose angles
/// travel at most `travel` rad: enough for [`MIN_HERMITE_INTERVALS`] intervals over the plan and
/// [`HERMITE_INTERVALS_PER_RADIAN`] per radian of travel, at least 1 (1 for the default grid of
/// 1001 samples and travels up to 10 rad).
pub fn hermite_substeps(samples: usize, travel: f64) -> usize {
    let intervals = samples.saturating_sub(1).max(1);
    let by_travel = (HERMITE_INTERVALS_PER_RADIAN * travel.abs()).ceil();
    let needed = if by_travel.is_finite() && by_travel > MIN_HERMITE_INTERVALS as f64 {
        by_travel.min(1e7) as usize
    } else {
        MIN_HERMITE_INTERVALS
    };
    needed.div_ceil(intervals).max(1)
}

/// $\int_a^{a+h} f\,dt$ by the two-point Hermite rule of order six from $(f, \dot f, \ddot f)$ at
/// both ends (the quadrature of the quintic Hermite interpolant):
/// $$\int_a^{a+h} f\,dt = \frac h2 (f_a + f_b) + \frac{h^2}{10}(\dot f_a - \dot f_b) +
///   \frac{h^3}{120}(\ddot f_a + \ddot f_b) - \frac{h^7}{100800} f^{(6)}(\xi).$$
/// It is exact for polynomials of degree ≤ 5. Over a plan of duration T split into n intervals the
/// truncation error is at most $T h^6 \max|f^{(6)}| / 100800$ with h = T/n: for the rest-to-rest
/// profiles of (70) (whose derivatives in t scale as $T^{-k}$) a relative error of order
/// $\max|s^{(6)}| / (100800\, n^6)$, and for integrands that oscillate with the planned angles one
/// that grows as (travel/n)⁶: hence the interval counts of [`hermite_substeps`], with which the
/// tests measure ≤ 2e-14 absolute on $\int\cos\varphi\,\dot\varphi\,dt$ (travels 2.5 and
/// 12 rad, κ = 1, 4, 8, 11 to 1001 samples), except 3e-13 for κ = 8 over 12 rad, which is the
/// rounding of φ's degree-17 polynomial itself. Unlike a Gauss rule it needs no evaluation between
/// the samples: the planner evaluates the integrand where it writes a row.
#[inline]
pub fn hermite_increment<const N: usize>(
    h: f64,
    a: &HermiteSample<N>,
    b: &HermiteSample<N>,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| {
        hermite_rule(h, [a[0][i], a[1][i], a[2][i]], [b[0][i], b[1][i], b[2][i]])
    })
}

/// The rule of [`hermite_increment`] for one component.
#[inline(always)]
fn hermite_rule(h: f64, a: [f64; 3], b: [f64; 3]) -> f64 {
    // (the weights by products with the constants 1/10 and 1/120: no division per interval)
    let (w0, w1, w2) = (h * 0.5, h * h * (1.0 / 10.0), h * h * h * (1.0 / 120.0));
    w0 * (a[0] + b[0]) + w1 * (a[1] - b[1]) + w2 * (a[2] + b[2])
}

/// A running compensated (Neumaier) sum of vectors, for a cumulative integral built interval by
/// interval inside a planner's single pass over its samples (the same summation as
/// [`cumulative_pieces`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningSum<const N: usize> {
    sum: SVector<f64, N>,
    compensation: SVector<f64, N>,
}

impl<const N: usize> RunningSum<N> {
    /// A sum starting at `initial` (the integral variables' initial values).
    pub fn new(initial: SVector<f64, N>) -> Self {
        RunningSum {
            sum: initial,
            compensation: SVector::<f64, N>::zeros(),
        }
    }

    /// Adds one piece (one interval's integral).
    #[inline]
    pub fn add(&mut self, piece: &SVector<f64, N>) {
        for i in 0..N {
            neumaier(&mut self.sum[i], &mut self.compensation[i], piece[i]);
        }
    }

    /// The compensated total.
    #[inline]
    pub fn value(&self) -> SVector<f64, N> {
        self.sum + self.compensation
    }
}

/// The integral variables of a planner's single pass: a [`RunningSum`] fed by
/// [`hermite_increment`] between consecutive evaluations of the integrand, with
/// [`hermite_substeps`] sub-intervals per sample interval.
///
/// A planner calls [`HermiteIntegral::advance`] once per sample, in time order, with the
/// integrand at the sample and a closure that evaluates it at any time (used only on coarse
/// grids, for the points between samples); the returned value is the integral from the first
/// sample to this one plus the initial values. Nothing is allocated.
#[derive(Debug, Clone, Copy)]
pub struct HermiteIntegral<const N: usize> {
    sum: RunningSum<N>,
    previous: Option<(f64, HermiteSample<N>)>,
    substeps: usize,
}

impl<const N: usize> HermiteIntegral<N> {
    /// Starts at `initial` for a grid of `samples` samples and an integrand whose angles travel at
    /// most `travel` rad ([`hermite_substeps`]).
    pub fn new(initial: SVector<f64, N>, samples: usize, travel: f64) -> Self {
        HermiteIntegral {
            sum: RunningSum::new(initial),
            previous: None,
            substeps: hermite_substeps(samples, travel),
        }
    }

    /// Moves to the next sample time `t` where the integrand is `at_t`; `integrand` evaluates it
    /// between samples (called `substeps − 1` times per interval). Returns the integral variables
    /// at t.
    #[inline]
    pub fn advance<F: FnMut(f64) -> HermiteSample<N>>(
        &mut self,
        t: f64,
        at_t: HermiteSample<N>,
        mut integrand: F,
    ) -> SVector<f64, N> {
        if let Some((mut a, mut fa)) = self.previous {
            let step = (t - a) / self.substeps as f64;
            for _ in 1..self.substeps {
                let b = a + step;
                let fb = integrand(b);
                self.sum.add(&hermite_increment(b - a, &fa, &fb));
                (a, fa) = (b, fb);
            }
            self.sum.add(&hermite_increment(t - a, &fa, &at_t));
        }
        self.previous = Some((t, at_t));
        self.sum.value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| a + (b - a) * k as f64 / (n - 1) as f64)
            .collect()
    }

    /// The TwoSum error of `neumaier` is, bit for bit, the error of Neumaier's branch form
    /// (Fast2Sum on the larger magnitude), over pairs of every sign and of magnitudes up to 2^127
    /// apart, equal, opposite and zero: both are the exact rounding error of the sum.
    #[test]
    fn two_sum_is_neumaiers_branch() {
        let branch = |sum: f64, comp: f64, x: f64| {
            let t = sum + x;
            let e = if sum.abs() >= x.abs() {
                (sum - t) + x
            } else {
                (x - t) + sum
            };
            (t, comp + e)
        };
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            // xorshift64*: a mantissa in [1, 2), a sign and an exponent in [−64, 63]
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let r = state.wrapping_mul(0x2545_f491_4f6c_dd1d);
            let mantissa = 1.0 + (r >> 11) as f64 / (1u64 << 53) as f64;
            let sign = if r & 1 == 0 { 1.0 } else { -1.0 };
            sign * mantissa * 2f64.powi((r >> 1 & 127) as i32 - 64)
        };
        let mut pairs: Vec<(f64, f64)> = (0..20_000).map(|_| (next(), next())).collect();
        pairs.extend([
            (1.0, 1.0),
            (1.0, -1.0),
            (0.0, 3.5),
            (-2.5, 0.0),
            (1e-300, 1.0),
        ]);
        let mut differing_sides = 0;
        for (sum, x) in pairs {
            let (mut s, mut c) = (sum, 0.0);
            neumaier(&mut s, &mut c, x);
            let (t, e) = branch(sum, 0.0, x);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (t.to_bits(), e.to_bits()),
                "{sum:e} + {x:e}"
            );
            differing_sides += usize::from(sum.abs() < x.abs());
        }
        assert!(differing_sides > 5_000, "both branches exercised");
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1.0)
    }

    #[test]
    fn rules_are_symmetric_and_sum_to_two() {
        for n in 1..=20 {
            let r = GaussLegendre::new(n);
            assert_eq!(r.len(), n);
            let s: f64 = r.weights().iter().sum();
            assert!((s - 2.0).abs() < 4e-15, "n = {n}: sum {s}");
            for i in 0..n {
                assert_eq!(r.nodes()[i], -r.nodes()[n - 1 - i]);
                assert_eq!(r.weights()[i], r.weights()[n - 1 - i]);
                assert!(r.weights()[i] > 0.0);
                assert!(r.nodes()[i].abs() < 1.0);
                // Nodes are roots of P_n.
                assert!(
                    legendre(n, r.nodes()[i]).0.abs() < 1e-14,
                    "n = {n}, i = {i}"
                );
            }
            for i in 1..n {
                assert!(r.nodes()[i] > r.nodes()[i - 1]);
            }
        }
    }

    #[test]
    fn rule_exact_for_degree_below_2n() {
        for n in 1..=20 {
            let r = GaussLegendre::new(n);
            for d in 0..2 * n {
                // ∫_{-1}^{1} x^d dx
                let exact = if d % 2 == 1 {
                    0.0
                } else {
                    2.0 / (d as f64 + 1.0)
                };
                let got = r.integrate(|x| x.powi(d as i32), -1.0, 1.0);
                assert!(
                    (got - exact).abs() < 1e-14,
                    "n = {n}, d = {d}: {got} vs {exact}"
                );
            }
            // Degree 2n is not exact, and the error is the textbook constant
            // ∫x^{2n} − Q = 2^{2n+1} (n!)⁴ / ((2n+1) ((2n)!)²), so the rule is of exactly this order.
            let d = 2 * n;
            let exact = 2.0 / (d as f64 + 1.0);
            let got = r.integrate(|x| x.powi(d as i32), -1.0, 1.0);
            let fact = |m: usize| (1..=m).map(|k| k as f64).product::<f64>();
            let constant =
                2f64.powi(d as i32 + 1) * fact(n).powi(4) / ((d as f64 + 1.0) * fact(d).powi(2));
            let rel_dev = ((exact - got) - constant).abs() / constant;
            assert!(
                rel_dev < 1e-3,
                "n = {n}: error {} vs constant {constant}",
                exact - got
            );
        }
    }

    #[test]
    fn five_point_rule_matches_closed_form() {
        let r = GaussLegendre::new(5);
        let s = (10.0f64 / 7.0).sqrt();
        let x1 = (5.0 - 2.0 * s).sqrt() / 3.0;
        let x2 = (5.0 + 2.0 * s).sqrt() / 3.0;
        let w0 = 128.0 / 225.0;
        let w1 = (322.0 + 13.0 * 70f64.sqrt()) / 900.0;
        let w2 = (322.0 - 13.0 * 70f64.sqrt()) / 900.0;
        let nodes = [-x2, -x1, 0.0, x1, x2];
        let weights = [w2, w1, w0, w1, w2];
        for i in 0..5 {
            assert!((r.nodes()[i] - nodes[i]).abs() < 1e-15);
            assert!((r.weights()[i] - weights[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn zero_points_is_refused() {
        assert!(matches!(
            GaussLegendre::try_new(0),
            Err(Error::InvalidField { .. })
        ));
        assert!(std::panic::catch_unwind(|| GaussLegendre::new(0)).is_err());
        assert_eq!(GaussLegendre::default().len(), DEFAULT_POINTS);
    }

    #[test]
    fn cumulative_polynomial_is_exact() {
        // Degree 15 < 2·8: exact to rounding on any grid, even a non-uniform one.
        let rule = GaussLegendre::default();
        let p = |t: f64| {
            (0..=15)
                .map(|k| (k as f64 + 1.0) * 0.1 * t.powi(k))
                .sum::<f64>()
        };
        let big_p = |t: f64| {
            (0..=15)
                .map(|k| (k as f64 + 1.0) * 0.1 * t.powi(k + 1) / (k as f64 + 1.0))
                .sum::<f64>()
        };
        let grid: Vec<f64> = (0..=40).map(|k| (k as f64 / 40.0).powi(2) * 1.3).collect();
        let mut out = vec![0.0; grid.len()];
        cumulative(&rule, p, &grid, 0.7, &mut out);
        assert_eq!(out[0], 0.7);
        for (t, v) in grid.iter().zip(&out) {
            let exact = 0.7 + big_p(*t) - big_p(0.0);
            assert!(rel(*v, exact) < 1e-14, "t = {t}: {v} vs {exact}");
        }
    }

    /// ∫ cos(φ) φ̇ dt = sin φ(t) − sin φ(0) for φ a degree-9 polynomial (rest-to-rest type, as the
    /// planners produce), 1001 samples over 10 s, and coarse grids.
    #[test]
    fn cumulative_trig_of_degree9_polynomial() {
        // φ(t) = φ0 + Δ s(τ)^... : a degree-9 polynomial with sizeable coefficients.
        let big_t = 10.0;
        let coeffs = [0.3, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0];
        let amp = 2.5;
        let phi = |t: f64| {
            let s = t / big_t;
            coeffs[0]
                + amp
                    * coeffs[1..]
                        .iter()
                        .enumerate()
                        .map(|(k, c)| c * s.powi(k as i32 + 1))
                        .sum::<f64>()
        };
        let phi_dot = |t: f64| {
            let s = t / big_t;
            amp / big_t
                * coeffs[1..]
                    .iter()
                    .enumerate()
                    .map(|(k, c)| c * (k as f64 + 1.0) * s.powi(k as i32))
                    .sum::<f64>()
        };
        let rule = GaussLegendre::default();
        for &n in &[11usize, 101, 1001] {
            let grid = linspace(0.0, big_t, n);
            let mut out = vec![0.0; n];
            cumulative(&rule, |t| phi(t).cos() * phi_dot(t), &grid, 0.0, &mut out);
            let mut worst: f64 = 0.0;
            for (t, v) in grid.iter().zip(&out) {
                let exact = phi(*t).sin() - phi(0.0).sin();
                worst = worst.max(rel(*v, exact));
            }
            println!(
                "deg-9 trig integrand, {n} samples over 10 s: worst relative error {worst:.2e}"
            );
            assert!(worst <= 1e-12, "n = {n}: worst relative error {worst:e}");
        }
    }

    #[test]
    fn hermite_rule_is_exact_for_quintics_and_converges_at_order_six() {
        // f(t) = Σ c_k t^k, degree 5, on [0.3, 1.1]
        let c = [0.7, -1.3, 2.1, 0.4, -0.9, 1.7];
        let f = |t: f64| c.iter().rev().fold(0.0, |a, ck| a * t + ck);
        let df = |t: f64| (1..6).rev().fold(0.0, |a, k| a * t + k as f64 * c[k]);
        let d2f = |t: f64| {
            (2..6)
                .rev()
                .fold(0.0, |a, k| a * t + (k * (k - 1)) as f64 * c[k])
        };
        let primitive = |t: f64| (0..6).rev().fold(0.0, |a, k| a * t + c[k] / (k + 1) as f64) * t;
        let sample = |t: f64| [f(t), df(t), d2f(t)].map(SVector::<f64, 1>::new);
        let (a, b) = (0.3, 1.1);
        let got = hermite_increment(b - a, &sample(a), &sample(b))[0];
        let exact = primitive(b) - primitive(a);
        assert!(rel(got, exact) < 1e-15, "{got} vs {exact}");
        // a degree-6 term is not integrated exactly, and the error is −h⁷/100800 f⁽⁶⁾ = −h⁷ 720/100800
        let g = |t: f64| [t.powi(6), 6.0 * t.powi(5), 30.0 * t.powi(4)];
        let sample6 = |t: f64| g(t).map(SVector::<f64, 1>::new);
        for h in [0.5, 0.25] {
            let err = hermite_increment(h, &sample6(0.0), &sample6(h))[0] - h.powi(7) / 7.0;
            let predicted = h.powi(7) * 720.0 / 100_800.0;
            assert!(
                rel(err, predicted) < 1e-12,
                "h = {h}: {err:e} vs {predicted:e}"
            );
        }
    }

    #[test]
    fn hermite_integral_of_trig_of_rest_to_rest_profiles() {
        use crate::interpolation::Polynomial;
        // ∫ cos φ φ̇ dt = sin φ(t) − sin φ(0), with f, ḟ, f̈ from φ's derivatives
        let big_t = 10.0;
        for travel in [2.5, 12.0] {
            for kappa in [1, 4, 8] {
                let phi = Polynomial::rest_to_rest(0.0, big_t, 0.3, 0.3 + travel, kappa).unwrap();
                let sample = |t: f64| {
                    let [p, p1, p2, p3]: [f64; 4] = phi.derivatives(t);
                    let (s, c) = p.sin_cos();
                    [
                        c * p1,
                        -s * p1 * p1 + c * p2,
                        -c * p1 * p1 * p1 - 3.0 * s * p1 * p2 + c * p3,
                    ]
                    .map(SVector::<f64, 1>::new)
                };
                for &n in &[11usize, 101, 501, 1001] {
                    let grid = linspace(0.0, big_t, n);
                    let mut integral = HermiteIntegral::new(SVector::<f64, 1>::zeros(), n, travel);
                    let mut worst: f64 = 0.0;
                    for &t in &grid {
                        let v = integral.advance(t, sample(t), sample)[0];
                        let exact = phi.value(t).sin() - 0.3f64.sin();
                        worst = worst.max((v - exact).abs());
                    }
                    println!("Hermite, travel {travel}, κ = {kappa}, {n} samples: {worst:.2e}");
                    // κ = 8 over 12 rad: the floor is the rounding of φ's degree-17 polynomial
                    // (its derivatives and its value disagree at that level), not the rule
                    let bound = if kappa == 8 && travel > 10.0 {
                        5e-13
                    } else {
                        2e-14
                    };
                    assert!(
                        worst <= bound,
                        "travel {travel}, κ = {kappa}, n = {n}: {worst:e}"
                    );
                }
            }
        }
        assert_eq!(hermite_substeps(1001, 3.0), 1);
        assert_eq!(hermite_substeps(1001, 12.0), 2);
        assert_eq!(hermite_substeps(501, 0.0), 2);
        assert_eq!(hermite_substeps(101, 0.0), 10);
        assert_eq!(hermite_substeps(11, 0.0), 100);
        assert_eq!(hermite_substeps(1, 0.0), MIN_HERMITE_INTERVALS);
        assert_eq!(hermite_substeps(1001, f64::NAN), 1);
    }

    #[test]
    fn cumulative_sin_cos_exp() {
        let rule = GaussLegendre::default();
        let grid = linspace(1.0, 11.0, 1001);
        let mut out = vec![0.0; grid.len()];
        // ∫ exp(sin t) cos t dt = exp(sin t)
        cumulative(
            &rule,
            |t| t.sin().exp() * t.cos(),
            &grid,
            1.0f64.sin().exp(),
            &mut out,
        );
        for (t, v) in grid.iter().zip(&out) {
            assert!(rel(*v, t.sin().exp()) < 1e-13);
        }
        // ∫ sin(2t) e^{−t/3} dt, closed form.
        let f = |t: f64| (2.0 * t).sin() * (-t / 3.0).exp();
        let big_f = |t: f64| {
            // ∫ e^{at} sin(bt) = e^{at}(a sin bt − b cos bt)/(a²+b²), a = −1/3, b = 2
            let (a, b) = (-1.0 / 3.0, 2.0);
            (a * t).exp() * (a * (b * t).sin() - b * (b * t).cos()) / (a * a + b * b)
        };
        cumulative(&rule, f, &grid, 0.0, &mut out);
        for (t, v) in grid.iter().zip(&out) {
            let exact = big_f(*t) - big_f(1.0);
            assert!((v - exact).abs() < 1e-14, "t = {t}: {v} vs {exact}");
        }
    }

    #[test]
    fn cumulative_vector_matches_scalar_and_closed_form() {
        let rule = GaussLegendre::new(10);
        let grid = linspace(0.0, 5.0, 501);
        let mut out = vec![Vector2::zeros(); grid.len()];
        let init = Vector2::new(1.0, -2.0);
        cumulative_vector(
            &rule,
            |t| Vector2::new((3.0 * t).cos() * 3.0, 2.0 * t * (t * t).sin()),
            &grid,
            init,
            &mut out,
        );
        let mut scalar = vec![0.0; grid.len()];
        cumulative(&rule, |t| (3.0 * t).cos() * 3.0, &grid, 1.0, &mut scalar);
        for k in 0..grid.len() {
            let t = grid[k];
            let exact = Vector2::new(1.0 + (3.0 * t).sin(), -2.0 + 1.0 - (t * t).cos());
            assert!((out[k] - exact).abs().max() < 1e-13, "t = {t}");
            assert_eq!(out[k][0], scalar[k]);
        }
    }

    #[test]
    fn pieces_about_the_midpoint_match_cumulative_vector_bit_for_bit() {
        let f = |t: f64| Vector2::new((3.0 * t).cos() * 3.0, 2.0 * t * (t * t).sin());
        let grid = linspace(0.0, 5.0, 301);
        let init = Vector2::new(1.0, -2.0);
        for n in [3, 4] {
            let rule = GaussLegendre::new(n);
            let mut reference = vec![Vector2::zeros(); grid.len()];
            cumulative_vector(&rule, f, &grid, init, &mut reference);
            let mut out = vec![Vector2::zeros(); grid.len()];
            let mut midpoints = 0;
            cumulative_pieces(
                |a, b| {
                    rule.integrate_vector_about_midpoint(
                        |m| {
                            midpoints += 1;
                            (m, f(m))
                        },
                        |t, m| {
                            assert!(t != *m);
                            f(t)
                        },
                        a,
                        b,
                    )
                },
                &grid,
                init,
                &mut out,
            );
            assert_eq!(out, reference, "n = {n}");
            assert_eq!(midpoints, grid.len() - 1);
        }
    }

    #[test]
    fn evaluation_count_and_degenerate_grids() {
        let rule = GaussLegendre::default();
        let grid = linspace(0.0, 1.0, 5);
        let mut out = vec![0.0; 5];
        let mut calls = 0;
        cumulative(
            &rule,
            |t| {
                calls += 1;
                assert!(t > 0.0 && t < 1.0);
                1.0
            },
            &grid,
            0.0,
            &mut out,
        );
        assert_eq!(calls, 4 * DEFAULT_POINTS);
        assert!((out[4] - 1.0).abs() < 1e-15);
        // Reversed grid: negative increments.
        let rev: Vec<f64> = grid.iter().rev().copied().collect();
        cumulative(&rule, |t| 2.0 * t, &rev, 0.0, &mut out);
        assert!((out[4] - (0.0 - 1.0)).abs() < 1e-15);
        // Empty and single-point grids.
        let mut empty: [f64; 0] = [];
        cumulative(&rule, |_| 1.0, &[], 3.0, &mut empty);
        let mut one = [0.0];
        cumulative(&rule, |_| 1.0, &[2.0], 3.0, &mut one);
        assert_eq!(one[0], 3.0);
    }

    #[test]
    #[should_panic(expected = "differs from grid length")]
    fn length_mismatch_panics() {
        let mut out = [0.0; 2];
        cumulative(
            &GaussLegendre::default(),
            |t| t,
            &[0.0, 1.0, 2.0],
            0.0,
            &mut out,
        );
    }

    /// Compensated summation: a constant integrand over 10⁶ tiny intervals stays accurate.
    #[test]
    fn many_intervals_do_not_accumulate_rounding() {
        let rule = GaussLegendre::new(1);
        let n = 1_000_001;
        let grid = linspace(0.0, 1.0, n);
        let mut out = vec![0.0; n];
        cumulative(&rule, |_| 0.1, &grid, 0.0, &mut out);
        assert!((out[n - 1] - 0.1).abs() < 1e-16, "{}", out[n - 1] - 0.1);
    }
}
