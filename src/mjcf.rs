//! A MuJoCo model (MJCF XML) of a plan's hand and object, for replaying the plan in a physics
//! engine that flathand did not write (`flathand export-mjcf DIR`, `examples/mujoco_replay.py`,
//! `docs/mujoco.md`).
//!
//! The model follows the hand models of `docs/output-contract.md` in K_b (z up, g = 9.81 m/s²
//! along −z), in the plan's initial configuration (row 0 of the trajectory):
//!
//! * `special_hand`: finger i is a gantry of three nested slide joints named `q{i}_1` (along +z),
//!   `q{i}_2` (+y), `q{i}_3` (+x) at `base_i`, carrying the bodies of masses m_i1, m_i2, m_i3, so
//!   that joint 1 moves M_i1 = m_i1 + m_i2 + m_i3 + m_tip, joint 2 M_i2, joint 3 M_i3 as in the
//!   torque equations; the spherical tip (radius r, mass m_tip, inertia I_tip) turns on a ball
//!   joint `tip{i}`. The trackball's rollers about the fixed axes a_i, b_i of K_b give
//!   ω_tip,i = q̇_i4 a_i + q̇_i5 b_i, a rotation that two chained hinges cannot follow (the second
//!   hinge's axis would turn with the first, and the plan's roller angles reach several radians),
//!   so the tip has the ball joint and the axes are in the model's `custom` data
//!   (`roller_axes{i}`: a_i then b_i) for a replay that drives it. The object is a sphere of radius R
//!   on a free joint `object`, with its mass and principal inertia Θ.
//! * `planar_disc`: the disc moves in the xz-plane on slides `x_o`, `z_o` and a hinge `phi_o` about
//!   +y (a positive φ turns +z towards +x, as in the contract); its collision shape is a sphere of
//!   radius R (in the plane y = 0 the same circle as the disc), its inertia about y is Θ. Finger i
//!   is a vertical slide `q{i}_1` carrying both segments and a horizontal slide `q{i}_2` (+x for
//!   finger 1, −x from `finger_spacing` for finger 2), with a non-rotating spherical tip of radius
//!   r_i.
//!
//! Only tip–object contacts exist (contype/conaffinity), with the plan's friction coefficient μ
//! (`forces.friction`; 1 for minimum-norm plans, which have none) on elliptic cones,
//! ‖f_t‖ ≤ μ f_n as in the plan's friction cones. Every slide joint has a `motor` actuator named
//! after its torque column (`tau{i}_{j}`, gear 1: the control is the joint force in N). The
//! contact parameters and the time step are those measured in `docs/mujoco.md`.

use crate::plan::{Plan, Table};
use crate::{Error, Result};
use serde_json::Value;
use std::fmt::Write as _;

/// Simulation time step written into the model, s (`docs/mujoco.md`: 0.5 ms resolves the contact
/// time constant below with the implicit integrator).
pub const TIME_STEP: f64 = 0.0005;

/// `solref` of the contacts: time constant (s) and damping ratio of MuJoCo's soft contact
/// (stiff: the time constant is 4 time steps).
pub const CONTACT_SOLREF: [f64; 2] = [0.002, 1.0];

/// `solimp` of the contacts (impedance close to 1: little softness at any penetration).
pub const CONTACT_SOLIMP: [f64; 5] = [0.99, 0.999, 0.0001, 0.5, 2.0];

/// Friction coefficient of a minimum-norm plan's contacts (its hand file gives none).
pub const MIN_NORM_FRICTION: f64 = 1.0;

/// The MJCF model of `plan`'s hand and object in the plan's initial configuration (see the module
/// documentation).
///
/// # Errors
/// [`Error::InvalidField`] naming the structure when it has no MuJoCo model (`sphere_plane`,
/// `sphere_three_planes`); [`Error::Column`] when the trajectory lacks a column of the initial
/// configuration.
pub fn to_mjcf(plan: &Plan) -> Result<String> {
    let hand: Value =
        serde_json::from_str(&plan.hand.to_json()).expect("plan.json is a JSON object");
    match plan.hand.structure_name() {
        "special_hand" => special_hand(&hand, &plan.trajectory),
        "planar_disc" => planar_disc(&hand, &plan.trajectory),
        other => Err(Error::field(
            "structure",
            format!(
                "is \"{other}\": only special_hand and planar_disc plans have a MuJoCo model \
                 (forces and masses)"
            ),
        )),
    }
}

/// `flathand export-mjcf DIR`: the model of the plan directory `dir` (`plan.json`,
/// `trajectory.csv`; read as `flathand verify` reads them) written to `out` (staged and renamed, as
/// the figures are), returning the line to print.
///
/// # Errors
/// The errors of [`crate::verification::PlanDirectory::read`] and of [`to_mjcf`];
/// [`Error::Output`] when `out` cannot be written.
pub fn export_directory(dir: &std::path::Path, out: &std::path::Path) -> Result<String> {
    let directory = crate::verification::PlanDirectory::read(dir)?;
    let model = to_mjcf(&Plan::new(directory.hand, directory.table))?;
    let written = crate::output::replace_file(out, model.into_bytes())?;
    Ok(format!("wrote {}\n", written.display()))
}

/// A number of the resolved description (`plan.json`), by its JSON pointer.
fn number(hand: &Value, pointer: &str) -> Result<f64> {
    hand.pointer(pointer)
        .and_then(Value::as_f64)
        .ok_or_else(|| {
            Error::field(
                pointer.trim_start_matches('/').replace('/', "."),
                "is missing from the resolved description",
            )
        })
}

/// The value of column `name` in row 0.
fn initial(table: &Table, name: &str) -> Result<f64> {
    let j = table.index(name).ok_or_else(|| Error::Column {
        column: name.into(),
        reason: "is missing: the model starts in the plan's initial configuration".into(),
    })?;
    if table.rows() == 0 {
        return Err(Error::Column {
            column: name.into(),
            reason: "has no sample".into(),
        });
    }
    Ok(table.row(0)[j])
}

/// The contact friction μ of the plan's force method.
fn friction(hand: &Value) -> f64 {
    hand.pointer("/forces/friction")
        .and_then(Value::as_f64)
        .unwrap_or(MIN_NORM_FRICTION)
}

fn header(out: &mut String, name: &str, mu: f64) {
    let [time_constant, damping] = CONTACT_SOLREF;
    let solimp: Vec<String> = CONTACT_SOLIMP.iter().map(f64::to_string).collect();
    let _ = writeln!(
        out,
        "<mujoco model=\"flathand {name}\">\n  \
         <!-- written by flathand export-mjcf (src/mjcf.rs, docs/mujoco.md): K_b, z up, SI units -->\n  \
         <compiler angle=\"radian\" autolimits=\"true\"/>\n  \
         <option timestep=\"{TIME_STEP}\" gravity=\"0 0 -9.81\" integrator=\"implicitfast\" \
         cone=\"elliptic\" impratio=\"10\"/>\n  \
         <default>\n    \
         <geom contype=\"0\" conaffinity=\"0\" condim=\"3\" friction=\"{mu} 0.005 0.0001\" \
         solref=\"{time_constant} {damping}\" solimp=\"{}\"/>\n    \
         <joint armature=\"0\" damping=\"0\" limited=\"false\"/>\n  \
         </default>",
        solimp.join(" ")
    );
}

/// `special_hand`: gantry fingers with ball-jointed tips, the object on a free joint.
fn special_hand(hand: &Value, table: &Table) -> Result<String> {
    let mu = friction(hand);
    let mass = number(hand, "/object/mass")?;
    let radius = number(hand, "/object/radius")?;
    let inertia = [0, 1, 2]
        .map(|k| number(hand, &format!("/object/inertia/{k}")))
        .into_iter()
        .collect::<Result<Vec<f64>>>()?;
    let fingers = hand
        .pointer("/fingers")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let position = ["x_o", "y_o", "z_o"]
        .map(|c| initial(table, c))
        .into_iter()
        .collect::<Result<Vec<f64>>>()?;
    let (phi, theta, psi) = (
        initial(table, "phi")?,
        initial(table, "theta")?,
        initial(table, "psi")?,
    );
    let quaternion = rpy_quaternion(phi, theta, psi);

    let mut out = String::new();
    header(&mut out, "special_hand", mu);
    out.push_str("  <custom>\n");
    for i in 1..=fingers {
        let axes = (0..2)
            .flat_map(|a| (0..3).map(move |k| (a, k)))
            .map(|(a, k)| number(hand, &format!("/fingers/{}/roller_axes/{a}/{k}", i - 1)))
            .collect::<Result<Vec<f64>>>()?;
        let axes: Vec<String> = axes.iter().map(f64::to_string).collect();
        let _ = writeln!(
            out,
            "    <numeric name=\"roller_axes{i}\" size=\"6\" data=\"{}\"/>",
            axes.join(" ")
        );
    }
    out.push_str("  </custom>\n  <worldbody>\n");
    let _ = writeln!(
        out,
        "    <body name=\"object\" pos=\"{} {} {}\" quat=\"{} {} {} {}\">\n      \
         <freejoint name=\"object\"/>\n      \
         <inertial pos=\"0 0 0\" mass=\"{mass}\" diaginertia=\"{} {} {}\"/>\n      \
         <geom name=\"object\" type=\"sphere\" size=\"{radius}\" contype=\"1\" conaffinity=\"0\" \
         rgba=\"0.85 0.55 0.2 1\"/>\n    </body>",
        position[0],
        position[1],
        position[2],
        quaternion[0],
        quaternion[1],
        quaternion[2],
        quaternion[3],
        inertia[0],
        inertia[1],
        inertia[2],
    );
    for i in 1..=fingers {
        let f = format!("/fingers/{}", i - 1);
        let base = [0, 1, 2]
            .map(|k| number(hand, &format!("{f}/base/{k}")))
            .into_iter()
            .collect::<Result<Vec<f64>>>()?;
        let segments = [0, 1, 2]
            .map(|k| number(hand, &format!("{f}/segment_masses/{k}")))
            .into_iter()
            .collect::<Result<Vec<f64>>>()?;
        let tip_radius = number(hand, &format!("{f}/tip_radius"))?;
        let tip_mass = number(hand, &format!("{f}/tip_mass"))?;
        let tip_inertia = number(hand, &format!("{f}/tip_inertia"))?;
        // the bodies sit at base_i; the joints' reference (qpos0 = 0) is the tip centre at base_i,
        // so that qpos equals q_i1..q_i3 of the contract; the initial values are set in `keyframe`.
        let _ = writeln!(
            out,
            "    <body name=\"finger{i}_1\" pos=\"{} {} {}\">\n      \
             <joint name=\"q{i}_1\" type=\"slide\" axis=\"0 0 1\"/>\n      \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n      \
             <body name=\"finger{i}_2\">\n        \
             <joint name=\"q{i}_2\" type=\"slide\" axis=\"0 1 0\"/>\n        \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n        \
             <body name=\"finger{i}_3\">\n          \
             <joint name=\"q{i}_3\" type=\"slide\" axis=\"1 0 0\"/>\n          \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n          \
             <body name=\"tip{i}\">\n            \
             <joint name=\"tip{i}\" type=\"ball\"/>\n            \
             <inertial pos=\"0 0 0\" mass=\"{tip_mass}\" diaginertia=\"{tip_inertia} {tip_inertia} {tip_inertia}\"/>\n            \
             <geom name=\"tip{i}\" type=\"sphere\" size=\"{tip_radius}\" contype=\"0\" conaffinity=\"1\" \
             rgba=\"0.3 0.4 0.8 1\"/>\n          \
             </body>\n        </body>\n      </body>\n    </body>",
            base[0],
            base[1],
            base[2],
            positive_mass(segments[0]),
            positive_mass(segments[1]),
            positive_mass(segments[2]),
        );
    }
    out.push_str("  </worldbody>\n  <actuator>\n");
    for i in 1..=fingers {
        for j in 1..=3 {
            let _ = writeln!(
                out,
                "    <motor name=\"tau{i}_{j}\" joint=\"q{i}_{j}\" gear=\"1\"/>"
            );
        }
    }
    out.push_str("  </actuator>\n");
    // the initial configuration: object pose, joints 1-3 of each finger, tips unrotated
    let mut qpos: Vec<f64> = position.clone();
    qpos.extend_from_slice(&quaternion);
    for i in 1..=fingers {
        for j in 1..=3 {
            qpos.push(initial(table, &format!("q{i}_{j}"))?);
        }
        qpos.extend_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    }
    keyframe(&mut out, &qpos);
    out.push_str("</mujoco>\n");
    Ok(out)
}

/// `planar_disc`: the disc on two slides and a hinge in the xz-plane, two-slide fingers.
fn planar_disc(hand: &Value, table: &Table) -> Result<String> {
    let mu = friction(hand);
    let mass = number(hand, "/object/mass")?;
    let radius = number(hand, "/object/radius")?;
    let inertia = number(hand, "/object/inertia")?;
    let spacing = number(hand, "/hand/finger_spacing")?;
    let mut out = String::new();
    header(&mut out, "planar_disc", mu);
    out.push_str("  <worldbody>\n");
    // the disc's joints have their reference at the origin: qpos = (x_o, z_o, φ_o)
    let _ = writeln!(
        out,
        "    <body name=\"object\">\n      \
         <joint name=\"x_o\" type=\"slide\" axis=\"1 0 0\"/>\n      \
         <joint name=\"z_o\" type=\"slide\" axis=\"0 0 1\"/>\n      \
         <joint name=\"phi_o\" type=\"hinge\" axis=\"0 1 0\"/>\n      \
         <inertial pos=\"0 0 0\" mass=\"{mass}\" diaginertia=\"{inertia} {inertia} {inertia}\"/>\n      \
         <geom name=\"object\" type=\"sphere\" size=\"{radius}\" contype=\"1\" conaffinity=\"0\" \
         rgba=\"0.85 0.55 0.2 1\"/>\n    </body>"
    );
    for i in 1..=2usize {
        let f = format!("/fingers/{}", i - 1);
        let tip_radius = number(hand, &format!("{f}/tip_radius"))?;
        let m1 = number(hand, &format!("{f}/segment_masses/0"))?;
        let m2 = number(hand, &format!("{f}/segment_masses/1"))?;
        // finger 1's tip centre is (q1_2, q1_1); finger 2's is (r_x − q2_2, q2_1)
        let (x, axis) = if i == 1 {
            (0.0, "1 0 0")
        } else {
            (spacing, "-1 0 0")
        };
        let _ = writeln!(
            out,
            "    <body name=\"finger{i}_1\" pos=\"{x} 0 0\">\n      \
             <joint name=\"q{i}_1\" type=\"slide\" axis=\"0 0 1\"/>\n      \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n      \
             <body name=\"tip{i}\">\n        \
             <joint name=\"q{i}_2\" type=\"slide\" axis=\"{axis}\"/>\n        \
             <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"1e-6 1e-6 1e-6\"/>\n        \
             <geom name=\"tip{i}\" type=\"sphere\" size=\"{tip_radius}\" contype=\"0\" \
             conaffinity=\"1\" rgba=\"0.3 0.4 0.8 1\"/>\n      \
             </body>\n    </body>",
            positive_mass(m1),
            positive_mass(m2)
        );
    }
    out.push_str("  </worldbody>\n  <actuator>\n");
    for i in 1..=2 {
        for j in 1..=2 {
            let _ = writeln!(
                out,
                "    <motor name=\"tau{i}_{j}\" joint=\"q{i}_{j}\" gear=\"1\"/>"
            );
        }
    }
    out.push_str("  </actuator>\n");
    let mut qpos = vec![
        initial(table, "x_o")?,
        initial(table, "z_o")?,
        initial(table, "phi_o")?,
    ];
    for i in 1..=2 {
        for j in 1..=2 {
            qpos.push(initial(table, &format!("q{i}_{j}"))?);
        }
    }
    keyframe(&mut out, &qpos);
    out.push_str("</mujoco>\n");
    Ok(out)
}

/// A body mass MuJoCo accepts: a massless segment gets 1 µg (MuJoCo refuses moving bodies below
/// its `mjMINVAL`).
fn positive_mass(mass: f64) -> f64 {
    mass.max(1e-9)
}

fn keyframe(out: &mut String, qpos: &[f64]) {
    let values: Vec<String> = qpos.iter().map(f64::to_string).collect();
    let _ = writeln!(
        out,
        "  <keyframe>\n    <key name=\"start\" qpos=\"{}\"/>\n  </keyframe>",
        values.join(" ")
    );
}

/// The unit quaternion (w, x, y, z) of Ω = R_z(φ) R_y(θ) R_x(ψ) (79), MuJoCo's order.
pub fn rpy_quaternion(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sz, cz) = (0.5 * phi).sin_cos();
    let (sy, cy) = (0.5 * theta).sin_cos();
    let (sx, cx) = (0.5 * psi).sin_cos();
    [
        cz * cy * cx + sz * sy * sx,
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(file: &str) -> Plan {
        let hand = crate::Hand::from_file(format!("{}/hands/{file}", env!("CARGO_MANIFEST_DIR")))
            .expect("a shipped hand file");
        crate::plan_and_verify(&hand)
            .expect("a shipped hand plans")
            .plan
    }

    #[test]
    fn planar_disc_model_starts_at_the_first_sample() {
        let plan = plan("planar_disc.toml");
        let model = to_mjcf(&plan).unwrap();
        assert!(model.contains(r#"<joint name="phi_o" type="hinge" axis="0 1 0"/>"#));
        assert!(model.contains(r#"<joint name="q2_2" type="slide" axis="-1 0 0"/>"#));
        let table = &plan.trajectory;
        let first: Vec<String> = ["x_o", "z_o", "phi_o", "q1_1", "q1_2", "q2_1", "q2_2"]
            .iter()
            .map(|c| table.column(c).unwrap()[0].to_string())
            .collect();
        assert!(model.contains(&format!("qpos=\"{}\"", first.join(" "))));
        // no friction in a minimum-norm hand file: MuJoCo's default μ = 1
        assert!(model.contains(r#"friction="1 0.005 0.0001""#));
    }

    #[test]
    fn kinematic_structures_have_no_model() {
        let error = to_mjcf(&plan("sphere_three_planes.toml")).unwrap_err();
        assert!(matches!(error, Error::InvalidField { ref field, .. } if field == "structure"));
    }

    #[test]
    fn quaternion_is_the_rpy_rotation() {
        let (phi, theta, psi) = (0.7, -0.4, 1.9);
        let [w, x, y, z] = rpy_quaternion(phi, theta, psi);
        // rotation matrix of the quaternion, against R_z(φ) R_y(θ) R_x(ψ) built from its factors
        let q = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        let (cz, sz, cy, sy, cx, sx) = (
            phi.cos(),
            phi.sin(),
            theta.cos(),
            theta.sin(),
            psi.cos(),
            psi.sin(),
        );
        let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
        let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
        let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
        let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
            let mut c = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
                }
            }
            c
        };
        let omega = mul(mul(rz, ry), rx);
        for i in 0..3 {
            for j in 0..3 {
                assert!((q[i][j] - omega[i][j]).abs() < 1e-14, "{i}{j}");
            }
        }
    }
}
