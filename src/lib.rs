//! flathand: motion planning for robot hands with permanent rolling contacts, by differential flatness.
//!
//! A robot hand moves an object through contacts that roll without slipping. Kiss, Lévine & Lantos
//! (IJRR 2002, seed 003) show that such hand-object structures are flat (planar ones, Proposition 2) or
//! Liouvillian (the spatial ones of Examples 1, 2 and 4): every variable — object pose, contact points,
//! joints, contact forces, joint torques — is a function of a (partially) flat output and its
//! derivatives, plus quadratures. flathand plans a motion by interpolating the flat output between a
//! start and a goal with the rest-to-rest polynomials (70), computes everything else from it without
//! integrating a differential equation, and then *verifies* the plan independently (Newton–Euler with
//! the exported forces, rolling velocities of both bodies, re-integration of the kinematics, boundary
//! conditions).
//!
//! # The library flow
//!
//! 1. A [`Hand`] is read from a hand file (TOML, `docs/hand-format.md`): parsed and checked against
//!    the physics, one variant per structure of the registry [`structures::REGISTRY`].
//! 2. [`structures::build`] resolves it (every default computed, nothing optional left) into its
//!    structure's planner, a [`Structure`]; [`Structure::plan`] computes the [`Plan`]: a [`Table`]
//!    of named columns, one row per sample, whose columns each structure declares once as a typed
//!    [`schema::Schema`].
//! 3. [`verification::verify`] checks the table from its columns and the description alone — the
//!    planner is not called — and returns a [`Report`]; [`plan_and_verify`] does 2 and 3 and fails
//!    when a check fails.
//! 4. [`output::write_plan`] writes the output contract (`trajectory.csv`, `torques.csv`,
//!    `plan.json`, `report.json`; `docs/output-contract.md`) without ever replacing what flathand
//!    did not write; [`verify_dir`] re-verifies such a directory from disk, whoever wrote it.
//! 5. [`figures`] draws a plan directory: the paper's Figures 8–13, the joint torques, an animation.
//!
//! A structure defined outside the crate implements [`structures::Description`] and gets steps 3
//! and 4 (`examples/custom_structure.rs`).
//!
//! # Example: lift and turn a disc with two fingers (Examples 3 and 5, Figure 8)
//!
//! ```
//! use flathand::schema::Schema;
//! use flathand::structures::planar_disc::PlanarDiscColumns;
//! use flathand::{output, plan_and_verify, verify_dir, Hand};
//!
//! let hand = Hand::from_toml_str(
//!     r#"
//!     structure = "planar_disc"
//!     [motion]
//!     duration = 1.0      # s
//!     samples = 201
//!     [object]
//!     mass = 0.2          # kg
//!     radius = 0.05       # m
//!     [hand]
//!     finger_spacing = 0.2
//!     [[fingers]]
//!     tip_radius = 0.01
//!     segment_masses = [0.3, 0.15]
//!     [[fingers]]
//!     tip_radius = 0.01
//!     segment_masses = [0.3, 0.15]
//!     [start]
//!     x_o = 0.10
//!     z_o = 0.10
//!     phi_o = 0.0
//!     contact_angles = ["5pi/4", "7pi/4"]   # 45° below the equator
//!     [goal]
//!     x_o = 0.12
//!     z_o = 0.13
//!     phi_o = "pi/6"
//!     "#,
//!     "<example>",
//! )?;
//! let verified = plan_and_verify(&hand)?;
//! let (plan, report) = (&verified.plan, &verified.report);
//!
//! // Every physics check of the structure passed within its documented tolerance…
//! assert!(report.passed);
//! let newton = report.check("newton_euler_force").expect("a dynamic structure checks (33)");
//! assert!(newton.relative <= newton.tolerance);
//! // …both fingers push on the disc all along (constraint (25))…
//! assert!(report.contact_forces.iter().all(|c| c.pushes_everywhere));
//! // …and the plan ends at the goal, at rest: the columns are read by their typed handles.
//! let columns = PlanarDiscColumns::resolve(plan.trajectory.names(), &())?;
//! let [[_, z, _], [_, z_dot, _], _] = columns.pose;
//! let last = plan.trajectory.rows() - 1;
//! assert!((plan.trajectory.value(last, z) - 0.13).abs() < 1e-12);
//! assert!(plan.trajectory.value(last, z_dot).abs() < 1e-12);
//!
//! // Written in the output contract, the plan verifies again from disk alone.
//! let dir = std::env::temp_dir().join(format!("flathand-doc-{}", std::process::id()));
//! output::write_plan(&dir, &verified)?;
//! assert!(verify_dir(&dir, &Default::default())?.passed);
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), flathand::Error>(())
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod error;
pub mod figures;
pub mod forces;
pub mod hand;
pub mod integrate;
pub mod interpolation;
pub mod jet;
pub mod mjcf;
pub mod nonholonomy;
pub mod output;
pub mod plan;
pub mod quadrature;
pub mod rotations;
pub mod schema;
mod singular;
pub mod structures;
pub mod sweep;
pub mod verification;

/// Everything a hand built in code and its plan need, in one import: `use flathand::prelude::*;`.
pub mod prelude {
    pub use crate::forces::FrictionCone;
    pub use crate::hand::{Angle, ForceMethod, Hand, Motion};
    pub use crate::plan::{plan_and_verify, Plan, Structure, Table, VerifiedPlan};
    pub use crate::schema::{Column, Schema};
    pub use crate::structures::planar_disc::{
        Disc, PlanarDiscColumns, PlanarDiscHand, PlanarFinger, PlanarHandLayout, PlanarPose,
        PlanarStart,
    };
    pub use crate::structures::special_hand::{
        SpecialFinger, SpecialHand, SpecialPose, SpecialStart, SphereObject,
    };
    pub use crate::structures::sphere_plane::{SpherePlaneHand, SpherePlanePlanner};
    pub use crate::structures::sphere_three_planes::{SpherePose, SphereThreePlanesHand};
    pub use crate::verification::{verify_dir, Report};
    pub use crate::{Error, Result};
}

pub use error::{Error, Result};
pub use hand::Hand;
pub use plan::{plan_and_verify, Evaluator, Plan, Structure, Table, VerifiedPlan};
pub use verification::{verify_dir, verify_dir_with, Report};
