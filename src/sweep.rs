//! Hand files changed from the command line, and sweeps over one value: `flathand plan HAND --set
//! motion.duration=2` and `flathand sweep HAND --set object.mass=0.1:1.0:10 --out DIR`.
//!
//! A setting `KEY=VALUE` names a value of the hand file by its dotted path, as the error messages
//! name fields (`object.mass`, `motion.duration`, `fingers[1].tip_radius` with 0-based indices,
//! `forces.friction`). It is written into the file's TOML before the file is parsed, so the hand is
//! read and validated exactly as if the file said so: an unknown key, a value of the wrong type or
//! out of range is refused with [`Error::InvalidField`] naming `--set KEY` (exit code 2). VALUE is a
//! TOML value (`2`, `0.5`, `"pi/6"`, `[0.1, 0.2, 0.3]`); a bare word that is not one (`pi/6`,
//! `friction_cone`) is taken as a string. An integer given for a key whose value in the file is a
//! float is written as a float.
//!
//! A sweep value `START:END:COUNT` is COUNT values evenly spaced from START to END, both included.

use crate::figures::PeakTorque;
use crate::{Error, Hand, Result, VerifiedPlan};
use std::fmt::Write as _;

/// One `--set KEY=VALUE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Setting {
    /// The dotted path of the value in the hand file (`object.mass`).
    pub key: String,
    /// The value as written on the command line.
    pub value: String,
}

impl Setting {
    /// Parses `KEY=VALUE`.
    ///
    /// # Errors
    /// [`Error::InvalidField`] naming `--set` when there is no `=`, the key is empty or a part of
    /// it is not a name (letters, digits, `_`, `-`) with an optional `[index]`.
    pub fn parse(text: &str) -> Result<Setting> {
        let shown = crate::error::one_line(text, crate::error::MAX_VALUE_CHARS);
        let Some((key, value)) = text.split_once('=') else {
            return Err(Error::field(
                "--set",
                format!("`{shown}` is not KEY=VALUE (e.g. --set object.mass=0.5)"),
            ));
        };
        let key = key.trim();
        path(key).map_err(|reason| Error::field("--set", format!("`{shown}`: {reason}")))?;
        Ok(Setting {
            key: key.to_string(),
            value: value.trim().to_string(),
        })
    }

    /// The `--set KEY` that names this setting in an error.
    fn field(&self) -> String {
        format!("--set {}", self.key)
    }
}

/// A part of a dotted key: a table key, then optionally an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Part {
    key: String,
    index: Option<usize>,
}

/// The parts of a dotted key (`fingers[1].tip_radius` → `fingers` [1], `tip_radius`).
fn path(key: &str) -> std::result::Result<Vec<Part>, String> {
    if key.is_empty() {
        return Err("the key is empty".into());
    }
    key.split('.')
        .map(|part| {
            let (name, index) = match part.split_once('[') {
                Some((name, rest)) => {
                    let digits = rest.strip_suffix(']').ok_or("an index is `[N]`")?;
                    let index = digits
                        .parse::<usize>()
                        .map_err(|_| format!("`[{digits}]` is not an index (0, 1, …)"))?;
                    (name, Some(index))
                }
                None => (part, None),
            };
            let valid = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !valid {
                return Err(format!("`{part}` is not a key of a hand file"));
            }
            Ok(Part {
                key: name.to_string(),
                index,
            })
        })
        .collect()
}

/// The TOML value of a command-line VALUE: a TOML value when it parses as one, else a string.
fn toml_value(value: &str) -> toml::Value {
    match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut table) => table.remove("v").unwrap_or_else(|| value.into()),
        Err(_) => toml::Value::String(value.to_string()),
    }
}

/// Writes `setting` into `table`, creating missing tables on the way; an array element must exist.
fn set(table: &mut toml::Table, setting: &Setting) -> std::result::Result<(), String> {
    let parts = path(&setting.key)?;
    let mut value = toml_value(&setting.value);
    let mut here = table;
    for (n, part) in parts.iter().enumerate() {
        let last = n + 1 == parts.len();
        if last && part.index.is_none() {
            if let (Some(toml::Value::Float(_)), toml::Value::Integer(i)) =
                (here.get(&part.key), &value)
            {
                value = toml::Value::Float(*i as f64);
            }
            here.insert(part.key.clone(), value);
            return Ok(());
        }
        let entry = here
            .entry(part.key.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let entry = match part.index {
            None => entry,
            Some(i) => {
                let toml::Value::Array(items) = entry else {
                    return Err(format!("`{}` is not a list", part.key));
                };
                let count = items.len();
                let item = items.get_mut(i).ok_or_else(|| {
                    format!(
                        "`{}` has {count} entries (0 to {})",
                        part.key,
                        count.max(1) - 1
                    )
                })?;
                if last {
                    *item = value;
                    return Ok(());
                }
                item
            }
        };
        here = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("`{}` is a value, not a table", part.key)),
        };
    }
    Ok(())
}

/// The hand of the hand-file text `text` (read from `origin`) with `settings` written into it, read
/// and validated as [`Hand::from_toml_str`] reads a file.
///
/// # Errors
/// The errors of [`Hand::from_toml_str`] for the file itself; [`Error::InvalidField`] naming
/// `--set KEY` for the first setting that makes the file invalid (an unknown key, a wrong type, a
/// value out of range), with the reason the reader gives.
pub fn hand_with(text: &str, origin: &str, settings: &[Setting]) -> Result<Hand> {
    let hand = Hand::from_toml_str(text, origin)?;
    if settings.is_empty() {
        return Ok(hand);
    }
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Parse {
        path: origin.to_string(),
        message: e.message().to_string(),
    })?;
    // one setting at a time, so that the error names the one that is refused
    let mut hand = hand;
    for setting in settings {
        set(&mut table, setting).map_err(|reason| Error::field(setting.field(), reason))?;
        let changed =
            toml::to_string(&table).map_err(|e| Error::field(setting.field(), e.to_string()))?;
        hand = Hand::from_toml_str(&changed, origin).map_err(|e| {
            let reason = match e {
                // the line and column are those of the rewritten text, not of the user's file
                Error::Parse { message, .. } => without_position(&message).to_string(),
                other => other.to_string(),
            };
            Error::field(setting.field(), reason)
        })?;
    }
    Ok(hand)
}

/// `message` without a leading `line N, column M: `.
fn without_position(message: &str) -> &str {
    let Some(rest) = message.strip_prefix("line ") else {
        return message;
    };
    match rest.split_once(": ") {
        Some((position, tail)) if position.contains(", column ") => tail,
        _ => message,
    }
}

/// The values of a sweep `START:END:COUNT`, `None` for a VALUE that is not one.
///
/// # Errors
/// [`Error::InvalidField`] naming `field` for a range whose numbers do not parse, are not finite,
/// or whose COUNT is not 2 to 10,000.
pub fn range(field: &str, value: &str) -> Result<Option<Vec<f64>>> {
    let parts: Vec<&str> = value.split(':').collect();
    if parts.len() != 3 {
        return Ok(None);
    }
    let bad = |reason: String| Error::field(field, reason);
    let number = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                bad(format!(
                    "`{s}` of the range `{value}` is not a finite number"
                ))
            })
    };
    let (start, end) = (number(parts[0])?, number(parts[1])?);
    let count: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|n| (2..=MAX_SWEEP_VALUES).contains(n))
        .ok_or_else(|| {
            bad(format!(
                "the count `{}` of `{value}` is not a whole number of 2 to {MAX_SWEEP_VALUES} \
                 (START:END:COUNT)",
                parts[2]
            ))
        })?;
    let step = (end - start) / (count - 1) as f64;
    // rounded to 12 significant digits, so that 0.1:1.0:10 gives 0.3 and not 0.30000000000000004
    let round = |v: f64| format!("{v:.11e}").parse::<f64>().unwrap_or(v);
    Ok(Some(
        (0..count)
            .map(|k| {
                if k + 1 == count {
                    end
                } else {
                    round(start + step * k as f64)
                }
            })
            .collect(),
    ))
}

/// Largest number of values of one sweep.
pub const MAX_SWEEP_VALUES: usize = 10_000;

/// What a sweep found for one value.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The plan is feasible, verified and written.
    Feasible(Summary),
    /// The plan could not be made (forces outside the friction cones, a singular configuration, a
    /// failed verification): the reason, one line.
    Infeasible(String),
}

/// The figures of a feasible plan that `sweep.csv` records.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The peak |τ_ij| of every joint, with units ([`crate::figures::peak_torques`]).
    pub peak_torques: Vec<PeakTorque>,
    /// The smallest normal force $f_i\cdot n_i$ over the contacts and the plan, N (`None` for a
    /// structure without contact forces).
    pub min_normal_force: Option<f64>,
    /// The friction coefficient the plan needs: the largest $\lVert f_{i,t}\rVert/(f_i\cdot n_i)$
    /// over the contacts and the plan (infinite when a finger pulls).
    pub friction_needed: Option<f64>,
}

impl Summary {
    /// The summary of a verified plan, from its report.
    pub fn of(verified: &VerifiedPlan) -> Summary {
        let contacts = &verified.report.contact_forces;
        let fold = |f: fn(&crate::verification::ContactForces) -> f64,
                    pick: fn(f64, f64) -> f64| {
            contacts.iter().map(f).reduce(pick)
        };
        Summary {
            peak_torques: verified.report.peak_joint_torques.clone(),
            min_normal_force: fold(|c| c.min_normal_force, f64::min),
            friction_needed: fold(|c| c.max_tangential_ratio, f64::max),
        }
    }
}

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The swept value.
    pub value: f64,
    /// The plan directory's name inside the sweep's directory.
    pub dir: String,
    /// What came of it.
    pub outcome: Outcome,
}

/// The name of the plan directory of value number `index` (0-based) of `count`: the index with as
/// many digits as the last one needs, the key's last part and the value (`03_mass_0.4`).
pub fn plan_dir_name(key: &str, index: usize, count: usize, value: f64) -> String {
    let digits = (count.max(1) - 1).to_string().len();
    let last = key.rsplit('.').next().unwrap_or(key);
    let last: String = last
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!(
        "{index:0digits$}_{last}_{}",
        ryu::Buffer::new().format(value)
    )
}

/// The first line of every `sweep.csv` flathand writes (how a sweep directory is recognised).
pub const SWEEP_CSV_FIRST_COLUMNS: &str = "value,feasible,plan";

/// The text of `sweep.csv`: one line per value, in order — the value (the column is named by
/// `key` in a comment-free header: `value` is the swept `key`), `feasible`, the plan directory,
/// the smallest normal force (N), the friction needed, the peak |τ| of each joint (the unit in the
/// column's name: `peak_tau1_1_N`, `peak_tau1_4_Nm`), and for an infeasible value the reason.
/// An infeasible value's numbers are empty.
pub fn sweep_csv(rows: &[Row]) -> String {
    // the torque columns of the first feasible plan (every value of a sweep has the same joints)
    let joints: Vec<(String, &'static str)> = rows
        .iter()
        .find_map(|r| match &r.outcome {
            Outcome::Feasible(s) => Some(
                s.peak_torques
                    .iter()
                    .map(|p| (p.column.clone(), p.unit))
                    .collect(),
            ),
            Outcome::Infeasible(_) => None,
        })
        .unwrap_or_default();
    let mut text = String::from(SWEEP_CSV_FIRST_COLUMNS);
    text.push_str(",min_normal_force_N,friction_needed");
    for (column, unit) in &joints {
        let unit = if *unit == "N" { "N" } else { "Nm" };
        let _ = write!(text, ",peak_{column}_{unit}");
    }
    text.push_str(",reason\n");
    let number = |v: Option<f64>| match v {
        Some(v) if v.is_finite() => ryu::Buffer::new().format(v).to_string(),
        Some(v) if v > 0.0 => "inf".into(),
        _ => String::new(),
    };
    for row in rows {
        let value = ryu::Buffer::new().format(row.value).to_string();
        match &row.outcome {
            Outcome::Feasible(s) => {
                let _ = write!(
                    text,
                    "{value},true,{},{},{}",
                    row.dir,
                    number(s.min_normal_force),
                    number(s.friction_needed)
                );
                for (column, _) in &joints {
                    let peak = s.peak_torques.iter().find(|p| &p.column == column);
                    let _ = write!(text, ",{}", number(peak.map(|p| p.peak)));
                }
                text.push_str(",\n");
            }
            Outcome::Infeasible(reason) => {
                let _ = write!(text, "{value},false,,,");
                text.push_str(&",".repeat(joints.len()));
                let _ = writeln!(text, ",\"{}\"", reason.replace('"', "\"\""));
            }
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    const HAND: &str = include_str!("../hands/special_hand.toml");

    #[test]
    fn settings_parse_and_name_the_key() {
        let s = Setting::parse("object.mass = 0.5").unwrap();
        assert_eq!((s.key.as_str(), s.value.as_str()), ("object.mass", "0.5"));
        assert!(Setting::parse("fingers[1].tip_radius=0.03").is_ok());
        for bad in [
            "object.mass",
            "=3",
            "object..mass=1",
            "fingers[x].tip_radius=1",
        ] {
            let e = Setting::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--set"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_setting_changes_the_hand_as_the_file_would() {
        let set = |text: &str| Setting::parse(text).unwrap();
        let hand = hand_with(
            HAND,
            "special_hand.toml",
            &[set("motion.duration=2"), set("object.mass=0.5")],
        )
        .unwrap();
        let edited = HAND
            .replace("duration = 1.0", "duration = 2.0")
            .replace("mass = 0.2 ", "mass = 0.5 ");
        assert_ne!(edited, HAND, "the replacements must hit");
        let by_file = Hand::from_toml_str(&edited, "edited").unwrap();
        assert_eq!(hand.to_json(), by_file.to_json());
        let hand = hand_with(HAND, "h", &[set("fingers[2].tip_radius=0.03")]).unwrap();
        assert!(hand.to_json().contains("0.03"));
    }

    #[test]
    fn a_bad_setting_is_an_error_naming_it() {
        let set = |text: &str| Setting::parse(text).unwrap();
        for (bad, key) in [
            ("object.mas=0.5", "--set object.mas"),
            ("object.mass=-1", "--set object.mass"),
            ("object.mass=heavy", "--set object.mass"),
            ("fingers[7].tip_radius=0.1", "--set fingers[7].tip_radius"),
            ("object.radius.x=1", "--set object.radius.x"),
        ] {
            let e = hand_with(HAND, "h", &[set("motion.duration=2"), set(bad)]).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            let message = e.to_string();
            assert!(message.contains(key), "{bad}: {message}");
            assert!(!message.contains("line "), "{bad}: {message}");
        }
    }

    #[test]
    fn ranges_include_both_ends() {
        let values = range("--set m", "0.1:1.0:10").unwrap().unwrap();
        assert_eq!(values.len(), 10);
        assert_eq!((values[0], values[9]), (0.1, 1.0));
        assert_eq!((values[1], values[2], values[6]), (0.2, 0.3, 0.7));
        assert_eq!(range("--set m", "0.5").unwrap(), None);
        for bad in ["0.1:1:1", "a:1:3", "0:1:x", "0:inf:3"] {
            assert!(range("--set m", bad).is_err(), "{bad}");
        }
        assert_eq!(plan_dir_name("object.mass", 3, 10, 0.4), "3_mass_0.4");
        assert_eq!(plan_dir_name("object.mass", 3, 11, 0.4), "03_mass_0.4");
    }

    #[test]
    fn infeasible_rows_have_empty_numbers_and_a_reason() {
        let peak = PeakTorque {
            column: "tau1_4".into(),
            finger: 1,
            joint: 4,
            kind: crate::figures::JointKind::Revolute,
            unit: "N·m",
            peak: 0.25,
            at_time: 0.5,
        };
        let rows = [
            Row {
                value: 0.1,
                dir: "0_mass_0.1".into(),
                outcome: Outcome::Feasible(Summary {
                    peak_torques: vec![peak],
                    min_normal_force: Some(0.5),
                    friction_needed: Some(f64::INFINITY),
                }),
            },
            Row {
                value: 0.2,
                dir: "1_mass_0.2".into(),
                outcome: Outcome::Infeasible("no \"force\"".into()),
            },
        ];
        let text = sweep_csv(&rows);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "value,feasible,plan,min_normal_force_N,friction_needed,peak_tau1_4_Nm,reason"
        );
        assert_eq!(lines[1], "0.1,true,0_mass_0.1,0.5,inf,0.25,");
        assert_eq!(lines[2], "0.2,false,,,,,\"no \"\"force\"\"\"");
    }
}
