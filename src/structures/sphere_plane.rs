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
//! # Three planners (the hand file's `planner`)
//! * `no_pivoting` — Section 4.2, two inputs, $u_3 \equiv 0$ (system (64), Proposition 4).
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
//! * `flat_output` — Proposition 3, three inputs. The flat output $Y = (\varphi, \theta, \zeta)$ of
//!   (58) is Hermite-interpolated between two states *with their rates*; the boundary derivatives
//!   of $Y$ are those of the motion with constant inputs through each boundary state (a Taylor
//!   expansion of (63)), so the plan starts and ends at the given five-dimensional states
//!   (orientation **and** contact point) with the given rates. State and inputs follow from $Y$ by
//!   (60), (61) and misprint 7. Rest states lie on the singular set of this flat output (both rows of
//!   the system (58)/(60) vanish with $\dot\varphi = \dot\theta = 0$), so both ends must move; a plan
//!   that comes near or crosses the singular set is refused with the time.
//! * `rest_to_rest` — three inputs, all three angles rest-to-rest polynomials (70), $u_1, u_2$ from
//!   (62), $u_3$ from (63) ($u_3 = \dot\varphi - \dot\psi\sin\theta$), $x_C, y_C$ by quadrature
//!   (not prescribable, as in Remark 6).
//!
//! The derivatives of the flat output's maps are computed exactly with truncated Taylor series
//! ([`crate::jet`]), never by finite differences.
//!
//! # One pass over the samples (1001 samples)
//! Every planner makes one pass over the samples, one sample at a time; a row is the planner's
//! evaluation at its time ([`SpherePlane::kinematics`] at a sample time gives it exactly).
//! * `flat_output`: at each time, one fused Horner pass per polynomial straight to its Taylor
//!   coefficients (`Polynomial::taylor`, orders 0–4), the sines and cosines of φ and θ expanded
//!   once as jets, and every quantity carried only to the order its consumers need
//!   ([`Jet::truncate`]; the same bits as the full-order chain).
//! * `no_pivoting`, `rest_to_rest`: both move along one rest-to-rest profile s(t) of (70)
//!   (`rest_to_rest`: all three angles linear in s; `no_pivoting`: θ linear in s, ψ and φ
//!   functions of θ), so ω = ṡ g(s) with g carried as a jet in s of order 2 and ω, ω̇, ω̈ by the
//!   chain rule ([`rate_along_profile`]); the profile's derivatives come in closed form
//!   ([`RestToRestProfile::profile_derivatives`]). The contact point is the running quadrature of
//!   $(\dot x_C, \dot y_C)$ by the two-point Hermite rule of order six on the sample grid
//!   ([`quadrature::HermiteIntegral`]), which uses the integrand and its two derivatives at the
//!   samples only: no evaluation between samples on grids of 1001 samples or more (while the
//!   angles travel at most 10 rad; [`quadrature::hermite_substeps`]).

use crate::hand::{
    finite, in_range, positive, Angle, Hand, Motion, COORDINATE_RANGE, LENGTH_RANGE, RATE_RANGE,
};
use crate::interpolation::{rate_along_profile, sample_times, Polynomial, RestToRestProfile};
use crate::jet::Jet;
use crate::plan::{Plan, Structure, Table};
use crate::quadrature;
use crate::rotations::{self, angular_velocity, check_chart};
use crate::verification::sampled::{reintegrate_inputs, LocalTimes, Signal};
use crate::verification::{
    self, column, columns, spatial_material_velocity, Check, Report, Residual, Standard,
};
use crate::{Error, Result};
use nalgebra::{SVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Hand description of the sphere on a plane (`structure = "sphere_plane"`); see
/// `docs/hand-format.md`.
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
    /// Contact point $x_C$ on the plane (plane frame), m. At the start default 0; at the goal only
    /// with `flat_output` (an integral variable otherwise, Remark 6).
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

impl SpherePlaneState {
    fn angles(&self) -> Vector3<f64> {
        Vector3::new(self.phi.radians(), self.theta.radians(), self.psi.radians())
    }
}

impl SpherePlaneHand {
    /// Validates the description and fills in the defaults (start contact point 0).
    pub fn validate(&mut self) -> Result<()> {
        self.motion.validate("motion")?;
        let columns = match self.planner {
            SpherePlanePlanner::NoPivoting => COLUMNS_TWO_INPUTS.len(),
            SpherePlanePlanner::RestToRest => COLUMNS_THREE_INPUTS.len() - 2,
            SpherePlanePlanner::FlatOutput => COLUMNS_THREE_INPUTS.len(),
        };
        self.motion.check_memory("motion", columns + 1)?;
        positive("object.radius", self.object.radius)?;
        in_range("object.radius", self.object.radius, &LENGTH_RANGE)?;
        let flat = self.planner == SpherePlanePlanner::FlatOutput;
        for (name, state) in [("start", &mut self.start), ("goal", &mut self.goal)] {
            let finite = |field: &str, value: f64| finite(format_args!("{name}.{field}"), value);
            finite("phi", state.phi.radians())?;
            finite("theta", state.theta.radians())?;
            finite("psi", state.psi.radians())?;
            if state.theta.radians().cos().abs() < rotations::CHART_TOLERANCE {
                return Err(Error::field(
                    format!("{name}.theta"),
                    format!(
                        "is {} rad; the RPY chart needs cos θ ≠ 0 (|cos θ| ≥ {:.0e})",
                        state.theta.radians(),
                        rotations::CHART_TOLERANCE
                    ),
                ));
            }
            for (field, value) in [("x_c", &mut state.x_c), ("y_c", &mut state.y_c)] {
                match value {
                    Some(v) => {
                        finite(field, *v)?;
                        in_range(format_args!("{name}.{field}"), *v, &COORDINATE_RANGE)?;
                    }
                    None if name == "start" || !flat => {
                        if name == "start" {
                            *value = Some(0.0);
                        }
                    }
                    None => {
                        return Err(Error::field(
                            format!("goal.{field}"),
                            "is required by the flat_output planner (the final contact point)",
                        ))
                    }
                }
                if name == "goal" && !flat && value.is_some() {
                    return Err(Error::field(
                        format!("goal.{field}"),
                        "cannot be prescribed with this planner: the contact point is an \
                         integral variable (Remark 6); use planner = \"flat_output\"",
                    ));
                }
            }
            match (&state.rates, flat) {
                (Some(rates), true) => {
                    if let Some(i) = rates.iter().position(|r| !r.is_finite()) {
                        crate::hand::finite(format_args!("{name}.rates[{i}]"), rates[i])?;
                    }
                    for (i, rate) in rates.iter().enumerate() {
                        in_range(format_args!("{name}.rates[{i}]"), *rate, &RATE_RANGE)?;
                    }
                }
                (None, true) => {
                    return Err(Error::field(
                        format!("{name}.rates"),
                        "is required by the flat_output planner: [φ̇, θ̇, ψ̇] in rad/s, not all \
                         zero (rest lies on the singular set of the flat output (58))",
                    ))
                }
                (Some(_), false) => {
                    return Err(Error::field(
                        format!("{name}.rates"),
                        "is only used by planner = \"flat_output\"; this planner goes from rest \
                         to rest",
                    ))
                }
                (None, false) => {}
            }
        }
        if self.planner == SpherePlanePlanner::NoPivoting
            && self.start.theta.radians() == self.goal.theta.radians()
        {
            return Err(Error::field(
                "goal.theta",
                "equals start.theta: the no_pivoting planner (Section 4.2) follows ψ and φ as \
                 functions of θ, so θ must change; choose another goal pitch, plan in two legs \
                 through an intermediate pitch, or use a three-input planner",
            ));
        }
        Ok(())
    }
}

/// Column names for the two-input planner (docs/output-contract.md, then the plane's position and velocity).
pub const COLUMNS_TWO_INPUTS: [&str; 17] = [
    "phi",
    "theta",
    "psi",
    "phi_dot",
    "theta_dot",
    "psi_dot",
    "x_c",
    "y_c",
    "u1",
    "u2",
    "omega_x",
    "omega_y",
    "omega_z",
    // added after the contract: the plane's position (x_d, y_d) = −(x_C, y_C) and velocity
    "x_d",
    "y_d",
    "x_d_dot",
    "y_d_dot",
];

/// Column names for the three-input planners (docs/output-contract.md, the plane, and — for `flat_output`
/// only — the flat output's ζ with its rate; `rest_to_rest` writes the first 18).
pub const COLUMNS_THREE_INPUTS: [&str; 20] = [
    "phi",
    "theta",
    "psi",
    "phi_dot",
    "theta_dot",
    "psi_dot",
    "x_c",
    "y_c",
    "u1",
    "u2",
    "u3",
    "omega_x",
    "omega_y",
    "omega_z",
    "x_d",
    "y_d",
    "x_d_dot",
    "y_d_dot",
    "zeta",
    "zeta_dot",
];

/// Largest row (three inputs, with `t`).
const ROW: usize = COLUMNS_THREE_INPUTS.len() + 1;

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
    /// Contact point $(x_C, y_C)$, m, when it is a function of the flat output (`flat_output`);
    /// NaN for the planners where it is an integral variable.
    pub contact: Vector2<f64>,
    /// $(\zeta, \dot\zeta)$ of (58) (`flat_output` only, NaN otherwise).
    pub zeta: [f64; 2],
}

/// The planned motion.
#[derive(Debug, Clone)]
enum Planned {
    NoPivoting {
        /// θ(t) of (70).
        theta: RestToRestProfile<1>,
        /// ψ(θ) of (75) and φ(θ) of (76).
        cubic: NoPivotingCubic,
    },
    FlatOutput {
        phi: Polynomial,
        theta: Polynomial,
        zeta: Polynomial,
    },
    RestToRest {
        /// φ, θ, ψ.
        angles: RestToRestProfile<3>,
    },
}

/// The sphere on a plane, ready to plan.
#[derive(Debug, Clone)]
pub struct SpherePlane {
    hand: SpherePlaneHand,
    planned: Planned,
}

impl SpherePlane {
    /// Builds the structure: validates the hand and solves for the planner's polynomials.
    ///
    /// # Errors
    /// Invalid fields; [`Error::Singular`] when a boundary state of `flat_output` lies on the flat
    /// output's singular set; a singular system (75)–(76) for `no_pivoting`.
    pub fn new(hand: &SpherePlaneHand) -> Result<Self> {
        let mut hand = hand.clone();
        hand.validate()?;
        let m = &hand.motion;
        let (t0, duration) = (m.start_time, m.duration);
        let radius = hand.object.radius;
        let planned = match hand.planner {
            SpherePlanePlanner::NoPivoting => {
                let (start, goal) = (hand.start.angles(), hand.goal.angles());
                let cubic = NoPivotingCubic::new(&start, &goal)?;
                let theta = RestToRestProfile::new(t0, duration, [start[1]], [goal[1]], m.kappa)?;
                Planned::NoPivoting { theta, cubic }
            }
            SpherePlanePlanner::RestToRest => {
                let (start, goal) = (hand.start.angles(), hand.goal.angles());
                Planned::RestToRest {
                    angles: RestToRestProfile::new(
                        t0,
                        duration,
                        start.into(),
                        goal.into(),
                        m.kappa,
                    )?,
                }
            }
            SpherePlanePlanner::FlatOutput => {
                let boundary = |state: &SpherePlaneState, time: f64| -> Result<[[f64; 5]; 3]> {
                    let angles = state.angles();
                    let rates = Vector3::from(state.rates.expect("validated"));
                    let inputs = inputs_from_rates(&angles, &rates, radius);
                    let x = [
                        angles[0],
                        angles[1],
                        angles[2],
                        state.x_c.expect("validated"),
                        state.y_c.expect("validated"),
                    ];
                    let y = flat_output_derivatives(&x, &inputs, radius);
                    let jets = y.map(|d| Jet::<5>::from_derivatives(&d));
                    singular_set_distance(&jets[0], &jets[1]).check(time)?;
                    Ok(y)
                };
                let start = boundary(&hand.start, t0)?;
                let end = boundary(&hand.goal, t0 + duration)?;
                Planned::FlatOutput {
                    phi: Polynomial::hermite(t0, duration, &start[0], &end[0])?,
                    theta: Polynomial::hermite(t0, duration, &start[1], &end[1])?,
                    // ζ enters the state through ζ, ζ̇, ζ̈ and the inputs through ζ⃛: four conditions
                    zeta: Polynomial::hermite(t0, duration, &start[2][..4], &end[2][..4])?,
                }
            }
        };
        Ok(SpherePlane { hand, planned })
    }

    /// The resolved hand description.
    pub fn hand(&self) -> &SpherePlaneHand {
        &self.hand
    }

    /// The planned kinematics at any time t (s) of the plan, from the polynomials.
    pub fn kinematics(&self, t: f64) -> SphereKinematics {
        self.kinematics_and_omega(t).0
    }

    /// [`SpherePlane::kinematics`] and ω of (10).
    #[inline]
    fn kinematics_and_omega(&self, t: f64) -> (SphereKinematics, Vector3<f64>) {
        if let Planned::FlatOutput { .. } = &self.planned {
            let sample = self.flat_values(t).sample();
            return (sample.kinematics, sample.omega);
        }
        let sample = self.integral_sample(t);
        (sample.kinematics, sample.omega)
    }

    /// One sample of the planners whose contact point is an integral variable (`no_pivoting`,
    /// `rest_to_rest`): the angles, rates, inputs, ω and cos θ at t, and the integrand of the
    /// quadrature, $(\dot x_C, \dot y_C) = R(\omega_y, -\omega_x)$, with its first two time
    /// derivatives for [`quadrature::hermite_increment`].
    ///
    /// Both planners move along one rest-to-rest profile s(t) of (70): the angles are functions
    /// $X(s)$ — linear in s for `rest_to_rest`; for `no_pivoting` θ linear, ψ = P(θ) the cubic
    /// (75) and φ the closed form of Section 4.2 with $d\varphi/ds = \sin\theta\, d\psi/ds$ (76) —
    /// so ω = E(x) ẋ = ṡ g(s) with g = E(X) X′, and g is carried as a jet in s of order 2
    /// ([`rotations::angular_velocity_jet`]); [`rate_along_profile`] turns it into ω, ω̇, ω̈.
    fn integral_sample(&self, t: f64) -> IntegralSample {
        let radius = self.hand.object.radius;
        // the angles and their s-derivatives X′(s), as jets in s
        let (s, angles, rates, cos_theta, g) = match &self.planned {
            Planned::NoPivoting { theta, cubic } => {
                let s = theta.profile_derivatives(t);
                let [[th]] = theta.derivatives_from_profile::<1>(t, &s);
                let travel = theta.travel()[0];
                // (75) and its θ-derivatives; dψ/ds = ψ′(θ) Δθ and so on
                let (phi_value, p, [p1, p2, p3]) = cubic.at(th);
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
                let rates = [
                    s[1] * slopes[0].value(),
                    s[1] * slopes[1].value(),
                    s[1] * slopes[2].value(),
                ];
                (s, [phi.value(), th, p], rates, ct.value(), g)
            }
            Planned::RestToRest { angles } => {
                let s = angles.profile_derivatives(t);
                let values: [[f64; 1]; 3] = angles.derivatives_from_profile(t, &s);
                let travel = angles.travel();
                let jet = |i: usize| Jet::<3>::from_derivatives(&[values[i][0], travel[i], 0.0]);
                let sc_theta = jet(1).sin_cos();
                let g = rotations::angular_velocity_jet(jet(0).sin_cos(), sc_theta, travel);
                let rates = [s[1] * travel[0], s[1] * travel[1], s[1] * travel[2]];
                let angles = [values[0][0], values[1][0], values[2][0]];
                (s, angles, rates, sc_theta.1.value(), g)
            }
            Planned::FlatOutput { .. } => unreachable!("flat_output has no integral variables"),
        };
        let omega = g.map(|component| rate_along_profile(&component, &s));
        // (62) with misprint 3 (the rolling velocity at the contact, module documentation)
        let rolling =
            |k: usize| SVector::<f64, 2>::new(omega[1][k] * radius, -(omega[0][k] * radius));
        let integrand = [rolling(0), rolling(1), rolling(2)];
        let u3 = match &self.planned {
            Planned::NoPivoting { .. } => 0.0, // u3 = ω_z = 0 by (12)
            _ => omega[2][0],
        };
        IntegralSample {
            kinematics: SphereKinematics {
                angles: Vector3::from(angles),
                rates: Vector3::from(rates),
                inputs: Vector3::new(integrand[0][0], integrand[0][1], u3),
                contact: Vector2::new(f64::NAN, f64::NAN),
                zeta: [f64::NAN; 2],
            },
            omega: Vector3::new(omega[0][0], omega[1][0], omega[2][0]),
            cos_theta,
            integrand,
        }
    }

    /// The forward map of Proposition 3 at t (`flat_output` only): the polynomials' derivatives
    /// of orders 0–4 in one Horner pass each, then [`state_from_flat_output`].
    fn flat_values(&self, t: f64) -> FlatValues {
        let Planned::FlatOutput { phi, theta, zeta } = &self.planned else {
            unreachable!("flat_values of a flat_output plan only")
        };
        let jets = (phi.taylor(t), theta.taylor(t), zeta.taylor(t));
        flat_output_jets(jets, self.hand.object.radius)
    }

    /// One row — `t` then the columns of the planner, [`SpherePlane::columns`], then unused
    /// entries up to the widest planner's — from the angles, rates, inputs, ω, contact point and
    /// ζ (NaN where the planner has none).
    fn row(&self, t: f64, k: &RowValues) -> [f64; ROW] {
        let (a, r, u, w, [x_c, y_c]) = (k.angles, k.rates, k.inputs, k.omega, k.contact);
        let mut row = [0.0; ROW];
        let head = [t, a[0], a[1], a[2], r[0], r[1], r[2], x_c, y_c, u[0], u[1]];
        row[..11].copy_from_slice(&head);
        let tail = [w[0], w[1], w[2], -x_c, -y_c, -u[0], -u[1]];
        if self.hand.planner == SpherePlanePlanner::NoPivoting {
            row[11..18].copy_from_slice(&tail);
        } else {
            row[11] = u[2];
            row[12..19].copy_from_slice(&tail);
            row[19] = k.zeta[0];
            row[20] = k.zeta[1];
        }
        row
    }

    /// The rows of a plan with integral variables (`no_pivoting`, `rest_to_rest`), sample by
    /// sample ([`SpherePlane::integral_sample`]): the chart check, the running quadrature of the
    /// contact point, the row.
    fn integral_rows(&self, times: &[f64], table: &mut Table) -> Result<()> {
        let mut contact = self.contact_integral(times.len());
        let mut chart = ChartCrossing::default();
        let width = self.columns().len() + 1;
        for &t in times {
            let sample = self.integral_sample(t);
            let x_c = contact.advance(t, sample.integrand, |t| self.integral_sample(t).integrand);
            let k = &sample.kinematics;
            chart.check_with_cos(k.angles[1], sample.cos_theta, t)?;
            let values = RowValues {
                angles: k.angles.into(),
                rates: k.rates.into(),
                inputs: k.inputs.into(),
                omega: sample.omega.into(),
                contact: x_c.into(),
                zeta: [f64::NAN; 2],
            };
            table.push_row(&self.row(t, &values)[..width]);
        }
        Ok(())
    }

    /// The rows of a `flat_output` plan, sample by sample ([`SpherePlane::flat_values`]): the
    /// chart check, the distance to the flat output's singular set and the sign of its
    /// determinant against the previous sample's (a plan across the singular set is refused),
    /// the row.
    fn flat_rows(&self, times: &[f64], table: &mut Table) -> Result<()> {
        let mut chart = ChartCrossing::default();
        let mut previous: Option<f64> = None;
        let width = self.columns().len() + 1;
        for &t in times {
            let values = self.flat_values(t);
            chart.check_with_cos(values.angles[1], values.cos_theta, t)?;
            values.sample().check_regular(t)?;
            let turn = values.angles[2] - self.hand.start.psi.radians();
            if turn.is_nan() || turn.abs() > MAX_PSI_TRAVEL {
                return Err(Error::Singular {
                    time: t,
                    reason: format!(
                        "ψ of (61) has turned by {turn:.3e} rad, more than the {MAX_PSI_TRAVEL:e} \
                         rad of any angle (where sin and cos lose digits): the plan passes near \
                         the singular set of the flat output (58), where |ḣ|² = φ̇² cos²θ + \
                         θ̇² sin²θ is small and ψ grows without bound; change the boundary rates \
                         or the duration"
                    ),
                });
            }
            let determinant = values.determinant;
            if previous.is_some_and(|d| d.signum() != determinant.signum()) {
                return Err(Error::Singular {
                    time: t,
                    reason: "the plan crosses the singular set of the flat output (58): the \
                             determinant of (58)/(60) changes sign between this sample and the \
                             previous one; change the boundary rates or the duration"
                        .into(),
                });
            }
            previous = Some(determinant);
            table.push_row(&self.row(t, &values.row_values())[..width]);
        }
        Ok(())
    }

    /// The column names of this planner (after `t`).
    pub fn columns(&self) -> &'static [&'static str] {
        match self.hand.planner {
            SpherePlanePlanner::NoPivoting => &COLUMNS_TWO_INPUTS,
            SpherePlanePlanner::RestToRest => &COLUMNS_THREE_INPUTS[..18],
            SpherePlanePlanner::FlatOutput => &COLUMNS_THREE_INPUTS,
        }
    }
}

/// Detects a plan that crosses the RPY singularity cos θ = 0 between two samples (where
/// [`check_chart`] at the samples would not see it): cos θ changes sign.
#[derive(Debug, Clone, Copy, Default)]
pub struct ChartCrossing {
    previous: Option<f64>,
}

impl ChartCrossing {
    /// Checks the pitch θ (rad) of the sample at `time` (s) against the chart (see [`check_chart`])
    /// and against the previous sample.
    ///
    /// # Errors
    /// [`Error::Singular`] naming `time` when |cos θ| is below [`rotations::CHART_TOLERANCE`] or
    /// cos θ changed sign since the previous sample.
    pub fn check(&mut self, theta: f64, time: f64) -> Result<()> {
        check_chart(theta, time)?;
        self.check_sign(theta, theta.cos(), time)
    }

    /// [`ChartCrossing::check`] with cos θ already evaluated (e.g. by `sin_cos`): the same outcome,
    /// without a second cosine; within a factor 2 of the tolerance it defers to
    /// [`ChartCrossing::check`].
    ///
    /// # Errors
    /// As [`ChartCrossing::check`].
    #[inline(always)]
    pub fn check_with_cos(&mut self, theta: f64, cos_theta: f64, time: f64) -> Result<()> {
        if cos_theta.abs() >= 2.0 * rotations::CHART_TOLERANCE {
            self.check_sign(theta, cos_theta, time)
        } else {
            self.check(theta, time)
        }
    }

    #[inline(always)]
    fn check_sign(&mut self, theta: f64, c: f64, time: f64) -> Result<()> {
        if let Some(previous) = self.previous.replace(c) {
            if previous.signum() != c.signum() {
                return Err(Self::crossing(theta, time));
            }
        }
        Ok(())
    }

    #[cold]
    fn crossing(theta: f64, time: f64) -> Error {
        Error::Singular {
            time,
            reason: format!(
                "the plan crosses the RPY singularity cos θ = 0 (θ = ±π/2, gimbal lock) \
                 between the previous sample and this one (θ = {theta:.9} rad); keep the pitch \
                 on one side of ±π/2 along the whole plan"
            ),
        }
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
    fn check(&self, time: f64) -> Result<()> {
        if self.rows >= FLAT_SINGULARITY_TOLERANCE && self.denominator >= FLAT_SINGULARITY_TOLERANCE
        {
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
                self.rows, self.denominator
            ),
        })
    }
}

fn singular_set_distance<const N: usize>(phi: &Jet<N>, theta: &Jet<N>) -> SingularDistance {
    let (p, q) = row_58(phi, theta);
    let (a, b) = (p.derivative(), q.derivative());
    let rates = [phi.derivative().value(), theta.derivative().value()];
    singular_distance_of([p.value(), q.value(), a.value(), b.value()], rates)
}

/// [`singular_set_distance`] from the values of p, q, a, b and $(\dot\varphi, \dot\theta)$.
fn singular_distance_of(rows: [f64; 4], rates: [f64; 2]) -> SingularDistance {
    let [rows, denominator] = singular_measures(rows, rates);
    SingularDistance { rows, denominator }.nan_is_singular()
}

/// The two measures of [`SingularDistance`] (NaN where they are undefined).
fn singular_measures([p, q, a, b]: [f64; 4], [df, dt]: [f64; 2]) -> [f64; 2] {
    // squared norms (the entries are angles, rates and their products, far from overflow)
    let determinant = p * b - q * a;
    let first = p * p + q * q;
    [
        (determinant / (first * (a * a + b * b)).sqrt()).abs(),
        (first / (df * df + dt * dt)).sqrt(),
    ]
}

impl SingularDistance {
    fn nan_is_singular(mut self) -> Self {
        if self.rows.is_nan() {
            self.rows = 0.0;
        }
        if self.denominator.is_nan() {
            self.denominator = 0.0;
        }
        self
    }
}

/// One sample of the planners with integral variables ([`SpherePlane`]'s `no_pivoting` and
/// `rest_to_rest`): everything but the contact point, and the quadrature's integrand.
#[derive(Debug, Clone, Copy)]
struct IntegralSample {
    /// Angles, rates and inputs (the contact point is NaN: it is the integral).
    kinematics: SphereKinematics,
    /// ω of (10), rad/s.
    omega: Vector3<f64>,
    /// cos θ, for the chart check.
    cos_theta: f64,
    /// $(\dot x_C, \dot y_C)$ (m/s) and their first two time derivatives.
    integrand: quadrature::HermiteSample<2>,
}

/// What the forward map of Proposition 3 gives at one time.
#[derive(Debug, Clone, Copy)]
pub struct FlatSample {
    /// Angles, rates, inputs, contact point and ζ.
    pub kinematics: SphereKinematics,
    /// The sign-carrying determinant $pb - qa$ of (58)/(60).
    pub determinant: f64,
    distance: SingularDistance,
    /// ω of (10) from the angles and rates.
    omega: Vector3<f64>,
}

impl FlatSample {
    /// Whether the sample is at least [`FLAT_SINGULARITY_TOLERANCE`] from the singular set; the error
    /// names `time`.
    pub fn check_regular(&self, time: f64) -> Result<()> {
        self.distance.check(time)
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
    flat_output_jets((phi, theta, zeta.truncate()), radius).sample()
}

/// What a row of the sphere on a plane holds besides the time ([`SpherePlane::row`]).
#[derive(Debug, Clone, Copy)]
struct RowValues {
    angles: [f64; 3],
    rates: [f64; 3],
    inputs: [f64; 3],
    omega: [f64; 3],
    contact: [f64; 2],
    zeta: [f64; 2],
}

/// The forward map of Proposition 3 at one time ([`flat_output_jets`]).
#[derive(Debug, Clone, Copy)]
struct FlatValues {
    angles: [f64; 3],
    rates: [f64; 3],
    inputs: [f64; 3],
    contact: [f64; 2],
    zeta: [f64; 2],
    /// The values of p, q, a, b of (58)/(60), from which [`SingularDistance`] is measured.
    rows_58: [f64; 4],
    /// $pb - qa$.
    determinant: f64,
    omega: [f64; 3],
    cos_theta: f64,
}

impl FlatValues {
    /// The values of the row.
    fn row_values(&self) -> RowValues {
        RowValues {
            angles: self.angles,
            rates: self.rates,
            inputs: self.inputs,
            omega: self.omega,
            contact: self.contact,
            zeta: self.zeta,
        }
    }

    /// The sample: kinematics, determinant, distance to the singular set and ω.
    fn sample(&self) -> FlatSample {
        FlatSample {
            kinematics: SphereKinematics {
                angles: Vector3::from(self.angles),
                rates: Vector3::from(self.rates),
                inputs: Vector3::from(self.inputs),
                contact: Vector2::from(self.contact),
                zeta: self.zeta,
            },
            determinant: self.determinant,
            distance: singular_distance_of(self.rows_58, [self.rates[0], self.rates[1]]),
            omega: Vector3::from(self.omega),
        }
    }
}

/// [`state_from_flat_output`] from the jets of φ, θ (5 coefficients) and ζ (4).
fn flat_output_jets((phi, theta, zeta): (Jet<5>, Jet<5>, Jet<4>), radius: f64) -> FlatValues {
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
    FlatValues {
        angles: [phi.value(), theta.value(), psi.value()],
        rates,
        inputs: [x_c.derivative().value(), y_c.derivative().value(), u3],
        contact: [x_c.value(), y_c.value()],
        zeta: [zeta.value(), zeta.derivative().value()],
        rows_58: [p.value(), q.value(), a.value(), b.value()],
        determinant: det.value(),
        omega,
        cos_theta: ct.value(),
    }
}

// ---------------------------------------------------------------------------------------------
// Planning and verification
// ---------------------------------------------------------------------------------------------

impl Structure for SpherePlane {
    fn plan(&self) -> Result<Plan> {
        let m = &self.hand.motion;
        let times = sample_times(m.start_time, m.duration, m.samples);
        let columns = self.columns();
        let names = std::iter::once("t")
            .chain(columns.iter().copied())
            .map(String::from)
            .collect();
        let mut table = Table::with_capacity(names, times.len());
        if let Planned::FlatOutput { .. } = &self.planned {
            // the contact point is algebraic: one pass; refuse a plan near or across the singular set
            self.flat_rows(&times, &mut table)?;
        } else {
            // one pass: the contact point is the running Hermite quadrature of (ẋ_C, ẏ_C)
            self.integral_rows(&times, &mut table)?;
        }
        Ok(Plan::new(Hand::SpherePlane(self.hand.clone()), table))
    }
}

impl SpherePlane {
    /// The running quadrature of the contact point $(x_C, y_C)$ for a plan of `samples` samples
    /// (`no_pivoting`, `rest_to_rest`), from the start contact point; the integrand oscillates
    /// with the angles, so the quadrature is sized by their travel
    /// ([`quadrature::hermite_substeps`]).
    fn contact_integral(&self, samples: usize) -> quadrature::HermiteIntegral<2> {
        let start = SVector::<f64, 2>::new(
            self.hand.start.x_c.unwrap_or(0.0),
            self.hand.start.y_c.unwrap_or(0.0),
        );
        let travel = (self.hand.goal.angles() - self.hand.start.angles()).amax();
        quadrature::HermiteIntegral::new(start, samples, travel)
    }
}

/// Every check of a sphere-plane plan, from its columns and the hand description alone (the
/// planner is not used: a plan read back from disk is checked the same way).
///
/// # Errors
/// [`Error::Column`] for a column the checks need that the table lacks; [`Error::Integration`]
/// when the re-integration fails.
pub fn verify_table(hand: &SpherePlaneHand, table: &Table) -> Result<Report> {
    LocalTimes::of(table)?;
    let mut report = verify_columns(hand, table)?;
    let (reintegration, quadrature) = reintegration(hand, table)?;
    report.push(reintegration);
    if let Some(q) = quadrature {
        report.push(q);
    }
    Ok(report)
}

/// Re-integrates (64) (two inputs) or (63) (three inputs) by DOP853 over every sample interval
/// from the exported state, with the *exported* inputs $u$ interpolated between samples
/// ([`crate::verification::sampled::reintegrate`]), and compares with the exported states; also returns the
/// `quadrature` check (exported integral variables against the re-integrated ones) when they are
/// quadratures. Both allow the interpolation error estimated from two interpolants.
fn reintegration(hand: &SpherePlaneHand, table: &Table) -> Result<(Check, Option<Check>)> {
    let radius = hand.object.radius;
    let grid = LocalTimes::of(table)?;
    const STATE: [&str; 5] = ["phi", "theta", "psi", "x_c", "y_c"];
    let columns = columns(table, STATE)?;
    let three_inputs = hand.planner != SpherePlanePlanner::NoPivoting;
    let u1 = Signal::of(table, "u1")?;
    let u2 = Signal::of(table, "u2")?;
    let u3 = if three_inputs {
        Some(Signal::of(table, "u3")?)
    } else {
        None
    };
    let exported: Vec<SVector<f64, 5>> = (0..grid.tau.len())
        .map(|k| SVector::<f64, 5>::from(columns.each_ref().map(|c| c[k])))
        .collect();
    // the allowance of each input separately: θ̇ = (u1 cos φ + u2 sin φ)/R cancels large inputs
    let integrated = match &u3 {
        Some(u3) => reintegrate_inputs(&grid, &exported, radius, [&u1, &u2, u3], |u, _, x| {
            kinematics_rhs(x, &Vector3::from(*u), radius)
        })?,
        None => reintegrate_inputs(&grid, &exported, radius, [&u1, &u2], |u, _, x| {
            kinematics_rhs(x, &Vector3::new(u[0], u[1], 0.0), radius)
        })?,
    };
    let mut residual = Residual::standard(
        Standard::Reintegration,
        "state (φ, θ, ψ, x_C/R, y_C/R) re-integrated by (64) or (63) (DOP853) over each sample \
         interval from the exported state, with the exported inputs interpolated between samples, \
         against the exported state at the interval's end (allowing the interpolation error \
         estimated from two interpolants)",
    );
    residual.scale_by(1.0);
    let mut quadrature = Residual::new(
        "quadrature",
        "integral variables x_C, y_C (Hermite quadrature of u1, u2) against the re-integrated \
         ones, relative to max(R, |x_C|, |y_C|) (allowing the interpolation error)",
        1e-12,
    );
    quadrature.scale_by(radius);
    for value in columns[3].iter().chain(&columns[4]) {
        quadrature.scale_by(*value);
    }
    for (k, (x, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
        let t = grid.start + grid.tau[k];
        for i in 0..3 {
            residual.record_allowed(t, x[i] - columns[i][k], spread[i], STATE[i]);
        }
        for i in 3..5 {
            residual.record_allowed(
                t,
                (x[i] - columns[i][k]) / radius,
                spread[i] / radius,
                STATE[i],
            );
            quadrature.record_allowed(t, x[i] - columns[i][k], spread[i], STATE[i]);
        }
        // the defects summed over the plan: a drift too small to see on one interval
        let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
        for i in 0..5 {
            let unit = if i < 3 { 1.0 } else { radius };
            residual.record_allowed(t, drift[i] / unit, allowance[i] / unit, STATE[i]);
        }
    }
    let quadrature = (hand.planner != SpherePlanePlanner::FlatOutput).then(|| quadrature.finish());
    Ok((residual.finish(), quadrature))
}

/// The checks that read the exported columns only (and the hand description).
///
/// The angular velocity is always recomputed by (10) from the exported angles and rates; the
/// derived columns `omega_x omega_y omega_z` are compared with it where the table has them.
fn verify_columns(hand: &SpherePlaneHand, table: &Table) -> Result<Report> {
    let times = column(table, "t")?;
    let radius = hand.object.radius;
    let [phi, theta, psi] = columns(table, ["phi", "theta", "psi"])?;
    let [phi_dot, theta_dot, psi_dot] = columns(table, ["phi_dot", "theta_dot", "psi_dot"])?;
    let [x_d_dot, y_d_dot] = columns(table, ["x_d_dot", "y_d_dot"])?;
    let [u1, u2] = columns(table, ["u1", "u2"])?;
    let omega_columns = columns(table, ["omega_x", "omega_y", "omega_z"]).ok();
    let three_inputs = hand.planner != SpherePlanePlanner::NoPivoting;
    let u3 = if three_inputs {
        Some(column(table, "u3")?)
    } else {
        None
    };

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
    for k in 0..times.len() {
        let t = times[k];
        let angles = Vector3::new(phi[k], theta[k], psi[k]);
        let rates = Vector3::new(phi_dot[k], theta_dot[k], psi_dot[k]);
        let omega = angular_velocity(&angles, &rates);
        let r = Vector3::new(0.0, 0.0, -radius);
        let sphere = spatial_material_velocity(&Vector3::zeros(), &omega, &r);
        // the plane's velocity, exported twice: its own columns and −(u1, u2) (misprint 6)
        for plane in [
            Vector3::new(x_d_dot[k], y_d_dot[k], 0.0),
            Vector3::new(-u1[k], -u2[k], 0.0),
        ] {
            let relative = sphere - plane;
            rolling.record(t, relative.xy().norm());
            normal.record(t, relative.z);
        }
        rolling.scale_by(radius * omega.norm());
        normal.scale_by(radius * omega.norm());
        if let Some(exported) = &omega_columns {
            let exported = Vector3::new(exported[0][k], exported[1][k], exported[2][k]);
            omega_check.record(t, (exported - omega).norm());
            omega_check.scale_by(omega.norm());
        }
        let pivot_input = u3.as_ref().map_or(0.0, |u| u[k]);
        pivoting.record(t, omega.z - pivot_input);
        pivoting.scale_by(omega.norm());
    }

    let mut boundary = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (orientation, contact \
         point where prescribed, and the rates: zero for rest-to-rest plans, the given ones and \
         their inputs (62) for flat_output)",
    );
    let last = table.rows() - 1;
    for (row, state) in [(0, &hand.start), (last, &hand.goal)] {
        let angles = state.angles();
        let mut expected = vec![("phi", angles[0]), ("theta", angles[1]), ("psi", angles[2])];
        if let Some(x) = state.x_c {
            expected.push(("x_c", x));
        }
        if let Some(y) = state.y_c {
            expected.push(("y_c", y));
        }
        let rates = match state.rates {
            Some(r) => Some(Vector3::from(r)),
            None => (hand.motion.kappa >= 1).then(Vector3::zeros),
        };
        if let Some(rates) = rates {
            let u = inputs_from_rates(&angles, &rates, radius);
            expected.extend([
                ("phi_dot", rates[0]),
                ("theta_dot", rates[1]),
                ("psi_dot", rates[2]),
                ("u1", u[0] / radius),
                ("u2", u[1] / radius),
            ]);
            if three_inputs {
                expected.push(("u3", u[2]));
            }
        }
        // velocities are compared in rad/s: u1, u2 are divided by R (and x_c, y_c by R)
        boundary_scaled(table, row, &expected, radius, &mut boundary)?;
    }

    let mut checks = vec![rolling.finish(), normal.finish()];
    if omega_columns.is_some() {
        checks.push(omega_check.finish());
    }
    checks.extend([
        pivoting.finish(),
        boundary.finish(),
        verification::derivative_consistency(table),
    ]);
    if hand.planner == SpherePlanePlanner::FlatOutput {
        checks.push(flat_output_check(table, radius)?);
    }
    Ok(Report::new("sphere_plane", times.len(), checks, Vec::new()))
}

/// Boundary values where `u1`, `u2` (and `x_c`, `y_c`) are compared after division by R, so that
/// every entry is an angle (rad) or a rate (rad/s).
fn boundary_scaled(
    table: &Table,
    row: usize,
    expected: &[(&str, f64)],
    radius: f64,
    residual: &mut Residual,
) -> Result<()> {
    let t = table.row(row)[0];
    for (name, value) in expected {
        let got = column(table, name)?[row];
        let (got, value) = match *name {
            "u1" | "u2" => (got / radius, *value),
            "x_c" | "y_c" => (got / radius, value / radius),
            _ => (got, *value),
        };
        residual.record(t, got - value);
        residual.scale_by(value.abs().max(1.0));
    }
    Ok(())
}

/// The inverse map of Proposition 3 on the exported columns: (58) of the exported state and inputs
/// against the exported ζ.
fn flat_output_check(table: &Table, radius: f64) -> Result<Check> {
    let times = column(table, "t")?;
    let c = columns(
        table,
        [
            "phi", "theta", "psi", "x_c", "y_c", "u1", "u2", "u3", "zeta",
        ],
    )?;
    let mut residual = Residual::new(
        "flat_output",
        "ζ of (58) from the exported state and inputs (rates by (63)) against the exported ζ, \
         relative to max |ζ|",
        verification::ROLLING_TOLERANCE,
    );
    for k in 0..times.len() {
        let state = [c[0][k], c[1][k], c[2][k], c[3][k], c[4][k]];
        let inputs = Vector3::new(c[5][k], c[6][k], c[7][k]);
        match flat_output(&state, &inputs, radius, times[k]) {
            Ok(y) => residual.record(times[k], y[2] - c[8][k]),
            Err(_) => residual.record(times[k], f64::NAN),
        }
        residual.scale_by(c[8][k]);
    }
    Ok(residual.finish())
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
