//! A singular function of time bounded along a whole sample interval, not only at its ends (shared
//! by the structures: the special hand's roller-plane condition, the RPY chart of every structure,
//! the flat output of the sphere on a plane).
//!
//! The planner's formulas degenerate where a continuous function of time $f(t)$ vanishes (for the
//! special hand the roller-plane condition $n_i\cdot(a_i\times b_i)$ of each finger, (69)). The
//! samples give $f$ at the grid times; between two of them $f$ can change sign (a crossing) or dip
//! to zero and back (a touch) without any sample seeing it. [`search`] decides, for one interval
//! $[a, b]$ whose end values are at least the tolerance in magnitude, whether $|f| <$ tolerance
//! somewhere inside:
//!
//! - opposite signs at the ends: $f$ is continuous, so it has a root in $(a, b)$, found by
//!   bisection on $f$ itself to the resolution of f64 (the crossing time);
//! - same signs: with $L \ge |f'|$ on $[a, b]$, $|f(t)| \ge \max(|f_a| - L(t-a), |f_b| - L(b-t))$,
//!   whose minimum over the interval is $(|f_a| + |f_b| - L h)/2$. When that is at least the
//!   tolerance the interval is certified; otherwise it is halved at its midpoint, where $f$ is
//!   evaluated (refused at once below the tolerance), and both halves are searched the same way,
//!   the earlier first, with the bound $L$ of each half.
//!
//! The refinement runs only where the sample values are near zero relative to $L h$ (for the
//! shipped hands, never): the cost elsewhere is the screen, a few flops per interval and finger.

use crate::Error;

/// What [`search`] found in an interval: a time where the singular function is below its tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Found {
    /// The time, s: the crossing (a root, to the resolution of f64) when `crossing`, otherwise the
    /// first evaluated time with $|f| <$ tolerance.
    pub time: f64,
    /// $f$ at `time`.
    pub value: f64,
    /// Whether the ends have opposite signs (a crossing) rather than a touch.
    pub crossing: bool,
    /// False when the evaluation budget ran out before the interval was certified: `time` and
    /// `value` are then the smallest $|f|$ evaluated, which is not below the tolerance.
    pub certified: bool,
}

/// Largest number of evaluations of $f$ in one interval ([`search`]); reached only when $f$ stays
/// within a few rounding errors of the tolerance over a long stretch.
pub(crate) const EVALUATION_BUDGET: usize = 4096;

/// Whether $|f| \ge$ `tolerance` on $[a, b]$ follows from the end values `fa`, `fb` (same sign,
/// $f_a f_b > 0$) and `slack` $= L(b - a)$, $L \ge |f'|$ on the interval:
/// $(|f_a| + |f_b| - L(b-a))/2 \ge$ tolerance. False for NaN (and for a product that underflows,
/// which [`search`] then decides).
#[inline]
pub(crate) fn certified(fa: f64, fb: f64, slack: f64, tolerance: f64) -> bool {
    (fa * fb > 0.0) & (fa.abs() + fb.abs() - slack >= 2.0 * tolerance)
}

/// The first time in $(a, b)$ where $|f| <$ `tolerance`, or `None` when $|f| \ge$ `tolerance` on
/// the whole interval (see the module documentation for the method).
///
/// `f` evaluates the singular function at any time of the interval; `rate_bound(a, b)` bounds
/// $|f'|$ on $[a, b]$; `fa`, `fb` are $f(a)$, $f(b)$, both at least `tolerance` in magnitude (the
/// samples are checked first). A NaN value of $f$ counts as singular.
pub(crate) fn search(
    f: &mut impl FnMut(f64) -> f64,
    rate_bound: &impl Fn(f64, f64) -> f64,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    tolerance: f64,
) -> Option<Found> {
    if fa.signum() != fb.signum() {
        return Some(root(f, (a, fa), (b, fb)));
    }
    let mut budget = EVALUATION_BUDGET;
    let mut smallest = if fa.abs() <= fb.abs() {
        (a, fa)
    } else {
        (b, fb)
    };
    // depth first, earlier half first: a stack of intervals still to certify
    let mut stack = vec![((a, fa), (b, fb))];
    while let Some(((a, fa), (b, fb))) = stack.pop() {
        if fa.signum() != fb.signum() {
            return Some(root(f, (a, fa), (b, fb)));
        }
        if certified(fa, fb, rate_bound(a, b) * (b - a), tolerance) {
            continue;
        }
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            // the interval is two adjacent floats, both ends at least the tolerance
            continue;
        }
        if budget == 0 {
            return Some(Found {
                time: smallest.0,
                value: smallest.1,
                crossing: false,
                certified: false,
            });
        }
        budget -= 1;
        let fm = f(m);
        if fm.is_nan() || fm.abs() < tolerance {
            return Some(Found {
                time: m,
                value: fm,
                crossing: false,
                certified: true,
            });
        }
        if fm.abs() < smallest.1.abs() {
            smallest = (m, fm);
        }
        stack.push(((m, fm), (b, fb)));
        stack.push(((a, fa), (m, fm)));
    }
    None
}

/// The first time in $(a, b)$ where a state of the singular sets is `below` its tolerances, when a
/// lower bound of them over an interval follows from the states at the interval's ends: an
/// interval that `certified` bounds away from the singular sets is skipped; otherwise its midpoint
/// is evaluated (returned at once when `below`) and both halves are searched the same way, the
/// earlier first — [`search`] for any state `S` and bound. Returns the time, the state there and
/// whether it is below (false: the evaluation budget ran out first, at that time), or `None` when
/// the whole interval is certified.
pub(crate) fn first_below<S: Clone>(
    evaluate: &mut impl FnMut(f64) -> S,
    below: &impl Fn(&S) -> bool,
    certified: &impl Fn((f64, &S), (f64, &S)) -> bool,
    a: (f64, S),
    b: (f64, S),
) -> Option<(f64, S, bool)> {
    let mut budget = EVALUATION_BUDGET;
    let mut stack = vec![(a, b)];
    while let Some(((a, sa), (b, sb))) = stack.pop() {
        let m = 0.5 * (a + b);
        if certified((a, &sa), (b, &sb)) || m <= a || m >= b {
            // certified, or two adjacent floats whose states are not below
            continue;
        }
        let sm = evaluate(m);
        if below(&sm) {
            return Some((m, sm, true));
        }
        if budget == 0 {
            return Some((m, sm, false));
        }
        budget -= 1;
        stack.push(((m, sm.clone()), (b, sb)));
        stack.push(((a, sa), (m, sm)));
    }
    None
}

/// The root of the continuous `f` between `a` and `b`, where it has opposite signs `fa`, `fb`, by
/// bisection down to adjacent floats (at most about 64 halvings of a finite interval).
pub(crate) fn root(
    f: &mut impl FnMut(f64) -> f64,
    (mut a, fa): (f64, f64),
    (mut b, fb): (f64, f64),
) -> Found {
    let (mut best, mut best_value) = if fa.abs() <= fb.abs() {
        (a, fa)
    } else {
        (b, fb)
    };
    let sign_a = fa.signum();
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm.is_nan() || fm == 0.0 {
            return Found {
                time: m,
                value: fm,
                crossing: true,
                certified: true,
            };
        }
        if fm.abs() < best_value.abs() {
            (best, best_value) = (m, fm);
        }
        if fm.signum() == sign_a {
            a = m;
        } else {
            b = m;
        }
    }
    Found {
        time: best,
        value: best_value,
        crossing: true,
        certified: true,
    }
}

/// The value π/2 + kπ that θ passes strictly between `start` and `goal` first (going from `start`
/// to `goal`), if any.
pub(crate) fn chart_crossing_value(start: f64, goal: f64) -> Option<f64> {
    use std::f64::consts::{FRAC_PI_2, PI};
    if !(start.is_finite() && goal.is_finite()) || start == goal {
        return None;
    }
    // the first value π/2 + kπ beyond `start` in the direction of `goal`
    let k = if goal > start {
        ((start - FRAC_PI_2) / PI).floor() + 1.0
    } else {
        ((start - FRAC_PI_2) / PI).ceil() - 1.0
    };
    let crossed = FRAC_PI_2 + k * PI;
    let inside = if goal > start {
        start < crossed && crossed < goal
    } else {
        goal < crossed && crossed < start
    };
    inside.then_some(crossed)
}

/// Where a monotone pitch θ(t) passes π/2 + kπ inside $(t_a, t_b)$, going from `from` $= θ(t_a)$
/// to `to` $= θ(t_b)$: the time (the root of θ(t) − (π/2 + kπ), by bisection on `theta` to the
/// resolution of f64) and the value passed, or `None` when no π/2 + kπ lies strictly between
/// `from` and `to` — then a monotone θ comes closest to ±π/2 at an end, so |cos θ| is smallest at
/// $t_a$ or $t_b$.
pub(crate) fn monotone_chart_crossing(
    theta: impl Fn(f64) -> f64,
    (start, from): (f64, f64),
    (end, to): (f64, f64),
) -> Option<(f64, f64)> {
    let crossed = chart_crossing_value(from, to)?;
    let direction = (to - from).signum();
    let mut g = |t: f64| (theta(t) - crossed) * direction;
    let ends = ((start, g(start)), (end, g(end)));
    Some((root(&mut g, ends.0, ends.1).time, crossed))
}

/// The refusal of a chart crossing: θ passes `crossed` (π/2 + kπ) at `time`, between the samples
/// at `a` and `b`.
#[cold]
#[inline(never)]
pub(crate) fn chart_crossing_error(a: f64, b: f64, time: f64, crossed: f64) -> Error {
    Error::SingularSet {
        time,
        finger: 0,
        quantity: "cos θ".into(),
        value: crossed.cos(),
        reason: format!(
            "object: cos θ of the RPY chart Ω = R_z(φ) R_y(θ) R_x(ψ) changes sign between the \
             samples at t = {a} s and t = {b} s: the pitch θ passes {crossed:.12} rad (π/2 + kπ, \
             gimbal lock) at t = {time} s, where |cos θ| < CHART_TOLERANCE = {:.0e} and the RPY \
             rates cannot be recovered from ω; keep |θ| below π/2 along the whole plan (change \
             the boundary orientations so the pitch stays away from ±90°)",
            crate::rotations::CHART_TOLERANCE
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crossing between two samples is found at the root, to rounding.
    #[test]
    fn a_sign_change_is_found_at_its_root() {
        let root_time = 0.3141592653589793;
        let mut f = |t: f64| (t - root_time) * 2.0;
        let found = search(&mut f, &|_, _| 2.0, (0.3, -0.028), (0.32, 0.0117), 1e-6).unwrap();
        assert!(found.crossing && found.certified);
        assert!((found.time - root_time).abs() < 1e-15, "{found:?}");
        // the same crossing, reversed in sign
        let mut g = |t: f64| (root_time - t) * 2.0;
        let found = search(&mut g, &|_, _| 2.0, (0.3, 0.028), (0.32, -0.0117), 1e-6).unwrap();
        assert!((found.time - root_time).abs() < 1e-15, "{found:?}");
    }

    /// A touch without a sign change (a double root between the samples) is found; the same
    /// function lifted by twice the tolerance is certified, and so is one lifted by 1.5 times the
    /// tolerance (a near miss is not refused).
    #[test]
    fn a_touch_between_samples_is_found_and_a_near_miss_is_not() {
        let (a, b) = (0.0, 0.1);
        let touch = 0.0437;
        for (lift, refused) in [(0.0, true), (0.5e-6, true), (1.5e-6, false), (2e-6, false)] {
            let mut evaluations = 0;
            let mut f = |t: f64| {
                evaluations += 1;
                (t - touch).powi(2) + lift
            };
            let (fa, fb) = (f(a), f(b));
            // |f'| = 2|t − touch| ≤ 2 max(|a − touch|, |b − touch|) on [a, b]
            let rate = |a: f64, b: f64| 2.0 * (a - touch).abs().max((b - touch).abs());
            let found = search(&mut f, &rate, (a, fa), (b, fb), 1e-6);
            assert_eq!(found.is_some(), refused, "lift {lift}: {found:?}");
            if let Some(found) = found {
                assert!(!found.crossing && found.certified);
                assert!(found.value.abs() < 1e-6);
                assert!((found.time - touch).abs() < 1e-3, "{found:?}");
            }
            assert!(evaluations < EVALUATION_BUDGET, "{evaluations}");
        }
    }

    /// A function far from zero relative to L h is certified by the screen alone.
    #[test]
    fn a_function_far_from_zero_costs_no_evaluation() {
        let mut evaluations = 0;
        let mut f = |t: f64| {
            evaluations += 1;
            0.5 + t.sin()
        };
        assert!(search(&mut f, &|_, _| 1.0, (0.0, 0.5), (0.01, 0.51), 1e-6).is_none());
        assert_eq!(evaluations, 0);
        assert!(certified(0.5, 0.51, 0.01, 1e-6));
        assert!(!certified(0.5, -0.5, 0.01, 1e-6));
        assert!(!certified(0.1, 0.1, 0.3, 1e-6));
        assert!(!certified(f64::NAN, 0.1, 0.0, 1e-6));
    }

    /// `first_below` with the bound of `search` finds a touch between samples as `search` does,
    /// certifies a near miss, and returns a state with a flipped sign as found.
    #[test]
    fn first_below_finds_a_touch_and_certifies_a_near_miss() {
        let touch = 0.0437;
        for (lift, refused) in [(0.5e-6, true), (2e-6, false)] {
            let mut f = |t: f64| (t - touch).powi(2) + lift;
            let rate = |a: f64, b: f64| 2.0 * (a - touch).abs().max((b - touch).abs());
            let certified = |(a, fa): (f64, &f64), (b, fb): (f64, &f64)| {
                certified(*fa, *fb, rate(a, b) * (b - a), 1e-6)
            };
            let (a, b) = ((0.0, f(0.0)), (0.1, f(0.1)));
            let found = first_below(&mut f, &|v: &f64| *v < 1e-6, &certified, a, b);
            assert_eq!(found.is_some(), refused, "lift {lift}: {found:?}");
            if let Some((time, value, below)) = found {
                assert!(
                    below && value < 1e-6 && (time - touch).abs() < 1e-3,
                    "{time}"
                );
            }
        }
    }
}
