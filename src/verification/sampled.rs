//! Exported columns as functions of time between the samples, for the checks that integrate.
//!
//! The re-integration checks integrate a structure's kinematics with the inputs *as exported*: a
//! plan read back from disk has only its samples, so the inputs between two samples come from
//! interpolating the columns, never from the planner. A column `x` is interpolated with every
//! derivative column the plan exports for it:
//!
//! | exported                  | primary interpolant        | secondary (error estimate)   |
//! | ------------------------- | -------------------------- | ---------------------------- |
//! | `x`, `x_dot`, `x_ddot`    | quintic Hermite, O(h⁶)     | cubic Hermite, O(h⁴)         |
//! | `x`, `x_dot`              | cubic Hermite, O(h⁴)       | four-point Lagrange, O(h⁴)   |
//! | `x`                       | six-point Lagrange, O(h⁶)  | linear, O(h²)                |
//!
//! [`reintegrate`] integrates the kinematics over every sample interval from the exported state,
//! once with each interpolant; the difference of the two solutions, plus the integral of the
//! difference of the two right-hand sides, bounds the interpolation error of the primary one (it
//! is dominated by the secondary's error), and the checks allow it on top of their tolerance
//! ([`super::Residual::record_allowed`]). On a fine grid that allowance is far below the tolerance; on
//! a coarse grid it says how much the grid can resolve, and a wrong column (a flipped sign, a rate
//! off by a percent) still fails wherever the grid resolves the motion.
//!
//! Time is measured from the first sample, $\tau = t - t_0$, so that the checks do not depend on
//! the start time: a plan at $t_0 = 1.7\cdot 10^9$ s (a Unix time) is checked as the same plan at 0.

use super::Table;
use crate::integrate::{integrate, OdeSettings};
use crate::schema::Column;
use crate::{Error, Result};
use nalgebra::SVector;

/// The sample times of a plan measured from its first sample, $\tau_k = t_k - t_0$ (s).
#[derive(Debug, Clone)]
pub struct LocalTimes {
    /// The first sample time $t_0$ (s).
    pub start: f64,
    /// $\tau_k = t_k - t_0$ (s), strictly increasing.
    pub tau: Vec<f64>,
    /// The interval found last: the integrations ask for times in one interval many times over, so
    /// the search starts there.
    hint: std::cell::Cell<usize>,
    /// The Lagrange basis evaluated last for each window size (2, 4, 6 points): the signals of a
    /// right-hand side are evaluated at the same time, and share it.
    basis: std::cell::RefCell<[Option<LagrangeBasis>; 3]>,
}

/// The Lagrange basis of one window at one time: the first sample of the window, and the values
/// and slopes of the basis polynomials.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LagrangeBasis {
    tau_bits: u64,
    interval: usize,
    first: usize,
    weights: [f64; 6],
    slopes: [f64; 6],
}

impl LocalTimes {
    /// The local times of a table's `t` column.
    ///
    /// # Errors
    /// [`Error::Column`] when the column is missing, empty, not finite or not strictly increasing.
    pub fn of(table: &Table) -> Result<Self> {
        let times = table.column("t").ok_or_else(|| Error::Column {
            column: "t".into(),
            reason: "is missing: every plan has the sample times as its first column".into(),
        })?;
        let Some(&start) = times.first() else {
            return Err(Error::Column {
                column: "t".into(),
                reason: "has no samples".into(),
            });
        };
        let tau: Vec<f64> = times.iter().map(|t| t - start).collect();
        for (k, pair) in tau.windows(2).enumerate() {
            if pair[1].partial_cmp(&pair[0]) != Some(std::cmp::Ordering::Greater)
                || !pair[1].is_finite()
            {
                return Err(Error::Column {
                    column: "t".into(),
                    reason: format!(
                        "is not finite and strictly increasing at row {} (t = {:e} s after {:e} s)",
                        k + 2,
                        times[k + 1],
                        times[k]
                    ),
                });
            }
        }
        if !start.is_finite() {
            return Err(Error::Column {
                column: "t".into(),
                reason: "starts at a time that is not finite".into(),
            });
        }
        Ok(LocalTimes {
            start,
            tau,
            hint: std::cell::Cell::new(0),
            basis: std::cell::RefCell::new([None; 3]),
        })
    }

    /// The index k of the interval $[\tau_k, \tau_{k+1}]$ that holds `tau` (clamped to the grid).
    fn interval(&self, tau: f64) -> usize {
        let n = self.tau.len();
        if n < 2 {
            return 0;
        }
        let k = self.hint.get();
        // the hinted interval, as `partition_point` would choose it (a grid point belongs to the
        // interval it starts, the last one to the last interval)
        if k + 1 < n
            && self.tau[k] <= tau
            && (tau < self.tau[k + 1] || (k + 2 == n && tau <= self.tau[k + 1]))
        {
            return k;
        }
        let k = self.tau.partition_point(|&s| s <= tau).clamp(1, n - 1) - 1;
        self.hint.set(k);
        k
    }
}

/// Which of the two interpolants of a [`Signal`] to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolant {
    /// The most accurate one the exported columns allow.
    Primary,
    /// One of lower order, whose difference to the primary estimates the interpolation error.
    Secondary,
}

/// One exported column with the derivative columns the plan has for it, as a function of the local
/// time.
#[derive(Debug, Clone)]
pub struct Signal {
    values: Vec<f64>,
    first: Option<Vec<f64>>,
    second: Option<Vec<f64>>,
}

impl Signal {
    /// The column `name` of a table, with `name_dot` and `name_ddot` where the table has them
    /// (a `name_ddot` without `name_dot` is not used).
    ///
    /// # Errors
    /// [`Error::Column`] when the table has no column `name`.
    pub fn of(table: &Table, name: &str) -> Result<Self> {
        let values = table.column(name).ok_or_else(|| Error::Column {
            column: name.to_string(),
            reason: "is missing".into(),
        })?;
        let first = table.column(&format!("{name}_dot"));
        let second = first
            .as_ref()
            .and_then(|_| table.column(&format!("{name}_ddot")));
        Ok(Signal {
            values,
            first,
            second,
        })
    }

    /// The column `value` of a table with its rate and acceleration columns where the table has
    /// them (handles of the structure's [`crate::schema::Schema`]; an acceleration without a rate
    /// is not used).
    pub fn from_columns(
        table: &Table,
        value: Column,
        rate: Option<Column>,
        acceleration: Option<Column>,
    ) -> Self {
        Self::from_samples(
            table.values(value),
            rate.map(|c| table.values(c)),
            acceleration.map(|c| table.values(c)),
        )
    }

    /// A signal from its samples and, where known, those of its first and second derivatives (a
    /// second derivative without a first is not used).
    pub fn from_samples(
        values: Vec<f64>,
        first: Option<Vec<f64>>,
        second: Option<Vec<f64>>,
    ) -> Self {
        let second = first.as_ref().and(second);
        Signal {
            values,
            first,
            second,
        }
    }

    /// The signal's value and first derivative (per second) at local time `tau`, by the chosen
    /// interpolant.
    pub fn at(&self, grid: &LocalTimes, interpolant: Interpolant, tau: f64) -> [f64; 2] {
        let n = self.values.len();
        if n < 2 {
            return [self.values.first().copied().unwrap_or(f64::NAN), 0.0];
        }
        let k = grid.interval(tau);
        let h = grid.tau[k + 1] - grid.tau[k];
        let s = (tau - grid.tau[k]) / h;
        match (interpolant, &self.first, &self.second) {
            (Interpolant::Primary, Some(d1), Some(d2)) => {
                quintic_hermite(s, h, self.ends(k), ends(d1, k), ends(d2, k))
            }
            (Interpolant::Primary, Some(d1), None)
            | (Interpolant::Secondary, Some(d1), Some(_)) => {
                cubic_hermite(s, h, self.ends(k), ends(d1, k))
            }
            (Interpolant::Secondary, Some(_), None) => lagrange(grid, &self.values, k, 4, tau),
            (Interpolant::Primary, None, _) => lagrange(grid, &self.values, k, 6, tau),
            (Interpolant::Secondary, _, _) => lagrange(grid, &self.values, k, 2, tau),
        }
    }

    fn ends(&self, k: usize) -> [f64; 2] {
        ends(&self.values, k)
    }
}

fn ends(values: &[f64], k: usize) -> [f64; 2] {
    [values[k], values[k + 1]]
}

/// Quintic Hermite interpolation on $[\tau_k, \tau_k + h]$ at $s = (\tau - \tau_k)/h$ from the
/// values, first and second derivatives at both ends: value and derivative.
fn quintic_hermite(s: f64, h: f64, p: [f64; 2], v: [f64; 2], a: [f64; 2]) -> [f64; 2] {
    let (s2, s3) = (s * s, s * s * s);
    let (s4, s5) = (s3 * s, s3 * s2);
    let basis = [
        1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
        s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5,
        0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5,
        0.5 * s3 - s4 + 0.5 * s5,
        -4.0 * s3 + 7.0 * s4 - 3.0 * s5,
        10.0 * s3 - 15.0 * s4 + 6.0 * s5,
    ];
    let slope = [
        -30.0 * s2 + 60.0 * s3 - 30.0 * s4,
        1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
        s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4,
        1.5 * s2 - 4.0 * s3 + 2.5 * s4,
        -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
        30.0 * s2 - 60.0 * s3 + 30.0 * s4,
    ];
    let data = [p[0], h * v[0], h * h * a[0], h * h * a[1], h * v[1], p[1]];
    let dot = |w: &[f64; 6]| w.iter().zip(&data).map(|(w, d)| w * d).sum::<f64>();
    [dot(&basis), dot(&slope) / h]
}

/// Cubic Hermite interpolation from the values and first derivatives at both ends.
fn cubic_hermite(s: f64, h: f64, p: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    let (s2, s3) = (s * s, s * s * s);
    let basis = [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ];
    let slope = [
        6.0 * s2 - 6.0 * s,
        3.0 * s2 - 4.0 * s + 1.0,
        -6.0 * s2 + 6.0 * s,
        3.0 * s2 - 2.0 * s,
    ];
    let data = [p[0], h * v[0], p[1], h * v[1]];
    let dot = |w: &[f64; 4]| w.iter().zip(&data).map(|(w, d)| w * d).sum::<f64>();
    [dot(&basis), dot(&slope) / h]
}

/// Lagrange interpolation through `points` (at most six) samples around the interval k (as centred as the grid
/// allows): value and derivative at `tau`. Nodes are taken relative to $\tau_k$.
fn lagrange(grid: &LocalTimes, values: &[f64], k: usize, points: usize, tau: f64) -> [f64; 2] {
    let n = values.len().min(grid.tau.len());
    let points = points.min(n).min(6);
    let slot = (points / 2).saturating_sub(1).min(2);
    let cached = grid.basis.borrow()[slot]
        .filter(|b| b.tau_bits == tau.to_bits() && b.interval == k && points == [2, 4, 6][slot]);
    let basis = cached.unwrap_or_else(|| {
        let basis = lagrange_basis(&grid.tau, n, k, points, tau);
        if points == [2, 4, 6][slot] {
            grid.basis.borrow_mut()[slot] = Some(basis);
        }
        basis
    });
    let window = &values[basis.first..basis.first + points];
    let value = window.iter().zip(&basis.weights).map(|(y, w)| y * w).sum();
    let slope = window.iter().zip(&basis.slopes).map(|(y, w)| y * w).sum();
    [value, slope]
}

/// The values and slopes at `tau` of the Lagrange basis through `points` samples around interval
/// k of a grid of `n` samples.
fn lagrange_basis(grid: &[f64], n: usize, k: usize, points: usize, tau: f64) -> LagrangeBasis {
    let first = (k + 1).saturating_sub(points / 2).min(n - points);
    let origin = grid[k];
    let mut x = [0.0; 6];
    for (slot, g) in x.iter_mut().zip(&grid[first..first + points]) {
        *slot = g - origin;
    }
    let at = tau - origin;
    let mut basis = LagrangeBasis {
        tau_bits: tau.to_bits(),
        interval: k,
        first,
        weights: [0.0; 6],
        slopes: [0.0; 6],
    };
    for j in 0..points {
        let mut weight = 1.0;
        let mut weight_slope = 0.0;
        for i in (0..points).filter(|&i| i != j) {
            let factor = (at - x[i]) / (x[j] - x[i]);
            weight_slope = weight_slope * factor + weight / (x[j] - x[i]);
            weight *= factor;
        }
        basis.weights[j] = weight;
        basis.slopes[j] = weight_slope;
    }
    basis
}

/// The kinematics of a structure integrated over each sample interval from the exported state.
#[derive(Debug, Clone)]
pub struct Reintegrated<const N: usize> {
    /// At sample k ≥ 1, the state integrated with the [`Interpolant::Primary`] inputs over
    /// $[\tau_{k-1}, \tau_k]$ from the exported state at sample k − 1; at sample 0 the exported
    /// state itself.
    pub states: Vec<SVector<f64, N>>,
    /// The allowance for the interpolation of the inputs over the same interval, per component:
    /// $|x_{\text{primary}} - x_{\text{secondary}}|$ plus the integral of
    /// $|f(\text{primary inputs}) - f(\text{secondary inputs})|$ along the interval (which cannot
    /// cancel, so it bounds the effect of the input interpolation to first order even where the
    /// grid barely resolves the inputs).
    pub spread: Vec<SVector<f64, N>>,
    /// The running sum of the defects $x_k - x^{\text{exported}}_k$ up to sample k: the drift of
    /// the whole plan from its kinematics to first order (a defect too small to see on one interval
    /// adds up over the plan), with [`Reintegrated::drift_spread`] its allowance.
    pub drift: Vec<SVector<f64, N>>,
    /// The running sum of [`Reintegrated::spread`].
    pub drift_spread: Vec<SVector<f64, N>>,
}

/// Integrates $\dot x = f(\text{interpolant}, \tau, x)$ over every sample interval
/// $[\tau_{k-1}, \tau_k]$ from the exported state `exported[k − 1]`, once with the primary and once
/// with the secondary interpolant of the exported inputs, by the adaptive Runge–Kutta method of
/// [`crate::integrate`] (DOP853, relative tolerance $10^{-13}$, absolute $10^{-15}$ of `scale`, the
/// size of the state). Each interval starts again from the exported state, so the comparison with
/// `exported[k]` measures the defect of the plan over that interval alone: an under-resolved burst
/// of motion does not hide the rest of the plan, and a wrong input or state column shows where it
/// is wrong.
///
/// # Errors
/// [`Error::Integration`] (with the time of the plan, $t_0 + \tau$) when an integration fails.
pub fn reintegrate<const N: usize>(
    grid: &LocalTimes,
    exported: &[SVector<f64, N>],
    scale: f64,
    mut rhs: impl FnMut(Interpolant, f64, &SVector<f64, N>) -> SVector<f64, N>,
) -> Result<Reintegrated<N>> {
    reintegrate_with(
        grid,
        exported,
        scale,
        |evaluation, tau, x| match evaluation {
            Evaluation::Rate(interpolant) => rhs(interpolant, tau, x),
            Evaluation::Allowance => {
                (rhs(Interpolant::Primary, tau, x) - rhs(Interpolant::Secondary, tau, x)).abs()
            }
        },
    )
}

/// [`reintegrate`] for kinematics $\dot x = f(u, \tau, x)$ driven by `M` exported input signals
/// $u_j$ (interpolated here, [`Signal::at`]), with an allowance that cannot cancel between the
/// inputs: along each interval it integrates $\sum_j |f(u^{(j)}) - f(u)|$, where $u$ are the
/// primary interpolants and $u^{(j)}$ has the secondary one in input j (at least
/// $|f(u_{\text{secondary}}) - f(u)|$). A state component driven by a combination of inputs whose
/// secondary errors cancel — θ̇ = (u₁ cos φ + u₂ sin φ)/R of the sphere on a plane, where the
/// inputs are large and θ̇ small — then keeps the allowance of each input; with the difference of
/// the combined right-hand sides alone, the primary interpolants' error exceeded three times the
/// allowance at 51 samples.
///
/// # Errors
/// [`Error::Integration`] (with the time of the plan, $t_0 + \tau$) when an integration fails.
pub fn reintegrate_inputs<const N: usize, const M: usize>(
    grid: &LocalTimes,
    exported: &[SVector<f64, N>],
    scale: f64,
    inputs: [&Signal; M],
    mut rhs: impl FnMut(&[f64; M], f64, &SVector<f64, N>) -> SVector<f64, N>,
) -> Result<Reintegrated<N>> {
    let values = |interpolant: Interpolant, tau: f64| -> [f64; M] {
        inputs.map(|signal| signal.at(grid, interpolant, tau)[0])
    };
    reintegrate_with(
        grid,
        exported,
        scale,
        |evaluation, tau, x| match evaluation {
            Evaluation::Rate(interpolant) => rhs(&values(interpolant, tau), tau, x),
            Evaluation::Allowance => {
                let primary = values(Interpolant::Primary, tau);
                let secondary = values(Interpolant::Secondary, tau);
                let rate = rhs(&primary, tau, x);
                let combined = (rhs(&secondary, tau, x) - rate).abs();
                let mut each = SVector::<f64, N>::zeros();
                for j in 0..M {
                    let mut mixed = primary;
                    mixed[j] = secondary[j];
                    each += (rhs(&mixed, tau, x) - rate).abs();
                }
                combined.sup(&each)
            }
        },
    )
}

/// What [`reintegrate_with`] asks of a structure's kinematics at a time and state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Evaluation {
    /// The rate $\dot x$ with the inputs of one interpolant.
    Rate(Interpolant),
    /// The integrand of the allowance: the size of the change of $\dot x$ between the
    /// interpolants, per component.
    Allowance,
}

/// The integrations of [`reintegrate`] and [`reintegrate_inputs`].
fn reintegrate_with<const N: usize>(
    grid: &LocalTimes,
    exported: &[SVector<f64, N>],
    scale: f64,
    mut evaluate: impl FnMut(Evaluation, f64, &SVector<f64, N>) -> SVector<f64, N>,
) -> Result<Reintegrated<N>> {
    // three Gauss–Legendre nodes and weights on [0, 1]
    const NODES: [(f64, f64); 3] = [
        (0.112_701_665_379_258_3, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.887_298_334_620_741_7, 5.0 / 18.0),
    ];
    let n = exported.len().min(grid.tau.len());
    let mut states = Vec::with_capacity(n);
    let mut spread = Vec::with_capacity(n);
    let Some(&first) = exported.first() else {
        return Ok(Reintegrated {
            states,
            spread,
            drift: Vec::new(),
            drift_spread: Vec::new(),
        });
    };
    states.push(first);
    spread.push(SVector::zeros());
    let mut out = Vec::with_capacity(2);
    for k in 1..n {
        let (a, b) = (grid.tau[k - 1], grid.tau[k]);
        let settings = OdeSettings {
            rtol: 1e-13,
            atol: 1e-15 * scale.max(1.0),
            initial_step: Some(b - a),
            max_steps: 100_000,
            ..Default::default()
        };
        let mut end = |interpolant: Interpolant| -> Result<SVector<f64, N>> {
            integrate(
                |tau, x| evaluate(Evaluation::Rate(interpolant), tau, x),
                &[a, b],
                exported[k - 1],
                &settings,
                &mut out,
            )
            .map_err(|e| Error::Integration {
                time: grid.start + e.time(),
                reason: e.to_string(),
            })?;
            Ok(out[1])
        };
        let primary = end(Interpolant::Primary)?;
        let secondary = end(Interpolant::Secondary)?;
        let mut allowance = (primary - secondary).abs();
        for (node, weight) in NODES {
            let tau = a + node * (b - a);
            let x = exported[k - 1] * (1.0 - node) + primary * node;
            allowance += evaluate(Evaluation::Allowance, tau, &x) * (weight * (b - a));
        }
        states.push(primary);
        spread.push(allowance);
    }
    let mut drift = Vec::with_capacity(n);
    let mut drift_spread = Vec::with_capacity(n);
    let (mut sum, mut sum_spread) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
    for k in 0..n {
        sum += states[k] - exported[k];
        sum_spread += spread[k];
        drift.push(sum);
        drift_spread.push(sum_spread);
    }
    Ok(Reintegrated {
        states,
        spread,
        drift,
        drift_spread,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(f: impl Fn(f64) -> [f64; 3], n: usize, start: f64, with: usize) -> Table {
        let names = ["t", "x", "x_dot", "x_ddot"][..with + 2]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut table = Table::with_capacity(names, n);
        for k in 0..n {
            // the exported time is the sample's time: the values are those at the rounded t
            let t = start + 2.0 * k as f64 / (n - 1) as f64;
            let v = f(t - start);
            let mut row = vec![t];
            row.extend_from_slice(&v[..with + 1]);
            table.push_row(&row);
        }
        table
    }

    /// Each interpolant reproduces a polynomial of its degree exactly (value and derivative), and
    /// the derivative is d/dτ, not d/ds.
    #[test]
    fn interpolants_are_exact_on_their_degree() {
        let quintic = |t: f64| {
            [
                1.0 + t - 2.0 * t.powi(3) + 0.5 * t.powi(5),
                1.0 - 6.0 * t * t + 2.5 * t.powi(4),
                -12.0 * t + 10.0 * t.powi(3),
            ]
        };
        let cubic = |t: f64| [2.0 - t + 3.0 * t.powi(3), -1.0 + 9.0 * t * t, 18.0 * t];
        let linear = |t: f64| [0.5 - 3.0 * t, -3.0, 0.0];
        for (f, with, interpolant) in [
            (
                &quintic as &dyn Fn(f64) -> [f64; 3],
                2,
                Interpolant::Primary,
            ),
            (&quintic, 0, Interpolant::Primary),
            (&cubic, 1, Interpolant::Primary),
            (&cubic, 2, Interpolant::Secondary),
            (&cubic, 1, Interpolant::Secondary),
            (&linear, 0, Interpolant::Secondary),
        ] {
            let table = table(f, 11, 0.0, with);
            let grid = LocalTimes::of(&table).unwrap();
            let signal = Signal::of(&table, "x").unwrap();
            for j in 0..=97 {
                let tau = 2.0 * j as f64 / 97.0;
                let [value, slope] = signal.at(&grid, interpolant, tau);
                let [x, v, _] = f(tau);
                assert!(
                    (value - x).abs() < 1e-12,
                    "{with} {interpolant:?} {tau}: {value} {x}"
                );
                assert!(
                    (slope - v).abs() < 1e-10,
                    "{with} {interpolant:?} {tau}: {slope} {v}"
                );
            }
        }
    }

    /// A smooth non-polynomial signal: the primary interpolant is far more accurate than the
    /// secondary, so that their difference bounds the primary's error.
    #[test]
    fn the_secondary_interpolant_bounds_the_primary_error() {
        let f = |t: f64| {
            [
                (3.0 * t).sin(),
                3.0 * (3.0 * t).cos(),
                -9.0 * (3.0 * t).sin(),
            ]
        };
        for with in 0..=2 {
            let table = table(f, 41, 0.0, with);
            let grid = LocalTimes::of(&table).unwrap();
            let signal = Signal::of(&table, "x").unwrap();
            for j in 0..=200 {
                let tau = 2.0 * j as f64 / 200.0;
                let [p, _] = signal.at(&grid, Interpolant::Primary, tau);
                let [s, _] = signal.at(&grid, Interpolant::Secondary, tau);
                let exact = f(tau)[0];
                assert!((p - exact).abs() <= (p - s).abs() + 1e-15, "{with} {tau}");
            }
        }
    }

    /// Times are measured from the first sample: the same plan at t₀ = 1.7·10⁹ s integrates to the
    /// same states, and the integrator's step control does not meet the resolution of t.
    #[test]
    fn reintegration_does_not_depend_on_the_start_time() {
        let f = |t: f64| [t.cos(), -t.sin(), -t.cos()];
        let mut results = Vec::new();
        for start in [0.0, 1.7e9] {
            let table = table(f, 201, start, 2);
            let grid = LocalTimes::of(&table).unwrap();
            let signal = Signal::of(&table, "x").unwrap();
            let exported: Vec<_> = grid
                .tau
                .iter()
                .map(|t| SVector::<f64, 1>::new(t.sin()))
                .collect();
            let x = reintegrate(&grid, &exported, 1.0, |i, tau, _| {
                SVector::<f64, 1>::new(signal.at(&grid, i, tau)[0])
            })
            .unwrap();
            // ∫ cos = sin over every interval, to the accuracy of the six-point interpolation
            let worst = (0..exported.len())
                .map(|k| (x.states[k][0] - exported[k][0]).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-14, "{start}: {worst}");
            assert!(x.spread.iter().all(|s| s[0] < 1e-9));
            results.push(worst);
        }
        // the error is that of the grid, not of the clock
        assert!(results[1] < 10.0 * results[0].max(1e-15), "{results:?}");
    }

    /// A state column that drifts from its input's integral by δ over the plan, too slowly to see on
    /// one interval (δ h / T each): the summed defects show the whole drift.
    #[test]
    fn the_summed_defects_show_a_slow_drift() {
        let f = |t: f64| [t.cos(), -t.sin(), -t.cos()];
        let table = table(f, 1001, 0.0, 2);
        let grid = LocalTimes::of(&table).unwrap();
        let signal = Signal::of(&table, "x").unwrap();
        let (delta, duration) = (1e-8, *grid.tau.last().unwrap());
        // exported x = sin τ + δ τ/T while its rate is cos τ
        let exported: Vec<_> = grid
            .tau
            .iter()
            .map(|t| SVector::<f64, 1>::new(t.sin() + delta * t / duration))
            .collect();
        let x = reintegrate(&grid, &exported, 1.0, |i, tau, _| {
            SVector::<f64, 1>::new(signal.at(&grid, i, tau)[0])
        })
        .unwrap();
        let largest_defect = (1..exported.len())
            .map(|k| (x.states[k][0] - exported[k][0]).abs())
            .fold(0.0, f64::max);
        assert!(largest_defect < delta / 100.0, "{largest_defect:e}");
        let drift = x.drift.last().unwrap()[0];
        assert!((drift + delta).abs() < 1e-3 * delta, "{drift:e}");
    }

    /// Two inputs whose interpolation errors cancel in the rate of a state component: with
    /// ẋ = u1 − u2, u1 = 1 + g, u2 = g and g = 50 τ⁶ (steep, badly interpolated on 11
    /// samples), the difference of the combined right-hand sides is the same for both
    /// interpolants and the allowance of [`reintegrate`] is rounding; [`reintegrate_inputs`] keeps
    /// each input's, at least as large as the lower-order interpolant's error in g alone.
    #[test]
    fn the_allowance_of_each_input_does_not_cancel() {
        let steep = |t: f64| 50.0 * t.powi(6);
        let u1 = table(|t| [1.0 + steep(t), 0.0, 0.0], 11, 0.0, 0);
        let u2 = table(|t| [steep(t), 0.0, 0.0], 11, 0.0, 0);
        let grid = LocalTimes::of(&u1).unwrap();
        let (u1, u2) = (Signal::of(&u1, "x").unwrap(), Signal::of(&u2, "x").unwrap());
        let exported: Vec<_> = grid
            .tau
            .iter()
            .map(|t| SVector::<f64, 1>::new(*t))
            .collect();
        let combined = reintegrate(&grid, &exported, 1.0, |i, tau, _| {
            SVector::<f64, 1>::new(u1.at(&grid, i, tau)[0] - u2.at(&grid, i, tau)[0])
        })
        .unwrap();
        let each = reintegrate_inputs(&grid, &exported, 1.0, [&u1, &u2], |u, _, _| {
            SVector::<f64, 1>::new(u[0] - u[1])
        })
        .unwrap();
        let last = exported.len() - 1;
        let (a, b) = (grid.tau[last - 1], grid.tau[last]);
        // the linear interpolant's error in ∫ g over the last interval
        let exact = 50.0 * (b.powi(7) - a.powi(7)) / 7.0;
        let linear = (steep(a) + steep(b)) / 2.0 * (b - a);
        assert!(
            combined.spread[last][0] < 1e-9,
            "{}",
            combined.spread[last][0]
        );
        assert!(
            each.spread[last][0] >= (linear - exact).abs(),
            "{} < {}",
            each.spread[last][0],
            (linear - exact).abs()
        );
        // the states are the same: only the allowance differs
        assert_eq!(combined.states, each.states);
    }

    #[test]
    fn a_bad_time_column_is_named() {
        let mut t = Table::with_capacity(vec!["t".into(), "x".into()], 3);
        t.push_row(&[0.0, 1.0]);
        t.push_row(&[0.0, 1.0]);
        let error = LocalTimes::of(&t).unwrap_err().to_string();
        assert!(error.contains("`t`") && error.contains("row 2"), "{error}");
    }
}
