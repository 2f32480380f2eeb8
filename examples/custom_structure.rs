//! A structure defined outside flathand: a cylinder rolling between two plates.
//!
//! A cylinder (a disc in the xz-plane) of radius R, mass m and inertia Θ = m R²/2 lies on a bottom
//! plate at z = 0 under a top plate at z = 2R. The plates translate along x, by x_b(t) and x_t(t),
//! and press the cylinder with a squeeze force N; it rolls on both without slipping. Rolling at the
//! bottom contact r_b = (0, −R) and the top one r_t = (0, R) reads, with the material velocity
//! ṗ + φ̇ (r_z, −r_x) of the cylinder (φ about +y, +z towards +x),
//!
//! ```text
//! ẋ_b = ẋ_o − R φ̇,   ẋ_t = ẋ_o + R φ̇,
//! ```
//!
//! so (x_o, φ) is a flat output: the plates follow algebraically, and Newton–Euler fixes the
//! tangential forces, f_tx + f_bx = m ẍ_o and R (f_tx − f_bx) = Θ φ̈, with f_bz = m g + N and
//! f_tz = −N. The work the plates do, W(t) = ∫ (f_bx ẋ_b + f_tx ẋ_t) dt, is an integral variable,
//! computed by Gauss–Legendre quadrature.
//!
//! From the library the structure gets the typed columns ([`flathand::schema`]), the rest-to-rest
//! interpolation ([`flathand::interpolation`]), the quadrature ([`flathand::quadrature`]), the
//! verification harness ([`flathand::verification`]: residuals with their tolerances, Newton–Euler,
//! material velocities, re-integration of the kinematics from the exported columns, boundary and
//! derivative checks), the output files of the contract ([`flathand::output::write_plan_files`]) and
//! `verify` of a plan directory ([`flathand::verification::directory::verify_dir_with`]). Nothing
//! of the checks calls the planner below.
//!
//! Run it with `cargo run --release --example custom_structure [OUT_DIR]`.

use flathand::hand::Motion;
use flathand::interpolation::{sample_times, Polynomial};
use flathand::output::{write_plan_files, WriteOptions};
use flathand::quadrature::{cumulative, GaussLegendre};
use flathand::schema::{derivative, Column, Layout, Schema};
use flathand::structures::Description;
use flathand::verification::directory::{verify_dir_with, VerifySettings};
use flathand::verification::sampled::{reintegrate, LocalTimes, Signal};
use flathand::verification::{
    boundary_columns, derivative_consistency, planar_material_velocity, planar_newton_euler,
    rest_columns, verify_description, Report, Residual, Standard, GRAVITY,
};
use flathand::{Result, Table};
use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The description: what a user writes (here in code; `plan.json` holds it as JSON).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CylinderBetweenPlates {
    /// Timing: duration, samples, κ.
    pub motion: Motion,
    /// Mass m of the cylinder, kg.
    pub mass: f64,
    /// Radius R, m.
    pub radius: f64,
    /// Squeeze N of the plates, N.
    pub squeeze: f64,
    /// Start (x_o m, φ rad).
    pub start: [f64; 2],
    /// Goal (x_o m, φ rad).
    pub goal: [f64; 2],
}

impl CylinderBetweenPlates {
    /// The moment of inertia of a uniform cylinder about its axis, kg m².
    fn inertia(&self) -> f64 {
        0.5 * self.mass * self.radius * self.radius
    }
}

/// The columns, named once.
pub struct Columns {
    t: Column,
    /// `x_o phi_o` and their `_dot`, `_ddot`: `[order][component]`.
    pose: [[Column; 2]; 3],
    /// `x_b x_t` and their `_dot`: `[order][plate]`.
    plates: [[Column; 2]; 2],
    /// `f_b_x f_b_z`, `f_t_x f_t_z`: force of each plate on the cylinder.
    forces: [[Column; 2]; 2],
    /// `work`: the work of the plates since t_I, J.
    work: Column,
}

impl Schema for Columns {
    type Shape = ();
    fn layout<L: Layout>(layout: &mut L, _: &()) -> Result<Self> {
        let t = layout.required("t")?;
        let mut pose = [[t; 2]; 3];
        for (order, slot) in pose.iter_mut().enumerate() {
            *slot = layout.all(["x_o", "phi_o"].map(|n| derivative(n, order)))?;
        }
        let mut plates = [[t; 2]; 2];
        for (order, slot) in plates.iter_mut().enumerate() {
            *slot = layout.all(["x_b", "x_t"].map(|n| derivative(n, order)))?;
        }
        Ok(Columns {
            t,
            pose,
            plates,
            forces: [
                layout.all(["f_b_x", "f_b_z"])?,
                layout.all(["f_t_x", "f_t_z"])?,
            ],
            work: layout.required("work")?,
        })
    }
}

/// Contact vectors from the centre: bottom plate, top plate.
fn contact_vectors(radius: f64) -> [Vector2<f64>; 2] {
    [Vector2::new(0.0, -radius), Vector2::new(0.0, radius)]
}

/// The plan: every column from the flat output (x_o, φ) and its derivatives, the work by quadrature.
pub fn plan(d: &CylinderBetweenPlates) -> Result<Table> {
    let m = &d.motion;
    let flat_output = [0, 1].map(|j| {
        Polynomial::rest_to_rest(m.start_time, m.duration, d.start[j], d.goal[j], m.kappa)
    });
    let [x, phi] = flat_output;
    let (x, phi) = (x?, phi?);
    let (c, names) = Columns::declare(&())?;
    let (radius, inertia) = (d.radius, d.inertia());
    // plate motion and tangential forces at time t
    let at = |t: f64| {
        let [xo, xo_dot, xo_ddot] = x.derivatives::<3>(t);
        let [ph, ph_dot, ph_ddot] = phi.derivatives::<3>(t);
        let (dx, dphi) = (xo - d.start[0], ph - d.start[1]);
        let plates = [
            [dx - radius * dphi, dx + radius * dphi],
            [xo_dot - radius * ph_dot, xo_dot + radius * ph_dot],
        ];
        let f_t = 0.5 * (d.mass * xo_ddot + inertia * ph_ddot / radius);
        let f_b = 0.5 * (d.mass * xo_ddot - inertia * ph_ddot / radius);
        (
            [[xo, ph], [xo_dot, ph_dot], [xo_ddot, ph_ddot]],
            plates,
            [f_b, f_t],
        )
    };
    let times = sample_times(m.start_time, m.duration, m.samples);
    let mut work = vec![0.0; times.len()];
    let power = |t: f64| {
        let (_, plates, tangential) = at(t);
        tangential[0] * plates[1][0] + tangential[1] * plates[1][1]
    };
    cumulative(&GaussLegendre::default(), power, &times, 0.0, &mut work);
    let mut table = Table::with_shared_names(names, times.len());
    for (k, &t) in times.iter().enumerate() {
        let (pose, plates, tangential) = at(t);
        let row = table.push_zeroed_row();
        row[c.t] = t;
        for order in 0..3 {
            for j in 0..2 {
                row[c.pose[order][j]] = pose[order][j];
            }
        }
        for order in 0..2 {
            for j in 0..2 {
                row[c.plates[order][j]] = plates[order][j];
            }
        }
        let normal = [d.mass * GRAVITY + d.squeeze, -d.squeeze];
        for i in 0..2 {
            row[c.forces[i][0]] = tangential[i];
            row[c.forces[i][1]] = normal[i];
        }
        row[c.work] = work[k];
    }
    Ok(table)
}

impl Description for CylinderBetweenPlates {
    fn name(&self) -> &'static str {
        "cylinder_between_plates"
    }

    fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The checks, from the columns alone.
    fn verify_table(&self, table: &Table) -> Result<Report> {
        let c = Columns::resolve(table.names(), &())?;
        let (mass, radius, inertia) = (self.mass, self.radius, self.inertia());
        let r = contact_vectors(radius);
        let mut force = Residual::standard(Standard::NewtonEulerForce, "m p̈ + m g e_z − Σ f_i");
        let mut moment = Residual::standard(Standard::NewtonEulerMoment, "Θ φ̈ − Σ r_i × f_i");
        let mut rolling = Residual::standard(
            Standard::RollingTangential,
            "tangential velocity of the cylinder's material point against the plate's",
        );
        let mut normal = Residual::standard(
            Standard::ContactNormalVelocity,
            "normal velocity of the cylinder's material point against the plate's",
        );
        let mut energy = Residual::new(
            "work_energy",
            "work of the plates (the integral column) against the change of kinetic energy",
            1e-9,
        );
        let kinetic = |k: usize| {
            let row = table.row(k);
            0.5 * mass * row[c.pose[1][0]].powi(2) + 0.5 * inertia * row[c.pose[1][1]].powi(2)
        };
        for k in 0..table.rows() {
            let row = table.row(k);
            let t = row[c.t];
            let v = Vector2::new(row[c.pose[1][0]], 0.0);
            let phi_dot = row[c.pose[1][1]];
            let a = Vector2::new(row[c.pose[2][0]], 0.0);
            let f = c.forces.map(|[x, z]| Vector2::new(row[x], row[z]));
            let (f_residual, m_residual) = planar_newton_euler(
                mass,
                inertia,
                &a,
                row[c.pose[2][1]],
                &[(r[0], f[0]), (r[1], f[1])],
            );
            force.record(t, f_residual);
            force.scale_by(f[0].norm().max(f[1].norm()));
            moment.record(t, m_residual);
            moment.scale_by(radius * f[0].norm().max(f[1].norm()));
            for i in 0..2 {
                let cylinder = planar_material_velocity(&v, phi_dot, &r[i]);
                let plate = Vector2::new(row[c.plates[1][i]], 0.0);
                rolling.record(t, (cylinder - plate).x);
                normal.record(t, (cylinder - plate).y);
                rolling.scale_by(v.norm() + radius * phi_dot.abs());
                normal.scale_by(v.norm() + radius * phi_dot.abs());
            }
            energy.record(t, row[c.work] - (kinetic(k) - kinetic(0)));
            energy.scale_by(row[c.work].abs() + kinetic(k));
        }

        // the plates re-integrated from the exported motion of the cylinder (rolling constraint)
        let grid = LocalTimes::of(table)?;
        let motion = [0, 1].map(|j| {
            Signal::from_columns(table, c.pose[0][j], Some(c.pose[1][j]), Some(c.pose[2][j]))
        });
        let exported: Vec<SVector<f64, 2>> = (0..table.rows())
            .map(|k| {
                SVector::<f64, 2>::new(
                    table.value(k, c.plates[0][0]),
                    table.value(k, c.plates[0][1]),
                )
            })
            .collect();
        let integrated = reintegrate(&grid, &exported, radius, |interpolant, time, _| {
            let [[_, x_dot], [_, phi_dot]] =
                Signal::at_all(motion.each_ref(), &grid, interpolant, time);
            let v = Vector2::new(x_dot, 0.0);
            SVector::<f64, 2>::from_fn(|i, _| planar_material_velocity(&v, phi_dot, &r[i]).x)
        })?;
        let mut reintegration = Residual::standard(
            Standard::Reintegration,
            "plate positions re-integrated from the rolling constraint against the exported ones",
        );
        reintegration.scale_by(radius);
        for (k, (state, spread)) in integrated.states.iter().zip(&integrated.spread).enumerate() {
            let defect = (state - exported[k]).norm();
            reintegration.record_allowed(table.value(k, c.t), defect, spread.norm(), "x_b, x_t");
        }

        let mut boundary = Residual::standard(Standard::Boundary, "start, goal and rest");
        let rest = rest_columns(table, self.motion.kappa);
        let with_unit = |(column, value)| (column, value, 1.0);
        let start: Vec<_> = c.pose[0]
            .into_iter()
            .zip(self.start)
            .map(with_unit)
            .chain(rest.clone())
            .collect();
        let goal: Vec<_> = c.pose[0]
            .into_iter()
            .zip(self.goal)
            .map(with_unit)
            .chain(rest)
            .collect();
        boundary_columns(table, c.t, 0, &start, &mut boundary);
        boundary_columns(table, c.t, table.rows() - 1, &goal, &mut boundary);

        let checks = vec![
            force.finish(),
            moment.finish(),
            rolling.finish(),
            normal.finish(),
            energy.finish(),
            reintegration.finish(),
            boundary.finish(),
            derivative_consistency(table),
        ];
        Ok(Report::new(self.name(), table.rows(), checks, Vec::new()))
    }
}

/// `plan.json`: the description with its `structure` key.
fn plan_json(d: &CylinderBetweenPlates) -> String {
    #[derive(Serialize)]
    struct Tagged<'a> {
        structure: &'static str,
        #[serde(flatten)]
        description: &'a CylinderBetweenPlates,
    }
    serde_json::to_string_pretty(&Tagged {
        structure: d.name(),
        description: d,
    })
    .expect("a description of numbers serialises")
}

/// Plans, checks, writes into `out` and re-verifies from disk; returns the report read back and
/// the report of a copy with the top plate's tangential force flipped (which must fail).
pub fn run(out: &Path) -> Result<(Report, Report)> {
    let description = CylinderBetweenPlates {
        motion: Motion {
            start_time: 0.0,
            duration: 2.0,
            samples: 401,
            kappa: 4,
        },
        mass: 0.5,
        radius: 0.03,
        squeeze: 2.0,
        start: [0.0, 0.0],
        goal: [0.05, std::f64::consts::PI],
    };
    let table = plan(&description)?;
    let report = verify_description(&description, &table)?;
    report.ensure_passed()?;
    write_plan_files(
        out,
        &plan_json(&description),
        &table,
        &report,
        &WriteOptions::default(),
    )?;
    let from_disk = verify_dir_with::<CylinderBetweenPlates>(out, &VerifySettings::default())?;

    let c = Columns::resolve(table.names(), &())?;
    let mut corrupted = table.clone();
    for k in 0..corrupted.rows() {
        let row = corrupted.row_mut(k);
        row[c.forces[1][0]] = -row[c.forces[1][0]];
    }
    let flipped = verify_description(&description, &corrupted)?;
    Ok((from_disk, flipped))
}

fn main() -> std::process::ExitCode {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("flathand-custom-structure"));
    match run(&out) {
        Ok((report, flipped)) => {
            println!("cylinder between plates: plan written to {}", out.display());
            for check in &report.checks {
                println!("  {check}");
            }
            let failed: Vec<&str> = flipped
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| c.name.as_str())
                .collect();
            println!("with the top plate's force flipped, these checks fail: {failed:?}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("custom_structure: {e}");
            std::process::ExitCode::from(e.exit_code() as u8)
        }
    }
}
