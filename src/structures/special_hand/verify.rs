//! Verification of a special-hand plan from its exported columns (and the hand description).
//!
//! Nothing here calls the planner's kinematics, force distribution or torque formula: the object's
//! angular velocity and acceleration come from the exported RPY columns through
//! [`crate::rotations`], the tip centres from the exported joints through (44), the tip's angular
//! velocity from the exported roller rates, the torques from the finger dynamics written out again
//! below. The one exception is the re-integration, whose *inputs* are the planned object motion and
//! the planned roller rates (as the planar disc's re-integration takes the planned object motion),
//! and whose output — the tip centres and roller angles obtained by integrating the rolling
//! constraint with an adaptive Runge–Kutta method — is compared with the exported columns.

use super::surface::Surface;
use super::{tangent_basis, SpecialHandStructure};
use crate::plan::Plan;
use crate::rotations::{angular_acceleration, angular_velocity, rpy_matrix};
use crate::verification::{
    self, spatial_material_velocity, spatial_newton_euler, Check, ContactForces, Report, Residual,
    Standard, GRAVITY,
};
use crate::Result;
use nalgebra::{SVector, Vector2, Vector3};

/// Tolerance of the cosine columns against the exported forces and normals (dimensionless).
pub const COSINE_TOLERANCE: f64 = 1e-12;

/// Every check of a special-hand plan.
pub fn verify(structure: &SpecialHandStructure, plan: &Plan) -> Result<Report> {
    let mut report = verify_columns(structure, plan);
    for check in reintegration(structure, plan)? {
        report.push(check);
    }
    report.force_solver = plan.force_solver.clone();
    Ok(report)
}

/// Columns of one finger, read once.
struct FingerColumns {
    sigma: [Vec<f64>; 2],
    q: [Vec<f64>; 5],
    q_dot: [Vec<f64>; 5],
    q_ddot: [Vec<f64>; 5],
    contact: [Vec<f64>; 3],
    force: [Vec<f64>; 3],
    tau: [Vec<f64>; 5],
    cosine: Vec<f64>,
    tip: [Vec<f64>; 3],
    normal: [Vec<f64>; 3],
}

fn finger_columns(plan: &Plan, i: usize) -> FingerColumns {
    let col = |name: String| plan.trajectory.expect(&name);
    let axes = ["x", "y", "z"];
    FingerColumns {
        sigma: [1, 2].map(|j| col(format!("sigma{i}_{j}"))),
        q: [1, 2, 3, 4, 5].map(|j| col(format!("q{i}_{j}"))),
        q_dot: [1, 2, 3, 4, 5].map(|j| col(format!("q{i}_{j}_dot"))),
        q_ddot: [1, 2, 3, 4, 5].map(|j| col(format!("q{i}_{j}_ddot"))),
        contact: axes.map(|a| col(format!("c{i}_{a}"))),
        force: axes.map(|a| col(format!("f{i}_{a}"))),
        tau: [1, 2, 3, 4, 5].map(|j| col(format!("tau{i}_{j}"))),
        cosine: col(format!("cos_{i}")),
        tip: axes.map(|a| col(format!("d{i}_{a}"))),
        normal: axes.map(|a| col(format!("n{i}_{a}"))),
    }
}

fn vector(columns: &[Vec<f64>; 3], k: usize) -> Vector3<f64> {
    Vector3::new(columns[0][k], columns[1][k], columns[2][k])
}

/// The checks computed from the exported columns.
fn verify_columns(structure: &SpecialHandStructure, plan: &Plan) -> Report {
    let hand = structure.hand();
    let surface = structure.surface();
    let table = &plan.trajectory;
    let times = table.times();
    let col = |name: &str| table.expect(name);
    let position = [col("x_o"), col("y_o"), col("z_o")];
    let velocity = [col("x_o_dot"), col("y_o_dot"), col("z_o_dot")];
    let acceleration = [col("x_o_ddot"), col("y_o_ddot"), col("z_o_ddot")];
    let angles = [col("phi"), col("theta"), col("psi")];
    let rates = [col("phi_dot"), col("theta_dot"), col("psi_dot")];
    let accels = [col("phi_ddot"), col("theta_ddot"), col("psi_ddot")];
    let m = hand.fingers.len();
    let fingers: Vec<FingerColumns> = (1..=m).map(|i| finger_columns(plan, i)).collect();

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
         centre, the n_i columns against (77), relative to R",
    );
    let mut torques = Residual::standard(
        Standard::JointTorques,
        "exported torques against the finger dynamics of conventions.md (prismatic joints carrying \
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
            let c = vector(&fc.contact, k);
            let f = vector(&fc.force, k);
            let r = c - p;
            contacts[i] = (r, f);
            force_balance.scale_by(f.norm());
            moment_balance.scale_by(size * f.norm().max(mass * GRAVITY));

            // geometry
            let sigma = Vector2::new(fc.sigma[0][k], fc.sigma[1][k]);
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
            geometry.record(t, (d - vector(&fc.tip, k)).norm());
            geometry.record(t, (n - vector(&fc.normal, k)).norm() * size);
            let nearest = surface.closest_point(&(rotation.transpose() * (d - p)));
            geometry.record(t, (rotation * nearest - r).norm());
            geometry.scale_by(size);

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

            // torques (conventions.md)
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
            cosines.record(t, fc.cosine[k] - cosine);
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
        boundary(structure, plan),
        verification::derivative_consistency(table),
    ];
    let mut checks = checks;
    checks.extend(constraints.finish());
    Report::new("special_hand", times.len(), checks, summaries)
}

/// Start and goal against the hand description, and the vanishing derivatives of a rest-to-rest
/// plan at both ends.
fn boundary(structure: &SpecialHandStructure, plan: &Plan) -> Check {
    let hand = structure.hand();
    let surface = structure.surface();
    let table = &plan.trajectory;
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
    verification::boundary(table, 0, &borrow(&start), &mut residual);
    verification::boundary(table, table.rows() - 1, &borrow(&goal), &mut residual);
    residual.finish()
}

/// Re-integrates the rolling kinematics of every finger with an adaptive Runge–Kutta method
/// (DOP853) and compares with the exported tip centres (joints through (44)) and roller angles.
///
/// State of finger i: the tip centre $d_i$ and the roller angles $(q_{i4}, q_{i5})$. Inputs: the
/// planned object motion (its polynomials) and the planned roller rates. The contact is the surface
/// point closest to the tip centre, and rolling gives
/// $$\dot d_i = \dot p_o + \omega_o\times(c_i - p_o) - \omega_{\mathrm{tip},i}\times(c_i - d_i),
/// \qquad \omega_{\mathrm{tip},i} = \dot q_{i4} a_i + \dot q_{i5} b_i .$$
/// Neither the surface coordinates σ nor the tip-centre formula (44) of the planner is used: if the
/// roller rates of (69) were wrong, the integrated tip would leave the planned path.
fn reintegration(structure: &SpecialHandStructure, plan: &Plan) -> Result<[Check; 2]> {
    let hand = structure.hand();
    let surface = *structure.surface();
    let table = &plan.trajectory;
    let times = table.times();
    let size = surface.size();
    let mut tips = Residual::standard(
        Standard::Reintegration,
        "fingertip centres re-integrated from the rolling constraint with the planned object motion \
         and roller rates (adaptive Runge–Kutta, DOP853) against those of the exported joints (44), \
         relative to R",
    );
    let mut rollers = Residual::new(
        "roller_quadrature",
        "exported roller angles q_i4, q_i5 (Hermite–Lobatto quadrature of the rates of (69)) against \
         the same re-integration, relative to the largest roller angle (at least 1 rad)",
        verification::REINTEGRATION_TOLERANCE,
    );
    let mut states = Vec::with_capacity(times.len());
    for (i, finger) in hand.fingers.iter().enumerate() {
        let n = i + 1;
        let q: [Vec<f64>; 5] = std::array::from_fn(|j| table.expect(&format!("q{n}_{}", j + 1)));
        let base = Vector3::from(finger.base);
        let axes = finger.roller_axes.expect("validated").map(Vector3::from);
        let tip_at = |k: usize| base + Vector3::new(q[2][k], q[1][k], q[0][k]);
        let d0 = tip_at(0);
        let initial = SVector::<f64, 5>::new(d0.x, d0.y, d0.z, q[3][0], q[4][0]);
        let rhs = |t: f64, y: &SVector<f64, 5>| {
            let (Ok(object), Ok(rates)) = (structure.object_state(t), structure.roller_rates(i, t))
            else {
                return SVector::<f64, 5>::repeat(f64::NAN);
            };
            let p = object.position[0];
            let d = Vector3::new(y[0], y[1], y[2]);
            let local = object.rotation.transpose() * (d - p);
            let r = object.rotation * surface.closest_point(&local);
            let c = p + r;
            let tip_omega = rates[0] * axes[0] + rates[1] * axes[1];
            let d_dot = object.position[1] + object.omega.cross(&r) - tip_omega.cross(&(c - d));
            SVector::<f64, 5>::new(d_dot.x, d_dot.y, d_dot.z, rates[0], rates[1])
        };
        crate::integrate::integrate(
            rhs,
            &times,
            initial,
            &crate::integrate::OdeSettings::default(),
            &mut states,
        )?;
        for (k, state) in states.iter().enumerate() {
            let integrated = Vector3::new(state[0], state[1], state[2]);
            tips.record(times[k], (tip_at(k) - integrated).norm());
            rollers.record(times[k], q[3][k] - state[3]);
            rollers.record(times[k], q[4][k] - state[4]);
            rollers.scale_by(q[3][k].abs().max(q[4][k].abs()).max(1.0));
        }
    }
    tips.scale_by(size);
    Ok([tips.finish(), rollers.finish()])
}
