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
//! [`SphereThreePlanes::kinematics`] at its time. Between samples the plan is the same evaluation
//! at any time ([`crate::Plan::at`]), the integral variables continued from the sample before by
//! the same rule.
//!
//! # The RPY chart between samples
//! θ(t) = θ_I + Δθ s(t) with s increasing from 0 to 1, so θ passes every value between θ_I and
//! θ_F once: cos θ vanishes inside the plan exactly when some π/2 + kπ lies strictly between them,
//! at the time where θ(t) equals it (found once, by bisection on θ(t);
//! `singular::monotone_chart_crossing`). Such a plan is refused with [`crate::Error::SingularSet`] naming
//! `cos θ` and that time, whatever the sample grid; otherwise |cos θ| is smallest at an end, which
//! validation keeps inside the chart.
//!
//! # Columns and the hand
//! The columns are [`ThreePlanesColumns`] (docs/output-contract.md): the planner writes its rows
//! through them, and the verification and the pictures read any table through them. The hand file
//! ([`SphereThreePlanesHand`]) is resolved once ([`SphereThreePlanesHand::resolve`]) into
//! [`ResolvedSphereThreePlanes`], which the planner and the checks use.

use crate::hand::{finite, in_range, Angle, Hand, Motion, COORDINATE_RANGE, LENGTH_RANGE};
use crate::interpolation::{rate_along_profile, sample_times, RestToRestProfile};
use crate::jet::Jet;
use crate::plan::{Plan, Structure, Table};
use crate::quadrature::{self, HermiteSample};
use crate::rotations::{self, angular_velocity};
use crate::schema::{derivative, put, vector, Column, Layout, Schema};
use crate::singular;
use crate::structures::sphere_plane::{
    check_monotone_chart, check_pitch, continue_quadrature, last_sample_at_or_before,
    reintegration_checks, Sphere,
};
use crate::verification::sampled::{LocalTimes, Signal};
use crate::verification::{self, spatial_material_velocity, Check, Report, Residual, Standard};
use crate::Result;
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Hand description of the sphere between three planes (`structure = "sphere_three_planes"`), as
/// the hand file writes it; see `docs/hand-format.md`. [`SphereThreePlanesHand::resolve`] checks
/// it and gives the values the planner uses.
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

/// $(x_o, y_o, z_o, \varphi, \theta, \psi)$ of a pose, m and rad.
fn pose(x: [f64; 3], [phi, theta, psi]: [Angle; 3]) -> [f64; 6] {
    [x[0], x[1], x[2], phi.0, theta.0, psi.0]
}

/// Names of the pose fields (and columns) in the order of [`ResolvedSphereThreePlanes::start`].
const POSE_FIELDS: [&str; 6] = ["x_o", "y_o", "z_o", "phi", "theta", "psi"];
/// Names of the contact coordinates in the order of [`ResolvedSphereThreePlanes::contacts`].
const CONTACT_FIELDS: [&str; 6] = ["y_c1", "z_c1", "x_c2", "z_c2", "x_c3", "y_c3"];

/// A hand description of the sphere between three planes, checked, with every value the planner
/// and the checks use ([`SphereThreePlanesHand::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSphereThreePlanes {
    /// Timing.
    pub motion: Motion,
    /// Radius R of the sphere, m.
    pub radius: f64,
    /// Initial pose $(x_o, y_o, z_o, \varphi, \theta, \psi)$, m and rad (a steady state).
    pub start: [f64; 6],
    /// Final pose, as `start`.
    pub goal: [f64; 6],
    /// Initial contact points $(y_{C1}, z_{C1}, x_{C2}, z_{C2}, x_{C3}, y_{C3})$ in the planes'
    /// frames, m.
    pub contacts: [f64; 6],
}

impl SphereThreePlanesHand {
    /// Checks every value and gives the resolved description.
    ///
    /// # Errors
    /// [`crate::Error::InvalidField`] naming the first field out of its range: timing, radius, a
    /// coordinate that is not finite or too large, a pitch outside the RPY chart.
    pub fn resolve(&self) -> Result<ResolvedSphereThreePlanes> {
        let motion = self.motion.resolve("motion")?;
        let (_, names) = ThreePlanesColumns::declare(&())?;
        self.motion.check_memory("motion", names.len())?;
        let radius = self.object.radius;
        crate::hand::positive("object.radius", radius)?;
        in_range("object.radius", radius, &LENGTH_RANGE)?;
        let (s, g) = (&self.start, &self.goal);
        let start = pose([s.x_o, s.y_o, s.z_o], [s.phi, s.theta, s.psi]);
        let goal = pose([g.x_o, g.y_o, g.z_o], [g.phi, g.theta, g.psi]);
        let contacts = [s.y_c1, s.z_c1, s.x_c2, s.z_c2, s.x_c3, s.y_c3];
        let fields = [
            ("start", &POSE_FIELDS[..], &start[..]),
            ("start", &CONTACT_FIELDS[..], &contacts[..]),
            ("goal", &POSE_FIELDS[..], &goal[..]),
        ];
        for (part, names, values) in fields {
            for (name, value) in names.iter().zip(values) {
                finite(format_args!("{part}.{name}"), *value)?;
            }
        }
        // the positions and contact coordinates (the angles are bounded when they are read)
        let positions = [
            ("start", &POSE_FIELDS[..3], &start[..3]),
            ("start", &CONTACT_FIELDS[..], &contacts[..]),
            ("goal", &POSE_FIELDS[..3], &goal[..3]),
        ];
        for (part, names, values) in positions {
            for (name, value) in names.iter().zip(values) {
                in_range(format_args!("{part}.{name}"), *value, &COORDINATE_RANGE)?;
            }
        }
        check_pitch("start.theta", start[4])?;
        check_pitch("goal.theta", goal[4])?;
        Ok(ResolvedSphereThreePlanes {
            motion,
            radius,
            start,
            goal,
            contacts,
        })
    }

    /// Checks every value ([`SphereThreePlanesHand::resolve`]).
    ///
    /// # Errors
    /// As [`SphereThreePlanesHand::resolve`].
    pub fn validate(&self) -> Result<()> {
        self.resolve().map(|_| ())
    }
}

impl ResolvedSphereThreePlanes {
    /// The hand description with every value written out (what `plan.json` holds); its
    /// [`SphereThreePlanesHand::resolve`] gives back `self`.
    pub fn description(&self) -> SphereThreePlanesHand {
        let ([x, y, z, phi, theta, psi], g) = (self.start, self.goal);
        let [y_c1, z_c1, x_c2, z_c2, x_c3, y_c3] = self.contacts;
        SphereThreePlanesHand {
            motion: self.motion.clone(),
            object: Sphere {
                radius: self.radius,
            },
            start: ThreePlanesStart {
                x_o: x,
                y_o: y,
                z_o: z,
                phi: Angle(phi),
                theta: Angle(theta),
                psi: Angle(psi),
                y_c1,
                z_c1,
                x_c2,
                z_c2,
                x_c3,
                y_c3,
            },
            goal: SpherePose {
                x_o: g[0],
                y_o: g[1],
                z_o: g[2],
                phi: Angle(g[3]),
                theta: Angle(g[4]),
                psi: Angle(g[5]),
            },
        }
    }
}

/// The columns of a plan of the sphere between three planes (docs/output-contract.md), in the
/// order of `trajectory.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreePlanesColumns {
    /// `t`, s.
    pub t: Column,
    /// `x_o y_o z_o`: the centre $p_o$, m.
    pub centre: [Column; 3],
    /// `phi theta psi`, rad.
    pub angles: [Column; 3],
    /// `x_o_dot y_o_dot z_o_dot`, m/s.
    pub velocity: [Column; 3],
    /// `phi_dot theta_dot psi_dot`, rad/s.
    pub rates: [Column; 3],
    /// `u1 u2 u3`, rad/s.
    pub inputs: [Column; 3],
    /// `y_c1 z_c1 x_c2 z_c2 x_c3 y_c3`: contact points in the planes' frames, m.
    pub contacts: [Column; 6],
    /// `x_di y_di z_di` of plane i = 1, 2, 3: the planes' positions, m.
    pub planes: [[Column; 3]; 3],
    /// `x_di_dot y_di_dot z_di_dot`: the planes' velocities, m/s.
    pub plane_velocities: [[Column; 3]; 3],
    /// `omega_x omega_y omega_z`, rad/s: written by the planner, not checked (a reader without them
    /// gets `None`).
    pub omega: Option<[Column; 3]>,
}

impl Schema for ThreePlanesColumns {
    type Shape = ();

    fn layout<L: Layout>(layout: &mut L, _: &()) -> Result<Self> {
        let t = layout.required("t")?;
        let p = layout.all(POSE_FIELDS)?;
        let v = layout.all(POSE_FIELDS.map(|name| derivative(name, 1)))?;
        let inputs = layout.all(["u1", "u2", "u3"])?;
        let contacts = layout.all(CONTACT_FIELDS)?;
        let plane = |i: usize, order: usize| {
            ["x", "y", "z"].map(|a| derivative(&format!("{a}_d{i}"), order))
        };
        let planes = [
            layout.all(plane(1, 0))?,
            layout.all(plane(2, 0))?,
            layout.all(plane(3, 0))?,
        ];
        let plane_velocities = [
            layout.all(plane(1, 1))?,
            layout.all(plane(2, 1))?,
            layout.all(plane(3, 1))?,
        ];
        Ok(ThreePlanesColumns {
            t,
            centre: [p[0], p[1], p[2]],
            angles: [p[3], p[4], p[5]],
            velocity: [v[0], v[1], v[2]],
            rates: [v[3], v[4], v[5]],
            inputs,
            contacts,
            planes,
            plane_velocities,
            omega: layout.all_derived(["omega_x", "omega_y", "omega_z"])?,
        })
    }
}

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
    resolved: ResolvedSphereThreePlanes,
    columns: ThreePlanesColumns,
    names: Arc<[String]>,
    /// $x_o, y_o, z_o$ (70).
    centre: RestToRestProfile<3>,
    /// $\varphi, \theta, \psi$ (70), with the same profile as the centre (the same κ and
    /// interval): it is evaluated once per time for both.
    angles: RestToRestProfile<3>,
    /// Where θ(t) passes π/2 + kπ, and the value passed (module documentation).
    chart_crossing: Option<(f64, f64)>,
}

impl SphereThreePlanes {
    /// Builds the structure from a hand description ([`SphereThreePlanesHand::resolve`]).
    ///
    /// # Errors
    /// As [`SphereThreePlanesHand::resolve`].
    pub fn new(hand: &SphereThreePlanesHand) -> Result<Self> {
        let resolved = hand.resolve()?;
        let m = &resolved.motion;
        let (from, to) = (resolved.start, resolved.goal);
        // the three components of the pose from `first` on
        let part = |first: usize| -> Result<RestToRestProfile<3>> {
            let [from, to] = [&from, &to].map(|x| [x[first], x[first + 1], x[first + 2]]);
            RestToRestProfile::new(m.start_time, m.duration, from, to, m.kappa)
        };
        let (centre, angles) = (part(0)?, part(3)?);
        // `sample` evaluates the angles' profile for both
        debug_assert_eq!(centre.profile(), angles.profile());
        let chart_crossing = singular::monotone_chart_crossing(
            |t| angles.derivatives::<1>(t)[1][0],
            (m.start_time, from[4]),
            (m.end_time(), to[4]),
        );
        let (columns, names) = ThreePlanesColumns::declare(&())?;
        Ok(SphereThreePlanes {
            resolved,
            columns,
            names,
            centre,
            angles,
            chart_crossing,
        })
    }

    /// The resolved hand description.
    pub fn hand(&self) -> &ResolvedSphereThreePlanes {
        &self.resolved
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
        let radius = self.resolved.radius;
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

    /// Writes the row at t from the kinematics and the integral variables $(y_{C1}, z_{C1},
    /// z_{C2})$: the other contact coordinates by (18) (misprint 1), the planes by (15) (misprint
    /// 8) and their velocities.
    fn write_row(
        &self,
        row: &mut [f64],
        t: f64,
        k: &ThreePlanesKinematics,
        [y_c1, z_c1, z_c2]: [f64; 3],
    ) {
        let (radius, c0, c) = (self.resolved.radius, self.resolved.contacts, &self.columns);
        // (18), misprint 1
        let x_c2 = (y_c1 - c0[0]) + c0[2];
        let x_c3 = -(z_c1 - c0[1]) + c0[4];
        let y_c3 = (z_c2 - c0[3]) + c0[5];
        let (p, v, u) = (k.centre, k.velocity, k.inputs);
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
        row[c.t] = t;
        put(row, c.centre, p.into());
        put(row, c.angles, k.angles.into());
        put(row, c.velocity, v.into());
        put(row, c.rates, k.rates.into());
        put(row, c.inputs, u.into());
        put(row, c.contacts, [y_c1, z_c1, x_c2, z_c2, x_c3, y_c3]);
        for i in 0..3 {
            put(row, c.planes[i], planes[i]);
            put(row, c.plane_velocities[i], plane_velocities[i]);
        }
        if let Some(omega) = c.omega {
            put(row, omega, k.omega.into());
        }
    }
}

impl SphereThreePlanes {
    /// The largest travel of the three angles, rad: the integrand oscillates with them, and the
    /// quadrature is sized by it ([`quadrature::hermite_substeps`]).
    fn travel(&self) -> f64 {
        self.angles
            .travel()
            .iter()
            .fold(0.0_f64, |m, d| m.max(d.abs()))
    }

    /// One row at t: the sample ([`SphereThreePlanes::sample`]), the integral variables that
    /// `integral` gives at t from the integrand at t, the chart at t and since `previous`
    /// ([`check_monotone_chart`]), the row written into `row`.
    #[inline(always)]
    fn row(
        &self,
        t: f64,
        previous: f64,
        row: &mut [f64],
        integral: impl FnOnce(HermiteSample<3>) -> SVector<f64, 3>,
    ) -> Result<()> {
        let sample = self.sample(t);
        let integral = integral(sample.integrand);
        let k = &sample.kinematics;
        let theta = (k.angles[1], sample.cos_theta);
        check_monotone_chart(theta, self.chart_crossing, previous, t)?;
        self.write_row(row, t, k, integral.into());
        Ok(())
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
    /// The rows sample by sample: the chart at the sample and between it and the previous one
    /// (module documentation), the running Hermite quadrature of $y_{C1}, z_{C1}, z_{C2}$, the row.
    ///
    /// # Errors
    /// [`crate::Error::Singular`] at a sample outside the RPY chart; [`crate::Error::SingularSet`] where θ
    /// passes π/2 + kπ between two samples.
    fn plan(&self) -> Result<Plan> {
        let m = &self.resolved.motion;
        let times = sample_times(m.start_time, m.duration, m.samples);
        let c0 = self.resolved.contacts;
        let mut table = Table::with_shared_names(Arc::clone(&self.names), times.len());
        let start = SVector::<f64, 3>::new(c0[0], c0[1], c0[3]);
        let mut integral = quadrature::HermiteIntegral::new(start, times.len(), self.travel());
        let mut previous = f64::NEG_INFINITY;
        for &t in &times {
            self.row(t, previous, table.push_zeroed_row(), |integrand| {
                integral.advance(t, integrand, |t| self.sample(t).integrand)
            })?;
            previous = t;
        }
        let hand = Hand::SphereThreePlanes(self.resolved.description());
        Ok(Plan::new(hand, table))
    }

    /// The row at t as the planner writes a sample at t (the body of its loop), with the
    /// integral variables $(y_{C1}, z_{C1}, z_{C2})$ continued from the last sample $t_k \le t$
    /// of `plan` by the planner's two-point Hermite rule of order six over $[t_k, t]$, with the
    /// planner's number of sub-intervals ([`quadrature::HermiteIntegral`]); the other contact
    /// coordinates (18) and the planes (15) follow from them as in a sample. At $t = t_k$ it is
    /// row k bit for bit; between samples the error is the rule's on a shorter interval
    /// ($h^7 \max|f^{(6)}|/100800$ per sub-interval of length h).
    ///
    /// # Errors
    /// [`crate::Error::Column`] when `plan` does not have this structure's columns or no sample at
    /// or before t; [`crate::Error::Singular`] at a t outside the RPY chart.
    fn row_at(&self, t: f64, plan: &Table) -> Result<Vec<f64>> {
        let c = &self.columns;
        let k = last_sample_at_or_before(plan, &self.names, c.t, t)?;
        let (t_k, from) = (plan.value(k, c.t), plan.row(k));
        let start = SVector::<f64, 3>::new(
            from[c.contacts[0]],
            from[c.contacts[1]],
            from[c.contacts[3]],
        );
        let quadrature = (self.resolved.motion.samples, self.travel());
        let mut row = vec![0.0; self.names.len()];
        self.row(t, t_k, &mut row, |integrand| {
            let from = (t_k, self.sample(t_k).integrand);
            let sample = |t| self.sample(t).integrand;
            continue_quadrature(start, from, (t, integrand), quadrature, sample)
        })?;
        Ok(row)
    }
}

/// Every check of a plan of the sphere between three planes, from its columns and the hand
/// description alone (the planner is not used: a plan read back from disk is checked the same
/// way).
///
/// # Errors
/// The errors of [`SphereThreePlanesHand::resolve`]; [`crate::Error::Column`] for a column the checks
/// need that the table lacks; [`crate::Error::Integration`] when the re-integration fails.
pub fn verify_table(hand: &SphereThreePlanesHand, table: &Table) -> Result<Report> {
    let hand = hand.resolve()?;
    let columns = ThreePlanesColumns::resolve(table.names(), &())?;
    let grid = LocalTimes::of(table)?;
    let mut report = verify_columns(&hand, &columns, table)?;
    let (reintegration, quadrature) = reintegration(&hand, &columns, table, &grid)?;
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
    hand: &ResolvedSphereThreePlanes,
    c: &ThreePlanesColumns,
    table: &Table,
    grid: &LocalTimes,
) -> Result<(Check, Check)> {
    let radius = hand.radius;
    let state: [Column; 9] = std::array::from_fn(|i| {
        if i < 3 {
            c.angles[i]
        } else {
            c.contacts[i - 3]
        }
    });
    let inputs = c.inputs.map(|u| Signal::from_columns(table, u, None, None));
    let e = CONTACT_DIRECTIONS.map(Vector3::from);
    let descriptions = (
        "orientation and the six contact coordinates (relative to R) re-integrated by (65) with \
         misprint 2 and rolling at each plane (DOP853) over each sample interval from the exported \
         state, with the exported inputs interpolated between samples, against the exported state \
         at the interval's end (allowing the interpolation error estimated from two interpolants)",
        "integral variables y_C1, z_C1, z_C2 (Hermite quadrature of R u) against the \
         re-integrated ones, relative to max(R, their largest value) (allowing the interpolation \
         error)",
    );
    reintegration_checks(
        table,
        grid,
        state,
        radius,
        &[3, 4, 6],
        descriptions,
        inputs.each_ref(),
        |u, _, x| {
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
        },
    )
}

/// The checks that read the exported columns only (and the hand description).
fn verify_columns(
    hand: &ResolvedSphereThreePlanes,
    c: &ThreePlanesColumns,
    table: &Table,
) -> Result<Report> {
    let radius = hand.radius;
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
    for k in 0..table.rows() {
        let row = table.row(k);
        let t = row[c.t];
        let p = vector(row, c.centre);
        let v = vector(row, c.velocity);
        let omega = angular_velocity(&vector(row, c.angles), &vector(row, c.rates));
        let contact = c.contacts.map(|column| row[column]);
        let in_plane = [
            Vector3::new(0.0, contact[0], contact[1]),
            Vector3::new(contact[2], 0.0, contact[3]),
            Vector3::new(contact[4], contact[5], 0.0),
        ];
        for i in 0..3 {
            let r = vector(row, c.planes[i]) + in_plane[i] - p;
            geometry.record(
                t,
                (r - radius * Vector3::from(CONTACT_DIRECTIONS[i])).norm(),
            );
            // r is a sum of coordinates as large as these, which f64 holds to ε times their size
            let plane = vector(row, c.planes[i]);
            let magnitude = plane.norm().max(in_plane[i].norm()).max(p.norm());
            geometry.scale_by(
                verification::rounding_floor(magnitude) / verification::GEOMETRY_TOLERANCE,
            );
            let relative =
                spatial_material_velocity(&v, &omega, &r) - vector(row, c.plane_velocities[i]);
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
        input_check.record(t, (vector(row, c.inputs) - expected).norm());
        input_check.scale_by(omega.norm());
    }

    let mut boundary_check = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (pose, initial contact \
         points) and the vanishing rates, inputs and plane velocities of a rest-to-rest plan",
    );
    let value = |(column, value)| (column, value, 1.0);
    let pose = [c.centre, c.angles].concat();
    let mut start: Vec<_> = pose.iter().copied().zip(hand.start).map(value).collect();
    start.extend(c.contacts.into_iter().zip(hand.contacts).map(value));
    let mut goal: Vec<_> = pose.into_iter().zip(hand.goal).map(value).collect();
    if hand.motion.kappa >= 1 {
        let mut rest = [c.velocity, c.rates, c.inputs].concat();
        rest.extend(c.plane_velocities.concat());
        rest.extend(c.omega.into_iter().flatten());
        start.extend(rest.iter().map(|&column| (column, 0.0, 1.0)));
        goal.extend(rest.iter().map(|&column| (column, 0.0, 1.0)));
    }
    verification::boundary_columns(table, c.t, 0, &start, &mut boundary_check);
    verification::boundary_columns(table, c.t, table.rows() - 1, &goal, &mut boundary_check);

    let checks = vec![
        rolling.finish(),
        normal.finish(),
        geometry.finish(),
        input_check.finish(),
        boundary_check.finish(),
        verification::derivative_consistency(table),
    ];
    Ok(Report::new(
        "sphere_three_planes",
        table.rows(),
        checks,
        Vec::new(),
    ))
}
