//! The smallest friction coefficient a plan needs: $\mu^*$, for the plan and per contact.
//!
//! At one sample the set of admissible forces grows with μ (the cones nest), so the plan is
//! feasible exactly for $\mu \ge \mu^* = \max_k \mu^*_k$, with $\mu^*_k$ the least μ for which
//! sample $k$ has forces with $Bf = w$, $\lVert f_{i,t}\rVert \le \mu f_i\cdot n_i$ and
//! $f_i\cdot n_i \ge f_{\min}$. The per-sample problem $\min \mu$ over those constraints is
//! quasi-convex, not convex ($\mu$ multiplies the normal force), so it is solved by bisection on μ,
//! each step a feasibility question answered by the friction-cone solver of the plan (the reduced
//! method, Clarabel's certificate where a sample is infeasible).
//!
//! The bisection keeps, for every sample, an upper bound $U_k \ge \mu^*_k$: the largest ratio
//! $\lVert f_{i,t}\rVert / f_i\cdot n_i$ of forces found admissible there (first the plan's own
//! forces). A trial $\mu$ is feasible when every sample with $U_k > \mu$ is, and then the upper end
//! of the bracket drops to $\max_k U_k$; samples with $U_k \le \mu$ need no solve, and the sample
//! found infeasible last is tried first. The bracket $[\mu_-, \mu_+]$ ends below
//! [`FRICTION_NEEDED_TOLERANCE`] of $\mu_+$ (or with $\mu_+$ below [`FRICTION_NEEDED_FLOOR`]); the value reported is $\mu_+$ (a friction the plan is
//! feasible with), the time is that of the sample with the largest $U_k$, and the contact is the
//! one that needs the most friction on its own (below: at the binding sample several cones are on
//! their edge).
//!
//! Per contact $i$, the same bisection on the friction coefficient of contact $i$ alone, every
//! other contact keeping the cone the plan uses ($(1 - \delta)\mu$ of the hand file): the friction
//! finger $i$ needs when the others have theirs.

// The negated comparisons refuse NaN on purpose; the index loops run over small dense matrices
// stored row-major, where the indices are the equations' own.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use super::{ForceSamples, FrictionCone, SampleOutcome, SampleSolver};
use nalgebra::SVector;
use serde::Serialize;

/// Relative width of the final bracket of the bisection on μ.
pub const FRICTION_NEEDED_TOLERANCE: f64 = 1e-7;

/// The bisection also ends when the upper end of its bracket is below this μ: a grasp whose
/// internal forces can squeeze without bound (the planar disc held from the sides) is feasible for
/// every μ > 0 and needs, in the limit, none; its $\mu^*$ is reported as this small upper end.
pub const FRICTION_NEEDED_FLOOR: f64 = 1e-6;

/// The smallest friction coefficient for which a plan (or one contact of it) is feasible with the
/// hand file's minimum normal force, and where it binds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrictionNeeded {
    /// $\mu^*$ (dimensionless), to [`FRICTION_NEEDED_TOLERANCE`] relative, from above.
    pub value: f64,
    /// Time of the sample that needs it, s (`null` when no friction is needed at all).
    pub at_time: Option<f64>,
    /// Contact (1-based) whose cone binds there (`null` when no friction is needed at all).
    pub contact: Option<usize>,
}

/// The friction needed by the plan and by each contact.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionNeededReport {
    /// For the plan: one μ for every contact.
    pub plan: FrictionNeeded,
    /// For each contact, the others keeping the plan's cones.
    pub contacts: Vec<FrictionNeeded>,
}

/// Largest ratio $\lVert f_{i,t}\rVert / f_i\cdot n_i$ over the contacts in `which` (all, or one),
/// with the contact where it is reached.
fn ratio<const K: usize>(
    forces: &[SVector<f64, K>],
    normals: &[SVector<f64, K>],
    which: Option<usize>,
) -> (f64, usize) {
    let mut best = (0.0, which.unwrap_or(0));
    for (i, (f, n)) in forces.iter().zip(normals).enumerate() {
        if which.is_some_and(|w| w != i) {
            continue;
        }
        let normal = f.dot(n);
        let tangential = (f - n * normal).norm();
        let r = if normal > 0.0 {
            tangential / normal
        } else {
            f64::INFINITY
        };
        if r > best.0 {
            best = (r, i);
        }
    }
    best
}

/// The bisection for the contacts in `which` (`None`: all share the trial μ; `Some(i)`: contact i's
/// μ, the others at the plan's), from the plan's forces `planned` (admissible for the plan's
/// cones).
fn bisect<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    planned: &[SVector<f64, K>],
    which: Option<usize>,
) -> FrictionNeeded {
    let m = samples.contacts;
    let n = samples.len();
    let mut upper: Vec<(f64, usize)> = (0..n)
        .map(|k| {
            let s = samples.sample(k);
            ratio(&planned[k * m..(k + 1) * m], s.normals, which)
        })
        .collect();
    let base = settings.cone_data::<K>(m);
    let mut hot: Option<usize> = None;
    let mut forces = vec![SVector::<f64, K>::zeros(); m];
    let mut feasible = |trial: f64, upper: &mut Vec<(f64, usize)>, hot: &mut Option<usize>| {
        let mut data = base.clone();
        for (i, mu) in data.friction.iter_mut().enumerate() {
            if which.is_none_or(|w| w == i) {
                *mu = trial;
            }
        }
        let mut solver = SampleSolver::<R, K>::new(data, m, true);
        let order = hot
            .iter()
            .copied()
            .chain((0..n).filter(|k| Some(*k) != *hot));
        for k in order {
            if upper[k].0 <= trial {
                continue;
            }
            let s = samples.sample(k);
            match solver.solve(s, &mut forces) {
                SampleOutcome::Solved { .. } => {
                    let found = ratio(&forces, s.normals, which);
                    // Clarabel's reduced-accuracy answers can sit outside the trial cone: only
                    // forces within it to 1e-7 (the verification's tolerance) count as feasible
                    if !(found.0 <= trial * (1.0 + 1e-7) + 1e-12) {
                        *hot = Some(k);
                        return false;
                    }
                    if found.0 < upper[k].0 {
                        upper[k] = found;
                    }
                }
                SampleOutcome::Infeasible { .. } | SampleOutcome::Failed { .. } => {
                    *hot = Some(k);
                    return false;
                }
            }
        }
        true
    };
    let largest = |upper: &[(f64, usize)]| {
        upper
            .iter()
            .enumerate()
            .max_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
            .map(|(k, &(r, i))| (r, k, i))
            .unwrap_or((0.0, 0, 0))
    };
    let (mut high, _, _) = largest(&upper);
    if high == 0.0 || feasible(0.0, &mut upper, &mut hot) {
        return FrictionNeeded {
            value: 0.0,
            at_time: None,
            contact: None,
        };
    }
    let mut low = 0.0;
    high = largest(&upper).0;
    while high - low > FRICTION_NEEDED_TOLERANCE * high && high > FRICTION_NEEDED_FLOOR {
        let trial = 0.5 * (low + high);
        if feasible(trial, &mut upper, &mut hot) {
            // every sample is feasible at the trial (Clarabel's forces may exceed it by its
            // tolerance, so the bracket shrinks to the trial at least)
            high = largest(&upper).0.min(trial);
        } else {
            low = trial;
        }
    }
    let (_, k, contact) = largest(&upper);
    FrictionNeeded {
        value: high,
        at_time: Some(samples.times[k]),
        contact: Some(contact + 1),
    }
}

/// The friction needed by a plan whose friction-cone forces `planned` (`planned[k * m + i]`) were
/// found for `samples` under `settings`: for the plan and for each contact (module documentation).
pub fn friction_needed<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    planned: &[SVector<f64, K>],
) -> FrictionNeededReport {
    let mut plan = bisect(settings, samples, planned, None);
    let contacts: Vec<FrictionNeeded> = (0..samples.contacts)
        .map(|i| bisect(settings, samples, planned, Some(i)))
        .collect();
    // several cones are on their edge at the binding sample; the one that binds is the contact
    // that needs the most friction on its own
    if plan.contact.is_some() {
        plan.contact = contacts
            .iter()
            .max_by(|a, b| a.value.total_cmp(&b.value))
            .and_then(|c| c.contact);
    }
    FrictionNeededReport { plan, contacts }
}
