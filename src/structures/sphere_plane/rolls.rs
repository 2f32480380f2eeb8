//! The full configuration of the two-input sphere on a plane: orientation **and** contact point,
//! by straight rolls (Hammersley 1983; Biscolla, Llibre & Oliva 2013). Derivation in
//! `docs/spheres.md`, section 1, "The full configuration".
//!
//! # Straight rolls
//! With $u_3 = \omega_z = 0$ the angular velocity is $\omega = \hat z \times \dot c / R$ (rolling,
//! $\dot x_C = R\omega_y$, $\dot y_C = -R\omega_x$), $c = (x_C, y_C)$. If the contact point moves
//! along a straight segment $c(t) = c_0 + R\,\alpha(t)\,d$ ($d$ a horizontal unit vector), ω keeps
//! the horizontal direction $a = \hat z \times d$ and $\dot\Omega = [\omega]\Omega$ integrates in
//! closed form: $\Omega(t) = \exp(\alpha(t)[a])\,\Omega_0$ (Rodrigues). Three segments
//! $v_1, v_2, v_3$ (in units of R) from the start contact point to the goal, $v_1 + v_2 + v_3 = D =
//! (c_F - c_I)/R$, reach the goal orientation when
//! $$\exp([\hat z\times v_3])\,\exp([\hat z\times v_2])\,\exp([\hat z\times v_1]) = \Omega_F\,\Omega_I^{\mathsf T},$$
//! three equations for the two corners $P_1 = v_1$, $P_2 = v_1 + v_2$ (four unknowns): Hammersley's
//! one-parameter family. [`solve_corners`] finds members of it by Newton's method with the exact
//! Jacobian (the left Jacobian of the exponential of SO(3)) and minimum-norm steps from a fixed
//! set of starting corners, and [`RollPlan::new`] keeps the shortest path whose pitch stays away
//! from the RPY chart's boundary ([`MIN_MARGIN`]).
//!
//! Each segment is rolled by the rest-to-rest law (70) in the roll angle α, so the plan rests at
//! every corner; the angles, rates, inputs and contact point are closed forms of α at any time.
//! Where no tier of starting corners gives a member with [`GOOD_MARGIN`], a first roll by π/2 or
//! π in one of eight directions precedes three rolls from where it ends ([`find_segments`]).

use crate::interpolation::RestToRestProfile;
use crate::rotations::skew;
use crate::{Error, Result};
use nalgebra::{Matrix3, Matrix3x4, Vector2, Vector3, Vector4};
use std::f64::consts::{PI, TAU};

/// Smallest $|\cos\theta|$ a plan by straight rolls may reach: ten times the RPY chart's tolerance
/// ([`crate::rotations::CHART_TOLERANCE`]). Below [`GOOD_MARGIN`] a member is kept only when no
/// member of the family found reaches [`GOOD_MARGIN`].
pub const MIN_MARGIN: f64 = 1e-2;

/// $|\cos\theta|$ above which the shortest path is taken: ψ̇ and φ̇ are at most
/// $|\omega|/|\cos\theta|$, so the angles turn at most five times faster than the ball.
pub const GOOD_MARGIN: f64 = 0.2;

/// Vanishing derivatives of the law (70) of every roll at its ends, at least: the plan is
/// $C^8$ at the corners, where it rests ([`crate::interpolation::MAX_KAPPA`]; every κ a hand may give is met).
pub const JOIN_KAPPA: usize = crate::interpolation::MAX_KAPPA;

/// Largest angle (rad) the ball may turn between two samples of a plan by straight rolls
/// ([`RollPlan::required_samples`]): the RPY angles then turn by at most
/// 0.1/[`MIN_MARGIN`] rad, 0.5 rad where the margin is [`GOOD_MARGIN`].
pub const MAX_TURN_PER_SAMPLE: f64 = 0.1;

/// Fewest sample intervals a roll may span ([`RollPlan::required_samples`]).
pub const MIN_INTERVALS_PER_ROLL: f64 = 60.0;

/// Largest residual of the rotation equation (rad) at which a member of the family is accepted.
const SOLVED: f64 = 1e-14;

/// Largest contact displacement, in radii, the rolls may be asked for (the ball turns by at least
/// this many radians; beyond [`crate::hand::MAX_ANGLE`] the angles lose digits).
pub const MAX_DISPLACEMENT: f64 = 0.25 * crate::hand::MAX_ANGLE;

/// $\exp([w])$, the rotation by |w| about w (Rodrigues; series below 1e-4 rad).
pub(crate) fn exp_so3(w: &Vector3<f64>) -> Matrix3<f64> {
    let angle = w.norm();
    let k = skew(w);
    let (a, b) = if angle < 1e-4 {
        let a2 = angle * angle;
        (1.0 - a2 / 6.0, 0.5 - a2 / 24.0)
    } else {
        let (s, c) = angle.sin_cos();
        (s / angle, (1.0 - c) / (angle * angle))
    };
    Matrix3::identity() + k * a + k * k * b
}

/// The rotation vector of a rotation matrix, angle in [0, π] (the principal logarithm; near π
/// from the symmetric part, with the sign of the antisymmetric one).
pub(crate) fn log_so3(m: &Matrix3<f64>) -> Vector3<f64> {
    let axis_sine = 0.5
        * Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let cosine = 0.5 * (m.trace() - 1.0);
    let sine = axis_sine.norm();
    let angle = sine.atan2(cosine);
    if cosine > -0.9 {
        if sine == 0.0 {
            return Vector3::zeros();
        }
        return axis_sine * (angle / sine);
    }
    // near π: (m + mᵀ)/2 − cos I = (1 − cos) a aᵀ
    let symmetric = 0.5 * (m + m.transpose()) - Matrix3::identity() * cosine;
    let i = (0..3)
        .max_by(|&i, &j| symmetric[(i, i)].total_cmp(&symmetric[(j, j)]))
        .unwrap_or(0);
    let mut axis: Vector3<f64> = symmetric.column(i).into();
    axis /= axis.norm();
    if axis.dot(&axis_sine) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

/// The left Jacobian of the exponential: $d\exp([w]) = [J_l(w)\,dw]\exp([w])$.
fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let angle = w.norm();
    let k = skew(w);
    let (a, b) = if angle < 1e-4 {
        let a2 = angle * angle;
        (0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0)
    } else {
        let (s, c) = angle.sin_cos();
        let a2 = angle * angle;
        ((1.0 - c) / a2, (angle - s) / (a2 * angle))
    };
    Matrix3::identity() + k * a + k * k * b
}

/// The inverse of [`left_jacobian`] at a rotation vector of angle below 2π:
/// $I - [r]/2 + (1/\theta^2 - \cot(\theta/2)/(2\theta))[r]^2$.
fn left_jacobian_inverse(r: &Vector3<f64>) -> Matrix3<f64> {
    let angle = r.norm();
    let k = skew(r);
    let b = if angle < 1e-4 {
        1.0 / 12.0 + angle * angle / 720.0
    } else {
        let (s, c) = (0.5 * angle).sin_cos();
        1.0 / (angle * angle) - c / (2.0 * angle * s)
    };
    Matrix3::identity() - k * 0.5 + k * k * b
}

/// The rotation vector $\hat z \times v$ of a roll along the plane vector v (in radii).
#[inline]
fn roll_vector(v: &Vector2<f64>) -> Vector3<f64> {
    Vector3::new(-v[1], v[0], 0.0)
}

/// The three segments of the corners `x` = (P₁, P₂) towards the displacement `d` (radii).
#[inline]
fn segments(x: &Vector4<f64>, d: &Vector2<f64>) -> [Vector2<f64>; 3] {
    let p1 = Vector2::new(x[0], x[1]);
    let p2 = Vector2::new(x[2], x[3]);
    [p1, p2 - p1, d - p2]
}

/// The residual $\log(Q^{\mathsf T} R_3 R_2 R_1)$ of the rotation equation at the corners `x` and,
/// when asked, its exact Jacobian with respect to `x`.
fn residual(
    x: &Vector4<f64>,
    d: &Vector2<f64>,
    target_transpose: &Matrix3<f64>,
    jacobian: bool,
) -> (Vector3<f64>, Option<Matrix3x4<f64>>) {
    let w = segments(x, d).map(|v| roll_vector(&v));
    let r = w.map(|w| exp_so3(&w));
    let r32 = r[2] * r[1];
    let error = target_transpose * r32 * r[0];
    let e = log_so3(&error);
    if !jacobian {
        return (e, None);
    }
    // dM = [ξ] M, ξ = R3 R2 J(w1) dw1 + R3 J(w2) dw2 + J(w3) dw3; dw = ẑ × dv
    let z = |m: Matrix3<f64>| -> [Vector3<f64>; 2] { [m.column(1).into(), -m.column(0)] };
    let [a1, a2, a3] = [
        z(r32 * left_jacobian(&w[0])),
        z(r[2] * left_jacobian(&w[1])),
        z(left_jacobian(&w[2])),
    ];
    let front = left_jacobian_inverse(&e) * target_transpose;
    let columns = [a1[0] - a2[0], a1[1] - a2[1], a2[0] - a3[0], a2[1] - a3[1]];
    let mut j = Matrix3x4::zeros();
    for (k, c) in columns.iter().enumerate() {
        j.set_column(k, &(front * c));
    }
    (e, Some(j))
}

/// Newton's method with minimum-norm steps $\delta = -J^{\mathsf T}(JJ^{\mathsf T})^{-1} r$ (halved
/// until the residual decreases) from the corners `x`; the corners where the residual is below
/// [`SOLVED`], or `None`.
fn newton(
    mut x: Vector4<f64>,
    d: &Vector2<f64>,
    target_transpose: &Matrix3<f64>,
) -> Option<Vector4<f64>> {
    let (mut r, mut j) = residual(&x, d, target_transpose, true);
    let mut size = r.norm();
    for iteration in 0..30 {
        if size <= SOLVED {
            return Some(x);
        }
        // far from a solution after a dozen steps: another start is cheaper
        if iteration >= 12 && size > 1e-6 {
            break;
        }
        let jacobian = j?;
        let normal = jacobian * jacobian.transpose();
        let step = -jacobian.transpose() * normal.try_inverse()? * r;
        let mut scale = (1.0 / step.norm()).min(1.0);
        let mut improved = false;
        for _ in 0..8 {
            let trial = x + step * scale;
            // the Jacobian with the residual: a full step is the rule
            let (tr, tj) = residual(&trial, d, target_transpose, true);
            let trial_size = tr.norm();
            if trial_size < size {
                (x, r, j, size) = (trial, tr, tj, trial_size);
                improved = true;
                break;
            }
            scale *= 0.5;
        }
        if !improved {
            break;
        }
    }
    (size <= SOLVED).then_some(x)
}

/// The smallest $|\cos\theta|$ along a roll by `length` rad about the horizontal unit axis `axis`
/// from the orientation `start`: the body x-axis $b = \Omega e_x$ turns about the axis, its height
/// $b_z(\alpha) = A\cos\alpha + B\sin\alpha$ ($A = b_z$, $B = (a \times b)_z$ at the start) and
/// $\sin\theta = -b_z$; the largest $|b_z|$ is $\sqrt{A^2 + B^2}$ where the roll passes a
/// stationary point of $b_z$, the larger end value otherwise.
pub(crate) fn roll_margin(start: &Matrix3<f64>, axis: &Vector3<f64>, length: f64) -> f64 {
    let b: Vector3<f64> = start.column(0).into();
    let (a, bb) = (b[2], axis.cross(&b)[2]);
    let amplitude = a.hypot(bb);
    let phase = bb.atan2(a);
    let first = phase + PI * (-phase / PI).ceil();
    let height = if first <= length {
        amplitude
    } else {
        let (s, c) = length.sin_cos();
        a.abs().max((a * c + bb * s).abs())
    };
    let height = height.min(1.0);
    ((1.0 - height) * (1.0 + height)).sqrt()
}

/// Starting corners (P₁, P₂) for Newton's method, in radii, in tiers: the first on the straight
/// line to the goal and offset from it sideways by 1 and 2 radii on either side; the second
/// (tried when the first gives no member with [`GOOD_MARGIN`]) loops of radius 1 to 5 radii about
/// the start and wider sideways offsets, for large turns about the vertical with a short
/// displacement.
fn starting_corners(d: &Vector2<f64>, tier: usize) -> Vec<Vector4<f64>> {
    let length = d.norm();
    let along = if length > 1e-3 {
        d / length
    } else {
        Vector2::new(1.0, 0.0)
    };
    let normal = Vector2::new(-along[1], along[0]);
    let line = |a: f64, b: f64| {
        let p1 = d / 3.0 + normal * a;
        let p2 = d * (2.0 / 3.0) + normal * b;
        Vector4::new(p1[0], p1[1], p2[0], p2[1])
    };
    let mut starts = Vec::with_capacity(32);
    match tier {
        0 => {
            for (a, b) in [(0.0, 0.0), (1.0, 1.0), (-1.0, -1.0)] {
                starts.push(line(a, b));
            }
        }
        1 => {
            for (a, b) in [
                (1.0, -1.0),
                (-1.0, 1.0),
                (2.0, 2.0),
                (-2.0, -2.0),
                (2.0, -2.0),
                (-2.0, 2.0),
            ] {
                starts.push(line(a, b));
            }
        }
        _ => {
            for (a, b) in [(3.0, 3.0), (-3.0, -3.0), (3.0, -3.0), (-3.0, 3.0)] {
                starts.push(line(a, b));
            }
            for radius in [1.0, 2.0, 3.0, 4.0, 5.0] {
                for k in 0..6 {
                    let angle = k as f64 * TAU / 6.0;
                    let p1 = Vector2::new(angle.cos(), angle.sin()) * radius;
                    let p2 = Vector2::new((angle + 1.5).cos(), (angle + 1.5).sin()) * radius;
                    starts.push(Vector4::new(p1[0], p1[1], p2[0], p2[1]));
                }
            }
        }
    }
    starts
}

/// Members of the family of three rolls from the orientation `start` to `goal` with the contact
/// displacement `d` (in radii): the corners (P₁, P₂) Newton's method reaches from the starting
/// corners of `tier` ([`starting_corners`]).
pub(crate) fn solve_corners(
    start: &Matrix3<f64>,
    goal: &Matrix3<f64>,
    d: &Vector2<f64>,
    tier: usize,
) -> Vec<Vector4<f64>> {
    let target_transpose = (goal * start.transpose()).transpose();
    starting_corners(d, tier)
        .into_iter()
        .filter_map(|x| newton(x, d, &target_transpose))
        .collect()
}

/// One straight roll of a [`RollPlan`]: the contact point moves from `contact` start to end along
/// the unit vector `direction`, the ball turns by α from 0 to `length` (rad) about
/// `axis` = ẑ × direction by the rest-to-rest law (70).
#[derive(Debug, Clone)]
pub(crate) struct Roll {
    /// α, x_C, y_C from (0, start contact) to (length, end contact) by (70).
    profile: RestToRestProfile<3>,
    start_time: f64,
    axis: Vector3<f64>,
    /// Ω₀, [a]Ω₀ and [a]²Ω₀: Ω(α) = Ω₀ + sin α [a]Ω₀ + (1 − cos α)[a]²Ω₀.
    orientation: [Matrix3<f64>; 3],
    /// The RPY angles (unwrapped) at α = k·`spacing`, k = 0, 1, …
    checkpoints: Vec<Vector3<f64>>,
    spacing: f64,
}

/// A plan by straight rolls (module documentation), ready to be evaluated at any time.
#[derive(Debug, Clone)]
pub struct RollPlan {
    rolls: Vec<Roll>,
    /// Whether the angles are on the branch cos θ < 0 of the RPY chart (that of the start).
    flipped: bool,
    /// The start angles, returned exactly at the start time.
    start_angles: Vector3<f64>,
    /// Smallest |cos θ| along the plan ([`roll_margin`] of every roll).
    pub margin: f64,
    /// Σ |v_i|, rad (= path length / R).
    pub length: f64,
}

/// One evaluation of a [`RollPlan`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct RollSample {
    /// (φ, θ, ψ), rad, unwrapped from the start.
    pub angles: Vector3<f64>,
    /// $(\dot\varphi, \dot\theta, \dot\psi)$, rad/s.
    pub rates: Vector3<f64>,
    /// ω = α̇ a, rad/s.
    pub omega: Vector3<f64>,
    /// $(x_C, y_C)$, m.
    pub contact: Vector2<f64>,
    /// $(u_1, u_2) = (\dot x_C, \dot y_C)$, m/s.
    pub inputs: Vector2<f64>,
    /// cos θ.
    pub cos_theta: f64,
}

/// The RPY angles of a rotation matrix on the branch of `flipped`, each the 2π-representative
/// nearest `reference`.
#[inline(always)]
fn unwrapped_angles(m: [f64; 5], flipped: bool, reference: &Vector3<f64>) -> Vector3<f64> {
    let [m00, m10, m20, m21, m22] = m;
    let mut raw = Vector3::new(
        m10.atan2(m00),
        (-m20).atan2((m21 * m21 + m22 * m22).sqrt()),
        m21.atan2(m22),
    );
    if flipped {
        raw = Vector3::new(raw[0] + PI, PI - raw[1], raw[2] + PI);
    }
    raw.zip_map(reference, |value, near| {
        let turn = value - near;
        near + (turn - TAU * (turn / TAU).round())
    })
}

impl Roll {
    /// The entries (0,0), (1,0), (2,0), (2,1), (2,2) of Ω(α).
    #[inline(always)]
    fn entries(&self, alpha: f64) -> [f64; 5] {
        let (s, c) = alpha.sin_cos();
        let v = 1.0 - c;
        let [o0, o1, o2] = &self.orientation;
        [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
            .map(|(i, j)| o0[(i, j)] + s * o1[(i, j)] + v * o2[(i, j)])
    }

    fn matrix(&self, alpha: f64) -> Matrix3<f64> {
        let (s, c) = alpha.sin_cos();
        let [o0, o1, o2] = &self.orientation;
        o0 + o1 * s + o2 * (1.0 - c)
    }
}

impl RollPlan {
    /// The plan from `start` (RPY angles, rad; contact point, m) to the goal orientation `goal`
    /// (RPY) and contact point `goal_contact` (m), over the time from `start_time` to `end_time`
    /// (s), each roll by (70) with `kappa` vanishing derivatives at its ends; the ball's radius
    /// `radius` (m).
    ///
    /// # Errors
    /// [`Error::InvalidField`] on `goal` when the displacement exceeds [`MAX_DISPLACEMENT`] radii
    /// or no member of the family found stays in the RPY chart with [`MIN_MARGIN`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        (start, start_contact): (&Vector3<f64>, &Vector2<f64>),
        (goal, goal_contact): (&Vector3<f64>, &Vector2<f64>),
        (start_time, end_time): (f64, f64),
        kappa: usize,
        radius: f64,
    ) -> Result<Self> {
        let d = (goal_contact - start_contact) / radius;
        if d.norm().is_nan() || d.norm() > MAX_DISPLACEMENT {
            return Err(Error::field(
                "goal",
                format!(
                    "moves the contact point by {:.3e} radii; rolling turns the ball by at \
                     least as many radians, more than {MAX_DISPLACEMENT:e} (where the angles \
                     lose digits)",
                    d.norm()
                ),
            ));
        }
        let omega_start = crate::rotations::rpy_matrix(start);
        let omega_goal = crate::rotations::rpy_matrix(goal);
        let Some((margin, length, vectors)) = find_segments(&omega_start, &omega_goal, &d) else {
            return Err(Error::field(
                "goal",
                format!(
                    "is not reached by straight rolls that keep |cos θ| ≥ {MIN_MARGIN:e} (inside \
                     the RPY chart) from this start; choose another goal orientation or contact \
                     point"
                ),
            ));
        };
        let flipped = start[1].cos() < 0.0;
        let weights: Vec<f64> = vectors.iter().map(|v| v.norm().sqrt()).collect();
        let largest = weights.iter().fold(0.0_f64, |m, w| m.max(*w));
        let weights: Vec<f64> = weights
            .iter()
            .map(|&w| if w > 0.0 { w.max(0.2 * largest) } else { 0.0 })
            .collect();
        let total: f64 = weights.iter().sum();
        let duration = end_time - start_time;
        let mut rolls = Vec::with_capacity(vectors.len());
        let mut orientation = omega_start;
        let mut angles = *start;
        let mut contact = *start_contact;
        let mut elapsed = 0.0;
        let last = (0..vectors.len()).rfind(|&i| weights[i] > 0.0);
        for i in 0..vectors.len() {
            if weights[i] == 0.0 && !(last.is_none() && i == 0) {
                continue;
            }
            let from = if total > 0.0 {
                start_time + duration * (elapsed / total)
            } else {
                start_time
            };
            elapsed += weights[i];
            let to = if Some(i) == last || last.is_none() {
                end_time
            } else {
                start_time + duration * (elapsed / total)
            };
            let v = vectors[i];
            let length = v.norm();
            let direction = if length > 0.0 {
                v / length
            } else {
                Vector2::new(1.0, 0.0)
            };
            let end_contact = if Some(i) == last || last.is_none() {
                *goal_contact
            } else {
                contact + direction * (length * radius)
            };
            let axis = Vector3::new(-direction[1], direction[0], 0.0);
            let k = skew(&axis);
            let profile = RestToRestProfile::new(
                from,
                to - from,
                [0.0, contact[0], contact[1]],
                [length, end_contact[0], end_contact[1]],
                kappa,
            )?;
            let leg_margin = roll_margin(&orientation, &axis, length);
            let spacing = (0.5 * leg_margin).min(0.5);
            let mut roll = Roll {
                profile,
                start_time: from,
                axis,
                orientation: [orientation, k * orientation, k * k * orientation],
                checkpoints: Vec::new(),
                spacing,
            };
            let count = (length / spacing).ceil() as usize + 1;
            roll.checkpoints.reserve(count);
            roll.checkpoints.push(angles);
            for j in 1..count {
                let alpha = (j as f64 * spacing).min(length);
                angles = unwrapped_angles(roll.entries(alpha), flipped, &angles);
                roll.checkpoints.push(angles);
            }
            angles = unwrapped_angles(roll.entries(length), flipped, &angles);
            orientation = roll.matrix(length);
            contact = end_contact;
            rolls.push(roll);
        }
        Ok(RollPlan {
            rolls,
            flipped,
            start_angles: *start,
            margin,
            length,
        })
    }

    /// The number of straight rolls.
    pub fn rolls(&self) -> usize {
        self.rolls.len()
    }

    /// The fewest samples over the plan (from `start_time` to `end_time`, s) that resolve it: the
    /// ball turns by at most [`MAX_TURN_PER_SAMPLE`] between two samples, and every roll spans at
    /// least [`MIN_INTERVALS_PER_ROLL`] sample intervals (the inputs are polynomials of degree 16
    /// in time on each roll, which the checks' interpolants of the exported inputs must resolve).
    /// A roll of angle L over
    /// the time T by (70) turns fastest at its middle, at $\dot\alpha = L\,C/(4^\kappa T)$ with
    /// $C = (2\kappa + 1)!/(\kappa!)^2$.
    pub fn required_samples(&self, (start_time, end_time): (f64, f64)) -> usize {
        let fastest = self
            .rolls
            .iter()
            .map(|roll| {
                let profile = roll.profile.profile();
                let [alpha] = [roll.profile.travel()[0]];
                let kappa = JOIN_KAPPA as i32;
                let scale = ((kappa + 1)..=(2 * kappa + 1))
                    .map(f64::from)
                    .product::<f64>()
                    / (1..=kappa).map(f64::from).product::<f64>();
                alpha * scale / (4f64.powi(kappa) * profile.duration())
            })
            .fold(0.0_f64, f64::max);
        let shortest = self
            .rolls
            .iter()
            .map(|roll| roll.profile.profile().duration())
            .fold(f64::INFINITY, f64::min);
        let duration = end_time - start_time;
        let intervals = (fastest * duration / MAX_TURN_PER_SAMPLE)
            .max(MIN_INTERVALS_PER_ROLL * duration / shortest)
            .ceil();
        (intervals as usize).saturating_add(1).max(2)
    }

    /// The plan at t (s): angles (unwrapped from the start), RPY rates from ω = α̇ a by the
    /// inverse of (10), the contact point and the inputs $u = R\dot\alpha\, d$ of the roll at t.
    #[inline(always)]
    pub(crate) fn at(&self, t: f64) -> RollSample {
        let roll = self
            .rolls
            .iter()
            .rev()
            .find(|r| r.start_time <= t)
            .unwrap_or(&self.rolls[0]);
        let s = roll.profile.profile_derivatives(t);
        let [[alpha, alpha_dot], [x_c, x_c_dot], [y_c, y_c_dot]] =
            roll.profile.derivatives_from_profile::<2>(t, &s);
        let index =
            ((alpha / roll.spacing).floor().max(0.0) as usize).min(roll.checkpoints.len() - 1);
        let m = roll.entries(alpha);
        let angles = if alpha == 0.0 && std::ptr::eq(roll, &self.rolls[0]) {
            self.start_angles
        } else {
            unwrapped_angles(m, self.flipped, &roll.checkpoints[index])
        };
        // the sines and cosines of φ and θ from Ω itself: Ω₂₀ = −sin θ, (Ω₂₁, Ω₂₂) = cos θ (sin ψ,
        // cos ψ), (Ω₀₀, Ω₁₀) = cos θ (cos φ, sin φ), cos θ of the branch's sign
        let [m00, m10, m20, m21, m22] = m;
        let sign = if self.flipped { -1.0 } else { 1.0 };
        let ct = (m21 * m21 + m22 * m22).sqrt() * sign;
        let st = -m20;
        let (cf, sf) = (m00 / ct, m10 / ct);
        let omega = roll.axis * alpha_dot;
        let psi_dot = (omega[0] * cf + omega[1] * sf) / ct;
        let theta_dot = -omega[0] * sf + omega[1] * cf;
        let phi_dot = psi_dot * st;
        RollSample {
            angles,
            rates: Vector3::new(phi_dot, theta_dot, psi_dot),
            omega,
            contact: Vector2::new(x_c, y_c),
            inputs: Vector2::new(x_c_dot, y_c_dot),
            cos_theta: ct,
        }
    }
}

/// The smallest |cos θ| along the rolls `vectors` (in radii) from `start`, their total angle
/// (rad) and the orientation they end at.
fn path_margin(start: &Matrix3<f64>, vectors: &[Vector2<f64>]) -> (f64, f64, Matrix3<f64>) {
    let mut orientation = *start;
    let (mut margin, mut length) = (f64::INFINITY, 0.0);
    for v in vectors {
        let l = v.norm();
        length += l;
        if l == 0.0 {
            continue;
        }
        let axis = roll_vector(&(v / l));
        margin = margin.min(roll_margin(&orientation, &axis, l));
        orientation = exp_so3(&(axis * l)) * orientation;
    }
    (margin, length, orientation)
}

/// Whether the member (margin, length) is better than `best`: one with [`GOOD_MARGIN`] beats one
/// without, then among those with it the shorter wins, among those without the larger margin.
fn better(candidate: (f64, f64), best: Option<(f64, f64)>) -> bool {
    let Some((m, l)) = best else {
        return candidate.0 >= MIN_MARGIN;
    };
    let (margin, length) = candidate;
    let (good, was_good) = (margin >= GOOD_MARGIN, m >= GOOD_MARGIN);
    margin >= MIN_MARGIN
        && ((good && !was_good) || (good == was_good && if good { length < l } else { margin > m }))
}

/// The rolls from `start` to `goal` with the displacement `d` (radii): three rolls of the family
/// ([`solve_corners`], tier by tier until a member has [`GOOD_MARGIN`]); failing that, a first roll
/// by π/2 or π in one of eight directions followed by three rolls from where it ends. The best
/// member found ([`better`]): its margin, total angle and the roll vectors.
pub(crate) fn find_segments(
    start: &Matrix3<f64>,
    goal: &Matrix3<f64>,
    d: &Vector2<f64>,
) -> Option<(f64, f64, Vec<Vector2<f64>>)> {
    let mut best: Option<(f64, f64, Vec<Vector2<f64>>)> = None;
    let consider = |best: &mut Option<(f64, f64, Vec<Vector2<f64>>)>,
                    vectors: Vec<Vector2<f64>>| {
        let (margin, length, _) = path_margin(start, &vectors);
        if better((margin, length), best.as_ref().map(|b| (b.0, b.1))) {
            *best = Some((margin, length, vectors));
        }
    };
    let good = |best: &Option<(f64, f64, Vec<Vector2<f64>>)>| {
        best.as_ref().is_some_and(|b| b.0 >= GOOD_MARGIN)
    };
    for tier in 0..3 {
        for x in solve_corners(start, goal, d, tier) {
            consider(&mut best, segments(&x, d).to_vec());
        }
        if good(&best) {
            return best;
        }
    }
    for first in [0.5 * PI, PI] {
        for k in 0..8 {
            let angle = k as f64 * TAU / 8.0;
            let v0 = Vector2::new(angle.cos(), angle.sin()) * first;
            let (_, _, middle) = path_margin(start, &[v0]);
            let rest = d - v0;
            for tier in 0..2 {
                for x in solve_corners(&middle, goal, &rest, tier) {
                    let mut vectors = vec![v0];
                    vectors.extend(segments(&x, &rest));
                    consider(&mut best, vectors);
                }
            }
            if good(&best) {
                return best;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The exact Jacobian of the residual against central differences.
    #[test]
    fn the_jacobian_is_exact() {
        let mut seed = 7;
        for _ in 0..20 {
            let mut r = || random(&mut seed) * 6.0 - 3.0;
            let x = Vector4::new(r(), r(), r(), r());
            let d = Vector2::new(r(), r());
            let target = exp_so3(&(Vector3::new(r(), r(), r()) * 0.3));
            let (e0, j) = residual(&x, &d, &target, true);
            let j = j.unwrap();
            if e0.norm() > 2.5 {
                continue;
            }
            for k in 0..4 {
                let h = 1e-6;
                let mut xp = x;
                xp[k] += h;
                let mut xm = x;
                xm[k] -= h;
                let fd = (residual(&xp, &d, &target, false).0
                    - residual(&xm, &d, &target, false).0)
                    / (2.0 * h);
                assert!(
                    (fd - j.column(k)).norm() < 1e-6,
                    "{k}: {fd} {}",
                    j.column(k)
                );
            }
        }
    }

    #[test]
    fn log_inverts_exp() {
        for w in [
            Vector3::new(1e-9, 2e-9, 0.0),
            Vector3::new(0.3, -1.0, 2.0),
            Vector3::new(0.0, 0.0, PI - 1e-9),
            Vector3::new(1.0, 1.0, 1.0).normalize() * 3.1,
        ] {
            let back = log_so3(&exp_so3(&w));
            assert!((back - w).norm() < 1e-12 * w.norm().max(1.0), "{w} {back}");
        }
    }

    /// [`roll_margin`] against |cos θ| sampled densely along random rolls: never above the
    /// samples' smallest, and within the sampling error of it.
    #[test]
    fn the_roll_margin_is_the_smallest_cosine_of_the_pitch() {
        let mut seed = 3;
        for _ in 0..200 {
            let mut r = || random(&mut seed);
            let start = exp_so3(&(Vector3::new(r(), r(), r()) * 3.0 - Vector3::repeat(1.5)));
            let direction = r() * TAU;
            let axis = Vector3::new(-direction.sin(), direction.cos(), 0.0);
            let length = r() * 8.0;
            let margin = roll_margin(&start, &axis, length);
            let smallest = (0..=20_000)
                .map(|k| {
                    let alpha = length * k as f64 / 20_000.0;
                    let b = exp_so3(&(axis * alpha)) * start.column(0);
                    (1.0 - b[2] * b[2]).max(0.0).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(margin <= smallest + 1e-12, "{margin} {smallest}");
            assert!(smallest - margin <= 1e-6, "{margin} {smallest}");
        }
    }

    /// Three rolls of a solved member reach the goal rotation and the displacement exactly.
    #[test]
    fn solved_corners_reach_the_goal() {
        let mut seed = 5;
        for _ in 0..200 {
            let mut r = || random(&mut seed) * 2.0 - 1.0;
            let start = crate::rotations::rpy_matrix(&Vector3::new(r() * PI, r() * 1.2, r() * PI));
            let goal = crate::rotations::rpy_matrix(&Vector3::new(r() * PI, r() * 1.2, r() * PI));
            let d = Vector2::new(r() * 7.0, r() * 7.0);
            let (margin, _, vectors) = find_segments(&start, &goal, &d).expect("a member");
            assert!(margin >= MIN_MARGIN);
            let (_, _, end) = path_margin(&start, &vectors);
            let sum: Vector2<f64> = vectors.iter().sum();
            assert!((sum - d).norm() < 1e-13);
            assert!((end - goal).norm() < 1e-13, "{}", (end - goal).norm());
        }
    }
}
