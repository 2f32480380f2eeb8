//! The hand with special morphology: m ≥ 2 fingers with spherical, trackball-driven fingertips
//! holding a sphere (Examples 4 and 6, Conditions 1–3, Proposition 6 and Section 4.4 of seed 003).
//!
//! # The mechanism (docs/output-contract.md, "The special-morphology hand")
//! The object is a sphere of radius $R$, mass $m$ and inertia $\Theta$ (object frame), with pose
//! $(p_o, \varphi_o)$, $\varphi_o = (\varphi, \theta, \psi)$ the RPY angles of (79),
//! $\Omega = R_z(\varphi) R_y(\theta) R_x(\psi)$. Finger $i$ is a Cartesian gantry: prismatic joints
//! along z, y, x put the centre of its spherical tip (radius $r$) at
//! $$d_i = \mathrm{base}_i + (q_{i3}, q_{i2}, q_{i1}) \qquad (44)$$
//! and the tip is turned like a trackball by two rollers about fixed orthogonal unit axes
//! $a_i, b_i$ of $K_b$: $\omega_{\mathrm{tip},i} = \dot q_{i4} a_i + \dot q_{i5} b_i$. The roller angles
//! are cyclic coordinates (Condition 2) and do not orient any joint axis (Condition 3).
//!
//! # The partially flat output (Proposition 6, Example 6)
//! $Y = (p_o, \varphi_o, \sigma_{i1}, \sigma_{i2}, y_i)$ with the contact points in the polar
//! coordinates (77) of the object frame, $p^o_{C_i} = R(\cos\sigma_{i1}\cos\sigma_{i2},
//! \cos\sigma_{i1}\sin\sigma_{i2}, \sin\sigma_{i1})$. Pose and contact coordinates are rest-to-rest
//! polynomials (70); everything below is algebraic in $Y, \dot Y, \ddot Y$ except the roller angles,
//! which are integral variables (quadratures).
//!
//! **Contact, normal, tip centre.** $c_i = p_o + \Omega p^o_{C_i}$, inward normal
//! $n_i = \Omega n^o(\sigma_i)$ ($= -\Omega p^o_{C_i}/R$ for the sphere). The tip is outside the
//! object and touches it at $c_i$, so its centre lies on the *outward* normal:
//! $d_i = c_i - r n_i = p_o + (1 + r/R)\Omega p^o_{C_i}$, which is (44). The joints follow from (44)
//! with their velocities and accelerations, by the chain rule through $\Omega$ ($\dot\Omega =
//! [\omega\times]\Omega$) and through $\sigma$.
//!
//! **Rolling (69).** The material point of the tip at the contact moves like the object's:
//! $$\dot d_i + \omega_{\mathrm{tip},i}\times t_i = \dot p_o + \omega_o \times (c_i - p_o),
//! \qquad t_i = c_i - d_i = r n_i .$$
//! With $Q_i = [a_i\ b_i]$ and $v_i = \dot p_o + \omega_o\times(c_i - p_o) - \dot d_i$ this is
//! $-[t_i\times] Q_i \dot\xi_i = v_i$, $\dot\xi_i = (\dot q_{i4}, \dot q_{i5})$. The left side is
//! tangent ($\perp t_i$) and so is $v_i$ (differentiate $d_i = c_i - r n_i$): the normal row is an
//! identity, and the two tangential rows $W_i^T$ (any orthonormal basis of the tangent plane) give
//! the 2×2 system (69)
//! $$A_i\dot\xi_i = W_i^T v_i,\qquad A_i = -W_i^T [t_i\times] Q_i,\qquad
//! \det A_i = r^2\, n_i\cdot(a_i\times b_i).$$
//! It loses rank when the normal lies in the plane of the roller axes (not only when an axis is
//! parallel to the normal); the plan refuses $|n_i\cdot(a_i\times b_i)| < $
//! [`ROLLER_RANK_TOLERANCE`]. Differentiating the *vector* identity
//! $-[t_i\times] Q_i\dot\xi_i = v_i$ (which holds exactly, for all t) gives the accelerations without
//! any derivative of the basis: $A_i \ddot\xi_i = W_i^T(\dot v_i + \dot t_i\times Q_i\dot\xi_i)$.
//! The roller angles are $\xi_i(t) = \xi_i(t_I) + \int \dot\xi_i$, by quadrature of the analytic
//! rates: a Hermite–Lobatto rule that takes $\dot\xi_i$ and $\ddot\xi_i$ at the samples (computed
//! there anyway) and the rates at one midpoint node per interval (`RollerQuadrature`).
//!
//! **Forces (Example 6).** $B f = w$ with $B_i = [I; [r_i\times]]$, $r_i = c_i - p_o$ in $K_b$
//! (misprint 5), $w = (m\ddot p_o + m g e_z,\ \Theta_b\dot\omega_o + \omega_o\times\Theta_b\omega_o)$,
//! $\Theta_b = \Omega\Theta\Omega^T$; minimum norm $f = B^T(BB^T)^{-1}w$, which fixes the $3m-6$
//! internal force components of the flat output (for m = 3 the paper's $y_i = \lVert f_i\rVert^2$,
//! exported as `y1…ym`). See [`distribution`] for two fingers, where $B$ has rank 5.
//!
//! **Torques** (docs/output-contract.md): $\tau_{i1} = M_{i1}(\ddot q_{i1} + g) + f_{iz}$,
//! $\tau_{i2} = M_{i2}\ddot q_{i2} + f_{iy}$, $\tau_{i3} = M_{i3}\ddot q_{i3} + f_{ix}$,
//! $\tau_{i4} = I_{\mathrm{tip}}\ddot q_{i4} + a_i\cdot(t_i\times f_i)$,
//! $\tau_{i5} = I_{\mathrm{tip}}\ddot q_{i5} + b_i\cdot(t_i\times f_i)$, $M_{ij}$ the mass joint j
//! carries. The derivations are in `docs/special-hand.md`.
//!
//! # The polar singularity of (77)
//! At $\cos\sigma_{i1} = 0$ the chart (77) is singular ($\partial p^o/\partial\sigma_2 = 0$), but
//! the planner needs only the point, the normal and their derivatives *along the planned σ(t)*,
//! which are smooth there, and it solves (69) in a basis built from the normal, not from the chart.
//! So the pole is no singularity of the plan (Example 6 keeps finger 3 on it throughout); it would
//! matter only to recover σ from a contact point, which flathand never does.

pub mod columns;
pub mod distribution;
pub mod surface;

mod description;
mod verify;

pub use columns::{FingerColumns, SpecialHandColumns};
pub use description::{
    ResolvedFinger, ResolvedObject, ResolvedSpecialHand, SpecialFinger, SpecialHand, SpecialPose,
    SpecialStart, SphereObject,
};
pub use verify::verify_table;

use crate::hand::{Angle, ForceMethod, Hand};
use crate::interpolation::{rest_to_rest_coefficients, sample_times, Polynomial};
use crate::plan::{Plan, Structure, Table};
use crate::quadrature::RunningSum;
use crate::rotations::{self, check_chart, rpy_matrix};
use crate::schema::put;
use crate::singular;
use crate::structures::sphere_plane::last_sample_at_or_before;
use crate::verification::GRAVITY;
use crate::{Error, Result};
use nalgebra::{Matrix2, Matrix3, Matrix3x2, SVector, Vector2, Vector3};
use std::sync::Arc;
use surface::SinCosAnchor;
use surface::{Sphere, Surface};

/// Smallest $|n_i\cdot(a_i\times b_i)|$ at which the rolling system (69) is solved
/// (dimensionless; $\det A_i = r^2\,n_i\cdot(a_i\times b_i)$).
///
/// The roller rates are $A_i^{-1}W_i^Tv_i$, so an error in $v_i$ is amplified by up to
/// $1/|n_i\cdot(a_i\times b_i)|$; below 10⁻⁶ the rates (and the torques through $\ddot q_{i4}$)
/// would be both huge and inaccurate, so the plan is refused, as the RPY chart is at
/// [`crate::rotations::CHART_TOLERANCE`].
pub const ROLLER_RANK_TOLERANCE: f64 = 1e-6;

/// Smallest number of quadrature intervals for the roller angles: a coarser sample grid is
/// subdivided (each sample interval into equal parts) so that the accuracy does not depend on
/// the number of samples written. The rule (one interior node per interval, exact to degree 5)
/// and its measured error are documented on `RollerQuadrature` (private): ≤ 4e-14 relative at
/// 200 intervals, 2e-16 on Example 6.
pub const ROLLER_QUADRATURE_INTERVALS: usize = 200;

impl ResolvedFinger {
    /// $Q_i = [a_i\ b_i]$, the roller axes as the columns of a matrix ($K_b$).
    #[inline]
    pub fn roller_matrix(&self) -> Matrix3x2<f64> {
        Matrix3x2::from_columns(&self.roller_axes.map(Vector3::from))
    }

    /// $a_i\times b_i$, the unit normal of the roller axes' plane (the rank of (69) is
    /// $n_i\cdot(a_i\times b_i)$).
    #[inline]
    pub fn roller_normal(&self) -> Vector3<f64> {
        let [a, b] = self.roller_axes.map(Vector3::from);
        a.cross(&b)
    }

    /// The joint torques (docs/output-contract.md) from the joint accelerations `q_ddot` (five
    /// joints), the force `force` the finger applies to the object (N) and the lever
    /// $t_i = c_i - d_i$ (m): N for joints 1–3, N m for the rollers. Joint j carries the masses
    /// $M_{i1} = m_{i1} + m_{i2} + m_{i3} + m_{\mathrm{tip}}$, $M_{i2} = m_{i2} + m_{i3} +
    /// m_{\mathrm{tip}}$, $M_{i3} = m_{i3} + m_{\mathrm{tip}}$.
    pub fn torques(
        &self,
        q_ddot: &[f64; 5],
        force: &Vector3<f64>,
        lever: &Vector3<f64>,
    ) -> [f64; 5] {
        let ([m1, m2, m3], tip) = (self.segment_masses, self.tip_mass);
        let [m1, m2, m3] = [m1 + m2 + m3 + tip, m2 + m3 + tip, m3 + tip];
        let [a, b] = self.roller_axes.map(Vector3::from);
        let moment = lever.cross(force);
        [
            m1 * (q_ddot[0] + GRAVITY) + force.z,
            m2 * q_ddot[1] + force.y,
            m3 * q_ddot[2] + force.x,
            self.tip_inertia * q_ddot[3] + a.dot(&moment),
            self.tip_inertia * q_ddot[4] + b.dot(&moment),
        ]
    }
}

/// The object's motion at one time: pose and its derivatives, orientation matrix, spatial angular
/// velocity and acceleration.
#[derive(Debug, Clone, Copy)]
pub struct ObjectState {
    /// $p_o, \dot p_o, \ddot p_o$ (m, m/s, m/s²).
    pub position: [Vector3<f64>; 3],
    /// RPY angles, rates, accelerations.
    pub angles: [Vector3<f64>; 3],
    /// $\Omega(\varphi_o)$.
    pub rotation: Matrix3<f64>,
    /// $\omega_o$ (10), rad/s, $K_b$.
    pub omega: Vector3<f64>,
    /// $\dot\omega_o$, rad/s², $K_b$.
    pub omega_dot: Vector3<f64>,
    /// The rest-to-rest profile at this time, from which the contact coordinates follow.
    profile: ProfileValue,
}

/// The normalised rest-to-rest profile $s(\tau)$ of (70) (from 0 to 1) and its first two time
/// derivatives at one time. Every component of the flat output is $\chi_I + (\chi_F - \chi_I)s$:
/// the coefficients $a_j$ of (70) "are the same for all trajectories", so one evaluation serves
/// them all.
#[derive(Debug, Clone, Copy)]
struct ProfileValue {
    /// $s, \dot s, \ddot s$.
    s: [f64; 3],
    /// Whether the time is in the second half of the motion, where the value is formed from the
    /// goal, $\chi_F - (\chi_F - \chi_I)(1 - s)$, so that the goal is met exactly.
    tail: bool,
}

impl ProfileValue {
    /// The component from `ends[0]` (at $t_I$) to `ends[1]` (at $t_F$): value, rate, acceleration.
    #[inline]
    fn component(&self, ends: &[f64; 2]) -> [f64; 3] {
        let [from, to] = *ends;
        let delta = to - from;
        let value = if self.tail {
            to - delta * (1.0 - self.s[0])
        } else {
            from + delta * self.s[0]
        };
        [value, delta * self.s[1], delta * self.s[2]]
    }
}

/// One finger's kinematics at one time, all in $K_b$.
#[derive(Debug, Clone, Copy, Default)]
pub struct FingerState {
    /// $\sigma_i, \dot\sigma_i, \ddot\sigma_i$.
    pub sigma: [Vector2<f64>; 3],
    /// Contact point $c_i$ and its first two derivatives.
    pub contact: [Vector3<f64>; 3],
    /// Inward normal $n_i$ and its first two derivatives.
    pub normal: [Vector3<f64>; 3],
    /// Tip centre $d_i$ and its first two derivatives.
    pub tip: [Vector3<f64>; 3],
    /// Roller rates $(\dot q_{i4}, \dot q_{i5})$.
    pub roller_rates: Vector2<f64>,
    /// Roller accelerations $(\ddot q_{i4}, \ddot q_{i5})$.
    pub roller_accelerations: Vector2<f64>,
}

/// The special-morphology hand, ready to plan: its description, the object surface and the flat
/// output's polynomials.
#[derive(Debug, Clone)]
pub struct SpecialHandStructure {
    hand: ResolvedSpecialHand,
    surface: Sphere,
    /// The normalised rest-to-rest profile $s$ of (70), from 0 at $t_I$ to 1 at $t_F$.
    profile: Polynomial,
    /// Start and goal of $x_o, y_o, z_o, \varphi, \theta, \psi$.
    pose: [[f64; 2]; 6],
    /// Start and goal of $\sigma_{i1}, \sigma_{i2}$ per finger.
    contacts: Vec<[[f64; 2]; 2]>,
    /// Middle of the motion, $t_I + T/2$.
    midpoint: f64,
    /// Per finger, the point and inward normal (object frame) of a contact that stays put on the
    /// object (start and goal coordinates equal, so σ is constant): evaluated once, not per sample
    /// and node. `None` for a moving contact.
    fixed_contacts: Vec<Option<FixedContact>>,
    /// The columns of the plan's table and their names.
    columns: SpecialHandColumns,
    names: Arc<[String]>,
}

/// A contact that does not move on the object: its point $p^o_{C_i}$ and inward normal $n^o_i$ in
/// the object frame (m, unit).
#[derive(Debug, Clone, Copy)]
struct FixedContact {
    point: Vector3<f64>,
    normal: Vector3<f64>,
}

/// Reusable per-sample buffers (allocated once per plan).
struct Scratch {
    states: Vec<FingerState>,
    /// $r_i = c_i - p_o$.
    levers: Vec<Vector3<f64>>,
    normals: Vec<Vector3<f64>>,
    forces: Vec<Vector3<f64>>,
}

impl Scratch {
    /// Buffers for `m` fingers.
    fn new(m: usize) -> Self {
        Scratch {
            states: vec![FingerState::default(); m],
            levers: vec![Vector3::zeros(); m],
            normals: vec![Vector3::zeros(); m],
            forces: vec![Vector3::zeros(); m],
        }
    }
}

/// The running quadrature of the roller angles $\xi_i = (q_{i4}, q_{i5})$ of every finger along the
/// sample grid, $\xi_i(t) = \xi_i(t_I) + \int_{t_I}^t \dot\xi_i$.
///
/// # The rule
/// On each interval $[a, b]$, $h = b - a$, $m = (a + b)/2$, the Hermite–Lobatto rule with one
/// interior node
/// $$\int_a^b f \approx \frac{h}{30}\bigl(7 f(a) + 16 f(m) + 7 f(b)\bigr) +
/// \frac{h^2}{60}\bigl(f'(a) - f'(b)\bigr),$$
/// exact for polynomials of degree ≤ 5 (the order of the 3-point Gauss rule), error
/// $\approx h^7 f^{(6)}/604800$. The ends need the rates $\dot\xi_i$ and the accelerations
/// $\ddot\xi_i$, which every sample computes anyway from (69) ([`FingerState`]); so the quadrature
/// costs **one** node per interval, the midpoint, where only the first-order rates are evaluated
/// ([`SpecialHandStructure::roller_rates_first_order`], one object evaluation for all fingers).
/// The interval sums are compensated (Neumaier), so rounding does not grow with the samples.
///
/// # Subdivision and accuracy
/// A grid with fewer than [`ROLLER_QUADRATURE_INTERVALS`] intervals is subdivided (each sample
/// interval into `split` equal parts, their ends evaluated in full), so that the accuracy does not
/// depend on the number of samples written. Measured against an 8-point Gauss–Legendre reference on
/// Example 6, relative to the largest roller angle: 2e-16 at 1001 samples (κ = 4), 4e-15 at 1001
/// samples with κ = 8, and 4e-14 in the worst case, 200 intervals with κ = 8 (the 4-point Gauss rule
/// it replaces: 2e-16, 2e-15, 4e-15). The `roller_quadrature` check (DOP853) of Example 6 stays at
/// 6e-15, below its tolerance 1e-9 and the 1e-12 the plans are held to.
struct RollerQuadrature {
    /// Sub-intervals per sample interval.
    split: usize,
    /// The last grid time reached.
    time: f64,
    /// Per finger, $(\dot\xi_i, \ddot\xi_i)$ at `time` and the compensated sum
    /// $\xi_i$ = `sum + compensation`.
    sums: Vec<RollerSum>,
    /// Per finger, $(\dot\xi_i, \ddot\xi_i)$ at a sub-interval end (coarse grids).
    next: Vec<[Vector2<f64>; 2]>,
    /// Per finger, the rates at the midpoint node.
    middle: Vec<Vector2<f64>>,
    /// Per finger, the roller angles at `time` (the last sample reached).
    angles: Vec<Vector2<f64>>,
}

/// One finger's running quadrature in [`RollerQuadrature`].
#[derive(Debug, Clone, Copy)]
struct RollerSum {
    /// $(\dot\xi_i, \ddot\xi_i)$ at the last grid time reached.
    end: [Vector2<f64>; 2],
    /// The compensated sum of the roller angles.
    sum: RunningSum<2>,
}

impl RollerQuadrature {
    /// Starts from the roller angles `angles` (one pair per finger, rad) with `split`
    /// sub-intervals per sample interval (at least 1).
    fn new(angles: Vec<Vector2<f64>>, split: usize) -> Self {
        let m = angles.len();
        RollerQuadrature {
            split: split.max(1),
            time: f64::NAN,
            sums: angles
                .iter()
                .map(|&start| RollerSum {
                    end: [Vector2::zeros(); 2],
                    sum: RunningSum::new(start),
                })
                .collect(),
            next: vec![[Vector2::zeros(); 2]; m],
            middle: vec![Vector2::zeros(); m],
            angles,
        }
    }

    /// The first sample, at time `t`, with the finger states there.
    fn begin(&mut self, t: f64, states: &[FingerState]) {
        self.time = t;
        for (sum, s) in self.sums.iter_mut().zip(states) {
            sum.end = [s.roller_rates, s.roller_accelerations];
        }
    }

    /// Integrates up to the next sample, at time `t`, with the finger states there; `tracks` are
    /// the plan's.
    ///
    /// # Errors
    /// [`Error::Singular`] at the first node (sub-interval end or midpoint) where (69) loses rank or
    /// the RPY chart is left.
    fn advance(
        &mut self,
        structure: &SpecialHandStructure,
        t: f64,
        states: &[FingerState],
        tracks: &mut Tracks,
    ) -> Result<()> {
        let from = self.time;
        for j in 1..self.split {
            let b = from + (t - from) * (j as f64 / self.split as f64);
            let end = structure.object_motion(b, |angles| tracks.rpy.kinematics(angles, b))?;
            let mut s = FingerState::default();
            for (i, next) in self.next.iter_mut().enumerate() {
                structure.finger_state_into(i, b, &end, &mut s, &mut tracks.contacts[i])?;
                *next = [s.roller_rates, s.roller_accelerations];
            }
            structure.node_rates(0.5 * (self.time + b), tracks, &mut self.middle)?;
            let next = std::mem::take(&mut self.next);
            self.accumulate(b, next.iter().copied());
            self.next = next;
        }
        structure.node_rates(0.5 * (self.time + t), tracks, &mut self.middle)?;
        self.accumulate(
            t,
            states
                .iter()
                .map(|s| [s.roller_rates, s.roller_accelerations]),
        );
        for (angle, sum) in self.angles.iter_mut().zip(&self.sums) {
            *angle = sum.sum.value();
        }
        Ok(())
    }

    /// Adds the rule's piece of the interval from `time` to `b` (the midpoint rates in `middle`,
    /// the rates and accelerations at `b` in `ends`, one per finger) and moves to `b`.
    fn accumulate(&mut self, b: f64, ends: impl Iterator<Item = [Vector2<f64>; 2]>) {
        let h = b - self.time;
        let (weight, slope_weight) = (h / 30.0, h * h / 60.0);
        for ((sum, middle), [fb, db]) in self.sums.iter_mut().zip(&self.middle).zip(ends) {
            let [fa, da] = sum.end;
            let piece = (7.0 * (fa + fb) + 16.0 * middle) * weight + (da - db) * slope_weight;
            sum.sum.add(&piece);
            sum.end = [fb, db];
        }
        self.time = b;
    }
}

/// The sines and cosines of the RPY angles, computed once for $\Omega$ (79), $\omega$ (10) and
/// $\dot\omega$ by the `_from` forms of [`crate::rotations::rpy_matrix`],
/// [`crate::rotations::angular_velocity`] and [`crate::rotations::angular_acceleration`] (so with
/// the sines and cosines of `sin_cos` the results are the same to the bit, test
/// `rpy_kinematics_match_rotations`); those functions call `sin_cos` again for each, and this is
/// the inner loop of the plan. Along a plan the sines and cosines come from [`RpyAnchors`], equal
/// to `sin_cos` to rounding.
#[derive(Debug, Clone, Copy)]
struct RpyKinematics {
    sf: f64,
    cf: f64,
    st: f64,
    ct: f64,
    sp: f64,
    cp: f64,
}

impl RpyKinematics {
    /// The kinematics of `angles` = (φ, θ, ψ) at time `t`, with `sin_cos`.
    ///
    /// # Errors
    /// As [`RpyKinematics::checked`].
    #[inline]
    fn exact(angles: &Vector3<f64>, t: f64) -> Result<Self> {
        let trig = [
            angles[0].sin_cos(),
            angles[1].sin_cos(),
            angles[2].sin_cos(),
        ];
        Self::checked(angles, trig, t)
    }

    /// The kinematics of `angles` = (φ, θ, ψ) with their sines and cosines `trig`, at time `t`.
    ///
    /// # Errors
    /// As [`check_chart`], which decides whenever |cos θ| is near
    /// [`crate::rotations::CHART_TOLERANCE`].
    #[inline]
    fn checked(angles: &Vector3<f64>, trig: [(f64, f64); 3], t: f64) -> Result<Self> {
        let [(sf, cf), (st, ct), (sp, cp)] = trig;
        // near the threshold (or NaN) check_chart decides and gives the error
        if ct.abs() < 2.0 * crate::rotations::CHART_TOLERANCE || ct.is_nan() {
            check_chart(angles[1], t)?;
        }
        Ok(RpyKinematics {
            sf,
            cf,
            st,
            ct,
            sp,
            cp,
        })
    }

    /// $\Omega = R_z(\varphi) R_y(\theta) R_x(\psi)$ ([`rotations::rpy_matrix_from`]).
    fn rotation(&self) -> Matrix3<f64> {
        rotations::rpy_matrix_from((self.sf, self.cf), (self.st, self.ct), (self.sp, self.cp))
    }

    /// $\omega$ for the RPY `rates` ([`rotations::angular_velocity_from`]).
    fn omega(&self, rates: &Vector3<f64>) -> Vector3<f64> {
        rotations::angular_velocity_from((self.sf, self.cf), (self.st, self.ct), rates)
    }

    /// $\dot\omega$ for the RPY `rates` and `accelerations`
    /// ([`rotations::angular_acceleration_from`]).
    fn omega_dot(&self, rates: &Vector3<f64>, accelerations: &Vector3<f64>) -> Vector3<f64> {
        rotations::angular_acceleration_from(
            (self.sf, self.cf),
            (self.st, self.ct),
            rates,
            accelerations,
        )
    }
}

/// The sines and cosines of the RPY angles along a plan (samples and quadrature nodes, in time
/// order), one [`SinCosAnchor`] per angle: equal to `sin_cos` ([`RpyKinematics::exact`]) to
/// rounding, without a `sin_cos` per evaluation. The values depend on the angles alone,
/// not on the evaluations before (so [`Structure::row_at`] reproduces the samples bit for bit).
#[derive(Debug, Clone, Copy, Default)]
struct RpyAnchors {
    /// φ, θ, ψ.
    anchors: [SinCosAnchor; 3],
}

impl RpyAnchors {
    /// The kinematics of `angles` at time `t`.
    ///
    /// # Errors
    /// As [`RpyKinematics::checked`].
    #[inline]
    fn kinematics(&mut self, angles: &Vector3<f64>, t: f64) -> Result<RpyKinematics> {
        let trig = std::array::from_fn(|k| self.anchors[k].sin_cos(angles[k]));
        RpyKinematics::checked(angles, trig, t)
    }
}

/// What the surface keeps of one contact between evaluations ([`Surface::Track`]).
type SurfaceTrack = <Sphere as Surface>::Track;

/// The trigonometry a plan carries from one evaluation to the next, in time order (samples and
/// quadrature nodes, [`SinCosAnchor`]): the RPY anchors and each contact's surface track.
#[derive(Debug, Clone)]
struct Tracks {
    rpy: RpyAnchors,
    contacts: Vec<SurfaceTrack>,
}

impl Tracks {
    /// Fresh tracks for `m` contacts.
    fn new(m: usize) -> Self {
        Tracks {
            rpy: RpyAnchors::default(),
            contacts: vec![SurfaceTrack::default(); m],
        }
    }
}

impl SpecialHandStructure {
    /// Builds the structure from a hand description ([`SpecialHand::resolve`] here).
    ///
    /// # Errors
    /// As [`SpecialHand::resolve`], and for a κ the rest-to-rest polynomial (70) cannot have.
    pub fn new(hand: &SpecialHand) -> Result<Self> {
        let hand = hand.resolve()?;
        let m = &hand.motion;
        let a = rest_to_rest_coefficients(m.kappa)?;
        let profile =
            Polynomial::from_rest_to_rest_coefficients(m.start_time, m.duration, 0.0, 1.0, &a)?;
        let midpoint = m.start_time + 0.5 * m.duration;
        let (s, g) = (&hand.start, &hand.goal);
        let pose = std::array::from_fn(|k| match k {
            0..3 => [s.position[k], g.position[k]],
            _ => [s.orientation[k - 3], g.orientation[k - 3]].map(Angle::radians),
        });
        let contacts: Vec<[[f64; 2]; 2]> = s
            .contacts
            .iter()
            .zip(&g.contacts)
            .map(|(from, to)| [0, 1].map(|j| [from[j].radians(), to[j].radians()]))
            .collect();
        let (columns, names) = SpecialHandColumns::shared(hand.fingers.len())?;
        let surface = Sphere {
            radius: hand.object.radius,
        };
        let fixed_contacts = contacts
            .iter()
            .map(|[s1, s2]| {
                (s1[0] == s1[1] && s2[0] == s2[1]).then(|| {
                    let (point, normal) = surface.point_and_normal(&Vector2::new(s1[0], s2[0]));
                    FixedContact {
                        point: point.value,
                        normal: normal.value,
                    }
                })
            })
            .collect();
        Ok(SpecialHandStructure {
            surface,
            hand,
            profile,
            pose,
            contacts,
            midpoint,
            fixed_contacts,
            columns,
            names,
        })
    }

    /// The resolved hand.
    pub fn hand(&self) -> &ResolvedSpecialHand {
        &self.hand
    }

    /// The object's surface.
    pub fn surface(&self) -> &Sphere {
        &self.surface
    }

    /// The object's motion at time t (s).
    ///
    /// # Errors
    /// [`Error::Singular`] when the pitch comes within [`crate::rotations::CHART_TOLERANCE`] of
    /// ±π/2 (the RPY chart).
    #[inline]
    pub fn object_state(&self, t: f64) -> Result<ObjectState> {
        self.object_motion(t, |angles| RpyKinematics::exact(angles, t))
    }

    /// [`SpecialHandStructure::object_state`] with the RPY kinematics of the angles by
    /// `kinematics` (along a plan, [`RpyAnchors::kinematics`]).
    #[inline]
    fn object_motion(
        &self,
        t: f64,
        kinematics: impl FnOnce(&Vector3<f64>) -> Result<RpyKinematics>,
    ) -> Result<ObjectState> {
        let profile = ProfileValue {
            s: self.profile.derivatives::<3>(t),
            tail: t > self.midpoint,
        };
        let d: [[f64; 3]; 6] = std::array::from_fn(|k| profile.component(&self.pose[k]));
        let vector = |order: usize, first: usize| {
            Vector3::new(d[first][order], d[first + 1][order], d[first + 2][order])
        };
        let position = [vector(0, 0), vector(1, 0), vector(2, 0)];
        let angles = [vector(0, 3), vector(1, 3), vector(2, 3)];
        let rpy = kinematics(&angles[0])?;
        Ok(ObjectState {
            position,
            angles,
            rotation: rpy.rotation(),
            omega: rpy.omega(&angles[1]),
            omega_dot: rpy.omega_dot(&angles[1], &angles[2]),
            profile,
        })
    }

    /// Finger `i`'s (0-based) kinematics at time `t` for the object state `object`: contact,
    /// normal, tip centre with two derivatives, and the roller rates and accelerations from (69).
    ///
    /// # Errors
    /// [`Error::Singular`] naming the finger and the time when (69) loses rank.
    pub fn finger_state(&self, i: usize, t: f64, object: &ObjectState) -> Result<FingerState> {
        let mut state = FingerState::default();
        self.finger_state_into(i, t, object, &mut state, &mut SurfaceTrack::default())?;
        Ok(state)
    }

    /// [`SpecialHandStructure::finger_state`], written into `state` (the plan reuses one buffer
    /// per finger from sample to sample), with the contact's surface track `track` (the plan's).
    #[inline]
    fn finger_state_into(
        &self,
        i: usize,
        t: f64,
        object: &ObjectState,
        state: &mut FingerState,
        track: &mut SurfaceTrack,
    ) -> Result<()> {
        let finger = &self.hand.fingers[i];
        let s1 = object.profile.component(&self.contacts[i][0]);
        let s2 = object.profile.component(&self.contacts[i][1]);
        state.sigma = [
            Vector2::new(s1[0], s2[0]),
            Vector2::new(s1[1], s2[1]),
            Vector2::new(s1[2], s2[2]),
        ];
        // The contact vector r_i = c_i − p_o and the inward normal n_i with their derivatives (K_b),
        // and the slip of (69), v_i = ṗ_o + ω_o × r_i − ḋ_i, with its derivative. By (44)
        // ḋ_i = ṗ_o + ṙ_i − r ṅ_i, and ṙ_i = ω_o × r_i + g_i with g_i = Ω ṗ^o_{C_i} the contact's
        // glide over the object, so v_i = r ṅ_i − g_i and v̇_i = r n̈_i − ω_o × g_i − Ω p̈^o_{C_i}
        // (a contact fixed on the object has no glide).
        let radius = finger.tip_radius;
        let (r, normal, slip, slip_dot) = match &self.fixed_contacts[i] {
            Some(fixed) => {
                let normal = rigid_to_base(object, &fixed.normal);
                let (slip, slip_dot) = (radius * normal[1], radius * normal[2]);
                (rigid_to_base(object, &fixed.point), normal, slip, slip_dot)
            }
            None => {
                let (point, inward) = self.surface.point_and_normal_along(&state.sigma, track);
                let (r, [glide, glide_dot]) = object_to_base(object, &point);
                let (normal, _) = object_to_base(object, &inward);
                let slip = radius * normal[1] - glide;
                let slip_dot = radius * normal[2] - object.omega.cross(&glide) - glide_dot;
                (r, normal, slip, slip_dot)
            }
        };
        let p = &object.position;
        for k in 0..3 {
            state.contact[k] = p[k] + r[k];
            state.tip[k] = state.contact[k] - radius * normal[k];
        }
        state.normal = normal;
        // (69) in the tangent basis (w1, w2) of n_i: with t_i = r n_i, n × w1 = w2 and
        // n × w2 = −w1, A_i = −W^T [t_i×] Q_i = r [[a·w2, b·w2], [−a·w1, −b·w1]].
        let (w1, w2) = tangent_basis(&normal[0]);
        let q = &finger.roller_matrix();
        let (a, b) = (q.column(0), q.column(1));
        let system = radius * Matrix2::new(a.dot(&w2), b.dot(&w2), -a.dot(&w1), -b.dot(&w1));
        let rank = normal[0].dot(&finger.roller_normal());
        if rank.is_nan() || rank.abs() < ROLLER_RANK_TOLERANCE {
            return Err(roller_rank_error(i, t, &normal[0], rank));
        }
        let inverse = inverse_2x2(&system);
        let rates = inverse * Vector2::new(w1.dot(&slip), w2.dot(&slip));
        let tip_omega = q * rates;
        let rhs = slip_dot + (radius * normal[1]).cross(&tip_omega);
        state.roller_rates = rates;
        state.roller_accelerations = inverse * Vector2::new(w1.dot(&rhs), w2.dot(&rhs));
        Ok(())
    }

    /// The roller rates $(\dot q_{i4}, \dot q_{i5})$ of finger `i` at time `t`: the integrand of the
    /// integral variables.
    pub fn roller_rates(&self, i: usize, t: f64) -> Result<Vector2<f64>> {
        let object = self.object_state(t)?;
        Ok(self.finger_state(i, t, &object)?.roller_rates)
    }

    /// The roller rates of finger `i` at time `t` from first-order kinematics only — the integrand
    /// of the quadrature, evaluated at every node, so written for speed and without a tangent
    /// basis. Crossing the rolling condition $\omega_{\mathrm{tip}}\times(r n) = v$ with $n$ gives
    /// $r(\omega_{\mathrm{tip}} - (n\cdot\omega_{\mathrm{tip}})n) = n\times v$; with
    /// $\omega_{\mathrm{tip}} = Q\dot\xi$, $Q^TQ = I$ and $g = Q^Tn$ this is
    /// $(I - gg^T)\dot\xi = Q^T(n\times v)/r$, solved by Sherman–Morrison:
    /// $\dot\xi = h + g\,(g\cdot h)/(1 - \lVert g\rVert^2)$, $h = Q^T(n\times v)/r$, where
    /// $1 - \lVert g\rVert^2 = (n\cdot(a\times b))^2$ — the same rank condition as (69). Here
    /// $v = \dot p_o + \omega_o\times r_i - \dot d_i = r\dot n_i - \Omega\dot p^o_{C_i}$ (the
    /// velocity of the tip centre cancels the object's rigid motion). The exported rates come from
    /// the (69) form of [`SpecialHandStructure::finger_state`]; the verification's
    /// re-integration, which uses those, checks that both agree.
    #[inline]
    fn roller_rates_first_order(
        &self,
        i: usize,
        t: f64,
        object: &ObjectState,
        track: &mut SurfaceTrack,
    ) -> Result<Vector2<f64>> {
        let finger = &self.hand.fingers[i];
        let rotation = &object.rotation;
        let (n, slip) = match &self.fixed_contacts[i] {
            // a contact that stays put on the object: σ̇ = 0, no glide
            Some(fixed) => {
                let n = rotation * fixed.normal;
                (n, finger.tip_radius * object.omega.cross(&n))
            }
            None => {
                let s1 = object.profile.component(&self.contacts[i][0]);
                let s2 = object.profile.component(&self.contacts[i][1]);
                let ([_, point_rate], [normal, normal_rate]) = self.surface.point_and_normal_rates(
                    &Vector2::new(s1[0], s2[0]),
                    &Vector2::new(s1[1], s2[1]),
                    track,
                );
                let n = rotation * normal;
                let n_dot = object.omega.cross(&n) + rotation * normal_rate;
                (n, finger.tip_radius * n_dot - rotation * point_rate)
            }
        };
        let q = &finger.roller_matrix();
        let g = q.transpose() * n;
        let det = 1.0 - g.norm_squared();
        if det.is_nan() || det < ROLLER_RANK_TOLERANCE * ROLLER_RANK_TOLERANCE {
            // the (69) form reports the loss of rank with its details
            let object = self.object_state(t)?;
            self.finger_state(i, t, &object)?;
        }
        let h = q.transpose() * n.cross(&slip) / finger.tip_radius;
        Ok(h + g * (g.dot(&h) / det))
    }

    /// The rates $\dot\xi_i$ of every finger at the quadrature node `t` (first order, one object
    /// evaluation shared by the fingers), into `out`, with the plan's `tracks`.
    fn node_rates(&self, t: f64, tracks: &mut Tracks, out: &mut [Vector2<f64>]) -> Result<()> {
        let object = self.object_motion(t, |angles| tracks.rpy.kinematics(angles, t))?;
        for (i, (rates, track)) in out.iter_mut().zip(&mut tracks.contacts).enumerate() {
            *rates = self.roller_rates_first_order(i, t, &object, track)?;
        }
        Ok(())
    }

    /// The force-distribution problems of the plan, one per sample: the blocks $B_i$ of Example 6
    /// (with $r_i$ in $K_b$), the inward normals and the wrench the motion requires.
    pub fn force_samples(&self) -> Result<crate::forces::ForceSamples<6, 3>> {
        let motion = &self.hand.motion;
        let m = self.hand.fingers.len();
        let mut samples = crate::forces::ForceSamples::with_capacity(m, motion.samples);
        for t in sample_times(motion.start_time, motion.duration, motion.samples) {
            self.push_force_sample(t, &mut samples)?;
        }
        Ok(samples)
    }

    /// Appends to `samples` the force-distribution problem at time `t` (one sample of
    /// [`SpecialHandStructure::force_samples`]).
    fn push_force_sample(
        &self,
        t: f64,
        samples: &mut crate::forces::ForceSamples<6, 3>,
    ) -> Result<()> {
        let mut state = FingerState::default();
        let object = self.object_state(t)?;
        for i in 0..self.hand.fingers.len() {
            self.finger_state_into(i, t, &object, &mut state, &mut SurfaceTrack::default())?;
            samples.blocks.push(crate::forces::spatial_block(
                &(state.contact[0] - object.position[0]),
            ));
            samples.normals.push(state.normal[0]);
        }
        samples.times.push(t);
        samples.wrenches.push(self.required_wrench(&object));
        Ok(())
    }

    /// The wrench (Example 6) the contact forces must produce at object state `object`:
    /// $(m\ddot p_o + m g e_z,\ \Theta_b\dot\omega_o + \omega_o\times\Theta_b\omega_o)$ (N, N m,
    /// $K_b$), $\Theta_b = \Omega\Theta\Omega^T$. The moment is formed in the object frame, where
    /// $\Theta$ is diagonal: $\Omega\,(\Theta\dot\omega' + \omega'\times\Theta\omega')$ with
    /// $\omega' = \Omega^T\omega_o$, $\dot\omega' = \Omega^T\dot\omega_o$.
    pub fn required_wrench(&self, object: &ObjectState) -> SVector<f64, 6> {
        let mass = self.hand.object.mass;
        let force = mass * (object.position[2] + Vector3::new(0.0, 0.0, GRAVITY));
        let principal = Vector3::from(self.hand.object.inertia);
        let omega = object.rotation.tr_mul(&object.omega);
        let omega_dot = object.rotation.tr_mul(&object.omega_dot);
        let moment = object.rotation
            * (principal.component_mul(&omega_dot) + omega.cross(&principal.component_mul(&omega)));
        SVector::<f64, 6>::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    }

    /// The profile's value and rate (its acceleration left zero) at time t.
    #[inline]
    fn profile_value(&self, t: f64) -> ProfileValue {
        let [s, s_dot] = self.profile.derivatives::<2>(t);
        ProfileValue {
            s: [s, s_dot, 0.0],
            tail: t > self.midpoint,
        }
    }

    /// The roller-plane condition $n_i\cdot(a_i\times b_i)$ of finger `i` (0-based) at time `t`
    /// (dimensionless; (69) has $\det A_i = r^2\,n_i\cdot(a_i\times b_i)$), from the flat output
    /// at t, at any pitch (the forward RPY map (79) has no singularity).
    pub fn roller_plane_value(&self, i: usize, t: f64) -> f64 {
        let profile = self.profile_value(t);
        let angles = Vector3::from_fn(|k, _| profile.component(&self.pose[3 + k])[0]);
        let inward = match &self.fixed_contacts[i] {
            Some(fixed) => fixed.normal,
            None => {
                let sigma = Vector2::new(
                    profile.component(&self.contacts[i][0])[0],
                    profile.component(&self.contacts[i][1])[0],
                );
                self.surface.inward_normal(&sigma).value
            }
        };
        (rpy_matrix(&angles) * inward).dot(&self.hand.fingers[i].roller_normal())
    }

    /// The object's inertia in its own frame (diagonal: the principal moments), kg m².
    pub fn inertia(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::from(self.hand.object.inertia))
    }

    /// The planner's kinematics at time `t`: the object's motion, and every finger's state into
    /// `states` (the first finger whose rolling system (69) loses rank is reported), the
    /// trigonometry from `tracks` (whose values depend on the angles alone, [`SinCosAnchor`]).
    ///
    /// # Errors
    /// [`Error::Singular`] outside the RPY chart or where (69) loses rank at `t`.
    #[inline]
    fn kinematics_at(
        &self,
        t: f64,
        tracks: &mut Tracks,
        states: &mut [FingerState],
    ) -> Result<ObjectState> {
        let object = self.object_motion(t, |angles| tracks.rpy.kinematics(angles, t))?;
        for (i, (state, track)) in states.iter_mut().zip(&mut tracks.contacts).enumerate() {
            self.finger_state_into(i, t, &object, state, track)?;
        }
        Ok(object)
    }

    /// The roller quadrature's sub-intervals per sample interval and their length (s): a sample
    /// interval $T/(N-1)$ split into `ROLLER_QUADRATURE_INTERVALS`/(N − 1) parts, rounded up.
    fn roller_split(&self) -> (usize, f64) {
        let motion = &self.hand.motion;
        let intervals = motion.samples.saturating_sub(1).max(1);
        let split = ROLLER_QUADRATURE_INTERVALS.div_ceil(intervals);
        (split, motion.duration / (intervals * split) as f64)
    }

    /// One row of the trajectory at time `t` into `row` (by the handles of [`SpecialHandColumns`]),
    /// from the object state `object`, the finger states already in `scratch.states` at that time
    /// and the roller angles `angles`.
    ///
    /// The contact forces are `forces` when given (computed for all samples beforehand, as the
    /// friction-cone method does), otherwise they are distributed here sample by sample.
    fn sample(
        &self,
        t: f64,
        object: &ObjectState,
        angles: &[Vector2<f64>],
        forces: Option<&[Vector3<f64>]>,
        scratch: &mut Scratch,
        row: &mut [f64],
    ) -> Result<()> {
        for (i, state) in scratch.states.iter().enumerate() {
            scratch.levers[i] = state.contact[0] - object.position[0];
            scratch.normals[i] = state.normal[0];
        }
        match forces {
            Some(given) => scratch.forces.copy_from_slice(given),
            None => distribution::contact_forces(
                &self.hand.forces,
                &scratch.levers,
                &scratch.normals,
                &self.required_wrench(object),
                &mut scratch.forces,
                t,
            )?,
        }
        let c = &self.columns;
        row[c.t] = t;
        for order in 0..3 {
            put(row, c.position[order], object.position[order].into());
            put(row, c.angles[order], object.angles[order].into());
        }
        put(row, c.omega, object.omega.into());
        for (i, (columns, finger)) in c.fingers.iter().zip(&self.hand.fingers).enumerate() {
            let (s, f, n) = (&scratch.states[i], &scratch.forces[i], &scratch.normals[i]);
            // the joints (44) from the tip centre, then the roller angles, with their derivatives
            let bases = [finger.base.into(), Vector3::zeros(), Vector3::zeros()];
            let rollers = [&angles[i], &s.roller_rates, &s.roller_accelerations];
            let mut q = [[0.0; 5]; 3];
            for (order, (base, rollers)) in bases.iter().zip(rollers).enumerate() {
                put(row, columns.sigma[order], s.sigma[order].into());
                let d = s.tip[order] - base;
                q[order] = [d.z, d.y, d.x, rollers[0], rollers[1]];
                put(row, columns.joints[order], q[order]);
            }
            put(row, columns.contact, s.contact[0].into());
            put(row, columns.force, (*f).into());
            let lever = s.contact[0] - s.tip[0];
            put(row, columns.torques, finger.torques(&q[2], f, &lever));
            let norm = f.norm();
            let cosine = if norm > 0.0 { f.dot(n) / norm } else { 0.0 };
            put(row, columns.cosine.map(|c| [c]), [cosine]);
            put(row, columns.tip, s.tip[0].into());
            put(row, columns.normal, (*n).into());
            put(row, columns.squared_force.map(|c| [c]), [f.norm_squared()]);
        }
        Ok(())
    }
}

impl Structure for SpecialHandStructure {
    fn plan(&self) -> Result<Plan> {
        let motion = &self.hand.motion;
        let times = sample_times(motion.start_time, motion.duration, motion.samples);
        let m = self.hand.fingers.len();
        let mut scratch = Scratch::new(m);
        let mut table = Table::with_shared_names(Arc::clone(&self.names), times.len());
        // Minimum-norm forces are distributed inside the sample loop; friction-cone forces are one
        // cone program per sample, solved for all samples at once (in parallel chunks).
        let (all_forces, counts) = match &self.hand.forces {
            ForceMethod::MinNorm {} => (
                None,
                crate::forces::SolverCounts {
                    method: "min_norm".into(),
                    solved: times.len(),
                    ..Default::default()
                },
            ),
            method => {
                let (forces, counts) =
                    crate::forces::distribute_plan(method, &self.force_samples()?)?;
                (Some(forces), counts)
            }
        };
        // The roller angles are integrated along with the samples, from the rates and accelerations
        // the samples compute anyway (RollerQuadrature).
        let start = self.hand.start_roller_angles.iter();
        let start = start
            .map(|a| Vector2::from(a.map(Angle::radians)))
            .collect();
        let mut rollers = RollerQuadrature::new(start, self.roller_split().0);
        let mut tracks = Tracks::new(m);
        let mut watch = SingularWatch::new(self);
        for (k, &t) in times.iter().enumerate() {
            let object = self.kinematics_at(t, &mut tracks, &mut scratch.states)?;
            watch.sample(self, t, object.profile.s[1], &scratch.states)?;
            if k == 0 {
                rollers.begin(t, &scratch.states);
            } else {
                rollers.advance(self, t, &scratch.states, &mut tracks)?;
            }
            let given = all_forces.as_ref().map(|f| &f[k * m..(k + 1) * m]);
            let row = table.push_zeroed_row();
            self.sample(t, &object, &rollers.angles, given, &mut scratch, row)?;
        }
        let hand = Hand::SpecialHand(self.hand.description());
        Ok(Plan::new(hand, table).with_force_solver(counts))
    }

    /// The row at time `t` as the planner computes a sample: the flat output's polynomials at `t`,
    /// the kinematics and the rolling system (69) there ([`SpecialHandStructure::kinematics_at`],
    /// with the checks of a sample: the RPY chart and the rank of (69) at `t`); the roller angles
    /// continued from the last sample $t_k \le t$ of `plan` by the planner's Hermite–Lobatto rule
    /// (`RollerQuadrature`) on sub-intervals of $[t_k, t]$ no longer than the planner's; the
    /// contact forces distributed at `t` alone (minimum norm, or one friction-cone program). At
    /// $t = t_k$ it is row k: the kinematics bit for bit, friction-cone forces to the solver's
    /// tolerance.
    ///
    /// # Errors
    /// [`Error::Column`] when `plan` is not a table of this hand or has no sample at or before
    /// `t`; [`Error::Singular`] at a `t` outside the RPY chart or where (69) loses rank; the errors
    /// of the force distribution at `t`.
    fn row_at(&self, t: f64, plan: &Table) -> Result<Vec<f64>> {
        let c = &self.columns;
        let k = last_sample_at_or_before(plan, &self.names, c.t, t)?;
        let (t_k, from) = (plan.value(k, c.t), plan.row(k));
        let m = self.hand.fingers.len();
        let mut scratch = Scratch::new(m);
        let object = self.kinematics_at(t, &mut Tracks::new(m), &mut scratch.states)?;
        let start: Vec<Vector2<f64>> = (c.fingers.iter())
            .map(|f| Vector2::new(from[f.joints[0][3]], from[f.joints[0][4]]))
            .collect();
        let angles = if t == t_k {
            start
        } else {
            let (split, length) = self.roller_split();
            let pieces = ((t - t_k) / length).ceil().clamp(1.0, split as f64) as usize;
            let mut rollers = RollerQuadrature::new(start, pieces);
            let (mut tracks, mut states) = (Tracks::new(m), vec![FingerState::default(); m]);
            self.kinematics_at(t_k, &mut tracks, &mut states)?;
            rollers.begin(t_k, &states);
            rollers.advance(self, t, &scratch.states, &mut tracks)?;
            rollers.angles
        };
        let forces = match &self.hand.forces {
            ForceMethod::MinNorm {} => None,
            method => {
                let mut problem = crate::forces::ForceSamples::with_capacity(m, 1);
                self.push_force_sample(t, &mut problem)?;
                Some(crate::forces::distribute(method, &problem)?.0)
            }
        };
        let mut row = vec![0.0; self.names.len()];
        self.sample(
            t,
            &object,
            &angles,
            forces.as_deref(),
            &mut scratch,
            &mut row,
        )?;
        Ok(row)
    }
}

/// The singular sets of the plan watched *between* the samples (the samples themselves are checked
/// where they are computed): the roller-plane condition $f_i(t) = n_i(t)\cdot(a_i\times b_i)$ of
/// every finger and cos θ of the RPY chart (docs/special-hand.md, "Singular sets between samples").
///
/// **Roller plane.** $n_i = \Omega\,n^o(\sigma_i)$ gives $\dot f_i = (\omega_o\times n_i +
/// \Omega\dot n^o)\cdot(a_i\times b_i)$ with $|a_i\times b_i| = 1$, $|\omega_o| \le |\dot\varphi| +
/// |\dot\theta| + |\dot\psi|$ ((10): ω is a sum of the three rates times unit axes) and, for the
/// sphere (77), $|\dot n^o|^2 = \dot\sigma_1^2 + \cos^2\sigma_1\,\dot\sigma_2^2$. Every flat
/// output component is start + Δ·s(t), so $|\dot f_i| \le W_i\,\dot s(t)$ with
/// $W_i = |\Delta\varphi| + |\Delta\theta| + |\Delta\psi| + |\Delta\sigma_{i1}| +
/// |\Delta\sigma_{i2}|$ (no σ terms for a contact fixed on the object). The rest-to-rest profile has
/// $\dot s = C\tau^\kappa(1-\tau)^\kappa \ge 0$ ([`rest_to_rest_coefficients`]), largest at the
/// midpoint and monotone on each side of it, so the maximum of $\dot s$ on $[a, b]$ is $\dot s$ at
/// an end of $[a, b]$ or at the midpoint. With that bound `singular::search` certifies or refuses
/// each interval, from an anchor sample to the first sample past its horizon
/// ([`SingularWatch::sample_past_horizon`]), so that a plan far from the singular sets screens one
/// interval per many samples.
///
/// **cos θ.** θ(t) = θ_I + Δθ s(t) with s increasing from 0 to 1, so θ passes every value between
/// θ_I and θ_F exactly once: cos θ vanishes inside the plan exactly when some π/2 + kπ lies strictly
/// between them, at the time where θ(t) equals it (found once, by bisection on the planner's own
/// θ(t)); a θ that only approaches π/2 is closest at an end, which is a sample.
struct SingularWatch {
    /// $W_i$ per finger.
    weights: Vec<f64>,
    /// $\dot s$ at the midpoint of the motion (its maximum).
    peak_rate: f64,
    /// Where θ(t) crosses π/2 + kπ (the first such time), with the crossed value.
    chart_crossing: Option<(f64, f64)>,
    /// The anchor, the last sample screened: time, $\dot s$, $f_i$ per finger (NaN time before the
    /// first sample).
    anchor_time: f64,
    anchor_rate: f64,
    anchor: Vec<f64>,
    /// $f_i$ per finger at the sample being screened (a buffer swapped with `anchor`).
    current: Vec<f64>,
    /// No $|f_i|$ reaches the tolerance between the anchor and this time (s), and the chart is not
    /// crossed before it: the samples up to it are not screened.
    horizon: f64,
}

impl SingularWatch {
    /// The bounds of `structure`'s plan, and its chart crossing if any.
    fn new(structure: &SpecialHandStructure) -> Self {
        let pose = &structure.pose;
        let turn: f64 = pose[3..6].iter().map(|[a, b]| (b - a).abs()).sum();
        let weights = structure
            .contacts
            .iter()
            .zip(&structure.fixed_contacts)
            .map(|([s1, s2], fixed)| {
                turn + if fixed.is_some() {
                    0.0
                } else {
                    (s1[1] - s1[0]).abs() + (s2[1] - s2[0]).abs()
                }
            })
            .collect();
        let peak_rate = structure.profile.derivatives::<2>(structure.midpoint)[1];
        let [theta_start, theta_goal] = pose[4];
        let motion = &structure.hand.motion;
        let theta = |t: f64| structure.profile_value(t).component(&pose[4])[0];
        let chart_crossing = singular::monotone_chart_crossing(
            theta,
            (motion.start_time, theta_start),
            (motion.start_time + motion.duration, theta_goal),
        );
        SingularWatch {
            weights,
            peak_rate,
            chart_crossing,
            anchor_time: f64::NAN,
            anchor_rate: 0.0,
            anchor: vec![0.0; structure.hand.fingers.len()],
            current: vec![0.0; structure.hand.fingers.len()],
            horizon: f64::NEG_INFINITY,
        }
    }

    /// The sample at time `t` (profile rate `rate`, finger states `states`, already checked at
    /// `t`). Samples up to the horizon are skipped (one comparison); the first sample past it
    /// screens the whole interval from the anchor (`singular::certified`), and the search runs out
    /// of line only where the screen does not certify it or the chart is crossed in it.
    ///
    /// # Errors
    /// [`Error::SingularSet`] at the first time of the interval where a finger's $|f_i|$ is below
    /// [`ROLLER_RANK_TOLERANCE`] or θ crosses π/2 + kπ, whichever comes first.
    #[inline]
    fn sample(
        &mut self,
        structure: &SpecialHandStructure,
        t: f64,
        rate: f64,
        states: &[FingerState],
    ) -> Result<()> {
        if t <= self.horizon {
            return Ok(());
        }
        self.sample_past_horizon(structure, t, rate, states)
    }

    /// [`SingularWatch::sample`] past the horizon: screens (and if need be searches) the interval
    /// from the anchor to `t`, then moves the anchor to `t` and sets the next horizon,
    /// $t + \min_i (|f_i(t)| - \text{tolerance})/(W_i \max\dot s)$, before which no $|f_i|$ can reach
    /// the tolerance (and not past the chart crossing).
    #[inline(never)]
    fn sample_past_horizon(
        &mut self,
        structure: &SpecialHandStructure,
        t: f64,
        rate: f64,
        states: &[FingerState],
    ) -> Result<()> {
        let (a, anchor_rate) = (self.anchor_time, self.anchor_rate);
        let fingers = states.iter().zip(&structure.hand.fingers);
        for (current, (state, finger)) in self.current.iter_mut().zip(fingers) {
            *current = state.normal[0].dot(&finger.roller_normal());
        }
        if !a.is_nan() {
            let slack = (t - a)
                * profile_rate_bound(
                    self.peak_rate,
                    structure.midpoint,
                    (a, t),
                    (anchor_rate, rate),
                );
            let mut regular = self
                .chart_crossing
                .is_none_or(|(time, _)| !(a < time && time <= t));
            for ((&fa, &fb), &weight) in self.anchor.iter().zip(&self.current).zip(&self.weights) {
                regular &= singular::certified(fa, fb, weight * slack, ROLLER_RANK_TOLERANCE);
            }
            if !regular {
                self.search_interval(structure, (a, t), (anchor_rate, rate))?;
            }
        }
        std::mem::swap(&mut self.anchor, &mut self.current);
        (self.anchor_time, self.anchor_rate) = (t, rate);
        let mut reach = f64::INFINITY;
        for (&f, &weight) in self.anchor.iter().zip(&self.weights) {
            reach = reach.min((f.abs() - ROLLER_RANK_TOLERANCE) / (weight * self.peak_rate));
        }
        self.horizon = t + reach.max(0.0);
        if let Some((time, _)) = self.chart_crossing {
            if time > t {
                self.horizon = self.horizon.min(time);
            }
        }
        Ok(())
    }

    /// The search of the interval `(a, b)` from the anchor to the current sample (profile rates
    /// `rates` at its ends) that the screen did not certify: the earliest of the fingers' first times with
    /// $|f_i| <$ [`ROLLER_RANK_TOLERANCE`] (`singular::search`) and the chart crossing.
    #[cold]
    #[inline(never)]
    fn search_interval(
        &self,
        structure: &SpecialHandStructure,
        (a, b): (f64, f64),
        rates: (f64, f64),
    ) -> Result<()> {
        let (peak_rate, midpoint) = (self.peak_rate, structure.midpoint);
        let speed = profile_rate_bound(peak_rate, midpoint, (a, b), rates);
        let mut first: Option<(usize, f64, f64, singular::Found)> = None;
        for (i, ((&fa, &fb), &weight)) in self
            .anchor
            .iter()
            .zip(&self.current)
            .zip(&self.weights)
            .enumerate()
        {
            if singular::certified(fa, fb, weight * speed * (b - a), ROLLER_RANK_TOLERANCE) {
                continue;
            }
            let bound = |x: f64, y: f64| {
                let rates = (
                    structure.profile.derivatives::<2>(x)[1],
                    structure.profile.derivatives::<2>(y)[1],
                );
                weight * profile_rate_bound(peak_rate, midpoint, (x, y), rates)
            };
            let mut f = |x: f64| structure.roller_plane_value(i, x);
            if let Some(found) =
                singular::search(&mut f, &bound, (a, fa), (b, fb), ROLLER_RANK_TOLERANCE)
            {
                if first.is_none_or(|(_, _, _, earlier)| found.time < earlier.time) {
                    first = Some((i, fa, fb, found));
                }
            }
        }
        let chart = self
            .chart_crossing
            .filter(|&(time, _)| a < time && time <= b)
            .filter(|&(time, _)| first.is_none_or(|(_, _, _, f)| time < f.time));
        if let Some((time, crossed)) = chart {
            return Err(singular::chart_crossing_error(a, b, time, crossed));
        }
        match first {
            Some((i, fa, fb, found)) => {
                Err(roller_plane_crossing_error(i, (a, fa), (b, fb), &found))
            }
            None => Ok(()),
        }
    }
}

/// The bound of $\dot s$ on $[a, b]$ from $\dot s$ at the ends (`rates`): the peak `peak_rate` when
/// the interval contains the `midpoint` of the motion, else the larger end value ([`SingularWatch`]).
#[inline]
fn profile_rate_bound(peak_rate: f64, midpoint: f64, (a, b): (f64, f64), rates: (f64, f64)) -> f64 {
    if a <= midpoint && midpoint <= b {
        peak_rate
    } else {
        rates.0.max(rates.1)
    }
}

/// The refusal of a roller-plane crossing of finger `i` (0-based) found between the samples
/// `(a, f(a))` and `(b, f(b))`.
#[cold]
#[inline(never)]
fn roller_plane_crossing_error(
    i: usize,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    found: &singular::Found,
) -> Error {
    let event = if found.crossing {
        format!(
            "changes sign between the samples at t = {a} s and t = {b} s (n·(a×b) = {fa:.3e} \
             and {fb:.3e} there, no sample between them within the tolerance): at t = {} s the inward normal crosses the plane of the roller \
             axes",
            found.time
        )
    } else if found.certified {
        format!(
            "comes within {ROLLER_RANK_TOLERANCE:.0e} of zero between the samples at t = {a} s \
             and t = {b} s (n·(a×b) = {fa:.3e} and {fb:.3e} there, {:.3e} at t = {} s): the \
             inward normal touches the plane of the roller axes",
            found.value, found.time
        )
    } else {
        format!(
            "cannot be bounded away from {ROLLER_RANK_TOLERANCE:.0e} between the samples at \
             t = {a} s and t = {b} s within {} evaluations (smallest |n·(a×b)| = {:.3e}, at \
             t = {} s)",
            singular::EVALUATION_BUDGET,
            found.value.abs(),
            found.time
        )
    };
    Error::SingularSet {
        time: found.time,
        finger: i + 1,
        quantity: "n·(a×b)".into(),
        value: found.value,
        reason: format!(
            "finger {}: the roller-plane condition n·(a×b) of the rolling system (69) {event}, \
             so (69) loses rank (|n·(a×b)| < {ROLLER_RANK_TOLERANCE:.0e}) and the rollers \
             cannot roll the tip in every tangent direction; choose roller axes whose normal a×b \
             stays away from the contact's tangent plane along the motion",
            i + 1
        ),
    }
}

/// A vector given in the object frame with its time derivatives *relative to the object*
/// (`jet` = $s, \dot s, \ddot s$), expressed in $K_b$ with its absolute derivatives:
/// $x = \Omega s$, $\dot x = \omega\times x + \Omega\dot s$,
/// $\ddot x = \dot\omega\times x + \omega\times(\omega\times x) + 2\,\omega\times\Omega\dot s +
/// \Omega\ddot s = \dot\omega\times x + \omega\times(\dot x + \Omega\dot s) + \Omega\ddot s$.
/// Also returns the relative derivatives in $K_b$, $(\Omega\dot s, \Omega\ddot s)$.
#[inline]
fn object_to_base(
    object: &ObjectState,
    jet: &[Vector3<f64>; 3],
) -> ([Vector3<f64>; 3], [Vector3<f64>; 2]) {
    let (w, w_dot) = (&object.omega, &object.omega_dot);
    let x = object.rotation * jet[0];
    let relative_rate = object.rotation * jet[1];
    let relative_acceleration = object.rotation * jet[2];
    let x_dot = w.cross(&x) + relative_rate;
    let x_ddot = w_dot.cross(&x) + w.cross(&(x_dot + relative_rate)) + relative_acceleration;
    ([x, x_dot, x_ddot], [relative_rate, relative_acceleration])
}

/// [`object_to_base`] for a vector `s` fixed in the object frame ($\dot s = \ddot s = 0$):
/// $x = \Omega s$, $\dot x = \omega\times x$, $\ddot x = \dot\omega\times x + \omega\times\dot x$.
#[inline]
fn rigid_to_base(object: &ObjectState, s: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let x = object.rotation * s;
    let x_dot = object.omega.cross(&x);
    let x_ddot = object.omega_dot.cross(&x) + object.omega.cross(&x_dot);
    [x, x_dot, x_ddot]
}

/// The refusal of (69) for finger `i` (0-based) at time `t`, inward normal `normal`,
/// $n_i\cdot(a_i\times b_i)$ = `rank`.
#[cold]
#[inline(never)]
fn roller_rank_error(i: usize, t: f64, normal: &Vector3<f64>, rank: f64) -> Error {
    Error::Singular {
        time: t,
        reason: format!(
            "finger {}: the rolling system (69) loses rank: the inward normal \
             ({:.6}, {:.6}, {:.6}) lies in the plane of the roller axes \
             (|n·(a×b)| = {:.3e} < {ROLLER_RANK_TOLERANCE:.0e}), so the rollers cannot \
             roll the tip in every tangent direction; choose roller axes whose normal a×b \
             stays away from the contact's tangent plane",
            i + 1,
            normal.x,
            normal.y,
            normal.z,
            rank.abs()
        ),
    }
}

/// An orthonormal basis $(w_1, w_2)$ of the plane orthogonal to the unit vector `n`, with
/// $w_1\times w_2 = n$ (built from the coordinate axis least aligned with n).
#[inline]
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let abs = n.abs();
    // e × n for that axis e
    let w1 = if abs.x <= abs.y && abs.x <= abs.z {
        Vector3::new(0.0, -n.z, n.y)
    } else if abs.y <= abs.z {
        Vector3::new(n.z, 0.0, -n.x)
    } else {
        Vector3::new(-n.y, n.x, 0.0)
    }
    .normalize();
    let w2 = n.cross(&w1);
    (w1, w2)
}

/// Inverse of a 2×2 matrix whose determinant the caller has checked.
#[inline]
fn inverse_2x2(a: &Matrix2<f64>) -> Matrix2<f64> {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    Matrix2::new(a[(1, 1)], -a[(0, 1)], -a[(1, 0)], a[(0, 0)]) / det
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotations::{angular_acceleration, angular_velocity};

    /// The shared-sin_cos kinematics are those of `rotations`, bit for bit, and fresh anchors are
    /// `sin_cos` to the rounding of the turn from their anchor angle (`turned_is_sin_cos`).
    #[test]
    fn rpy_kinematics_match_rotations() {
        for k in 0..50 {
            let x = k as f64;
            let angles = Vector3::new((1.3 * x).sin() * 3.0, (0.7 * x).cos() * 1.5, x * 0.37 - 9.0);
            let rates = Vector3::new((2.1 * x).cos(), -0.4 + 0.03 * x, (x * 0.9).sin() * 2.0);
            let accelerations =
                Vector3::new(0.5 - 0.02 * x, (x * 1.7).sin(), (x * 0.3).cos() * 4.0);
            let rpy = RpyKinematics::exact(&angles, 0.0).unwrap();
            let fresh = RpyAnchors::default().kinematics(&angles, 0.0).unwrap();
            // fresh anchors are sin_cos to rounding
            let exact = [rpy.sf, rpy.cf, rpy.st, rpy.ct, rpy.sp, rpy.cp];
            let anchored = [fresh.sf, fresh.cf, fresh.st, fresh.ct, fresh.sp, fresh.cp];
            for (a, b) in exact.iter().zip(&anchored) {
                assert!((a - b).abs() <= 4e-16, "{a} vs {b}");
            }
            assert_eq!(rpy.rotation(), rpy_matrix(&angles));
            assert_eq!(rpy.omega(&rates), angular_velocity(&angles, &rates));
            assert_eq!(
                rpy.omega_dot(&rates, &accelerations),
                angular_acceleration(&angles, &rates, &accelerations)
            );
        }
        // the chart is still refused, by check_chart
        let pole = Vector3::new(0.1, std::f64::consts::FRAC_PI_2, 0.2);
        assert!(matches!(
            RpyKinematics::exact(&pole, 0.25),
            Err(Error::Singular { time, .. }) if time == 0.25
        ));
        assert!(RpyKinematics::exact(&Vector3::new(0.0, f64::NAN, 0.0), 0.0).is_err());
    }

    /// Along a plan the anchored RPY kinematics are the exact ones to rounding, and refuse the
    /// chart's singularity as they do.
    #[test]
    fn anchored_rpy_kinematics_are_exact_to_rounding() {
        let mut anchors = RpyAnchors::default();
        for k in 0..=10_000 {
            let x = 0.3 + 2.0 * (k as f64 * 1e-4).powi(2);
            let angles = Vector3::new(x, -0.5 * x, 3.0 - x);
            let rpy = anchors.kinematics(&angles, 0.0).unwrap();
            let exact = RpyKinematics::exact(&angles, 0.0).unwrap();
            for (a, b) in [
                (rpy.sf, exact.sf),
                (rpy.cf, exact.cf),
                (rpy.st, exact.st),
                (rpy.ct, exact.ct),
                (rpy.sp, exact.sp),
                (rpy.cp, exact.cp),
            ] {
                assert!((a - b).abs() <= 4e-16, "{k}");
            }
        }
        let pole = Vector3::new(0.1, std::f64::consts::FRAC_PI_2, 0.2);
        assert!(anchors.kinematics(&pole, 0.5).is_err());
        assert!(anchors
            .kinematics(&Vector3::new(0.0, f64::NAN, 0.0), 0.0)
            .is_err());
    }

    /// The midpoint rates of the quadrature (basis-free form) agree with those of (69).
    #[test]
    fn node_rates_match_the_rolling_system() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/hands/special_hand.toml"
        ))
        .unwrap();
        let Hand::SpecialHand(hand) = Hand::from_toml_str(&text, "special_hand.toml").unwrap()
        else {
            panic!("a special hand")
        };
        let structure = SpecialHandStructure::new(&hand).unwrap();
        assert_eq!(
            structure
                .fixed_contacts
                .iter()
                .filter(|c| c.is_some())
                .count(),
            2
        );
        let mut rates = vec![Vector2::zeros(); 3];
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            // the trigonometry turned from anchors set nearby (as in the plan), and fresh
            for start in [Some((t - 5e-3).max(0.0)), None] {
                let mut tracks = Tracks::new(3);
                if let Some(start) = start {
                    structure
                        .node_rates(start, &mut tracks, &mut rates)
                        .unwrap();
                }
                structure.node_rates(t, &mut tracks, &mut rates).unwrap();
                for (i, r) in rates.iter().enumerate() {
                    let exact = structure.roller_rates(i, t).unwrap();
                    assert!(
                        (r - exact).norm() <= 1e-13 * exact.norm().max(1.0),
                        "t = {t}"
                    );
                }
            }
        }
    }
}
