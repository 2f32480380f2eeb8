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
//! [`reintegrate`] integrates the kinematics $\dot x = f(u, \tau, x)$ over every sample interval
//! from the exported state with the primary interpolants $u_p$ of the inputs. The secondary ones
//! $u_s$ give the allowance for the interpolation error: with
//! $\Delta f = f(u_s, \tau, x) - f(u_p, \tau, x)$ along the interval,
//! $$a = \lvert x_s(\tau_k) - x_p(\tau_k)\rvert + \int |\Delta f|\,d\tau,$$
//! the first term the change of the end state from $u_p$ to $u_s$, the second a bound that cannot
//! cancel. Where $a$ is far below the tolerance ([`FIRST_ORDER_ALLOWANCE`]) the first term is taken
//! to first order, $|\int \Delta f\,d\tau|$ (the variational equation), from the same three
//! Gauss–Legendre nodes as the second; elsewhere the end state is integrated again with $u_s$. The
//! secondary's error dominates the primary's, so $a$ bounds the primary's effect on the end state,
//! and the checks allow it on top of their tolerance ([`super::Residual::record_allowed`]). On a
//! fine grid that allowance is far below the tolerance; on a coarse grid it says how much the grid
//! can resolve, and a wrong column (a flipped sign, a rate off by a percent) still fails wherever
//! the grid resolves the motion.
//!
//! Time is measured from the first sample, $\tau = t - t_0$, so that the checks do not depend on
//! the start time: a plan at $t_0 = 1.7\cdot 10^9$ s (a Unix time) is checked as the same plan at 0.
//!
//! **Parallelism.** Each interval starts again from the exported state, so the intervals are
//! independent: [`reintegrate`] integrates them on rayon's thread pool (`RAYON_NUM_THREADS`), and
//! its result does not depend on the number of threads. A right-hand side is therefore `Fn + Sync`,
//! and it is told the interval it is evaluated in ([`LocalTime`]), so that no search state is
//! shared between threads.

use super::Table;
use crate::integrate::{integrate, OdeSettings};
use crate::schema::Column;
use crate::{Error, Result};
use nalgebra::SVector;
use rayon::prelude::*;

/// The sample times of a plan measured from its first sample, $\tau_k = t_k - t_0$ (s).
#[derive(Debug, Clone)]
pub struct LocalTimes {
    /// The first sample time $t_0$ (s).
    pub start: f64,
    /// $\tau_k = t_k - t_0$ (s), strictly increasing.
    pub tau: Vec<f64>,
}

/// A time of a plan inside one sample interval: the interval k, $[\tau_k, \tau_{k+1}]$, and the
/// local time $\tau$ (s) in it, on whose polynomial pieces every [`Signal`] is evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalTime {
    /// The index k of the interval $[\tau_k, \tau_{k+1}]$.
    pub interval: usize,
    /// $\tau = t - t_0$ (s).
    pub tau: f64,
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
        Ok(LocalTimes { start, tau })
    }

    /// The local time `tau` (s) in the interval that holds it (a grid point belongs to the interval
    /// it starts, the last one to the last interval; times outside the grid to the first or last).
    pub fn locate(&self, tau: f64) -> LocalTime {
        let n = self.tau.len();
        let interval = if n < 2 {
            0
        } else {
            self.tau.partition_point(|&s| s <= tau).clamp(1, n - 1) - 1
        };
        LocalTime { interval, tau }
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
    samples: Samples,
}

/// The samples of a [`Signal`], each sample's value and derivatives side by side.
#[derive(Debug, Clone)]
enum Samples {
    /// The values only.
    Values(Vec<f64>),
    /// Value and first derivative.
    Rates(Vec<[f64; 2]>),
    /// Value, first and second derivative.
    Accelerations(Vec<[f64; 3]>),
}

/// The polynomial piece an interpolant evaluates (the table of the module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    Quintic,
    Cubic,
    Lagrange(usize),
}

/// The weights of one [`Form`] at one [`LocalTime`], which every signal of that form shares: its
/// value and derivative are the weighted sums of its data on the interval.
#[derive(Debug, Clone, Copy)]
struct Weights {
    /// The first sample of the Lagrange window (the interval's start for Hermite forms).
    first: usize,
    /// The weights of the value.
    value: [f64; 6],
    /// The weights of the derivative (per second).
    slope: [f64; 6],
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
        let second = table.column(&format!("{name}_ddot"));
        Ok(Self::from_samples(values, first, second))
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
    /// second derivative without a first is not used; the samples are as many as the shortest).
    pub fn from_samples(
        values: Vec<f64>,
        first: Option<Vec<f64>>,
        second: Option<Vec<f64>>,
    ) -> Self {
        let samples = match (first, second) {
            (None, _) => Samples::Values(values),
            (Some(first), None) => {
                Samples::Rates(values.iter().zip(&first).map(|(&p, &v)| [p, v]).collect())
            }
            (Some(first), Some(second)) => Samples::Accelerations(
                values
                    .iter()
                    .zip(&first)
                    .zip(&second)
                    .map(|((&p, &v), &a)| [p, v, a])
                    .collect(),
            ),
        };
        Signal { samples }
    }

    /// The number of samples.
    fn len(&self) -> usize {
        match &self.samples {
            Samples::Values(s) => s.len(),
            Samples::Rates(s) => s.len(),
            Samples::Accelerations(s) => s.len(),
        }
    }

    /// The value of sample k.
    fn value(&self, k: usize) -> f64 {
        match &self.samples {
            Samples::Values(s) => s[k],
            Samples::Rates(s) => s[k][0],
            Samples::Accelerations(s) => s[k][0],
        }
    }

    /// The signal's value and first derivative (per second) at a local time, by the chosen
    /// interpolant on the time's interval.
    pub fn at(&self, grid: &LocalTimes, interpolant: Interpolant, time: LocalTime) -> [f64; 2] {
        Self::at_all([self], grid, interpolant, time)[0]
    }

    /// [`Signal::at`] of several signals at one time, computing the weights of an interpolant form
    /// once for a run of signals of that form.
    pub fn at_all<const M: usize>(
        signals: [&Signal; M],
        grid: &LocalTimes,
        interpolant: Interpolant,
        time: LocalTime,
    ) -> [[f64; 2]; M] {
        let n = grid.tau.len();
        let mut form_of_weights = None;
        let mut shared = Weights {
            first: 0,
            value: [0.0; 6],
            slope: [0.0; 6],
        };
        let mut out = [[0.0; 2]; M];
        for (out, signal) in out.iter_mut().zip(signals) {
            if signal.len() < 2 || n < 2 {
                *out = [
                    if signal.len() > 0 {
                        signal.value(0)
                    } else {
                        f64::NAN
                    },
                    0.0,
                ];
                continue;
            }
            let form = signal.form(interpolant, n);
            if form_of_weights != Some(form) {
                shared = weights(grid, form, time);
                form_of_weights = Some(form);
            }
            *out = signal.apply(form, &shared, time.interval);
        }
        out
    }

    /// The form of an interpolant of this signal on a grid of `n` samples.
    fn form(&self, interpolant: Interpolant, n: usize) -> Form {
        let lagrange = |points: usize| Form::Lagrange(points.min(n).min(6));
        match (interpolant, &self.samples) {
            (Interpolant::Primary, Samples::Accelerations(_)) => Form::Quintic,
            (Interpolant::Primary, Samples::Rates(_))
            | (Interpolant::Secondary, Samples::Accelerations(_)) => Form::Cubic,
            (Interpolant::Secondary, Samples::Rates(_)) => lagrange(4),
            (Interpolant::Primary, Samples::Values(_)) => lagrange(6),
            (Interpolant::Secondary, Samples::Values(_)) => lagrange(2),
        }
    }

    /// The weighted sums of the signal's data on interval k: value and derivative.
    fn apply(&self, form: Form, weights: &Weights, k: usize) -> [f64; 2] {
        let (w, d) = (&weights.value, &weights.slope);
        match (form, &self.samples) {
            (Form::Quintic, Samples::Accelerations(s)) => {
                let ([p0, v0, a0], [p1, v1, a1]) = (s[k], s[k + 1]);
                let data = [p0, v0, a0, a1, v1, p1];
                let dot = |w: &[f64; 6]| (0..6).map(|j| w[j] * data[j]).sum::<f64>();
                [dot(w), dot(d)]
            }
            (Form::Cubic, Samples::Rates(s)) => {
                let ([p0, v0], [p1, v1]) = (s[k], s[k + 1]);
                cubic(w, d, [p0, v0, p1, v1])
            }
            (Form::Cubic, Samples::Accelerations(s)) => {
                let ([p0, v0, _], [p1, v1, _]) = (s[k], s[k + 1]);
                cubic(w, d, [p0, v0, p1, v1])
            }
            (Form::Lagrange(points), _) => {
                let (mut value, mut slope) = (0.0, 0.0);
                for j in 0..points {
                    let y = self.value(weights.first + j);
                    value += w[j] * y;
                    slope += d[j] * y;
                }
                [value, slope]
            }
            // a form is always chosen for the signal's samples (`Signal::form`)
            _ => [f64::NAN; 2],
        }
    }
}

/// The cubic Hermite sums of the data p0, v0, p1, v1.
fn cubic(w: &[f64; 6], d: &[f64; 6], data: [f64; 4]) -> [f64; 2] {
    let dot = |w: &[f64; 6]| (0..4).map(|j| w[j] * data[j]).sum::<f64>();
    [dot(w), dot(d)]
}

/// The weights of a form at a local time: for the Hermite forms the basis polynomials on
/// $s = (\tau - \tau_k)/h$ with the powers of h of the derivative data folded in; for Lagrange the
/// basis through the window of samples around the interval (as centred as the grid allows), with
/// the nodes taken relative to $\tau_k$.
fn weights(grid: &LocalTimes, form: Form, time: LocalTime) -> Weights {
    let k = time.interval;
    let h = grid.tau[k + 1] - grid.tau[k];
    let s = (time.tau - grid.tau[k]) / h;
    let (s2, s3) = (s * s, s * s * s);
    let (s4, s5) = (s3 * s, s3 * s2);
    match form {
        // data: p0, v0, a0, a1, v1, p1
        Form::Quintic => Weights {
            first: k,
            value: [
                1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5,
                h * (s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5),
                h * h * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5),
                h * h * (0.5 * s3 - s4 + 0.5 * s5),
                h * (-4.0 * s3 + 7.0 * s4 - 3.0 * s5),
                10.0 * s3 - 15.0 * s4 + 6.0 * s5,
            ],
            slope: [
                (-30.0 * s2 + 60.0 * s3 - 30.0 * s4) / h,
                1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4,
                h * (s - 4.5 * s2 + 6.0 * s3 - 2.5 * s4),
                h * (1.5 * s2 - 4.0 * s3 + 2.5 * s4),
                -12.0 * s2 + 28.0 * s3 - 15.0 * s4,
                (30.0 * s2 - 60.0 * s3 + 30.0 * s4) / h,
            ],
        },
        // data: p0, v0, p1, v1
        Form::Cubic => Weights {
            first: k,
            value: [
                2.0 * s3 - 3.0 * s2 + 1.0,
                h * (s3 - 2.0 * s2 + s),
                -2.0 * s3 + 3.0 * s2,
                h * (s3 - s2),
                0.0,
                0.0,
            ],
            slope: [
                (6.0 * s2 - 6.0 * s) / h,
                3.0 * s2 - 4.0 * s + 1.0,
                (-6.0 * s2 + 6.0 * s) / h,
                3.0 * s2 - 2.0 * s,
                0.0,
                0.0,
            ],
        },
        Form::Lagrange(points) => {
            let n = grid.tau.len();
            let first = (k + 1).saturating_sub(points / 2).min(n - points);
            let origin = grid.tau[k];
            let mut x = [0.0; 6];
            for (slot, g) in x.iter_mut().zip(&grid.tau[first..first + points]) {
                *slot = g - origin;
            }
            let at = time.tau - origin;
            let mut weights = Weights {
                first,
                value: [0.0; 6],
                slope: [0.0; 6],
            };
            for j in 0..points {
                let mut weight = 1.0;
                let mut weight_slope = 0.0;
                for i in (0..points).filter(|&i| i != j) {
                    let factor = (at - x[i]) / (x[j] - x[i]);
                    weight_slope = weight_slope * factor + weight / (x[j] - x[i]);
                    weight *= factor;
                }
                weights.value[j] = weight;
                weights.slope[j] = weight_slope;
            }
            weights
        }
    }
}

/// The kinematics of a structure integrated over each sample interval from the exported state.
#[derive(Debug, Clone)]
pub struct Reintegrated<const N: usize> {
    /// At sample k ≥ 1, the state integrated with the [`Interpolant::Primary`] inputs over
    /// $[\tau_{k-1}, \tau_k]$ from the exported state at sample k − 1; at sample 0 the exported
    /// state itself.
    pub states: Vec<SVector<f64, N>>,
    /// The allowance for the interpolation of the inputs over the same interval, per component:
    /// $|\int \Delta f| + \int |\Delta f|$ along the interval (module documentation).
    pub spread: Vec<SVector<f64, N>>,
    /// The running sum of the defects $x_k - x^{\text{exported}}_k$ up to sample k: the drift of
    /// the whole plan from its kinematics to first order (a defect too small to see on one interval
    /// adds up over the plan), with [`Reintegrated::drift_spread`] its allowance.
    pub drift: Vec<SVector<f64, N>>,
    /// The running sum of [`Reintegrated::spread`].
    pub drift_spread: Vec<SVector<f64, N>>,
}

/// Integrates $\dot x = f(\text{interpolant}, t, x)$ with the primary interpolant over every
/// sample interval $[\tau_{k-1}, \tau_k]$ from the exported state `exported[k − 1]`, by the
/// adaptive Runge–Kutta method of [`crate::integrate`] (DOP853, relative tolerance $10^{-13}$,
/// absolute $10^{-15}$ of `scale`, the size of the state), with the allowance of the module
/// documentation from the difference of the two interpolants. Each interval starts again from the
/// exported state, so the comparison with `exported[k]` measures the defect of the plan over that
/// interval alone: an under-resolved burst of motion does not hide the rest of the plan, and a
/// wrong input or state column shows where it is wrong.
///
/// # Errors
/// [`Error::Integration`] (with the time of the plan, $t_0 + \tau$) when an integration fails
/// (the earliest failing interval).
pub fn reintegrate<const N: usize>(
    grid: &LocalTimes,
    exported: &[SVector<f64, N>],
    scale: f64,
    rhs: impl Fn(Interpolant, LocalTime, &SVector<f64, N>) -> SVector<f64, N> + Sync,
) -> Result<Reintegrated<N>> {
    let systems = reintegrate_with(
        grid,
        &[exported],
        scale,
        |_: &mut (), _, interpolant, time, x| rhs(interpolant, time, x),
        |_: &mut (), _, time, x| {
            let change = rhs(Interpolant::Secondary, time, x) - rhs(Interpolant::Primary, time, x);
            (change, change.abs())
        },
    )?;
    Ok(systems
        .into_iter()
        .next()
        .unwrap_or_else(Reintegrated::empty))
}

/// How many (interpolant, time) evaluations of the shared inputs [`reintegrate_systems`] keeps
/// per interval: those of one step of DOP853 with each interpolant and of the allowance's nodes
/// fit several times over.
const MEMO_TIMES: usize = 64;

/// [`reintegrate`] for several systems driven by the same inputs — the fingers of a hand by the
/// object's motion: $\dot x_i = f_i(u, \text{interpolant}, \tau, x_i)$ for the systems i with
/// the exported states `exported[i]`. The inputs $u$ (`inputs`, from the exported columns) are
/// evaluated once per time and interpolant for all the systems; `rhs(i, u, …)` is system i's
/// right-hand side.
///
/// # Errors
/// [`Error::Integration`] (with the time of the plan, $t_0 + \tau$) when an integration fails.
pub fn reintegrate_systems<const N: usize, U: Copy>(
    grid: &LocalTimes,
    exported: &[&[SVector<f64, N>]],
    scale: f64,
    inputs: impl Fn(Interpolant, LocalTime) -> U + Sync,
    rhs: impl Fn(usize, &U, Interpolant, LocalTime, &SVector<f64, N>) -> SVector<f64, N> + Sync,
) -> Result<Vec<Reintegrated<N>>> {
    let input =
        |memo: &mut Vec<(Interpolant, u64, U)>, interpolant: Interpolant, time: LocalTime| {
            let key = (interpolant, time.tau.to_bits());
            match memo.iter().find(|(i, t, _)| (*i, *t) == key) {
                Some(&(_, _, u)) => u,
                None => {
                    let u = inputs(interpolant, time);
                    // the times of one interval's steps; an integration that needs many more
                    // steps (a grid that does not resolve the motion) starts the memo again
                    if memo.len() == MEMO_TIMES {
                        memo.clear();
                    }
                    memo.push((interpolant, key.1, u));
                    u
                }
            }
        };
    reintegrate_with(
        grid,
        exported,
        scale,
        |memo, system, interpolant, time, x| {
            let u = input(memo, interpolant, time);
            rhs(system, &u, interpolant, time, x)
        },
        |memo, system, time, x| {
            let primary = input(memo, Interpolant::Primary, time);
            let secondary = input(memo, Interpolant::Secondary, time);
            let change = rhs(system, &secondary, Interpolant::Secondary, time, x)
                - rhs(system, &primary, Interpolant::Primary, time, x);
            (change, change.abs())
        },
    )
}

/// [`reintegrate`] for kinematics $\dot x = f(u, \tau, x)$ driven by `M` exported input signals
/// $u_j$ (interpolated here, [`Signal::at_all`]), with an allowance that cannot cancel between the
/// inputs: its second term integrates $\sum_j |f(u^{(j)}) - f(u)|$, where $u$ are the primary
/// interpolants and $u^{(j)}$ has the secondary one in input j (at least
/// $|f(u_{\text{secondary}}) - f(u)|$). A state component driven by a combination of inputs whose
/// secondary errors cancel — θ̇ = (u₁ cos φ + u₂ sin φ)/R of the sphere on a plane, where the
/// inputs are large and θ̇ small — then keeps the allowance of each input.
///
/// # Errors
/// [`Error::Integration`] (with the time of the plan, $t_0 + \tau$) when an integration fails.
pub fn reintegrate_inputs<const N: usize, const M: usize>(
    grid: &LocalTimes,
    exported: &[SVector<f64, N>],
    scale: f64,
    inputs: [&Signal; M],
    rhs: impl Fn(&[f64; M], f64, &SVector<f64, N>) -> SVector<f64, N> + Sync,
) -> Result<Reintegrated<N>> {
    let values = |interpolant: Interpolant, time: LocalTime| -> [f64; M] {
        Signal::at_all(inputs, grid, interpolant, time).map(|[value, _]| value)
    };
    let systems = reintegrate_with(
        grid,
        &[exported],
        scale,
        |_: &mut (), _, interpolant, time, x| rhs(&values(interpolant, time), time.tau, x),
        |_: &mut (), _, time, x| {
            let primary = values(Interpolant::Primary, time);
            let secondary = values(Interpolant::Secondary, time);
            let rate = rhs(&primary, time.tau, x);
            let combined = rhs(&secondary, time.tau, x) - rate;
            let mut each = SVector::<f64, N>::zeros();
            for j in 0..M {
                let mut mixed = primary;
                mixed[j] = secondary[j];
                each += (rhs(&mixed, time.tau, x) - rate).abs();
            }
            (combined, combined.abs().sup(&each))
        },
    )?;
    Ok(systems
        .into_iter()
        .next()
        .unwrap_or_else(Reintegrated::empty))
}

/// Where the allowance is below this fraction of the state's scale (a thousandth of
/// [`super::REINTEGRATION_TOLERANCE`]), its first term is the first-order change
/// $|\int \Delta f|$: an error of a factor two in it could not change a verdict. Above, the end
/// state is integrated with the secondary inputs too and the first term is the difference of the
/// two solutions, which holds however coarse the grid (and costs a second integration).
pub const FIRST_ORDER_ALLOWANCE: f64 = 1e-3 * super::REINTEGRATION_TOLERANCE;

impl<const N: usize> Reintegrated<N> {
    fn empty() -> Self {
        Reintegrated {
            states: Vec::new(),
            spread: Vec::new(),
            drift: Vec::new(),
            drift_spread: Vec::new(),
        }
    }
}

/// The integrations of [`reintegrate`], [`reintegrate_systems`] and [`reintegrate_inputs`], for
/// the systems with the exported states `exported`: `rate(cache, i, interpolant, time, x)` is
/// system i's right-hand side with the inputs of an interpolant, `change` the signed change
/// $\Delta f$ of it from the primary to the secondary inputs and the integrand of the allowance's
/// second term. `cache` is a fresh `C` for each interval, shared by the systems there.
fn reintegrate_with<const N: usize, C: Default>(
    grid: &LocalTimes,
    exported: &[&[SVector<f64, N>]],
    scale: f64,
    rate: impl Fn(&mut C, usize, Interpolant, LocalTime, &SVector<f64, N>) -> SVector<f64, N> + Sync,
    change: impl Fn(&mut C, usize, LocalTime, &SVector<f64, N>) -> (SVector<f64, N>, SVector<f64, N>)
        + Sync,
) -> Result<Vec<Reintegrated<N>>> {
    // three Gauss–Legendre nodes and weights on [0, 1]
    const NODES: [(f64, f64); 3] = [
        (0.112_701_665_379_258_3, 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.887_298_334_620_741_7, 5.0 / 18.0),
    ];
    let n = exported
        .iter()
        .map(|states| states.len())
        .min()
        .unwrap_or(0)
        .min(grid.tau.len());
    // the end state and allowance of every system over interval k
    let interval = |out: &mut Vec<SVector<f64, N>>, k: usize| -> Result<Vec<_>> {
        let (a, b) = (grid.tau[k - 1], grid.tau[k]);
        let at = |tau: f64| LocalTime {
            interval: k - 1,
            tau,
        };
        let settings = OdeSettings {
            rtol: 1e-13,
            atol: 1e-15 * scale.max(1.0),
            initial_step: Some(b - a),
            max_steps: 100_000,
            ..Default::default()
        };
        let mut cache = C::default();
        let mut ends = Vec::with_capacity(exported.len());
        for (system, states) in exported.iter().enumerate() {
            let start = states[k - 1];
            let mut end = |cache: &mut C, interpolant: Interpolant| -> Result<SVector<f64, N>> {
                integrate(
                    |tau, x| rate(cache, system, interpolant, at(tau), x),
                    &[a, b],
                    start,
                    &settings,
                    out,
                )
                .map_err(|e| Error::Integration {
                    time: grid.start + e.time(),
                    reason: e.to_string(),
                })?;
                Ok(out[1])
            };
            let primary = end(&mut cache, Interpolant::Primary)?;
            let (mut signed, mut size) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
            for (node, weight) in NODES {
                let x = start * (1.0 - node) + primary * node;
                let (difference, bound) = change(&mut cache, system, at(a + node * (b - a)), &x);
                signed += difference * (weight * (b - a));
                size += bound * (weight * (b - a));
            }
            if size.max() > FIRST_ORDER_ALLOWANCE * scale {
                signed = end(&mut cache, Interpolant::Secondary)? - primary;
            }
            ends.push((primary, signed.abs() + size));
        }
        Ok(ends)
    };
    let intervals: Vec<Result<Vec<_>>> = (1..n.max(1))
        .into_par_iter()
        .with_min_len(16)
        .map_init(|| Vec::with_capacity(2), interval)
        .collect();
    let mut systems: Vec<Reintegrated<N>> = exported
        .iter()
        .map(|states| {
            let mut system = Reintegrated::empty();
            if n > 0 {
                system.states.push(states[0]);
                system.spread.push(SVector::zeros());
            }
            system
        })
        .collect();
    for ends in intervals {
        for (system, (state, allowance)) in systems.iter_mut().zip(ends?) {
            system.states.push(state);
            system.spread.push(allowance);
        }
    }
    for (system, states) in systems.iter_mut().zip(exported) {
        let (mut sum, mut sum_spread) = (SVector::<f64, N>::zeros(), SVector::<f64, N>::zeros());
        for k in 0..n {
            sum += system.states[k] - states[k];
            sum_spread += system.spread[k];
            system.drift.push(sum);
            system.drift_spread.push(sum_spread);
        }
    }
    Ok(systems)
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
                let [value, slope] = signal.at(&grid, interpolant, grid.locate(tau));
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
                let [p, _] = signal.at(&grid, Interpolant::Primary, grid.locate(tau));
                let [s, _] = signal.at(&grid, Interpolant::Secondary, grid.locate(tau));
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
            let x = reintegrate(&grid, &exported, 1.0, |i, time, _| {
                SVector::<f64, 1>::new(signal.at(&grid, i, time)[0])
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
        let x = reintegrate(&grid, &exported, 1.0, |i, time, _| {
            SVector::<f64, 1>::new(signal.at(&grid, i, time)[0])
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
        let combined = reintegrate(&grid, &exported, 1.0, |i, time, _| {
            SVector::<f64, 1>::new(u1.at(&grid, i, time)[0] - u2.at(&grid, i, time)[0])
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

    /// On a fine grid the allowance is taken to first order (no second integration), and it still
    /// bounds the primary interpolant's effect: ẋ = −x u(τ) with u = 2 + sin 3τ sampled with its
    /// rate only (cubic Hermite against four-point Lagrange), against the exact solution
    /// x(b) = x(a) exp(−∫u).
    #[test]
    fn the_first_order_allowance_bounds_the_interpolation_error() {
        let u = |t: f64| [2.0 + (3.0 * t).sin(), 3.0 * (3.0 * t).cos(), 0.0];
        let integral = |t: f64| 2.0 * t - (3.0 * t).cos() / 3.0;
        let table = table(u, 801, 0.0, 1);
        let grid = LocalTimes::of(&table).unwrap();
        let signal = Signal::of(&table, "x").unwrap();
        let exported: Vec<_> = grid
            .tau
            .iter()
            .map(|&t| SVector::<f64, 1>::new((integral(0.0) - integral(t)).exp()))
            .collect();
        let x = reintegrate(&grid, &exported, 1.0, |i, time, x| {
            -x * signal.at(&grid, i, time)[0]
        })
        .unwrap();
        let mut first_order = 0;
        for (k, planned) in exported.iter().enumerate().skip(1) {
            let (error, allowance) = ((x.states[k] - planned)[0].abs(), x.spread[k][0]);
            assert!(error <= allowance + 1e-16, "{k}: {error:e} > {allowance:e}");
            first_order += usize::from(allowance <= FIRST_ORDER_ALLOWANCE);
        }
        assert!(
            first_order > 400,
            "{first_order} of 800 intervals to first order"
        );
    }

    /// Several systems with shared inputs integrate to the states each would reach alone, and
    /// their inputs are evaluated once per time and interpolant for all of them (two systems with
    /// the same steps need no more evaluations than one).
    #[test]
    fn systems_share_their_inputs() {
        let f = |t: f64| [t.cos(), -t.sin(), -t.cos()];
        let table = table(f, 101, 0.0, 2);
        let grid = LocalTimes::of(&table).unwrap();
        let signal = Signal::of(&table, "x").unwrap();
        // the same kinematics from two offsets, ẋ = ±u: the same steps and allowances
        let exported: [Vec<SVector<f64, 1>>; 2] =
            [(1.0, 0.0), (-1.0, 2.0)].map(|(sign, offset)| {
                grid.tau
                    .iter()
                    .map(|t| SVector::<f64, 1>::new(offset + sign * t.sin()))
                    .collect()
            });
        let evaluations = |systems: &[&[SVector<f64, 1>]]| {
            let count = std::sync::atomic::AtomicUsize::new(0);
            let integrated = reintegrate_systems(
                &grid,
                systems,
                1.0,
                |i, time| {
                    count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    signal.at(&grid, i, time)[0]
                },
                |system, u, _, _, _| SVector::<f64, 1>::new(u * [1.0, -1.0][system]),
            )
            .unwrap();
            (integrated, count.into_inner())
        };
        let (systems, shared) = evaluations(&[&exported[0], &exported[1]]);
        for (system, gain) in [1.0, -1.0].into_iter().enumerate() {
            let alone = reintegrate(&grid, &exported[system], 1.0, |i, time, _| {
                SVector::<f64, 1>::new(gain * signal.at(&grid, i, time)[0])
            })
            .unwrap();
            assert_eq!(systems[system].states, alone.states);
            assert_eq!(systems[system].spread, alone.spread);
        }
        let (_, one) = evaluations(&[&exported[0]]);
        assert!(
            one > 0 && shared == one,
            "{shared} evaluations for two systems, {one} for one"
        );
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
