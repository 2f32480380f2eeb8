//! The planar two-finger hand holding a disc: Examples 3 and 5, Proposition 2 and Section 4.1 of
//! seed 003.
//!
//! # The structure
//! A disc of radius $R$, mass $m$ and inertia $\Theta$ moves in the xz-plane (z up); its pose is the
//! centre $p_o = (x_o, z_o)$ and the angle $\varphi_o$ about +y. Two fingers with two prismatic joints
//! each carry non-rotating circular fingertips of radii $r_i$; by (40) the tip centres are
//! $d_1 = (q_{12}, q_{11})$ and $d_2 = (r_x - q_{22}, q_{21})$, $r_x$ the distance between the finger
//! bases. Each tip touches the disc at one point and rolls on it without slipping.
//!
//! # The holonomic integral of the contact angle (Proposition 1, Example 5)
//! Write the contact point on the disc in object coordinates as $R(\cos\xi_i, \sin\xi_i)$; in the base
//! frame it lies at $p_o + R u_i$ with $u_i = (\cos\alpha_i, \sin\alpha_i)$, $\alpha_i = \xi_i - \varphi_o$
//! (Ω(φ) of docs/output-contract.md), and the tip centre at $d_i = p_o + (R + r_i) u_i$ (the tip is outside the
//! disc, (72) with $\zeta_i = \alpha_i + \pi$). Rolling without slipping equates the velocities of the two
//! material points at the contact. The tip does not rotate, so its material velocity is $\dot d_i$; the
//! disc's is $\dot p_o + \dot\varphi_o (r_z, -r_x) = \dot p_o - R\dot\varphi_o u_i'$ with
//! $u_i' = (-\sin\alpha_i, \cos\alpha_i)$ and $r = R u_i$. Since
//! $\dot d_i = \dot p_o + (R + r_i)\dot\alpha_i u_i'$, rolling reads
//! $(R + r_i)\dot\alpha_i = -R\dot\varphi_o$, i.e.
//! $$\dot\xi_i = \dot\alpha_i + \dot\varphi_o = \frac{r_i}{r_i + R}\dot\varphi_o
//! \quad\Longrightarrow\quad \xi_i(t) = \xi_i(t_I) + \frac{r_i}{r_i + R}\bigl(\varphi_o(t) - \varphi_o(t_I)\bigr),$$
//! the integral of Example 5 (the paper's constant $\xi_{i0}$ absorbs $\varphi_o(t_I)$).
//!
//! # The flat output and the plan (Proposition 2, Section 4.1)
//! $Y = (x_o, z_o, \varphi_o, y_1)$. The pose components are rest-to-rest polynomials (70); the contact
//! angles, contact points, tip centres and joints (40) follow algebraically with their first and second
//! derivatives; the forces are the minimum-norm solution (73)–(74), which fixes
//! $y_1 = \lVert f_1\rVert^2 + \lVert f_2\rVert^2$; the joint torques come from the finger dynamics (42)
//! as corrected in docs/output-contract.md (misprint 4):
//! $\tau_{i1} = (m_{i1} + m_{i2})(\ddot q_{i1} + g) + f_{iz}$, $\tau_{12} = m_{12}\ddot q_{12} + f_{1x}$,
//! $\tau_{22} = m_{22}\ddot q_{22} - f_{2x}$.

use crate::forces;
use crate::hand::{
    finite, in_range, positive, Angle, ForceMethod, Hand, Motion, COORDINATE_RANGE, INERTIA_RANGE,
    LENGTH_RANGE, MASS_RANGE,
};
use crate::interpolation::{rest_to_rest_coefficients, sample_times, Polynomial};
use crate::plan::{Plan, Structure, Table};
use crate::schema::{derivative, Column, Layout, Schema};
use crate::verification::sampled::{reintegrate, LocalTimes, Signal};
use crate::verification::{
    self, planar_material_velocity, planar_newton_euler, ContactForces, Report, Residual, Standard,
    GRAVITY,
};
use crate::{Error, Result};
use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Hand description of the planar disc (`structure = "planar_disc"`); see `docs/hand-format.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarDiscHand {
    /// Timing: duration, samples, κ.
    pub motion: Motion,
    /// The disc.
    pub object: Disc,
    /// The layout of the hand.
    pub hand: PlanarHandLayout,
    /// The two fingers, finger 1 (tip centre $(q_{12}, q_{11})$) first.
    pub fingers: Vec<PlanarFinger>,
    /// Initial configuration (a steady state).
    pub start: PlanarStart,
    /// Final pose of the disc (a steady state).
    pub goal: PlanarPose,
    /// Force distribution (default: minimum norm).
    #[serde(default)]
    pub forces: ForceMethod,
}

/// The disc: the `[object]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disc {
    /// Mass m, kg.
    pub mass: f64,
    /// Radius R, m.
    pub radius: f64,
    /// Moment of inertia Θ about the centre, kg m²; default $m R^2 / 2$ (uniform disc).
    pub inertia: Option<f64>,
}

/// The `[hand]` table of the planar disc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarHandLayout {
    /// $r_x$ of (40), m: horizontal distance from finger 1's base to finger 2's base; finger 2's
    /// horizontal joint $q_{22}$ is measured from its base towards −x.
    pub finger_spacing: f64,
}

/// One finger: the `[[fingers]]` entries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarFinger {
    /// Fingertip radius $r_i$, m.
    pub tip_radius: f64,
    /// Segment masses $(m_{i1}, m_{i2})$, kg: the vertical joint carries both, the horizontal joint
    /// the second segment with the tip.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub segment_masses: [f64; 2],
}

/// A pose of the disc: centre (m) and angle about +y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarPose {
    /// $x_o$, m.
    pub x_o: f64,
    /// $z_o$, m.
    pub z_o: f64,
    /// $\varphi_o$, rad (number or expression such as `"pi/6"`).
    pub phi_o: Angle,
}

/// The initial configuration: the disc's pose and where the fingers touch it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarStart {
    /// $x_o(t_I)$, m.
    pub x_o: f64,
    /// $z_o(t_I)$, m.
    pub z_o: f64,
    /// $\varphi_o(t_I)$, rad.
    pub phi_o: Angle,
    /// Contact angles $(\xi_1, \xi_2)$ on the disc in object coordinates (Example 5): the contact
    /// point is $R(\cos\xi_i, \sin\xi_i)$ in the object frame. Give these or `joints`.
    #[serde(default, deserialize_with = "crate::hand::exact")]
    pub contact_angles: Option<[Angle; 2]>,
    /// Joint coordinates $[[q_{11}, q_{12}], [q_{21}, q_{22}]]$, m. Give these or `contact_angles`;
    /// they must put each tip on the disc's boundary (distance $R + r_i$ from the centre, to 1e-9 m).
    #[serde(default, deserialize_with = "crate::hand::exact")]
    pub joints: Option<[[f64; 2]; 2]>,
}

/// How far from tangency (m, relative to $R + r_i$) a start given by joints may be.
pub const CONTACT_TOLERANCE: f64 = 1e-9;

/// A planar-disc hand with every default resolved ([`PlanarDiscHand::resolve`]): what the
/// planner and the checks use. Plain data with no optional field.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedPlanarDisc {
    /// Timing: duration, samples, κ.
    pub motion: Motion,
    /// Mass m of the disc, kg.
    pub mass: f64,
    /// Radius R of the disc, m.
    pub radius: f64,
    /// Moment of inertia Θ about the centre, kg m² (given, or $m R^2 / 2$).
    pub inertia: f64,
    /// $r_x$ of (40), m: horizontal distance between the finger bases.
    pub finger_spacing: f64,
    /// The two fingers, finger 1 first.
    pub fingers: [PlanarFinger; 2],
    /// Initial pose of the disc.
    pub start: PlanarPose,
    /// Contact angles $\xi_i(t_I)$ in the object frame, rad (given, or from the joints).
    pub start_contact_angles: [f64; 2],
    /// Joints $[[q_{11}, q_{12}], [q_{21}, q_{22}]]$ at $t_I$, m (given, or from the contact angles).
    pub start_joints: [[f64; 2]; 2],
    /// Final pose of the disc.
    pub goal: PlanarPose,
    /// Force distribution, with the friction-cone defaults (weights, reference) filled in.
    pub forces: ForceMethod,
}

impl ResolvedPlanarDisc {
    /// The hand description with every default written out (the content of `plan.json`):
    /// resolving it gives back `self`.
    pub fn description(&self) -> PlanarDiscHand {
        PlanarDiscHand {
            motion: self.motion.clone(),
            object: Disc {
                mass: self.mass,
                radius: self.radius,
                inertia: Some(self.inertia),
            },
            hand: PlanarHandLayout {
                finger_spacing: self.finger_spacing,
            },
            fingers: self.fingers.to_vec(),
            start: PlanarStart {
                x_o: self.start.x_o,
                z_o: self.start.z_o,
                phi_o: self.start.phi_o,
                contact_angles: Some(self.start_contact_angles.map(Angle)),
                joints: Some(self.start_joints),
            },
            goal: self.goal.clone(),
            forces: self.forces.clone(),
        }
    }
}

impl PlanarDiscHand {
    /// Checks every value against the physics and resolves the defaults: the inertia, and the
    /// start as both contact angles and joints. The description itself is not changed, so a hand
    /// edited after loading resolves from its new values.
    ///
    /// # Errors
    /// [`Error::InvalidField`] naming the first field the physics cannot accept.
    pub fn resolve(&self) -> Result<ResolvedPlanarDisc> {
        let motion = self.motion.resolve("motion")?;
        let (_, names) = PlanarDiscColumns::declare(&())?;
        self.motion.check_memory("motion", names.len())?;
        positive("object.mass", self.object.mass)?;
        in_range("object.mass", self.object.mass, &MASS_RANGE)?;
        positive("object.radius", self.object.radius)?;
        in_range("object.radius", self.object.radius, &LENGTH_RANGE)?;
        let inertia = match self.object.inertia {
            Some(inertia) => {
                positive("object.inertia", inertia)?;
                in_range("object.inertia", inertia, &INERTIA_RANGE)?;
                inertia
            }
            None => 0.5 * self.object.mass * self.object.radius.powi(2),
        };
        positive("hand.finger_spacing", self.hand.finger_spacing)?;
        in_range(
            "hand.finger_spacing",
            self.hand.finger_spacing,
            &LENGTH_RANGE,
        )?;
        let mut forces = self.forces.clone();
        if let ForceMethod::FrictionCone(cone) = &mut forces {
            cone.validate("forces", 2, 2)?;
        }
        let fingers: [PlanarFinger; 2] = self.fingers.clone().try_into().map_err(|_| {
            Error::field(
                "fingers",
                format!(
                    "has {} entries; the planar disc structure has exactly two fingers",
                    self.fingers.len()
                ),
            )
        })?;
        for (i, finger) in fingers.iter().enumerate() {
            positive(&format!("fingers[{i}].tip_radius"), finger.tip_radius)?;
            in_range(
                format_args!("fingers[{i}].tip_radius"),
                finger.tip_radius,
                &LENGTH_RANGE,
            )?;
            for (j, m) in finger.segment_masses.iter().enumerate() {
                positive(&format!("fingers[{i}].segment_masses[{j}]"), *m)?;
                in_range(
                    format_args!("fingers[{i}].segment_masses[{j}]"),
                    *m,
                    &MASS_RANGE,
                )?;
            }
        }
        for (field, value) in [
            ("start.x_o", self.start.x_o),
            ("start.z_o", self.start.z_o),
            ("goal.x_o", self.goal.x_o),
            ("goal.z_o", self.goal.z_o),
        ] {
            finite(field, value)?;
            in_range(field, value, &COORDINATE_RANGE)?;
        }
        finite("start.phi_o", self.start.phi_o.radians())?;
        finite("goal.phi_o", self.goal.phi_o.radians())?;
        let from_joints = match self.start.joints {
            Some(joints) => Some(self.contact_angles_from_joints(&joints)?),
            None => None,
        };
        let angles = match (self.start.contact_angles, from_joints) {
            (None, None) => {
                return Err(Error::field(
                    "start",
                    "needs `contact_angles` (ξ1, ξ2 in the object frame) or `joints`",
                ))
            }
            (Some(given), None) => {
                for (i, a) in given.iter().enumerate() {
                    finite(format_args!("start.contact_angles[{i}]"), a.radians())?;
                }
                given.map(Angle::radians)
            }
            (None, Some(derived)) => derived,
            (Some(given), Some(derived)) => {
                for i in 0..2 {
                    let gap = angle_difference(given[i].radians(), derived[i]);
                    if gap.abs() > 1e-9 {
                        return Err(Error::field(
                            format!("start.contact_angles[{i}]"),
                            format!(
                                "is {:.12} rad but `start.joints` put the contact at {:.12} rad; \
                                 give only one of them",
                                given[i].radians(),
                                derived[i]
                            ),
                        ));
                    }
                }
                // the angle as given: the joints agree with it modulo 2π
                given.map(Angle::radians)
            }
        };
        let start = self.configuration(angles);
        for i in 0..2 {
            let tip = start.tip_centres[i];
            if tip.iter().any(|v| !v.is_finite()) {
                return Err(Error::field(
                    format!("start.contact_angles[{i}]"),
                    "gives a non-finite fingertip position",
                ));
            }
        }
        let gap = (start.tip_centres[0] - start.tip_centres[1]).norm();
        let needed = fingers[0].tip_radius + fingers[1].tip_radius;
        if gap < needed {
            return Err(Error::field(
                "start.contact_angles",
                format!(
                    "put the two fingertips {gap:.6} m apart, less than the sum of their radii \
                     {needed:.6} m: the tips overlap"
                ),
            ));
        }
        Ok(ResolvedPlanarDisc {
            motion,
            mass: self.object.mass,
            radius: self.object.radius,
            inertia,
            finger_spacing: self.hand.finger_spacing,
            fingers,
            start: PlanarPose {
                x_o: self.start.x_o,
                z_o: self.start.z_o,
                phi_o: self.start.phi_o,
            },
            start_contact_angles: angles,
            start_joints: start.joints,
            goal: self.goal.clone(),
            forces,
        })
    }

    /// Checks the description ([`PlanarDiscHand::resolve`], result dropped).
    pub fn validate(&self) -> Result<()> {
        self.resolve().map(drop)
    }

    /// The contact angles ξ_i that joints put the tips at, refusing tips inside or off the disc.
    fn contact_angles_from_joints(&self, joints: &[[f64; 2]; 2]) -> Result<[f64; 2]> {
        let centre = Vector2::new(self.start.x_o, self.start.z_o);
        let mut angles = [0.0; 2];
        for i in 0..2 {
            for (j, q) in joints[i].iter().enumerate() {
                finite(format_args!("start.joints[{i}][{j}]"), *q)?;
                in_range(
                    format_args!("start.joints[{i}][{j}]"),
                    *q,
                    &COORDINATE_RANGE,
                )?;
            }
            let tip = tip_centre(i, &joints[i], self.hand.finger_spacing);
            let offset = tip - centre;
            let distance = offset.norm();
            let touching = self.object.radius + self.fingers[i].tip_radius;
            let field = format!("start.joints[{i}]");
            if distance < touching * (1.0 - CONTACT_TOLERANCE) {
                return Err(Error::field(
                    field,
                    format!(
                        "puts finger {}'s tip inside the object: its centre is {distance:.9} m from \
                         the disc's centre, less than R + r = {touching:.9} m",
                        i + 1
                    ),
                ));
            }
            if distance > touching * (1.0 + CONTACT_TOLERANCE) {
                return Err(Error::field(
                    field,
                    format!(
                        "leaves finger {}'s tip off the object: its centre is {distance:.9} m from \
                         the disc's centre, not R + r = {touching:.9} m (give `contact_angles` instead)",
                        i + 1
                    ),
                ));
            }
            angles[i] = offset.y.atan2(offset.x) + self.start.phi_o.radians();
        }
        Ok(angles)
    }

    /// Contact points, tip centres and joints of the start pose with contact angles `xi`.
    fn configuration(&self, xi: [f64; 2]) -> StartConfiguration {
        let centre = Vector2::new(self.start.x_o, self.start.z_o);
        let phi = self.start.phi_o.radians();
        let mut tip_centres = [Vector2::zeros(); 2];
        let mut joints = [[0.0; 2]; 2];
        for i in 0..2 {
            let alpha = xi[i] - phi;
            let u = Vector2::new(alpha.cos(), alpha.sin());
            tip_centres[i] = centre + (self.object.radius + self.fingers[i].tip_radius) * u;
            joints[i] = joints_of_tip(i, &tip_centres[i], self.hand.finger_spacing);
        }
        StartConfiguration {
            tip_centres,
            joints,
        }
    }
}

struct StartConfiguration {
    tip_centres: [Vector2<f64>; 2],
    joints: [[f64; 2]; 2],
}

/// Tip centre of finger `i` (0-based) from its joints $(q_{i1}, q_{i2})$, (40).
fn tip_centre(i: usize, q: &[f64; 2], finger_spacing: f64) -> Vector2<f64> {
    match i {
        0 => Vector2::new(q[1], q[0]),
        _ => Vector2::new(finger_spacing - q[1], q[0]),
    }
}

/// Joints $(q_{i1}, q_{i2})$ of finger `i` (0-based) that put its tip centre at `d`, inverse of (40).
fn joints_of_tip(i: usize, d: &Vector2<f64>, finger_spacing: f64) -> [f64; 2] {
    match i {
        0 => [d.y, d.x],
        _ => [d.y, finger_spacing - d.x],
    }
}

/// Sign of the horizontal joint of finger `i` (0-based) in (40): $\dot d_{ix} = s_i \dot q_{i2}$.
fn horizontal_sign(i: usize) -> f64 {
    if i == 0 {
        1.0
    } else {
        -1.0
    }
}

fn angle_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// The columns of a planar-disc trajectory, in file order (docs/output-contract.md,
/// `planar_disc`). Indices: `[order]` of the time derivative (0, 1, 2), `[finger]` (0 is finger 1),
/// `[joint]` or `[component]` (x, z).
#[derive(Debug, Clone)]
pub struct PlanarDiscColumns {
    /// `t`, s.
    pub t: Column,
    /// `x_o z_o phi_o` and their `_dot`, `_ddot`: `pose[order][component]`.
    pub pose: [[Column; 3]; 3],
    /// `xi_1 xi_2`: contact angles in the object frame.
    pub contact_angles: [Column; 2],
    /// `c{i}_x c{i}_z` (derived): contact points in the base frame.
    pub contact_points: Option<[[Column; 2]; 2]>,
    /// `q{i}_{j}` and their `_dot`, `_ddot`: `joints[order][finger][joint]`.
    pub joints: [[[Column; 2]; 2]; 3],
    /// `f{i}_x f{i}_z`: force of finger i on the disc.
    pub contact_forces: [[Column; 2]; 2],
    /// `tau{i}_{j}`: joint forces.
    pub torques: [[Column; 2]; 2],
    /// `y1` (not checked): the flat output's force component $\lVert f_1\rVert^2 + \lVert f_2\rVert^2$.
    pub force_norm: Option<Column>,
    /// `d{i}_x d{i}_z` (not checked): fingertip centres.
    pub tip_centres: Option<[[Column; 2]; 2]>,
    /// `n{i}_x n{i}_z` (not checked): inward normals of the disc at the contacts.
    pub normals: Option<[[Column; 2]; 2]>,
}

impl Schema for PlanarDiscColumns {
    type Shape = ();

    fn layout<L: Layout>(layout: &mut L, _: &()) -> Result<Self> {
        let t = layout.required("t")?;
        let mut pose = [[t; 3]; 3];
        for (order, slot) in pose.iter_mut().enumerate() {
            *slot = layout.all(["x_o", "z_o", "phi_o"].map(|n| derivative(n, order)))?;
        }
        let contact_angles = layout.all(["xi_1", "xi_2"])?;
        let contact_points = per_finger_derived(layout, "c")?;
        let mut joints = [[[t; 2]; 2]; 3];
        for (order, slot) in joints.iter_mut().enumerate() {
            for (i, finger) in slot.iter_mut().enumerate() {
                *finger =
                    layout.all([1, 2].map(|j| derivative(&format!("q{}_{j}", i + 1), order)))?;
            }
        }
        let contact_forces = [layout.all(["f1_x", "f1_z"])?, layout.all(["f2_x", "f2_z"])?];
        let torques = [
            layout.all(["tau1_1", "tau1_2"])?,
            layout.all(["tau2_1", "tau2_2"])?,
        ];
        Ok(PlanarDiscColumns {
            t,
            pose,
            contact_angles,
            contact_points,
            joints,
            contact_forces,
            torques,
            force_norm: layout.optional("y1")?,
            tip_centres: per_finger_derived(layout, "d")?,
            normals: per_finger_derived(layout, "n")?,
        })
    }
}

/// The derived (or not checked) planar vectors `{prefix}1_x {prefix}1_z {prefix}2_x {prefix}2_z`,
/// present only when all four are.
fn per_finger_derived<L: Layout>(layout: &mut L, prefix: &str) -> Result<Option<[[Column; 2]; 2]>> {
    let first = layout.all_derived([format!("{prefix}1_x"), format!("{prefix}1_z")])?;
    let second = layout.all_derived([format!("{prefix}2_x"), format!("{prefix}2_z")])?;
    Ok(first.zip(second).map(|(a, b)| [a, b]))
}

/// The planar disc structure, ready to plan: its resolved hand and the flat output's polynomials.
#[derive(Debug, Clone)]
pub struct PlanarDisc {
    hand: ResolvedPlanarDisc,
    /// $x_o(t)$, $z_o(t)$, $\varphi_o(t)$, rest-to-rest (70).
    flat_output: [Polynomial; 3],
    /// $(\cos\alpha_i, \sin\alpha_i)$ at $t_I$, $\alpha_i = \xi_i - \varphi_o$.
    start_directions: [Vector2<f64>; 2],
    /// The columns the planner writes.
    columns: PlanarDiscColumns,
    names: Arc<[String]>,
}

/// The force-distribution problem of one sample: the blocks of (73), the inward normals and the
/// wrench.
type SampleForces = forces::SampleProblem<3, 2, 2>;

impl PlanarDisc {
    /// Builds the structure from a hand description (resolved here: [`PlanarDiscHand::resolve`]).
    pub fn new(hand: &PlanarDiscHand) -> Result<Self> {
        let hand = hand.resolve()?;
        let m = &hand.motion;
        let a = rest_to_rest_coefficients(m.kappa)?;
        let poly = |from: f64, to: f64| {
            Polynomial::from_rest_to_rest_coefficients(m.start_time, m.duration, from, to, &a)
        };
        let flat_output = [
            poly(hand.start.x_o, hand.goal.x_o)?,
            poly(hand.start.z_o, hand.goal.z_o)?,
            poly(hand.start.phi_o.radians(), hand.goal.phi_o.radians())?,
        ];
        let phi_start = hand.start.phi_o.radians();
        let start_directions = hand.start_contact_angles.map(|xi| {
            let (s, c) = (xi - phi_start).sin_cos();
            Vector2::new(c, s)
        });
        let (columns, names) = PlanarDiscColumns::declare(&())?;
        Ok(PlanarDisc {
            hand,
            flat_output,
            start_directions,
            columns,
            names,
        })
    }

    /// The resolved hand.
    pub fn hand(&self) -> &ResolvedPlanarDisc {
        &self.hand
    }

    /// The object's pose and its first two derivatives at time t: $(p_o, \dot p_o, \ddot p_o)$ and
    /// $(\varphi_o, \dot\varphi_o, \ddot\varphi_o)$.
    pub fn object_motion(&self, t: f64) -> ([Vector2<f64>; 3], [f64; 3]) {
        let x: [f64; 3] = self.flat_output[0].derivatives(t);
        let z: [f64; 3] = self.flat_output[1].derivatives(t);
        let phi: [f64; 3] = self.flat_output[2].derivatives(t);
        (
            [
                Vector2::new(x[0], z[0]),
                Vector2::new(x[1], z[1]),
                Vector2::new(x[2], z[2]),
            ],
            phi,
        )
    }

    /// The force-distribution problems of the plan (blocks of (73), inward normals, wrenches), one
    /// per sample — what [`forces::distribute`] solves inside [`Structure::plan`].
    pub fn force_samples(&self) -> Result<forces::ForceSamples<3, 2>> {
        let m = &self.hand.motion;
        let mut problems = forces::ForceSamples::with_capacity(2, m.samples);
        let mut row = vec![0.0; self.names.len()];
        for t in sample_times(m.start_time, m.duration, m.samples) {
            problems.push(t, self.kinematics(t, &mut row));
        }
        Ok(problems)
    }

    /// Fills the kinematic columns of a trajectory row at time t (all but the forces, torques and
    /// y1) and returns the sample's force-distribution problem.
    fn kinematics(&self, t: f64, row: &mut [f64]) -> SampleForces {
        let h = &self.hand;
        let c = &self.columns;
        let radius = h.radius;
        let phi_start = h.start.phi_o.radians();
        let ([p, v, a], [phi, phi_dot, phi_ddot]) = self.object_motion(t);
        row[c.t] = t;
        for (order, value) in [[p.x, p.y, phi], [v.x, v.y, phi_dot], [a.x, a.y, phi_ddot]]
            .into_iter()
            .enumerate()
        {
            for (column, value) in c.pose[order].into_iter().zip(value) {
                row[column] = value;
            }
        }

        let mut normals = [Vector2::zeros(); 2];
        let mut blocks = [nalgebra::SMatrix::<f64, 3, 2>::zeros(); 2];
        let mut turn = (f64::NAN, 0.0, 0.0);
        for i in 0..2 {
            let tip_radius = h.fingers[i].tip_radius;
            let ratio = tip_radius / (tip_radius + radius);
            // Example 5: ξ_i = r_i/(r_i + R) (φ_o − φ_o(t_I)) + ξ_i(t_I)
            row[c.contact_angles[i]] = h.start_contact_angles[i] + ratio * (phi - phi_start);
            // α_i = ξ_i − φ_o, the direction of the contact from the centre in the base frame, has
            // turned by (r_i/(r_i + R) − 1)(φ_o − φ_o(t_I)) from its start; fingers with equal tip
            // radii share that turn, and so its sine and cosine
            let alpha_dot = (ratio - 1.0) * phi_dot;
            let alpha_ddot = (ratio - 1.0) * phi_ddot;
            let angle = (ratio - 1.0) * (phi - phi_start);
            if angle != turn.0 {
                let (s, c) = angle.sin_cos();
                turn = (angle, s, c);
            }
            let (_, s_turn, c_turn) = turn;
            let start = self.start_directions[i];
            let u = Vector2::new(
                c_turn * start.x - s_turn * start.y,
                s_turn * start.x + c_turn * start.y,
            );
            let u_prime = Vector2::new(-u.y, u.x);
            let r = radius * u;
            normals[i] = -u;
            let arm = radius + tip_radius;
            let d = p + arm * u;
            let d_dot = v + arm * alpha_dot * u_prime;
            let d_ddot = a + arm * (alpha_ddot * u_prime - alpha_dot * alpha_dot * u);
            let sign = horizontal_sign(i);
            let joints = [
                joints_of_tip(i, &d, h.finger_spacing),
                [d_dot.y, sign * d_dot.x],
                [d_ddot.y, sign * d_ddot.x],
            ];
            for (order, values) in joints.into_iter().enumerate() {
                row[c.joints[order][i][0]] = values[0];
                row[c.joints[order][i][1]] = values[1];
            }
            for (columns, vector) in [
                (c.contact_points, p + r),
                (c.tip_centres, d),
                (c.normals, normals[i]),
            ] {
                if let Some(columns) = columns {
                    row[columns[i][0]] = vector.x;
                    row[columns[i][1]] = vector.y;
                }
            }
            blocks[i] = forces::planar_block(&r);
        }
        // (73): B f = (m ẍ_o, m (z̈_o + g), Θ φ̈_o); the forces are distributed for all samples at
        // once (forces::distribute), then `dynamics` fills the force, torque and y1 columns.
        let wrench =
            SVector::<f64, 3>::new(h.mass * a.x, h.mass * (a.y + GRAVITY), h.inertia * phi_ddot);
        SampleForces {
            blocks,
            normals,
            wrench,
        }
    }

    /// Fills the force, torque and y1 columns of a row whose kinematics are computed: the joint
    /// torques from the finger dynamics (42) as corrected in docs/output-contract.md (misprint 4).
    fn dynamics(&self, row: &mut [f64], f: &[SVector<f64, 2>]) {
        let c = &self.columns;
        for i in 0..2 {
            let [m1, m2] = self.hand.fingers[i].segment_masses;
            let q_ddot = c.joints[2][i].map(|column| row[column]);
            row[c.contact_forces[i][0]] = f[i].x;
            row[c.contact_forces[i][1]] = f[i].y;
            row[c.torques[i][0]] = (m1 + m2) * (q_ddot[0] + GRAVITY) + f[i].y;
            row[c.torques[i][1]] = m2 * q_ddot[1] + horizontal_sign(i) * f[i].x;
        }
        if let Some(column) = c.force_norm {
            row[column] = f[0].norm_squared() + f[1].norm_squared();
        }
    }
}

impl Structure for PlanarDisc {
    fn plan(&self) -> Result<Plan> {
        let m = &self.hand.motion;
        let mut table = Table::with_shared_names(Arc::clone(&self.names), m.samples);
        let counts = match &self.hand.forces {
            // minimum norm: forces and torques inside the sample loop, nothing stored
            ForceMethod::MinNorm {} => {
                for t in sample_times(m.start_time, m.duration, m.samples) {
                    let row = table.push_zeroed_row();
                    let problem = self.kinematics(t, row);
                    let mut f = [SVector::<f64, 2>::zeros(); 2];
                    forces::min_norm(&problem.blocks, &problem.wrench, &mut f).ok_or_else(
                        || Error::Singular {
                            time: t,
                            reason: "the two contacts coincide: B Bᵀ of (73) is singular".into(),
                        },
                    )?;
                    self.dynamics(row, &f);
                }
                forces::SolverCounts {
                    method: "min_norm".into(),
                    solved: m.samples,
                    ..Default::default()
                }
            }
            // friction cones: the kinematics first, then every sample's cone program at once
            method => {
                let mut problems = forces::ForceSamples::with_capacity(2, m.samples);
                for t in sample_times(m.start_time, m.duration, m.samples) {
                    problems.push(t, self.kinematics(t, table.push_zeroed_row()));
                }
                let (contact_forces, counts) = forces::distribute_plan(method, &problems)?;
                for (k, f) in contact_forces.chunks_exact(2).enumerate() {
                    self.dynamics(table.row_mut(k), f);
                }
                counts
            }
        };
        Ok(Plan::new(Hand::PlanarDisc(self.hand.description()), table).with_force_solver(counts))
    }

    /// The row at `t`: the planar disc has no integral variable (the contact angles are the
    /// holonomic integral of Example 5), so the row is computed as a sample is, with its forces
    /// distributed at `t` alone (minimum norm, or one friction-cone program).
    fn row_at(&self, t: f64, _: &Table) -> Result<Vec<f64>> {
        let mut row = vec![0.0; self.names.len()];
        let problem = self.kinematics(t, &mut row);
        let mut f = [SVector::<f64, 2>::zeros(); 2];
        match &self.hand.forces {
            ForceMethod::MinNorm {} => {
                forces::min_norm(&problem.blocks, &problem.wrench, &mut f).ok_or_else(|| {
                    Error::Singular {
                        time: t,
                        reason: "the two contacts coincide: B Bᵀ of (73) is singular".into(),
                    }
                })?;
            }
            method => {
                let mut problems = forces::ForceSamples::with_capacity(2, 1);
                problems.push(t, problem);
                let (contact_forces, _) = forces::distribute(method, &problems)?;
                f.copy_from_slice(&contact_forces);
            }
        }
        self.dynamics(&mut row, &f);
        Ok(row)
    }
}

/// Every check of a planar-disc plan, from its columns and the hand description alone (the
/// planner is not used: a plan read back from disk is checked the same way).
///
/// # Errors
/// [`Error::Column`] for a column the checks need that the table lacks; [`Error::Integration`]
/// when the re-integration fails.
pub fn verify_table(hand: &PlanarDiscHand, table: &Table) -> Result<Report> {
    let hand = hand.resolve()?;
    let columns = PlanarDiscColumns::resolve(table.names(), &())?;
    let grid = LocalTimes::of(table)?;
    let mut report = verify_planar_disc(&hand, &columns, table)?;
    report.push(reintegration(&hand, &columns, table, &grid)?);
    Ok(report)
}

/// Re-integrates the rolling kinematics with the *exported* object motion as input (interpolated
/// between samples from its values, rates and accelerations, [`crate::verification::sampled`])
/// and compares the fingertip centres with those of the exported joints.
///
/// The ODE is the rolling constraint itself, written for the tip centre: the tip translates, so
/// its velocity is that of its material point at the contact, which equals the disc's there,
/// $$\dot d_i = \dot p_o + \dot\varphi_o\,(r_{iz}, -r_{ix}),\qquad
/// r_i = R\,\frac{d_i - p_o}{\lVert d_i - p_o\rVert},$$
/// integrated by the adaptive Runge–Kutta method of [`crate::integrate`] over every sample interval
/// from the exported tip centres. Nothing of the contact-angle integral of Example 5 is used.
fn reintegration(
    hand: &ResolvedPlanarDisc,
    c: &PlanarDiscColumns,
    table: &Table,
    grid: &LocalTimes,
) -> Result<verification::Check> {
    let radius = hand.radius;
    let tip = |i: usize, k: usize| {
        let q = c.joints[0][i].map(|column| table.value(k, column));
        tip_centre(i, &q, hand.finger_spacing)
    };
    let exported: Vec<SVector<f64, 4>> = (0..grid.tau.len())
        .map(|k| {
            let (d1, d2) = (tip(0, k), tip(1, k));
            SVector::<f64, 4>::new(d1.x, d1.y, d2.x, d2.y)
        })
        .collect();
    let motion = [0, 1, 2]
        .map(|j| Signal::from_columns(table, c.pose[0][j], Some(c.pose[1][j]), Some(c.pose[2][j])));
    let integrated = reintegrate(grid, &exported, radius, |interpolant, time, y| {
        let [[x, x_dot], [z, z_dot], [_, phi_dot]] =
            Signal::at_all(motion.each_ref(), grid, interpolant, time);
        let (p, v) = (Vector2::new(x, z), Vector2::new(x_dot, z_dot));
        let mut dy = SVector::<f64, 4>::zeros();
        for i in 0..2 {
            let d = Vector2::new(y[2 * i], y[2 * i + 1]);
            let offset = d - p;
            let r = radius * offset / offset.norm();
            let velocity = planar_material_velocity(&v, phi_dot, &r);
            dy[2 * i] = velocity.x;
            dy[2 * i + 1] = velocity.y;
        }
        dy
    })?;
    let mut residual = Residual::standard(
        Standard::Reintegration,
        "fingertip centres re-integrated from the rolling constraint (DOP853) over each sample \
         interval from the exported joints, with the exported object motion interpolated between \
         samples, against those of the exported joints at the interval's end, relative to R \
         (allowing the interpolation error estimated from two interpolants)",
    );
    residual.scale_by(radius);
    for (k, (state, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
        let t = grid.start + grid.tau[k];
        for i in 0..2 {
            let planned = tip(i, k);
            let integrated = Vector2::new(state[2 * i], state[2 * i + 1]);
            let allowance = Vector2::new(spread[2 * i], spread[2 * i + 1]).norm();
            residual.record_allowed(
                t,
                (planned - integrated).norm(),
                allowance,
                ["finger 1 (q1_1, q1_2)", "finger 2 (q2_1, q2_2)"][i],
            );
        }
        // the defects summed over the plan: a drift too small to see on one interval
        let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
        for i in 0..2 {
            residual.record_allowed(
                t,
                Vector2::new(drift[2 * i], drift[2 * i + 1]).norm(),
                Vector2::new(allowance[2 * i], allowance[2 * i + 1]).norm(),
                ["finger 1 (q1_1, q1_2)", "finger 2 (q2_1, q2_2)"][i],
            );
        }
    }
    Ok(residual.finish())
}

/// The planar disc's checks, computed from the exported columns alone (and the hand description).
///
/// The contact points `c{i}_x c{i}_z` are derived columns: where the table lacks them they are
/// recomputed from the object pose and the contact angles, $c_i = p_o + R\,(\cos(\xi_i - \varphi_o),
/// \sin(\xi_i - \varphi_o))$, and the checks run on those.
fn verify_planar_disc(
    hand: &ResolvedPlanarDisc,
    c: &PlanarDiscColumns,
    table: &Table,
) -> Result<Report> {
    let radius = hand.radius;
    let times = table.values(c.t);
    let [[x, z, phi], [x_dot, z_dot, phi_dot], [x_ddot, z_ddot, phi_ddot]] =
        c.pose.map(|order| order.map(|column| table.values(column)));
    let [q, q_dot, q_ddot] = c
        .joints
        .map(|order| order.map(|finger| finger.map(|column| table.values(column))));
    let tau = c
        .torques
        .map(|finger| finger.map(|column| table.values(column)));
    let contact_angle = c.contact_angles.map(|column| table.values(column));
    let contact = match c.contact_points {
        Some(points) => points.map(|finger| finger.map(|column| table.values(column))),
        None => [0, 1].map(|i| {
            let at = |k: usize| {
                let alpha = contact_angle[i][k] - phi[k];
                [x[k] + radius * alpha.cos(), z[k] + radius * alpha.sin()]
            };
            [
                (0..times.len()).map(|k| at(k)[0]).collect(),
                (0..times.len()).map(|k| at(k)[1]).collect(),
            ]
        }),
    };
    let force = c
        .contact_forces
        .map(|finger| finger.map(|column| table.values(column)));

    let (mass, inertia, spacing) = (hand.mass, hand.inertia, hand.finger_spacing);

    let mut force_balance = Residual::standard(
        Standard::NewtonEulerForce,
        "|m p̈_o + m g e_z − Σ f_i| with the exported forces, relative to the largest force",
    );
    let mut moment_balance = Residual::standard(
        Standard::NewtonEulerMoment,
        "|Θ φ̈_o − Σ (r_iz f_ix − r_ix f_iz)|, relative to R times the largest force",
    );
    let mut rolling = Residual::standard(
        Standard::RollingTangential,
        "tangential velocity of the fingertip's material point (from q̇ through (40)) relative to \
         the disc's (ṗ_o + φ̇_o (r_z, −r_x)), relative to the largest material speed of the disc",
    );
    let mut separation = Residual::standard(
        Standard::ContactNormalVelocity,
        "normal component of the same relative velocity (the contact neither opens nor penetrates)",
    );
    let mut geometry = Residual::standard(
        Standard::ContactGeometry,
        "| |c_i − p_o| − R |, | |c_i − d_i| − r_i |, the tangency of the two circles at c_i and \
         the agreement of ξ_i with c_i, relative to R (at least the rounding of the coordinates, \
         16 ε max(|p_o|, |c_i|, |d_i|, |q_i|, r_x, r_i), over the tolerance)",
    );
    let mut torques = Residual::standard(
        Standard::JointTorques,
        "exported torques against the finger dynamics of docs/output-contract.md (misprint 4), relative to \
         the largest torque",
    );
    let mut power = Residual::new(
        "finger_power",
        "power balance of each finger, Σ τ_ij q̇_ij − dE_i/dt − f_i · ḋ_i, relative to the largest \
         power term",
        verification::DYNAMICS_TOLERANCE,
    );
    let mut summaries = [ContactForces::new(1), ContactForces::new(2)];
    let mut constraints = verification::ForceConstraints::new(&hand.forces);

    for k in 0..times.len() {
        let t = times[k];
        let p = Vector2::new(x[k], z[k]);
        let v = Vector2::new(x_dot[k], z_dot[k]);
        let a = Vector2::new(x_ddot[k], z_ddot[k]);
        let mut contacts = [(Vector2::zeros(), Vector2::zeros()); 2];
        force_balance.scale_by(mass * GRAVITY);
        for i in 0..2 {
            let c = Vector2::new(contact[i][0][k], contact[i][1][k]);
            let f = Vector2::new(force[i][0][k], force[i][1][k]);
            let r = c - p;
            contacts[i] = (r, f);
            force_balance.scale_by(f.norm());
            moment_balance.scale_by(radius * f.norm().max(mass * GRAVITY));

            // fingertip: centre from the joints (40); it translates only
            let qi = [q[i][0][k], q[i][1][k]];
            let d = tip_centre(i, &qi, spacing);
            let d_dot = Vector2::new(horizontal_sign(i) * q_dot[i][1][k], q_dot[i][0][k]);
            let disc_point = planar_material_velocity(&v, phi_dot[k], &r);
            let relative = d_dot - disc_point;
            let inward = -r / r.norm();
            let tangent = Vector2::new(-inward.y, inward.x);
            rolling.record(t, relative.dot(&tangent));
            separation.record(t, relative.dot(&inward));
            rolling.scale_by(v.norm() + phi_dot[k].abs() * radius);
            separation.scale_by(v.norm() + phi_dot[k].abs() * radius);

            let tip_radius = hand.fingers[i].tip_radius;
            let to_tip = d - c;
            geometry.record(t, r.norm() - radius);
            // the exported contact angle names the exported contact point: r = R Ω(φ_o)(cos ξ, sin ξ)
            let alpha = contact_angle[i][k] - phi[k];
            geometry.record(
                t,
                (r - radius * Vector2::new(alpha.cos(), alpha.sin())).norm(),
            );
            geometry.record(t, to_tip.norm() - tip_radius);
            // tangency: the tip centre lies on the outward normal through c_i
            geometry.record(t, r.perp(&to_tip) / r.norm());
            if to_tip.dot(&r) <= 0.0 {
                geometry.record(t, f64::INFINITY);
            }
            geometry.scale_by(radius);
            // the residuals are differences of coordinates as large as the disc's centre, the
            // contact point, the tip centre and the joints it comes from (40), which f64 holds
            // to ε times their size
            let magnitude = p
                .norm()
                .max(c.norm())
                .max(d.norm())
                .max(qi[0].abs().max(qi[1].abs()))
                .max(spacing)
                .max(tip_radius);
            geometry.scale_by(
                verification::rounding_floor(magnitude) / verification::GEOMETRY_TOLERANCE,
            );

            summaries[i].record(t, f.dot(&inward), f.dot(&tangent));
            constraints.record(t, f.dot(&inward), f.dot(&tangent));

            let [m1, m2] = hand.fingers[i].segment_masses;
            let expected = [
                (m1 + m2) * (q_ddot[i][0][k] + GRAVITY) + f.y,
                m2 * q_ddot[i][1][k] + horizontal_sign(i) * f.x,
            ];
            for j in 0..2 {
                torques.record(t, tau[i][j][k] - expected[j]);
                torques.scale_by(tau[i][j][k]);
            }
            let actuator = tau[i][0][k] * q_dot[i][0][k] + tau[i][1][k] * q_dot[i][1][k];
            let energy_rate = (m1 + m2) * q_dot[i][0][k] * (q_ddot[i][0][k] + GRAVITY)
                + m2 * q_dot[i][1][k] * q_ddot[i][1][k];
            let delivered = f.dot(&d_dot);
            power.record(t, actuator - energy_rate - delivered);
            power.scale_by(
                (tau[i][0][k] * q_dot[i][0][k]).abs()
                    + (tau[i][1][k] * q_dot[i][1][k]).abs()
                    + energy_rate.abs()
                    + delivered.abs(),
            );
        }
        let (force_residual, moment_residual) =
            planar_newton_euler(mass, inertia, &a, phi_ddot[k], &contacts);
        force_balance.record(t, force_residual);
        moment_balance.record(t, moment_residual);
    }

    let mut boundary = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file, and the vanishing \
         velocities and accelerations of a rest-to-rest plan",
    );
    let start = &hand.start;
    let pose = c.pose[0];
    let mut expected_start = vec![
        (pose[0], start.x_o, 1.0),
        (pose[1], start.z_o, 1.0),
        (pose[2], start.phi_o.radians(), 1.0),
    ];
    expected_start.extend(
        c.contact_angles
            .into_iter()
            .zip(hand.start_contact_angles)
            .map(|(c, v)| (c, v, 1.0)),
    );
    for i in 0..2 {
        expected_start.extend(
            c.joints[0][i]
                .into_iter()
                .zip(hand.start_joints[i])
                .map(|(c, v)| (c, v, 1.0)),
        );
    }
    let goal = &hand.goal;
    let mut expected_goal = vec![
        (pose[0], goal.x_o, 1.0),
        (pose[1], goal.z_o, 1.0),
        (pose[2], goal.phi_o.radians(), 1.0),
    ];
    let rest = verification::rest_columns(table, hand.motion.kappa);
    expected_start.extend(rest.iter().copied());
    expected_goal.extend(rest.iter().copied());
    verification::boundary_columns(table, c.t, 0, &expected_start, &mut boundary);
    verification::boundary_columns(table, c.t, table.rows() - 1, &expected_goal, &mut boundary);

    let mut checks = vec![
        force_balance.finish(),
        moment_balance.finish(),
        rolling.finish(),
        separation.finish(),
        geometry.finish(),
        torques.finish(),
        power.finish(),
        boundary.finish(),
        verification::derivative_consistency(table),
    ];
    checks.extend(constraints.finish());
    Ok(Report::new(
        "planar_disc",
        times.len(),
        checks,
        summaries.to_vec(),
    ))
}
