//! A sphere between three moving planes: Example 2, Proposition 5 and Section 4.3 of seed 003
//! (Figures 4, 10 and 11). Derivations in `docs/spheres.md`.
//!
//! # The structure
//! A sphere of radius $R$, centre $p_o = (x_o, y_o, z_o)$ and RPY orientation $(\varphi, \theta, \psi)$
//! touches three planes parallel to $x = 0$, $y = 0$ and $z = 0$ at the points $p_o + R e_i$ with
//! $e_1 = (-1, 0, 0)$, $e_2 = (0, 1, 0)$, $e_3 = (0, 0, -1)$. Each plane $i$ translates (its position
//! $p_{di}$, orientation that of $K_b$; all three directions, misprint 8); the contact point in its
//! frame is $p^d_{Ci} = p_o - p_{di} + R e_i$, of which $x^d_{C1} = y^d_{C2} = z^d_{C3} = 0$, giving
//! (15).
//!
//! # Rolling and the inputs
//! Rolling without slipping at $C_i$ equates the sphere's material velocity $\dot p_o + \omega \times
//! R e_i$ with the plane's $\dot p_{di}$ (16), so $\dot p^d_{Ci} = -R\,\omega\times e_i$:
//! $\dot y_{C1} = R\omega_z$, $\dot z_{C1} = -R\omega_y$; $\dot x_{C2} = R\omega_z$, $\dot z_{C2} = -R\omega_x$;
//! $\dot x_{C3} = R\omega_y$, $\dot y_{C3} = -R\omega_x$. With the inputs $\dot y_{C1} = R u_1$,
//! $\dot z_{C1} = R u_2$, $\dot z_{C2} = R u_3$ (misprint 2): $u = (\omega_z, -\omega_y, -\omega_x)$ and
//! the other three contact coordinates are the integrals (18) with misprint 1,
//! $x_{C2} - x_{C2}(0) = y_{C1} - y_{C1}(0)$, $x_{C3} - x_{C3}(0) = -(z_{C1} - z_{C1}(0))$,
//! $y_{C3} - y_{C3}(0) = z_{C2} - z_{C2}(0)$.
//!
//! # The plan (Proposition 5, Section 4.3)
//! $Y = (\varphi, \theta, \psi)$ and $p_o$ are rest-to-rest polynomials (70); $\omega$ is (10), the
//! inputs follow, $y_{C1}, z_{C1}, z_{C2}$ are quadratures of $R u$ on the sample grid
//! (analytic integrand), the other contact coordinates come from (18) and the plane positions from
//! (15). The final contact points are not prescribable (Remark 7).
//!
//! The six components share one normalised profile of (70), $\chi_i = \chi_{I,i} + \Delta_i s(\tau)$,
//! evaluated once per time with its derivatives in closed form. The angles are linear in s, so
//! ω = ṡ E(x)Δ: $E(x)\Delta$ is a jet in s and ω, ω̇, ω̈ follow by the chain rule
//! ([`rate_along_profile`]). The quadrature is the two-point Hermite rule of order six on the
//! sample grid ([`quadrature::HermiteIntegral`]): one pass over the samples, no evaluation between
//! them on grids of 1001 samples or more (while the angles travel at most 10 rad;
//! [`quadrature::hermite_substeps`]), one sample at a time: a row is
//! [`SphereThreePlanes::kinematics`] at its time.

use crate::hand::{finite, in_range, Angle, Hand, Motion, COORDINATE_RANGE, LENGTH_RANGE};
use crate::interpolation::{rate_along_profile, sample_times, RestToRestProfile};
use crate::jet::Jet;
use crate::plan::{Plan, Structure, Table};
use crate::quadrature::{self, HermiteSample};
use crate::rotations::{self, angular_velocity};
use crate::structures::sphere_plane::{ChartCrossing, Sphere};
use crate::verification::sampled::{reintegrate, LocalTimes, Signal};
use crate::verification::{
    self, column, columns, spatial_material_velocity, Check, Report, Residual, Standard,
};
use crate::{Error, Result};
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

/// Hand description of the sphere between three planes (`structure = "sphere_three_planes"`); see
/// `docs/hand-format.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereThreePlanesHand {
    /// Timing: duration, samples, κ.
    pub motion: Motion,
    /// The sphere.
    pub object: Sphere,
    /// Initial pose (a steady state) and contact points on the planes.
    pub start: ThreePlanesStart,
    /// Final pose (a steady state).
    pub goal: SpherePose,
}

/// A pose of the sphere: centre (m) and RPY angles (rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpherePose {
    /// $x_o$, m.
    pub x_o: f64,
    /// $y_o$, m.
    pub y_o: f64,
    /// $z_o$, m.
    pub z_o: f64,
    /// φ (about z), rad.
    pub phi: Angle,
    /// θ (about y), rad; cos θ ≠ 0, and the plan must not cross θ = ±π/2.
    pub theta: Angle,
    /// ψ (about x), rad.
    pub psi: Angle,
}

/// The initial pose and the initial contact points in the planes' frames (default 0, m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreePlanesStart {
    /// $x_o(t_I)$, m.
    pub x_o: f64,
    /// $y_o(t_I)$, m.
    pub y_o: f64,
    /// $z_o(t_I)$, m.
    pub z_o: f64,
    /// φ(t_I), rad.
    pub phi: Angle,
    /// θ(t_I), rad.
    pub theta: Angle,
    /// ψ(t_I), rad.
    pub psi: Angle,
    /// $y^d_{C1}(t_I)$, m (contact on plane 1, the one parallel to x = 0).
    #[serde(default)]
    pub y_c1: f64,
    /// $z^d_{C1}(t_I)$, m.
    #[serde(default)]
    pub z_c1: f64,
    /// $x^d_{C2}(t_I)$, m (plane 2, parallel to y = 0).
    #[serde(default)]
    pub x_c2: f64,
    /// $z^d_{C2}(t_I)$, m.
    #[serde(default)]
    pub z_c2: f64,
    /// $x^d_{C3}(t_I)$, m (plane 3, parallel to z = 0, below the sphere).
    #[serde(default)]
    pub x_c3: f64,
    /// $y^d_{C3}(t_I)$, m.
    #[serde(default)]
    pub y_c3: f64,
}

impl ThreePlanesStart {
    fn pose(&self) -> [f64; 6] {
        [
            self.x_o,
            self.y_o,
            self.z_o,
            self.phi.radians(),
            self.theta.radians(),
            self.psi.radians(),
        ]
    }

    /// $(y_{C1}, z_{C1}, x_{C2}, z_{C2}, x_{C3}, y_{C3})$ at the start.
    fn contacts(&self) -> [f64; 6] {
        [
            self.y_c1, self.z_c1, self.x_c2, self.z_c2, self.x_c3, self.y_c3,
        ]
    }
}

impl SpherePose {
    fn pose(&self) -> [f64; 6] {
        [
            self.x_o,
            self.y_o,
            self.z_o,
            self.phi.radians(),
            self.theta.radians(),
            self.psi.radians(),
        ]
    }
}

/// Names of the pose fields in the order of [`SpherePose::pose`].
const POSE_FIELDS: [&str; 6] = ["x_o", "y_o", "z_o", "phi", "theta", "psi"];
/// Names of the contact coordinates in the order of [`ThreePlanesStart::contacts`].
const CONTACT_FIELDS: [&str; 6] = ["y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3"];

impl SphereThreePlanesHand {
    /// Validates the description (defaults are filled by serde: contact points 0).
    pub fn validate(&mut self) -> Result<()> {
        self.motion.validate("motion")?;
        self.motion.check_memory("motion", ROW)?;
        crate::hand::positive("object.radius", self.object.radius)?;
        in_range("object.radius", self.object.radius, &LENGTH_RANGE)?;
        let fields = [
            ("start", &POSE_FIELDS, self.start.pose()),
            ("start", &CONTACT_FIELDS, self.start.contacts()),
            ("goal", &POSE_FIELDS, self.goal.pose()),
        ];
        for (part, names, values) in fields {
            for (name, value) in names.iter().zip(values) {
                finite(format_args!("{part}.{name}"), value)?;
            }
        }
        // The positions and contact coordinates (the angles are bounded when they are read).
        for (part, values) in [
            ("start", &self.start.pose()[..3]),
            ("start", &self.start.contacts()[..]),
            ("goal", &self.goal.pose()[..3]),
        ] {
            let names: &[&str] = if values.len() == 3 {
                &POSE_FIELDS[..3]
            } else {
                &CONTACT_FIELDS
            };
            for (name, value) in names.iter().zip(values) {
                in_range(format_args!("{part}.{name}"), *value, &COORDINATE_RANGE)?;
            }
        }
        for (name, theta) in [
            ("start.theta", self.start.theta.radians()),
            ("goal.theta", self.goal.theta.radians()),
        ] {
            if theta.cos().abs() < rotations::CHART_TOLERANCE {
                return Err(Error::field(
                    name,
                    format!(
                        "is {theta} rad; the RPY chart needs cos θ ≠ 0 (|cos θ| ≥ {:.0e})",
                        rotations::CHART_TOLERANCE
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Column names (docs/output-contract.md), then the planes' velocities and ω.
pub const COLUMNS: [&str; 42] = [
    "x_o",
    "y_o",
    "z_o",
    "phi",
    "theta",
    "psi",
    "x_o_dot",
    "y_o_dot",
    "z_o_dot",
    "phi_dot",
    "theta_dot",
    "psi_dot",
    "u1",
    "u2",
    "u3",
    "y_c1",
    "z_c1",
    "x_c2",
    "z_c2",
    "x_c3",
    "y_c3",
    "x_d1",
    "y_d1",
    "z_d1",
    "x_d2",
    "y_d2",
    "z_d2",
    "x_d3",
    "y_d3",
    "z_d3",
    // added after the contract
    "x_d1_dot",
    "y_d1_dot",
    "z_d1_dot",
    "x_d2_dot",
    "y_d2_dot",
    "z_d2_dot",
    "x_d3_dot",
    "y_d3_dot",
    "z_d3_dot",
    "omega_x",
    "omega_y",
    "omega_z",
];

const ROW: usize = COLUMNS.len() + 1;

/// The directions $e_i$ from the centre to the contacts (Example 2).
pub const CONTACT_DIRECTIONS: [[f64; 3]; 3] = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];

/// The pose, its rate, ω and the inputs at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreePlanesKinematics {
    /// $p_o$, m.
    pub centre: Vector3<f64>,
    /// $\dot p_o$, m/s.
    pub velocity: Vector3<f64>,
    /// (φ, θ, ψ), rad.
    pub angles: Vector3<f64>,
    /// RPY rates, rad/s.
    pub rates: Vector3<f64>,
    /// ω of (10), rad/s.
    pub omega: Vector3<f64>,
    /// $u = (\omega_z, -\omega_y, -\omega_x)$, rad/s (misprint 2).
    pub inputs: Vector3<f64>,
}

/// The sphere between three planes, ready to plan.
#[derive(Debug, Clone)]
pub struct SphereThreePlanes {
    hand: SphereThreePlanesHand,
    /// $x_o, y_o, z_o$ (70).
    centre: RestToRestProfile<3>,
    /// $\varphi, \theta, \psi$ (70), with the same profile as the centre (the same κ and
    /// interval): it is evaluated once per time for both.
    angles: RestToRestProfile<3>,
}

impl SphereThreePlanes {
    /// Builds the structure from a hand description (validated here).
    pub fn new(hand: &SphereThreePlanesHand) -> Result<Self> {
        let mut hand = hand.clone();
        hand.validate()?;
        let m = &hand.motion;
        let (from, to) = (hand.start.pose(), hand.goal.pose());
        // the three components of the pose from `first` on
        let part = |first: usize| -> Result<RestToRestProfile<3>> {
            let [from, to] = [&from, &to].map(|x| [x[first], x[first + 1], x[first + 2]]);
            RestToRestProfile::new(m.start_time, m.duration, from, to, m.kappa)
        };
        let (centre, angles) = (part(0)?, part(3)?);
        // `sample` evaluates the angles' profile for both
        debug_assert_eq!(centre.profile(), angles.profile());
        Ok(SphereThreePlanes {
            hand,
            centre,
            angles,
        })
    }

    /// The resolved hand description.
    pub fn hand(&self) -> &SphereThreePlanesHand {
        &self.hand
    }

    /// The planned kinematics at any time t (s).
    pub fn kinematics(&self, t: f64) -> ThreePlanesKinematics {
        self.sample(t).kinematics
    }

    /// The kinematics at t, cos θ, and the integrand of the quadrature, $R u$ with
    /// $u = (\omega_z, -\omega_y, -\omega_x)$, with its first two time derivatives (for
    /// [`quadrature::hermite_increment`]). The six components of the pose share one profile s of
    /// (70), evaluated once; the angles are linear in s, so ω = ṡ E(x) Δ with Δ the angles'
    /// travels: $E(x)\Delta$ is carried as a jet in s ([`rotations::angular_velocity_jet`]) and
    /// [`rate_along_profile`] gives ω, ω̇, ω̈.
    fn sample(&self, t: f64) -> ThreePlanesSample {
        let s = self.angles.profile_derivatives(t);
        let c: [[f64; 2]; 3] = self.centre.derivatives_from_profile(t, &s);
        let d: [[f64; 2]; 3] = self.angles.derivatives_from_profile(t, &s);
        let slopes = self.angles.travel();
        let angle = |i: usize| Jet::<3>::from_derivatives(&[d[i][0], slopes[i], 0.0]);
        let sc_theta = angle(1).sin_cos();
        let g = rotations::angular_velocity_jet(angle(0).sin_cos(), sc_theta, slopes);
        let omega = g.map(|component| rate_along_profile(&component, &s));
        let radius = self.hand.object.radius;
        let rolling = |k: usize| {
            SVector::<f64, 3>::new(
                omega[2][k] * radius,
                -(omega[1][k] * radius),
                -(omega[0][k] * radius),
            )
        };
        let vector = |x: [f64; 3]| Vector3::from(x);
        ThreePlanesSample {
            kinematics: ThreePlanesKinematics {
                centre: vector([c[0][0], c[1][0], c[2][0]]),
                velocity: vector([c[0][1], c[1][1], c[2][1]]),
                angles: vector([d[0][0], d[1][0], d[2][0]]),
                rates: vector([d[0][1], d[1][1], d[2][1]]),
                omega: vector([omega[0][0], omega[1][0], omega[2][0]]),
                // misprint 2
                inputs: vector([omega[2][0], -omega[1][0], -omega[0][0]]),
            },
            cos_theta: sc_theta.1.value(),
            integrand: [rolling(0), rolling(1), rolling(2)],
        }
    }

    /// The row at t from the kinematics and the integral variables $(y_{C1}, z_{C1}, z_{C2})$:
    /// the other contact coordinates by (18) (misprint 1), the planes by (15) (misprint 8) and
    /// their velocities.
    fn row(&self, t: f64, k: &ThreePlanesKinematics, [y_c1, z_c1, z_c2]: [f64; 3]) -> [f64; ROW] {
        let radius = self.hand.object.radius;
        let c0 = self.hand.start.contacts();
        // (18), misprint 1
        let x_c2 = (y_c1 - c0[0]) + c0[2];
        let x_c3 = -(z_c1 - c0[1]) + c0[4];
        let y_c3 = (z_c2 - c0[3]) + c0[5];
        let (p, v, w, u) = (k.centre, k.velocity, k.omega, k.inputs);
        // (15), misprint 8
        let planes = [
            [p[0] - radius, p[1] - y_c1, p[2] - z_c1],
            [p[0] - x_c2, p[1] + radius, p[2] - z_c2],
            [p[0] - x_c3, p[1] - y_c3, p[2] - radius],
        ];
        // their derivatives: ẏ_C1 = R u1, ż_C1 = R u2, ż_C2 = R u3, ẋ_C2 = ẏ_C1, ẋ_C3 = −ż_C1, ẏ_C3 = ż_C2
        let ru = [u[0] * radius, u[1] * radius, u[2] * radius];
        let plane_velocities = [
            [v[0], v[1] - ru[0], v[2] - ru[1]],
            [v[0] - ru[0], v[1], v[2] - ru[2]],
            [v[0] + ru[1], v[1] - ru[2], v[2]],
        ];
        let (a, r) = (k.angles, k.rates);
        let [d1, d2, d3] = planes;
        let [v1, v2, v3] = plane_velocities;
        // the columns in the order of COLUMNS (one array: no copies)
        [
            t, p[0], p[1], p[2], a[0], a[1], a[2], v[0], v[1], v[2], r[0], r[1], r[2], u[0], u[1],
            u[2], y_c1, z_c1, x_c2, z_c2, x_c3, y_c3, d1[0], d1[1], d1[2], d2[0], d2[1], d2[2],
            d3[0], d3[1], d3[2], v1[0], v1[1], v1[2], v2[0], v2[1], v2[2], v3[0], v3[1], v3[2],
            w[0], w[1], w[2],
        ]
    }
}

/// One sample of [`SphereThreePlanes::sample`].
#[derive(Debug, Clone, Copy)]
struct ThreePlanesSample {
    kinematics: ThreePlanesKinematics,
    cos_theta: f64,
    /// $R u$ (m/s) and its first two time derivatives.
    integrand: HermiteSample<3>,
}

impl Structure for SphereThreePlanes {
    fn plan(&self) -> Result<Plan> {
        let m = &self.hand.motion;
        let times = sample_times(m.start_time, m.duration, m.samples);
        let c0 = self.hand.start.contacts();
        let names = std::iter::once("t")
            .chain(COLUMNS)
            .map(String::from)
            .collect();
        let mut table = Table::with_capacity(names, times.len());
        // one pass: y_C1, z_C1, z_C2 are the running Hermite quadrature of R u
        let start = SVector::<f64, 3>::new(c0[0], c0[1], c0[3]);
        // the integrand oscillates with the angles: size the quadrature by their travel
        let travel = self
            .angles
            .travel()
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.abs()));
        let mut integral = quadrature::HermiteIntegral::new(start, times.len(), travel);
        let mut chart = ChartCrossing::default();
        for &t in &times {
            let sample = self.sample(t);
            let integral = integral.advance(t, sample.integrand, |t| self.sample(t).integrand);
            let k = &sample.kinematics;
            chart.check_with_cos(k.angles[1], sample.cos_theta, t)?;
            table.push_row(&self.row(t, k, integral.into()));
        }
        Ok(Plan::new(Hand::SphereThreePlanes(self.hand.clone()), table))
    }
}

/// Every check of a plan of the sphere between three planes, from its columns and the hand
/// description alone (the planner is not used: a plan read back from disk is checked the same
/// way).
///
/// # Errors
/// [`Error::Column`] for a column the checks need that the table lacks; [`Error::Integration`]
/// when the re-integration fails.
pub fn verify_table(hand: &SphereThreePlanesHand, table: &Table) -> Result<Report> {
    let grid = LocalTimes::of(table)?;
    let mut report = verify_columns(hand, table)?;
    let (reintegration, quadrature) = reintegration(hand, table, &grid)?;
    report.push(reintegration);
    report.push(quadrature);
    Ok(report)
}

/// Re-integrates the three-plane kinematics with the *exported* inputs $u$ interpolated between
/// samples ([`crate::verification::sampled`]): the RPY rates by (65) corrected by misprint 2,
/// $\dot\varphi = u_1 - \tan\theta(u_2\sin\varphi + u_3\cos\varphi)$,
/// $\dot\theta = -u_2\cos\varphi + u_3\sin\varphi$, $\dot\psi = -(u_2\sin\varphi + u_3\cos\varphi)/\cos\theta$,
/// and all six contact coordinates by rolling, $\dot p^d_{Ci} = -R\,\omega\times e_i$ with ω from
/// (10) of the integrated angles and rates (so neither (18) nor the input definition is
/// assumed), by DOP853 over every sample interval from the exported state; compares with the
/// exported state at the interval's end.
/// Returns `reintegration` (angles in rad, contacts relative to R) and `quadrature` (the three
/// integral variables), both allowing the interpolation error estimated from two interpolants.
fn reintegration(
    hand: &SphereThreePlanesHand,
    table: &Table,
    grid: &LocalTimes,
) -> Result<(Check, Check)> {
    let radius = hand.object.radius;
    let names = [
        "phi", "theta", "psi", "y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3",
    ];
    let columns = columns(table, names)?;
    let inputs = [
        Signal::of(table, "u1")?,
        Signal::of(table, "u2")?,
        Signal::of(table, "u3")?,
    ];
    let exported: Vec<SVector<f64, 9>> = (0..grid.tau.len())
        .map(|k| SVector::<f64, 9>::from(columns.each_ref().map(|c| c[k])))
        .collect();
    let e = CONTACT_DIRECTIONS.map(Vector3::from);
    let integrated = reintegrate(grid, &exported, radius, |interpolant, tau, x| {
        let u = [0, 1, 2].map(|i| inputs[i].at(grid, interpolant, tau)[0]);
        let (sf, cf) = x[0].sin_cos();
        let (st, ct) = x[1].sin_cos();
        let lateral = u[1] * sf + u[2] * cf;
        let rates = Vector3::new(
            u[0] - st / ct * lateral,
            -u[1] * cf + u[2] * sf,
            -lateral / ct,
        );
        let omega = angular_velocity(&Vector3::new(x[0], x[1], x[2]), &rates);
        let v = e.map(|ei| -radius * omega.cross(&ei));
        SVector::<f64, 9>::from([
            rates[0], rates[1], rates[2], v[0].y, v[0].z, v[1].x, v[1].z, v[2].x, v[2].y,
        ])
    })?;
    let mut residual = Residual::standard(
        Standard::Reintegration,
        "orientation and the six contact coordinates (relative to R) re-integrated by (65) with \
         misprint 2 and rolling at each plane (DOP853) over each sample interval from the exported \
         state, with the exported inputs interpolated between samples, against the exported state \
         at the interval's end (allowing the interpolation error estimated from two interpolants)",
    );
    residual.scale_by(1.0);
    let mut quadrature = Residual::new(
        "quadrature",
        "integral variables y_C1, z_C1, z_C2 (Hermite quadrature of R u) against the \
         re-integrated ones, relative to max(R, their largest value) (allowing the interpolation \
         error)",
        1e-12,
    );
    quadrature.scale_by(radius);
    for i in [3, 4, 6] {
        for value in &columns[i] {
            quadrature.scale_by(*value);
        }
    }
    for (k, (x, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
        let t = grid.start + grid.tau[k];
        for i in 0..3 {
            residual.record_allowed(t, x[i] - columns[i][k], spread[i], names[i]);
        }
        for i in 3..9 {
            residual.record_allowed(
                t,
                (x[i] - columns[i][k]) / radius,
                spread[i] / radius,
                names[i],
            );
        }
        for i in [3, 4, 6] {
            quadrature.record_allowed(t, x[i] - columns[i][k], spread[i], names[i]);
        }
        // the defects summed over the plan: a drift too small to see on one interval
        let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
        for i in 0..9 {
            let unit = if i < 3 { 1.0 } else { radius };
            residual.record_allowed(t, drift[i] / unit, allowance[i] / unit, names[i]);
        }
    }
    Ok((residual.finish(), quadrature.finish()))
}

/// The checks that read the exported columns only (and the hand description).
fn verify_columns(hand: &SphereThreePlanesHand, table: &Table) -> Result<Report> {
    let times = column(table, "t")?;
    let radius = hand.object.radius;
    let pose = columns(table, POSE_FIELDS)?;
    let rate = columns(table, POSE_FIELDS.map(|f| format!("{f}_dot")))?;
    let inputs = columns(table, ["u1", "u2", "u3"])?;
    let contact = columns(table, CONTACT_FIELDS)?;
    let plane = |i: usize, suffix: &str| {
        columns(table, ["x", "y", "z"].map(|a| format!("{a}_d{i}{suffix}")))
    };
    let planes = [plane(1, "")?, plane(2, "")?, plane(3, "")?];
    let plane_velocities = [plane(1, "_dot")?, plane(2, "_dot")?, plane(3, "_dot")?];

    let mut rolling = Residual::standard(
        Standard::RollingTangential,
        "tangential velocity, at each of the three contacts, of the sphere's material point \
         (ṗ_o + ω × r_i, ω from (10) of the exported angles and rates, r_i from the exported plane \
         positions and contact points) relative to the plane's (exported x_di_dot …), relative to \
         the largest material speed of the sphere",
    );
    let mut normal = Residual::standard(
        Standard::ContactNormalVelocity,
        "normal component of the same relative velocities",
    );
    let mut geometry = Residual::standard(
        Standard::ContactGeometry,
        "contact point in K_b (plane position + contact point in the plane's frame) minus the \
         centre, against R e_i, relative to R (at least the rounding of the coordinates, \
         16 ε max(|p_di|, |p_Ci|, |p_o|), over the tolerance)",
    );
    let mut input_check = Residual::new(
        "inputs",
        "exported inputs against (ω_z, −ω_y, −ω_x) of (10) from the exported angles and rates \
         (misprint 2), relative to max |ω|",
        verification::GEOMETRY_TOLERANCE,
    );
    for k in 0..times.len() {
        let t = times[k];
        let p = Vector3::new(pose[0][k], pose[1][k], pose[2][k]);
        let v = Vector3::new(rate[0][k], rate[1][k], rate[2][k]);
        let angles = Vector3::new(pose[3][k], pose[4][k], pose[5][k]);
        let rates = Vector3::new(rate[3][k], rate[4][k], rate[5][k]);
        let omega = angular_velocity(&angles, &rates);
        let in_plane = [
            Vector3::new(0.0, contact[0][k], contact[1][k]),
            Vector3::new(contact[2][k], 0.0, contact[3][k]),
            Vector3::new(contact[4][k], contact[5][k], 0.0),
        ];
        for i in 0..3 {
            let plane = Vector3::new(planes[i][0][k], planes[i][1][k], planes[i][2][k]);
            let plane_velocity = Vector3::new(
                plane_velocities[i][0][k],
                plane_velocities[i][1][k],
                plane_velocities[i][2][k],
            );
            let r = plane + in_plane[i] - p;
            geometry.record(
                t,
                (r - radius * Vector3::from(CONTACT_DIRECTIONS[i])).norm(),
            );
            // r is a sum of coordinates as large as these, which f64 holds to ε times their size
            let magnitude = plane.norm().max(in_plane[i].norm()).max(p.norm());
            geometry.scale_by(
                verification::rounding_floor(magnitude) / verification::GEOMETRY_TOLERANCE,
            );
            let relative = spatial_material_velocity(&v, &omega, &r) - plane_velocity;
            let outward = r / r.norm();
            let along = relative.dot(&outward);
            normal.record(t, along);
            rolling.record(t, (relative - along * outward).norm());
            let speed = v.norm() + radius * omega.norm();
            rolling.scale_by(speed);
            normal.scale_by(speed);
        }
        geometry.scale_by(radius);
        let expected = Vector3::new(omega.z, -omega.y, -omega.x);
        let exported = Vector3::new(inputs[0][k], inputs[1][k], inputs[2][k]);
        input_check.record(t, (exported - expected).norm());
        input_check.scale_by(omega.norm());
    }

    let mut boundary = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (pose, initial contact \
         points) and the vanishing rates, inputs and plane velocities of a rest-to-rest plan",
    );
    let start = hand.start.pose();
    let contacts = hand.start.contacts();
    let goal = hand.goal.pose();
    let mut expected_start: Vec<(&str, f64)> = POSE_FIELDS.iter().copied().zip(start).collect();
    expected_start.extend(CONTACT_FIELDS.iter().copied().zip(contacts));
    let mut expected_goal: Vec<(&str, f64)> = POSE_FIELDS.iter().copied().zip(goal).collect();
    if hand.motion.kappa >= 1 {
        let rest: Vec<(&str, f64)> = table
            .names()
            .iter()
            .filter(|n| n.ends_with("_dot") || n.starts_with('u') || n.starts_with("omega"))
            .map(|n| (n.as_str(), 0.0))
            .collect();
        expected_start.extend(rest.iter().copied());
        expected_goal.extend(rest.iter().copied());
    }
    verification::boundary(table, 0, &expected_start, &mut boundary)?;
    verification::boundary(table, table.rows() - 1, &expected_goal, &mut boundary)?;

    let checks = vec![
        rolling.finish(),
        normal.finish(),
        geometry.finish(),
        input_check.finish(),
        boundary.finish(),
        verification::derivative_consistency(table),
    ];
    Ok(Report::new(
        "sphere_three_planes",
        times.len(),
        checks,
        Vec::new(),
    ))
}
