//! flathand: motion planning for robot hands with permanent rolling contacts, by differential flatness.
#![warn(missing_docs)]

pub mod error;
pub mod integrate;
pub mod quadrature;
pub mod rotations;

pub use error::{Error, Result};
