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
    #[error("cannot read {}: {}", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(&.source.to_string(), MAX_MESSAGE_CHARS))]
    Read {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The hand file is not valid TOML for its structure (unknown field, wrong type, missing key).
    #[error("{}: {}", one_line(.path, MAX_PATH_CHARS), one_line(.message, MAX_MESSAGE_CHARS))]
    Parse {
        /// The hand file (or `<string>` when parsed from memory).
        path: String,
        /// The parser's message, which names the key and the line.
        message: String,
    },
    /// A field of the hand description has a value the physics cannot accept.
    #[error("invalid `{}`: {}", one_line(.field, MAX_VALUE_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    InvalidField {
        /// Dotted path of the field in the hand file, e.g. `object.radius` or `fingers[1].tip_radius`.
        field: String,
        /// Why the value is refused and what would be accepted.
        reason: String,
    },
    /// The planner's formulas are singular at some time of the plan.
    #[error("singular configuration at t = {} s: {}", Time(*.time, 6), one_line(.reason, MAX_MESSAGE_CHARS))]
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
    #[error("singular configuration at t = {} s: {}", Time(*.time, 9), one_line(.reason, MAX_MESSAGE_CHARS))]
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
    #[error("infeasible contact forces at t = {} s: {}", Time(*.time, 4), one_line(.reason, MAX_MESSAGE_CHARS))]
    Infeasible {
        /// Time of the first infeasible sample, seconds.
        time: f64,
        /// Index of the contact (1-based, as in the output columns; 0 when no contact is singled out).
        contact: usize,
        /// Why no force can be found.
        reason: String,
    },
    /// A verification figure exceeds its tolerance: the plan is not trusted and is not written.
    #[error("verification failed: {} = {value:.3e} exceeds its tolerance {tolerance:.1e}", one_line(.check, MAX_MESSAGE_CHARS))]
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
    #[error("integration failed at t = {} s: {}", Time(*.time, 6), one_line(.reason, MAX_MESSAGE_CHARS))]
    Integration {
        /// Time reached by the integrator, seconds.
        time: f64,
        /// The integrator's message (see [`crate::integrate::OdeError`]).
        reason: String,
    },
    /// A plan directory (or one of its files) cannot be drawn: a missing file, a column or parameter
    /// that a picture needs, a structure the pictures do not know.
    #[error("cannot draw {}: {}", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    Figure {
        /// The plan directory or the file concerned.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// A time asked of a plan ([`crate::Plan::at`]) outside its interval $[t_I, t_F]$.
    #[error("t = {} s is outside the plan, which runs from {} s to {} s", Time(*.time, 6), Time(*.start, 6), Time(*.end, 6))]
    OutsidePlan {
        /// The time asked for, s.
        time: f64,
        /// $t_I$, s.
        start: f64,
        /// $t_F$, s.
        end: f64,
    },
    /// A column of a plan (in memory or read from a plan directory) is missing, duplicated or
    /// unusable for the checks.
    #[error("column `{}` {}", one_line(.column, MAX_VALUE_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    Column {
        /// The column's name as in the output contract (`docs/output-contract.md`).
        column: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A plan directory given to `flathand verify` cannot be used: a file is missing or does not
    /// follow the output contract.
    #[error("{}: {}", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    PlanDirectory {
        /// The directory or file concerned.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// The output directory could not be written.
    #[error("cannot write output {}: {}", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The output directory is refused before anything was written: a protected directory (`/`,
    /// `$HOME`, the current directory or a parent of it, the hand file's directory or a parent of it),
    /// or a non-empty directory that flathand did not write (without `--force`).
    #[error("refusing to write {}: it {}", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    OutputRefused {
        /// The output directory as given.
        path: PathBuf,
        /// Why, and what to do instead.
        reason: String,
    },
    /// Writing the output failed after the directory had started to change (a rename failed between
    /// two files): every file there is whole, some are of the new plan and some of the old one, and
    /// the marker lists them all; running the command again completes it.
    #[error("output {} left incomplete: {} (every file is whole; run again)", one_line(&.path.display().to_string(), MAX_PATH_CHARS), one_line(.reason, MAX_MESSAGE_CHARS))]
    OutputIncomplete {
        /// The file whose rename failed.
        path: PathBuf,
        /// What the operating system said.
        reason: String,
    },
}

impl Error {
    /// Exit code of the command-line tool for this error: 2 for bad input (hand file, configuration,
    /// forces, output path), 1 when a computed plan failed its own verification (a verification
    /// figure above tolerance, or a re-integration of the plan that failed), and 1 when an output was
    /// left incomplete ([`Error::OutputIncomplete`]: never 2 once the output has started to change).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Verification { .. }
            | Error::Integration { .. }
            | Error::OutputIncomplete { .. } => 1,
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

/// Largest number of characters of a value (a path, a field name) quoted in an error message; a
/// longer one is cut and ends with `…`.
pub const MAX_VALUE_CHARS: usize = 60;

/// Largest number of characters of a path in an error message; a longer one is cut and ends with
/// `…`.
pub const MAX_PATH_CHARS: usize = 200;

/// Largest number of characters of a reason or parser message in an error message; a longer one is
/// cut and ends with `…`. With the fixed words around them, an error line stays below about 600
/// characters whatever the input (a 50 MB string in a hand file included).
pub const MAX_MESSAGE_CHARS: usize = 400;

/// `text` as one line of at most `limit` characters: control characters (newlines, tabs, escape
/// sequences) are written as Rust escapes (`\n`, `\t`, `\u{1b}`), and a text longer than `limit`
/// characters is cut and ends with `…`. Error messages pass every value through it, so that a
/// message is always one line of bounded length.
pub fn one_line(text: &str, limit: usize) -> String {
    let mut out = String::with_capacity(text.len().min(4 * limit + 8));
    for (count, c) in text.chars().enumerate() {
        if count >= limit {
            out.push('…');
            return out;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A time in seconds for an error message: fixed-point with the given number of decimals below
/// 10⁹ s, scientific notation above (so that `start_time = 1e300` prints 13 characters, not 300
/// digits).
#[derive(Debug, Clone, Copy)]
pub struct Time(pub f64, pub usize);

impl std::fmt::Display for Time {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Time(t, decimals) = *self;
        if t.is_finite() && t.abs() < 1e9 {
            write!(f, "{t:.decimals$}")
        } else {
            write!(f, "{t:.decimals$e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_bounded_line() {
        let huge = "x".repeat(50_000_000);
        let error = Error::field("motion.samples", format!("is \"{huge}\"\nsecond line"));
        let line = error.to_string();
        assert!(line.chars().count() < 600, "{} characters", line.len());
        assert!(!line.contains('\n'));
        assert!(line.ends_with('…'));
        let error = Error::field("fingers[0]\nname", "has a\tnewline\r\u{1b}[31m");
        let line = error.to_string();
        assert_eq!(
            line,
            "invalid `fingers[0]\\nname`: has a\\tnewline\\r\\u{1b}[31m"
        );
    }

    #[test]
    fn large_times_are_printed_in_scientific_notation() {
        let error = Error::Integration {
            time: 1e300,
            reason: "x".into(),
        };
        assert_eq!(
            error.to_string(),
            "integration failed at t = 1.000000e300 s: x"
        );
        let error = Error::Singular {
            time: 0.25,
            reason: "y".into(),
        };
        assert_eq!(
            error.to_string(),
            "singular configuration at t = 0.250000 s: y"
        );
    }
}
