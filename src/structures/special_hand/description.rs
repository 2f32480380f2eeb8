//! The special hand's description: what a user writes (the serde types, `Option` = "not given, use
//! the default"; flathand never changes them), and the resolved hand that the planner and the
//! checks use ([`SpecialHand::resolve`]), with every default computed from the current values.

use super::columns::SpecialHandColumns;
use super::surface::{Sphere, Surface};
use crate::hand::{
    finite, in_range, non_negative, positive, Angle, ForceMethod, Motion, Range, COORDINATE_RANGE,
    INERTIA_RANGE, LENGTH_RANGE, MASS_RANGE, MAX_FINGERS, NON_NEGATIVE_INERTIA_RANGE,
    NON_NEGATIVE_MASS_RANGE,
};
use crate::rotations::rpy_matrix;
use crate::{Error, Result};
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Hand description of the special-morphology hand (`structure = "special_hand"`); see
/// `docs/hand-format.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecialHand {
    /// Timing: duration, samples, κ.
    pub motion: Motion,
    /// The spherical object.
    pub object: SphereObject,
    /// The fingers (at least two), finger 1 first.
    pub fingers: Vec<SpecialFinger>,
    /// Initial configuration (a steady state).
    pub start: SpecialStart,
    /// Final configuration (a steady state).
    pub goal: SpecialPose,
    /// Force distribution (default: minimum norm).
    #[serde(default)]
    pub forces: ForceMethod,
}

/// The object: the `[object]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereObject {
    /// Mass m, kg.
    pub mass: f64,
    /// Radius R, m.
    pub radius: f64,
    /// Principal moments of inertia about the object frame's axes through the centre, kg m²;
    /// default $(2/5) m R^2$ each (a uniform ball, docs/output-contract.md).
    #[serde(default, deserialize_with = "crate::hand::exact")]
    pub inertia: Option<[f64; 3]>,
}

/// One finger: the `[[fingers]]` entries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecialFinger {
    /// $(d_{xi}, d_{yi}, d_{zi})$ of (44), m: the tip centre is base + $(q_{i3}, q_{i2}, q_{i1})$.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub base: [f64; 3],
    /// Fingertip radius r, m.
    pub tip_radius: f64,
    /// Masses of the three gantry segments, kg: segment 1 moves along z with joint 1, segment 2
    /// along z and y, segment 3 along z, y and x (it holds the rollers and the tip).
    #[serde(deserialize_with = "crate::hand::exact")]
    pub segment_masses: [f64; 3],
    /// Mass of the spherical tip, kg (carried by all three prismatic joints).
    pub tip_mass: f64,
    /// Moment of inertia of the tip about any axis through its centre, kg m²; default
    /// $(2/5)\,m_{\mathrm{tip}} r^2$ (a uniform ball).
    pub tip_inertia: Option<f64>,
    /// The roller axes $[a_i, b_i]$ in $K_b$ (normalised on reading; they must be orthogonal);
    /// default $[e_x, e_y]$.
    #[serde(default, deserialize_with = "crate::hand::exact")]
    pub roller_axes: Option<[[f64; 3]; 2]>,
}

/// A pose of the object and the contact coordinates on it: the `[goal]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecialPose {
    /// Centre $(x_o, y_o, z_o)$, m.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub position: [f64; 3],
    /// RPY angles $(\varphi, \theta, \psi)$ of (79), rad.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub orientation: [Angle; 3],
    /// Polar contact coordinates $(\sigma_{i1}, \sigma_{i2})$ of (77), one pair per finger, rad.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub contacts: Vec<[Angle; 2]>,
}

/// The initial configuration: the `[start]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecialStart {
    /// Centre $(x_o, y_o, z_o)$, m.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub position: [f64; 3],
    /// RPY angles $(\varphi, \theta, \psi)$, rad.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub orientation: [Angle; 3],
    /// Polar contact coordinates $(\sigma_{i1}, \sigma_{i2})$ of (77), one pair per finger, rad.
    #[serde(deserialize_with = "crate::hand::exact")]
    pub contacts: Vec<[Angle; 2]>,
    /// Initial roller angles $(q_{i4}, q_{i5})$, one pair per finger, rad; default 0.
    #[serde(default, deserialize_with = "crate::hand::exact")]
    pub roller_angles: Option<Vec<[Angle; 2]>>,
}

/// A [`SpecialHand`] with every value checked and every default resolved
/// ([`SpecialHand::resolve`]): what the planner and the checks use.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSpecialHand {
    /// Timing: start time, duration, samples, κ.
    pub motion: Motion,
    /// The spherical object.
    pub object: ResolvedObject,
    /// The fingers (at least two), finger 1 first.
    pub fingers: Vec<ResolvedFinger>,
    /// Initial configuration (a steady state; its roller angles are `start_roller_angles`).
    pub start: SpecialPose,
    /// Initial roller angles $(q_{i4}, q_{i5})$ at $t_I$, one pair per finger, rad.
    pub start_roller_angles: Vec<[Angle; 2]>,
    /// Final configuration (a steady state).
    pub goal: SpecialPose,
    /// Force distribution, with the defaults of a friction cone (weights, references) filled in.
    pub forces: ForceMethod,
}

/// The object of a [`ResolvedSpecialHand`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedObject {
    /// Mass m, kg.
    pub mass: f64,
    /// Radius R, m.
    pub radius: f64,
    /// Principal moments of inertia Θ about the object frame's axes through the centre, kg m²
    /// (given, or $(2/5) m R^2$ each).
    pub inertia: [f64; 3],
}

/// One finger of a [`ResolvedSpecialHand`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedFinger {
    /// $(d_{xi}, d_{yi}, d_{zi})$ of (44), m.
    pub base: [f64; 3],
    /// Fingertip radius r, m.
    pub tip_radius: f64,
    /// Masses of the three gantry segments, kg.
    pub segment_masses: [f64; 3],
    /// Mass of the tip, kg.
    pub tip_mass: f64,
    /// Tip inertia $I_{\mathrm{tip}}$ about any axis through its centre, kg m² (given, or
    /// $(2/5)\,m_{\mathrm{tip}} r^2$).
    pub tip_inertia: f64,
    /// The roller axes $[a_i, b_i]$ in $K_b$: unit, orthogonal (given, or $[e_x, e_y]$).
    pub roller_axes: [[f64; 3]; 2],
}

impl SpecialHand {
    /// Checks every value against the physics and resolves the description: the defaults computed
    /// from the current values (object inertia $(2/5) m R^2$, tip inertia
    /// $(2/5)\,m_{\mathrm{tip}} r^2$, roller axes $e_x, e_y$, initial roller angles 0, the
    /// friction cone's weights and references), the roller axes normalised (an axis of unit length
    /// to within 4 ulps is kept as given, so that a resolved description resolves to itself).
    ///
    /// # Errors
    /// [`Error::InvalidField`] naming the first field the physics cannot accept, and why.
    pub fn resolve(&self) -> Result<ResolvedSpecialHand> {
        let motion = self.motion.resolve("motion")?;
        let o = &self.object;
        checked(positive, &MASS_RANGE, o.mass, "object.mass")?;
        checked(positive, &LENGTH_RANGE, o.radius, "object.radius")?;
        for (k, &v) in o.inertia.iter().flatten().enumerate() {
            checked(
                positive,
                &INERTIA_RANGE,
                v,
                format_args!("object.inertia[{k}]"),
            )?;
        }
        let object = ResolvedObject {
            mass: o.mass,
            radius: o.radius,
            inertia: o.inertia.unwrap_or([0.4 * o.mass * o.radius * o.radius; 3]),
        };
        let m = self.fingers.len();
        let mut forces = self.forces.clone();
        if let ForceMethod::FrictionCone(cone) = &mut forces {
            cone.validate("forces", m, 3)?;
        }
        if m < 2 {
            return Err(Error::field(
                "fingers",
                format!("has {m} entries; the special-morphology hand needs at least two fingers"),
            ));
        }
        if m > MAX_FINGERS {
            return Err(Error::field(
                "fingers",
                format!("has {m} entries; at most {MAX_FINGERS} fingers are supported"),
            ));
        }
        let columns = SpecialHandColumns::shared(m)?.1.len();
        self.motion.check_memory("motion", columns)?;
        let fingers = self
            .fingers
            .iter()
            .enumerate()
            .map(|(i, finger)| finger.resolve(i))
            .collect::<Result<Vec<_>>>()?;
        let s = &self.start;
        let start = SpecialPose {
            position: s.position,
            orientation: s.orientation,
            contacts: s.contacts.clone(),
        };
        check_pose("start", &start, m)?;
        check_pose("goal", &self.goal, m)?;
        let start_roller_angles = match &self.start.roller_angles {
            None => vec![[Angle(0.0); 2]; m],
            Some(angles) => {
                check_pairs("start.roller_angles", "(q_i4, q_i5)", angles, m)?;
                angles.clone()
            }
        };
        check_tips_apart("start", o.radius, &fingers, &start)?;
        check_tips_apart("goal", o.radius, &fingers, &self.goal)?;
        Ok(ResolvedSpecialHand {
            motion,
            object,
            fingers,
            start,
            start_roller_angles,
            goal: self.goal.clone(),
            forces,
        })
    }

    /// Checks the description: [`SpecialHand::resolve`] without its result (the same errors).
    pub fn validate(&self) -> Result<()> {
        self.resolve().map(|_| ())
    }
}

impl SpecialFinger {
    /// The checked finger `i` (0-based, for the field names) with its defaults.
    fn resolve(&self, i: usize) -> Result<ResolvedFinger> {
        let (coordinates, masses) = (&COORDINATE_RANGE, &NON_NEGATIVE_MASS_RANGE);
        let [m1, m2, m3] = self.segment_masses;
        let scalars: [(&str, f64, Sign, &Range); 8] = [
            ("base[0]", self.base[0], FINITE, coordinates),
            ("base[1]", self.base[1], FINITE, coordinates),
            ("base[2]", self.base[2], FINITE, coordinates),
            ("tip_radius", self.tip_radius, positive, &LENGTH_RANGE),
            ("segment_masses[0]", m1, non_negative, masses),
            ("segment_masses[1]", m2, non_negative, masses),
            ("segment_masses[2]", m3, non_negative, masses),
            ("tip_mass", self.tip_mass, non_negative, masses),
        ];
        let inertia = &NON_NEGATIVE_INERTIA_RANGE;
        let tip_inertia =
            (self.tip_inertia).map(|v| ("tip_inertia", v, non_negative as Sign, inertia));
        for (name, value, sign, range) in scalars.into_iter().chain(tip_inertia) {
            checked(sign, range, value, format_args!("fingers[{i}].{name}"))?;
        }
        let axes = self
            .roller_axes
            .unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let mut unit = [Vector3::zeros(); 2];
        for (k, axis) in axes.iter().enumerate() {
            let field = || format!("fingers[{i}].roller_axes[{k}]");
            for v in axis {
                finite(format_args!("fingers[{i}].roller_axes[{k}]"), *v)?;
            }
            let v = Vector3::from(*axis);
            let norm = v.norm();
            if norm == 0.0 {
                return Err(Error::field(
                    field(),
                    "is the zero vector; give a direction",
                ));
            }
            // A direction whose length overflows or nearly underflows in f64 cannot be
            // normalised accurately.
            if !(1e-100..=1e100).contains(&norm) {
                let reason = "give a direction of length between 1e-100 and 1e100";
                return Err(Error::field(
                    field(),
                    format!("has length {norm:e}; {reason}"),
                ));
            }
            let unit_length = (norm - 1.0).abs() <= 4.0 * f64::EPSILON;
            unit[k] = v / if unit_length { 1.0 } else { norm };
        }
        let cosine = unit[0].dot(&unit[1]);
        if cosine.abs() > 1e-9 {
            return Err(Error::field(
                format!("fingers[{i}].roller_axes"),
                format!(
                    "are not orthogonal (cosine {cosine:.3e}); the trackball's two rollers turn \
                     the tip about orthogonal axes"
                ),
            ));
        }
        Ok(ResolvedFinger {
            base: self.base,
            tip_radius: self.tip_radius,
            segment_masses: self.segment_masses,
            tip_mass: self.tip_mass,
            tip_inertia: self
                .tip_inertia
                .unwrap_or(0.4 * self.tip_mass * self.tip_radius * self.tip_radius),
            roller_axes: unit.map(Into::into),
        })
    }
}

/// Checks the pose `pose` of the table `table` (`start`, `goal`) of a hand of `m` fingers.
fn check_pose(table: &str, pose: &SpecialPose, m: usize) -> Result<()> {
    for (k, &v) in pose.position.iter().enumerate() {
        let field = format_args!("{table}.position[{k}]");
        checked(FINITE, &COORDINATE_RANGE, v, field)?;
    }
    for (k, a) in pose.orientation.iter().enumerate() {
        finite(format_args!("{table}.orientation[{k}]"), a.radians())?;
    }
    check_pairs(
        &format!("{table}.contacts"),
        "(σ_i1, σ_i2)",
        &pose.contacts,
        m,
    )
}

/// Checks the angle pairs `pairs` of the field `field`, one pair `what` per finger of `m`.
fn check_pairs(field: &str, what: &str, pairs: &[[Angle; 2]], m: usize) -> Result<()> {
    if pairs.len() != m {
        return Err(Error::field(
            field,
            format!(
                "has {} pairs {what} but the hand has {m} fingers",
                pairs.len()
            ),
        ));
    }
    for (i, pair) in pairs.iter().enumerate() {
        for (k, a) in pair.iter().enumerate() {
            finite(format_args!("{field}[{i}][{k}]"), a.radians())?;
        }
    }
    Ok(())
}

/// Refuses a configuration where two fingertips overlap (their centres closer than the sum of
/// their radii); `table` names it in the error.
fn check_tips_apart(
    table: &str,
    radius: f64,
    fingers: &[ResolvedFinger],
    pose: &SpecialPose,
) -> Result<()> {
    let sphere = Sphere { radius };
    let rotation = rpy_matrix(&Vector3::from(pose.orientation.map(Angle::radians)));
    let centre = Vector3::from(pose.position);
    let tips: Vec<Vector3<f64>> = pose
        .contacts
        .iter()
        .zip(fingers)
        .map(|(sigma, finger)| {
            let sigma = Vector2::from(sigma.map(Angle::radians));
            let c = centre + rotation * sphere.point(&sigma).value;
            let n = rotation * sphere.inward_normal(&sigma).value;
            c - finger.tip_radius * n
        })
        .collect();
    for i in 0..tips.len() {
        for j in i + 1..tips.len() {
            let gap = (tips[i] - tips[j]).norm();
            let needed = fingers[i].tip_radius + fingers[j].tip_radius;
            if gap < needed {
                return Err(Error::field(
                    format!("{table}.contacts"),
                    format!(
                        "put the tips of fingers {} and {} {gap:.6} m apart, less than the sum \
                         of their radii {needed:.6} m: the tips overlap",
                        i + 1,
                        j + 1
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A check of a field's value that names the field: [`positive`], [`non_negative`], [`FINITE`].
type Sign = fn(&str, f64) -> Result<()>;

/// [`finite`] as a [`Sign`].
const FINITE: Sign = |field, value| finite(field, value);

/// The field checks `sign` ([`positive`], [`non_negative`], [`FINITE`]) and [`in_range`] of
/// `value`, in that order, the field's name `field` formatted only when one fails (resolution runs
/// on every structure built).
#[inline]
fn checked(sign: Sign, range: &Range, value: f64, field: impl std::fmt::Display) -> Result<()> {
    if sign("", value).is_ok() && range.contains(value) {
        return Ok(());
    }
    let field = field.to_string();
    sign(&field, value)?;
    in_range(&field, value, range)
}

impl ResolvedSpecialHand {
    /// The hand description with every default written out (what `plan.json` holds): its
    /// [`SpecialHand::resolve`] gives back this resolved hand.
    pub fn description(&self) -> SpecialHand {
        SpecialHand {
            motion: self.motion.clone(),
            object: SphereObject {
                mass: self.object.mass,
                radius: self.object.radius,
                inertia: Some(self.object.inertia),
            },
            fingers: self
                .fingers
                .iter()
                .map(|f| SpecialFinger {
                    base: f.base,
                    tip_radius: f.tip_radius,
                    segment_masses: f.segment_masses,
                    tip_mass: f.tip_mass,
                    tip_inertia: Some(f.tip_inertia),
                    roller_axes: Some(f.roller_axes),
                })
                .collect(),
            start: SpecialStart {
                position: self.start.position,
                orientation: self.start.orientation,
                contacts: self.start.contacts.clone(),
                roller_angles: Some(self.start_roller_angles.clone()),
            },
            goal: self.goal.clone(),
            forces: self.forces.clone(),
        }
    }
}
