//! flathand: motion planning for robot hands with permanent rolling contacts, by differential flatness.
#![warn(missing_docs)]

pub mod error;
pub mod nonholonomy;

pub use error::{Error, Result};
