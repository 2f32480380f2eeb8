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
//! After [`Hand::validate`] every optional field holds its default, so that serialising the [`Hand`]
//! gives the resolved description written to `plan.json`.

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
    /// `<string>`). The result is validated and its defaults are filled in.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Hand> {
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
                    STRUCTURES.join(", ")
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
        let mut hand = match name.get_ref().as_str() {
            "planar_disc" => Hand::PlanarDisc(toml::from_str(&body).map_err(parse)?),
            "sphere_plane" => Hand::SpherePlane(toml::from_str(&body).map_err(parse)?),
            "sphere_three_planes" => Hand::SphereThreePlanes(toml::from_str(&body).map_err(parse)?),
            "special_hand" => Hand::SpecialHand(toml::from_str(&body).map_err(parse)?),
            other => {
                return Err(Error::field(
                    "structure",
                    format!(
                    "is \"{other}\", which is not a structure flathand knows; expected one of {}",
                    STRUCTURES.join(", ")
                ),
                ))
            }
        };
        hand.validate()?;
        Ok(hand)
    }

    /// Reads, parses and validates a hand file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Hand> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Checks every value against the physics and fills in defaults (idempotent).
    pub fn validate(&mut self) -> Result<()> {
        match self {
            Hand::PlanarDisc(h) => h.validate(),
            Hand::SpherePlane(h) => h.validate(),
            Hand::SphereThreePlanes(h) => h.validate(),
            Hand::SpecialHand(h) => h.validate(),
        }
    }

    /// The structure's name as written in the hand file (`planar_disc`, …).
    pub fn structure_name(&self) -> &'static str {
        match self {
            Hand::PlanarDisc(_) => "planar_disc",
            Hand::SpherePlane(_) => "sphere_plane",
            Hand::SphereThreePlanes(_) => "sphere_three_planes",
            Hand::SpecialHand(_) => "special_hand",
        }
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
        #[allow(unreachable_patterns)]
        match self {
            Hand::PlanarDisc(h) => Some(&h.forces),
            Hand::SpecialHand(h) => Some(&h.forces),
            _ => None,
        }
    }

    /// The resolved description as pretty JSON (the content of `plan.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a hand description always serialises")
    }
}

/// The structures a hand file may name in its `structure` key.
pub const STRUCTURES: &[&str] = &[
    "planar_disc",
    "sphere_plane",
    "sphere_three_planes",
    "special_hand",
];

/// A TOML error as one line: `file:line:column: message (in `the line`)`.
fn parse_error(error: &toml::de::Error, text: &str, origin: &str) -> Error {
    let message = error.message().trim().replace('\n', " ");
    let message = match error.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let line = text[..start].matches('\n').count() + 1;
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let column = text[line_start..start].chars().count() + 1;
            let line_text = text[line_start..].lines().next().unwrap_or("").trim();
            format!("line {line}, column {column}: {message} (in `{line_text}`)")
        }
        None => message,
    };
    Error::Parse {
        path: origin.to_string(),
        message,
    }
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
    /// Number of equally spaced samples, both ends included; at least 2 (default 1001).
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

/// Largest number of samples a plan may ask for (about 10⁷ rows of output).
pub const MAX_SAMPLES: usize = 10_000_000;

impl Motion {
    /// Validates the timing fields; `prefix` is the table name used in error messages.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        finite(format_args!("{prefix}.start_time"), self.start_time)?;
        positive(&format!("{prefix}.duration"), self.duration)?;
        if self.samples < 2 {
            return Err(Error::field(
                format!("{prefix}.samples"),
                format!(
                    "is {}; a plan needs at least 2 samples (both ends)",
                    self.samples
                ),
            ));
        }
        if self.samples > MAX_SAMPLES {
            return Err(Error::field(
                format!("{prefix}.samples"),
                format!("is {}; at most {MAX_SAMPLES} are supported", self.samples),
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

    /// Parses an angle expression (see the type's documentation).
    pub fn parse(text: &str) -> std::result::Result<Angle, String> {
        let compact: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let bad = || {
            format!(
                "cannot read the angle \"{text}\": write radians (0.5), a multiple of pi \
                 (\"7pi/6\", \"-pi/3\", \"2*pi/3\") or degrees (\"30 deg\")"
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
            return Ok(Angle(value.to_radians()));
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
                    other => other.parse::<f64>().map_err(|_| bad())?,
                };
                let divisor = if after.is_empty() {
                    1.0
                } else {
                    after
                        .strip_prefix('/')
                        .and_then(|d| d.parse::<f64>().ok())
                        .filter(|d| *d != 0.0)
                        .ok_or_else(bad)?
                };
                factor * std::f64::consts::PI / divisor
            }
        };
        if value.is_finite() {
            Ok(Angle(value))
        } else {
            Err(bad())
        }
    }
}

/// `a` or `a/b` as a number.
fn parse_fraction(text: &str) -> Option<f64> {
    match text.split_once('/') {
        None => text.parse().ok(),
        Some((a, b)) => {
            let (a, b): (f64, f64) = (a.parse().ok()?, b.parse().ok()?);
            (b != 0.0).then_some(a / b)
        }
    }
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
                Ok(Angle(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Angle, E> {
                Ok(Angle(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Angle, E> {
                Ok(Angle(v as f64))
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
        for bad in ["", "pie", "7pi/0", "x", "pi/", "1/0", "deg"] {
            assert!(Angle::parse(bad).is_err(), "{bad} should be refused");
        }
    }
}
