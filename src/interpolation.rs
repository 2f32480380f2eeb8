//! Polynomial interpolation of the flat output, equation (70) of Kiss, Lévine & Lantos (seed 003).
//!
//! Every component χ of a flat (or partially flat) output is planned as a polynomial of time. Two
//! families are provided:
//!
//! * **rest-to-rest** (70): from a steady state at $t_I$ to a steady state at $t_F = t_I + T$, with the
//!   derivatives of orders $1\dots\kappa$ vanishing at both ends,
//!   $$\chi(t) = \chi_I + (\chi_F - \chi_I)\,\tau^{\kappa+1}\sum_{j=0}^{\kappa} a_j \tau^j,\qquad
//!   \tau = \frac{t - t_I}{T}.$$
//!   The coefficients $a_j$ do not depend on the boundary values; [`rest_to_rest_coefficients`] solves
//!   the $(\kappa+1)\times(\kappa+1)$ linear system $s^{(k)}(1) = \delta_{k0}$, $k = 0..\kappa$, once.
//! * **Hermite**: arbitrary values and derivatives up to order κ at both ends, the unique polynomial of
//!   degree $2\kappa + 1$ that matches them ([`Polynomial::hermite`]).
//!
//! A [`Polynomial`] stores its coefficients in the normalised time τ and evaluates the value and any
//! time derivative exactly (Horner's scheme on the differentiated coefficients, scaled by $T^{-k}$).
//! Evaluation allocates nothing.

use crate::jet::Jet;
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// A polynomial of time on the interval $[t_I, t_I + T]$, in the normalised time
/// $\tau = (t - t_I)/T$: $\chi(t) = \sum_j c_j \tau^j = \sum_j e_j (\tau - 1)^j$.
///
/// Both expansions are stored — about τ = 0 and about τ = 1 — and each half of the interval is
/// evaluated with the nearer one. The boundary conditions are then met to rounding of the values
/// themselves (a rest-to-rest derivative is exactly zero at both ends), instead of through the
/// cancellation of large terms that a single expansion suffers at the far end.
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    start_time: f64,
    duration: f64,
    /// 1/T: the factors $T^{-k}$ of the time derivatives $T^{-k} d^k/d\tau^k$, and τ and 1 − τ
    /// of the rest-to-rest profile ([`RestToRestProfile::profile_derivatives`]; the polynomial's
    /// own τ is a quotient, [`Polynomial::tau`]).
    inverse_duration: f64,
    /// Coefficients $c_j$ in τ, lowest degree first.
    coefficients: Vec<f64>,
    /// Coefficients $e_j$ in τ − 1, lowest degree first.
    end_coefficients: Vec<f64>,
}

/// The coefficients $a_0..a_\kappa$ of (70) for a given κ: the polynomial
/// $s(\tau) = \tau^{\kappa+1}\sum_j a_j\tau^j$ has $s(1) = 1$ and $s^{(k)}(1) = 0$ for $k = 1..\kappa$
/// (its derivatives at τ = 0 vanish by construction).
///
/// The κ + 1 conditions at τ = 1 say that $s'$, of degree 2κ, has a zero of order κ at both ends, so
/// $s'(\tau) = C\,\tau^\kappa (1-\tau)^\kappa$; expanding $(1-\tau)^\kappa$ by the binomial theorem,
/// integrating, and fixing C by $s(1) = 1$ gives the integers
/// $$a_j = (-1)^j \binom{\kappa + j}{j}\binom{2\kappa + 1}{\kappa - j},$$
/// computed here in exact integer arithmetic (for κ = 4: 126, −420, 540, −315, 70). The tests check
/// them against an LU solution of the linear conditions $\sum_j a_j \frac{(\kappa+1+j)!}{(\kappa+1+j-k)!} =
/// \delta_{k0}$. κ above [`MAX_KAPPA`] is refused: the monomial coefficients then grow so large that
/// evaluating the polynomial in double precision loses more than about 1e-10 of the travel.
pub fn rest_to_rest_coefficients(kappa: usize) -> Result<Vec<f64>> {
    if kappa > MAX_KAPPA {
        return Err(Error::field(
            "motion.kappa",
            format!("is {kappa}; at most {MAX_KAPPA} vanishing derivatives are supported"),
        ));
    }
    let binomial = |n: u64, k: u64| -> u64 { (0..k).fold(1u64, |acc, i| acc * (n - i) / (i + 1)) };
    let k = kappa as u64;
    Ok((0..=k)
        .map(|j| {
            let magnitude = binomial(k + j, j) * binomial(2 * k + 1, k - j);
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            sign * magnitude as f64
        })
        .collect())
}

/// Largest κ accepted by the interpolators (degree 2κ + 1 = 17).
pub const MAX_KAPPA: usize = 8;

/// $n (n-1) \cdots (n-k+1)$, the k-th derivative factor of $\tau^n$ (zero when k > n).
fn falling_factorial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    ((n - k + 1)..=n).map(|v| v as f64).product()
}

impl Polynomial {
    /// The rest-to-rest polynomial (70) from `start_value` at `start_time` to `end_value` at
    /// `start_time + duration`, with derivatives 1..κ vanishing at both ends.
    pub fn rest_to_rest(
        start_time: f64,
        duration: f64,
        start_value: f64,
        end_value: f64,
        kappa: usize,
    ) -> Result<Self> {
        let a = rest_to_rest_coefficients(kappa)?;
        Self::from_rest_to_rest_coefficients(start_time, duration, start_value, end_value, &a)
    }

    /// As [`Polynomial::rest_to_rest`], with the coefficients $a_j$ of (70) already solved (they are
    /// shared by every component of the flat output).
    pub fn from_rest_to_rest_coefficients(
        start_time: f64,
        duration: f64,
        start_value: f64,
        end_value: f64,
        a: &[f64],
    ) -> Result<Self> {
        check_interval(start_time, duration)?;
        let kappa = a.len().saturating_sub(1);
        let mut coefficients = vec![0.0; 2 * kappa + 2];
        coefficients[0] = start_value;
        let delta = end_value - start_value;
        for (j, aj) in a.iter().enumerate() {
            coefficients[kappa + 1 + j] = delta * aj;
        }
        // The rest-to-rest profile is symmetric, s(τ) = 1 − s(1 − τ) (both sides meet the same
        // conditions and the polynomial meeting them is unique), so about τ = 1:
        // χ = χ_F − Δ s(−σ), σ = τ − 1, and e_j = −Δ (−1)^j s_j for j ≥ 1.
        let mut end_coefficients = vec![0.0; 2 * kappa + 2];
        end_coefficients[0] = end_value;
        for (j, aj) in a.iter().enumerate() {
            let degree = kappa + 1 + j;
            let sign = if degree.is_multiple_of(2) { -1.0 } else { 1.0 };
            end_coefficients[degree] = sign * delta * aj;
        }
        Ok(Polynomial::assemble(
            start_time,
            duration,
            coefficients,
            end_coefficients,
        ))
    }

    /// The Hermite polynomial of degree $2\kappa+1$ with prescribed derivatives at both ends:
    /// `start[k]` $= \chi^{(k)}(t_I)$ and `end[k]` $= \chi^{(k)}(t_I + T)$ for $k = 0..\kappa$, where
    /// κ + 1 = `start.len()` = `end.len()`. Time derivatives are in SI units (per second).
    pub fn hermite(start_time: f64, duration: f64, start: &[f64], end: &[f64]) -> Result<Self> {
        check_interval(start_time, duration)?;
        if start.is_empty() || start.len() != end.len() {
            return Err(Error::field(
                "boundary derivatives",
                format!(
                    "need the same non-zero number of conditions at both ends (got {} and {})",
                    start.len(),
                    end.len()
                ),
            ));
        }
        if start.len() > MAX_KAPPA + 1 {
            return Err(Error::field(
                "boundary derivatives",
                format!("at most {} per end are supported", MAX_KAPPA + 1),
            ));
        }
        let n = start.len();
        let degree_count = 2 * n;
        // In τ the k-th derivative is T^k times the k-th time derivative.
        let mut coefficients = vec![0.0; degree_count];
        // τ = 0 conditions fix the first n coefficients directly: c_k = T^k χ^(k)(t_I) / k!.
        let mut scale = 1.0;
        let mut factorial = 1.0;
        for k in 0..n {
            if k > 0 {
                scale *= duration;
                factorial *= k as f64;
            }
            coefficients[k] = start[k] * scale / factorial;
        }
        // τ = 1 conditions: sum_j c_j ff(j, k) = T^k χ^(k)(t_F), solved for c_n..c_{2n-1}.
        let mut matrix = DMatrix::<f64>::zeros(n, n);
        let mut rhs = DVector::<f64>::zeros(n);
        let mut scale = 1.0;
        for k in 0..n {
            if k > 0 {
                scale *= duration;
            }
            let mut known = 0.0;
            for (j, c) in coefficients.iter().enumerate().take(n) {
                known += c * falling_factorial(j, k);
            }
            rhs[k] = end[k] * scale - known;
            for j in 0..n {
                matrix[(k, j)] = falling_factorial(n + j, k);
            }
        }
        let upper = matrix.lu().solve(&rhs).ok_or_else(|| {
            Error::field("boundary derivatives", "give a singular Hermite system")
        })?;
        coefficients[n..].copy_from_slice(upper.as_slice());
        // About τ = 1: the low orders are the end conditions themselves, the high ones the Taylor
        // shift e_k = Σ_j c_j C(j, k) of the solved coefficients.
        let mut end_coefficients = vec![0.0; degree_count];
        let mut scale = 1.0;
        let mut factorial = 1.0;
        for (k, e) in end_coefficients.iter_mut().enumerate() {
            if k < n {
                if k > 0 {
                    scale *= duration;
                    factorial *= k as f64;
                }
                *e = end[k] * scale / factorial;
            } else {
                let k_factorial: f64 = (1..=k).map(|v| v as f64).product();
                *e = coefficients
                    .iter()
                    .enumerate()
                    .skip(k)
                    .map(|(j, c)| c * falling_factorial(j, k) / k_factorial)
                    .sum();
            }
        }
        Ok(Polynomial::assemble(
            start_time,
            duration,
            coefficients,
            end_coefficients,
        ))
    }

    /// The polynomial from the coefficients of both expansions.
    fn assemble(
        start_time: f64,
        duration: f64,
        coefficients: Vec<f64>,
        end_coefficients: Vec<f64>,
    ) -> Self {
        Polynomial {
            start_time,
            duration,
            inverse_duration: 1.0 / duration,
            coefficients,
            end_coefficients,
        }
    }

    /// The time $t_I$ at which τ = 0.
    pub fn start_time(&self) -> f64 {
        self.start_time
    }

    /// The duration T (seconds).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The coefficients in the normalised time τ, lowest degree first.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// The coefficients of the expansion about the end, in τ − 1, lowest degree first.
    pub fn end_coefficients(&self) -> &[f64] {
        &self.end_coefficients
    }

    /// The polynomial's degree (length of the coefficient list minus one).
    pub fn degree(&self) -> usize {
        self.coefficients.len().saturating_sub(1)
    }

    /// The value $\chi(t)$.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        self.derivative(t, 0)
    }

    /// The `order`-th time derivative $\chi^{(k)}(t)$ (units of χ per second^k); zero above the degree.
    ///
    /// Horner's scheme on $c_j\,j!/(j-k)!$, $j = k..n$, in the expansion used at t, then $T^{-k}$
    /// (for one value at a time; the planners take every order at once, [`Polynomial::taylor`]).
    #[inline]
    pub fn derivative(&self, t: f64, order: usize) -> f64 {
        let (x, c) = self.expansion(t);
        if order >= c.len() {
            return 0.0;
        }
        let value = (order..c.len())
            .rev()
            .fold(0.0, |acc, j| acc * x + c[j] * falling_factorial(j, order));
        // T^-k by k products, as `taylor` makes it (`powi` may round differently by platform)
        let factor = (0..order).fold(1.0, |f, _| f * self.inverse_duration);
        value * factor
    }

    /// The normalised time $\tau = (t - t_I)/T$, by a division: a product with 1/T would make
    /// τ = 1 − 2⁻⁵³ at the end of some durations, where the rest-to-rest derivatives must vanish
    /// exactly and the goal be met to rounding.
    #[inline(always)]
    fn tau(&self, t: f64) -> f64 {
        (t - self.start_time) / self.duration
    }

    /// The variable and the coefficients of the expansion used at time t: τ about 0 on the first
    /// half of the interval (and before it), τ − 1 about 1 on the second half (and after it).
    #[inline]
    fn expansion(&self, t: f64) -> (f64, &[f64]) {
        let tau = self.tau(t);
        if tau <= 0.5 {
            (tau, &self.coefficients)
        } else {
            (tau - 1.0, &self.end_coefficients)
        }
    }

    /// Value and first `N − 1` derivatives at once: `[χ, χ̇, χ̈, …]` ([`Polynomial::taylor`] times
    /// the factorials).
    #[inline(always)]
    pub fn derivatives<const N: usize>(&self, t: f64) -> [f64; N] {
        self.taylor::<N>(t).derivatives()
    }

    /// The Taylor coefficients $\chi^{(k)}(t)/k!$, $k < N$, as a [`Jet`] about t.
    ///
    /// One pass of Horner's scheme carries the Taylor coefficients of every order together
    /// (`acc[k]` accumulates $p^{(k)}/k!$ in τ), so that the cost is N multiply-adds per
    /// coefficient, with no allocation; coefficient k is then divided by $T^k$.
    #[inline(always)]
    pub fn taylor<const N: usize>(&self, t: f64) -> Jet<N> {
        let tau = self.tau(t);
        let mut acc = if tau > 0.5 {
            taylor_pass::<N>(tau - 1.0, &self.end_coefficients)
        } else {
            taylor_pass::<N>(tau, &self.coefficients)
        };
        // d^k/dt^k = T^-k d^k/dτ^k
        let mut factor = 1.0;
        for a in acc.iter_mut().skip(1) {
            factor *= self.inverse_duration;
            *a *= factor;
        }
        Jet { coefficients: acc }
    }
}

/// Several components of a flat output planned by (70) with one κ between rest states,
/// $\chi_i(t) = \chi_{I,i} + \Delta_i\, s(\tau)$ with $\Delta_i = \chi_{F,i} - \chi_{I,i}$: the
/// coefficients $a_j$ of (70) "are the same for all trajectories", so the normalised profile s
/// (0 at $t_I$, 1 at $t_I + T$) is evaluated once per time for all the components — its value by
/// one Horner pass, its derivatives up to order 3 in closed form
/// ([`RestToRestProfile::profile_derivatives`]) — and each component costs one multiply-add per
/// derivative.
///
/// In the second half of the motion a value is formed from the goal, $\chi_{F,i} - \Delta_i(1 - s)$
/// (the same number to rounding), so that the goal is met exactly at $t_I + T$ as the start is at
/// $t_I$.
#[derive(Debug, Clone, PartialEq)]
pub struct RestToRestProfile<const D: usize> {
    profile: Polynomial,
    start: [f64; D],
    goal: [f64; D],
    travel: [f64; D],
    midpoint: f64,
    kappa: usize,
    /// $C = (2\kappa + 1)! / (\kappa!)^2$ of $s'(\tau) = C\,\tau^\kappa(1 - \tau)^\kappa$.
    slope_scale: f64,
}

impl<const D: usize> RestToRestProfile<D> {
    /// The profile of (70) from `start` at `start_time` to `goal` at `start_time + duration`, with
    /// derivatives 1..κ vanishing at both ends.
    ///
    /// # Errors
    /// κ above [`MAX_KAPPA`]; a non-finite start time or a non-positive duration.
    pub fn new(
        start_time: f64,
        duration: f64,
        start: [f64; D],
        goal: [f64; D],
        kappa: usize,
    ) -> Result<Self> {
        Ok(RestToRestProfile {
            profile: Polynomial::rest_to_rest(start_time, duration, 0.0, 1.0, kappa)?,
            start,
            goal,
            travel: std::array::from_fn(|i| goal[i] - start[i]),
            midpoint: start_time + 0.5 * duration,
            kappa,
            slope_scale: ((kappa + 1)..=(2 * kappa + 1))
                .map(|v| v as f64)
                .product::<f64>()
                / (1..=kappa).map(|v| v as f64).product::<f64>(),
        })
    }

    /// $s$ and its first three time derivatives at t. The value is the polynomial, by Horner near
    /// the nearer end (below); the derivatives are the closed form behind (70),
    /// $s' = C u^\kappa$ with $u = \tau(1 - \tau)$, $u' = 1 - 2\tau$, $u'' = -2$:
    /// $$s'' = C\kappa u^{\kappa-1}u',\qquad s''' = C\kappa\bigl((\kappa-1)u^{\kappa-2}u'^2 - 2u^{\kappa-1}\bigr),$$
    /// divided by $T^k$ for the k-th time derivative — a handful of products instead of a Horner
    /// pass per order (the tests compare both).
    ///
    /// The value is taken on the second half of the motion from the symmetry
    /// $s(\tau) = 1 - s(1 - \tau)$ of (70) — Horner on the expansion about τ = 1, whose
    /// coefficients are those of s about 0 with alternating signs. τ and 1 − τ are formed without
    /// a division, each from its own end of the motion, so that both vanish exactly at the ends of
    /// the grid.
    #[inline(always)]
    pub fn profile_derivatives(&self, t: f64) -> [f64; 4] {
        let p = &self.profile;
        let inverse = p.inverse_duration;
        // τ and 1 − τ by products with 1/T, each from its own end: both are exactly 0 at the ends
        // of the grid (whose last time is t_I + T, formed as here by `sample_times`), where the
        // derivatives of (70) must vanish and the goal be met exactly
        let tau = (t - p.start_time) * inverse;
        let back = (p.start_time + p.duration - t) * inverse;
        let u = tau * back;
        let du = back - tau;
        let kappa = self.kappa;
        // u^κ, u^(κ−1), u^(κ−2), with 0 for negative powers (their factors vanish)
        let (u0, u1, u2) = match kappa {
            0 => (1.0, 0.0, 0.0),
            1 => (u, 1.0, 0.0),
            _ => {
                let mut power = 1.0;
                for _ in 2..kappa {
                    power *= u;
                }
                (power * u * u, power * u, power)
            }
        };
        let k = kappa as f64;
        let c = self.slope_scale;
        // the value: Horner on the nearer end (the profile has no constant term)
        let value = if tau > 0.5 {
            1.0 - horner(&p.coefficients, back)
        } else {
            horner(&p.coefficients, tau)
        };
        [
            value,
            u0 * c * inverse,
            u1 * (c * k) * du * inverse * inverse,
            (u2 * (k - 1.0) * du * du - u1 * 2.0) * (c * k) * inverse * inverse * inverse,
        ]
    }

    /// The normalised profile s itself (from 0 to 1).
    pub fn profile(&self) -> &Polynomial {
        &self.profile
    }

    /// Every component's value and first N − 1 time derivatives at t: `out[i][k]` $=
    /// \chi_i^{(k)}(t)$, in the components' units per $s^k$.
    #[inline]
    pub fn derivatives<const N: usize>(&self, t: f64) -> [[f64; N]; D] {
        if N <= 4 {
            let s = self.profile_derivatives(t);
            self.derivatives_from_profile(t, &s)
        } else {
            let s: [f64; N] = self.profile.derivatives(t);
            self.derivatives_from_profile(t, &s)
        }
    }

    /// The travels $\Delta_i = \chi_{F,i} - \chi_{I,i}$.
    pub fn travel(&self) -> [f64; D] {
        self.travel
    }

    /// [`RestToRestProfile::derivatives`] from the profile's derivatives at t, already evaluated
    /// (`s[k]` $= s^{(k)}(t)$, at least N of them).
    #[inline(always)]
    pub fn derivatives_from_profile<const N: usize>(&self, t: f64, s: &[f64]) -> [[f64; N]; D] {
        let mut out = [[0.0; N]; D];
        for (i, component) in out.iter_mut().enumerate() {
            for (k, value) in component.iter_mut().enumerate() {
                *value = if k > 0 {
                    s[k] * self.travel[i]
                } else if t > self.midpoint {
                    (1.0 - s[0]) * -self.travel[i] + self.goal[i]
                } else {
                    s[0] * self.travel[i] + self.start[i]
                };
            }
        }
        out
    }

    /// The values and the rates of all components at t (the first two orders of
    /// [`RestToRestProfile::derivatives`]).
    #[inline]
    pub fn at(&self, t: f64) -> ([f64; D], [f64; D]) {
        let d: [[f64; 2]; D] = self.derivatives(t);
        (d.map(|c| c[0]), d.map(|c| c[1]))
    }
}

/// The time derivatives of orders 0–2 of a rate along a rest-to-rest profile,
/// $h(t) = \dot s(t)\, g(s(t))$, where g is given as its jet in s ([`Jet`], coefficients
/// $g, g', g''/2$) and `s` holds $(s, \dot s, \ddot s, \dddot s)$
/// ([`RestToRestProfile::profile_derivatives`]): by the chain rule
/// $$h = \dot s g,\qquad \dot h = \ddot s g + \dot s^2 g',\qquad
///   \ddot h = \dddot s g + 3\dot s\ddot s g' + \dot s^3 g''.$$
/// For a motion $x(t) = X(s(t))$ every velocity-linear quantity, $E(x)\dot x = \dot s\,E(X)X'$ —
/// the angular velocity (10), the rolling rates — is such an h, so its derivatives cost a jet in
/// the one variable s, not in time.
#[inline(always)]
pub fn rate_along_profile(g: &Jet<3>, s: &[f64; 4]) -> [f64; 3] {
    let [g0, g1, g2_half] = g.coefficients;
    let [_, s1, s2, s3] = *s;
    [
        s1 * g0,
        s2 * g0 + s1 * s1 * g1,
        s3 * g0 + s1 * s2 * g1 * 3.0 + s1 * s1 * s1 * g2_half * 2.0,
    ]
}

/// The Taylor coefficients $p^{(k)}(x)/k!$, $k < N$, of $p(x) = \sum_j c_j x^j$ by one pass of
/// Horner's scheme that carries every order (`acc[k]` accumulates $p^{(k)}/k!$; the zero
/// accumulators of the first steps cost a few products, but a branch-free loop is faster).
#[inline(always)]
fn taylor_pass<const N: usize>(x: f64, c: &[f64]) -> [f64; N] {
    let mut acc = [0.0; N];
    for &cj in c.iter().rev() {
        for k in (1..N).rev() {
            acc[k] = acc[k] * x + acc[k - 1];
        }
        if N > 0 {
            acc[0] = acc[0] * x + cj;
        }
    }
    acc
}

/// $\sum_i c_i x^i$ by Horner's scheme.
#[inline(always)]
fn horner(c: &[f64], x: f64) -> f64 {
    match c.split_last() {
        Some((&last, rest)) => rest.iter().rev().fold(last, |acc, &ci| acc * x + ci),
        None => 0.0,
    }
}

fn check_interval(start_time: f64, duration: f64) -> Result<()> {
    if !start_time.is_finite() {
        return Err(Error::field("start time", "must be finite"));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::field(
            "motion.duration",
            format!("must be a finite positive number of seconds (got {duration})"),
        ));
    }
    Ok(())
}

/// The sample grid of a plan: `samples` equally spaced times from `start_time` to
/// `start_time + duration`, both included.
pub fn sample_times(start_time: f64, duration: f64, samples: usize) -> Vec<f64> {
    let last = (samples.max(2) - 1) as f64;
    (0..samples)
        .map(|k| start_time + duration * (k as f64 / last))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn coefficients_solve_the_conditions_of_70() {
        for kappa in 0..=MAX_KAPPA {
            let a = rest_to_rest_coefficients(kappa).unwrap();
            // exact check in integers: s^(k)(1) = Σ_j a_j (κ+1+j)!/(κ+1+j−k)! = δ_k0
            for k in 0..=kappa {
                let sum: i128 = a
                    .iter()
                    .enumerate()
                    .map(|(j, aj)| *aj as i128 * falling_factorial(kappa + 1 + j, k) as i128)
                    .sum();
                assert_eq!(sum, i128::from(k == 0), "κ={kappa} k={k}");
            }
            // and against an LU solution of the same linear system
            let n = kappa + 1;
            let matrix = DMatrix::from_fn(n, n, |k, j| falling_factorial(kappa + 1 + j, k));
            let mut rhs = DVector::<f64>::zeros(n);
            rhs[0] = 1.0;
            let solved = matrix.lu().solve(&rhs).unwrap();
            for (aj, sj) in a.iter().zip(solved.iter()) {
                assert_relative_eq!(*aj, *sj, max_relative = 1e-6); // LU loses ~cond(A)·ε
            }
        }
        // κ = 4, the case of Figure 8 (seed 003, Example 5): 126 τ⁵ − 420 τ⁶ + 540 τ⁷ − 315 τ⁸ + 70 τ⁹.
        assert_eq!(
            rest_to_rest_coefficients(4).unwrap(),
            vec![126.0, -420.0, 540.0, -315.0, 70.0]
        );
    }

    #[test]
    fn rest_to_rest_meets_its_boundary_conditions() {
        for kappa in 0..=8 {
            let p = Polynomial::rest_to_rest(0.5, 2.0, -1.0, 3.0, kappa).unwrap();
            assert_relative_eq!(p.value(0.5), -1.0, epsilon = 1e-12);
            assert_relative_eq!(p.value(2.5), 3.0, epsilon = 1e-12);
            assert_eq!(p.value(0.5), -1.0);
            assert_eq!(p.value(2.5), 3.0);
            for k in 1..=kappa {
                assert_eq!(p.derivative(0.5, k), 0.0, "κ={kappa} k={k}");
                assert_eq!(p.derivative(2.5, k), 0.0, "κ={kappa} k={k}");
            }
            // both expansions describe one polynomial: compare them across the interval
            for i in 0..=20 {
                let tau = i as f64 / 20.0;
                for k in 0..=2 * kappa + 1 {
                    let near_start: f64 = eval(p.coefficients(), tau, k);
                    let near_end: f64 = eval(p.end_coefficients(), tau - 1.0, k);
                    // rounding bound of the two evaluations: the sum of the magnitudes of the terms
                    let size =
                        bound(p.coefficients(), tau, k) + bound(p.end_coefficients(), tau - 1.0, k);
                    assert!(
                        (near_start - near_end).abs() <= 1e-14 * size,
                        "κ={kappa} k={k} τ={tau}"
                    );
                }
            }
            // the first non-vanishing derivative really is non-zero
            assert!(p.derivative(0.5, kappa + 1).abs() > 1e-3);
        }
    }

    fn eval(c: &[f64], x: f64, order: usize) -> f64 {
        (order..c.len())
            .map(|j| c[j] * falling_factorial(j, order) * x.powi((j - order) as i32))
            .sum()
    }

    fn bound(c: &[f64], x: f64, order: usize) -> f64 {
        (order..c.len())
            .map(|j| (c[j] * falling_factorial(j, order) * x.powi((j - order) as i32)).abs())
            .sum()
    }

    /// At the last sample time of a plan starting at 0 the rest-to-rest derivatives vanish exactly
    /// and the goal is met exactly, whatever the duration — also for durations T whose computed
    /// reciprocal gives T·(1/T) = 1 − 2⁻⁵³ (49, 1.9, 0.09, 1.27, 2.49), which a τ formed as a
    /// product with 1/T would miss.
    #[test]
    fn rest_to_rest_ends_exactly_at_the_last_sample() {
        for duration in [49.0, 1.9, 0.09, 1.27, 2.49, 10.0, 4.0] {
            let last = *sample_times(0.0, duration, 1001).last().unwrap();
            for kappa in [1, 2, 4] {
                let profile =
                    RestToRestProfile::new(0.0, duration, [0.3, -2.0], [1.7, 5.0], kappa).unwrap();
                let s = profile.profile_derivatives(last);
                assert_eq!(s[0], 1.0, "T = {duration}, κ = {kappa}");
                for (k, derivative) in s.iter().enumerate().skip(1).take(kappa.min(3)) {
                    assert_eq!(*derivative, 0.0, "T = {duration}, κ = {kappa}, order {k}");
                }
                let d: [[f64; 4]; 2] = profile.derivatives(last);
                assert_eq!(
                    [d[0][0], d[1][0]],
                    [1.7, 5.0],
                    "T = {duration}, κ = {kappa}"
                );
                let polynomial = Polynomial::rest_to_rest(0.0, duration, 0.3, 1.7, kappa).unwrap();
                let jet = polynomial.taylor::<4>(last);
                assert_eq!(jet.coefficients[0], 1.7, "T = {duration}, κ = {kappa}");
                for k in 1..=kappa.min(3) {
                    assert_eq!(
                        jet.coefficients[k], 0.0,
                        "T = {duration}, κ = {kappa}, order {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn hermite_meets_arbitrary_conditions() {
        let start = [1.0, -2.0, 0.5, 3.0];
        let end = [4.0, 1.0, -1.0, 0.25];
        let p = Polynomial::hermite(1.0, 1.5, &start, &end).unwrap();
        assert_eq!(p.degree(), 7);
        for k in 0..4 {
            assert_relative_eq!(p.derivative(1.0, k), start[k], epsilon = 1e-11);
            assert_relative_eq!(p.derivative(2.5, k), end[k], epsilon = 1e-12);
        }
        for i in 0..=10 {
            let tau = i as f64 / 10.0;
            for k in 0..8 {
                let a = eval(p.coefficients(), tau, k);
                let b = eval(p.end_coefficients(), tau - 1.0, k);
                assert!(
                    (a - b).abs() < 1e-9 * (1.0 + a.abs()),
                    "k={k} τ={tau}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn derivatives_agree_with_single_evaluation_and_finite_differences() {
        let p = Polynomial::rest_to_rest(0.0, 1.3, 0.2, 1.7, 4).unwrap();
        let t = 0.41;
        let d: [f64; 4] = p.derivatives(t);
        for (k, dk) in d.iter().enumerate() {
            assert_relative_eq!(*dk, p.derivative(t, k), max_relative = 1e-13);
        }
        let h = 1e-5;
        let fd = (p.value(t + h) - p.value(t - h)) / (2.0 * h);
        assert_relative_eq!(d[1], fd, max_relative = 1e-8);
    }

    #[test]
    fn profile_closed_form_derivatives_match_horner() {
        for kappa in 0..=MAX_KAPPA {
            let profile = RestToRestProfile::new(0.5, 2.5, [0.3], [-1.2], kappa).unwrap();
            let p = profile.profile();
            for i in 0..=40 {
                let t = 0.5 + 2.5 * i as f64 / 40.0;
                let closed = profile.profile_derivatives(t);
                let horner: [f64; 4] = p.derivatives(t);
                for k in 0..4 {
                    let scale = (0..4).map(|j| horner[j].abs()).fold(1.0, f64::max);
                    assert!(
                        (closed[k] - horner[k]).abs() <= 1e-12 * scale,
                        "κ = {kappa}, t = {t}, order {k}: {} vs {}",
                        closed[k],
                        horner[k]
                    );
                }
                let d: [[f64; 3]; 1] = profile.derivatives(t);
                // (τ is a product with 1/T here and a quotient in `Polynomial`: an ulp apart, the
                // two Horner passes of degree up to 23 round differently, as above)
                assert!((d[0][0] - (0.3 - 1.5 * horner[0])).abs() < 1e-12);
                assert_eq!(d[0][1], -1.5 * closed[1]);
            }
            // the ends are met exactly
            let [[start]] = profile.derivatives::<1>(0.5);
            let [[goal]] = profile.derivatives::<1>(3.0);
            assert_eq!((start, goal), (0.3, -1.2));
        }
    }

    #[test]
    fn rates_along_a_profile_follow_the_chain_rule() {
        // h(t) = ṡ g(s) with g(s) = sin(2 s): compare with the jet of h in time
        let profile = RestToRestProfile::new(0.0, 1.7, [0.0], [1.0], 3).unwrap();
        let t = 0.61;
        let s = profile.profile_derivatives(t);
        let (sin, _) = Jet::<3>::from_derivatives(&[2.0 * s[0], 2.0, 0.0]).sin_cos();
        let h = rate_along_profile(&sin, &s);
        let time = Jet::<4>::from_derivatives(&s);
        let (sin_t, _) = (time * 2.0).sin_cos();
        let reference = (sin_t * time.derivative()).derivatives();
        for k in 0..3 {
            assert!((h[k] - reference[k]).abs() < 1e-12 * reference[k].abs().max(1.0));
        }
    }

    #[test]
    fn bad_intervals_and_kappa_are_refused() {
        assert!(Polynomial::rest_to_rest(0.0, 0.0, 0.0, 1.0, 2).is_err());
        assert!(Polynomial::rest_to_rest(0.0, f64::NAN, 0.0, 1.0, 2).is_err());
        assert!(Polynomial::rest_to_rest(0.0, 1.0, 0.0, 1.0, MAX_KAPPA + 1).is_err());
        assert!(Polynomial::hermite(0.0, 1.0, &[0.0], &[0.0, 1.0]).is_err());
    }
}
