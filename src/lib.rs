//! flathand: motion planning for robot hands with permanent rolling contacts, by differential flatness.
#![warn(missing_docs)]

pub mod error;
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
pub mod structures;
pub mod verification;

pub use error::{Error, Result};
pub use hand::Hand;
pub use plan::{plan_and_verify, Plan, Structure, Table, VerifiedPlan};
pub use verification::Report;
