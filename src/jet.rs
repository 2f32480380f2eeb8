//! Truncated Taylor series ("jets") for exact derivatives of long formula chains.
//!
//! The idea: some flat outputs reach the state and the inputs only through several nested time
//! derivatives — the three-input sphere on a plane (Proposition 3 of seed 003) needs the fourth
//! derivative of its flat output to produce the inputs. Writing those derivatives out by hand is
//! error prone; instead every quantity is carried as its Taylor expansion about the sample time,
//! $$f(t + h) = \sum_{k=0}^{N-1} c_k h^k + O(h^N),\qquad c_k = \frac{f^{(k)}(t)}{k!},$$
//! and the arithmetic below propagates the coefficients exactly (Cauchy products, the division
//! recurrence, and the sine–cosine recurrence). A time derivative shifts the coefficients, so after
//! $j$ derivatives only the first $N - j$ coefficients are meaningful; the callers size $N$ for
//! that. This is forward-mode automatic differentiation, not finite differences: the result is
//! exact up to rounding. A [`Jet`] is `Copy` and fixed-size; nothing allocates.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A truncated Taylor series: `coefficients[k]` $= f^{(k)}(t)/k!$ for $k < N$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet<const N: usize> {
    /// The Taylor coefficients $c_k = f^{(k)}(t)/k!$.
    pub coefficients: [f64; N],
}

impl<const N: usize> Jet<N> {
    /// The jet of a constant.
    #[inline(always)]
    pub fn constant(value: f64) -> Self {
        let mut coefficients = [0.0; N];
        if N > 0 {
            coefficients[0] = value;
        }
        Jet { coefficients }
    }

    /// The jet of a function from its value and derivatives $(f, \dot f, \ddot f, \dots)$.
    #[inline(always)]
    pub fn from_derivatives(derivatives: &[f64; N]) -> Self {
        let mut coefficients = [0.0; N];
        let mut factorial = 1.0;
        for (k, (c, d)) in coefficients.iter_mut().zip(derivatives).enumerate() {
            if k > 0 {
                factorial *= k as f64;
            }
            *c = *d / factorial;
        }
        Jet { coefficients }
    }

    /// The value and derivatives $(f, \dot f, \ddot f, \dots)$ of the jet.
    #[inline(always)]
    pub fn derivatives(&self) -> [f64; N] {
        let mut out = [0.0; N];
        let mut factorial = 1.0;
        for (k, (o, c)) in out.iter_mut().zip(&self.coefficients).enumerate() {
            if k > 0 {
                factorial *= k as f64;
            }
            *o = *c * factorial;
        }
        out
    }

    /// The first M coefficients (M ≤ N): the same series truncated at order M − 1. Every jet
    /// operation computes coefficient k from coefficients 0..=k only, so a chain evaluated on
    /// truncated jets gives bit for bit the low-order coefficients of the full chain, at a fraction
    /// of the cost (the products are O(M²)).
    ///
    /// # Panics
    /// If M > N.
    #[inline(always)]
    pub fn truncate<const M: usize>(&self) -> Jet<M> {
        assert!(M <= N, "cannot truncate a jet of {N} coefficients to {M}");
        Jet {
            coefficients: std::array::from_fn(|k| self.coefficients[k]),
        }
    }

    /// The value $f(t)$.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.coefficients[0]
    }

    /// The time derivative: $c'_k = (k + 1) c_{k+1}$; the last coefficient becomes 0 (it is unknown).
    #[inline(always)]
    pub fn derivative(&self) -> Self {
        let mut coefficients = [0.0; N];
        for (k, c) in coefficients
            .iter_mut()
            .enumerate()
            .take(N.saturating_sub(1))
        {
            *c = self.coefficients[k + 1] * (k + 1) as f64;
        }
        Jet { coefficients }
    }

    /// The reciprocal $r = 1/b$ by $r_0 = 1/b_0$, $r_k = -r_0 \sum_{j=1}^k b_j r_{k-j}$ (one
    /// division), for several quotients with one denominator; a zero $b_0$ gives non-finite
    /// coefficients.
    #[inline(always)]
    pub fn recip(&self) -> Self {
        let mut r = [0.0; N];
        if N == 0 {
            return Jet { coefficients: r };
        }
        let inverse = 1.0 / self.coefficients[0];
        r[0] = inverse;
        for k in 1..N {
            let mut v = 0.0;
            for j in 1..=k {
                v -= self.coefficients[j] * r[k - j];
            }
            r[k] = v * inverse;
        }
        Jet { coefficients: r }
    }

    /// The jet of $F(t) = F_0 + \int f\,dt$ truncated at order N − 1, from this jet of f:
    /// $C_0 = F_0$, $C_{k+1} = c_k / (k + 1)$ (the last coefficient of f is dropped).
    #[inline(always)]
    pub fn antiderivative(&self, value: f64) -> Self {
        let mut coefficients = [0.0; N];
        if N > 0 {
            coefficients[0] = value;
        }
        for (k, c) in coefficients.iter_mut().enumerate().skip(1) {
            *c = self.coefficients[k - 1] / k as f64;
        }
        Jet { coefficients }
    }

    /// [`Jet::sin_cos`] with the sine and cosine of the value given (already evaluated, e.g. by
    /// [`f64::sin_cos`] or from an anchor that follows the value along a plan).
    #[inline(always)]
    pub fn sin_cos_with(&self, (sin, cos): (f64, f64)) -> (Self, Self) {
        let mut s = [0.0; N];
        let mut c = [0.0; N];
        if N == 0 {
            return (Jet { coefficients: s }, Jet { coefficients: c });
        }
        (s[0], c[0]) = (sin, cos);
        for k in 1..N {
            let mut sk = 0.0;
            let mut ck = 0.0;
            for j in 1..=k {
                let w = self.coefficients[j] * j as f64;
                sk += w * c[k - j];
                ck -= w * s[k - j];
            }
            let inverse = 1.0 / k as f64; // a constant once the loop is unrolled
            s[k] = sk * inverse;
            c[k] = ck * inverse;
        }
        (Jet { coefficients: s }, Jet { coefficients: c })
    }

    /// $(\sin f, \cos f)$ by the recurrences
    /// $s_k = \frac1k\sum_{j=1}^k j f_j c_{k-j}$, $c_k = -\frac1k\sum_{j=1}^k j f_j s_{k-j}$, from
    /// the value's sine and cosine by [`f64::sin_cos`].
    #[inline(always)]
    pub fn sin_cos(&self) -> (Self, Self) {
        self.sin_cos_with(self.coefficients[0].sin_cos())
    }
}

impl<const N: usize> From<f64> for Jet<N> {
    /// The jet of a constant ([`Jet::constant`]).
    #[inline(always)]
    fn from(value: f64) -> Self {
        Jet::constant(value)
    }
}

impl<const N: usize> Add for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, other: Self) -> Self {
        for (a, b) in self.coefficients.iter_mut().zip(other.coefficients) {
            *a += b;
        }
        self
    }
}

impl<const N: usize> Sub for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, other: Self) -> Self {
        for (a, b) in self.coefficients.iter_mut().zip(other.coefficients) {
            *a -= b;
        }
        self
    }
}

impl<const N: usize> Neg for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        for a in self.coefficients.iter_mut() {
            *a = -*a;
        }
        self
    }
}

impl<const N: usize> Mul for Jet<N> {
    type Output = Self;
    /// The Cauchy product, truncated at order N − 1.
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        let mut coefficients = [0.0; N];
        for (k, c) in coefficients.iter_mut().enumerate() {
            for j in 0..=k {
                *c += self.coefficients[j] * other.coefficients[k - j];
            }
        }
        Jet { coefficients }
    }
}

impl<const N: usize> Mul<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, factor: f64) -> Self {
        for a in self.coefficients.iter_mut() {
            *a *= factor;
        }
        self
    }
}

impl<const N: usize> Div for Jet<N> {
    type Output = Self;
    /// The quotient $q = a / b$ by $q_k = (a_k - \sum_{j=1}^k b_j q_{k-j}) / b_0$: one division,
    /// $1/b_0$, then products with it ($v \cdot (1/b_0)$ is within an ulp or two of $v / b_0$);
    /// a zero or subnormal $b_0$ gives non-finite coefficients (the callers check their
    /// denominators first).
    #[inline(always)]
    fn div(self, other: Self) -> Self {
        let mut q = [0.0; N];
        let inverse = 1.0 / other.coefficients[0];
        for k in 0..N {
            let mut v = self.coefficients[k];
            for j in 1..=k {
                v -= other.coefficients[j] * q[k - j];
            }
            q[k] = v * inverse;
        }
        Jet { coefficients: q }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jets_reproduce_known_derivatives() {
        // f(t) = sin(t²) / (1 + t) at t = 0.7, derivatives by hand-expanded closed forms checked
        // against the composition of the jet rules.
        let t = 0.7;
        let time = Jet::<5>::from_derivatives(&[t, 1.0, 0.0, 0.0, 0.0]);
        let (s, _) = (time * time).sin_cos();
        let f = s / (time + Jet::constant(1.0));
        let d = f.derivatives();
        // reference: Taylor coefficients by a high-order polynomial fit of the exact function is
        // avoided; use the identity f (1 + t) = sin(t²) differentiated once:
        // f' (1 + t) + f = 2 t cos(t²).
        assert!((d[0] - (t * t).sin() / (1.0 + t)).abs() < 1e-15);
        assert!((d[1] * (1.0 + t) + d[0] - 2.0 * t * (t * t).cos()).abs() < 1e-14);
        // second derivative: f'' (1 + t) + 2 f' = 2 cos(t²) − 4 t² sin(t²)
        let rhs = 2.0 * (t * t).cos() - 4.0 * t * t * (t * t).sin();
        assert!((d[2] * (1.0 + t) + 2.0 * d[1] - rhs).abs() < 1e-13);
        // derivative() of the jet is the jet of the derivative (lower orders)
        let fd = f.derivative().derivatives();
        for k in 0..4 {
            assert!((fd[k] - d[k + 1]).abs() < 1e-12);
        }
    }

    /// 1/b by `recip` is the jet of 1/(1 + t)² at t = 0.3, $(-1)^k (k+1)/(1.3)^{k+2}$, and its
    /// product with b is the jet of 1; a/b by `recip` agrees with the quotient.
    #[test]
    fn reciprocal_is_the_jet_of_one_over_b() {
        let t = 0.3;
        let time = Jet::<5>::from_derivatives(&[t, 1.0, 0.0, 0.0, 0.0]);
        let one_plus = time + Jet::constant(1.0);
        let b = one_plus * one_plus;
        let r = b.recip();
        for k in 0..5 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let exact = sign * (k + 1) as f64 / (1.0 + t).powi(k as i32 + 2);
            assert!(
                (r.coefficients[k] - exact).abs() < 1e-14 * exact.abs(),
                "order {k}: {} vs {exact}",
                r.coefficients[k]
            );
        }
        let unit = r * b;
        assert!((unit.coefficients[0] - 1.0).abs() < 1e-15);
        for k in 1..5 {
            assert!(unit.coefficients[k].abs() < 1e-14, "order {k}");
        }
        let (a, _) = time.sin_cos();
        let (by_recip, quotient) = (a * r, a / b);
        for k in 0..5 {
            assert!((by_recip.coefficients[k] - quotient.coefficients[k]).abs() < 1e-14);
        }
    }

    #[test]
    fn truncated_chains_match_the_full_chain_bit_for_bit() {
        let t = Jet::<6>::from_derivatives(&[0.4, 1.3, -0.7, 2.0, 0.1, -3.0]);
        let full = {
            let (s, c) = t.sin_cos();
            (s * t.derivative() + c) / (t * t + Jet::constant(2.0))
        };
        let short = {
            let t3 = t.truncate::<3>();
            let (s, c) = t3.sin_cos();
            (s * t.derivative().truncate::<3>() + c) / (t3 * t3 + Jet::constant(2.0))
        };
        assert_eq!(short.coefficients, full.truncate::<3>().coefficients);
    }

    #[test]
    fn antiderivative_inverts_the_derivative() {
        let f = Jet::<4>::from_derivatives(&[0.4, 1.3, -0.7, 2.0]);
        let integral = f.antiderivative(-2.5);
        assert_eq!(integral.value(), -2.5);
        let back = integral.derivative();
        for k in 0..3 {
            assert!((back.coefficients[k] - f.coefficients[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn sin_cos_of_a_line_is_exact() {
        let x = Jet::<6>::from_derivatives(&[0.3, 2.0, 0.0, 0.0, 0.0, 0.0]);
        let (s, c) = x.sin_cos();
        let (ds, dc) = (s.derivatives(), c.derivatives());
        for k in 0..6 {
            let phase = 0.3 + k as f64 * std::f64::consts::FRAC_PI_2;
            let scale = 2f64.powi(k as i32);
            assert!((ds[k] - scale * phase.sin()).abs() < 1e-13, "sin order {k}");
            assert!((dc[k] - scale * phase.cos()).abs() < 1e-13, "cos order {k}");
        }
    }
}
