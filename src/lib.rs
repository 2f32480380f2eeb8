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
//! * [`Hand`] reads a hand file (TOML, `docs/hand-format.md`); [`plan_and_verify`] plans and checks it;
//!   [`output::write_plan`] writes the output contract (`trajectory.csv`, `torques.csv`, `plan.json`,
//!   `report.json`; `docs/output-contract.md`).
//! * [`figures`] draws a plan directory: the paper's Figures 8–13, the joint torques, an animation.
//!
//! # Example: lift and turn a disc with two fingers (Examples 3 and 5, Figure 8)
//!
//! ```
//! use flathand::{plan_and_verify, Hand};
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
//! // …and the plan ends at the goal, at rest.
//! let last = plan.trajectory.rows() - 1;
//! let z = plan.trajectory.expect("z_o");
//! let z_dot = plan.trajectory.expect("z_o_dot");
//! assert!((z[last] - 0.13).abs() < 1e-12 && z_dot[last].abs() < 1e-12);
//! println!("peak |τ1_1| = {:.3} N", plan.trajectory.expect("tau1_1")
//!     .iter().fold(0.0_f64, |m, v| m.max(v.abs())));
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
pub mod nonholonomy;
pub mod output;
pub mod plan;
pub mod quadrature;
pub mod rotations;
pub mod schema;
mod singular;
pub mod structures;
pub mod verification;

pub use error::{Error, Result};
pub use hand::Hand;
pub use plan::{plan_and_verify, Plan, Structure, Table, VerifiedPlan};
pub use verification::{verify_dir, Report};
