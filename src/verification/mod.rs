//! Verification: physics checks of a plan that do not share its planning path.
//!
//! A plan is trusted only when the exported samples satisfy the physics they claim, measured by
//! means other than the formulas that produced them. Every structure's `verify` builds a [`Report`]
//! from the same pieces, written once here:
//!
//! * **Newton–Euler** of the object with the exported forces ([`planar_newton_euler`],
//!   [`spatial_newton_euler`]): $m\ddot p + m g e_z - \sum f_i$ and $\dot{(\Theta\omega)} - \sum r_i\times f_i$;
//! * **rolling without slipping** from the *material* velocities of both bodies at each contact
//!   ([`planar_material_velocity`], [`spatial_material_velocity`]), not from the contact-coordinate
//!   formula of the planner;
//! * **re-integration** of the kinematics with the planned inputs by an adaptive Runge–Kutta method
//!   (in the structures, using [`crate::integrate`]);
//! * **boundary conditions** against the hand description;
//! * **derivative consistency** ([`derivative_consistency`]): every `X_dot` column against a finite
//!   difference of `X`, every `X_ddot` against one of `X_dot`. The planner computes derivatives
//!   analytically; this check catches a derivative that is not the derivative of its value.
//!
//! Each figure is a [`Check`]: the largest residual, the scale it is relative to, and a documented
//! tolerance. A report whose check exceeds its tolerance fails [`Report::ensure_passed`]; the CLI
//! then writes nothing.

pub mod directory;
pub mod sampled;

pub use directory::{verify_dir, verify_dir_with, PlanDirectory, VerifySettings};

use crate::forces::SolverCounts;
use crate::hand::{ForceMethod, Hand, Motion};
use crate::plan::Plan;
use crate::plan::Table;
use crate::schema::Column;
use crate::{Error, Result};
use nalgebra::{Matrix3, Vector2, Vector3};
use serde::Serialize;

/// Standard gravity, m/s², along −z of the base frame (docs/output-contract.md).
pub const GRAVITY: f64 = 9.81;

/// Tolerance of the dynamic residuals (Newton–Euler, torques), relative to the force scale.
pub const DYNAMICS_TOLERANCE: f64 = 1e-9;
/// Tolerance of the rolling residuals (relative velocity at the contacts), relative to the largest
/// speed of the object's material points.
pub const ROLLING_TOLERANCE: f64 = 1e-9;
/// Tolerance of the contact geometry (distances, tangency), relative to the object's size.
pub const GEOMETRY_TOLERANCE: f64 = 1e-12;
/// Units in the last place of a coordinate that a residual formed from coordinates may carry from
/// their rounding alone: see [`rounding_floor`].
pub const ROUNDING_ULPS: f64 = 16.0;

/// The rounding floor of a residual formed from coordinates of size `magnitude` (in their unit):
/// [`ROUNDING_ULPS`] × ε × magnitude. f64 holds a coordinate of size M to ε M/2; a residual such as
/// |c − p| − R of points at M = 10³ m is rounding of order 10⁻¹³ m however small R is. A check
/// whose scale is a body's size takes at least this floor over its tolerance as its scale, so that
/// rounding passes and any error above 16 ulps of the coordinates still counts.
pub fn rounding_floor(magnitude: f64) -> f64 {
    ROUNDING_ULPS * f64::EPSILON * magnitude.abs()
}

/// Tolerance of the boundary conditions, relative to the size of the boundary values (at least 1).
pub const BOUNDARY_TOLERANCE: f64 = 1e-12;
/// Tolerance of the re-integration of the kinematics, relative to the object's size.
pub const REINTEGRATION_TOLERANCE: f64 = 1e-9;
/// Tolerance of the friction-cone and normal-force constraints, relative to the largest force: the
/// interior-point solver meets them to its feasibility tolerance (1e-8 relative).
pub const FORCE_CONSTRAINT_TOLERANCE: f64 = 1e-7;
/// Tolerance of the derivative consistency check, relative to the largest value of the derivative;
/// the finite-difference truncation error (estimated from two step sizes) is added to it.
pub const DERIVATIVE_TOLERANCE: f64 = 1e-7;

/// The checks shared by the structures, each with its name in `report.json` (README's table) and
/// its tolerance: a structure declares them with [`Residual::standard`] and its own description,
/// so that the names and tolerances the tests and outside tools rely on are written once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    /// Newton's law of the object with the exported forces, [`DYNAMICS_TOLERANCE`].
    NewtonEulerForce,
    /// Euler's law of the object with the exported forces, [`DYNAMICS_TOLERANCE`].
    NewtonEulerMoment,
    /// Tangential relative velocity of the material points at each contact, [`ROLLING_TOLERANCE`].
    RollingTangential,
    /// Normal relative velocity at each contact, [`ROLLING_TOLERANCE`].
    ContactNormalVelocity,
    /// Distances and tangency of the bodies at the contacts, [`GEOMETRY_TOLERANCE`].
    ContactGeometry,
    /// Exported joint torques against the finger dynamics, [`DYNAMICS_TOLERANCE`].
    JointTorques,
    /// First and last samples against the hand file, [`BOUNDARY_TOLERANCE`].
    Boundary,
    /// Kinematics re-integrated from the planned inputs, [`REINTEGRATION_TOLERANCE`].
    Reintegration,
}

impl Standard {
    /// The check's name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Standard::NewtonEulerForce => "newton_euler_force",
            Standard::NewtonEulerMoment => "newton_euler_moment",
            Standard::RollingTangential => "rolling_tangential",
            Standard::ContactNormalVelocity => "contact_normal_velocity",
            Standard::ContactGeometry => "contact_geometry",
            Standard::JointTorques => "joint_torques",
            Standard::Boundary => "boundary",
            Standard::Reintegration => "reintegration",
        }
    }

    /// The check's tolerance (relative).
    pub fn tolerance(self) -> f64 {
        match self {
            Standard::NewtonEulerForce | Standard::NewtonEulerMoment | Standard::JointTorques => {
                DYNAMICS_TOLERANCE
            }
            Standard::RollingTangential | Standard::ContactNormalVelocity => ROLLING_TOLERANCE,
            Standard::ContactGeometry => GEOMETRY_TOLERANCE,
            Standard::Boundary => BOUNDARY_TOLERANCE,
            Standard::Reintegration => REINTEGRATION_TOLERANCE,
        }
    }
}

/// One verification figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    /// Name of the check (`newton_euler`, `rolling_tangential`, …).
    pub name: String,
    /// What is measured, in one sentence.
    pub description: String,
    /// Largest absolute residual over the plan (in the unit of the residual).
    pub max_abs: f64,
    /// The scale the residual is divided by (largest force, speed, size, …).
    pub scale: f64,
    /// `max_abs / scale`: the figure compared with the tolerance.
    pub relative: f64,
    /// The documented tolerance on `relative`.
    pub tolerance: f64,
    /// Time at which the largest residual occurs, seconds.
    pub at_time: f64,
    /// The column (or contact, or state component) of the largest residual, where the check can
    /// single one out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_column: Option<String>,
    /// Whether `relative ≤ tolerance`.
    pub passed: bool,
}

impl Check {
    /// The check with its tolerance multiplied by `factor` (`flathand verify --tol-scale`), and
    /// `passed` decided again.
    pub fn with_tolerance_scaled(mut self, factor: f64) -> Self {
        self.tolerance *= factor;
        self.passed = self.relative <= self.tolerance;
        self
    }
}

impl std::fmt::Display for Check {
    /// One line: name, figure against tolerance, and where the worst residual is.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {:.3e} (tolerance {:.1e}) at t = {} s",
            self.name, self.relative, self.tolerance, self.at_time
        )?;
        if let Some(column) = &self.at_column {
            write!(f, ", {column}")?;
        }
        Ok(())
    }
}

/// Accumulates the largest residual of one check over the samples of a plan.
#[derive(Debug, Clone)]
pub struct Residual {
    name: &'static str,
    description: &'static str,
    tolerance: f64,
    max_abs: f64,
    at_time: f64,
    at_column: Option<String>,
    scale: f64,
    /// Samples recorded with an allowance ([`Residual::record_allowed`]), and how many of them the
    /// grid does not resolve.
    allowed: (usize, usize),
}

impl Residual {
    /// A new residual with its name, one-sentence description and tolerance (on the relative figure).
    pub fn new(name: &'static str, description: &'static str, tolerance: f64) -> Self {
        Residual {
            name,
            description,
            tolerance,
            max_abs: 0.0,
            at_time: f64::NAN,
            at_column: None,
            scale: 0.0,
            allowed: (0, 0),
        }
    }

    /// An empty residual of a [`Standard`] check, with the structure's description of it.
    pub fn standard(check: Standard, description: &'static str) -> Self {
        Residual::new(check.name(), description, check.tolerance())
    }

    /// Records the size of the residual at time `t` (a NaN counts as infinitely large).
    pub fn record(&mut self, t: f64, value: f64) {
        if self.update(t, value) {
            self.at_column = None;
        }
    }

    /// [`Residual::record`] of a residual that belongs to one column (or contact, or component):
    /// the check then names it where its largest residual is.
    pub fn record_in(&mut self, t: f64, value: f64, column: &str) {
        if self.update(t, value) {
            self.at_column = Some(column.to_string());
        }
    }

    /// Keeps the largest residual; whether `value` is the new largest.
    fn update(&mut self, t: f64, value: f64) -> bool {
        let value = if value.is_nan() {
            f64::INFINITY
        } else {
            value.abs()
        };
        let larger = value > self.max_abs || self.at_time.is_nan();
        if larger {
            self.max_abs = value;
            self.at_time = t;
        }
        larger
    }

    /// Records the residual `value` at time `t` of a check that interpolates between samples,
    /// allowing three times the estimated interpolation error `allowance` (same unit) on top of
    /// the tolerance (the estimate comes from a lower-order interpolant, which on the coarsest grids
    /// the tests plan — 9 to 21 samples — can fall short of the error by up to that factor): the
    /// recorded figure is $|v|\,s/(s + 3a/\mathrm{tol})$, which is within the tolerance exactly
    /// when $|v| \le \mathrm{tol}\cdot s + 3a$. Where the allowance exceeds [`UNRESOLVED`] of the
    /// scale, the grid does not resolve the motion there (the exported samples cannot say what
    /// happens between them): the sample is not checked, and the check's description counts it.
    /// The scale $s$ must be recorded before ([`Residual::scale_by`]); `column` names the state
    /// component (as [`Residual::record_in`]).
    pub fn record_allowed(&mut self, t: f64, value: f64, allowance: f64, column: &str) {
        let scale = if self.scale > 0.0 { self.scale } else { 1.0 };
        let allowance = 3.0
            * if allowance.is_finite() {
                allowance.abs()
            } else {
                f64::INFINITY
            };
        self.allowed.0 += 1;
        if allowance > UNRESOLVED * scale {
            self.allowed.1 += 1;
            return;
        }
        self.record_in(
            t,
            value.abs() * scale / (scale + allowance / self.tolerance),
            column,
        );
    }

    /// Records a candidate for the scale (the scale is the largest recorded value).
    pub fn scale_by(&mut self, value: f64) {
        if value.is_finite() {
            self.scale = self.scale.max(value.abs());
        }
    }

    /// The finished check; a zero scale is replaced by 1 (the residual is then absolute).
    pub fn finish(self) -> Check {
        let scale = if self.scale > 0.0 { self.scale } else { 1.0 };
        let relative = self.max_abs / scale;
        let mut description = self.description.to_string();
        if self.allowed.1 > 0 {
            description.push_str(&format!(
                "; {} of {} samples not resolved by the grid (interpolation allowance above \
                 {UNRESOLVED:e} of the scale), not checked",
                self.allowed.1, self.allowed.0
            ));
        }
        Check {
            name: self.name.to_string(),
            description,
            max_abs: self.max_abs,
            scale,
            relative,
            tolerance: self.tolerance,
            at_time: self.at_time,
            at_column: self.at_column,
            passed: relative <= self.tolerance,
        }
    }
}

/// Every check of a plan of the structure of `hand`, from the plan's columns and the hand
/// description alone: the one verification harness that `flathand plan`, `flathand verify` and
/// [`crate::plan::Structure::verify`] run. The planner is never called; the checks and their
/// tolerances are those of the structure's `verify_table` plus the sample times against the
/// motion of the hand description ([`sample_times`]).
///
/// # Errors
/// [`Error::Column`] for a column the checks need that the table lacks (or a `t` column that is
/// not strictly increasing); [`Error::Integration`] when the kinematics cannot be re-integrated
/// from the exported inputs; the errors of resolving the hand's model.
pub fn verify(hand: &Hand, table: &Table) -> Result<Report> {
    verify_description(hand.description(), table)
}

/// [`verify`] for the description of any structure, one of flathand's or one defined outside it
/// ([`crate::structures::Description`]): the sample count and the sample times against its motion,
/// and the structure's own checks of the table.
///
/// # Errors
/// As [`verify`].
pub fn verify_description(
    description: &dyn crate::structures::Description,
    table: &Table,
) -> Result<Report> {
    let motion = description.motion();
    check_sample_count(motion, table)?;
    let mut report = description.verify_table(table)?;
    report.push(sample_times(motion, table)?);
    Ok(report)
}

/// Refuses a table whose number of samples is not the hand description's `motion.samples`, or
/// that has too few samples for the checks between samples (9: the finite-difference stencils).
fn check_sample_count(motion: &Motion, table: &Table) -> Result<()> {
    let rows = table.rows();
    if rows != motion.samples {
        return Err(Error::Column {
            column: "t".into(),
            reason: format!(
                "has {rows} samples, but the hand description's motion.samples is {}",
                motion.samples
            ),
        });
    }
    if rows < MIN_SAMPLES {
        return Err(Error::Column {
            column: "t".into(),
            reason: format!(
                "has {rows} samples; the checks between samples need at least {MIN_SAMPLES}"
            ),
        });
    }
    Ok(())
}

/// Fewest samples a plan may have to be verified: the finite-difference stencils of
/// [`derivative_consistency`] reach four samples to each side.
pub const MIN_SAMPLES: usize = 9;

/// [`verify`] of a plan in memory, with the outcomes of its force distribution in the report.
///
/// # Errors
/// As [`verify`].
pub fn verify_plan(plan: &Plan) -> Result<Report> {
    let mut report = verify(&plan.hand, &plan.trajectory)?;
    report.force_solver = plan.force_solver.clone();
    if let Some(needed) = plan
        .force_solver
        .as_ref()
        .and_then(|c| c.friction_needed.as_ref())
    {
        report.friction_needed = Some(needed.plan.clone());
        for (summary, contact) in report.contact_forces.iter_mut().zip(&needed.contacts) {
            summary.friction_needed = Some(contact.clone());
        }
    }
    Ok(report)
}

/// Tolerance of the first and last sample times against the motion of the hand description,
/// relative to the duration.
pub const SAMPLE_TIME_TOLERANCE: f64 = 1e-12;

/// The `sample_times` check: the first and last values of `t` against the start and end of the
/// hand description's motion, relative to its duration. (Whether the samples in between are
/// spaced evenly is not required: every check interpolates and differentiates on the exported
/// times.)
///
/// # Errors
/// [`Error::Column`] when the table has no `t` column.
pub fn sample_times(motion: &Motion, table: &Table) -> Result<Check> {
    let times = column(table, "t")?;
    let mut residual = Residual::new(
        "sample_times",
        "first and last sample times against motion.start_time and motion.start_time + \
         motion.duration of plan.json, relative to the duration",
        SAMPLE_TIME_TOLERANCE,
    );
    residual.scale_by(motion.duration);
    if let (Some(&first), Some(&last)) = (times.first(), times.last()) {
        residual.record_in(first, first - motion.start_time, "t");
        residual.record_in(last, last - motion.end_time(), "t");
    }
    Ok(residual.finish())
}

/// The column `name` of a table as a vector of samples.
///
/// # Errors
/// [`Error::Column`] naming it when the table has no such column.
pub fn column(table: &Table, name: &str) -> Result<Vec<f64>> {
    table.column(name).ok_or_else(|| Error::Column {
        column: name.to_string(),
        reason: "is missing: the checks of this structure need it (docs/output-contract.md)".into(),
    })
}

/// The normal force of one contact along the plan: whether the fingers push (constraint (25),
/// $f_i \cdot n_i > 0$) or pull.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactForces {
    /// Contact index, 1-based as in the output columns.
    pub contact: usize,
    /// Smallest normal force $f_i \cdot n_i$ along the plan, newtons (negative: the finger pulls).
    pub min_normal_force: f64,
    /// Time of the smallest normal force, seconds.
    pub at_time: f64,
    /// Largest ratio $\lVert f_{i,t}\rVert / (f_i\cdot n_i)$ over the samples: the friction these
    /// forces use, not the least the plan needs (other balancing forces may use less; that is
    /// `friction_needed`); infinite if the finger pulls somewhere, since then no friction
    /// coefficient holds these forces — written as `null` in `report.json` (JSON has no infinity).
    pub max_tangential_ratio: f64,
    /// Whether (25) holds at every sample.
    pub pushes_everywhere: bool,
    /// With friction-cone forces: the smallest friction coefficient of this contact for which the
    /// plan is feasible, the others keeping their cones ([`crate::forces::friction_needed`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_needed: Option<crate::forces::friction_needed::FrictionNeeded>,
}

impl ContactForces {
    /// An empty summary for contact `contact` (1-based).
    pub fn new(contact: usize) -> Self {
        ContactForces {
            contact,
            min_normal_force: f64::INFINITY,
            at_time: f64::NAN,
            max_tangential_ratio: 0.0,
            pushes_everywhere: true,
            friction_needed: None,
        }
    }

    /// Records the normal and tangential force magnitudes at time `t`.
    pub fn record(&mut self, t: f64, normal: f64, tangential: f64) {
        if normal < self.min_normal_force {
            self.min_normal_force = normal;
            self.at_time = t;
        }
        if normal > 0.0 {
            self.max_tangential_ratio = self.max_tangential_ratio.max(tangential.abs() / normal);
        } else {
            self.pushes_everywhere = false;
            self.max_tangential_ratio = f64::INFINITY;
        }
    }
}

/// The verification figures of a plan, written to `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The structure's name.
    pub structure: String,
    /// Number of samples checked.
    pub samples: usize,
    /// Whether every check passed.
    pub passed: bool,
    /// The checks, in the order they were made.
    pub checks: Vec<Check>,
    /// Normal-force summaries per contact (empty for kinematic structures).
    pub contact_forces: Vec<ContactForces>,
    /// The force distribution's method and solver outcomes (dynamic structures).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_solver: Option<SolverCounts>,
    /// The peak $\lvert\tau_{ij}\rvert$ of every joint of every finger with its unit, N for a
    /// prismatic joint and N·m for a revolute one (structures with joint torques;
    /// [`crate::figures::peak_torques`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub peak_joint_torques: Vec<crate::figures::PeakTorque>,
    /// With friction-cone forces: the smallest friction coefficient, common to every contact, for
    /// which the plan is feasible with the hand file's minimum normal force, with the time and
    /// contact where it binds ([`crate::forces::friction_needed`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_needed: Option<crate::forces::friction_needed::FrictionNeeded>,
}

impl Report {
    /// A report from its checks and contact summaries.
    pub fn new(
        structure: &str,
        samples: usize,
        checks: Vec<Check>,
        contact_forces: Vec<ContactForces>,
    ) -> Self {
        let passed = checks.iter().all(|c| c.passed);
        Report {
            structure: structure.to_string(),
            samples,
            passed,
            checks,
            contact_forces,
            force_solver: None,
            peak_joint_torques: Vec::new(),
            friction_needed: None,
        }
    }

    /// Appends a check (and updates `passed`).
    pub fn push(&mut self, check: Check) {
        self.passed &= check.passed;
        self.checks.push(check);
    }

    /// The check called `name`, if present.
    pub fn check(&self, name: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.name == name)
    }

    /// `Ok` when every check passed; otherwise [`Error::Verification`] for the first failing one.
    pub fn ensure_passed(&self) -> Result<()> {
        match self.checks.iter().find(|c| !c.passed) {
            None => Ok(()),
            Some(c) => Err(Error::Verification {
                check: match &c.at_column {
                    Some(column) => format!("{} (at t = {:.6} s, {column})", c.name, c.at_time),
                    None => format!("{} (at t = {:.6} s)", c.name, c.at_time),
                },
                value: c.relative,
                tolerance: c.tolerance,
            }),
        }
    }

    /// The report as pretty JSON (the content of `report.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report always serialises")
    }
}

/// The constraints of the chosen force method, checked on the exported forces: for `friction_cone`,
/// $\lVert f_{i,t}\rVert \le \mu f_i\cdot n_i$ (`friction_cone`) and $f_i\cdot n_i \ge f_{\min}$
/// (`min_normal_force`) at every sample and contact; nothing for `min_norm`, whose forces are only
/// summarised in [`ContactForces`].
#[derive(Debug, Clone)]
pub struct ForceConstraints {
    limits: Option<(f64, f64)>,
    cone: Residual,
    bound: Residual,
}

impl ForceConstraints {
    /// The checks for a force method.
    pub fn new(method: &ForceMethod) -> Self {
        let limits = match method {
            ForceMethod::MinNorm {} => None,
            ForceMethod::FrictionCone(c) => Some((c.effective_friction(), c.min_normal_force)),
        };
        ForceConstraints {
            limits,
            cone: Residual::new(
                "friction_cone",
                "violation of |f_t| ≤ μ f·n at every contact, relative to the largest force",
                FORCE_CONSTRAINT_TOLERANCE,
            ),
            bound: Residual::new(
                "min_normal_force",
                "violation of f·n ≥ f_min at every contact, relative to the largest force",
                FORCE_CONSTRAINT_TOLERANCE,
            ),
        }
    }

    /// Records one contact's normal force $f\cdot n$ and tangential magnitude $\lVert f_t\rVert$ at t.
    pub fn record(&mut self, t: f64, normal: f64, tangential: f64) {
        if let Some((friction, min_normal)) = self.limits {
            self.cone
                .record(t, (tangential.abs() - friction * normal).max(0.0));
            self.bound.record(t, (min_normal - normal).max(0.0));
            let size = normal.hypot(tangential);
            self.cone.scale_by(size);
            self.bound.scale_by(size);
        }
    }

    /// The checks (none for `min_norm`).
    pub fn finish(self) -> Vec<Check> {
        match self.limits {
            None => Vec::new(),
            Some(_) => vec![self.cone.finish(), self.bound.finish()],
        }
    }
}

/// Velocity of the material point at $r$ (relative to the centre, base frame) of a planar body moving
/// with centre velocity $\dot p$ and angular rate $\dot\varphi$ about +y:
/// $\dot p + \dot\varphi\,(r_z, -r_x)$ (the xz-components of $\omega \times r$, $\omega = \dot\varphi e_y$).
pub fn planar_material_velocity(
    centre_velocity: &Vector2<f64>,
    angular_rate: f64,
    r: &Vector2<f64>,
) -> Vector2<f64> {
    centre_velocity + angular_rate * Vector2::new(r.y, -r.x)
}

/// Velocity of the material point at $r$ (relative to the centre, base frame) of a rigid body:
/// $\dot p + \omega \times r$.
pub fn spatial_material_velocity(
    centre_velocity: &Vector3<f64>,
    omega: &Vector3<f64>,
    r: &Vector3<f64>,
) -> Vector3<f64> {
    centre_velocity + omega.cross(r)
}

/// Newton–Euler residual of a planar object (33)–(34): the force rows
/// $m\ddot p + m g e_z - \sum f_i$ and the moment row $\Theta\ddot\varphi - \sum (r_{iz} f_{ix} - r_{ix} f_{iz})$.
/// `contacts` holds $(r_i, f_i)$ in the base frame. Returns (force residual norm, moment residual).
pub fn planar_newton_euler(
    mass: f64,
    inertia: f64,
    acceleration: &Vector2<f64>,
    angular_acceleration: f64,
    contacts: &[(Vector2<f64>, Vector2<f64>)],
) -> (f64, f64) {
    let mut force = mass * (acceleration + Vector2::new(0.0, GRAVITY));
    let mut moment = inertia * angular_acceleration;
    for (r, f) in contacts {
        force -= f;
        moment -= r.y * f.x - r.x * f.y;
    }
    (force.norm(), moment)
}

/// Newton–Euler residual of a spatial object: $m\ddot p + m g e_z - \sum f_i$ and
/// $I\dot\omega + \omega\times I\omega - \sum r_i \times f_i$ with the inertia $I$ in the base frame.
/// Returns (force residual norm, moment residual norm).
pub fn spatial_newton_euler(
    mass: f64,
    inertia: &Matrix3<f64>,
    acceleration: &Vector3<f64>,
    omega: &Vector3<f64>,
    angular_acceleration: &Vector3<f64>,
    contacts: &[(Vector3<f64>, Vector3<f64>)],
) -> (f64, f64) {
    let mut force = mass * (acceleration + Vector3::new(0.0, 0.0, GRAVITY));
    let mut moment = inertia * angular_acceleration + omega.cross(&(inertia * omega));
    for (r, f) in contacts {
        force -= f;
        moment -= r.cross(f);
    }
    (force.norm(), moment.norm())
}

/// The largest deviation between row `row` of a table (the first or the last) and `expected`
/// values, recorded into `residual` at the row's time (column `t`): each entry is a column, its
/// expected value and a unit both are divided by (1, or R for lengths compared relative to the
/// object's size); the residual is scaled by the values in that unit (at least 1).
pub fn boundary_columns(
    table: &Table,
    t: Column,
    row: usize,
    expected: &[(Column, f64, f64)],
    residual: &mut Residual,
) {
    let values = table.row(row);
    for &(column, value, unit) in expected {
        residual.record(values[t], values[column] / unit - value / unit);
        residual.scale_by((value / unit).abs().max(1.0));
    }
}

/// The derivative columns that vanish at both ends of a rest-to-rest plan with κ vanishing
/// derivatives (70): every `_dot` column when κ ≥ 1, every `_ddot` column when κ ≥ 2, paired with
/// their expected value 0 in unit 1 (for [`boundary_columns`]).
pub fn rest_columns(table: &Table, kappa: usize) -> Vec<(Column, f64, f64)> {
    table
        .names()
        .iter()
        .enumerate()
        .filter(|(_, n)| {
            (kappa >= 1 && n.ends_with("_dot")) || (kappa >= 2 && n.ends_with("_ddot"))
        })
        .map(|(j, _)| (Column::at(j), 0.0, 1.0))
        .collect()
}

/// Derivative consistency of a table: for every pair of columns `X` / `X_dot` and `X_dot` / `X_ddot`,
/// compares the derivative column with the fourth-order central difference of the other one on the
/// sample grid (interior samples with a full stencil of step h and 2h; a grid with fewer than 9 samples
/// is not checked). The allowed error at each sample is the tolerance times the largest value of the
/// derivative column, plus twice the largest difference between the step-h and step-2h estimates
/// at this sample and its neighbours (a bound on the truncation error of the finite difference,
/// which that difference overestimates 15-fold asymptotically). Samples where that difference
/// exceeds [`UNRESOLVED`] of the column's largest value are not resolved by the grid and are not
/// checked (the description counts them).
pub fn derivative_consistency(table: &Table) -> Check {
    let mut residual = Residual::new(
        "derivatives",
        "every _dot/_ddot column against a fourth-order finite difference of the column it derives \
         (on the exported times, measured from the first), relative to the derivative's largest \
         value (at least the rounding noise of the finite difference)",
        DERIVATIVE_TOLERANCE,
    );
    let times = table.column("t").unwrap_or_default();
    let n = times.len();
    // local times: exact differences of the exported times, so that the stencils see the times
    // the values belong to whatever the start time
    let tau: Vec<f64> = times.iter().map(|t| t - times[0]).collect();
    let duration = tau.last().copied().unwrap_or(0.0);
    let mut worst: Option<(f64, f64, &str)> = None;
    let (mut checked, mut unresolved) = (0usize, 0usize);
    let largest = |column: &[f64]| column.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if n >= 9 && duration > 0.0 {
        // the stencils' weights depend on the times only: once per sample, for every column
        let weights: Vec<[[f64; 5]; 2]> = (0..n)
            .map(|k| {
                if (4..n - 4).contains(&k) {
                    [
                        quartic_slope_weights(&tau, k, [k - 2, k - 1, k, k + 1, k + 2]),
                        quartic_slope_weights(&tau, k, [k - 4, k - 2, k, k + 2, k + 4]),
                    ]
                } else {
                    [[0.0; 5]; 2]
                }
            })
            .collect();
        let h_min = tau
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        for name in table.names() {
            let (base, second_order) = match name.strip_suffix("_ddot") {
                Some(b) => (format!("{b}_dot"), Some(b.to_string())),
                None => match name.strip_suffix("_dot") {
                    Some(b) => (b.to_string(), None),
                    None => continue,
                },
            };
            let (Some(values), Some(derivative)) = (table.column(&base), table.column(name)) else {
                continue;
            };
            // The scale: the derivative's own largest value, but at least the scale at which the
            // rounding noise of the finite difference — ε |X| Σ|w| / h_min, Σ|w| the sum of the
            // stencil's weights (3/2 for the first difference; 16/3 over h² for the second
            // difference of the quantity itself) — is a tenth of the tolerance. A column that stays
            // constant has derivatives of rounding size, which must not be judged against
            // themselves; a moving column's scale is its own.
            let noise_scale = 10.0 * f64::EPSILON / DERIVATIVE_TOLERANCE;
            let mut floor = noise_scale * largest(&values) * 1.5 / h_min;
            if let Some(quantity) = second_order.and_then(|b| table.column(&b)) {
                floor =
                    floor.max(noise_scale * largest(&quantity) * (16.0 / 3.0) / (h_min * h_min));
            }
            let scale = largest(&derivative).max(floor).max(1e-300);
            // d1: nodes k ± 1, k ± 2; d2: nodes k ± 2, k ± 4 (the slope of the interpolating
            // quartic at τ_k, which on an even grid is the classic central difference); their
            // difference is 15 times d1's truncation error asymptotically, and the allowance is
            // twice it, taken as the largest over the sample and its neighbours (so that a sign
            // change of the estimate at one sample does not hide the error there). Where that
            // spread exceeds UNRESOLVED of the scale the grid does not resolve the column and the
            // sample is not checked: there a finite difference cannot tell a wrong derivative
            // from a right one.
            let estimates: Vec<(f64, f64)> = (0..n)
                .map(|k| {
                    if !(4..n - 4).contains(&k) {
                        return (0.0, 0.0);
                    }
                    let [w1, w2] = &weights[k];
                    let d1: f64 = [k - 2, k - 1, k, k + 1, k + 2]
                        .iter()
                        .zip(w1)
                        .map(|(&i, w)| w * values[i])
                        .sum();
                    let d2: f64 = [k - 4, k - 2, k, k + 2, k + 4]
                        .iter()
                        .zip(w2)
                        .map(|(&i, w)| w * values[i])
                        .sum();
                    (d1, (d1 - d2).abs())
                })
                .collect();
            let estimate = |k: usize| estimates[k];
            for k in 4..n - 4 {
                let (d1, spread) = estimate(k);
                // a NaN anywhere in the stencils propagates (f64::max would drop it)
                let neighbours = [k.saturating_sub(1).max(4), (k + 1).min(n - 5)]
                    .map(|j| estimate(j).1)
                    .into_iter()
                    .fold(spread, |a, b| {
                        if a.is_nan() || b.is_nan() {
                            f64::NAN
                        } else {
                            a.max(b)
                        }
                    });
                if neighbours.is_nan() || d1.is_nan() {
                    checked += 1;
                    if worst.is_none_or(|(r, _, _)| r.is_finite()) {
                        worst = Some((f64::INFINITY, times[k], name.as_str()));
                    }
                    continue;
                }
                checked += 1;
                if neighbours > UNRESOLVED * scale {
                    unresolved += 1;
                    continue;
                }
                let allowed = DERIVATIVE_TOLERANCE * scale + 2.0 * neighbours;
                let error = (derivative[k] - d1).abs();
                let ratio = error / allowed * DERIVATIVE_TOLERANCE;
                let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
                if worst.is_none_or(|(r, _, _)| ratio > r) {
                    worst = Some((ratio, times[k], name.as_str()));
                }
            }
        }
    }
    match worst {
        Some((ratio, t, name)) => residual.record_in(t, ratio, name),
        None => residual.record(f64::NAN, 0.0),
    }
    residual.scale_by(1.0);
    let mut check = residual.finish();
    check
        .description
        .push_str(" (figure: error / allowed error × tolerance)");
    if unresolved > 0 {
        check.description.push_str(&format!(
            "; {unresolved} of {checked} column samples not resolved by the grid (finite \
             differences disagree by more than {UNRESOLVED:e} of the scale), not checked"
        ));
    }
    check
}

/// The weights $w_j$ of the slope at $\tau_k$ of the quartic through the samples `nodes` (five
/// indices), $\sum_j w_j x(\tau_{\text{nodes}_j})$: a fourth-order finite difference on any grid,
/// computed relative to $\tau_k$.
fn quartic_slope_weights(tau: &[f64], k: usize, nodes: [usize; 5]) -> [f64; 5] {
    let x = nodes.map(|i| tau[i] - tau[k]);
    let mut weights = [0.0; 5];
    for (j, slot) in weights.iter_mut().enumerate() {
        // L_j'(0) = Σ_{l≠j} 1/(x_j − x_l) Π_{i≠j,l} (0 − x_i)/(x_j − x_i)
        let mut weight = 0.0;
        for l in (0..5).filter(|&l| l != j) {
            let mut term = 1.0 / (x[j] - x[l]);
            for i in (0..5).filter(|&i| i != j && i != l) {
                term *= -x[i] / (x[j] - x[i]);
            }
            weight += term;
        }
        *slot = weight;
    }
    weights
}

/// Largest spread between the step-h and step-2h finite differences, relative to the largest value
/// of the derivative column, at which [`derivative_consistency`] still checks a sample; likewise the
/// largest interpolation allowance, relative to the check's scale, at which
/// [`Residual::record_allowed`] still checks one.
pub const UNRESOLVED: f64 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;

    fn table_of(f: impl Fn(f64) -> [f64; 3], n: usize) -> Table {
        let names = ["t", "x", "x_dot", "x_ddot"].map(String::from).to_vec();
        let mut table = Table::with_capacity(names, n);
        for k in 0..n {
            let t = k as f64 / (n - 1) as f64;
            let [x, v, a] = f(t);
            table.push_row(&[t, x, v, a]);
        }
        table
    }

    #[test]
    fn consistent_derivatives_pass_and_a_flipped_sign_fails() {
        let good = table_of(
            |t| {
                [
                    (3.0 * t).sin(),
                    3.0 * (3.0 * t).cos(),
                    -9.0 * (3.0 * t).sin(),
                ]
            },
            201,
        );
        assert!(derivative_consistency(&good).passed);
        let flipped = table_of(
            |t| {
                [
                    (3.0 * t).sin(),
                    3.0 * (3.0 * t).cos(),
                    9.0 * (3.0 * t).sin(),
                ]
            },
            201,
        );
        assert!(!derivative_consistency(&flipped).passed);
        let scaled = table_of(
            |t| {
                [
                    (3.0 * t).sin(),
                    3.3 * (3.0 * t).cos(),
                    -9.0 * (3.0 * t).sin(),
                ]
            },
            201,
        );
        assert!(!derivative_consistency(&scaled).passed);
    }

    #[test]
    fn residual_keeps_the_largest_and_its_time() {
        let mut r = Residual::new("x", "test", 1e-3);
        r.record(0.0, 1e-5);
        r.record(1.0, -2e-4);
        r.record(2.0, 1e-4);
        r.scale_by(0.1);
        let c = r.finish();
        assert_eq!(c.at_time, 1.0);
        assert!((c.relative - 2e-3).abs() < 1e-15);
        assert!(!c.passed);
    }

    #[test]
    fn a_nan_residual_fails() {
        let mut r = Residual::new("x", "test", 1.0);
        r.record(0.5, f64::NAN);
        assert!(!r.finish().passed);
    }
}
