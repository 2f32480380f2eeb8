//! Steering the (2, n) chained form with sinusoids at integrally related frequencies
//! (MLS Section 8.2.3, Algorithm 3 and Proposition 8.3).
//!
//! The one-chain system $\dot z_1 = u_1$, $\dot z_2 = u_2$, $\dot z_i = z_{i-1} u_1$ ($i = 3..n$,
//! [`super::catalogue::ChainedForm`]) is steered in $n - 1$ segments of unit duration:
//!
//! 1. constant inputs $u_1 = z_1^{goal} - z_1$, $u_2 = z_2^{goal} - z_2$ bring $z_1, z_2$ to the goal;
//! 2. for $k = 1, \dots, n - 2$: $u_1 = a\sin 2\pi t$, $u_2 = b\cos 2\pi k t$ changes $z_{k+2}$ by
//!    $a^k b / ((4\pi)^k k!)$ and returns $z_1, \dots, z_{k+1}$ to their values (MLS Proposition 8.3);
//!    $b$ is chosen from the remaining error of $z_{k+2}$.
//!
//! The later coordinates $z_{k+3}, \dots$ move during segment $k$ by amounts that depend on the state;
//! the planner obtains the state at each segment end by integrating the system with a fixed-step
//! classical Runge–Kutta scheme ([`simulate`], [`STEPS_PER_SEGMENT`] steps), so the reached state
//! matches the goal to the integration error (≈ 1e-10 for moderate amplitudes).

use std::f64::consts::PI;

use crate::{Error, Result};

/// Steps of the Runge–Kutta integration per unit segment.
pub const STEPS_PER_SEGMENT: usize = 4000;

/// One unit-duration segment of a sinusoidal plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Frequency index $k$: 0 for constant inputs $(u_1, u_2) = (a, b)$; else
    /// $u_1 = a\sin 2\pi t$, $u_2 = b\cos 2\pi k t$.
    pub frequency: usize,
    /// Amplitude $a$ of $u_1$.
    pub a: f64,
    /// Amplitude $b$ of $u_2$.
    pub b: f64,
}

impl Segment {
    /// The inputs $(u_1, u_2)$ at local time $t \in [0, 1]$.
    pub fn inputs(&self, t: f64) -> [f64; 2] {
        if self.frequency == 0 {
            [self.a, self.b]
        } else {
            [
                self.a * (2.0 * PI * t).sin(),
                self.b * (2.0 * PI * self.frequency as f64 * t).cos(),
            ]
        }
    }
}

/// A sequence of unit segments: total duration `segments.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct SinusoidalPlan {
    /// The segments in order.
    pub segments: Vec<Segment>,
}

impl SinusoidalPlan {
    /// The inputs at time $t \in [0, \text{len}]$ (the last segment includes its end).
    pub fn inputs(&self, t: f64) -> [f64; 2] {
        let count = self.segments.len();
        if count == 0 {
            return [0.0, 0.0];
        }
        let index = (t.floor().max(0.0) as usize).min(count - 1);
        self.segments[index].inputs(t - index as f64)
    }

    /// Total duration (one unit per segment).
    pub fn duration(&self) -> f64 {
        self.segments.len() as f64
    }
}

/// Right-hand side of the chained form.
fn chained_rate(z: &[f64], u: [f64; 2], out: &mut [f64]) {
    out[0] = u[0];
    out[1] = u[1];
    for i in 2..z.len() {
        out[i] = z[i - 1] * u[0];
    }
}

/// Integrates the chained form from `start` under one `segment` with `steps` classical RK4 steps.
pub fn simulate(start: &[f64], segment: &Segment, steps: usize) -> Vec<f64> {
    let n = start.len();
    let h = 1.0 / steps as f64;
    let mut z = start.to_vec();
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    for step in 0..steps {
        let t = step as f64 * h;
        chained_rate(&z, segment.inputs(t), &mut k1);
        for i in 0..n {
            tmp[i] = z[i] + 0.5 * h * k1[i];
        }
        chained_rate(&tmp, segment.inputs(t + 0.5 * h), &mut k2);
        for i in 0..n {
            tmp[i] = z[i] + 0.5 * h * k2[i];
        }
        chained_rate(&tmp, segment.inputs(t + 0.5 * h), &mut k3);
        for i in 0..n {
            tmp[i] = z[i] + h * k3[i];
        }
        chained_rate(&tmp, segment.inputs(t + h), &mut k4);
        for i in 0..n {
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    z
}

/// Plans the sinusoidal steering of the (2, n) chained form from `start` to `goal` (MLS Algorithm 3),
/// with $u_1$ amplitude `amplitude` ($a \ne 0$) in the sinusoidal segments.
///
/// Errors ([`Error::InvalidField`]) if the points differ in length, have fewer than 2 coordinates,
/// are not finite, or `amplitude` is zero or not finite.
pub fn steer_chained_form(start: &[f64], goal: &[f64], amplitude: f64) -> Result<SinusoidalPlan> {
    let n = start.len();
    if n < 2 || goal.len() != n {
        return Err(Error::field(
            "goal",
            format!(
                "start and goal must have the same dimension n ≥ 2 (got {} and {})",
                n,
                goal.len()
            ),
        ));
    }
    if start.iter().chain(goal).any(|x| !x.is_finite()) {
        return Err(Error::field("start/goal", "coordinates must be finite"));
    }
    if !(amplitude.is_finite() && amplitude != 0.0) {
        return Err(Error::field("amplitude", "must be finite and nonzero"));
    }
    let mut segments = vec![Segment {
        frequency: 0,
        a: goal[0] - start[0],
        b: goal[1] - start[1],
    }];
    let mut z = simulate(start, &segments[0], STEPS_PER_SEGMENT);
    for k in 1..n - 1 {
        let gain = amplitude.powi(k as i32) / ((4.0 * PI).powi(k as i32) * factorial(k));
        let segment = Segment {
            frequency: k,
            a: amplitude,
            b: (goal[k + 1] - z[k + 1]) / gain,
        };
        z = simulate(&z, &segment, STEPS_PER_SEGMENT);
        segments.push(segment);
    }
    Ok(SinusoidalPlan { segments })
}

fn factorial(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, i| acc * i as f64)
}
