//! Verification of a special-hand plan from its exported columns (and the hand description).
//!
//! Nothing here calls the planner's kinematics, force distribution or torque formula: the object's
//! angular velocity and acceleration come from the exported RPY columns through
//! [`crate::rotations`], the tip centres from the exported joints through (44), the tip's angular
//! velocity from the exported roller rates, the torques from the finger dynamics written out again
//! below. The re-integration takes as *inputs* the exported object motion and roller rates,
//! interpolated between samples ([`crate::verification::sampled`]), and its output — the tip
//! centres and roller angles obtained by integrating the rolling constraint with an adaptive
//! Runge–Kutta method — is compared with the exported columns. The structure passed in is the
//! model built from the hand description (surface, inertia); its planner is never evaluated, so a
//! plan read back from disk is checked the same way.
//!
//! The derived columns `c{i}_*`, `cos_{i}`, `d{i}_*` and `n{i}_*` are recomputed from the pose,
//! the contact coordinates and the joints; where the table has them they are checked against
//! those values.

use super::surface::Surface;
use super::{tangent_basis, SpecialHandStructure};
use crate::plan::Table;
use crate::rotations::{angular_acceleration, angular_velocity, rpy_matrix};
use crate::verification::sampled::{reintegrate, LocalTimes, Signal};
use crate::verification::{
    self, column, columns, spatial_material_velocity, spatial_newton_euler, Check, ContactForces,
    Report, Residual, Standard, GRAVITY,
};
use crate::Result;
use nalgebra::{SVector, Vector2, Vector3};

/// Tolerance of the cosine columns against the exported forces and normals (dimensionless).
pub const COSINE_TOLERANCE: f64 = 1e-12;

/// Every check of a special-hand plan from its columns alone (`structure` is the model of the hand
/// description; its planner is not used).
///
/// # Errors
/// [`crate::Error::Column`] for a column the checks need that the table lacks;
/// [`crate::Error::Integration`] when the re-integration fails.
pub fn verify_table(structure: &SpecialHandStructure, table: &Table) -> Result<Report> {
    let grid = LocalTimes::of(table)?;
    let mut report = verify_columns(structure, table)?;
    for check in reintegration(structure, table, &grid)? {
        report.push(check);
    }
    Ok(report)
}

/// Columns of one finger, read once.
struct FingerColumns {
    sigma: [Vec<f64>; 2],
    q: [Vec<f64>; 5],
    q_dot: [Vec<f64>; 5],
    q_ddot: [Vec<f64>; 5],
    force: [Vec<f64>; 3],
    tau: [Vec<f64>; 5],
    /// Derived columns, where the table has them.
    contact: Option<[Vec<f64>; 3]>,
    cosine: Option<Vec<f64>>,
    tip: Option<[Vec<f64>; 3]>,
    normal: Option<[Vec<f64>; 3]>,
}

fn finger_columns(table: &Table, i: usize) -> Result<FingerColumns> {
    let axes = ["x", "y", "z"];
    let joints =
        |suffix: &str| columns(table, [1, 2, 3, 4, 5].map(|j| format!("q{i}_{j}{suffix}")));
    Ok(FingerColumns {
        sigma: columns(table, [1, 2].map(|j| format!("sigma{i}_{j}")))?,
        q: joints("")?,
        q_dot: joints("_dot")?,
        q_ddot: joints("_ddot")?,
        force: columns(table, axes.map(|a| format!("f{i}_{a}")))?,
        tau: columns(table, [1, 2, 3, 4, 5].map(|j| format!("tau{i}_{j}")))?,
        contact: columns(table, axes.map(|a| format!("c{i}_{a}"))).ok(),
        cosine: table.column(&format!("cos_{i}")),
        tip: columns(table, axes.map(|a| format!("d{i}_{a}"))).ok(),
        normal: columns(table, axes.map(|a| format!("n{i}_{a}"))).ok(),
    })
}

fn vector(columns: &[Vec<f64>; 3], k: usize) -> Vector3<f64> {
    Vector3::new(columns[0][k], columns[1][k], columns[2][k])
}

/// The checks computed from the exported columns.
fn verify_columns(structure: &SpecialHandStructure, table: &Table) -> Result<Report> {
    let hand = structure.hand();
    let surface = structure.surface();
    let times = column(table, "t")?;
    let position = columns(table, ["x_o", "y_o", "z_o"])?;
    let velocity = columns(table, ["x_o_dot", "y_o_dot", "z_o_dot"])?;
    let acceleration = columns(table, ["x_o_ddot", "y_o_ddot", "z_o_ddot"])?;
    let angles = columns(table, ["phi", "theta", "psi"])?;
    let rates = columns(table, ["phi_dot", "theta_dot", "psi_dot"])?;
    let accels = columns(table, ["phi_ddot", "theta_ddot", "psi_ddot"])?;
    let m = hand.fingers.len();
    let fingers = (1..=m)
        .map(|i| finger_columns(table, i))
        .collect::<Result<Vec<FingerColumns>>>()?;

    let mass = hand.object.mass;
    let inertia = structure.inertia();
    let size = surface.size();

    let mut force_balance = Residual::standard(
        Standard::NewtonEulerForce,
        "|m p̈_o + m g e_z − Σ f_i| with the exported forces, relative to the largest force",
    );
    let mut moment_balance = Residual::standard(
        Standard::NewtonEulerMoment,
        "|Θ_b ω̇ + ω × Θ_b ω − Σ r_i × f_i|, ω and ω̇ from the exported RPY columns by (10), r_i = \
         c_i − p_o, relative to R times the largest force",
    );
    let mut rolling = Residual::standard(
        Standard::RollingTangential,
        "both tangential components of the velocity of the tip's material point at c_i (ḋ_i from \
         the exported q̇_i1..3 by (44), ω_tip = q̇_i4 a_i + q̇_i5 b_i) relative to the object's \
         (ṗ_o + ω_o × r_i), relative to the largest material speed of the object",
    );
    let mut separation = Residual::standard(
        Standard::ContactNormalVelocity,
        "normal component of the same relative velocity (the contact neither opens nor penetrates)",
    );
    let mut geometry = Residual::standard(
        Standard::ContactGeometry,
        "c_i against (77) at the exported σ_i, the tip centre of the exported joints (44) against \
         c_i − r n_i and against the d_i columns, c_i as the surface point closest to the tip \
         centre, the n_i columns against (77), relative to R (at least the rounding of the \
         coordinates, 16 ε max(|p_o|, |c_i|, |d_i|, |base_i|, |q_i1..3|, r), over the tolerance)",
    );
    let mut torques = Residual::standard(
        Standard::JointTorques,
        "exported torques against the finger dynamics of docs/output-contract.md (prismatic joints carrying \
         their segments, rollers with I_tip and the moment a·(t × f) of the contact force), \
         relative to the largest torque of the finger's kind (force or moment)",
    );
    let mut power = Residual::new(
        "finger_power",
        "power balance of each finger, Σ τ_ij q̇_ij − dE_i/dt − f_i · (ḋ_i + ω_tip × t_i), E_i the \
         finger's kinetic and potential energy, relative to the largest power term",
        verification::DYNAMICS_TOLERANCE,
    );
    let mut cosines = Residual::new(
        "contact_cosines",
        "cos_i columns against f_i · n_i / |f_i| from the exported forces and normals (Figure 13)",
        COSINE_TOLERANCE,
    );
    let mut summaries: Vec<ContactForces> = (1..=m).map(ContactForces::new).collect();
    let mut constraints = verification::ForceConstraints::new(&structure.hand().forces);
    let mut contacts = vec![(Vector3::zeros(), Vector3::zeros()); m];

    // the finger models, written out again from the hand description
    struct Model {
        base: Vector3<f64>,
        radius: f64,
        carried: [f64; 3],
        tip_inertia: f64,
        a: Vector3<f64>,
        b: Vector3<f64>,
    }
    let models: Vec<Model> = hand
        .fingers
        .iter()
        .map(|f| {
            let [m1, m2, m3] = f.segment_masses;
            let axes = f.roller_axes.expect("validated");
            Model {
                base: Vector3::from(f.base),
                radius: f.tip_radius,
                carried: [
                    m1 + m2 + m3 + f.tip_mass,
                    m2 + m3 + f.tip_mass,
                    m3 + f.tip_mass,
                ],
                tip_inertia: f.tip_inertia.expect("validated"),
                a: Vector3::from(axes[0]),
                b: Vector3::from(axes[1]),
            }
        })
        .collect();
    // Torques of the prismatic joints are forces (N), those of the rollers moments (N m): each kind
    // is relative to its own largest value over the plan.
    let mut torque_scale = [mass * GRAVITY, size * mass * GRAVITY];
    for fc in &fingers {
        for (j, column) in fc.tau.iter().enumerate() {
            let kind = usize::from(j >= 3);
            for v in column {
                torque_scale[kind] = torque_scale[kind].max(v.abs());
            }
        }
    }

    for (k, &t) in times.iter().enumerate() {
        let p = vector(&position, k);
        let v = vector(&velocity, k);
        let a = vector(&acceleration, k);
        let x = vector(&angles, k);
        let x_dot = vector(&rates, k);
        let x_ddot = vector(&accels, k);
        let rotation = rpy_matrix(&x);
        let omega = angular_velocity(&x, &x_dot);
        let omega_dot = angular_acceleration(&x, &x_dot, &x_ddot);
        let inertia_base = rotation * inertia * rotation.transpose();
        let object_speed = v.norm() + omega.norm() * size;
        force_balance.scale_by(mass * GRAVITY);
        force_balance.scale_by(mass * a.norm());
        for (i, (fc, model)) in fingers.iter().zip(&models).enumerate() {
            let sigma = Vector2::new(fc.sigma[0][k], fc.sigma[1][k]);
            let c = match &fc.contact {
                Some(contact) => vector(contact, k),
                None => p + rotation * surface.point(&sigma).value,
            };
            let f = vector(&fc.force, k);
            let r = c - p;
            contacts[i] = (r, f);
            force_balance.scale_by(f.norm());
            moment_balance.scale_by(size * f.norm().max(mass * GRAVITY));

            // geometry
            let n = rotation * surface.inward_normal(&sigma).value;
            let q: [f64; 5] = std::array::from_fn(|j| fc.q[j][k]);
            let q_dot: [f64; 5] = std::array::from_fn(|j| fc.q_dot[j][k]);
            let q_ddot: [f64; 5] = std::array::from_fn(|j| fc.q_ddot[j][k]);
            let d = model.base + Vector3::new(q[2], q[1], q[0]);
            geometry.record(
                t,
                (rotation.transpose() * r - surface.point(&sigma).value).norm(),
            );
            geometry.record(t, (d - (c - model.radius * n)).norm());
            if let Some(tip) = &fc.tip {
                geometry.record(t, (d - vector(tip, k)).norm());
            }
            if let Some(normal) = &fc.normal {
                geometry.record(t, (n - vector(normal, k)).norm() * size);
            }
            let nearest = surface.closest_point(&(rotation.transpose() * (d - p)));
            geometry.record(t, (rotation * nearest - r).norm());
            geometry.scale_by(size);
            // the residuals are differences of coordinates as large as these (the tip centre from
            // the base and the joints, (44)), which f64 holds to ε times their size
            let magnitude = [
                p.norm(),
                c.norm(),
                d.norm(),
                model.base.norm(),
                model.radius,
            ]
            .into_iter()
            .chain(q[..3].iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
            geometry.scale_by(
                verification::rounding_floor(magnitude) / verification::GEOMETRY_TOLERANCE,
            );

            // rolling: material velocities of both bodies at the contact
            let d_dot = Vector3::new(q_dot[2], q_dot[1], q_dot[0]);
            let tip_omega = q_dot[3] * model.a + q_dot[4] * model.b;
            let lever = c - d;
            let tip_point = d_dot + tip_omega.cross(&lever);
            let object_point = spatial_material_velocity(&v, &omega, &r);
            let relative = tip_point - object_point;
            let (w1, w2) = tangent_basis(&n);
            rolling.record(t, relative.dot(&w1));
            rolling.record(t, relative.dot(&w2));
            separation.record(t, relative.dot(&n));
            rolling.scale_by(object_speed);
            separation.scale_by(object_speed);

            // torques (docs/output-contract.md)
            let [m1, m2, m3] = model.carried;
            let moment = lever.cross(&f);
            let expected = [
                m1 * (q_ddot[0] + GRAVITY) + f.z,
                m2 * q_ddot[1] + f.y,
                m3 * q_ddot[2] + f.x,
                model.tip_inertia * q_ddot[3] + model.a.dot(&moment),
                model.tip_inertia * q_ddot[4] + model.b.dot(&moment),
            ];
            for (j, value) in expected.iter().enumerate() {
                let kind = usize::from(j >= 3);
                torques.record(t, (fc.tau[j][k] - value) / torque_scale[kind]);
            }

            // power balance
            let actuator: f64 = (0..5).map(|j| fc.tau[j][k] * q_dot[j]).sum();
            let energy_rate = m1 * q_dot[0] * (q_ddot[0] + GRAVITY)
                + m2 * q_dot[1] * q_ddot[1]
                + m3 * q_dot[2] * q_ddot[2]
                + model.tip_inertia * (q_dot[3] * q_ddot[3] + q_dot[4] * q_ddot[4]);
            let delivered = f.dot(&tip_point);
            power.record(t, actuator - energy_rate - delivered);
            let terms: f64 = (0..5).map(|j| (fc.tau[j][k] * q_dot[j]).abs()).sum();
            power.scale_by(terms + energy_rate.abs() + delivered.abs());

            // force summaries and Figure 13
            let normal_force = f.dot(&n);
            let tangential = (f - normal_force * n).norm();
            summaries[i].record(t, normal_force, tangential);
            constraints.record(t, normal_force, tangential);
            let norm = f.norm();
            let cosine = if norm > 0.0 { normal_force / norm } else { 0.0 };
            if let Some(exported) = &fc.cosine {
                cosines.record(t, exported[k] - cosine);
            }
        }
        let (force_residual, moment_residual) =
            spatial_newton_euler(mass, &inertia_base, &a, &omega, &omega_dot, &contacts);
        force_balance.record(t, force_residual);
        moment_balance.record(t, moment_residual);
    }
    torques.scale_by(1.0);
    cosines.scale_by(1.0);

    let checks = vec![
        force_balance.finish(),
        moment_balance.finish(),
        rolling.finish(),
        separation.finish(),
        geometry.finish(),
        torques.finish(),
        power.finish(),
        cosines.finish(),
        boundary(structure, table)?,
        verification::derivative_consistency(table),
    ];
    let mut checks = checks;
    checks.extend(constraints.finish());
    Ok(Report::new("special_hand", times.len(), checks, summaries))
}

/// Start and goal against the hand description, and the vanishing derivatives of a rest-to-rest
/// plan at both ends.
fn boundary(structure: &SpecialHandStructure, table: &Table) -> Result<Check> {
    let hand = structure.hand();
    let surface = structure.surface();
    let mut residual = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (pose, contact \
         coordinates, initial joints), and the vanishing velocities and accelerations of a \
         rest-to-rest plan",
    );
    let pose = ["x_o", "y_o", "z_o", "phi", "theta", "psi"];
    let mut start: Vec<(String, f64)> = Vec::new();
    let mut goal: Vec<(String, f64)> = Vec::new();
    for k in 0..3 {
        start.push((pose[k].into(), hand.start.position[k]));
        start.push((pose[k + 3].into(), hand.start.orientation[k].radians()));
        goal.push((pose[k].into(), hand.goal.position[k]));
        goal.push((pose[k + 3].into(), hand.goal.orientation[k].radians()));
    }
    let rotation = rpy_matrix(&Vector3::from(hand.start.orientation.map(|a| a.radians())));
    let centre = Vector3::from(hand.start.position);
    let rollers = hand.start.roller_angles.as_ref().expect("validated");
    for (i, finger) in hand.fingers.iter().enumerate() {
        let n = i + 1;
        for (j, roller) in rollers[i].iter().enumerate() {
            start.push((
                format!("sigma{n}_{}", j + 1),
                hand.start.contacts[i][j].radians(),
            ));
            goal.push((
                format!("sigma{n}_{}", j + 1),
                hand.goal.contacts[i][j].radians(),
            ));
            start.push((format!("q{n}_{}", j + 4), roller.radians()));
        }
        // the initial joints that put the tip on the object at the start contact (44)
        let sigma = Vector2::from(hand.start.contacts[i].map(|a| a.radians()));
        let c = centre + rotation * surface.point(&sigma).value;
        let d = c - finger.tip_radius * rotation * surface.inward_normal(&sigma).value;
        let q = d - Vector3::from(finger.base);
        start.push((format!("q{n}_1"), q.z));
        start.push((format!("q{n}_2"), q.y));
        start.push((format!("q{n}_3"), q.x));
    }
    let kappa = hand.motion.kappa;
    for name in table.names() {
        if (kappa >= 1 && name.ends_with("_dot")) || (kappa >= 2 && name.ends_with("_ddot")) {
            start.push((name.clone(), 0.0));
            goal.push((name.clone(), 0.0));
        }
    }
    fn borrow(list: &[(String, f64)]) -> Vec<(&str, f64)> {
        list.iter().map(|(n, v)| (n.as_str(), *v)).collect()
    }
    verification::boundary(table, 0, &borrow(&start), &mut residual)?;
    verification::boundary(table, table.rows() - 1, &borrow(&goal), &mut residual)?;
    Ok(residual.finish())
}

/// Re-integrates the rolling kinematics of every finger with an adaptive Runge–Kutta method
/// (DOP853) over every sample interval from the exported state, and compares with the exported tip
/// centres (joints through (44)) and roller angles at the interval's end.
///
/// State of finger i: the tip centre $d_i$ and the roller angles $(q_{i4}, q_{i5})$. Inputs: the
/// exported object motion (pose with its rates and accelerations) and the exported roller rates
/// $\dot q_{i4}, \dot q_{i5}$ (with $\ddot q_{i4}, \ddot q_{i5}$), interpolated between samples.
/// The contact is the surface point closest to the tip centre, and rolling gives
/// $$\dot d_i = \dot p_o + \omega_o\times(c_i - p_o) - \omega_{\mathrm{tip},i}\times(c_i - d_i),
/// \qquad \omega_{\mathrm{tip},i} = \dot q_{i4} a_i + \dot q_{i5} b_i .$$
/// Neither the surface coordinates σ nor the tip-centre formula (44) of the planner is used: if the
/// roller rates of (69) were wrong, the integrated tip would leave the planned path.
fn reintegration(
    structure: &SpecialHandStructure,
    table: &Table,
    grid: &LocalTimes,
) -> Result<[Check; 2]> {
    let hand = structure.hand();
    let surface = *structure.surface();
    let size = surface.size();
    let mut tips = Residual::standard(
        Standard::Reintegration,
        "fingertip centres re-integrated from the rolling constraint (DOP853) over each sample \
         interval from the exported joints (44), with the exported object motion and roller rates \
         interpolated between samples, against those of the exported joints at the interval's \
         end, relative to R (allowing the interpolation error estimated from two interpolants)",
    );
    tips.scale_by(size);
    let mut rollers = Residual::new(
        "roller_quadrature",
        "exported roller angles q_i4, q_i5 (Hermite–Lobatto quadrature of the rates of (69)) against \
         the same re-integration, relative to the largest roller angle (at least 1 rad)",
        verification::REINTEGRATION_TOLERANCE,
    );
    let position = ["x_o", "y_o", "z_o"]
        .map(|name| Signal::of(table, name))
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let angles = ["phi", "theta", "psi"]
        .map(|name| Signal::of(table, name))
        .into_iter()
        .collect::<Result<Vec<_>>>()?;
    let mut fingers = Vec::with_capacity(hand.fingers.len());
    for i in 1..=hand.fingers.len() {
        let q = columns(table, [1, 2, 3, 4, 5].map(|j| format!("q{i}_{j}")))?;
        let roller_rates = [4, 5]
            .map(|j| -> Result<Signal> {
                Ok(Signal::from_samples(
                    column(table, &format!("q{i}_{j}_dot"))?,
                    table.column(&format!("q{i}_{j}_ddot")),
                    None,
                ))
            })
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        fingers.push((q, roller_rates));
    }
    for (q, _) in &fingers {
        for (a, b) in q[3].iter().zip(&q[4]) {
            rollers.scale_by(a.abs().max(b.abs()).max(1.0));
        }
    }
    for (i, (finger, (q, roller_rates))) in hand.fingers.iter().zip(&fingers).enumerate() {
        let n = i + 1;
        let joints = format!("tip of finger {n} (q{n}_1, q{n}_2, q{n}_3)");
        let roller = [4, 5].map(|j| format!("q{n}_{j}"));
        let base = Vector3::from(finger.base);
        let axes = finger.roller_axes.expect("validated").map(Vector3::from);
        let tip_at = |k: usize| base + Vector3::new(q[2][k], q[1][k], q[0][k]);
        let exported: Vec<SVector<f64, 5>> = (0..grid.tau.len())
            .map(|k| {
                let d = tip_at(k);
                SVector::<f64, 5>::new(d.x, d.y, d.z, q[3][k], q[4][k])
            })
            .collect();
        let integrated = reintegrate(grid, &exported, size, |interpolant, tau, y| {
            let [[px, vx], [py, vy], [pz, vz]] =
                [0, 1, 2].map(|j| position[j].at(grid, interpolant, tau));
            let [[phi, phi_dot], [theta, theta_dot], [psi, psi_dot]] =
                [0, 1, 2].map(|j| angles[j].at(grid, interpolant, tau));
            let x = Vector3::new(phi, theta, psi);
            let rotation = rpy_matrix(&x);
            let omega = angular_velocity(&x, &Vector3::new(phi_dot, theta_dot, psi_dot));
            let rates = [0, 1].map(|j| roller_rates[j].at(grid, interpolant, tau)[0]);
            let p = Vector3::new(px, py, pz);
            let d = Vector3::new(y[0], y[1], y[2]);
            let local = rotation.transpose() * (d - p);
            let r = rotation * surface.closest_point(&local);
            let c = p + r;
            let tip_omega = rates[0] * axes[0] + rates[1] * axes[1];
            let d_dot = Vector3::new(vx, vy, vz) + omega.cross(&r) - tip_omega.cross(&(c - d));
            SVector::<f64, 5>::new(d_dot.x, d_dot.y, d_dot.z, rates[0], rates[1])
        })?;
        for (k, (state, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
            let t = grid.start + grid.tau[k];
            let tip = Vector3::new(state[0], state[1], state[2]);
            let allowance = Vector3::new(spread[0], spread[1], spread[2]).norm();
            tips.record_allowed(t, (tip_at(k) - tip).norm(), allowance, &joints);
            rollers.record_allowed(t, q[3][k] - state[3], spread[3], &roller[0]);
            rollers.record_allowed(t, q[4][k] - state[4], spread[4], &roller[1]);
            // the defects summed over the plan: a drift too small to see on one interval
            let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
            tips.record_allowed(
                t,
                Vector3::new(drift[0], drift[1], drift[2]).norm(),
                Vector3::new(allowance[0], allowance[1], allowance[2]).norm(),
                &joints,
            );
            rollers.record_allowed(t, drift[3], allowance[3], &roller[0]);
            rollers.record_allowed(t, drift[4], allowance[4], &roller[1]);
        }
    }
    Ok([tips.finish(), rollers.finish()])
}
