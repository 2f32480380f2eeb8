//! Hand description files: what a user writes to describe a hand-object structure and its task.
//!
//! A hand file is TOML. Its top-level key `structure` names the hand-object structure (HOS); the other
//! tables are those of that structure (see `docs/hand-format.md` for every field). Parsing is strict:
//! an unknown field, a missing one or a wrong type is an [`Error::Parse`] naming the key and the line;
//! a value the physics cannot accept is an [`Error::InvalidField`] naming the field and the reason.
//!
//! Angles may be written as numbers (radians) or as short expressions in the paper's style: `"7pi/6"`,
//! `"-π/3"`, `"pi"`, `"30 deg"`, `"45°"` (see [`Angle`]).
//!
//! A [`Hand`] holds what the file says: an optional field left out stays `None`, and nothing in it is
//! ever changed by flathand. Each structure's `resolve` computes the defaults from the current
//! values (so a hand edited in code resolves anew) into a resolved type with no `Option` left, and
//! its `description()` writes every default out — what `plan.json` holds (`Plan::hand` is that description).

use crate::{Error, Result};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

pub use crate::structures::planar_disc::PlanarDiscHand;
pub use crate::structures::special_hand::SpecialHand;
pub use crate::structures::sphere_plane::SpherePlaneHand;
pub use crate::structures::sphere_three_planes::SphereThreePlanesHand;

/// A hand description: one variant per hand-object structure, selected by the `structure` key.
///
/// Serialised (to `plan.json`) with the `structure` key first and the variant's fields after it.
/// Read with [`Hand::from_toml_str`] or [`Hand::from_file`], which select the variant by `structure`
/// and then parse the file directly as that variant, so that errors keep their line and column.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "structure", rename_all = "snake_case")]
pub enum Hand {
    /// The planar two-finger hand holding a disc (Examples 3 and 5 of seed 003).
    PlanarDisc(PlanarDiscHand),
    /// A sphere rolling on a moving plane (Example 1, Section 4.2 of seed 003).
    SpherePlane(SpherePlaneHand),
    /// A sphere between three moving planes (Example 2, Section 4.3 of seed 003).
    SphereThreePlanes(SphereThreePlanesHand),
    /// The hand with special morphology: spherical trackball fingertips holding a sphere (Examples
    /// 4 and 6 of seed 003).
    SpecialHand(SpecialHand),
}

impl Hand {
    /// Parses a hand description from TOML text; `origin` names the text in error messages (a path or
    /// `<string>`). The result is checked against the physics ([`Hand::validate`]); its optional
    /// fields stay as the text gives them.
    ///
    /// A text longer than [`MAX_HAND_FILE_BYTES`] is refused before it is parsed.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Hand> {
        if text.len() as u64 > MAX_HAND_FILE_BYTES {
            return Err(Error::Parse {
                path: origin.to_string(),
                message: format!(
                    "is {} bytes, more than the {} bytes (1 MiB) a hand description may have",
                    text.len(),
                    MAX_HAND_FILE_BYTES
                ),
            });
        }
        #[derive(Deserialize)]
        struct Head {
            structure: Option<toml::Spanned<String>>,
        }
        let head: Head = toml::from_str(text).map_err(|e| parse_error(&e, text, origin))?;
        let Some(name) = head.structure else {
            return Err(Error::field(
                "structure",
                format!(
                    "is missing: the hand file must start with `structure = \"…\"`, one of {}",
                    crate::structures::names()
                ),
            ));
        };
        // The variant's tables are parsed from the text itself, with the `structure` line blanked
        // (same length, so that line and column numbers stay those of the user's file).
        let span = name.span();
        let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
        let mut body = String::with_capacity(text.len());
        body.push_str(&text[..line_start]);
        body.extend(text[line_start..span.end].chars().map(|_| ' '));
        body.push_str(&text[span.end..]);
        let parse = |e: toml::de::Error| parse_error(&e, text, origin);
        let entry = crate::structures::find(name.get_ref()).ok_or_else(|| {
            Error::field(
                "structure",
                format!(
                    "is \"{}\", which is not a structure flathand knows; expected one of {}",
                    crate::error::one_line(name.get_ref(), crate::error::MAX_VALUE_CHARS),
                    crate::structures::names()
                ),
            )
        })?;
        let hand = (entry.parse_toml)(&body).map_err(parse)?;
        hand.validate()?;
        Ok(hand)
    }

    /// Reads, parses and validates a hand file.
    ///
    /// Only a regular file of at most [`MAX_HAND_FILE_BYTES`] bytes of UTF-8 text is read: a
    /// device (`/dev/zero`), a named pipe or a directory is refused before it is opened, and a
    /// larger file is refused after reading at most one byte more than the limit (so that a file
    /// that grows while it is read is refused too). These are [`Error::Read`] (exit code 2).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Hand> {
        let text = read_hand_file(path.as_ref())?;
        Self::from_toml_str(&text, &path.as_ref().display().to_string())
    }

    /// Checks every value against the physics (by resolving the description; the hand itself is
    /// not changed).
    pub fn validate(&self) -> Result<()> {
        self.description().validate()
    }

    /// The structure's name as written in the hand file (`planar_disc`, …).
    pub fn structure_name(&self) -> &'static str {
        self.description().name()
    }

    /// The description of whichever structure this is, behind the registry's trait (the one
    /// `match` over the variants; every other dispatch goes through it).
    pub fn description(&self) -> &dyn crate::structures::Plannable {
        match self {
            Hand::PlanarDisc(h) => h,
            Hand::SpherePlane(h) => h,
            Hand::SphereThreePlanes(h) => h,
            Hand::SpecialHand(h) => h,
        }
    }

    /// The timing of the plan (the `[motion]` table).
    pub fn motion(&self) -> &Motion {
        self.description().motion()
    }

    /// The planar disc description, if this is one.
    pub fn as_planar_disc(&self) -> Option<&PlanarDiscHand> {
        #[allow(unreachable_patterns)]
        match self {
            Hand::PlanarDisc(h) => Some(h),
            _ => None,
        }
    }

    /// How the contact forces are chosen, for structures with dynamics.
    pub fn force_method(&self) -> Option<&ForceMethod> {
        self.description().force_method()
    }

    /// The resolved description as pretty JSON (the content of `plan.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a hand description always serialises")
    }
}

macro_rules! from_description {
    ($($variant:ident($description:ty)),* $(,)?) => {$(
        impl From<$description> for Hand {
            fn from(description: $description) -> Hand {
                Hand::$variant(description)
            }
        }
    )*};
}

from_description!(
    PlanarDisc(PlanarDiscHand),
    SpherePlane(SpherePlaneHand),
    SphereThreePlanes(SphereThreePlanesHand),
    SpecialHand(SpecialHand),
);

/// Largest hand file flathand reads, bytes (1 MiB): the shipped hand files are below 6 kB, and a
/// hand of the largest accepted size ([`MAX_FINGERS`] fingers) is below 100 kB.
pub const MAX_HAND_FILE_BYTES: u64 = 1 << 20;

/// Reads the hand file `path` as text, refusing what is not a regular file of at most
/// [`MAX_HAND_FILE_BYTES`] bytes of UTF-8 (see [`Hand::from_file`]).
pub fn read_hand_file(path: &Path) -> Result<String> {
    use std::io::Read;
    let refuse = |reason: String| Error::Read {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, reason),
    };
    let io_error = |source| Error::Read {
        path: path.to_path_buf(),
        source,
    };
    let regular = |metadata: &std::fs::Metadata| -> Result<()> {
        if metadata.is_file() {
            Ok(())
        } else {
            Err(refuse(format!(
                "is not a regular file ({}); a hand file is a TOML text file of at most 1 MiB",
                if metadata.is_dir() {
                    "a directory"
                } else {
                    "a device, pipe or socket"
                }
            )))
        }
    };
    // Checked before opening: opening a named pipe would wait for a writer.
    regular(&std::fs::metadata(path).map_err(io_error)?)?;
    let file = std::fs::File::open(path).map_err(io_error)?;
    regular(&file.metadata().map_err(io_error)?)?;
    let mut bytes = Vec::new();
    file.take(MAX_HAND_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_error)?;
    if bytes.len() as u64 > MAX_HAND_FILE_BYTES {
        return Err(refuse(format!(
            "is larger than {MAX_HAND_FILE_BYTES} bytes (1 MiB), the limit of a hand file"
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        refuse(format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A TOML error as one line: `file:line:column: message (in `the line`)`.
fn parse_error(error: &toml::de::Error, text: &str, origin: &str) -> Error {
    // The parser's message may quote a value of any length: it is cut to 200 characters, so that
    // the line of the file still fits in the error's line.
    let message = crate::error::one_line(&error.message().trim().replace('\n', " "), 200);
    let message = match error.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let line = text[..start].matches('\n').count() + 1;
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let column = text[line_start..start].chars().count() + 1;
            let line_text = crate::error::one_line(
                text[line_start..].lines().next().unwrap_or("").trim(),
                crate::error::MAX_VALUE_CHARS,
            );
            match key_at(text, line_start, start) {
                Some(key) => {
                    format!("line {line}, column {column}: `{key}`: {message} (in `{line_text}`)")
                }
                None => format!("line {line}, column {column}: {message} (in `{line_text}`)"),
            }
        }
        None => message,
    };
    Error::Parse {
        path: origin.to_string(),
        message,
    }
}

/// The dotted key (`fingers[1].segment_masses`, `motion.samples`) of the value at byte `start` of
/// `text`, whose line begins at `line_start`, when that line is `key = value` with the value at
/// `start` and the key is bare; the table is that of the last header (`[start]`, `[[fingers]]`,
/// counted) before the line. `None` otherwise (the message then has the line and column only).
fn key_at(text: &str, line_start: usize, start: usize) -> Option<String> {
    let before = &text[line_start..start];
    let (key, _) = before.split_once('=')?;
    let key = key.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
    };
    if !bare(key) {
        return None;
    }
    let mut table = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    for header in text[..line_start].lines().map(str::trim) {
        if let Some(name) = header
            .strip_prefix("[[")
            .and_then(|h| h.split_once("]]"))
            .map(|(name, _)| name.trim())
        {
            if !bare(name) {
                return None;
            }
            let index = match counts.iter_mut().find(|(n, _)| n == name) {
                Some((_, count)) => {
                    *count += 1;
                    *count - 1
                }
                None => {
                    counts.push((name.to_string(), 1));
                    0
                }
            };
            table = format!("{name}[{index}].");
        } else if let Some(name) = header
            .strip_prefix('[')
            .and_then(|h| h.split_once(']'))
            .map(|(name, _)| name.trim())
        {
            if !bare(name) {
                return None;
            }
            table = format!("{name}.");
        }
    }
    Some(format!("{table}{key}"))
}

/// Timing of a plan, shared by every structure: the `[motion]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Start time $t_I$, seconds (default 0).
    #[serde(default)]
    pub start_time: f64,
    /// Travelling duration $T = t_F - t_I$, seconds; positive.
    pub duration: f64,
    /// Number of equally spaced samples, both ends included; at least
    /// [`crate::verification::MIN_SAMPLES`] (9; default 1001).
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Number κ of derivatives of the flat output that vanish at both ends, (70) (default 4, as in
    /// Figure 8).
    #[serde(default = "default_kappa")]
    pub kappa: usize,
}

fn default_samples() -> usize {
    1001
}

fn default_kappa() -> usize {
    4
}

/// Largest number of samples a plan may ask for (10⁷); in practice the memory budget
/// ([`MEMORY_BUDGET_BYTES`], [`Motion::check_memory`]) refuses fewer, depending on the structure's
/// number of columns.
pub const MAX_SAMPLES: usize = 10_000_000;

/// Range of the travelling duration T, seconds: from 1 ms (a faster motion of a hand is not
/// physical, and the polynomial's derivatives grow as T⁻ᵏ) to 10⁵ s (about a day).
pub const DURATION_RANGE: Range = Range::new(1e-3, 1e5, "s");

/// Largest |start_time| (= |t_I|), seconds: 10¹⁰ s (about 317 years) leaves room for Unix times
/// (1.7·10⁹ s in 2024). See also [`TIME_RESOLUTION_FACTOR`].
pub const MAX_START_TIME: f64 = 1e10;

/// The sample spacing T / (samples − 1) must be at least this many times the f64 resolution
/// ε·max(|t_I|, |t_F|) (ε = 2⁻⁵²) of the sample times, so that every sample time is represented to
/// 0.1 % of the spacing (and successive times are distinct).
pub const TIME_RESOLUTION_FACTOR: f64 = 1e3;

/// Estimate of the memory a plan needs per value of its trajectory table, in units of one f64: the
/// table itself, the verification's copies and the output buffers. Measured peak resident memory of
/// `flathand plan` at 200 001 samples: 3.8 (planar_disc), 4.0 (sphere_plane,
/// sphere_three_planes), 4.3 (special_hand, also with friction cones) times rows × columns × 8
/// bytes; 5 is the rounded-up bound.
pub const MEMORY_FACTOR: f64 = 5.0;

/// Largest memory a plan may need by the estimate of [`Motion::check_memory`]: 2 GiB.
pub const MEMORY_BUDGET_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;

impl Motion {
    /// A motion of `duration` seconds from t = 0 with the defaults of a hand file: 1001 samples,
    /// κ = 4.
    pub fn new(duration: f64) -> Motion {
        Motion {
            start_time: 0.0,
            duration,
            samples: default_samples(),
            kappa: default_kappa(),
        }
    }

    /// Validates the timing fields; `prefix` is the table name used in error messages.
    ///
    /// Refused: a duration outside [`DURATION_RANGE`], |start_time| above [`MAX_START_TIME`], fewer
    /// than 2 or more than [`MAX_SAMPLES`] samples, a sample spacing below
    /// [`TIME_RESOLUTION_FACTOR`] times the time resolution at the ends, κ above
    /// [`crate::interpolation::MAX_KAPPA`].
    ///
    /// An accepted duration is rounded to the grid of f64 times at the end: T becomes
    /// $\mathrm{fl}(t_I + T) - t_I$, so that $t_I + T$ is exactly the last sample time and the
    /// planners reach the goal there (a change of at most ε|t_F|/2, below 10⁻³ of the sample
    /// spacing by the time-resolution condition; none when t_I = 0).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        self.resolve(prefix).map(drop)
    }

    /// [`Motion::validate`], returning the motion with its duration rounded to the grid of f64
    /// times at the end (what a structure's resolved hand plans with).
    pub fn resolve(&self, prefix: &str) -> Result<Motion> {
        let mut motion = self.clone();
        motion.check_and_round(prefix)?;
        Ok(motion)
    }

    fn check_and_round(&mut self, prefix: &str) -> Result<()> {
        finite(format_args!("{prefix}.start_time"), self.start_time)?;
        if self.start_time.abs() > MAX_START_TIME {
            return Err(Error::field(
                format!("{prefix}.start_time"),
                format!(
                    "is {:e} s; |start_time| ≤ {MAX_START_TIME:e} s is supported (times further \
                     from 0 lose the resolution the samples need)",
                    self.start_time
                ),
            ));
        }
        positive(&format!("{prefix}.duration"), self.duration)?;
        in_range(
            format_args!("{prefix}.duration"),
            self.duration,
            &DURATION_RANGE,
        )?;
        if self.samples < crate::verification::MIN_SAMPLES {
            return Err(Error::field(
                format!("{prefix}.samples"),
                format!(
                    "is {}; a plan needs at least {} samples (both ends included), the fewest \
                     its checks between samples can work with",
                    self.samples,
                    crate::verification::MIN_SAMPLES
                ),
            ));
        }
        if self.samples > MAX_SAMPLES {
            return Err(Error::field(
                format!("{prefix}.samples"),
                format!("is {}; at most {MAX_SAMPLES} are supported", self.samples),
            ));
        }
        let spacing = self.duration / (self.samples - 1) as f64;
        let resolution = f64::EPSILON * self.start_time.abs().max(self.end_time().abs());
        if spacing < TIME_RESOLUTION_FACTOR * resolution {
            return Err(Error::field(
                format!("{prefix}.start_time"),
                format!(
                    "is {:e} s: the sample spacing T/(samples − 1) = {spacing:.3e} s is less than \
                     {TIME_RESOLUTION_FACTOR:e} times the resolution {resolution:.3e} s of the \
                     sample times; use a start_time closer to 0 or fewer samples",
                    self.start_time
                ),
            ));
        }
        if self.kappa > crate::interpolation::MAX_KAPPA {
            return Err(Error::field(
                format!("{prefix}.kappa"),
                format!(
                    "is {}; at most {} vanishing derivatives are supported",
                    self.kappa,
                    crate::interpolation::MAX_KAPPA
                ),
            ));
        }
        // fl(t_I + T) − t_I is exact when t_I and t_F are within a factor of two (Sterbenz);
        // otherwise |t_I| is small against T and the end time is represented to ε T already
        let rounded = (self.start_time + self.duration) - self.start_time;
        if self.start_time + rounded == self.start_time + self.duration {
            self.duration = rounded;
        }
        Ok(())
    }

    /// Refuses, naming `{prefix}.samples`, a plan whose trajectory of `columns` columns (`t`
    /// included) would need more than [`MEMORY_BUDGET_BYTES`] by the estimate samples × columns ×
    /// 8 bytes × [`MEMORY_FACTOR`].
    pub fn check_memory(&self, prefix: &str, columns: usize) -> Result<()> {
        let per_sample = columns as f64 * 8.0 * MEMORY_FACTOR;
        let bytes = self.samples as f64 * per_sample;
        if bytes > MEMORY_BUDGET_BYTES {
            const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
            return Err(Error::field(
                format!("{prefix}.samples"),
                format!(
                    "is {}: the plan ({columns} columns) would need about {:.1} GiB of memory \
                     (samples × columns × 8 bytes × {MEMORY_FACTOR}), more than the limit of {} \
                     GiB; at most {} samples fit",
                    self.samples,
                    bytes / GIB,
                    MEMORY_BUDGET_BYTES / GIB,
                    (MEMORY_BUDGET_BYTES / per_sample).floor()
                ),
            ));
        }
        Ok(())
    }

    /// The final time $t_F = t_I + T$.
    pub fn end_time(&self) -> f64 {
        self.start_time + self.duration
    }
}

/// How the contact forces are chosen among those that balance the object: the `[forces]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceMethod {
    /// The minimum-norm forces $f = B^T (B B^T)^{-1} w$ of (73)–(74): no internal (squeezing) force.
    MinNorm {},
    /// Forces inside friction cones with a smallest normal force, by a second-order-cone program per
    /// sample (Clarabel); see [`crate::forces::FrictionCone`].
    FrictionCone(crate::forces::FrictionCone),
}

impl Default for ForceMethod {
    fn default() -> Self {
        ForceMethod::MinNorm {}
    }
}

/// An angle in radians, read from a number or from an expression such as `"7pi/6"`, `"-π/3"`,
/// `"2*pi/3"`, `"30 deg"` or `"45°"`. It is written back (to `plan.json`) as a number of radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Angle(pub f64);

impl Angle {
    /// The angle in radians.
    pub fn radians(self) -> f64 {
        self.0
    }

    /// Parses an angle expression (see the type's documentation). Refused: text that is none of
    /// the accepted forms, a number in it that is not finite (`"pi/inf"`, `"1e400"`), and a value
    /// outside ±[`MAX_ANGLE`].
    pub fn parse(text: &str) -> std::result::Result<Angle, String> {
        let compact: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let quoted = crate::error::one_line(text, crate::error::MAX_VALUE_CHARS);
        let bad = || {
            format!(
                "cannot read the angle \"{quoted}\": write radians (0.5), a multiple of pi \
                 (\"7pi/6\", \"-pi/3\", \"2*pi/3\") or degrees (\"30 deg\"), with finite numbers"
            )
        };
        if compact.is_empty() {
            return Err(bad());
        }
        let degrees = compact
            .strip_suffix("deg")
            .or_else(|| compact.strip_suffix('°'));
        if let Some(number) = degrees {
            let value = parse_fraction(number).ok_or_else(bad)?;
            return Angle::checked(value.to_radians()).map_err(|_| bad_value(&quoted));
        }
        let pi_at = compact
            .find("pi")
            .map(|i| (i, 2))
            .or_else(|| compact.find('π').map(|i| (i, 'π'.len_utf8())));
        let value = match pi_at {
            None => parse_fraction(&compact).ok_or_else(bad)?,
            Some((at, len)) => {
                let before = compact[..at].trim_end_matches('*');
                let after = &compact[at + len..];
                let factor = match before {
                    "" | "+" => 1.0,
                    "-" => -1.0,
                    other => finite_number(other).ok_or_else(bad)?,
                };
                let divisor = if after.is_empty() {
                    1.0
                } else {
                    after
                        .strip_prefix('/')
                        .and_then(finite_number)
                        .filter(|d| *d != 0.0)
                        .ok_or_else(bad)?
                };
                factor * std::f64::consts::PI / divisor
            }
        };
        Angle::checked(value).map_err(|_| bad_value(&quoted))
    }

    /// The angle `radians` if it is finite and within ±[`MAX_ANGLE`].
    pub fn checked(radians: f64) -> std::result::Result<Angle, String> {
        if radians.is_finite() && radians.abs() <= MAX_ANGLE {
            Ok(Angle(radians))
        } else {
            Err(bad_value(&format!("{radians:e}")))
        }
    }
}

/// Largest |angle| accepted, radians (about 159 turns): beyond it the sine and cosine of the
/// angle lose digits (an angle of 10¹⁶ rad has no meaningful sine in f64).
pub const MAX_ANGLE: f64 = 1e3;

fn bad_value(quoted: &str) -> String {
    format!("the angle {quoted} is not a finite number of radians within ±{MAX_ANGLE:e} rad")
}

/// `text` as a finite number (`"inf"`, `"NaN"` and overflowing numbers such as `"1e400"` are
/// refused).
fn finite_number(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// `a` or `a/b` as a finite number.
fn parse_fraction(text: &str) -> Option<f64> {
    let value = match text.split_once('/') {
        None => finite_number(text)?,
        Some((a, b)) => {
            let (a, b) = (finite_number(a)?, finite_number(b)?);
            if b == 0.0 {
                return None;
            }
            a / b
        }
    };
    value.is_finite().then_some(value)
}

impl Serialize for Angle {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_f64(self.0)
    }
}

impl<'de> Deserialize<'de> for Angle {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Angle, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Angle;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "an angle: radians as a number, or a string such as \"7pi/6\" or \"30 deg\"",
                )
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Angle, E> {
                // A non-finite number (TOML `inf`, `nan`) is left to validation, whose `finite`
                // check names the field; a finite one beyond ±MAX_ANGLE is refused here.
                if v.is_finite() {
                    Angle::checked(v).map_err(E::custom)
                } else {
                    Ok(Angle(v))
                }
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Angle, E> {
                Angle::checked(v as f64).map_err(E::custom)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Angle, E> {
                Angle::checked(v as f64).map_err(E::custom)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Angle, E> {
                Angle::parse(v).map_err(E::custom)
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// Refuses a non-finite value of `field`. The name is formatted for the error only: pass
/// `format_args!("start.{name}")` rather than a `format!`, which would allocate on every call.
pub fn finite(field: impl std::fmt::Display, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::field(
            field.to_string(),
            format!("must be a finite number (got {value})"),
        ))
    }
}

/// Refuses a value of `field` that is not finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<()> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(Error::field(
            field,
            format!("must be positive (got {value})"),
        ))
    }
}

/// Refuses a value of `field` that is not finite and non-negative.
pub fn non_negative(field: &str, value: f64) -> Result<()> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(Error::field(
            field,
            format!("must not be negative (got {value})"),
        ))
    }
}

/// A closed interval of accepted values of a physical quantity, with its unit (for messages).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted value.
    pub low: f64,
    /// Largest accepted value.
    pub high: f64,
    /// Unit of the values (`"m"`, `"kg"`, …).
    pub unit: &'static str,
}

impl Range {
    /// The interval [low, high] in `unit`.
    pub const fn new(low: f64, high: f64, unit: &'static str) -> Range {
        Range { low, high, unit }
    }

    /// Whether `value` lies in the interval (a NaN does not).
    pub fn contains(&self, value: f64) -> bool {
        value >= self.low && value <= self.high
    }
}

/// Lengths that are sizes (radii, the finger spacing), metres: from 1 µm to 1 km. Below 1 µm a
/// rigid-body rolling model has no meaning; above 1 km no hand exists; within the range, lengths
/// and their products stay far from f64 underflow and overflow.
pub const LENGTH_RANGE: Range = Range::new(1e-6, 1e3, "m");

/// Coordinates (positions of the object, the finger bases, contact points, joint values), metres:
/// within ±1 km, the workspace of any hand (see [`LENGTH_RANGE`]).
pub const COORDINATE_RANGE: Range = Range::new(-1e3, 1e3, "m");

/// Masses that must be positive (the object, the planar fingers' segments), kilograms: from 1 mg to
/// 10 t.
pub const MASS_RANGE: Range = Range::new(1e-6, 1e4, "kg");

/// Masses that may be zero (the special hand's segments and tips), kilograms: up to 10 t.
pub const NON_NEGATIVE_MASS_RANGE: Range = Range::new(0.0, 1e4, "kg");

/// Moments of inertia given explicitly, kg m²: the range of $m r^2$ over [`MASS_RANGE`] and
/// [`LENGTH_RANGE`] (10⁻¹⁸ to 10¹⁰), widened by two decades at the bottom.
pub const INERTIA_RANGE: Range = Range::new(1e-20, 1e10, "kg m²");

/// Moments of inertia that may be zero (the special hand's tips), kg m².
pub const NON_NEGATIVE_INERTIA_RANGE: Range = Range::new(0.0, 1e10, "kg m²");

/// Angular rates (the `flat_output` planner's boundary rates), rad/s: within ±1000 rad/s.
pub const RATE_RANGE: Range = Range::new(-1e3, 1e3, "rad/s");

/// Largest number of fingers of a special-morphology hand.
pub const MAX_FINGERS: usize = 100;

/// Refuses a value of `field` outside `range` (naming the field, the value and the range). The name
/// is formatted only on failure, as in [`finite`].
pub fn in_range(field: impl std::fmt::Display, value: f64, range: &Range) -> Result<()> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(Error::field(
            field.to_string(),
            format!(
                "is {}{unit}, outside the accepted range [{}, {}]{unit} (docs/hand-format.md, \
                 \"Accepted ranges\")",
                short(value),
                short(range.low),
                short(range.high),
                // a dimensionless range has no unit
                unit = if range.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", range.unit)
                },
            ),
        ))
    }
}

/// `value` in scientific notation (`1e-6`, `2.5e3`), or `0`.
fn short(value: f64) -> String {
    if value == 0.0 {
        "0".to_string()
    } else {
        format!("{value:e}")
    }
}

/// Deserialisation that refuses sequences of the wrong length.
///
/// serde reads a fixed-size array `[T; N]` from the first N entries of a TOML array and ignores
/// the rest; the hand structs read their arrays with [`exact`] instead, which refuses a longer (or
/// shorter) array with the number of entries expected, recursively for arrays of arrays and lists
/// of arrays.
pub trait Exact<'de>: Sized {
    /// Deserialises `Self`, refusing arrays whose length is not the expected one.
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error>;
}

impl<'de> Exact<'de> for f64 {
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        f64::deserialize(deserializer)
    }
}

impl<'de> Exact<'de> for Angle {
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        Angle::deserialize(deserializer)
    }
}

/// A `T` read by [`Exact`] (the element of an exact array).
struct ExactElement<T>(T);

impl<'de, T: Exact<'de>> Deserialize<'de> for ExactElement<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        T::deserialize_exact(deserializer).map(ExactElement)
    }
}

impl<'de, T: Exact<'de>, const N: usize> Exact<'de> for [T; N] {
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        struct Visitor<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Exact<'de>, const N: usize> serde::de::Visitor<'de> for Visitor<T, N> {
            type Value = [T; N];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of exactly {N} entries")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<[T; N], A::Error> {
                let mut items = Vec::with_capacity(N);
                while items.len() < N {
                    match seq.next_element::<ExactElement<T>>()? {
                        Some(ExactElement(item)) => items.push(item),
                        None => {
                            return Err(serde::de::Error::custom(format!(
                                "has {} entries; expected exactly {N}",
                                items.len()
                            )))
                        }
                    }
                }
                let mut extra = 0usize;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(serde::de::Error::custom(format!(
                        "has {} entries; expected exactly {N}",
                        N + extra
                    )));
                }
                items
                    .try_into()
                    .map_err(|_| serde::de::Error::custom("array length changed while reading"))
            }
        }
        deserializer.deserialize_seq(Visitor::<T, N>(std::marker::PhantomData))
    }
}

impl<'de, T: Exact<'de>> Exact<'de> for Vec<T> {
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        Vec::<ExactElement<T>>::deserialize(deserializer)
            .map(|items| items.into_iter().map(|ExactElement(item)| item).collect())
    }
}

impl<'de, T: Exact<'de>> Exact<'de> for Option<T> {
    fn deserialize_exact<D: Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        // A key that is present holds a value (TOML has no null); an absent key is the field's
        // `#[serde(default)]`.
        T::deserialize_exact(deserializer).map(Some)
    }
}

/// `#[serde(deserialize_with = "crate::hand::exact")]`: reads a field by [`Exact`], refusing
/// arrays of the wrong length.
pub fn exact<'de, D: Deserializer<'de>, T: Exact<'de>>(
    deserializer: D,
) -> std::result::Result<T, D::Error> {
    T::deserialize_exact(deserializer)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn angle_expressions() {
        let cases = [
            ("7pi/6", 7.0 * PI / 6.0),
            ("7 * pi / 6", 7.0 * PI / 6.0),
            ("-pi/3", -PI / 3.0),
            ("π/4", PI / 4.0),
            ("pi", PI),
            ("+2π", 2.0 * PI),
            ("0.25", 0.25),
            ("1/2", 0.5),
            ("30 deg", PI / 6.0),
            ("-45°", -PI / 4.0),
        ];
        for (text, expected) in cases {
            let got = Angle::parse(text).unwrap().radians();
            assert!(
                (got - expected).abs() < 1e-15,
                "{text}: {got} vs {expected}"
            );
        }
        for bad in [
            "",
            "pie",
            "7pi/0",
            "x",
            "pi/",
            "1/0",
            "deg",
            "pi/inf",
            "1e400",
            "inf",
            "NaN",
            "-inf",
            "infpi",
            "1e400 deg",
            "pi/1e-320",
            "1/inf",
            "2000",
            "1e6 deg",
        ] {
            assert!(Angle::parse(bad).is_err(), "{bad} should be refused");
        }
    }
}
