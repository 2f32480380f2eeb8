//! A sphere rolling on a moving plane: Example 1, Propositions 3 and 4 and Section 4.2 of seed 003
//! (Figures 3 and 9). Derivations in `docs/spheres.md`.
//!
//! # The structure
//! A sphere of radius $R$ with RPY orientation $(\varphi, \theta, \psi)$ ($\Omega = R_z(\varphi)
//! R_y(\theta) R_x(\psi)$, conventions.md) rests on a horizontal plane (the finger) that translates in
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
//! # Cost (1001 samples)
//! Every planner makes one pass over the samples, four at a time, or eight where the processor has
//! AVX-512 ([`crate::lanes`]: each sample's arithmetic in its own lane, one AVX2 instruction for
//! four or one AVX-512 instruction for eight, the same bits as one sample alone —
//! [`SpherePlane::kinematics`] at a sample time gives its row exactly).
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
//! * Sines and cosines in the planners are fdlibm's kernels, inlined and in lanes
//!   ([`crate::trig::sin_cos_lanes`]); the verification uses the C library's.
//! * Divisions are few (a division of eight lanes holds the divider for about 16 cycles): the
//!   rest-to-rest profile forms τ and 1 − τ by products, each from its own end
//!   ([`RestToRestProfile::profile_derivatives`]); `flat_output`'s polynomials keep one division
//!   for τ (a product alone would miss τ = 1 at the end of some durations); a jet quotient costs
//!   one division ([`Jet::recip`] for the two quotients of (58)/(60) with one denominator); and
//!   `flat_output`'s test of the distance to the singular set in the block loop compares
//!   squares, with a margin that sends a lane near the tolerance to the exact, sample-by-sample
//!   measure.

use crate::hand::{
    finite, in_range, positive, Angle, Hand, Motion, COORDINATE_RANGE, LENGTH_RANGE, RATE_RANGE,
};
use crate::interpolation::{rate_along_profile, sample_times, Polynomial, RestToRestProfile};
use crate::jet::Jet;
use crate::lanes::{self, LaneBlock, LaneWork, Lanes, Lanes8, Real, WideLaneWork};
use crate::plan::{Plan, Structure, Table};
use crate::quadrature;
use crate::rotations::{self, angular_velocity, check_chart};
use crate::verification::{self, spatial_material_velocity, Check, Report, Residual, Standard};
use crate::{Error, Result};
use nalgebra::{Matrix4, SVector, Vector2, Vector3, Vector4};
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

/// Column names for the two-input planner (conventions.md, then the plane's position and velocity).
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

/// Column names for the three-input planners (conventions.md, the plane, and — for `flat_output`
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
        /// $a_0..a_3$ of (75).
        psi: [f64; 4],
        /// $\varphi_I$.
        phi_start: f64,
        /// $F(\theta_I)$, $F$ the antiderivative of (76): $\varphi = \varphi_I + F(\theta) - F(\theta_I)$.
        antiderivative_start: f64,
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
                let psi = no_pivoting_coefficients(&start, &goal)?;
                let theta = RestToRestProfile::new(t0, duration, [start[1]], [goal[1]], m.kappa)?;
                Planned::NoPivoting {
                    theta,
                    psi,
                    phi_start: start[0],
                    antiderivative_start: {
                        let (si, ci) = start[1].sin_cos();
                        phi_antiderivative(&psi, start[1], si, ci)
                    },
                }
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
            let sample = self.flat_lanes(t).sample(|x| x);
            return (sample.kinematics, sample.omega);
        }
        let sample = self.integral_sample(t);
        (sample.kinematics, sample.omega)
    }

    /// One sample of the planners whose contact point is an integral variable (`no_pivoting`,
    /// `rest_to_rest`) at one time: [`SpherePlane::integral_lanes`] of one lane.
    fn integral_sample(&self, t: f64) -> IntegralSample {
        let lanes = self.integral_lanes(t);
        let omega = Vector3::from(lanes.omega);
        IntegralSample {
            kinematics: SphereKinematics {
                angles: Vector3::from(lanes.angles),
                rates: Vector3::from(lanes.rates),
                inputs: Vector3::new(lanes.integrand[0][0], lanes.integrand[0][1], lanes.u3),
                contact: Vector2::new(f64::NAN, f64::NAN),
                zeta: [f64::NAN; 2],
            },
            omega,
            integrand: lanes.integrand.map(SVector::<f64, 2>::from),
        }
    }

    /// One sample, or a block of four or eight ([`LaneBlock`]), of the planners whose contact
    /// point is an integral variable: the angles, rates, ω and cos θ at t, and the integrand of
    /// the quadrature, $(\dot x_C, \dot y_C) = R(\omega_y, -\omega_x)$, with its first two time
    /// derivatives for [`quadrature::hermite_increment`].
    ///
    /// Both planners move along one rest-to-rest profile s(t) of (70): the angles are functions
    /// $X(s)$ — linear in s for `rest_to_rest`; for `no_pivoting` θ linear, ψ = P(θ) the cubic
    /// (75) and φ the closed form of Section 4.2 with $d\varphi/ds = \sin\theta\, d\psi/ds$ (76) —
    /// so ω = E(x) ẋ = ṡ g(s) with g = E(X) X′, and g is carried as a jet in s of order 2
    /// ([`rotations::angular_velocity_jet`]); [`rate_along_profile`] turns it into ω, ω̇, ω̈.
    #[inline(always)]
    fn integral_lanes<T: Real>(&self, t: T) -> IntegralLanes<T> {
        let radius = self.hand.object.radius;
        // the angles and their s-derivatives X′(s), as jets in s
        let (s, angles, rates, cos_theta, g) = match &self.planned {
            Planned::NoPivoting {
                theta,
                psi,
                phi_start,
                antiderivative_start,
            } => {
                let s = theta.profile_derivatives(t);
                let [[th]] = theta.derivatives_from_profile::<1, T>(t, &s);
                let travel = theta.travel()[0];
                let [a0, a1, a2, a3] = *psi;
                // (75) and its θ-derivatives; dψ/ds = P′(θ) Δθ and so on
                let p = th * (th * (th * a3 + a2) + a1) + a0;
                let p1 = th * (th * 3.0 * a3 + 2.0 * a2) + a1;
                let p2 = th * 6.0 * a3 + 2.0 * a2;
                let p3 = 6.0 * a3;
                let theta_jet = Jet::<3, T>::from_derivatives(&[th, travel.into(), 0.0.into()]);
                let (st, ct) = theta_jet.sin_cos_with(th.sin_cos());
                let psi_slope = Jet::from_derivatives(&[
                    p1 * travel,
                    p2 * travel * travel,
                    T::from(p3 * travel * travel * travel),
                ]);
                let phi_slope = st * psi_slope; // (76)
                let phi_value = (phi_antiderivative(psi, th, st.value(), ct.value())
                    - *antiderivative_start)
                    + *phi_start;
                let phi = phi_slope.antiderivative(phi_value);
                let slopes = [phi_slope, Jet::from(travel), psi_slope];
                let sc_theta = (st, ct);
                let sc_phi = phi.sin_cos_with(phi_value.sin_cos());
                let g = rotations::angular_velocity_jet(sc_phi, sc_theta, slopes);
                let rates = [
                    s[1] * slopes[0].value(),
                    s[1] * slopes[1].value(),
                    s[1] * slopes[2].value(),
                ];
                (s, [phi.value(), th, p], rates, ct.value(), g)
            }
            Planned::RestToRest { angles } => {
                let s = angles.profile_derivatives(t);
                let values: [[T; 1]; 3] = angles.derivatives_from_profile(t, &s);
                let travel = angles.travel();
                let jet = |i: usize| {
                    Jet::<3, T>::from_derivatives(&[values[i][0], travel[i].into(), 0.0.into()])
                };
                let (phi, theta) = (jet(0), jet(1));
                let sc_theta = theta.sin_cos_with(values[1][0].sin_cos());
                let sc_phi = phi.sin_cos_with(values[0][0].sin_cos());
                let g = rotations::angular_velocity_jet(sc_phi, sc_theta, travel);
                let rates = [s[1] * travel[0], s[1] * travel[1], s[1] * travel[2]];
                let angles = [values[0][0], values[1][0], values[2][0]];
                (s, angles, rates, sc_theta.1.value(), g)
            }
            Planned::FlatOutput { .. } => unreachable!("flat_output has no integral variables"),
        };
        // (written out: `map` over arrays is not always inlined into the vector loop)
        let omega = [
            rate_along_profile(&g[0], &s),
            rate_along_profile(&g[1], &s),
            rate_along_profile(&g[2], &s),
        ];
        // (62) with misprint 3 (the rolling velocity at the contact, module documentation)
        let rolling = |k: usize| [omega[1][k] * radius, -(omega[0][k] * radius)];
        let integrand = [rolling(0), rolling(1), rolling(2)];
        let u3 = match &self.planned {
            Planned::NoPivoting { .. } => T::from(0.0), // u3 = ω_z = 0 by (12)
            _ => omega[2][0],
        };
        IntegralLanes {
            angles,
            rates,
            omega: [omega[0][0], omega[1][0], omega[2][0]],
            u3,
            cos_theta,
            integrand,
        }
    }

    /// The forward map of Proposition 3 at t — one time or a block of four or eight
    /// ([`LaneBlock`]) — (`flat_output` only): the polynomials' derivatives of orders 0–4 in one
    /// Horner pass each, then [`state_from_flat_output`].
    #[inline(always)]
    fn flat_lanes<T: Real>(&self, t: T) -> FlatLanes<T> {
        let Planned::FlatOutput { phi, theta, zeta } = &self.planned else {
            unreachable!("flat_lanes of a flat_output plan only")
        };
        let jets = (phi.taylor(t), theta.taylor(t), zeta.taylor(t));
        flat_output_jets(jets, self.hand.object.radius)
    }

    /// One row — `t` then the columns of the planner, [`SpherePlane::columns`], then unused
    /// entries up to the widest planner's — from the angles, rates, inputs, ω, contact point and
    /// ζ (NaN where the planner has none), for one time or a block of four or eight
    /// ([`LaneBlock`]).
    #[inline(always)]
    fn row<T: Real>(&self, t: T, k: &RowValues<T>) -> [T; ROW] {
        let (a, r, u, w, [x_c, y_c]) = (k.angles, k.rates, k.inputs, k.omega, k.contact);
        let mut row = [T::from(0.0); ROW];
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

    /// The column names of this planner (after `t`).
    pub fn columns(&self) -> &'static [&'static str] {
        match self.hand.planner {
            SpherePlanePlanner::NoPivoting => &COLUMNS_TWO_INPUTS,
            SpherePlanePlanner::RestToRest => &COLUMNS_THREE_INPUTS[..18],
            SpherePlanePlanner::FlatOutput => &COLUMNS_THREE_INPUTS,
        }
    }
}

/// The rows of a plan with integral variables ([`SpherePlane::integral_lanes`]) for
/// [`lanes::dispatch_wide`].
struct IntegralRows<'a> {
    structure: &'a SpherePlane,
    times: &'a [f64],
    table: &'a mut Table,
    contact: &'a mut quadrature::HermiteIntegral<2>,
}

impl IntegralRows<'_> {
    /// Blocks of `L::WIDTH` samples ([`SpherePlane::integral_lanes`]; the last block repeats
    /// the last time): the chart check, the running quadrature of the contact point, the row.
    #[inline(always)]
    fn rows<L: LaneBlock>(self) -> Result<()> {
        let IntegralRows {
            structure,
            times,
            table,
            contact,
        } = self;
        let mut chart = ChartCrossing::default();
        let width = structure.columns().len() + 1;
        for (block, t) in lanes::blocks_of::<L>(times) {
            let sample = structure.integral_lanes(t);
            let [x_c, y_c] = contact.advance_lanes(block, &sample.integrand, |t| {
                structure.integral_sample(t).integrand
            });
            chart.check_lanes(&sample.angles[1], &sample.cos_theta, block)?;
            let [u1, u2] = sample.integrand[0];
            let values = RowValues {
                angles: sample.angles,
                rates: sample.rates,
                inputs: [u1, u2, sample.u3],
                omega: sample.omega,
                contact: [x_c, y_c],
                zeta: [L::from(f64::NAN); 2],
            };
            table.push_lanes(&structure.row(t, &values)[..width], block.len());
        }
        Ok(())
    }
}

impl LaneWork for IntegralRows<'_> {
    type Output = Result<()>;

    /// [`IntegralRows::rows`] four samples at a time.
    #[inline(always)]
    fn run(self) -> Result<()> {
        self.rows::<Lanes>()
    }
}

impl WideLaneWork for IntegralRows<'_> {
    /// [`IntegralRows::rows`] eight samples at a time.
    #[inline(always)]
    fn run_wide(self) -> Result<()> {
        self.rows::<Lanes8>()
    }
}

/// The rows of a `flat_output` plan ([`SpherePlane::flat_lanes`]) for [`lanes::dispatch_wide`].
struct FlatRows<'a> {
    structure: &'a SpherePlane,
    times: &'a [f64],
    table: &'a mut Table,
}

impl FlatRows<'_> {
    /// Blocks of `L::WIDTH` samples (the last block repeats the last time): the chart check, the
    /// distance to the flat output's singular set and the sign of its determinant (a plan across
    /// the singular set is refused), the rows.
    #[inline(always)]
    fn rows<L: LaneBlock>(self) -> Result<()> {
        let FlatRows {
            structure,
            times,
            table,
        } = self;
        let mut chart = ChartCrossing::default();
        let mut previous: Option<f64> = None;
        let width = structure.columns().len() + 1;
        for (block, t) in lanes::blocks_of::<L>(times) {
            let sample = structure.flat_lanes(t);
            // the block at once when it is regular (the common case), else sample by sample
            let reference = previous.unwrap_or(sample.determinant.lane(0)).signum();
            let mut regular = chart.regular_lanes(&sample.cos_theta);
            let sides = sample.singular_set_sides();
            for j in 0..L::WIDTH {
                regular &= clear_of_singular_set(&sides, j)
                    & (sample.determinant.lane(j).signum() == reference);
            }
            if regular {
                chart.check_lanes(&sample.angles[1], &sample.cos_theta, block)?;
                previous = Some(sample.determinant.lane(block.len() - 1));
            } else {
                check_one_by_one(&sample, block, &mut chart, &mut previous)?;
            }
            let row = structure.row(t, &sample.row_values());
            table.push_lanes(&row[..width], block.len());
        }
        Ok(())
    }
}

impl LaneWork for FlatRows<'_> {
    type Output = Result<()>;

    /// [`FlatRows::rows`] four samples at a time.
    #[inline(always)]
    fn run(self) -> Result<()> {
        self.rows::<Lanes>()
    }
}

impl WideLaneWork for FlatRows<'_> {
    /// [`FlatRows::rows`] eight samples at a time.
    #[inline(always)]
    fn run_wide(self) -> Result<()> {
        self.rows::<Lanes8>()
    }
}

/// Whether lane `j` of a block passes the fast test of [`FlatLanes::singular_set_sides`]: both
/// left sides above their bounds, and both bounds normal numbers.
#[inline(always)]
fn clear_of_singular_set<L: LaneBlock>(sides: &[L; 4], j: usize) -> bool {
    let (rows, rows_bound) = (sides[0].lane(j), sides[1].lane(j));
    let (first, first_bound) = (sides[2].lane(j), sides[3].lane(j));
    (rows > rows_bound)
        & (rows_bound >= f64::MIN_POSITIVE)
        & (first > first_bound)
        & (first_bound >= f64::MIN_POSITIVE)
}

/// The checks of a `flat_output` block, sample by sample (a block near the chart's or the flat
/// output's singular set): the chart, the distance to the singular set, the sign of the
/// determinant of (58)/(60) against the previous sample's.
#[inline(never)]
#[cold]
fn check_one_by_one<L: LaneBlock>(
    lanes: &FlatLanes<L>,
    block: &[f64],
    chart: &mut ChartCrossing,
    previous: &mut Option<f64>,
) -> Result<()> {
    for (j, &t) in block.iter().enumerate() {
        chart.check_with_cos(lanes.angles[1].lane(j), lanes.cos_theta.lane(j), t)?;
        lanes.sample(|x| x.lane(j)).check_regular(t)?;
        let determinant = lanes.determinant.lane(j);
        if let Some(d) = *previous {
            if d.signum() != determinant.signum() {
                return Err(Error::Singular {
                    time: t,
                    reason: "the plan crosses the singular set of the flat output (58): the \
                             determinant of (58)/(60) changes sign between this sample and the \
                             previous one; change the boundary rates or the duration"
                        .into(),
                });
            }
        }
        *previous = Some(determinant);
    }
    Ok(())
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

    /// [`ChartCrossing::check_with_cos`] for a block of samples at `times` (the lanes beyond
    /// `times.len()` repeat the last sample): one comparison for the block when every |cos θ| is
    /// at least twice the tolerance and of the previous sample's sign, the samples one by one
    /// otherwise (the same outcome, and the same error at the same time).
    ///
    /// # Errors
    /// As [`ChartCrossing::check`].
    ///
    /// # Panics
    /// If there are more times than lanes.
    #[inline(always)]
    pub fn check_lanes<L: LaneBlock>(
        &mut self,
        theta: &L,
        cos_theta: &L,
        times: &[f64],
    ) -> Result<()> {
        assert!(
            times.len() <= L::WIDTH,
            "a block has at most {} samples",
            L::WIDTH
        );
        if self.regular_lanes(cos_theta) && !times.is_empty() {
            self.previous = Some(cos_theta.lane(times.len() - 1));
            return Ok(());
        }
        self.check_one_by_one(theta, cos_theta, times)
    }

    #[inline(never)]
    #[cold]
    fn check_one_by_one<L: LaneBlock>(
        &mut self,
        theta: &L,
        cos_theta: &L,
        times: &[f64],
    ) -> Result<()> {
        for (j, &t) in times.iter().enumerate() {
            self.check_with_cos(theta.lane(j), cos_theta.lane(j), t)?;
        }
        Ok(())
    }

    /// Whether every lane of `cos_theta` is at least twice the tolerance from 0 and of the
    /// previous sample's sign (then [`ChartCrossing::check_with_cos`] passes for each).
    #[inline(always)]
    fn regular_lanes<L: LaneBlock>(&self, cos_theta: &L) -> bool {
        let reference = self.previous.unwrap_or(cos_theta.lane(0)).signum();
        let far = 2.0 * rotations::CHART_TOLERANCE;
        let mut regular = true;
        for &c in cos_theta.lanes() {
            regular &= (c.abs() >= far) & (c.signum() == reference);
        }
        regular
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

/// $\varphi(\theta) - \varphi_I$ of Section 4.2: the closed-form integral of (76) from $\theta_I$.
fn phi_of_theta(a: &[f64; 4], theta_start: f64, theta: f64) -> f64 {
    let (ss, cs) = theta.sin_cos();
    let (si, ci) = theta_start.sin_cos();
    phi_antiderivative(a, theta, ss, cs) - phi_antiderivative(a, theta_start, si, ci)
}

/// An antiderivative of $\sin s\,\psi'(s)$ for the cubic (75), at $s$ with $(\sin s, \cos s)$ given.
#[inline(always)]
fn phi_antiderivative<T: Real>(a: &[f64; 4], s: T, ss: T, cs: T) -> T {
    -cs * a[1]
        + (ss - s * cs) * (2.0 * a[2])
        + (-(s * s * cs) + s * ss * 2.0 + cs * 2.0) * (3.0 * a[3])
}

/// The coefficients $a_0..a_3$ of (75) from the four linear conditions of Section 4.2.
fn no_pivoting_coefficients(start: &Vector3<f64>, goal: &Vector3<f64>) -> Result<[f64; 4]> {
    let (ti, tf) = (start[1], goal[1]);
    // φ(θ_F) − φ_I is linear in a: the coefficient of a_j is phi_of_theta with a = e_j
    let unit = |j: usize| {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        phi_of_theta(&e, ti, tf)
    };
    let matrix = Matrix4::new(
        0.0,
        unit(1),
        unit(2),
        unit(3),
        1.0,
        ti,
        ti * ti,
        ti.powi(3),
        1.0,
        tf,
        tf * tf,
        tf.powi(3),
        0.0,
        0.0,
        1.0,
        3.0 * tf,
    );
    let rhs = Vector4::new(goal[0] - start[0], start[2], goal[2], 0.0);
    let solution = matrix
        .lu()
        .solve(&rhs)
        .filter(|s| s.iter().all(|v| v.is_finite()));
    match solution {
        Some(a) if (matrix * a - rhs).norm() <= 1e-9 * (1.0 + rhs.norm()) => Ok([a[0], a[1], a[2], a[3]]),
        _ => Err(Error::field(
            "goal",
            format!(
                "gives a singular system for the cubic ψ(θ) of Section 4.2 (θ from {ti} to {tf} \
                 rad): φ(θ_F) does not depend on the cubic's coefficients; choose another goal pitch"
            ),
        )),
    }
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
fn row_58_of<const N: usize, T: Real>(
    df: &Jet<N, T>,
    dt: &Jet<N, T>,
    (sf, cf): (&Jet<N, T>, &Jet<N, T>),
    (st, ct): (&Jet<N, T>, &Jet<N, T>),
) -> (Jet<N, T>, Jet<N, T>) {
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

/// One sample, or a block of four or eight ([`LaneBlock`]), of the planners with integral
/// variables ([`SpherePlane::integral_lanes`]).
#[derive(Debug, Clone, Copy)]
struct IntegralLanes<T> {
    /// (φ, θ, ψ), rad.
    angles: [T; 3],
    /// Their rates, rad/s.
    rates: [T; 3],
    /// ω of (10), rad/s.
    omega: [T; 3],
    /// $u_3$, rad/s.
    u3: T,
    /// cos θ, for the chart check.
    cos_theta: T,
    /// $(\dot x_C, \dot y_C)$ (m/s) and their first two time derivatives.
    integrand: [[T; 2]; 3],
}

/// One sample of the planners with integral variables ([`SpherePlane`]'s `no_pivoting` and
/// `rest_to_rest`): everything but the contact point, and the quadrature's integrand.
#[derive(Debug, Clone, Copy)]
struct IntegralSample {
    /// Angles, rates and inputs (the contact point is NaN: it is the integral).
    kinematics: SphereKinematics,
    /// ω of (10), rad/s.
    omega: Vector3<f64>,
    /// $(\dot x_C, \dot y_C)$ and their first two derivatives.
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
    flat_output_jets((phi, theta, zeta.truncate()), radius).sample(|x| x)
}

/// What a row of the sphere on a plane holds besides the time ([`SpherePlane::row`]), for one
/// time or a block of four or eight ([`LaneBlock`]).
#[derive(Debug, Clone, Copy)]
struct RowValues<T> {
    angles: [T; 3],
    rates: [T; 3],
    inputs: [T; 3],
    omega: [T; 3],
    contact: [T; 2],
    zeta: [T; 2],
}

/// One time, or a block of four or eight ([`LaneBlock`]), of the forward map of Proposition 3
/// ([`flat_output_jets`]).
#[derive(Debug, Clone, Copy)]
struct FlatLanes<T> {
    angles: [T; 3],
    rates: [T; 3],
    inputs: [T; 3],
    contact: [T; 2],
    zeta: [T; 2],
    /// The values of p, q, a, b of (58)/(60), from which [`SingularDistance`] is measured.
    rows_58: [T; 4],
    /// $pb - qa$.
    determinant: T,
    omega: [T; 3],
    cos_theta: T,
}

impl<T: Real> FlatLanes<T> {
    /// The test of the block loop, without a division or a square root: both measures of
    /// [`SingularDistance`] are at least [`FLAT_SINGULARITY_TOLERANCE`] where
    /// $(pb - qa)^2 > \epsilon^2 (p^2 + q^2)(a^2 + b^2)$ and
    /// $p^2 + q^2 > \epsilon^2(\dot\varphi^2 + \dot\theta^2)$, with ε² enlarged by a relative
    /// 10⁻⁶ so that a lane that passes is clear of the tolerance whatever the rounding — provided
    /// both right-hand sides are normal numbers (at least `f64::MIN_POSITIVE`), where rounding is
    /// relative. Returns the four sides `[left, right, left, right]`; a lane that fails either
    /// test or either guard (a rest state, where both sides are 0; underflow; NaN) is measured
    /// exactly by [`check_one_by_one`].
    #[inline(always)]
    fn singular_set_sides(&self) -> [T; 4] {
        let [p, q, a, b] = self.rows_58;
        let (df, dt) = (self.rates[0], self.rates[1]);
        let margin = FLAT_SINGULARITY_TOLERANCE * FLAT_SINGULARITY_TOLERANCE * (1.0 + 1e-6);
        let first = p * p + q * q;
        let det = self.determinant;
        [
            det * det,
            first * (a * a + b * b) * margin,
            first,
            (df * df + dt * dt) * margin,
        ]
    }
}

impl<T: Copy> FlatLanes<T> {
    /// The values of the row.
    #[inline(always)]
    fn row_values(&self) -> RowValues<T> {
        RowValues {
            angles: self.angles,
            rates: self.rates,
            inputs: self.inputs,
            omega: self.omega,
            contact: self.contact,
            zeta: self.zeta,
        }
    }

    /// The sample of one lane (`lane` picks it from a `T`).
    #[inline(always)]
    fn sample(&self, lane: impl Fn(T) -> f64) -> FlatSample {
        let vector = |x: &[T; 3]| Vector3::new(lane(x[0]), lane(x[1]), lane(x[2]));
        let rates = vector(&self.rates);
        FlatSample {
            kinematics: SphereKinematics {
                angles: vector(&self.angles),
                rates,
                inputs: vector(&self.inputs),
                contact: Vector2::new(lane(self.contact[0]), lane(self.contact[1])),
                zeta: [lane(self.zeta[0]), lane(self.zeta[1])],
            },
            determinant: lane(self.determinant),
            distance: singular_distance_of(
                self.rows_58.map(&lane),
                [lane(self.rates[0]), lane(self.rates[1])],
            ),
            omega: vector(&self.omega),
        }
    }
}

/// [`state_from_flat_output`] from the jets of φ, θ (5 coefficients) and ζ (4), of one time or a
/// block of four or eight ([`LaneBlock`]).
#[inline(always)]
fn flat_output_jets<T: Real>(
    (phi, theta, zeta): (Jet<5, T>, Jet<5, T>, Jet<4, T>),
    radius: f64,
) -> FlatLanes<T> {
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
    FlatLanes {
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
            lanes::dispatch_wide(FlatRows {
                structure: self,
                times: &times,
                table: &mut table,
            })?;
        } else {
            // one pass: the contact point is the running Hermite quadrature of (ẋ_C, ẏ_C)
            let mut contact = self.contact_integral(times.len());
            lanes::dispatch_wide(IntegralRows {
                structure: self,
                times: &times,
                table: &mut table,
                contact: &mut contact,
            })?;
        }
        Ok(Plan::new(Hand::SpherePlane(self.hand.clone()), table))
    }

    fn verify(&self, plan: &Plan) -> Result<Report> {
        let mut report = verify_columns(&self.hand, plan);
        let (reintegration, quadrature) = self.reintegration(plan)?;
        report.push(reintegration);
        if let Some(q) = quadrature {
            report.push(q);
        }
        Ok(report)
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

    /// Re-integrates (64) (two inputs) or (63) (three inputs) with the planned inputs by DOP853 from
    /// the start state and compares with the exported states; also returns the `quadrature` check
    /// (exported integral variables against the re-integrated ones) when they are quadratures.
    fn reintegration(&self, plan: &Plan) -> Result<(Check, Option<Check>)> {
        let h = &self.hand;
        let radius = h.object.radius;
        let table = &plan.trajectory;
        let times = table.times();
        let columns = ["phi", "theta", "psi", "x_c", "y_c"].map(|c| table.expect(c));
        let start = h.start.angles();
        let initial = SVector::<f64, 5>::new(
            start[0],
            start[1],
            start[2],
            h.start.x_c.unwrap_or(0.0),
            h.start.y_c.unwrap_or(0.0),
        );
        let rhs =
            |t: f64, x: &SVector<f64, 5>| kinematics_rhs(x, &self.kinematics(t).inputs, radius);
        let settings = crate::integrate::OdeSettings {
            rtol: 1e-13,
            atol: 1e-15 * radius.max(1.0),
            ..Default::default()
        };
        let mut states = Vec::with_capacity(times.len());
        crate::integrate::integrate(rhs, &times, initial, &settings, &mut states)?;
        let mut residual = Residual::standard(
            Standard::Reintegration,
            "state (φ, θ, ψ, x_C/R, y_C/R) re-integrated from the planned inputs by (64) or (63) \
             (adaptive Runge–Kutta, DOP853) against the exported columns",
        );
        let mut quadrature = Residual::new(
            "quadrature",
            "integral variables x_C, y_C (Hermite quadrature of u1, u2) against the \
             re-integrated ones, relative to max(R, |x_C|, |y_C|)",
            1e-12,
        );
        quadrature.scale_by(radius);
        for (k, x) in states.iter().enumerate() {
            let t = times[k];
            for i in 0..3 {
                residual.record(t, x[i] - columns[i][k]);
            }
            for i in 3..5 {
                residual.record(t, (x[i] - columns[i][k]) / radius);
                quadrature.record(t, x[i] - columns[i][k]);
                quadrature.scale_by(columns[i][k]);
            }
        }
        residual.scale_by(1.0);
        let quadrature = (h.planner != SpherePlanePlanner::FlatOutput).then(|| quadrature.finish());
        Ok((residual.finish(), quadrature))
    }
}

/// The checks that read the exported columns only (and the hand description).
fn verify_columns(hand: &SpherePlaneHand, plan: &Plan) -> Report {
    let table = &plan.trajectory;
    let times = table.times();
    let col = |name: &str| table.expect(name);
    let radius = hand.object.radius;
    let [phi, theta, psi] = ["phi", "theta", "psi"].map(col);
    let [phi_dot, theta_dot, psi_dot] = ["phi_dot", "theta_dot", "psi_dot"].map(col);
    let [x_d_dot, y_d_dot] = ["x_d_dot", "y_d_dot"].map(col);
    let [u1, u2] = ["u1", "u2"].map(col);
    let omega_columns = ["omega_x", "omega_y", "omega_z"].map(col);
    let three_inputs = hand.planner != SpherePlanePlanner::NoPivoting;
    let u3 = three_inputs.then(|| col("u3"));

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
        let exported = Vector3::new(
            omega_columns[0][k],
            omega_columns[1][k],
            omega_columns[2][k],
        );
        omega_check.record(t, (exported - omega).norm());
        omega_check.scale_by(omega.norm());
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
        boundary_scaled(table, row, &expected, radius, &mut boundary);
    }

    let mut checks = vec![
        rolling.finish(),
        normal.finish(),
        omega_check.finish(),
        pivoting.finish(),
        boundary.finish(),
        verification::derivative_consistency(table),
    ];
    if hand.planner == SpherePlanePlanner::FlatOutput {
        checks.push(flat_output_check(table, radius));
    }
    Report::new("sphere_plane", times.len(), checks, Vec::new())
}

/// Boundary values where `u1`, `u2` (and `x_c`, `y_c`) are compared after division by R, so that
/// every entry is an angle (rad) or a rate (rad/s).
fn boundary_scaled(
    table: &Table,
    row: usize,
    expected: &[(&str, f64)],
    radius: f64,
    residual: &mut Residual,
) {
    let t = table.row(row)[0];
    for (name, value) in expected {
        let j = table.index(name).expect("own column");
        let got = table.row(row)[j];
        let (got, value) = match *name {
            "u1" | "u2" => (got / radius, *value),
            "x_c" | "y_c" => (got / radius, value / radius),
            _ => (got, *value),
        };
        residual.record(t, got - value);
        residual.scale_by(value.abs().max(1.0));
    }
}

/// The inverse map of Proposition 3 on the exported columns: (58) of the exported state and inputs
/// against the exported ζ.
fn flat_output_check(table: &Table, radius: f64) -> Check {
    let times = table.times();
    let c = [
        "phi", "theta", "psi", "x_c", "y_c", "u1", "u2", "u3", "zeta",
    ]
    .map(|n| table.expect(n));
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
    residual.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::LANES;

    fn structure(text: &str) -> SpherePlane {
        let Hand::SpherePlane(hand) = Hand::from_toml_str(text, "test").unwrap() else {
            unreachable!()
        };
        SpherePlane::new(&hand).unwrap()
    }

    /// Every field of a block of four — the integrand's derivatives included — is, bit for bit,
    /// the one-sample evaluation at its lane's time, on blocks before, across and after the middle
    /// of the motion.
    #[test]
    fn lanes_are_the_one_sample_evaluation() {
        let no_pivoting = include_str!("../../hands/sphere_plane.toml");
        let rest_to_rest = no_pivoting.replace("\"no_pivoting\"", "\"rest_to_rest\"");
        let flat = include_str!("../../hands/sphere_plane_three_inputs.toml");
        let same = |a: f64, b: f64, what: &str| {
            assert_eq!(a.to_bits(), b.to_bits(), "{what}: {a:e} vs {b:e}");
        };
        for text in [no_pivoting, rest_to_rest.as_str()] {
            let s = structure(text);
            for start in [0.0, 4.99, 9.97] {
                let t = Lanes([start, start + 0.01, start + 0.02, start + 0.03]);
                let block = s.integral_lanes(t);
                for j in 0..LANES {
                    let one = s.integral_lanes(t.0[j]);
                    for i in 0..3 {
                        same(block.angles[i].0[j], one.angles[i], "angle");
                        same(block.rates[i].0[j], one.rates[i], "rate");
                        same(block.omega[i].0[j], one.omega[i], "omega");
                        for c in 0..2 {
                            same(block.integrand[i][c].0[j], one.integrand[i][c], "integrand");
                        }
                    }
                    same(block.u3.0[j], one.u3, "u3");
                    same(block.cos_theta.0[j], one.cos_theta, "cos θ");
                }
            }
        }
        let s = structure(flat);
        for start in [0.0, 1.99, 3.97] {
            let t = Lanes([start, start + 0.01, start + 0.02, start + 0.03]);
            let block = s.flat_lanes(t);
            for j in 0..LANES {
                let one = s.flat_lanes(t.0[j]);
                for i in 0..3 {
                    same(block.angles[i].0[j], one.angles[i], "angle");
                    same(block.rates[i].0[j], one.rates[i], "rate");
                    same(block.inputs[i].0[j], one.inputs[i], "input");
                    same(block.omega[i].0[j], one.omega[i], "omega");
                }
                for i in 0..2 {
                    same(block.contact[i].0[j], one.contact[i], "contact");
                    same(block.zeta[i].0[j], one.zeta[i], "ζ");
                }
                for i in 0..4 {
                    same(block.rows_58[i].0[j], one.rows_58[i], "rows of (58)/(60)");
                }
                same(block.determinant.0[j], one.determinant, "determinant");
            }
        }
    }

    /// The fast singular-set test of the block loop passes a regular sample of the paper's
    /// three-input case and refuses a rest state (every side 0, where the exact measure is NaN,
    /// hence singular), sides that underflow, a NaN, and a lane just inside the tolerance.
    #[test]
    fn fast_singular_set_test_is_conservative() {
        let s = structure(include_str!("../../hands/sphere_plane_three_inputs.toml"));
        let t = Lanes::splat(1.3);
        let block = s.flat_lanes(t);
        assert!(clear_of_singular_set(&block.singular_set_sides(), 0));
        let splat = |x: [f64; 4]| x.map(Lanes::splat);
        assert!(!clear_of_singular_set(&splat([0.0; 4]), 0), "rest state");
        assert!(
            !clear_of_singular_set(&splat([1e-300, 1e-310, 1.0, 0.5]), 0),
            "underflow"
        );
        assert!(
            !clear_of_singular_set(&splat([f64::NAN, 1.0, 2.0, 1.0]), 0),
            "NaN"
        );
        // a measure of exactly the tolerance is refused by the margin, and measured exactly
        let eps2 = FLAT_SINGULARITY_TOLERANCE * FLAT_SINGULARITY_TOLERANCE;
        assert!(!clear_of_singular_set(
            &splat([eps2, eps2 * (1.0 + 1e-6), 1.0, 0.5]),
            0
        ));
        assert!(clear_of_singular_set(
            &splat([2.0 * eps2, eps2 * (1.0 + 1e-6), 1.0, 0.5]),
            0
        ));
    }

    /// The rows of every planner on blocks of eight ([`Lanes8`], here compiled without AVX-512,
    /// so that the wide loops are tested on every machine; only their transposition into rows
    /// takes AVX-512 where the processor has it, `lanes::write_rows`) are bit for bit those on blocks of
    /// four (portable, and as dispatched: AVX2 where the processor has it), the running
    /// quadrature of the contact point included, on a grid of 1001 samples (125 blocks of eight
    /// and one of 1; the contact point's increments in lanes) and of 14 (one of 8 and one of 6;
    /// the coarse grid takes the quadrature sample by sample). The lane increments themselves are
    /// compared with the sample-by-sample quadrature in `quadrature`'s unit tests.
    #[test]
    fn eight_lanes_are_four_lanes() {
        let no_pivoting = include_str!("../../hands/sphere_plane.toml");
        let rest_to_rest = no_pivoting.replace("\"no_pivoting\"", "\"rest_to_rest\"");
        let flat = include_str!("../../hands/sphere_plane_three_inputs.toml");
        for text in [no_pivoting, rest_to_rest.as_str(), flat] {
            let s = structure(text);
            let m = &s.hand.motion;
            for samples in [1001, 14] {
                let times = sample_times(m.start_time, m.duration, samples);
                let names: Vec<String> = std::iter::once("t")
                    .chain(s.columns().iter().copied())
                    .map(String::from)
                    .collect();
                let table = || Table::with_capacity(names.clone(), samples);
                let (mut four, mut eight, mut dispatched) = (table(), table(), table());
                if let Planned::FlatOutput { .. } = &s.planned {
                    let rows = |table| FlatRows {
                        structure: &s,
                        times: &times,
                        table,
                    };
                    rows(&mut four).rows::<Lanes>().unwrap();
                    rows(&mut eight).rows::<Lanes8>().unwrap();
                    lanes::dispatch(rows(&mut dispatched)).unwrap();
                } else {
                    let mut contact = [s.contact_integral(samples); 3];
                    let [c4, c8, cd] = &mut contact;
                    let rows = |table, contact| IntegralRows {
                        structure: &s,
                        times: &times,
                        table,
                        contact,
                    };
                    rows(&mut four, c4).rows::<Lanes>().unwrap();
                    rows(&mut eight, c8).rows::<Lanes8>().unwrap();
                    lanes::dispatch(rows(&mut dispatched, cd)).unwrap();
                }
                let planner = s.hand.planner;
                for other in [&eight, &dispatched] {
                    assert_eq!((four.rows(), other.rows()), (samples, samples));
                    for i in 0..samples {
                        for (a, b) in four.row(i).iter().zip(other.row(i)) {
                            assert_eq!(
                                a.to_bits(),
                                b.to_bits(),
                                "{planner:?}, {samples} samples, row {i}"
                            );
                        }
                    }
                }
            }
        }
    }
}
