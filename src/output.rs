//! Output files of a plan (the output contract of `conventions.md`).
//!
//! `trajectory.csv` holds every column of the plan, `torques.csv` the time and the joint torques
//! (`tau…` columns; absent for purely kinematic structures), `plan.json` the resolved hand description
//! and `report.json` the verification figures. Numbers are written in the shortest form that reads back
//! to the same f64 (Ryū).
//!
//! [`write_plan`] writes into a fresh sibling directory and renames it into place only when every file
//! is complete, so that a failed write leaves no partial output directory (an existing directory of the
//! same name is replaced only on success).

use crate::plan::{Table, VerifiedPlan};
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes the table's columns `columns` (all when `None`) as CSV: a header row, then one row per
/// sample, in full precision.
///
/// The header goes through the `csv` crate (which quotes a name if it ever needs it); the rows are
/// numbers only, so they are formatted straight into one reused line buffer with Ryū — about three
/// times faster than a field-by-field CSV writer, and no allocation per row.
pub fn write_csv<W: Write>(
    table: &Table,
    columns: Option<&[usize]>,
    mut sink: W,
) -> std::io::Result<()> {
    let all: Vec<usize>;
    let columns = match columns {
        Some(c) => c,
        None => {
            all = (0..table.columns()).collect();
            &all
        }
    };
    {
        let mut header = csv::Writer::from_writer(&mut sink);
        header.write_record(columns.iter().map(|&j| table.names()[j].as_str()))?;
        header.flush()?;
    }
    let mut buffer = ryu::Buffer::new();
    let mut line = Vec::with_capacity(columns.len() * 25);
    for i in 0..table.rows() {
        let row = table.row(i);
        line.clear();
        for (n, &j) in columns.iter().enumerate() {
            if n > 0 {
                line.push(b',');
            }
            line.extend_from_slice(format_number(&mut buffer, row[j]).as_bytes());
        }
        line.push(b'\n');
        sink.write_all(&line)?;
    }
    sink.flush()
}

/// Reads a CSV file written by [`write_csv`] (e.g. `trajectory.csv`) back into a [`Table`].
pub fn read_csv(path: &Path) -> Result<Table> {
    let fail = |reason: String| Error::Read {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, reason),
    };
    let mut reader = csv::Reader::from_path(path).map_err(|e| fail(e.to_string()))?;
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| fail(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let mut table = Table::with_capacity(names, 0);
    let mut row = Vec::with_capacity(table.columns());
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| fail(e.to_string()))?;
        row.clear();
        for field in record.iter() {
            row.push(
                field
                    .parse::<f64>()
                    .map_err(|_| fail(format!("row {}: `{field}` is not a number", line + 2)))?,
            );
        }
        if row.len() != table.columns() {
            return Err(fail(format!("row {} has {} fields", line + 2, row.len())));
        }
        table.push_row(&row);
    }
    Ok(table)
}

fn format_number(buffer: &mut ryu::Buffer, value: f64) -> &str {
    if value.is_finite() {
        buffer.format_finite(value)
    } else if value.is_nan() {
        "NaN"
    } else if value > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// The trajectory CSV as bytes (every column).
pub fn trajectory_csv(table: &Table) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(table.rows() * table.columns() * 20);
    write_csv(table, None, &mut bytes).expect("writing to memory cannot fail");
    bytes
}

/// The torque CSV as bytes (`t` and the `tau…` columns), or `None` when the plan has no torques.
pub fn torques_csv(table: &Table) -> Option<Vec<u8>> {
    let mut columns = vec![table.index("t")?];
    columns.extend(
        table
            .names()
            .iter()
            .enumerate()
            .filter(|(_, n)| n.starts_with("tau"))
            .map(|(j, _)| j),
    );
    if columns.len() == 1 {
        return None;
    }
    let mut bytes = Vec::with_capacity(table.rows() * columns.len() * 20);
    write_csv(table, Some(&columns), &mut bytes).expect("writing to memory cannot fail");
    Some(bytes)
}

/// Writes the four files of a verified plan into `dir`, atomically: all or nothing.
pub fn write_plan(dir: &Path, verified: &VerifiedPlan) -> Result<()> {
    let mut files: Vec<(&str, Vec<u8>)> =
        vec![("trajectory.csv", trajectory_csv(&verified.plan.trajectory))];
    if let Some(torques) = torques_csv(&verified.plan.trajectory) {
        files.push(("torques.csv", torques));
    }
    files.push(("plan.json", verified.plan.hand.to_json().into_bytes()));
    files.push(("report.json", verified.report.to_json().into_bytes()));
    write_directory(dir, &files)
}

/// Writes `files` into a fresh directory and moves it to `dir` (replacing an existing one).
pub fn write_directory(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    let fail = |path: &Path, e: std::io::Error| Error::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    if dir.exists() && !dir.is_dir() {
        return Err(Error::Output {
            path: dir.to_path_buf(),
            reason: "exists and is not a directory".into(),
        });
    }
    let name = dir
        .file_name()
        .ok_or_else(|| Error::Output {
            path: dir.to_path_buf(),
            reason: "is not a directory name".into(),
        })?
        .to_string_lossy()
        .into_owned();
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !parent.is_dir() {
        return Err(Error::Output {
            path: parent,
            reason: "the parent directory does not exist".into(),
        });
    }
    let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
    let result = (|| {
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| fail(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| fail(&staging, e))?;
        for (file, bytes) in files {
            let path = staging.join(file);
            std::fs::write(&path, bytes).map_err(|e| fail(&path, e))?;
        }
        let previous = parent.join(format!(".{name}.previous-{}", std::process::id()));
        if dir.exists() {
            std::fs::rename(dir, &previous).map_err(|e| fail(dir, e))?;
        }
        if let Err(e) = std::fs::rename(&staging, dir) {
            if previous.exists() {
                let _ = std::fs::rename(&previous, dir);
            }
            return Err(fail(dir, e));
        }
        if previous.exists() {
            std::fs::remove_dir_all(&previous).map_err(|e| fail(&previous, e))?;
        }
        Ok(())
    })();
    if result.is_err() && staging.exists() {
        let _ = std::fs::remove_dir_all(&staging);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_every_f64() {
        let mut t = Table::with_capacity(vec!["t".into(), "x".into(), "tau1_1".into()], 3);
        let values = [0.1 + 0.2, 1.0 / 3.0, -2.5e-300];
        for (i, v) in values.iter().enumerate() {
            t.push_row(&[i as f64, *v, -v]);
        }
        let text = String::from_utf8(trajectory_csv(&t)).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x,tau1_1"));
        for (line, v) in lines.zip(values) {
            let x: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
            assert_eq!(x.to_bits(), v.to_bits());
        }
        let torques = String::from_utf8(torques_csv(&t).unwrap()).unwrap();
        assert!(torques.starts_with("t,tau1_1\n"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        std::fs::write(&path, text).unwrap();
        assert_eq!(read_csv(&path).unwrap(), t);
    }

    #[test]
    fn directory_is_replaced_whole() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        write_directory(&dir, &[("a.txt", b"1".to_vec())]).unwrap();
        write_directory(&dir, &[("b.txt", b"2".to_vec())]).unwrap();
        assert!(!dir.join("a.txt").exists());
        assert_eq!(std::fs::read(dir.join("b.txt")).unwrap(), b"2");
        let leftovers: Vec<_> = std::fs::read_dir(root.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1);
    }

    #[test]
    fn missing_parent_is_an_error_and_writes_nothing() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("no/such/out");
        assert!(matches!(
            write_directory(&dir, &[("a.txt", b"1".to_vec())]),
            Err(Error::Output { .. })
        ));
        assert!(!root.path().join("no").exists());
    }
}
