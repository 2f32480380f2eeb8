//! A sphere rolling on a moving plane: Example 1, Propositions 3 and 4 and Section 4.2 of seed 003
//! (Figures 3 and 9). Derivations in `docs/spheres.md`.
//!
//! # The structure
//! A sphere of radius $R$ with RPY orientation $(\varphi, \theta, \psi)$ ($\Omega = R_z(\varphi)
//! R_y(\theta) R_x(\psi)$, docs/output-contract.md) rests on a horizontal plane (the finger) that translates in
//! x and y. Its centre stays at the origin of $K_b$ (Section 3.2 with misprint 6: the plane moves by
//! $\dot x_d = -\dot x_C$, $\dot y_d = -\dot y_C$), so the plane sits at height $-R$ and its position is
//! $(x_d, y_d) = -(x_C, y_C)$, where $(x_C, y_C)$ is the contact point in the plane's frame. The contact
//! is at $r = (0, 0, -R)$ from the centre. Rolling without slipping equates the velocity of the sphere's
//! material point there, $\omega \times r = (-R\omega_y, R\omega_x, 0)$, with the plane's
//! $(\dot x_d, \dot y_d, 0)$:
//! $$\dot x_C = R\omega_y = R(\dot\theta\cos\varphi + \dot\psi\sin\varphi\cos\theta),\qquad
//! \dot y_C = -R\omega_x = R(\dot\theta\sin\varphi - \dot\psi\cos\varphi\cos\theta),$$
//! which is (11) and the first two rows of (62). The inputs are $u_1 = \dot x_C$, $u_2 = \dot y_C$ and,
//! when pivoting is actuated, $u_3 = \omega_z = \dot\varphi - \dot\psi\sin\theta$; inverted, (63).
//!
//! # Three planners (the hand file's `planner`), each its own type
//! * [`NoPivoting`] — Section 4.2, two inputs, $u_3 \equiv 0$ (system (64), Proposition 4).
//!   $\psi(\theta) = a_0 + a_1\theta + a_2\theta^2 + a_3\theta^3$ (75); the non-pivoting constraint
//!   $d\varphi/d\theta = \sin\theta\, d\psi/d\theta$ (76) integrates in closed form to
//!   $\varphi(\theta) = \varphi_I + a_1 [-\cos s] + 2a_2 [\sin s - s\cos s] +
//!   3a_3 [-s^2\cos s + 2s\sin s + 2\cos s]$ between $\theta_I$ and $\theta$; the coefficients solve the four linear conditions
//!   $\varphi(\theta_F) = \varphi_F$, $\psi(\theta_I) = \psi_I$, $\psi(\theta_F) = \psi_F$,
//!   $\psi''(\theta_F) = 0$. $\theta(t)$ is the rest-to-rest polynomial (70); the inputs are (62) with
//!   misprint 3; $x_C, y_C$ are quadratures of $u_1, u_2$. **$\theta_I = \theta_F$ is refused**: θ is
//!   the parameter of the whole path, and with $\theta_I = \theta_F$ the conditions on $\psi$ are
//!   contradictory (unless $\psi_I = \psi_F$) and the one on $\varphi$ is void. Give a different goal
//!   pitch (or plan in two legs through an intermediate pitch).
//!
//!   **With `goal.x_c` and `goal.y_c`** the same two inputs reach the full five-dimensional goal,
//!   orientation and contact point, by straight rolls ([`rolls`], Hammersley's construction): the
//!   contact point moves along three (at most four) segments, the ball turning about the horizontal
//!   axis $\hat z \times d$ of each in closed form, resting at the corners; the corners solve the
//!   rotation equation by Newton's method with its exact Jacobian. Any pitch change is allowed; the
//!   goal orientation is compared as a rotation.
//! * [`FlatOutput`] — Proposition 3, three inputs. The flat output $Y = (\varphi, \theta, \zeta)$ of
//!   (58) is Hermite-interpolated between two states *with their rates*; the boundary derivatives
//!   of $Y$ are those of the motion with constant inputs through each boundary state (a Taylor
//!   expansion of (63)), so the plan starts and ends at the given five-dimensional states
//!   (orientation **and** contact point) with the given rates. State and inputs follow from $Y$ by
//!   (60), (61) and misprint 7. Rest states lie on the singular set of this flat output (both rows of
//!   the system (58)/(60) vanish with $\dot\varphi = \dot\theta = 0$), so both ends must move; a plan
//!   that comes near or crosses the singular set is refused with the time.
//! * [`RestToRest`] — three inputs, all three angles rest-to-rest polynomials (70), $u_1, u_2$ from
//!   (62), $u_3$ from (63) ($u_3 = \dot\varphi - \dot\psi\sin\theta$), $x_C, y_C$ by quadrature
//!   (not prescribable, as in Remark 6).
//!
//! The derivatives of the flat output's maps are computed exactly with truncated Taylor series
//! ([`crate::jet`]), never by finite differences. Every planner makes one pass over the samples; a
//! row is the planner's evaluation at its time ([`SpherePlane::kinematics`]). Between samples the
//! plan is the same evaluation at any time ([`crate::Plan::at`]), the contact point continued from
//! the sample before by the planner's quadrature rule.
//!
//! # Singular sets between samples
//! Each sample is checked where it is computed; between two samples (docs/spheres.md, "Singular
//! sets between samples"): for `no_pivoting` and `rest_to_rest` θ(t) = θ_I + Δθ s(t) is monotone,
//! so cos θ vanishes inside the plan exactly where θ(t) passes a π/2 + kπ strictly between θ_I and
//! θ_F (`singular::monotone_chart_crossing`); for `flat_output`, cos θ, the determinant $pb - qa$ of
//! (58)/(60) and $|(p, q)|$ are bounded on every sample interval from bounds of the derivatives of
//! φ(t), θ(t) (`RateBounds::certifies`). A crossing is refused at its root, a touch at the first
//! time found below the tolerance: [`Error::SingularSet`] naming the quantity, whatever the grid.
//!
//! The columns are [`SpherePlaneColumns`]; the hand file ([`SpherePlaneHand`]) is resolved once
//! ([`SpherePlaneHand::resolve`]) into the [`ResolvedSpherePlane`] that planners and checks use.

pub mod rolls;

use crate::hand::{
    finite, in_range, positive, Angle, Hand, Motion, COORDINATE_RANGE, LENGTH_RANGE, RATE_RANGE,
};
use crate::interpolation::{rate_along_profile, sample_times, Polynomial, RestToRestProfile};
use crate::jet::Jet;
use crate::plan::{Plan, Structure, Table};
use crate::quadrature;
use crate::rotations::{self, angular_velocity, check_chart, CHART_TOLERANCE};
use crate::schema::{derivative, put, vector, Column, Layout, Schema};
use crate::singular;
use crate::verification::sampled::{reintegrate_inputs, LocalTimes, Signal};
use crate::verification::{self, spatial_material_velocity, Check, Report, Residual, Standard};
use crate::{Error, Result};
use nalgebra::{SVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// Hand description of the sphere on a plane (`structure = "sphere_plane"`), as the hand file
/// writes it (`None`: not given); see `docs/hand-format.md`. [`SpherePlaneHand::resolve`] checks it
/// and gives the values the planner uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpherePlaneHand {
    /// Which planner (default `no_pivoting`, the paper's Section 4.2).
    #[serde(default)]
    pub planner: SpherePlanePlanner,
    /// Timing: duration, samples, κ (κ is not used by `flat_output`).
    pub motion: Motion,
    /// The sphere.
    pub object: Sphere,
    /// Initial state.
    pub start: SpherePlaneState,
    /// Final state.
    pub goal: SpherePlaneState,
}

/// The planners of the sphere on a plane (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpherePlanePlanner {
    /// Two inputs, no pivoting: Section 4.2 (ψ a cubic in θ, Proposition 4).
    #[default]
    NoPivoting,
    /// Three inputs: Hermite interpolation of the flat output (58) between states with rates.
    FlatOutput,
    /// Three inputs: rest-to-rest polynomials (70) for all three angles, $u_3$ from (63).
    RestToRest,
}

/// A sphere: the `[object]` table of the sphere structures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sphere {
    /// Radius R, m.
    pub radius: f64,
}

/// A state of the sphere on a plane: orientation, contact point on the plane, and (for the
/// `flat_output` planner) the RPY rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpherePlaneState {
    /// Roll–pitch–yaw angle φ (about z), rad.
    pub phi: Angle,
    /// θ (about y), rad; cos θ ≠ 0 (RPY chart), and a plan never crosses θ = ±π/2.
    pub theta: Angle,
    /// ψ (about x), rad.
    pub psi: Angle,
    /// Contact point $x_C$ on the plane (plane frame), m. At the start default 0; at the goal
    /// required by `flat_output`, optional with `no_pivoting` (given with `y_c`, the plan reaches
    /// the full five-dimensional goal by straight rolls, [`rolls`]; otherwise an integral variable,
    /// Remark 6), refused by `rest_to_rest`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_c: Option<f64>,
    /// Contact point $y_C$, m; as `x_c`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_c: Option<f64>,
    /// RPY rates $(\dot\varphi, \dot\theta, \dot\psi)$, rad/s: required by `flat_output` at both
    /// ends (they must not vanish together: rest is singular for the flat output (58)); refused
    /// otherwise (the other planners go from rest to rest).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::hand::exact"
    )]
    pub rates: Option<[f64; 3]>,
}

/// A hand description of the sphere on a plane, checked, with every value the planners and the
/// checks use ([`SpherePlaneHand::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSpherePlane {
    /// Timing.
    pub motion: Motion,
    /// Radius R of the sphere, m.
    pub radius: f64,
    /// The planner and the boundary states it plans between.
    pub ends: SpherePlaneEnds,
}

/// The planner of a sphere-on-a-plane plan and its boundary states.
#[derive(Debug, Clone, PartialEq)]
pub enum SpherePlaneEnds {
    /// `no_pivoting`, from rest to rest, the final contact point the quadrature's result.
    NoPivoting(RestToRestEnds),
    /// `no_pivoting` with the final contact point prescribed: straight rolls ([`rolls`]).
    FullConfiguration(FullConfigurationEnds),
    /// `rest_to_rest`.
    RestToRest(RestToRestEnds),
    /// `flat_output`, between two states with rates: start and goal.
    FlatOutput([FlatOutputState; 2]),
}

/// The boundary states of a rest-to-rest plan; the final contact point is the quadrature's result
/// (Remark 6).
#[derive(Debug, Clone, PartialEq)]
pub struct RestToRestEnds {
    /// (φ, θ, ψ) at the start, rad.
    pub start: [f64; 3],
    /// $(x_C, y_C)$ at the start, m (0 where the hand file does not give it).
    pub contact: [f64; 2],
    /// (φ, θ, ψ) at the goal, rad.
    pub goal: [f64; 3],
}

/// The boundary states of a `no_pivoting` plan to a full five-dimensional goal.
#[derive(Debug, Clone, PartialEq)]
pub struct FullConfigurationEnds {
    /// (φ, θ, ψ) at the start, rad.
    pub start: [f64; 3],
    /// $(x_C, y_C)$ at the start, m.
    pub contact: [f64; 2],
    /// (φ, θ, ψ) at the goal, rad: the goal orientation is the rotation they give (the plan's
    /// final angles may differ from them by multiples of 2π).
    pub goal: [f64; 3],
    /// $(x_C, y_C)$ at the goal, m.
    pub goal_contact: [f64; 2],
}

/// A boundary state of `flat_output`.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatOutputState {
    /// (φ, θ, ψ), rad.
    pub angles: [f64; 3],
    /// $(x_C, y_C)$, m (at the start 0 where the hand file does not give it).
    pub contact: [f64; 2],
    /// $(\dot\varphi, \dot\theta, \dot\psi)$, rad/s.
    pub rates: [f64; 3],
}

impl SpherePlaneHand {
    /// Checks every value and gives the resolved description.
    ///
    /// # Errors
    /// [`Error::InvalidField`] naming the first field out of its range, missing where the planner
    /// needs it (`flat_output`: the rates, the final contact point) or given where it cannot use
    /// it; `no_pivoting` with θ_I = θ_F (module documentation).
    pub fn resolve(&self) -> Result<ResolvedSpherePlane> {
        let motion = self.motion.resolve("motion")?;
        let (_, names) = SpherePlaneColumns::declare(&self.planner)?;
        self.motion.check_memory("motion", names.len())?;
        let radius = self.object.radius;
        positive("object.radius", radius)?;
        in_range("object.radius", radius, &LENGTH_RANGE)?;
        let (start, goal) = (&self.start, &self.goal);
        let flat = self.planner == SpherePlanePlanner::FlatOutput;
        let (start_angles, start_contact) = (
            start.angles("start")?,
            start.contact("start", self.planner)?,
        );
        let start_rates = start.rates("start", flat)?;
        let goal_angles = goal.angles("goal")?;
        let goal_contact = goal.contact("goal", self.planner)?;
        let full = self.planner == SpherePlanePlanner::NoPivoting && goal.x_c.is_some();
        let ends = match (start_rates, goal.rates("goal", flat)?) {
            (Some(start_rates), Some(goal_rates)) => SpherePlaneEnds::FlatOutput([
                FlatOutputState {
                    angles: start_angles,
                    contact: start_contact,
                    rates: start_rates,
                },
                FlatOutputState {
                    angles: goal_angles,
                    contact: goal_contact,
                    rates: goal_rates,
                },
            ]),
            _ => {
                let ends = RestToRestEnds {
                    start: start_angles,
                    contact: start_contact,
                    goal: goal_angles,
                };
                match self.planner {
                    SpherePlanePlanner::NoPivoting if full => {
                        SpherePlaneEnds::FullConfiguration(FullConfigurationEnds {
                            start: start_angles,
                            contact: start_contact,
                            goal: goal_angles,
                            goal_contact,
                        })
                    }
                    SpherePlanePlanner::NoPivoting if ends.start[1] == ends.goal[1] => {
                        return Err(Error::field(
                            "goal.theta",
                            "equals start.theta: the no_pivoting planner (Section 4.2) follows ψ \
                             and φ as functions of θ, so θ must change; choose another goal \
                             pitch, give the goal contact point (goal.x_c, goal.y_c: the plan is \
                             then made of straight rolls), or use a three-input planner",
                        ))
                    }
                    SpherePlanePlanner::NoPivoting => SpherePlaneEnds::NoPivoting(ends),
                    _ => SpherePlaneEnds::RestToRest(ends),
                }
            }
        };
        Ok(ResolvedSpherePlane {
            motion,
            radius,
            ends,
        })
    }

    /// Checks every value ([`SpherePlaneHand::resolve`]).
    ///
    /// # Errors
    /// As [`SpherePlaneHand::resolve`].
    pub fn validate(&self) -> Result<()> {
        self.resolve().map(|_| ())
    }
}

impl SpherePlaneState {
    /// The angles of the state `name` (`start`, `goal`): finite and inside the RPY chart, rad.
    fn angles(&self, name: &str) -> Result<[f64; 3]> {
        let angles = [self.phi.0, self.theta.0, self.psi.0];
        for (field, value) in ["phi", "theta", "psi"].iter().zip(angles) {
            finite(format_args!("{name}.{field}"), value)?;
        }
        check_pitch(&format!("{name}.theta"), angles[1])?;
        Ok(angles)
    }

    /// The contact point of the state `name`, m: 0 where not given at the start; at the goal
    /// required by `flat_output`, optional with `no_pivoting` (both coordinates or neither) and
    /// refused by `rest_to_rest` (0 is returned where not given, unused).
    fn contact(&self, name: &str, planner: SpherePlanePlanner) -> Result<[f64; 2]> {
        let flat = planner == SpherePlanePlanner::FlatOutput;
        let optional = planner == SpherePlanePlanner::NoPivoting;
        let mut contact = [0.0; 2];
        for ((field, value), slot) in [("x_c", self.x_c), ("y_c", self.y_c)]
            .into_iter()
            .zip(&mut contact)
        {
            let field = format!("{name}.{field}");
            match value {
                Some(v) => {
                    finite(&field, v)?;
                    in_range(&field, v, &COORDINATE_RANGE)?;
                    *slot = v;
                }
                None if name == "goal" && flat => {
                    return Err(Error::field(
                        field,
                        "is required by the flat_output planner (the final contact point)",
                    ))
                }
                None => {}
            }
            if name == "goal" && !flat && !optional && value.is_some() {
                return Err(Error::field(
                    field,
                    "cannot be prescribed with this planner: the contact point is an integral \
                     variable (Remark 6); use planner = \"no_pivoting\" or \"flat_output\"",
                ));
            }
        }
        if name == "goal" && optional && self.x_c.is_some() != self.y_c.is_some() {
            let (given, missing) = if self.x_c.is_some() {
                ("x_c", "y_c")
            } else {
                ("y_c", "x_c")
            };
            return Err(Error::field(
                format!("goal.{missing}"),
                format!(
                    "is required with goal.{given}: the no_pivoting planner reaches a prescribed \
                     final contact point (both coordinates) or leaves it to the quadrature \
                     (neither)"
                ),
            ));
        }
        Ok(contact)
    }

    /// The rates of the state `name`, rad/s: required by `flat_output`, refused otherwise.
    fn rates(&self, name: &str, flat: bool) -> Result<Option<[f64; 3]>> {
        let field = format!("{name}.rates");
        match (self.rates, flat) {
            (Some(rates), true) => {
                for (i, rate) in rates.iter().enumerate() {
                    finite(format_args!("{field}[{i}]"), *rate)?;
                }
                for (i, rate) in rates.iter().enumerate() {
                    in_range(format_args!("{field}[{i}]"), *rate, &RATE_RANGE)?;
                }
                Ok(Some(rates))
            }
            (None, true) => Err(Error::field(
                field,
                "is required by the flat_output planner: [φ̇, θ̇, ψ̇] in rad/s, not all zero \
                 (rest lies on the singular set of the flat output (58))",
            )),
            (Some(_), false) => Err(Error::field(
                field,
                "is only used by planner = \"flat_output\"; this planner goes from rest to rest",
            )),
            (None, false) => Ok(None),
        }
    }

    /// The state of a resolved description: `contact` and `rates` where it has them.
    fn of(angles: [f64; 3], contact: Option<[f64; 2]>, rates: Option<[f64; 3]>) -> Self {
        SpherePlaneState {
            phi: Angle(angles[0]),
            theta: Angle(angles[1]),
            psi: Angle(angles[2]),
            x_c: contact.map(|c| c[0]),
            y_c: contact.map(|c| c[1]),
            rates,
        }
    }
}

/// Refuses a pitch θ (rad) of the hand field `field` outside the RPY chart.
pub(crate) fn check_pitch(field: &str, theta: f64) -> Result<()> {
    if theta.cos().abs() < CHART_TOLERANCE {
        return Err(Error::field(
            field,
            format!(
                "is {theta} rad; the RPY chart needs cos θ ≠ 0 (|cos θ| ≥ {CHART_TOLERANCE:.0e})"
            ),
        ));
    }
    Ok(())
}

impl ResolvedSpherePlane {
    /// The planner.
    pub fn planner(&self) -> SpherePlanePlanner {
        match self.ends {
            SpherePlaneEnds::NoPivoting(_) | SpherePlaneEnds::FullConfiguration(_) => {
                SpherePlanePlanner::NoPivoting
            }
            SpherePlaneEnds::RestToRest(_) => SpherePlanePlanner::RestToRest,
            SpherePlaneEnds::FlatOutput(_) => SpherePlanePlanner::FlatOutput,
        }
    }

    /// The prescribed parts of the start and the goal: angles (rad), and the contact point (m) and
    /// rates (rad/s) where the planner prescribes them.
    #[allow(clippy::type_complexity)]
    fn boundary_states(&self) -> [([f64; 3], Option<[f64; 2]>, Option<[f64; 3]>); 2] {
        match &self.ends {
            SpherePlaneEnds::NoPivoting(e) | SpherePlaneEnds::RestToRest(e) => {
                [(e.start, Some(e.contact), None), (e.goal, None, None)]
            }
            SpherePlaneEnds::FullConfiguration(e) => [
                (e.start, Some(e.contact), None),
                (e.goal, Some(e.goal_contact), None),
            ],
            SpherePlaneEnds::FlatOutput(states) => states
                .clone()
                .map(|s| (s.angles, Some(s.contact), Some(s.rates))),
        }
    }

    /// The hand description with every default written out (what `plan.json` holds); its
    /// [`SpherePlaneHand::resolve`] gives back `self`.
    pub fn description(&self) -> SpherePlaneHand {
        let [start, goal] = self
            .boundary_states()
            .map(|(a, c, r)| SpherePlaneState::of(a, c, r));
        SpherePlaneHand {
            planner: self.planner(),
            motion: self.motion.clone(),
            object: Sphere {
                radius: self.radius,
            },
            start,
            goal,
        }
    }
}

/// The columns of a sphere-on-a-plane plan (docs/output-contract.md) in the order of
/// `trajectory.csv`; the set depends on the planner (the schema's shape).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpherePlaneColumns {
    /// `t`, s.
    pub t: Column,
    /// `phi theta psi`, rad.
    pub angles: [Column; 3],
    /// `phi_dot theta_dot psi_dot`, rad/s.
    pub rates: [Column; 3],
    /// `x_c y_c`: the contact point on the plane, m.
    pub contact: [Column; 2],
    /// `u1 u2` $= (\dot x_C, \dot y_C)$, m/s.
    pub inputs: [Column; 2],
    /// `u3` $= \omega_z$, rad/s: the three-input planners only.
    pub pivoting: Option<Column>,
    /// `omega_x omega_y omega_z`, rad/s: derived (ω is recomputed by (10) from the angles and rates).
    pub omega: Option<[Column; 3]>,
    /// `x_d y_d`: the plane's position, m; written by the planner, not checked.
    pub plane: Option<[Column; 2]>,
    /// `x_d_dot y_d_dot`: the plane's velocity, m/s.
    pub plane_velocity: [Column; 2],
    /// `zeta zeta_dot` of (58), 1/s and 1/s²: `flat_output` only.
    pub zeta: Option<[Column; 2]>,
}

impl Schema for SpherePlaneColumns {
    type Shape = SpherePlanePlanner;

    fn layout<L: Layout>(layout: &mut L, planner: &SpherePlanePlanner) -> Result<Self> {
        const ANGLES: [&str; 3] = ["phi", "theta", "psi"];
        let pivoting = *planner != SpherePlanePlanner::NoPivoting;
        let flat = *planner == SpherePlanePlanner::FlatOutput;
        Ok(SpherePlaneColumns {
            t: layout.required("t")?,
            angles: layout.all(ANGLES)?,
            rates: layout.all(ANGLES.map(|name| derivative(name, 1)))?,
            contact: layout.all(["x_c", "y_c"])?,
            inputs: layout.all(["u1", "u2"])?,
            pivoting: pivoting.then(|| layout.required("u3")).transpose()?,
            omega: layout.all_derived(["omega_x", "omega_y", "omega_z"])?,
            plane: layout.all_derived(["x_d", "y_d"])?,
            plane_velocity: layout.all(["x_d_dot", "y_d_dot"])?,
            zeta: flat.then(|| layout.all(["zeta", "zeta_dot"])).transpose()?,
        })
    }
}

/// The RPY chart at the sample t, and between the sample before it (at `previous`) and t, for a
/// monotone pitch whose crossing of π/2 + kπ is `crossing` (time, value passed;
/// `singular::monotone_chart_crossing`); cos θ is given.
///
/// # Errors
/// [`Error::Singular`] at t outside the chart ([`check_chart`], evaluated within a factor 2 of its
/// tolerance); [`Error::SingularSet`] naming `cos θ` and the crossing time.
#[inline(always)]
pub(crate) fn check_monotone_chart(
    (theta, cos_theta): (f64, f64),
    crossing: Option<(f64, f64)>,
    previous: f64,
    t: f64,
) -> Result<()> {
    if cos_theta.abs() < 2.0 * CHART_TOLERANCE {
        check_chart(theta, t)?;
    }
    match crossing {
        Some((time, crossed)) if previous < time && time <= t => {
            Err(singular::chart_crossing_error(previous, t, time, crossed))
        }
        _ => Ok(()),
    }
}

/// Smallest admissible distance to the singular set of the flat output (58), dimensionless: the
/// sine of the angle between the rows $(p, q)$ and $(a, b)$ of the linear system (58)/(60), and
/// $\sqrt{p^2 + q^2}/\sqrt{\dot\varphi^2 + \dot\theta^2}$, the normalised denominator of (61).
pub const FLAT_SINGULARITY_TOLERANCE: f64 = 1e-6;

/// The kinematics at one time: angles, RPY rates and inputs $(u_1, u_2, u_3)$ (for the two-input
/// planner $u_3 = 0$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereKinematics {
    /// (φ, θ, ψ), rad.
    pub angles: Vector3<f64>,
    /// $(\dot\varphi, \dot\theta, \dot\psi)$, rad/s.
    pub rates: Vector3<f64>,
    /// $(u_1, u_2, u_3) = (\dot x_C, \dot y_C, \omega_z)$ in m/s, m/s, rad/s.
    pub inputs: Vector3<f64>,
    /// Contact point $(x_C, y_C)$, m (for `no_pivoting` and `rest_to_rest` the quadrature, NaN from
    /// [`SpherePlane::kinematics`]; to a full goal the closed form of the rolls).
    pub contact: Vector2<f64>,
    /// $(\zeta, \dot\zeta)$ of (58) (`flat_output` only, NaN otherwise).
    pub zeta: [f64; 2],
}

/// `no_pivoting`: θ(t) the rest-to-rest polynomial (70), ψ = P(θ) the cubic (75) and φ(θ) the
/// closed-form integral of (76) (module documentation).
#[derive(Debug, Clone)]
pub struct NoPivoting {
    /// θ(t) of (70).
    theta: RestToRestProfile<1>,
    /// ψ(θ) of (75) and φ(θ) of (76).
    cubic: NoPivotingCubic,
}

/// `rest_to_rest`: the three angles, rest-to-rest polynomials (70) with one profile.
#[derive(Debug, Clone)]
pub struct RestToRest {
    angles: RestToRestProfile<3>,
}

/// `flat_output`: the flat output (φ, θ, ζ) of (58) Hermite-interpolated between two states with
/// their rates (module documentation).
#[derive(Debug, Clone)]
pub struct FlatOutput {
    phi: Polynomial,
    theta: Polynomial,
    zeta: Polynomial,
    /// Bounds of φ's and θ's derivatives on each of [`BOUND_PIECES`] equal pieces of the motion:
    /// the screen of the sample intervals ([`FlatOutput::check_between`]).
    pieces: Vec<RateBounds>,
}

/// A planner whose angles move along one rest-to-rest profile s(t) of (70) and whose contact point
/// is an integral variable ([`NoPivoting`], [`RestToRest`]): at t, the profile's derivatives, the
/// angles X(s) and their rates, cos θ and $g = E(X)X'$ as jets in s (see [`Integral::sample`]).
trait AlongProfile {
    /// Whether $u_3 = \omega_z$ is an input (otherwise $u_3 \equiv 0$, (12)).
    const PIVOTING: bool;

    #[allow(clippy::type_complexity)]
    fn along(&self, t: f64) -> ([f64; 4], [f64; 3], [f64; 3], f64, [Jet<3>; 3]);
}

impl AlongProfile for NoPivoting {
    const PIVOTING: bool = false;

    #[inline(always)]
    fn along(&self, t: f64) -> ([f64; 4], [f64; 3], [f64; 3], f64, [Jet<3>; 3]) {
        let s = self.theta.profile_derivatives(t);
        let [[th]] = self.theta.derivatives_from_profile::<1>(t, &s);
        let travel = self.theta.travel()[0];
        // (75) and its θ-derivatives; dψ/ds = ψ′(θ) Δθ and so on
        let (phi_value, p, [p1, p2, p3]) = self.cubic.at(th);
        let theta_jet = Jet::<3>::from_derivatives(&[th, travel, 0.0]);
        let (st, ct) = theta_jet.sin_cos();
        let psi_slope = Jet::from_derivatives(&[
            p1 * travel,
            p2 * travel * travel,
            p3 * travel * travel * travel,
        ]);
        let phi_slope = st * psi_slope; // (76)
        let phi = phi_slope.antiderivative(phi_value);
        let slopes = [phi_slope, Jet::from(travel), psi_slope];
        let g = rotations::angular_velocity_jet(phi.sin_cos(), (st, ct), slopes);
        let rates = slopes.map(|slope| s[1] * slope.value());
        (s, [phi.value(), th, p], rates, ct.value(), g)
    }
}

impl AlongProfile for RestToRest {
    const PIVOTING: bool = true;

    #[inline(always)]
    fn along(&self, t: f64) -> ([f64; 4], [f64; 3], [f64; 3], f64, [Jet<3>; 3]) {
        let s = self.angles.profile_derivatives(t);
        let values: [[f64; 1]; 3] = self.angles.derivatives_from_profile(t, &s);
        let travel = self.angles.travel();
        let jet = |i: usize| Jet::<3>::from_derivatives(&[values[i][0], travel[i], 0.0]);
        let sc_theta = jet(1).sin_cos();
        let g = rotations::angular_velocity_jet(jet(0).sin_cos(), sc_theta, travel);
        let rates = travel.map(|d| s[1] * d);
        (s, values.map(|v| v[0]), rates, sc_theta.1.value(), g)
    }
}

/// A planner with integral variables: its profile, the start contact point (m), the angles'
/// largest travel (rad) and where its monotone pitch passes π/2 + kπ (time, value passed).
#[derive(Debug, Clone)]
struct Integral<P> {
    profile: P,
    contact: [f64; 2],
    travel: f64,
    chart_crossing: Option<(f64, f64)>,
}

impl<P: AlongProfile> Integral<P> {
    fn new(profile: P, ends: &RestToRestEnds, motion: &Motion) -> Self {
        let travel = (0..3).fold(0.0_f64, |m, i| m.max((ends.goal[i] - ends.start[i]).abs()));
        let chart_crossing = singular::monotone_chart_crossing(
            |t| profile.along(t).1[1],
            (motion.start_time, ends.start[1]),
            (motion.end_time(), ends.goal[1]),
        );
        Integral {
            profile,
            contact: ends.contact,
            travel,
            chart_crossing,
        }
    }

    /// One sample: the angles, rates, inputs, ω and cos θ at t, and the integrand of the
    /// quadrature, $(\dot x_C, \dot y_C) = R(\omega_y, -\omega_x)$, with its first two time
    /// derivatives for [`quadrature::hermite_increment`].
    ///
    /// Both planners move along one rest-to-rest profile s(t) of (70): the angles are functions
    /// $X(s)$ — linear in s for `rest_to_rest`; for `no_pivoting` θ linear, ψ = P(θ) the cubic
    /// (75) and φ the closed form of Section 4.2 with $d\varphi/ds = \sin\theta\, d\psi/ds$ (76) —
    /// so ω = E(x) ẋ = ṡ g(s) with g = E(X) X′, and g is carried as a jet in s of order 2
    /// ([`rotations::angular_velocity_jet`]); [`rate_along_profile`] turns it into ω, ω̇, ω̈.
    #[inline(always)]
    fn sample(&self, t: f64, radius: f64) -> (Sample, quadrature::HermiteSample<2>) {
        let (s, angles, rates, cos_theta, g) = self.profile.along(t);
        let omega = g.map(|component| rate_along_profile(&component, &s));
        // (62) with misprint 3 (the rolling velocity at the contact, module documentation)
        let rolling =
            |k: usize| SVector::<f64, 2>::new(omega[1][k] * radius, -(omega[0][k] * radius));
        let integrand = [rolling(0), rolling(1), rolling(2)];
        // u3 = ω_z, or 0 by (12)
        let u3 = if P::PIVOTING { omega[2][0] } else { 0.0 };
        let sample = Sample {
            kinematics: SphereKinematics {
                angles: Vector3::from(angles),
                rates: Vector3::from(rates),
                inputs: Vector3::new(integrand[0][0], integrand[0][1], u3),
                contact: Vector2::new(f64::NAN, f64::NAN),
                zeta: [f64::NAN; 2],
            },
            omega: [omega[0][0], omega[1][0], omega[2][0]],
            cos_theta,
        };
        (sample, integrand)
    }
}

/// The kinematics at one time with ω of (10) (rad/s) and cos θ.
#[derive(Debug, Clone, Copy)]
struct Sample {
    kinematics: SphereKinematics,
    omega: [f64; 3],
    cos_theta: f64,
}

/// The planner of a [`SpherePlane`].
#[derive(Debug, Clone)]
enum Planner {
    NoPivoting(Integral<NoPivoting>),
    Rolls(rolls::RollPlan),
    RestToRest(Integral<RestToRest>),
    FlatOutput(FlatOutput),
}

/// The sphere on a plane, ready to plan.
#[derive(Debug, Clone)]
pub struct SpherePlane {
    resolved: ResolvedSpherePlane,
    columns: SpherePlaneColumns,
    names: Arc<[String]>,
    planner: Planner,
}

impl SpherePlane {
    /// Builds the structure: resolves the hand and solves for the planner's polynomials.
    ///
    /// # Errors
    /// As [`SpherePlaneHand::resolve`]; [`Error::Singular`] when a boundary state of
    /// `flat_output` lies on the flat output's singular set; a singular system (75)–(76) for
    /// `no_pivoting`; for `no_pivoting` to a full goal, the refusals of
    /// [`rolls::RollPlan::new`].
    pub fn new(hand: &SpherePlaneHand) -> Result<Self> {
        let resolved = hand.resolve()?;
        let m = &resolved.motion;
        let (t0, duration) = (m.start_time, m.duration);
        let planner = match &resolved.ends {
            SpherePlaneEnds::NoPivoting(ends) => {
                let (start, goal) = (ends.start, ends.goal);
                let cubic = NoPivotingCubic::new(&start.into(), &goal.into())?;
                let profile = NoPivoting {
                    theta: RestToRestProfile::new(t0, duration, [start[1]], [goal[1]], m.kappa)?,
                    cubic,
                };
                Planner::NoPivoting(Integral::new(profile, ends, m))
            }
            SpherePlaneEnds::FullConfiguration(ends) => {
                let plan = rolls::RollPlan::new(
                    (&ends.start.into(), &ends.contact.into()),
                    (&ends.goal.into(), &ends.goal_contact.into()),
                    (t0, m.end_time()),
                    m.kappa.max(rolls::JOIN_KAPPA),
                    resolved.radius,
                )?;
                let needed = plan.required_samples((t0, m.end_time()));
                if m.samples < needed {
                    return Err(Error::field(
                        "motion.samples",
                        format!(
                            "is {}: the rolls to this goal need at least {needed} samples to be \
                             resolved (the ball turns by at most {} rad between samples)",
                            m.samples,
                            rolls::MAX_TURN_PER_SAMPLE
                        ),
                    ));
                }
                Planner::Rolls(plan)
            }
            SpherePlaneEnds::RestToRest(ends) => {
                let angles = RestToRestProfile::new(t0, duration, ends.start, ends.goal, m.kappa)?;
                Planner::RestToRest(Integral::new(RestToRest { angles }, ends, m))
            }
            SpherePlaneEnds::FlatOutput(states) => {
                Planner::FlatOutput(FlatOutput::new(states, m, resolved.radius)?)
            }
        };
        let (columns, names) = SpherePlaneColumns::declare(&resolved.planner())?;
        Ok(SpherePlane {
            resolved,
            columns,
            names,
            planner,
        })
    }

    /// The resolved hand description.
    pub fn hand(&self) -> &ResolvedSpherePlane {
        &self.resolved
    }

    /// The planned kinematics at any time t (s) of the plan, from the polynomials.
    pub fn kinematics(&self, t: f64) -> SphereKinematics {
        let radius = self.resolved.radius;
        match &self.planner {
            Planner::NoPivoting(p) => p.sample(t, radius).0.kinematics,
            Planner::Rolls(p) => roll_sample(p, t).0.kinematics,
            Planner::RestToRest(p) => p.sample(t, radius).0.kinematics,
            Planner::FlatOutput(p) => p.values(t, radius).kinematics,
        }
    }

    /// Writes the row at t of `sample` in the columns of the planner.
    #[inline(always)]
    fn write_row(&self, row: &mut [f64], t: f64, sample: &Sample) {
        let (c, k) = (&self.columns, &sample.kinematics);
        let (u, [x_c, y_c]) = (k.inputs, k.contact.into());
        row[c.t] = t;
        put(row, c.angles, k.angles.into());
        put(row, c.rates, k.rates.into());
        put(row, c.contact, [x_c, y_c]);
        put(row, c.inputs, [u[0], u[1]]);
        if let Some(u3) = c.pivoting {
            row[u3] = u[2];
        }
        if let Some(omega) = c.omega {
            put(row, omega, sample.omega);
        }
        if let Some(plane) = c.plane {
            put(row, plane, [-x_c, -y_c]);
        }
        put(row, c.plane_velocity, [-u[0], -u[1]]);
        if let Some(zeta) = c.zeta {
            put(row, zeta, k.zeta);
        }
    }

    /// The rows of a plan with integral variables (`no_pivoting`, `rest_to_rest`), sample by
    /// sample ([`Integral::sample`]): the running quadrature of the contact point, the chart at
    /// the sample and since the previous one ([`check_monotone_chart`]), the row.
    fn integral_rows<P: AlongProfile>(
        &self,
        planner: &Integral<P>,
        times: &[f64],
        table: &mut Table,
    ) -> Result<()> {
        let radius = self.resolved.radius;
        let start = SVector::<f64, 2>::from(planner.contact);
        let mut contact = quadrature::HermiteIntegral::new(start, times.len(), planner.travel);
        let mut previous = f64::NEG_INFINITY;
        for &t in times {
            let row = table.push_zeroed_row();
            self.integral_row(planner, t, previous, row, |integrand| {
                contact.advance(t, integrand, |t| planner.sample(t, radius).1)
            })?;
            previous = t;
        }
        Ok(())
    }

    /// One row of a plan with integral variables at t: the sample ([`Integral::sample`]), the
    /// contact point that `contact` integrates up to t from the integrand at t, the chart at t and
    /// since `previous` ([`check_monotone_chart`]), the row written into `row`.
    #[inline(always)]
    fn integral_row<P: AlongProfile>(
        &self,
        planner: &Integral<P>,
        t: f64,
        previous: f64,
        row: &mut [f64],
        contact: impl FnOnce(quadrature::HermiteSample<2>) -> SVector<f64, 2>,
    ) -> Result<()> {
        let (mut sample, integrand) = planner.sample(t, self.resolved.radius);
        let x_c = contact(integrand);
        let theta = (sample.kinematics.angles[1], sample.cos_theta);
        check_monotone_chart(theta, planner.chart_crossing, previous, t)?;
        sample.kinematics.contact = x_c;
        self.write_row(row, t, &sample);
        Ok(())
    }

    /// [`Structure::row_at`] for the planners with integral variables: the row at t as
    /// [`SpherePlane::integral_row`] writes a sample, with the contact point continued from the
    /// last sample $t_k \le t$ of `plan` by the planner's Hermite rule over $[t_k, t]$
    /// ([`continue_quadrature`]).
    fn integral_row_at<P: AlongProfile>(
        &self,
        planner: &Integral<P>,
        t: f64,
        plan: &Table,
    ) -> Result<Vec<f64>> {
        let radius = self.resolved.radius;
        let k = last_sample_at_or_before(plan, &self.names, self.columns.t, t)?;
        let (t_k, from) = (plan.value(k, self.columns.t), plan.row(k));
        let start = SVector::<f64, 2>::from(self.columns.contact.map(|c| from[c]));
        let samples = self.resolved.motion.samples;
        let mut row = vec![0.0; self.names.len()];
        self.integral_row(planner, t, t_k, &mut row, |integrand| {
            let from = (t_k, planner.sample(t_k, radius).1);
            let sample = |t| planner.sample(t, radius).1;
            continue_quadrature(
                start,
                from,
                (t, integrand),
                (samples, planner.travel),
                sample,
            )
        })?;
        Ok(row)
    }

    /// One row of a plan by straight rolls at t ([`rolls::RollPlan::at`], every column in closed
    /// form), checked in the RPY chart at t (the rolls keep $|\cos\theta| \ge$
    /// [`rolls::MIN_MARGIN`] by construction, [`rolls::roll_margin`]).
    #[inline(always)]
    fn roll_row(&self, planner: &rolls::RollPlan, t: f64, row: &mut [f64]) -> Result<()> {
        let (sample, theta) = roll_sample(planner, t);
        if sample.cos_theta.abs() < 2.0 * CHART_TOLERANCE {
            check_chart(theta, t)?;
        }
        self.write_row(row, t, &sample);
        Ok(())
    }

    /// The rows of a `flat_output` plan, sample by sample ([`FlatOutput::values`]): the chart and
    /// the distance to the flat output's singular set at the sample and since the previous one
    /// ([`FlatOutput::check_between`]), the row.
    fn flat_rows(&self, planner: &FlatOutput, times: &[f64], table: &mut Table) -> Result<()> {
        let mut previous: Option<(f64, Watched)> = None;
        let mut psi_travel = Ok(());
        for &t in times {
            let row = table.push_zeroed_row();
            let watched = self.flat_row(planner, t, previous, row)?;
            if psi_travel.is_ok() {
                psi_travel = self.check_psi_travel(t, row);
            }
            previous = Some((t, watched));
        }
        // after the whole plan: near the singular sets ψ grows without bound, and a crossing of
        // one is the more telling refusal
        psi_travel
    }

    /// Refuses a `flat_output` row whose ψ has turned from its start by more than
    /// [`MAX_PSI_TRAVEL`].
    fn check_psi_travel(&self, t: f64, row: &[f64]) -> Result<()> {
        let SpherePlaneEnds::FlatOutput([start, _]) = &self.resolved.ends else {
            return Ok(());
        };
        let turn = row[self.columns.angles[2]] - start.angles[2];
        if turn.is_nan() || turn.abs() > MAX_PSI_TRAVEL {
            return Err(Error::Singular {
                time: t,
                reason: format!(
                    "ψ of (61) has turned by {turn:.3e} rad, more than the {MAX_PSI_TRAVEL:e} \
                     rad of any angle (where sin and cos lose digits): the plan passes near the \
                     singular set of the flat output (58), where |ḣ|² = φ̇² cos²θ + θ̇² sin²θ is \
                     small and ψ grows without bound; change the boundary rates or the duration"
                ),
            });
        }
        Ok(())
    }

    /// One row of a `flat_output` plan at t ([`FlatOutput::values`]): the chart and the distance
    /// to the flat output's singular set at t and, when `previous` is given, since that sample
    /// ([`FlatOutput::check_between`]); the row is written into `row`, and what the checks watch
    /// at t is returned.
    #[inline(always)]
    fn flat_row(
        &self,
        planner: &FlatOutput,
        t: f64,
        previous: Option<(f64, Watched)>,
        row: &mut [f64],
    ) -> Result<Watched> {
        let radius = self.resolved.radius;
        let values = planner.values(t, radius);
        if values.cos_theta.abs() < 2.0 * CHART_TOLERANCE {
            check_chart(values.kinematics.angles[1], t)?;
        }
        let watched = Watched::of(&values);
        if !watched.distance.is_regular() {
            values.check_regular(t)?;
        }
        if let Some(previous) = previous {
            planner.check_between(radius, previous, (t, watched))?;
        }
        let sample = Sample {
            kinematics: values.kinematics,
            omega: values.omega,
            cos_theta: values.cos_theta,
        };
        self.write_row(row, t, &sample);
        Ok(watched)
    }
}

impl Structure for SpherePlane {
    fn plan(&self) -> Result<Plan> {
        let m = &self.resolved.motion;
        let times = sample_times(m.start_time, m.duration, m.samples);
        let mut table = Table::with_shared_names(Arc::clone(&self.names), times.len());
        match &self.planner {
            Planner::NoPivoting(p) => self.integral_rows(p, &times, &mut table)?,
            Planner::Rolls(p) => {
                for &t in &times {
                    let row = table.push_zeroed_row();
                    self.roll_row(p, t, row)?;
                }
            }
            Planner::RestToRest(p) => self.integral_rows(p, &times, &mut table)?,
            // the contact point is algebraic: one pass
            Planner::FlatOutput(p) => self.flat_rows(p, &times, &mut table)?,
        }
        let hand = Hand::SpherePlane(self.resolved.description());
        Ok(Plan::new(hand, table))
    }

    /// The row at t as the planner writes a sample at t. `flat_output` has no integral variable:
    /// every column is the forward map of Proposition 3 at t, checked at t (the chart and the
    /// distance to the singular set; the sample intervals were screened when the plan was made),
    /// so at a sample time it is that row bit for bit. `no_pivoting` and `rest_to_rest` continue
    /// the contact point $(x_C, y_C)$ (and the plane's position $-(x_C, y_C)$) from the last
    /// sample $t_k \le t$ of `plan` by the planner's two-point Hermite rule of order six over
    /// $[t_k, t]$, with the planner's number of sub-intervals ([`quadrature::HermiteIntegral`]):
    /// at $t = t_k$ it is row k bit for bit, between samples the rule's error on a shorter
    /// interval ($h^7 \max|f^{(6)}|/100800$ per sub-interval of length h).
    ///
    /// # Errors
    /// [`Error::Column`] when `plan` does not have this planner's columns or no sample at or
    /// before t; [`Error::Singular`] at a t outside the RPY chart or on the flat output's singular
    /// set.
    fn row_at(&self, t: f64, plan: &Table) -> Result<Vec<f64>> {
        match &self.planner {
            Planner::NoPivoting(p) => self.integral_row_at(p, t, plan),
            Planner::Rolls(p) => {
                last_sample_at_or_before(plan, &self.names, self.columns.t, t)?;
                let mut row = vec![0.0; self.names.len()];
                self.roll_row(p, t, &mut row)?;
                Ok(row)
            }
            Planner::RestToRest(p) => self.integral_row_at(p, t, plan),
            Planner::FlatOutput(p) => {
                let mut row = vec![0.0; self.names.len()];
                self.flat_row(p, t, None, &mut row)?;
                self.check_psi_travel(t, &row)?;
                Ok(row)
            }
        }
    }
}

/// The kinematics of a plan by straight rolls at t, and θ.
#[inline(always)]
fn roll_sample(planner: &rolls::RollPlan, t: f64) -> (Sample, f64) {
    let roll = planner.at(t);
    let sample = Sample {
        kinematics: SphereKinematics {
            angles: roll.angles,
            rates: roll.rates,
            inputs: Vector3::new(roll.inputs[0], roll.inputs[1], 0.0),
            contact: roll.contact,
            zeta: [f64::NAN; 2],
        },
        omega: roll.omega.into(),
        cos_theta: roll.cos_theta,
    };
    (sample, roll.angles[1])
}

/// The index k of the last row of `plan` whose time (column `t`) is at or before `t`, for
/// [`Structure::row_at`] of a structure whose columns are `names`.
///
/// # Errors
/// [`Error::Column`] naming the first column of `plan` that differs from `names` (a table that is
/// not a plan of this hand), or `t` when no sample is at or before `t`.
pub(crate) fn last_sample_at_or_before(
    plan: &Table,
    names: &[String],
    t_column: Column,
    t: f64,
) -> Result<usize> {
    if plan.names() != names {
        let differs = (0..names.len().max(plan.names().len()))
            .find(|&i| names.get(i) != plan.names().get(i))
            .unwrap_or(0);
        let column = names
            .get(differs)
            .or(plan.names().get(differs))
            .cloned()
            .unwrap_or_default();
        return Err(Error::Column {
            column,
            reason: format!(
                "is not column {differs} of the table: the table is not a plan of this hand, \
                 whose integral variables continue from its rows"
            ),
        });
    }
    // the times increase: the first row after t, by bisection
    let (mut low, mut high) = (0, plan.rows());
    while low < high {
        let middle = low + (high - low) / 2;
        if plan.value(middle, t_column) <= t {
            low = middle + 1;
        } else {
            high = middle;
        }
    }
    low.checked_sub(1).ok_or_else(|| Error::Column {
        column: "t".into(),
        reason: format!("has no sample at or before t = {t} s to continue the integrals from"),
    })
}

/// The integral variables at t continued from their value `start` at the sample $t_k$ (`from`: the
/// time and the integrand there) by the planner's Hermite rule ([`quadrature::HermiteIntegral`],
/// the same sub-intervals as on a sample interval of a plan of `samples` samples whose angles
/// travel `travel` rad) up to `to` (t and the integrand there); `integrand` evaluates it between.
/// At $t = t_k$ it is `start` itself.
pub(crate) fn continue_quadrature<const N: usize>(
    start: SVector<f64, N>,
    from: (f64, quadrature::HermiteSample<N>),
    to: (f64, quadrature::HermiteSample<N>),
    (samples, travel): (usize, f64),
    mut integrand: impl FnMut(f64) -> quadrature::HermiteSample<N>,
) -> SVector<f64, N> {
    if to.0 == from.0 {
        return start;
    }
    let mut integral = quadrature::HermiteIntegral::new(start, samples, travel);
    integral.advance(from.0, from.1, &mut integrand);
    integral.advance(to.0, to.1, integrand)
}

/// Number of equal pieces of the motion on which [`FlatOutput`] bounds the derivatives of φ and θ
/// once, to screen the sample intervals without a Taylor expansion of their own.
const BOUND_PIECES: usize = 32;

/// Number of Taylor coefficients of φ(t) and θ(t) in [`RateBounds::about`]: all of them (the
/// Hermite polynomials of [`FlatOutput`] have ten conditions, degree 9).
const TAYLOR: usize = 10;

impl FlatOutput {
    /// The Hermite polynomials between the boundary states (start, goal), whose derivatives
    /// (orders 0–4) are those of the motion with constant inputs through each state
    /// ([`flat_output_derivatives`]).
    ///
    /// # Errors
    /// [`Error::Singular`] when a boundary state lies on the flat output's singular set.
    fn new(states: &[FlatOutputState; 2], motion: &Motion, radius: f64) -> Result<Self> {
        let (t0, duration) = (motion.start_time, motion.duration);
        let [start, end] = [(&states[0], t0), (&states[1], t0 + duration)].map(|(state, time)| {
            let angles = Vector3::from(state.angles);
            let inputs = inputs_from_rates(&angles, &Vector3::from(state.rates), radius);
            let [phi, theta, psi] = state.angles;
            let x = [phi, theta, psi, state.contact[0], state.contact[1]];
            let y = flat_output_derivatives(&x, &inputs, radius);
            state_from_flat_output(&y, radius)
                .check_regular(time)
                .map(|()| y)
        });
        let (start, end) = (start?, end?);
        let phi = Polynomial::hermite(t0, duration, &start[0], &end[0])?;
        let theta = Polynomial::hermite(t0, duration, &start[1], &end[1])?;
        debug_assert!(phi.degree() < TAYLOR && theta.degree() < TAYLOR);
        // each a little wider than its piece, so that rounding at the ends loses nothing
        let piece = duration / BOUND_PIECES as f64;
        let pieces = (0..BOUND_PIECES)
            .map(|i| {
                let centre = t0 + (i as f64 + 0.5) * piece;
                RateBounds::about(&phi, &theta, centre, 0.5 * piece * (1.0 + 1e-6))
            })
            .collect();
        Ok(FlatOutput {
            phi,
            theta,
            // ζ enters the state through ζ, ζ̇, ζ̈ and the inputs through ζ⃛: four conditions
            zeta: Polynomial::hermite(t0, duration, &start[2][..4], &end[2][..4])?,
            pieces,
        })
    }

    /// The forward map of Proposition 3 at t: the polynomials' derivatives of orders 0–4 in one
    /// Horner pass each, then [`state_from_flat_output`].
    #[inline(always)]
    fn values(&self, t: f64, radius: f64) -> FlatSample {
        let jets = (
            self.phi.taylor(t),
            self.theta.taylor(t),
            self.zeta.taylor(t),
        );
        flat_output_jets(jets, radius)
    }

    /// Refuses the sample interval from `a` to `b` (both checked at the sample) where cos θ, the
    /// determinant of (58)/(60) or $|(p, q)|$ crosses zero or comes within its tolerance. The bounds
    /// of the pieces of the motion certify almost every interval at once; in the others a sign
    /// change is refused at its root, and the interval is searched with the bounds of its parts
    /// (`singular::first_below`; a sign change found inside is refused at its root too).
    ///
    /// # Errors
    /// [`Error::SingularSet`] naming the quantity and the time.
    fn check_between(&self, radius: f64, (a, wa): (f64, Watched), b: (f64, Watched)) -> Result<()> {
        let piece = |t: f64| {
            let at = (t - self.phi.start_time()) / self.phi.duration() * BOUND_PIECES as f64;
            (at.max(0.0) as usize).min(BOUND_PIECES - 1)
        };
        let pieces = &self.pieces[piece(a)..=piece(b.0)];
        if pieces
            .iter()
            .fold(RateBounds::default(), RateBounds::max)
            .certifies((a, &wa), (b.0, &b.1))
        {
            return Ok(());
        }
        let mut evaluate = |t: f64| Watched::of(&self.values(t, radius));
        let flipped = |w: &Watched| {
            let cos = w.cos_theta.signum() != wa.cos_theta.signum();
            (cos, w.determinant.signum() != wa.determinant.signum())
        };
        let mut end = b;
        if flipped(&b.1) == (false, false) {
            let below = |w: &Watched| flipped(w) != (false, false) || !w.regular();
            let certified = |x: (f64, &Watched), y: (f64, &Watched)| {
                let (centre, radius) = (0.5 * (x.0 + y.0), 0.5 * (y.0 - x.0));
                RateBounds::about(&self.phi, &self.theta, centre, radius).certifies(x, y)
            };
            match singular::first_below(&mut evaluate, &below, &certified, (a, wa), b) {
                None => return Ok(()),
                Some((time, w, true)) if flipped(&w) != (false, false) => end = (time, w),
                Some((time, w, found)) => return Err(touch_error((a, b.0), time, &w, found)),
            }
        }
        // opposite signs at a and `end`: the earlier root of cos θ and of the determinant
        let (cos, det) = flipped(&end.1);
        let mut crossings = Vec::new();
        if cos {
            let mut f = |t: f64| evaluate(t).cos_theta;
            let found = singular::root(&mut f, (a, wa.cos_theta), (end.0, end.1.cos_theta));
            // the value π/2 + kπ passed
            let theta = self.theta.value(found.time);
            let crossed = FRAC_PI_2 + ((theta - FRAC_PI_2) / PI).round() * PI;
            let error = singular::chart_crossing_error(a, b.0, found.time, crossed);
            crossings.push((found.time, error));
        }
        if det {
            let mut f = |t: f64| evaluate(t).determinant;
            let found = singular::root(&mut f, (a, wa.determinant), (end.0, end.1.determinant));
            crossings.push((found.time, flat_crossing_error((a, b.0), &found)));
        }
        let first = crossings.into_iter().min_by(|x, y| x.0.total_cmp(&y.0));
        first.map_or(Ok(()), |(_, error)| Err(error))
    }
}

/// What the checks between samples of [`FlatOutput`] watch at one time: cos θ, $pb - qa$ of
/// (58)/(60), $|(p, q)|$ and the distance to the singular set.
#[derive(Debug, Clone, Copy)]
struct Watched {
    cos_theta: f64,
    determinant: f64,
    speed: f64,
    distance: SingularDistance,
}

impl Watched {
    fn of(sample: &FlatSample) -> Self {
        let [p, q, _, _] = sample.rows_58;
        Watched {
            cos_theta: sample.cos_theta,
            determinant: sample.determinant,
            speed: (p * p + q * q).sqrt(),
            distance: sample.distance(),
        }
    }

    /// Inside the chart and at least [`FLAT_SINGULARITY_TOLERANCE`] from the singular set.
    fn regular(&self) -> bool {
        self.cos_theta.abs() >= CHART_TOLERANCE && self.distance.is_regular()
    }
}

/// Bounds $\Phi_k \ge |\varphi^{(k)}|$ and $\Theta_k \ge |\theta^{(k)}|$, k = 1, 2, 3, on an
/// interval (rad/s^k).
#[derive(Debug, Clone, Copy, Default)]
struct RateBounds {
    phi: [f64; 3],
    theta: [f64; 3],
}

impl RateBounds {
    /// The bounds on $[c - r, c + r]$ from the Taylor expansions of φ and θ about c, which are
    /// exact (polynomials of degree below [`TAYLOR`]): with $c_j = p^{(j)}(c)/j!$,
    /// $|p^{(k)}(c + x)| \le \sum_{j \ge k} \frac{j!}{(j-k)!} |c_j|\, r^{j-k}$, enlarged by 1e-9
    /// for the rounding of the evaluation.
    fn about(phi: &Polynomial, theta: &Polynomial, centre: f64, radius: f64) -> Self {
        let bounds = |p: &Polynomial| {
            let c = p.taylor::<TAYLOR>(centre).coefficients;
            [1, 2, 3].map(|k| {
                let falling = |j: usize| (0..k).map(|i| (j - i) as f64).product::<f64>();
                let sum = (k..TAYLOR)
                    .rev()
                    .fold(0.0, |acc, j| acc * radius + falling(j) * c[j].abs());
                sum * (1.0 + 1e-9)
            })
        };
        RateBounds {
            phi: bounds(phi),
            theta: bounds(theta),
        }
    }

    /// The larger of two bounds, component by component.
    fn max(self, other: &RateBounds) -> RateBounds {
        let max = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|k| a[k].max(b[k]));
        RateBounds {
            phi: max(self.phi, other.phi),
            theta: max(self.theta, other.theta),
        }
    }

    /// Whether, with these bounds on $[x, y]$, no watched function reaches its tolerance there
    /// (docs/spheres.md, "Singular sets between samples"): with $V = |(\Phi_1, \Theta_1)|$ and
    /// $V' = |(\Phi_2 + 2\Phi_1\Theta_1, \Theta_2 + \Theta_1^2 + \Phi_1^2)|$, cos θ moves at most
    /// at $\Theta_1$, $|(p, q)|$ at $V'$ and $pb - qa$ at $\Phi_1|\ddot B| + \Theta_1|\ddot A| +
    /// \Phi_2 V^2 + 2\Phi_1(\Phi_1|\dot A| + \Theta_1|\dot B|)$ (A = φ̇ cos θ, B = θ̇ sin θ), and
    /// the measures of [`FLAT_SINGULARITY_TOLERANCE`] are at least $|pb - qa|/(V V')$ and
    /// $|(p, q)|/V$; each function is bounded from its end values as in `singular::certified`.
    fn certifies(&self, (x, wx): (f64, &Watched), (y, wy): (f64, &Watched)) -> bool {
        let h = y - x;
        let ([f1, f2, f3], [t1, t2, t3]) = (self.phi, self.theta);
        // (rates and their products, far from overflow)
        let norm = |x: f64, y: f64| (x * x + y * y).sqrt();
        let v = norm(f1, t1);
        let dv = norm(f2 + 2.0 * f1 * t1, t2 + t1 * t1 + f1 * f1);
        let (da, db) = (f2 + f1 * t1, t2 + t1 * t1);
        let dda = f3 + 2.0 * f2 * t1 + f1 * t2 + f1 * t1 * t1;
        let ddb = t3 + 3.0 * t1 * t2 + t1 * t1 * t1;
        let det_rate = f1 * ddb + t1 * dda + f2 * v * v + 2.0 * f1 * (f1 * da + t1 * db);
        let tolerance = FLAT_SINGULARITY_TOLERANCE;
        singular::certified(wx.cos_theta, wy.cos_theta, t1 * h, CHART_TOLERANCE)
            & singular::certified(
                wx.determinant,
                wy.determinant,
                det_rate * h,
                tolerance * v * dv,
            )
            & (wx.speed + wy.speed - dv * h >= 2.0 * tolerance * v)
    }
}

/// The refusal of a plan whose determinant of (58)/(60) changes sign between the samples at `a`
/// and `b`, at the root `found`.
#[cold]
fn flat_crossing_error((a, b): (f64, f64), found: &singular::Found) -> Error {
    Error::SingularSet {
        time: found.time,
        finger: 0,
        quantity: "pb − qa".into(),
        value: found.value,
        reason: format!(
            "object: the determinant pb − qa of the system (58)/(60) for y = AX changes sign \
             between the samples at t = {a} s and t = {b} s: at t = {} s the plan crosses the \
             singular set of the flat output (58); change the boundary rates or the duration",
            found.time
        ),
    }
}

/// The refusal of a plan that comes within a tolerance of a singular set between the samples at
/// `a` and `b`, at `time` where the watched values are `w` — or, when not `found`, that could not
/// be bounded away from it within the search's budget.
#[cold]
fn touch_error((a, b): (f64, f64), time: f64, w: &Watched, found: bool) -> Error {
    // written so that NaN counts as below
    let chart = w.cos_theta.abs() >= CHART_TOLERANCE;
    let (quantity, value, what) = if !chart {
        ("cos θ", w.cos_theta, "cos θ of the RPY chart (gimbal lock)")
    } else if w.distance.rows < FLAT_SINGULARITY_TOLERANCE {
        (
            "pb − qa",
            w.distance.rows,
            "the sine between the rows of (58)/(60)",
        )
    } else {
        (
            "|(p, q)|",
            w.distance.denominator,
            "|(p, q)|/|(φ̇, θ̇)|, the denominator of (61),",
        )
    };
    let tolerance = if chart {
        FLAT_SINGULARITY_TOLERANCE
    } else {
        CHART_TOLERANCE
    };
    let between = format!("between the samples at t = {a} s and t = {b} s");
    let event = if found {
        format!("comes within {tolerance:.0e} of zero {between} ({value:.3e} at t = {time} s)")
    } else {
        let budget = singular::EVALUATION_BUDGET;
        format!("cannot be bounded away from {tolerance:.0e} {between} in {budget} evaluations")
    };
    Error::SingularSet {
        time,
        finger: 0,
        quantity: quantity.into(),
        value,
        reason: format!(
            "object: {what} {event}; change the boundary orientations, rates or the duration"
        ),
    }
}

/// The inputs $(u_1, u_2, u_3)$ of given RPY angles and rates, (62) with misprint 3:
/// $u_1 = R(\dot\theta\cos\varphi + \dot\psi\sin\varphi\cos\theta)$,
/// $u_2 = R(\dot\theta\sin\varphi - \dot\psi\cos\varphi\cos\theta)$, $u_3 = \dot\varphi - \dot\psi\sin\theta$.
pub fn inputs_from_rates(angles: &Vector3<f64>, rates: &Vector3<f64>, radius: f64) -> Vector3<f64> {
    let (sf, cf) = angles[0].sin_cos();
    let (st, ct) = angles[1].sin_cos();
    let (df, dt, dp) = (rates[0], rates[1], rates[2]);
    Vector3::new(
        radius * (dt * cf + dp * sf * ct),
        radius * (dt * sf - dp * cf * ct),
        df - dp * st,
    )
}

/// The right-hand side of (63) (and, with $u_3 = 0$, (64)) for the state
/// $(\varphi, \theta, \psi, x_C, y_C)$ and inputs $u$: the RPY rates and $(\dot x_C, \dot y_C) = (u_1, u_2)$.
pub fn kinematics_rhs(
    state: &SVector<f64, 5>,
    inputs: &Vector3<f64>,
    radius: f64,
) -> SVector<f64, 5> {
    let (sf, cf) = state[0].sin_cos();
    let (st, ct) = state[1].sin_cos();
    let (v1, v2) = (inputs[0] / radius, inputs[1] / radius);
    let lateral = (v1 * sf - v2 * cf) / ct;
    SVector::<f64, 5>::new(
        lateral * st + inputs[2],
        v1 * cf + v2 * sf,
        lateral,
        inputs[0],
        inputs[1],
    )
}

/// The cubic ψ(θ) of Section 4.2 (75) and the yaw φ(θ) it gives by (76), written in the pitch
/// travelled $v = \theta - \theta_I$ so that no formula cancels for a small pitch change
/// $\Delta = \theta_F - \theta_I$.
///
/// The four conditions $\psi(\theta_I) = \psi_I$, $\psi(\theta_F) = \psi_F$,
/// $\psi''(\theta_F) = 0$ and $\varphi(\theta_F) = \varphi_F$ leave the cubic
/// $$\psi = \psi_I + \frac{\Delta\psi}{\Delta}\,v + c_3\,P(v),\qquad P(v) = v(v - \Delta)(v - 2\Delta),$$
/// whose slope is $\psi'(\theta) = \Delta\psi/\Delta + c_3\,p(v)$ with
/// $p = P' = 3v^2 - 6\Delta v + 2\Delta^2$ (a cubic (75) with $a$ re-expanded about $\theta_I$).
/// Then $\varphi - \varphi_I = \int_0^v \sin(\theta_I + w)\,\psi'\,dw = \sin\theta_I\,A(v) +
/// \cos\theta_I\,B(v)$ with
/// $$A = \tfrac{\Delta\psi}{\Delta}\sin v + c_3\Big(P(v) - \int_0^v p\,(1 - \cos w)\,dw\Big),\qquad
/// B = \tfrac{\Delta\psi}{\Delta}(1 - \cos v) + c_3\int_0^v p \sin w\,dw,$$
/// from the moments $\int_0^v w^k \sin w\,dw$ and $\int_0^v w^k (1 - \cos w)\,dw$, $k \le 2$
/// ([`pitch_moments`]); $c_3$ solves the condition on $\varphi_F$. Since $\int_0^\Delta p = 0$, the
/// factor of $c_3$ at $\theta_F$ is of order $\cos\theta_I\,\Delta^4/4$ (the pitch change is what
/// lets the cubic steer φ), where the antiderivative form $F(\theta) - F(\theta_I)$ of the seed
/// cancels to a few digits for $\Delta \lesssim 0.1$ rad; in the form above every term is of the
/// size of the motion, and $\varphi(\theta_F) = \varphi_F$, $\psi(\theta_F) = \psi_F$,
/// $\psi''(\theta_F) = 0$ hold to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
struct NoPivotingCubic {
    /// $\theta_I$ and its sine and cosine.
    theta_start: f64,
    sin_start: f64,
    cos_start: f64,
    /// $\Delta = \theta_F - \theta_I$, rad.
    delta: f64,
    /// $\Delta\psi/\Delta$.
    slope: f64,
    /// $c_3$, rad⁻².
    c3: f64,
    /// $\varphi_I$, $\psi_I$.
    phi_start: f64,
    psi_start: f64,
}

/// Largest turn of ψ about its start the cubic of Section 4.2 may need (rad): the range of every
/// angle of a hand file ([`crate::hand::MAX_ANGLE`]), beyond which sin and cos lose digits.
const MAX_PSI_TRAVEL: f64 = crate::hand::MAX_ANGLE;

impl NoPivotingCubic {
    /// Solves the conditions of Section 4.2 between `start` and `goal` (φ, θ, ψ).
    ///
    /// # Errors
    /// A field error on `goal` when the condition on φ_F does not fix $c_3$ (its coefficient is
    /// zero), or when the cubic would turn ψ by more than [`MAX_PSI_TRAVEL`] (a pitch change too
    /// small for the yaw change asked).
    fn new(start: &Vector3<f64>, goal: &Vector3<f64>) -> Result<Self> {
        let (theta_start, delta) = (start[1], goal[1] - start[1]);
        let (sin_start, cos_start) = theta_start.sin_cos();
        let mut cubic = NoPivotingCubic {
            theta_start,
            sin_start,
            cos_start,
            delta,
            slope: (goal[2] - start[2]) / delta,
            c3: 0.0,
            phi_start: start[0],
            psi_start: start[2],
        };
        let (linear, coefficient) = cubic.phi_parts(delta);
        let c3 = (goal[0] - start[0] - linear) / coefficient;
        // max |P| on [0, Δ] is 2|Δ|³/(3√3), at v = Δ(1 − 1/√3)
        let travel = (goal[2] - start[2]).abs() + c3.abs() * 0.385 * delta.abs().powi(3);
        if !c3.is_finite() || !travel.is_finite() {
            return Err(Error::field(
                "goal",
                format!(
                    "gives a singular system for the cubic ψ(θ) of Section 4.2 (θ from {} to {} \
                     rad): φ(θ_F) does not depend on the cubic's coefficients; choose another goal \
                     pitch",
                    start[1], goal[1]
                ),
            ));
        }
        if travel > MAX_PSI_TRAVEL {
            return Err(Error::field(
                "goal.theta",
                format!(
                    "changes the pitch by {delta:.3e} rad only: to turn φ by {:.3e} rad the cubic \
                     ψ(θ) of Section 4.2 would turn ψ by about {travel:.3e} rad, more than \
                     {MAX_PSI_TRAVEL:e} rad; give a larger pitch change or a smaller yaw change",
                    goal[0] - start[0]
                ),
            ));
        }
        cubic.c3 = c3;
        Ok(cubic)
    }

    /// φ − φ_I at the pitch travelled `v`, as (the part of ψ's linear term, the factor of $c_3$).
    #[inline]
    fn phi_parts(&self, v: f64) -> (f64, f64) {
        let [sine, one_minus_cosine, sin_v] = pitch_moments(v);
        let d = self.delta;
        let p_cosine = 3.0 * one_minus_cosine[2] - 6.0 * d * one_minus_cosine[1]
            + 2.0 * d * d * one_minus_cosine[0];
        let p_sine = 3.0 * sine[2] - 6.0 * d * sine[1] + 2.0 * d * d * sine[0];
        let big_p = v * (v - d) * (v - 2.0 * d);
        (
            self.slope * (self.sin_start * sin_v[0] + self.cos_start * sine[0]),
            self.sin_start * (big_p - p_cosine) + self.cos_start * p_sine,
        )
    }

    /// φ, ψ and the θ-derivatives ψ′, ψ″, ψ‴ at pitch θ.
    #[inline]
    fn at(&self, theta: f64) -> (f64, f64, [f64; 3]) {
        let v = theta - self.theta_start;
        let d = self.delta;
        let (linear, coefficient) = self.phi_parts(v);
        let phi = self.phi_start + (linear + self.c3 * coefficient);
        let psi = self.psi_start + (self.slope * v + self.c3 * (v * (v - d) * (v - 2.0 * d)));
        let slopes = [
            self.slope + self.c3 * (3.0 * v * v - 6.0 * d * v + 2.0 * d * d),
            self.c3 * (6.0 * v - 6.0 * d),
            6.0 * self.c3,
        ];
        (phi, psi, slopes)
    }
}

/// The moments $\int_0^v w^k \sin w\,dw$ and $\int_0^v w^k(1 - \cos w)\,dw$, $k = 0, 1, 2$, and
/// $\sin v$ (in the first entry of the third array): by their power series
/// $\sum_n (-1)^n v^{2n+k+2}/((2n+1)!\,(2n+k+2))$ and
/// $\sum_{n\ge1} (-1)^{n+1} v^{2n+k+1}/((2n)!\,(2n+k+1))$ for $|v| \le 1$ (ten terms: the next
/// is below 10⁻²⁰ of the first), where the closed forms cancel, and in closed form beyond.
#[inline]
fn pitch_moments(v: f64) -> [[f64; 3]; 3] {
    let (sv, cv) = v.sin_cos();
    if v.abs() > 1.0 {
        let cosine = [sv, v * sv + cv - 1.0, v * v * sv + 2.0 * v * cv - 2.0 * sv];
        return [
            [
                1.0 - cv,
                sv - v * cv,
                -v * v * cv + 2.0 * v * sv + 2.0 * cv - 2.0,
            ],
            [
                v - cosine[0],
                v * v / 2.0 - cosine[1],
                v * v * v / 3.0 - cosine[2],
            ],
            [sv, 0.0, 0.0],
        ];
    }
    let v2 = v * v;
    let mut sine = [0.0; 3];
    let mut one_minus_cosine = [0.0; 3];
    // term n of the sine series without its power: (−1)^n / (2n+1)!; of the cosine series: (−1)^(n+1)/(2n)!
    let mut sine_factor = 1.0;
    let mut cosine_factor = 0.5;
    let mut sine_power = v2; // v^(2n+2)
    let mut cosine_power = v2 * v; // v^(2n+1), from n = 1
    for n in 0..10 {
        let m = 2.0 * n as f64;
        for k in 0..3 {
            let kf = k as f64;
            let vk = [1.0, v, v2][k];
            sine[k] += sine_factor * sine_power * vk / (m + kf + 2.0);
            one_minus_cosine[k] += cosine_factor * cosine_power * vk / (m + kf + 3.0);
        }
        sine_factor /= -(m + 2.0) * (m + 3.0);
        cosine_factor /= -(m + 3.0) * (m + 4.0);
        sine_power *= v2;
        cosine_power *= v2;
    }
    [sine, one_minus_cosine, [sv, 0.0, 0.0]]
}

// ---------------------------------------------------------------------------------------------
// The flat output of Proposition 3 and its two maps
// ---------------------------------------------------------------------------------------------

/// $p = \dot\varphi\sin\varphi\cos\theta + \dot\theta\cos\varphi\sin\theta$ and
/// $q = -\dot\varphi\cos\varphi\cos\theta + \dot\theta\sin\varphi\sin\theta$, the row of (58).
fn row_58<const N: usize>(phi: &Jet<N>, theta: &Jet<N>) -> (Jet<N>, Jet<N>) {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    row_58_of(
        &phi.derivative(),
        &theta.derivative(),
        (&sf, &cf),
        (&st, &ct),
    )
}

/// [`row_58`] from the jets of $\dot\varphi$, $\dot\theta$ and of the sines and cosines of φ, θ.
#[inline(always)]
fn row_58_of<const N: usize>(
    df: &Jet<N>,
    dt: &Jet<N>,
    (sf, cf): (&Jet<N>, &Jet<N>),
    (st, ct): (&Jet<N>, &Jet<N>),
) -> (Jet<N>, Jet<N>) {
    let (df, dt, sf, cf, st, ct) = (*df, *dt, *sf, *cf, *st, *ct);
    (df * sf * ct + dt * cf * st, dt * sf * st - df * cf * ct)
}

/// The flat output $\zeta$ of (58) as a jet, from the jets of the state
/// $(\varphi, \theta, \psi, x_C, y_C)$: $\zeta = (p y_1 + q y_2)/R$ with $y = AX$ (56), (59):
/// $y_1 = R(\theta\cos\varphi + \psi\sin\varphi\cos\theta) - x_C$,
/// $y_2 = R(\theta\sin\varphi - \psi\cos\varphi\cos\theta) - y_C$.
fn zeta_of_state<const N: usize>(x: &[Jet<N>; 5], radius: f64) -> Jet<N> {
    let (sf, cf) = x[0].sin_cos();
    let (_, ct) = x[1].sin_cos();
    let y1 = (x[1] * cf + x[2] * sf * ct) * radius - x[3];
    let y2 = (x[1] * sf - x[2] * cf * ct) * radius - x[4];
    let (p, q) = row_58(&x[0], &x[1]);
    (p * y1 + q * y2) * (1.0 / radius)
}

/// The flat output (58) of a state $(\varphi, \theta, \psi, x_C, y_C)$ with inputs $u$ (m/s, m/s,
/// rad/s): $(\varphi, \theta, \zeta)$, with $\dot\varphi, \dot\theta$ from (63).
///
/// # Errors
/// [`Error::Singular`] outside the RPY chart (at `time`).
pub fn flat_output(
    state: &[f64; 5],
    inputs: &Vector3<f64>,
    radius: f64,
    time: f64,
) -> Result<Vector3<f64>> {
    check_chart(state[1], time)?;
    let rates = kinematics_rhs(&SVector::<f64, 5>::from(*state), inputs, radius);
    let jet = |v: f64, d: f64| Jet::<2>::from_derivatives(&[v, d]);
    let x = [
        jet(state[0], rates[0]),
        jet(state[1], rates[1]),
        jet(state[2], rates[2]),
        jet(state[3], rates[3]),
        jet(state[4], rates[4]),
    ];
    Ok(Vector3::new(
        state[0],
        state[1],
        zeta_of_state(&x, radius).value(),
    ))
}

/// The derivatives (orders 0–4) of the flat output $(\varphi, \theta, \zeta)$ along the motion that
/// leaves `state` with constant `inputs`: the state's Taylor expansion is obtained from (63) by the
/// recursion $x_{k+1} = [f(x, u)]_k / (k + 1)$, then mapped through (58). These are the boundary
/// conditions that make the forward map reproduce the state and the inputs.
pub fn flat_output_derivatives(
    state: &[f64; 5],
    inputs: &Vector3<f64>,
    radius: f64,
) -> [[f64; 5]; 3] {
    const M: usize = 6;
    let mut x = state.map(Jet::<M>::constant);
    let (v1, v2, u3) = (inputs[0] / radius, inputs[1] / radius, inputs[2]);
    for k in 0..M - 1 {
        let (sf, cf) = x[0].sin_cos();
        let (st, ct) = x[1].sin_cos();
        let lateral = (sf * v1 - cf * v2) / ct;
        let f = [
            lateral * st + Jet::constant(u3),
            cf * v1 + sf * v2,
            lateral,
            Jet::constant(inputs[0]),
            Jet::constant(inputs[1]),
        ];
        for i in 0..5 {
            x[i].coefficients[k + 1] = f[i].coefficients[k] / (k + 1) as f64;
        }
    }
    let zeta = zeta_of_state(&x, radius);
    let five = |j: &Jet<M>| {
        let d = j.derivatives();
        [d[0], d[1], d[2], d[3], d[4]]
    };
    [five(&x[0]), five(&x[1]), five(&zeta)]
}

/// Distance of a flat-output sample to the singular set (see [`FLAT_SINGULARITY_TOLERANCE`]).
#[derive(Debug, Clone, Copy)]
struct SingularDistance {
    /// $|pb - qa| / (\lVert(p, q)\rVert \lVert(a, b)\rVert)$.
    rows: f64,
    /// $\sqrt{p^2 + q^2} / \sqrt{\dot\varphi^2 + \dot\theta^2}$.
    denominator: f64,
}

impl SingularDistance {
    /// The distance from the values of p, q, a, b and $(\dot\varphi, \dot\theta)$; a measure that
    /// is undefined (NaN) is 0.
    fn of([p, q, a, b]: [f64; 4], [df, dt]: [f64; 2]) -> Self {
        // squared norms (the entries are angles, rates and their products, far from overflow)
        let first = p * p + q * q;
        SingularDistance {
            // f64::max gives 0 for NaN
            rows: ((p * b - q * a) / (first * (a * a + b * b)).sqrt())
                .abs()
                .max(0.0),
            denominator: (first / (df * df + dt * dt)).sqrt().max(0.0),
        }
    }

    /// Whether both measures are at least [`FLAT_SINGULARITY_TOLERANCE`].
    fn is_regular(&self) -> bool {
        self.rows >= FLAT_SINGULARITY_TOLERANCE && self.denominator >= FLAT_SINGULARITY_TOLERANCE
    }
}

/// What the forward map of Proposition 3 gives at one time.
#[derive(Debug, Clone, Copy)]
pub struct FlatSample {
    /// Angles, rates, inputs, contact point and ζ.
    pub kinematics: SphereKinematics,
    /// The sign-carrying determinant $pb - qa$ of (58)/(60).
    pub determinant: f64,
    /// p, q, a, b of (58)/(60).
    rows_58: [f64; 4],
    /// ω of (10), rad/s.
    omega: [f64; 3],
    cos_theta: f64,
}

impl FlatSample {
    fn distance(&self) -> SingularDistance {
        let rates = self.kinematics.rates;
        SingularDistance::of(self.rows_58, [rates[0], rates[1]])
    }

    /// Whether the sample is at least [`FLAT_SINGULARITY_TOLERANCE`] from the singular set.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `time` when it is not.
    pub fn check_regular(&self, time: f64) -> Result<()> {
        let distance = self.distance();
        if distance.is_regular() {
            return Ok(());
        }
        Err(Error::Singular {
            time,
            reason: format!(
                "the flat output Y = (φ, θ, ζ) of (58) is singular here: the system (58)/(60) for \
                 y = AX has rows at sine {:.3e} and the denominator of (61) is {:.3e} of the pitch \
                 and yaw rates (both must be ≥ {FLAT_SINGULARITY_TOLERANCE:.0e}); rest states \
                 (φ̇ = θ̇ = 0) lie on this set — give boundary rates that keep the sphere rolling \
                 (typically φ̇ ≠ 0 of one sign along the whole plan)",
                distance.rows, distance.denominator
            ),
        })
    }
}

/// The forward map of Proposition 3: from the flat output $(\varphi, \theta, \zeta)$ and its
/// derivatives (orders 0–4; ζ's fourth is not used) to the state and the inputs:
/// solve $\frac1R\begin{pmatrix}p & q\\ a & b\end{pmatrix} y = (\zeta, \dot\zeta + \theta\dot\varphi^2\cos\theta)$
/// ((58), (60)), then $\psi$ from (61) — both of its forms, combined as
/// $\psi = \bigl(-q(\dot y_1/R + \theta\dot\varphi\sin\varphi) + p(\dot y_2/R - \theta\dot\varphi\cos\varphi)\bigr)/(p^2 + q^2)$ —
/// then $x_C, y_C$ from $y = AX$ (misprint 7) and $u = (\dot x_C, \dot y_C, \dot\varphi - \dot\psi\sin\theta)$.
/// All derivatives are exact (jets).
pub fn state_from_flat_output(y: &[[f64; 5]; 3], radius: f64) -> FlatSample {
    let [phi, theta, zeta] = y.map(|d| Jet::<5>::from_derivatives(&d));
    flat_output_jets((phi, theta, zeta.truncate()), radius)
}

/// [`state_from_flat_output`] from the jets of φ, θ (5 coefficients) and ζ (4).
fn flat_output_jets((phi, theta, zeta): (Jet<5>, Jet<5>, Jet<4>), radius: f64) -> FlatSample {
    // Each quantity is carried to the order its consumers need, and no further (truncated jets
    // give the same low-order coefficients bit for bit, [`Jet::truncate`]): x_C, y_C and ψ to
    // order 1 (2 coefficients); y to order 2 (3), because ψ needs ẏ; (p, q) to order 3 (4),
    // because (a, b) = (ṗ, q̇) enter y; hence φ, θ to order 4 (5 coefficients). The sines and
    // cosines of φ and θ are expanded once.
    let (phi_dot, theta_dot) = (phi.derivative(), theta.derivative());
    let (sf, cf) = phi.truncate::<4>().sin_cos_with(phi.value().sin_cos());
    let (st, ct) = theta.truncate::<4>().sin_cos_with(theta.value().sin_cos());
    let (p, q) = row_58_of(
        &phi_dot.truncate::<4>(),
        &theta_dot.truncate::<4>(),
        (&sf, &cf),
        (&st, &ct),
    );
    // order 2: (58) and (60) solved for y
    let (a, b) = (
        p.derivative().truncate::<3>(),
        q.derivative().truncate::<3>(),
    );
    let (p3, q3) = (p.truncate::<3>(), q.truncate::<3>());
    let (theta3, phi_dot3) = (theta.truncate::<3>(), phi_dot.truncate::<3>());
    let r1 = zeta.truncate::<3>() * radius;
    let r2 = (zeta.derivative().truncate::<3>()
        + theta3 * phi_dot3 * phi_dot3 * ct.truncate::<3>())
        * radius;
    let det = p3 * b - q3 * a;
    let inverse_det = det.recip();
    let y1 = (b * r1 - q3 * r2) * inverse_det;
    let y2 = (p3 * r2 - a * r1) * inverse_det;
    // order 1: ψ from (61), the contact point from y = AX (misprint 7)
    let (p2, q2) = (p.truncate::<2>(), q.truncate::<2>());
    let (theta2, phi_dot2) = (theta.truncate::<2>(), phi_dot.truncate::<2>());
    let (sf2, cf2, ct2) = (sf.truncate::<2>(), cf.truncate::<2>(), ct.truncate::<2>());
    let n1 = y1.derivative().truncate::<2>() * (1.0 / radius) + theta2 * phi_dot2 * sf2;
    let n2 = y2.derivative().truncate::<2>() * (1.0 / radius) - theta2 * phi_dot2 * cf2;
    let psi = (p2 * n2 - q2 * n1) / (p2 * p2 + q2 * q2);
    let x_c = (theta2 * cf2 + psi * sf2 * ct2) * radius - y1.truncate::<2>();
    let y_c = (theta2 * sf2 - psi * cf2 * ct2) * radius - y2.truncate::<2>();
    let rates = [phi_dot.value(), theta_dot.value(), psi.derivative().value()];
    let u3 = rates[0] - rates[2] * st.value();
    let omega =
        rotations::angular_velocity_of((sf.value(), cf.value()), (st.value(), ct.value()), rates);
    FlatSample {
        kinematics: SphereKinematics {
            angles: Vector3::new(phi.value(), theta.value(), psi.value()),
            rates: Vector3::from(rates),
            inputs: Vector3::new(x_c.derivative().value(), y_c.derivative().value(), u3),
            contact: Vector2::new(x_c.value(), y_c.value()),
            zeta: [zeta.value(), zeta.derivative().value()],
        },
        determinant: det.value(),
        rows_58: [p.value(), q.value(), a.value(), b.value()],
        omega,
        cos_theta: ct.value(),
    }
}

// ---------------------------------------------------------------------------------------------
// Verification
// ---------------------------------------------------------------------------------------------

/// Every check of a sphere-plane plan, from its columns and the hand description alone (the
/// planner is not used: a plan read back from disk is checked the same way).
///
/// # Errors
/// The errors of [`SpherePlaneHand::resolve`]; [`Error::Column`] for a column the checks need that
/// the table lacks; [`Error::Integration`] when the re-integration fails.
pub fn verify_table(hand: &SpherePlaneHand, table: &Table) -> Result<Report> {
    let hand = hand.resolve()?;
    let grid = LocalTimes::of(table)?;
    let columns = SpherePlaneColumns::resolve(table.names(), &hand.planner())?;
    let mut report = verify_columns(&hand, &columns, table)?;
    let (reintegration, quadrature) = reintegration(&hand, &columns, table, &grid)?;
    report.push(reintegration);
    if let Some(q) = quadrature {
        report.push(q);
    }
    Ok(report)
}

/// Re-integrates (64) (two inputs) or (63) (three inputs) by DOP853 over every sample interval
/// from the exported state, with the *exported* inputs $u$ interpolated between samples, and
/// compares with the exported states ([`reintegration_checks`]); the `quadrature` check only where
/// the contact point is a quadrature (not `flat_output`).
fn reintegration(
    hand: &ResolvedSpherePlane,
    c: &SpherePlaneColumns,
    table: &Table,
    grid: &LocalTimes,
) -> Result<(Check, Option<Check>)> {
    let radius = hand.radius;
    let state = [
        c.angles[0],
        c.angles[1],
        c.angles[2],
        c.contact[0],
        c.contact[1],
    ];
    let signal = |column: Column| Signal::from_columns(table, column, None, None);
    let (u1, u2, u3) = (
        signal(c.inputs[0]),
        signal(c.inputs[1]),
        c.pivoting.map(signal),
    );
    let descriptions = (
        "state (φ, θ, ψ, x_C/R, y_C/R) re-integrated by (64) or (63) (DOP853) over each sample \
         interval from the exported state, with the exported inputs interpolated between samples, \
         against the exported state at the interval's end (allowing the interpolation error \
         estimated from two interpolants)",
        "integral variables x_C, y_C (Hermite quadrature of u1, u2) against the re-integrated \
         ones, relative to max(R, |x_C|, |y_C|) (allowing the interpolation error)",
    );
    // the allowance of each input separately: θ̇ = (u1 cos φ + u2 sin φ)/R cancels large inputs
    let (reintegration, quadrature) = match &u3 {
        Some(u3) => reintegration_checks(
            table,
            grid,
            state,
            radius,
            &[3, 4],
            descriptions,
            [&u1, &u2, u3],
            |u, _, x| kinematics_rhs(x, &Vector3::from(*u), radius),
        )?,
        None => reintegration_checks(
            table,
            grid,
            state,
            radius,
            &[3, 4],
            descriptions,
            [&u1, &u2],
            |u, _, x| kinematics_rhs(x, &Vector3::new(u[0], u[1], 0.0), radius),
        )?,
    };
    let flat = matches!(hand.ends, SpherePlaneEnds::FlatOutput(_));
    Ok((reintegration, (!flat).then_some(quadrature)))
}

/// The `reintegration` and `quadrature` checks of a sphere structure: the state in the columns
/// `state` — three RPY angles (rad), then contact coordinates (m, compared relative to R) — is
/// integrated by `rhs` over every sample interval from the exported state
/// ([`crate::verification::sampled::reintegrate`]) and compared with the exported state at the
/// interval's end, and the defects summed over the plan too; `quadrature` compares the integral
/// variables (the indices `integrals` of `state`) in m, relative to max(R, their largest value).
/// Both allow the interpolation error estimated from two interpolants.
///
/// # Errors
/// [`Error::Integration`] when an integration fails.
#[allow(clippy::too_many_arguments)]
pub(crate) fn reintegration_checks<const N: usize, const M: usize>(
    table: &Table,
    grid: &LocalTimes,
    state: [Column; N],
    radius: f64,
    integrals: &[usize],
    (description, quadrature_description): (&'static str, &'static str),
    inputs: [&Signal; M],
    rhs: impl Fn(&[f64; M], f64, &SVector<f64, N>) -> SVector<f64, N> + Sync,
) -> Result<(Check, Check)> {
    let names = state.map(|column| table.names()[column.index()].as_str());
    let columns = state.map(|column| table.values(column));
    let exported: Vec<SVector<f64, N>> = (0..grid.tau.len())
        .map(|k| SVector::from(columns.each_ref().map(|c| c[k])))
        .collect();
    let integrated = reintegrate_inputs(grid, &exported, radius, inputs, rhs)?;
    let mut residual = Residual::standard(Standard::Reintegration, description);
    residual.scale_by(1.0);
    let mut quadrature = Residual::new("quadrature", quadrature_description, 1e-12);
    quadrature.scale_by(radius);
    for &i in integrals {
        columns[i]
            .iter()
            .for_each(|value| quadrature.scale_by(*value));
    }
    let unit = |i: usize| if i < 3 { 1.0 } else { radius };
    for (k, (x, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
        let t = grid.start + grid.tau[k];
        for i in 0..N {
            let (defect, allowed) = ((x[i] - columns[i][k]) / unit(i), spread[i] / unit(i));
            residual.record_allowed(t, defect, allowed, names[i]);
        }
        for &i in integrals {
            quadrature.record_allowed(t, x[i] - columns[i][k], spread[i], names[i]);
        }
        // the defects summed over the plan: a drift too small to see on one interval
        let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
        for i in 0..N {
            let (drift, allowed) = (drift[i] / unit(i), allowance[i] / unit(i));
            residual.record_allowed(t, drift, allowed, names[i]);
        }
    }
    Ok((residual.finish(), quadrature.finish()))
}

/// The checks that read the exported columns only (and the hand description).
///
/// The angular velocity is always recomputed by (10) from the exported angles and rates; the
/// derived columns `omega_x omega_y omega_z` are compared with it where the table has them.
fn verify_columns(
    hand: &ResolvedSpherePlane,
    c: &SpherePlaneColumns,
    table: &Table,
) -> Result<Report> {
    let radius = hand.radius;
    let mut rolling = Residual::standard(
        Standard::RollingTangential,
        "tangential velocity of the sphere's material point at the contact (ṗ_o + ω × r, ω from (10) \
         of the exported angles and rates, r = (0, 0, −R)) relative to the plane's (exported \
         x_d_dot, y_d_dot, and −(u1, u2) by Section 3.2), relative to the largest R|ω|",
    );
    let mut normal = Residual::standard(
        Standard::ContactNormalVelocity,
        "normal (z) component of the same relative velocity",
    );
    let mut omega_check = Residual::new(
        "angular_velocity",
        "exported omega columns against (10) of the exported angles and rates, relative to max |ω|",
        verification::GEOMETRY_TOLERANCE,
    );
    let mut pivoting = Residual::new(
        "pivoting",
        "ω_z = φ̇ − ψ̇ sin θ from the exported rates against the pivoting input (0 for no_pivoting, \
         (12); u3 otherwise, (63)), relative to max |ω|",
        verification::GEOMETRY_TOLERANCE,
    );
    for k in 0..table.rows() {
        let row = table.row(k);
        let t = row[c.t];
        let omega = angular_velocity(&vector(row, c.angles), &vector(row, c.rates));
        let r = Vector3::new(0.0, 0.0, -radius);
        let sphere = spatial_material_velocity(&Vector3::zeros(), &omega, &r);
        // the plane's velocity, exported twice: its own columns and −(u1, u2) (misprint 6)
        let [x_d_dot, y_d_dot] = c.plane_velocity.map(|column| row[column]);
        let [u1, u2] = c.inputs.map(|column| row[column]);
        for plane in [
            Vector3::new(x_d_dot, y_d_dot, 0.0),
            Vector3::new(-u1, -u2, 0.0),
        ] {
            let relative = sphere - plane;
            rolling.record(t, relative.xy().norm());
            normal.record(t, relative.z);
        }
        rolling.scale_by(radius * omega.norm());
        normal.scale_by(radius * omega.norm());
        if let Some(exported) = c.omega {
            omega_check.record(t, (vector(row, exported) - omega).norm());
            omega_check.scale_by(omega.norm());
        }
        pivoting.record(t, omega.z - c.pivoting.map_or(0.0, |u3| row[u3]));
        pivoting.scale_by(omega.norm());
    }

    let mut boundary_check = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (orientation, contact \
         point where prescribed, and the rates: zero for rest-to-rest plans, the given ones and \
         their inputs (62) for flat_output)",
    );
    let rows = [0, table.rows() - 1];
    let full = matches!(hand.ends, SpherePlaneEnds::FullConfiguration(_));
    let mut windings = None;
    for (row, (angles, contact, rates)) in rows.into_iter().zip(hand.boundary_states()) {
        // angles in rad, rates in rad/s: x_c, y_c, u1, u2 are compared divided by R
        let mut expected: Vec<(Column, f64, f64)> = Vec::new();
        if full && row > 0 {
            // the goal orientation is a rotation: ‖Ω_a − Ω_b‖_F = 2√2 sin(ϑ/2), ϑ the angle of
            // Ω_aᵀ Ω_b
            let exported = vector(table.row(row), c.angles);
            let distance =
                (rotations::rpy_matrix(&exported) - rotations::rpy_matrix(&angles.into())).norm();
            let angle = 2.0
                * (distance / (2.0 * std::f64::consts::SQRT_2))
                    .min(1.0)
                    .asin();
            boundary_check.record(table.value(row, c.t), angle);
            let turns = |i: usize| ((exported[i] - angles[i]) / (2.0 * PI)).round();
            windings = Some([turns(0), turns(1), turns(2)]);
        } else {
            expected.extend(c.angles.into_iter().zip(angles).map(|(c, v)| (c, v, 1.0)));
        }
        if let Some(contact) = contact {
            expected.extend(
                c.contact
                    .into_iter()
                    .zip(contact)
                    .map(|(c, v)| (c, v, radius)),
            );
        }
        let rates = rates.or((hand.motion.kappa >= 1).then_some([0.0; 3]));
        if let Some(rates) = rates {
            let u = inputs_from_rates(&angles.into(), &rates.into(), radius);
            expected.extend(c.rates.into_iter().zip(rates).map(|(c, v)| (c, v, 1.0)));
            expected.extend([(c.inputs[0], u[0], radius), (c.inputs[1], u[1], radius)]);
            expected.extend(c.pivoting.map(|u3| (u3, u[2], 1.0)));
        }
        verification::boundary_columns(table, c.t, row, &expected, &mut boundary_check);
    }

    let mut boundary_check = boundary_check.finish();
    if let Some([phi, theta, psi]) = windings {
        boundary_check.description.push_str(&format!(
            "; the goal orientation compared as a rotation (angle of Ω_goalᵀ Ω_final, rad): the \
             final (φ, θ, ψ) are the goal's plus ({phi}, {theta}, {psi}) × 2π to the nearest turn"
        ));
    }
    let mut checks = vec![rolling.finish(), normal.finish()];
    if c.omega.is_some() {
        checks.push(omega_check.finish());
    }
    checks.extend([
        pivoting.finish(),
        boundary_check,
        verification::derivative_consistency(table),
    ]);
    if let (Some([zeta, _]), Some(u3)) = (c.zeta, c.pivoting) {
        checks.push(flat_output_check(c, zeta, u3, table, radius));
    }
    Ok(Report::new(
        "sphere_plane",
        table.rows(),
        checks,
        Vec::new(),
    ))
}

/// The inverse map of Proposition 3 on the exported columns: (58) of the exported state and inputs
/// against the exported ζ.
fn flat_output_check(
    c: &SpherePlaneColumns,
    zeta: Column,
    u3: Column,
    table: &Table,
    radius: f64,
) -> Check {
    let mut residual = Residual::new(
        "flat_output",
        "ζ of (58) from the exported state and inputs (rates by (63)) against the exported ζ, \
         relative to max |ζ|",
        verification::ROLLING_TOLERANCE,
    );
    for k in 0..table.rows() {
        let row = table.row(k);
        let t = row[c.t];
        let [phi, theta, psi] = c.angles.map(|column| row[column]);
        let state = [phi, theta, psi, row[c.contact[0]], row[c.contact[1]]];
        let inputs = Vector3::new(row[c.inputs[0]], row[c.inputs[1]], row[u3]);
        match flat_output(&state, &inputs, radius, t) {
            Ok(y) => residual.record(t, y[2] - row[zeta]),
            Err(_) => residual.record(t, f64::NAN),
        }
        residual.scale_by(row[zeta]);
    }
    residual.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The moments of [`pitch_moments`] against a composite Simpson rule of 20 000 intervals, on
    /// both sides of the switch between the series and the closed forms (|v| = 1), relative to the
    /// size of each moment.
    #[test]
    fn pitch_moments_agree_with_quadrature_on_both_branches() {
        for v in [1e-6, -0.01, 0.3, 0.999_999, 1.000_001, -2.0, 3.0] {
            let [sine, one_minus_cosine, sin_v] = pitch_moments(v);
            let n = 20_000;
            let h = v / n as f64;
            for k in 0..3 {
                let simpson = |f: &dyn Fn(f64) -> f64| {
                    (0..=n)
                        .map(|j| {
                            let w = if j == 0 || j == n {
                                1.0
                            } else if j % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            };
                            w * f(j as f64 * h)
                        })
                        .sum::<f64>()
                        * h
                        / 3.0
                };
                let s = simpson(&|w: f64| w.powi(k as i32) * w.sin());
                // 1 − cos w = 2 sin²(w/2), which does not cancel
                let c = simpson(&|w: f64| w.powi(k as i32) * 2.0 * (w / 2.0).sin().powi(2));
                assert!((sine[k] - s).abs() <= 1e-12 * s.abs(), "{v} sin {k}");
                assert!(
                    (one_minus_cosine[k] - c).abs() <= 1e-12 * c.abs(),
                    "{v} 1 - cos {k}"
                );
            }
            assert_eq!(sin_v[0], v.sin());
        }
    }

    /// The cubic of Section 4.2 meets its four conditions to rounding, for a small and a large
    /// pitch change.
    #[test]
    fn the_no_pivoting_cubic_meets_its_conditions() {
        for (start, goal) in [
            ([0.0, 0.0, 0.0], [-2.2, -0.01, 0.0]),
            ([1.0, 0.5, -0.3], [0.2, 0.62, 1.4]),
            ([0.3, -1.2, 2.0], [-1.0, 1.1, -2.0]),
        ] {
            let (start, goal) = (Vector3::from(start), Vector3::from(goal));
            let cubic = NoPivotingCubic::new(&start, &goal).unwrap();
            let (phi, psi, [_, second, _]) = cubic.at(start[1]);
            assert_eq!((phi, psi), (start[0], start[2]));
            let (phi, psi, [_, second_end, _]) = cubic.at(goal[1]);
            assert!((phi - goal[0]).abs() <= 4.0 * f64::EPSILON * goal[0].abs().max(1.0));
            assert!((psi - goal[2]).abs() <= 4.0 * f64::EPSILON * goal[2].abs().max(1.0));
            assert_eq!(second_end, 0.0);
            assert!(second.is_finite());
        }
    }
}
