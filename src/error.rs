//! Errors of flathand.
//!
//! Bad input is an [`Error`]: a hand file that does not parse, a field with an impossible value, a
//! configuration where the planner's formulas are singular, a force problem with no solution. Every
//! variant carries what it concerns — the field, the time, the contact — so that the message tells the
//! user what to fix. A *numerical outcome* (a residual, a force margin) is not an error: it is a figure
//! of the [`crate::verification::Report`], and only a residual above its documented tolerance turns into
//! [`Error::Verification`].

use std::path::PathBuf;

/// Every way flathand can refuse to plan, verify or write.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The hand file is not valid TOML for its structure (unknown field, wrong type, missing key).
    #[error("{path}: {message}")]
    Parse {
        /// The hand file (or `<string>` when parsed from memory).
        path: String,
        /// The parser's message, which names the key and the line.
        message: String,
    },
    /// A field of the hand description has a value the physics cannot accept.
    #[error("invalid `{field}`: {reason}")]
    InvalidField {
        /// Dotted path of the field in the hand file, e.g. `object.radius` or `fingers[1].tip_radius`.
        field: String,
        /// Why the value is refused and what would be accepted.
        reason: String,
    },
    /// The planner's formulas are singular at some time of the plan.
    #[error("singular configuration at t = {time:.6} s: {reason}")]
    Singular {
        /// Time of the first singular sample, seconds.
        time: f64,
        /// Which formula degenerates and why.
        reason: String,
    },
    /// A singular set of the planner's formulas is met *between* two samples: a continuous singular
    /// function of time (the roller-plane condition $n_i\cdot(a_i\times b_i)$ of a finger's rolling
    /// system (69), cos θ of the RPY chart) changes sign, or comes within its tolerance of zero,
    /// although it is above the tolerance at every sample. Found by bounding the function along the
    /// whole interval (`docs/special-hand.md`, "Singular sets between samples").
    #[error("singular configuration at t = {time:.9} s: {reason}")]
    SingularSet {
        /// Where the function vanishes (the crossing, to the resolution of f64) or is below its
        /// tolerance, seconds.
        time: f64,
        /// The finger concerned, 1-based as in the output columns; 0 for the object.
        finger: usize,
        /// The singular function, as in the message: `n·(a×b)` or `cos θ`.
        quantity: String,
        /// The function's value at `time` (dimensionless).
        value: f64,
        /// Which formula degenerates, between which samples, and how to avoid it.
        reason: String,
    },
    /// No admissible contact force exists at some time of the plan.
    #[error("infeasible contact forces at t = {time:.4} s: {reason}")]
    Infeasible {
        /// Time of the first infeasible sample, seconds.
        time: f64,
        /// Index of the contact (1-based, as in the output columns; 0 when no contact is singled out).
        contact: usize,
        /// Why no force can be found.
        reason: String,
    },
    /// A verification figure exceeds its tolerance: the plan is not trusted and is not written.
    #[error("verification failed: {check} = {value:.3e} exceeds its tolerance {tolerance:.1e}")]
    Verification {
        /// Name of the check as in `report.json`.
        check: String,
        /// The measured figure.
        value: f64,
        /// The documented tolerance.
        tolerance: f64,
    },
    /// The independent integrator of the verification ([`crate::integrate::integrate`]) could not
    /// re-integrate the planned kinematics: step-size underflow, too many steps or a non-finite
    /// state, typically because the planned inputs drive the state into a singularity.
    #[error("integration failed at t = {time:.6} s: {reason}")]
    Integration {
        /// Time reached by the integrator, seconds.
        time: f64,
        /// The integrator's message (see [`crate::integrate::OdeError`]).
        reason: String,
    },
    /// A plan directory (or one of its files) cannot be drawn: a missing file, a column or parameter
    /// that a picture needs, a structure the pictures do not know.
    #[error("cannot draw {path}: {reason}")]
    Figure {
        /// The plan directory or the file concerned.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// The output directory could not be written.
    #[error("cannot write output {path}: {reason}")]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

impl Error {
    /// Exit code of the command-line tool for this error: 2 for bad input (hand file, configuration,
    /// forces, output path), 1 when a computed plan failed its own verification (a verification
    /// figure above tolerance, or a re-integration of the plan that failed).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Verification { .. } | Error::Integration { .. } => 1,
            _ => 2,
        }
    }

    /// Shorthand for [`Error::InvalidField`].
    pub fn field(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidField {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Result with flathand's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
