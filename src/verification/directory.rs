//! Verification of a plan directory from its files alone: `flathand verify DIR`.
//!
//! A plan directory follows the output contract (`docs/output-contract.md`): `trajectory.csv`
//! (every column of the structure), `torques.csv` (the joint torques, for structures that have
//! them) and `plan.json` (the resolved hand description). [`verify_dir`] reads them, resolves the
//! hand description exactly as a hand file is resolved, and runs every check of the structure
//! ([`super::verify`]) on the columns — the planner is never called, so a plan written by any tool
//! that follows the contract can be checked: extra columns are ignored, the order of the columns
//! does not matter, and the derived columns the contract names may be absent (they are recomputed).

use super::{verify, Report};
use crate::hand::Hand;
use crate::plan::Table;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Settings of [`verify_dir`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifySettings {
    /// Factor applied to every tolerance (and so to the interpolation allowances), for plans from
    /// tools that work to a looser precision than flathand's own (a collocation or least-squares
    /// planner reaches 1e-12 to 1e-5, not 1e-15). Finite and positive; 1 by default.
    pub tolerance_scale: f64,
}

impl Default for VerifySettings {
    fn default() -> Self {
        VerifySettings {
            tolerance_scale: 1.0,
        }
    }
}

/// Largest file of a plan directory that [`verify_dir`] reads (bytes): a plan of the largest
/// documented size stays well below it.
pub const MAX_PLAN_FILE_BYTES: u64 = 4 << 30;

impl Hand {
    /// Reads the resolved hand description of a plan directory (`plan.json`, as
    /// [`Hand::to_json`] writes it) and resolves it again as a hand file is resolved, so that a
    /// `plan.json` written by another tool gets the same defaults and the same refusals.
    ///
    /// # Errors
    /// [`Error::Parse`] when the JSON does not describe a structure flathand knows (naming the
    /// field), [`Error::InvalidField`] when a value is refused.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Hand> {
        let parse = |message: String| Error::Parse {
            path: origin.to_string(),
            message,
        };
        let mut value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| parse(e.to_string()))?;
        let structure = value
            .as_object_mut()
            .ok_or_else(|| parse("is not a JSON object".into()))?
            .remove("structure")
            .ok_or_else(|| parse("has no `structure` key".into()))?;
        let name = structure
            .as_str()
            .ok_or_else(|| parse("`structure` is not a string".into()))?;
        let entry = crate::structures::find(name).ok_or_else(|| {
            parse(format!(
                "`structure` is \"{}\", which is not a structure flathand knows",
                crate::error::one_line(name, crate::error::MAX_VALUE_CHARS)
            ))
        })?;
        let hand = (entry.parse_json)(value).map_err(|e| parse(e.to_string()))?;
        hand.validate()?;
        Ok(hand)
    }
}

/// A plan directory read from disk: its hand description and its columns.
#[derive(Debug, Clone)]
pub struct PlanDirectory {
    /// The resolved hand description of `plan.json`.
    pub hand: Hand,
    /// `trajectory.csv`, with the torque columns of `torques.csv` appended where the trajectory
    /// lacks them.
    pub table: Table,
}

impl PlanDirectory {
    /// Reads `plan.json`, `trajectory.csv` and (where present) `torques.csv` of `dir`.
    ///
    /// # Errors
    /// [`Error::PlanDirectory`] naming the file when one is missing, too large or not in the
    /// contract's format, or when the two CSV files disagree on their sample times;
    /// [`Error::Column`] for a column named twice.
    pub fn read(dir: &Path) -> Result<Self> {
        if !dir.is_dir() {
            return Err(Error::PlanDirectory {
                path: dir.to_path_buf(),
                reason: "is not a directory".into(),
            });
        }
        let plan_json = dir.join("plan.json");
        let text = read_text(&plan_json)?;
        let hand = Hand::from_json_str(&text, &plan_json.display().to_string())?;
        let table = read_tables(dir)?;
        Ok(PlanDirectory { hand, table })
    }
}

/// The columns of `trajectory.csv` with those of `torques.csv` it lacks.
fn read_tables(dir: &Path) -> Result<Table> {
    let mut table = read_table(&dir.join("trajectory.csv"))?;
    let torques_path = dir.join("torques.csv");
    if torques_path.exists() {
        let torques = read_table(&torques_path)?;
        table = append_missing_columns(table, &torques, &torques_path)?;
    }
    Ok(table)
}

/// Re-verifies the plan directory `dir` from its files alone and returns the report (whose
/// `passed` says whether every check is within its — scaled — tolerance).
///
/// # Errors
/// The errors of [`PlanDirectory::read`]; [`Error::InvalidField`] for a tolerance scale that is
/// not finite and positive; [`Error::Column`] for a column the checks need that the files lack;
/// [`Error::Integration`] when the kinematics cannot be re-integrated from the exported inputs.
pub fn verify_dir(dir: &Path, settings: &VerifySettings) -> Result<Report> {
    check_scale(settings)?;
    let plan = PlanDirectory::read(dir)?;
    let report = verify(&plan.hand, &plan.table)?;
    Ok(scaled(report, settings))
}

/// [`verify_dir`] for a structure defined outside flathand: `plan.json` is read as a `D` (its
/// `structure` key must be `D`'s name), the columns as [`verify_dir`] reads them, and the checks
/// are [`crate::verification::verify_description`]'s.
///
/// # Errors
/// As [`verify_dir`]; [`Error::PlanDirectory`] when `plan.json` is not a `D`.
pub fn verify_dir_with<D>(dir: &Path, settings: &VerifySettings) -> Result<Report>
where
    D: crate::structures::Description + serde::de::DeserializeOwned,
{
    check_scale(settings)?;
    let plan_json = dir.join("plan.json");
    let unusable = |reason: String| Error::PlanDirectory {
        path: plan_json.clone(),
        reason,
    };
    let mut value: serde_json::Value = serde_json::from_str(&read_text(&plan_json)?)
        .map_err(|e| unusable(format!("is not JSON: {e}")))?;
    let name = value
        .as_object_mut()
        .and_then(|object| object.remove("structure"))
        .and_then(|name| name.as_str().map(String::from))
        .ok_or_else(|| unusable("has no `structure` string".into()))?;
    let description =
        D::deserialize(value).map_err(|e| unusable(crate::error::one_line(&e.to_string(), 400)))?;
    if description.name() != name {
        return Err(unusable(format!(
            "describes the structure \"{}\", not {}",
            crate::error::one_line(&name, crate::error::MAX_VALUE_CHARS),
            description.name()
        )));
    }
    let table = read_tables(dir)?;
    let report = crate::verification::verify_description(&description, &table)?;
    Ok(scaled(report, settings))
}

fn check_scale(settings: &VerifySettings) -> Result<()> {
    let scale = settings.tolerance_scale;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(Error::field(
            "--tol-scale",
            format!("is {scale}; it must be a finite positive factor"),
        ));
    }
    Ok(())
}

/// The report with every tolerance multiplied by the settings' scale.
fn scaled(mut report: Report, settings: &VerifySettings) -> Report {
    let scale = settings.tolerance_scale;
    if scale != 1.0 {
        report.checks = std::mem::take(&mut report.checks)
            .into_iter()
            .map(|c| c.with_tolerance_scaled(scale))
            .collect();
        report.passed = report.checks.iter().all(|c| c.passed);
    }
    report
}

fn read_text(path: &Path) -> Result<String> {
    check_file(path)?;
    std::fs::read_to_string(path).map_err(|e| Error::PlanDirectory {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// A regular file no larger than [`MAX_PLAN_FILE_BYTES`].
fn check_file(path: &Path) -> Result<()> {
    let unusable = |reason: String| Error::PlanDirectory {
        path: path.to_path_buf(),
        reason,
    };
    let metadata = std::fs::metadata(path).map_err(|e| unusable(e.to_string()))?;
    if !metadata.is_file() {
        return Err(unusable("is not a regular file".into()));
    }
    if metadata.len() > MAX_PLAN_FILE_BYTES {
        return Err(unusable(format!(
            "has {} bytes, more than the {MAX_PLAN_FILE_BYTES} a plan file may have",
            metadata.len()
        )));
    }
    Ok(())
}

/// Reads a CSV file of a plan directory: a header, then rows of numbers (`NaN`, `inf`, `-inf`
/// allowed); every column named once.
fn read_table(path: &Path) -> Result<Table> {
    check_file(path)?;
    let table = crate::output::read_csv(path).map_err(|e| Error::PlanDirectory {
        path: path.to_path_buf(),
        reason: match e {
            Error::Read { source, .. } => source.to_string(),
            other => other.to_string(),
        },
    })?;
    let names = table.names();
    for (j, name) in names.iter().enumerate() {
        if names[..j].contains(name) {
            return Err(Error::Column {
                column: name.clone(),
                reason: format!("appears twice in {}", path.display()),
            });
        }
    }
    if table.rows() == 0 {
        return Err(Error::PlanDirectory {
            path: path.to_path_buf(),
            reason: "has no samples".into(),
        });
    }
    Ok(table)
}

/// `table` with the columns of `extra` that it lacks appended; both must have the same sample
/// times.
fn append_missing_columns(table: Table, extra: &Table, extra_path: &Path) -> Result<Table> {
    let disagree = |reason: String| Error::PlanDirectory {
        path: PathBuf::from(extra_path),
        reason,
    };
    let new: Vec<usize> = (0..extra.columns())
        .filter(|&j| table.index(&extra.names()[j]).is_none())
        .collect();
    if extra.rows() != table.rows() {
        return Err(disagree(format!(
            "has {} samples, trajectory.csv {}",
            extra.rows(),
            table.rows()
        )));
    }
    let (Some(t), Some(t_extra)) = (table.column("t"), extra.column("t")) else {
        return Err(disagree("has no `t` column".into()));
    };
    if let Some(k) = (0..t.len()).find(|&k| t[k].to_bits() != t_extra[k].to_bits()) {
        return Err(disagree(format!(
            "row {}: t = {} s, but trajectory.csv has t = {} s",
            k + 2,
            t_extra[k],
            t[k]
        )));
    }
    // a column in both files must be the same in both, to the bit
    for (j, name) in extra.names().iter().enumerate() {
        let Some(i) = table.index(name) else { continue };
        if let Some(k) =
            (0..table.rows()).find(|&k| table.row(k)[i].to_bits() != extra.row(k)[j].to_bits())
        {
            return Err(Error::Column {
                column: name.clone(),
                reason: format!(
                    "differs between trajectory.csv ({}) and {} ({}) at row {}",
                    table.row(k)[i],
                    extra_path.display(),
                    extra.row(k)[j],
                    k + 2
                ),
            });
        }
    }
    if new.is_empty() {
        return Ok(table);
    }
    let mut names = table.names().to_vec();
    names.extend(new.iter().map(|&j| extra.names()[j].clone()));
    let mut merged = Table::with_capacity(names, table.rows());
    let mut row = Vec::with_capacity(merged.columns());
    for k in 0..table.rows() {
        row.clear();
        row.extend_from_slice(table.row(k));
        row.extend(new.iter().map(|&j| extra.row(k)[j]));
        merged.push_row(&row);
    }
    Ok(merged)
}
