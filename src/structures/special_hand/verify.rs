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
use super::{tangent_basis, SpecialHand, SpecialHandColumns, SpecialHandStructure};
use crate::plan::Table;
use crate::rotations::{angular_acceleration, angular_velocity, rpy_matrix};
use crate::schema::{vector, Column, Schema};
use crate::verification::sampled::{reintegrate_systems, LocalTimes, Signal};
use crate::verification::{
    self, spatial_material_velocity, spatial_newton_euler, Check, ContactForces, Report, Residual,
    Standard, GRAVITY,
};
use crate::Result;
use nalgebra::{SVector, Vector2, Vector3};

/// Tolerance of the cosine columns against the exported forces and normals (dimensionless).
pub const COSINE_TOLERANCE: f64 = 1e-12;

/// Every check of a special-hand plan from its columns and the hand description alone (the model —
/// surface, inertia — is built from the description; the planner is never evaluated).
///
/// # Errors
/// The errors of [`SpecialHand::resolve`]; [`crate::Error::Column`] for a column the checks need
/// that the table lacks; [`crate::Error::Integration`] when the re-integration fails.
pub fn verify_table(hand: &SpecialHand, table: &Table) -> Result<Report> {
    let structure = &SpecialHandStructure::new(hand)?;
    let grid = LocalTimes::of(table)?;
    let columns = SpecialHandColumns::resolve(table.names(), &structure.hand().fingers.len())?;
    let mut report = verify_columns(structure, table, &columns)?;
    for check in reintegration(structure, table, &columns, &grid)? {
        report.push(check);
    }
    Ok(report)
}

/// The checks computed from the exported columns.
fn verify_columns(
    structure: &SpecialHandStructure,
    table: &Table,
    columns: &SpecialHandColumns,
) -> Result<Report> {
    let hand = structure.hand();
    let surface = structure.surface();
    let m = hand.fingers.len();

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
    let mut constraints = verification::ForceConstraints::new(&hand.forces);
    let mut contacts = vec![(Vector3::zeros(), Vector3::zeros()); m];

    // Torques of the prismatic joints are forces (N), those of the rollers moments (N m): each kind
    // is relative to its own largest value over the plan.
    let mut torque_scale = [mass * GRAVITY, size * mass * GRAVITY];
    for k in 0..table.rows() {
        for (j, &column) in columns
            .fingers
            .iter()
            .flat_map(|f| f.torques.iter().enumerate())
        {
            let kind = usize::from(j >= 3);
            torque_scale[kind] = torque_scale[kind].max(table.row(k)[column].abs());
        }
    }

    for k in 0..table.rows() {
        let row = table.row(k);
        let t = row[columns.t];
        let [p, v, a] = columns.position.map(|c| vector(row, c));
        let [x, x_dot, x_ddot] = columns.angles.map(|c| vector(row, c));
        let rotation = rpy_matrix(&x);
        let omega = angular_velocity(&x, &x_dot);
        let omega_dot = angular_acceleration(&x, &x_dot, &x_ddot);
        let inertia_base = rotation * inertia * rotation.transpose();
        let object_speed = v.norm() + omega.norm() * size;
        force_balance.scale_by(mass * GRAVITY);
        force_balance.scale_by(mass * a.norm());
        for (i, (fc, finger)) in columns.fingers.iter().zip(&hand.fingers).enumerate() {
            // the finger model, written out again from the hand description
            let [axis_a, axis_b] = finger.roller_axes.map(Vector3::from);
            let [m1, m2, m3] = finger.segment_masses;
            let tip = finger.tip_mass;
            let (m1, m2, m3) = (m1 + m2 + m3 + tip, m2 + m3 + tip, m3 + tip);
            let sigma = Vector2::from(fc.sigma[0].map(|c| row[c]));
            let c = match fc.contact {
                Some(contact) => vector(row, contact),
                None => p + rotation * surface.point(&sigma).value,
            };
            let f = vector(row, fc.force);
            let r = c - p;
            contacts[i] = (r, f);
            force_balance.scale_by(f.norm());
            moment_balance.scale_by(size * f.norm().max(mass * GRAVITY));

            // geometry
            let n = rotation * surface.inward_normal(&sigma).value;
            let [q, q_dot, q_ddot] = fc.joints.map(|c| c.map(|c| row[c]));
            let tau = fc.torques.map(|c| row[c]);
            let d = Vector3::from(finger.base) + Vector3::new(q[2], q[1], q[0]);
            let on_surface = rotation.transpose() * r - surface.point(&sigma).value;
            geometry.record(t, on_surface.norm());
            geometry.record(t, (d - (c - finger.tip_radius * n)).norm());
            if let Some(tip) = fc.tip {
                geometry.record(t, (d - vector(row, tip)).norm());
            }
            if let Some(normal) = fc.normal {
                geometry.record(t, (n - vector(row, normal)).norm() * size);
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
                Vector3::from(finger.base).norm(),
                finger.tip_radius,
            ]
            .into_iter()
            .chain(q[..3].iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
            geometry.scale_by(
                verification::rounding_floor(magnitude) / verification::GEOMETRY_TOLERANCE,
            );

            // rolling: material velocities of both bodies at the contact
            let d_dot = Vector3::new(q_dot[2], q_dot[1], q_dot[0]);
            let tip_omega = q_dot[3] * axis_a + q_dot[4] * axis_b;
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
            let moment = lever.cross(&f);
            let expected = [
                m1 * (q_ddot[0] + GRAVITY) + f.z,
                m2 * q_ddot[1] + f.y,
                m3 * q_ddot[2] + f.x,
                finger.tip_inertia * q_ddot[3] + axis_a.dot(&moment),
                finger.tip_inertia * q_ddot[4] + axis_b.dot(&moment),
            ];
            for (j, value) in expected.iter().enumerate() {
                let kind = usize::from(j >= 3);
                torques.record(t, (tau[j] - value) / torque_scale[kind]);
            }

            // power balance
            let actuator: f64 = (0..5).map(|j| tau[j] * q_dot[j]).sum();
            let energy_rate = m1 * q_dot[0] * (q_ddot[0] + GRAVITY)
                + m2 * q_dot[1] * q_ddot[1]
                + m3 * q_dot[2] * q_ddot[2]
                + finger.tip_inertia * (q_dot[3] * q_ddot[3] + q_dot[4] * q_ddot[4]);
            let delivered = f.dot(&tip_point);
            power.record(t, actuator - energy_rate - delivered);
            let terms: f64 = (0..5).map(|j| (tau[j] * q_dot[j]).abs()).sum();
            power.scale_by(terms + energy_rate.abs() + delivered.abs());

            // force summaries and Figure 13
            let normal_force = f.dot(&n);
            let tangential = (f - normal_force * n).norm();
            summaries[i].record(t, normal_force, tangential);
            constraints.record(t, normal_force, tangential);
            let norm = f.norm();
            let cosine = if norm > 0.0 { normal_force / norm } else { 0.0 };
            if let Some(exported) = fc.cosine {
                cosines.record(t, row[exported] - cosine);
            }
        }
        let (force_residual, moment_residual) =
            spatial_newton_euler(mass, &inertia_base, &a, &omega, &omega_dot, &contacts);
        force_balance.record(t, force_residual);
        moment_balance.record(t, moment_residual);
    }
    torques.scale_by(1.0);
    cosines.scale_by(1.0);

    let mut checks = vec![
        force_balance.finish(),
        moment_balance.finish(),
        rolling.finish(),
        separation.finish(),
        geometry.finish(),
        torques.finish(),
        power.finish(),
        cosines.finish(),
        boundary(structure, table, columns),
        verification::derivative_consistency(table),
    ];
    checks.extend(constraints.finish());
    Ok(Report::new("special_hand", table.rows(), checks, summaries))
}

/// Start and goal against the hand description, and the vanishing derivatives of a rest-to-rest
/// plan at both ends.
fn boundary(
    structure: &SpecialHandStructure,
    table: &Table,
    columns: &SpecialHandColumns,
) -> Check {
    let hand = structure.hand();
    let surface = structure.surface();
    let mut residual = Residual::standard(
        Standard::Boundary,
        "first and last samples against the start and goal of the hand file (pose, contact \
         coordinates, initial joints), and the vanishing velocities and accelerations of a \
         rest-to-rest plan",
    );
    let mut start: Vec<(Column, f64)> = Vec::new();
    let mut goal: Vec<(Column, f64)> = Vec::new();
    for k in 0..3 {
        start.push((columns.position[0][k], hand.start.position[k]));
        start.push((columns.angles[0][k], hand.start.orientation[k].radians()));
        goal.push((columns.position[0][k], hand.goal.position[k]));
        goal.push((columns.angles[0][k], hand.goal.orientation[k].radians()));
    }
    let rotation = rpy_matrix(&Vector3::from(hand.start.orientation.map(|a| a.radians())));
    let centre = Vector3::from(hand.start.position);
    for (i, (finger, fc)) in hand.fingers.iter().zip(&columns.fingers).enumerate() {
        for j in 0..2 {
            start.push((fc.sigma[0][j], hand.start.contacts[i][j].radians()));
            goal.push((fc.sigma[0][j], hand.goal.contacts[i][j].radians()));
            start.push((
                fc.joints[0][j + 3],
                hand.start_roller_angles[i][j].radians(),
            ));
        }
        // the initial joints that put the tip on the object at the start contact (44)
        let sigma = Vector2::from(hand.start.contacts[i].map(|a| a.radians()));
        let c = centre + rotation * surface.point(&sigma).value;
        let d = c - finger.tip_radius * rotation * surface.inward_normal(&sigma).value;
        let q = d - Vector3::from(finger.base);
        let joints = fc.joints[0];
        start.extend([(joints[0], q.z), (joints[1], q.y), (joints[2], q.x)]);
    }
    for order in 1..=hand.motion.kappa.min(2) {
        let fingers =
            (columns.fingers.iter()).flat_map(|f| f.sigma[order].iter().chain(&f.joints[order]));
        for &column in columns.position[order]
            .iter()
            .chain(&columns.angles[order])
            .chain(fingers)
        {
            start.push((column, 0.0));
            goal.push((column, 0.0));
        }
    }
    for (k, expected) in [(0, start), (table.rows() - 1, goal)] {
        let expected: Vec<_> = expected.into_iter().map(|(c, v)| (c, v, 1.0)).collect();
        verification::boundary_columns(table, columns.t, k, &expected, &mut residual);
    }
    residual.finish()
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
    columns: &SpecialHandColumns,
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
    // the object's motion with its rates and accelerations
    let signal = |[value, rate, acceleration]: [Column; 3]| {
        Signal::from_columns(table, value, Some(rate), Some(acceleration))
    };
    let position: [Signal; 3] =
        std::array::from_fn(|j| signal(columns.position.map(|order| order[j])));
    let angles: [Signal; 3] = std::array::from_fn(|j| signal(columns.angles.map(|order| order[j])));
    let pose = [
        &position[0],
        &position[1],
        &position[2],
        &angles[0],
        &angles[1],
        &angles[2],
    ];
    for k in 0..table.rows() {
        for fc in &columns.fingers {
            let [_, _, _, a, b] = fc.joints[0].map(|c| table.row(k)[c]);
            rollers.scale_by(a.abs().max(b.abs()).max(1.0));
        }
    }
    let names = table.names();
    // each finger's exported tip centre and roller angles, and its roller rates as signals
    struct Finger<'a> {
        joints: String,
        names: [&'a str; 5],
        q: [Vec<f64>; 5],
        base: Vector3<f64>,
        axes: [Vector3<f64>; 2],
        roller_rates: [Signal; 2],
        exported: Vec<SVector<f64, 5>>,
    }
    let fingers: Vec<Finger> = hand
        .fingers
        .iter()
        .zip(&columns.fingers)
        .enumerate()
        .map(|(i, (finger, fc))| {
            let [q, rates, accelerations] = fc.joints;
            let names = q.map(|c| names[c.index()].as_str());
            let [q1, q2, q3, _, _] = names;
            let q = q.map(|c| table.values(c));
            let base = Vector3::from(finger.base);
            let exported = (0..grid.tau.len())
                .map(|k| {
                    let d = base + Vector3::new(q[2][k], q[1][k], q[0][k]);
                    SVector::<f64, 5>::new(d.x, d.y, d.z, q[3][k], q[4][k])
                })
                .collect();
            Finger {
                joints: format!("tip of finger {} ({q1}, {q2}, {q3})", i + 1),
                names,
                q,
                base,
                axes: finger.roller_axes.map(Vector3::from),
                roller_rates: [3, 4]
                    .map(|j| Signal::from_columns(table, rates[j], Some(accelerations[j]), None)),
                exported,
            }
        })
        .collect();
    let exported: Vec<&[SVector<f64, 5>]> = fingers.iter().map(|f| f.exported.as_slice()).collect();
    // the object's motion, the input of every finger's rolling constraint: p_o, ṗ_o, R, ω
    let object = |interpolant, time| {
        let [[px, vx], [py, vy], [pz, vz], [phi, phi_dot], [theta, theta_dot], [psi, psi_dot]] =
            Signal::at_all(pose, grid, interpolant, time);
        let x = Vector3::new(phi, theta, psi);
        (
            Vector3::new(px, py, pz),
            Vector3::new(vx, vy, vz),
            rpy_matrix(&x),
            angular_velocity(&x, &Vector3::new(phi_dot, theta_dot, psi_dot)),
        )
    };
    let integrated = reintegrate_systems(
        grid,
        &exported,
        size,
        object,
        |i, (p, v, rotation, omega), interpolant, time, y| {
            let finger = &fingers[i];
            let rates = Signal::at_all(finger.roller_rates.each_ref(), grid, interpolant, time)
                .map(|[rate, _]| rate);
            let d = Vector3::new(y[0], y[1], y[2]);
            let local = rotation.transpose() * (d - p);
            let r = rotation * surface.closest_point(&local);
            let c = p + r;
            let tip_omega = rates[0] * finger.axes[0] + rates[1] * finger.axes[1];
            let d_dot = v + omega.cross(&r) - tip_omega.cross(&(c - d));
            SVector::<f64, 5>::new(d_dot.x, d_dot.y, d_dot.z, rates[0], rates[1])
        },
    )?;
    for (finger, integrated) in fingers.iter().zip(&integrated) {
        let (q, [_, _, _, q4, q5], joints) = (&finger.q, finger.names, &finger.joints);
        let tip_at = |k: usize| finger.base + Vector3::new(q[2][k], q[1][k], q[0][k]);
        for (k, (state, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
            let t = grid.start + grid.tau[k];
            let tip = Vector3::new(state[0], state[1], state[2]);
            let allowance = Vector3::new(spread[0], spread[1], spread[2]).norm();
            tips.record_allowed(t, (tip_at(k) - tip).norm(), allowance, joints);
            rollers.record_allowed(t, q[3][k] - state[3], spread[3], q4);
            rollers.record_allowed(t, q[4][k] - state[4], spread[4], q5);
            // the defects summed over the plan: a drift too small to see on one interval
            let (drift, allowance) = (&integrated.drift[k], &integrated.drift_spread[k]);
            tips.record_allowed(
                t,
                Vector3::new(drift[0], drift[1], drift[2]).norm(),
                Vector3::new(allowance[0], allowance[1], allowance[2]).norm(),
                joints,
            );
            rollers.record_allowed(t, drift[3], allowance[3], q4);
            rollers.record_allowed(t, drift[4], allowance[4], q5);
        }
    }
    Ok([tips.finish(), rollers.finish()])
}
