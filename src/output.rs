//! Output files of a plan (the output contract of `docs/output-contract.md`).
//!
//! `trajectory.csv` holds every column of the plan, `torques.csv` the time and the joint torques
//! (`tau…` columns; absent for purely kinematic structures), `plan.json` the resolved hand description
//! and `report.json` the verification figures. Numbers are written in the shortest form that reads back
//! to the same f64 (Ryū).
//!
//! [`write_plan`] never destroys what flathand did not write: it writes into a directory only if the
//! directory is missing, empty, or holds flathand's [`MARKER`] (or with `--force`), it replaces only
//! the plan's own files there, and every file is staged, flushed and renamed into place, so that a
//! failed or interrupted write leaves whole files and no partial output (see
//! [`write_directory_with`]; `docs/reliability.md` lists the guarantees and their tests).
//! [`replace_files`] gives the figures of `plot` and `animate` the same staging.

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

/// Name of the marker file that `flathand plan` writes into every plan directory: a JSON object
/// `{"format": 1, "writer": "flathand …", "complete": true, "files": […]}` listing the files flathand
/// wrote there. A directory is replaced only if it holds this marker (or is empty, or `--force`).
pub const MARKER: &str = ".flathand-plan.json";

/// Version of the marker's format; a marker of a higher version is refused (written by a newer
/// flathand).
pub const MARKER_FORMAT: u64 = 1;

/// Every file name `flathand plan` can write into a plan directory (besides [`MARKER`]). Only files of
/// these names are ever overwritten or removed in a plan directory; anything else there (figures,
/// notes, the user's files) is left as it is.
pub const PLAN_FILES: [&str; 4] = ["trajectory.csv", "torques.csv", "plan.json", "report.json"];

/// The part of a staging name after the target's name: `.{name}.flathand-staging-{pid}-{n}-{random}`.
const STAGING_TAG: &str = ".flathand-staging-";

/// Name of the intermediate marker inside a staging directory (see [`write_directory_with`]).
const TRANSITION_MARKER: &str = ".flathand-plan.transition.json";

/// A staging entry whose owning process is alive is still removed once it is this old (a process id
/// reused by an unrelated process must not keep a crashed run's staging forever).
const STALE_AGE: std::time::Duration = std::time::Duration::from_secs(24 * 3600);

/// How a plan directory may be written.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Write into an existing non-empty directory that flathand did not write (`--force`): the plan's
    /// own files ([`PLAN_FILES`], [`MARKER`]) are overwritten there and nothing else is touched. The
    /// protected directories (see [`check_plan_directory`]) are refused even so.
    pub force: bool,
    /// The hand file being planned: its directory and every parent of it are refused as output.
    pub hand: Option<PathBuf>,
}

/// Writes the files of a verified plan into `dir` with the default [`WriteOptions`]; see
/// [`write_directory_with`].
pub fn write_plan(dir: &Path, verified: &VerifiedPlan) -> Result<()> {
    write_plan_with(dir, verified, &WriteOptions::default())
}

/// Writes the files of a verified plan (`trajectory.csv`, `torques.csv` when the plan has torques,
/// `plan.json`, `report.json`) into `dir`; see [`write_directory_with`].
pub fn write_plan_with(dir: &Path, verified: &VerifiedPlan, options: &WriteOptions) -> Result<()> {
    write_plan_files(
        dir,
        &verified.plan.hand.to_json(),
        &verified.plan.trajectory,
        &verified.report,
        options,
    )
}

/// Writes the files of a plan of any structure — `trajectory.csv`, `torques.csv` when the table has
/// `tau…` columns, `plan.json` (the description as JSON, with its `structure` key) and
/// `report.json` — into `dir`, as [`write_directory_with`] writes them. A structure defined outside
/// flathand writes its plans with this (`examples/custom_structure.rs`).
pub fn write_plan_files(
    dir: &Path,
    plan_json: &str,
    trajectory: &Table,
    report: &crate::verification::Report,
    options: &WriteOptions,
) -> Result<()> {
    let mut files = unverified_plan_files(plan_json, trajectory);
    files.push(("report.json", report.to_json().into_bytes()));
    write_directory_with(dir, &files, options)
}

/// The files of a plan before its verification: `trajectory.csv`, `torques.csv` where the table
/// has torques, and `plan.json`.
fn unverified_plan_files(plan_json: &str, trajectory: &Table) -> Vec<(&'static str, Vec<u8>)> {
    let mut files = vec![("trajectory.csv", trajectory_csv(trajectory))];
    if let Some(torques) = torques_csv(trajectory) {
        files.push(("torques.csv", torques));
    }
    files.push(("plan.json", plan_json.as_bytes().to_vec()));
    files
}

/// The main job: plans `hand`, verifies the plan and writes its files into `dir` (as
/// [`write_plan_with`]) when every check passed. The files are formatted while the plan is being
/// verified, on rayon's thread pool (`RAYON_NUM_THREADS`); nothing is written before the
/// verification passed.
///
/// # Errors
/// The errors of [`crate::structures::build`], of planning and of verification
/// ([`Error::Verification`] when a check fails), and those of [`write_directory_with`].
pub fn plan_verify_and_write(
    hand: &crate::Hand,
    dir: &Path,
    options: &WriteOptions,
) -> Result<VerifiedPlan> {
    let structure = crate::structures::build(hand)?;
    let plan = structure.plan()?;
    let (report, mut files) = rayon::join(
        || structure.verify(&plan),
        || unverified_plan_files(&plan.hand.to_json(), &plan.trajectory),
    );
    let mut report = report?;
    report.ensure_passed()?;
    crate::plan::add_peak_torques(&plan, &mut report)?;
    files.push(("report.json", report.to_json().into_bytes()));
    write_directory_with(dir, &files, options)?;
    Ok(VerifiedPlan { plan, report })
}

/// [`write_directory_with`] with the default [`WriteOptions`].
pub fn write_directory(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<()> {
    write_directory_with(dir, files, &WriteOptions::default())
}

/// What an existing output directory holds.
#[derive(Debug)]
enum Existing {
    /// Nothing (or only flathand's staging entries).
    Empty,
    /// A plan directory written by flathand: the plan files it lists (only names of [`PLAN_FILES`]).
    Flathand(Vec<String>),
    /// Something else, accepted because of `--force`: none of its files is flathand's.
    Forced,
}

/// The output directory, resolved: `dir` is absolute with a canonical parent (symbolic links followed,
/// `.` and `..` resolved), `exists` whether it is there now.
#[derive(Debug)]
struct Target {
    dir: PathBuf,
    exists: bool,
}

fn output_error(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

fn refused(path: &Path, reason: impl Into<String>) -> Error {
    Error::OutputRefused {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Resolves `out` to an absolute path whose existing part is canonical (symbolic links followed, `..`
/// taken on the real directories) and whose missing part is normalized lexically.
fn resolve(out: &Path) -> Result<Target> {
    let cwd = std::env::current_dir().map_err(|e| output_error(Path::new("."), e))?;
    let absolute = cwd.join(out);
    match std::fs::symlink_metadata(&absolute) {
        Ok(meta) => {
            let dir = std::fs::canonicalize(&absolute).map_err(|_| {
                refused(
                    out,
                    "is a symbolic link to a missing directory (create the directory or use \
                     another --out)",
                )
            })?;
            if !dir.is_dir() {
                return Err(output_error(
                    out,
                    if meta.file_type().is_symlink() {
                        "is a symbolic link to something that is not a directory"
                    } else {
                        "exists and is not a directory"
                    },
                ));
            }
            Ok(Target { dir, exists: true })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // the nearest ancestor that exists is made canonical; the rest does not exist, so no
            // symbolic link can sit in it and `..` is taken lexically
            let ancestor = absolute
                .ancestors()
                .find(|a| std::fs::symlink_metadata(a).is_ok())
                .unwrap_or(Path::new("/"));
            let base = std::fs::canonicalize(ancestor).map_err(|e| output_error(ancestor, e))?;
            if !base.is_dir() {
                return Err(output_error(ancestor, "exists and is not a directory"));
            }
            let mut dir = base.clone();
            let rest = absolute.strip_prefix(ancestor).unwrap_or(Path::new(""));
            for component in rest.components() {
                match component {
                    std::path::Component::Normal(name) => dir.push(name),
                    std::path::Component::ParentDir => {
                        dir.pop();
                    }
                    _ => {}
                }
            }
            if std::fs::symlink_metadata(&dir).is_ok() {
                // `new/../existing`: the normalized path exists after all
                return resolve(&dir);
            }
            Ok(Target { dir, exists: false })
        }
        Err(e) => Err(output_error(out, e)),
    }
}

/// Refuses the directories that are never an output directory, even with `--force`: `/`, `$HOME`,
/// the current directory and its parents, the hand file's directory and its parents.
fn check_protected(out: &Path, dir: &Path, options: &WriteOptions) -> Result<()> {
    let refuse = |what: &str| {
        Err(refused(
            out,
            format!("is {what}; flathand never writes a plan there (choose a new directory)"),
        ))
    };
    if dir.parent().is_none() {
        return refuse("the root directory");
    }
    if let Some(home) = std::env::var_os("HOME").and_then(|h| std::fs::canonicalize(h).ok()) {
        if dir == home {
            return refuse("the home directory");
        }
    }
    if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize) {
        if cwd.starts_with(dir) {
            return refuse("the current directory or a parent of it");
        }
    }
    if let Some(hand) = &options.hand {
        if let Some(hand_dir) = std::fs::canonicalize(hand)
            .ok()
            .and_then(|h| h.parent().map(Path::to_path_buf))
        {
            if hand_dir.starts_with(dir) {
                return refuse("the hand file's directory or a parent of it");
            }
        }
    }
    Ok(())
}

/// The plan files listed by the marker of `dir`: `Ok(None)` when there is no marker, `Err` with the
/// reason when there is one that flathand cannot read.
fn read_marker(dir: &Path) -> std::result::Result<Option<Vec<String>>, String> {
    let path = dir.join(MARKER);
    match std::fs::symlink_metadata(&path) {
        Err(_) => return Ok(None),
        Ok(meta) if !meta.is_file() => return Err(format!("`{MARKER}` is not a regular file")),
        Ok(_) => {}
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("`{MARKER}`: {e}"))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("`{MARKER}` is not JSON: {e}"))?;
    match value.get("format").and_then(serde_json::Value::as_u64) {
        Some(MARKER_FORMAT) => {}
        Some(format) if format > MARKER_FORMAT => {
            return Err(format!(
                "`{MARKER}` has format {format}: written by a newer flathand"
            ))
        }
        _ => return Err(format!("`{MARKER}` has no known `format`")),
    }
    let files = value
        .get("files")
        .and_then(serde_json::Value::as_array)
        .ok_or_else(|| format!("`{MARKER}` has no `files` list"))?;
    Ok(Some(
        files
            .iter()
            .filter_map(serde_json::Value::as_str)
            .filter(|name| PLAN_FILES.contains(name))
            .map(String::from)
            .collect(),
    ))
}

/// The marker's text for `files`.
fn marker_json(files: &[String], complete: bool) -> Vec<u8> {
    let value = serde_json::json!({
        "format": MARKER_FORMAT,
        "writer": concat!("flathand ", env!("CARGO_PKG_VERSION")),
        "complete": complete,
        "files": files,
    });
    let mut text = serde_json::to_string_pretty(&value).expect("a JSON value serializes");
    text.push('\n');
    text.into_bytes()
}

/// What the existing directory `dir` is, or why it is refused.
fn classify(out: &Path, dir: &Path, options: &WriteOptions) -> Result<Existing> {
    let entries = std::fs::read_dir(dir).map_err(|e| output_error(out, e))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| output_error(out, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if parse_staging(&name, "plan").is_none() {
            names.push(name);
        }
    }
    for name in PLAN_FILES.iter().chain([&MARKER]) {
        if dir.join(name).symlink_metadata().is_ok_and(|m| m.is_dir()) {
            return Err(refused(
                out,
                format!("holds a directory named `{name}`, the name of a plan file"),
            ));
        }
    }
    if names.is_empty() {
        return Ok(Existing::Empty);
    }
    let not_ours = |why: String| {
        if options.force {
            Ok(Existing::Forced)
        } else {
            Err(refused(
                out,
                format!(
                    "{why}; flathand replaces only an empty directory or one it wrote (use \
                     --force to write the plan's files into it anyway, or choose another --out)"
                ),
            ))
        }
    };
    match read_marker(dir) {
        Ok(Some(files)) => Ok(Existing::Flathand(files)),
        // Without a marker nothing in the directory is known to be flathand's — not even files
        // named like a plan's, which another tool following the output contract writes too (a
        // plan directory of a flathand from before the marker needs --force once).
        Ok(None) => not_ours(format!("is not empty and has no `{MARKER}`")),
        Err(reason) => not_ours(format!("has a marker flathand cannot read: {reason}")),
    }
}

/// Checks, without changing anything, that `out` may receive a plan: the refusals of
/// [`write_directory_with`] (a protected directory, a non-empty directory flathand did not write
/// without `force`, a symbolic link to nothing), so that the command can refuse before planning.
pub fn check_plan_directory(out: &Path, options: &WriteOptions) -> Result<()> {
    let target = resolve(out)?;
    check_protected(out, &target.dir, options)?;
    if target.exists {
        classify(out, &target.dir, options)?;
    }
    Ok(())
}

/// Process-wide counter of staging names.
static STAGING_COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Staging paths of this process that are in use (a stale-staging sweep never removes them).
static ACTIVE_STAGING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn random_u64(counter: u64) -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    hasher.write_u128(nanos);
    hasher.write_u64(counter);
    hasher.write_u32(std::process::id());
    hasher.finish()
}

/// A fresh staging name for `base`: `.{base}.flathand-staging-{pid}-{counter}-{random}`.
fn staging_name(base: &str) -> String {
    let counter = STAGING_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!(
        ".{base}{STAGING_TAG}{}-{counter}-{:016x}",
        std::process::id(),
        random_u64(counter)
    )
}

/// The owning process id when `name` is a staging name for `base`.
fn parse_staging(name: &str, base: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_prefix(base)?;
    let rest = rest.strip_prefix(STAGING_TAG)?;
    let mut parts = rest.split('-');
    let pid = parts.next()?.parse::<u32>().ok()?;
    let counter = parts.next()?;
    let random = parts.next()?;
    let valid = !counter.is_empty()
        && counter.bytes().all(|b| b.is_ascii_digit())
        && random.len() == 16
        && random.bytes().all(|b| b.is_ascii_hexdigit())
        && parts.next().is_none();
    valid.then_some(pid)
}

/// Whether process `pid` is known to have ended (Linux: no `/proc/{pid}`); `false` where this cannot
/// be told.
fn process_ended(pid: u32) -> bool {
    cfg!(target_os = "linux")
        && Path::new("/proc/self").exists()
        && !Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes the stale staging entries for `base` in `dir`: those of a process that has ended, of an
/// earlier process with this process's id, or older than [`STALE_AGE`]. Inside a staging directory
/// only flathand's own file names are removed; a directory that still holds anything else is kept.
fn remove_stale_staging(dir: &Path, base: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let active = ACTIVE_STAGING.lock().map(|a| a.clone()).unwrap_or_default();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = parse_staging(&name, base) else {
            continue;
        };
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age > STALE_AGE);
        let stale = old
            || (pid == std::process::id() && !active.contains(&path))
            || (pid != std::process::id() && process_ended(pid));
        if !stale {
            continue;
        }
        if meta.is_dir() {
            for file in PLAN_FILES.iter().chain([&MARKER, &TRANSITION_MARKER]) {
                let _ = std::fs::remove_file(path.join(file));
            }
            let _ = std::fs::remove_dir(&path);
        } else if meta.is_file() {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// A staging file or directory of this process, removed on drop unless consumed.
struct Staging {
    path: PathBuf,
    /// File names written inside (for a staging directory).
    files: Vec<String>,
    consumed: bool,
}

impl Staging {
    fn register(path: PathBuf) -> Staging {
        if let Ok(mut active) = ACTIVE_STAGING.lock() {
            active.push(path.clone());
        }
        Staging {
            path,
            files: Vec::new(),
            consumed: false,
        }
    }

    /// Creates a fresh staging directory for `base` in `parent`.
    fn directory(parent: &Path, base: &str) -> Result<Staging> {
        loop {
            let path = parent.join(staging_name(base));
            match std::fs::create_dir(&path) {
                Ok(()) => return Ok(Staging::register(path)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(output_error(parent, e)),
            }
        }
    }

    /// Writes `bytes` to a fresh staging file for `name` in `dir`.
    fn file(dir: &Path, name: &str, bytes: &[u8]) -> Result<Staging> {
        loop {
            let path = dir.join(staging_name(name));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut file) => {
                    let staging = Staging::register(path);
                    file.write_all(bytes)
                        .map_err(|e| output_error(&dir.join(name), e))?;
                    return Ok(staging);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(output_error(&dir.join(name), e)),
            }
        }
    }

    /// Writes a file inside this staging directory.
    fn write(&mut self, name: &str, bytes: &[u8], shown: &Path) -> Result<()> {
        self.files.push(name.to_string());
        let mut file =
            std::fs::File::create(self.path.join(name)).map_err(|e| output_error(shown, e))?;
        file.write_all(bytes).map_err(|e| output_error(shown, e))
    }

    fn unregister(&self) {
        if let Ok(mut active) = ACTIVE_STAGING.lock() {
            active.retain(|p| p != &self.path);
        }
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.consumed {
            if self.path.is_dir() {
                for file in &self.files {
                    let _ = std::fs::remove_file(self.path.join(file));
                }
                let _ = std::fs::remove_dir(&self.path);
            } else {
                let _ = std::fs::remove_file(&self.path);
            }
        }
        self.unregister();
    }
}

/// An exclusive advisory lock on a directory, held while it lives (`None` where the file system
/// does not lock directories).
fn lock_directory(dir: &Path) -> Option<std::fs::File> {
    let handle = std::fs::File::open(dir).ok()?;
    handle.lock().ok()?;
    Some(handle)
}

/// Creates the missing directories of `dir` (absolute) one by one; returns those created, first the
/// outermost.
fn create_missing(dir: &Path) -> Result<Vec<PathBuf>> {
    let missing: Vec<&Path> = dir
        .ancestors()
        .take_while(|a| std::fs::symlink_metadata(a).is_err())
        .collect();
    let mut created = Vec::new();
    for path in missing.into_iter().rev() {
        match std::fs::create_dir(path) {
            Ok(()) => created.push(path.to_path_buf()),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && path.is_dir() => {}
            Err(e) => {
                remove_created(&created);
                return Err(output_error(path, e));
            }
        }
    }
    Ok(created)
}

/// Removes directories made by [`create_missing`] that are still empty, innermost first.
fn remove_created(created: &[PathBuf]) {
    for path in created.iter().rev() {
        let _ = std::fs::remove_dir(path);
    }
}

/// Writes `files` (names from [`PLAN_FILES`]) and the [`MARKER`] into the plan directory `out`.
///
/// * `out` is resolved first: symbolic links are followed (a link to a missing directory is refused),
///   `..` is taken on the real directories, missing parents are created.
/// * Refused with [`Error::OutputRefused`] (nothing changed): `/`, `$HOME`, the current directory or a
///   parent of it, the hand file's directory or a parent of it; a non-empty directory without a
///   readable [`MARKER`] unless `options.force`; a directory holding a directory of a plan file's
///   name.
/// * Every file is written in full in a staging directory with a unique
///   name (`.{name}.flathand-staging-{pid}-{counter}-{random}`) before anything visible changes.
/// * Under an exclusive lock on the parent directory (concurrent plans take turns): stale staging
///   entries of crashed runs are removed, the directory is checked again, then a missing directory
///   is created by renaming the staging directory into place; an existing one gets, in this order, a
///   marker listing old and new plan files (`"complete": false`), each new file by `rename` (atomic
///   per file), the final marker, and the removal of the old plan files that the new plan does not
///   have (e.g. `torques.csv`). Nothing else in the directory is touched.
///
/// A crash at any point leaves whole files only, a marker listing every plan file flathand wrote
/// there, and at most a staging entry that the next run into the same directory removes.
///
/// # Errors
/// [`Error::OutputRefused`] and [`Error::Output`] before anything changed; [`Error::OutputIncomplete`]
/// when a rename failed after the directory had started to change.
pub fn write_directory_with(
    out: &Path,
    files: &[(&str, Vec<u8>)],
    options: &WriteOptions,
) -> Result<()> {
    for (name, _) in files {
        if !PLAN_FILES.contains(name) {
            return Err(output_error(
                &out.join(name),
                "is not a plan file name flathand writes",
            ));
        }
    }
    let target = resolve(out)?;
    check_protected(out, &target.dir, options)?;
    if target.exists {
        classify(out, &target.dir, options)?;
    }
    let dir = target.dir;
    let parent = dir
        .parent()
        .ok_or_else(|| refused(out, "is the root directory"))?
        .to_path_buf();
    let name = dir
        .file_name()
        .ok_or_else(|| output_error(out, "is not a directory name"))?
        .to_string_lossy()
        .into_owned();
    let created = create_missing(&parent)?;
    let result = stage_and_swap(out, &dir, &parent, &name, files, options);
    if result.is_err() && !dir.exists() {
        remove_created(&created);
    }
    result
}

fn stage_and_swap(
    out: &Path,
    dir: &Path,
    parent: &Path,
    name: &str,
    files: &[(&str, Vec<u8>)],
    options: &WriteOptions,
) -> Result<()> {
    let new_files: Vec<String> = files.iter().map(|(n, _)| n.to_string()).collect();
    // inside an existing directory the staging is on the directory's own file system
    let mut staging = if dir.is_dir() {
        Staging::directory(dir, "plan")?
    } else {
        Staging::directory(parent, name)?
    };
    for (file, bytes) in files {
        staging.write(file, bytes, &out.join(file))?;
    }
    staging.write(MARKER, &marker_json(&new_files, true), &out.join(MARKER))?;

    let _lock = lock_directory(parent);
    remove_stale_staging(parent, name);
    if dir.is_dir() {
        remove_stale_staging(dir, "plan");
    }
    if std::fs::symlink_metadata(dir).is_err() {
        std::fs::rename(&staging.path, dir).map_err(|e| output_error(out, e))?;
        staging.consumed = true;
        return Ok(());
    }
    if !dir.is_dir() {
        return Err(output_error(out, "exists and is not a directory"));
    }
    let old_files = match classify(out, dir, options)? {
        Existing::Flathand(listed) => listed,
        Existing::Empty | Existing::Forced => Vec::new(),
    };
    let mut union = old_files.clone();
    union.extend(new_files.iter().filter(|f| !old_files.contains(f)).cloned());
    staging.write(
        TRANSITION_MARKER,
        &marker_json(&union, false),
        &out.join(MARKER),
    )?;
    // the first change: a marker that lists every plan file the directory will hold
    std::fs::rename(staging.path.join(TRANSITION_MARKER), dir.join(MARKER))
        .map_err(|e| output_error(out, e))?;
    let incomplete = |path: &Path, e: std::io::Error| Error::OutputIncomplete {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    for file in new_files.iter().map(String::as_str).chain([MARKER]) {
        std::fs::rename(staging.path.join(file), dir.join(file))
            .map_err(|e| incomplete(&out.join(file), e))?;
    }
    for file in old_files.iter().filter(|f| !new_files.contains(f)) {
        let path = dir.join(file);
        if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.is_dir()) {
            let _ = std::fs::remove_file(&path);
        }
    }
    staging.files.clear();
    let _ = std::fs::remove_dir(&staging.path);
    staging.consumed = true;
    Ok(())
}

/// Writes `files` (file names and contents) into the directory `dir` (created with its missing
/// parents): each file is written in full as a staging file of a unique name in
/// `dir`, and only when all are complete are they renamed over their targets, so that a failed write
/// (a full disk) leaves every previous file intact and no truncated file. Stale staging files of
/// crashed runs for these names are removed. Returns the paths written, in order.
///
/// # Errors
/// [`Error::Output`] before any target changed; [`Error::OutputIncomplete`] when a rename failed
/// after the first target had been replaced.
pub fn replace_files(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    let absolute = resolve_file_directory(dir)?;
    create_missing(&absolute)?;
    for (name, _) in files {
        if absolute
            .join(name)
            .symlink_metadata()
            .is_ok_and(|m| m.is_dir())
        {
            return Err(output_error(&dir.join(name), "is a directory"));
        }
        remove_stale_staging(&absolute, name);
    }
    let mut staged = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        staged.push(Staging::file(&absolute, name, bytes)?);
    }
    let mut written = Vec::with_capacity(files.len());
    for (index, ((name, _), staging)) in files.iter().zip(&mut staged).enumerate() {
        let shown = dir.join(name);
        if let Err(e) = std::fs::rename(&staging.path, absolute.join(name)) {
            return Err(if index == 0 {
                output_error(&shown, e)
            } else {
                Error::OutputIncomplete {
                    path: shown,
                    reason: e.to_string(),
                }
            });
        }
        staging.consumed = true;
        written.push(shown);
    }
    Ok(written)
}

/// Writes one file through [`replace_files`]; a symbolic link `path` is followed (its target is
/// replaced), a link to nothing is refused.
pub fn replace_file(path: &Path, bytes: Vec<u8>) -> Result<PathBuf> {
    let mut target = path.to_path_buf();
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        target = std::fs::canonicalize(path)
            .map_err(|_| refused(path, "is a symbolic link to a missing file"))?;
    }
    let name = target
        .file_name()
        .ok_or_else(|| output_error(path, "is not a file name"))?
        .to_string_lossy()
        .into_owned();
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    replace_files(&dir, &[(name, bytes)])?;
    Ok(path.to_path_buf())
}

/// The absolute form of a directory to write files into (existing part canonical).
fn resolve_file_directory(dir: &Path) -> Result<PathBuf> {
    Ok(resolve(dir)?.dir)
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

    /// The entries of `dir`, sorted.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn replanning_replaces_the_plan_files_only() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        let files = [
            ("trajectory.csv", b"1".to_vec()),
            ("torques.csv", b"t".to_vec()),
        ];
        write_directory(&dir, &files).unwrap();
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        write_directory(&dir, &[("trajectory.csv", b"2".to_vec())]).unwrap();
        assert_eq!(std::fs::read(dir.join("trajectory.csv")).unwrap(), b"2");
        // the old plan's torques were flathand's, so they go; the notes stay
        assert_eq!(entries(&dir), [MARKER, "notes.txt", "trajectory.csv"]);
        assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"mine");
        assert_eq!(read_marker(&dir).unwrap().unwrap(), ["trajectory.csv"]);
        assert_eq!(entries(root.path()), ["out"]);
    }

    #[test]
    fn a_foreign_directory_is_refused_and_left_alone() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("trajectory.csv"), "mine").unwrap();
        let error = write_directory(&dir, &[("trajectory.csv", b"1".to_vec())]).unwrap_err();
        assert!(matches!(error, Error::OutputRefused { .. }), "{error}");
        assert_eq!(error.exit_code(), 2);
        assert!(error.to_string().contains("--force"), "{error}");
        assert_eq!(std::fs::read(dir.join("trajectory.csv")).unwrap(), b"mine");
        assert_eq!(entries(&dir), ["trajectory.csv"]);
        let force = WriteOptions {
            force: true,
            hand: None,
        };
        write_directory_with(&dir, &[("plan.json", b"{}".to_vec())], &force).unwrap();
        assert_eq!(std::fs::read(dir.join("trajectory.csv")).unwrap(), b"mine");
        assert_eq!(entries(&dir), [MARKER, "plan.json", "trajectory.csv"]);
    }

    #[test]
    fn missing_parents_are_created() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("no/such/out");
        write_directory(&dir, &[("plan.json", b"{}".to_vec())]).unwrap();
        assert_eq!(entries(&dir), [MARKER, "plan.json"]);
    }

    #[test]
    fn staging_names_parse_back_and_only_their_own() {
        let name = staging_name("out");
        assert_eq!(parse_staging(&name, "out"), Some(std::process::id()));
        assert_eq!(parse_staging(&name, "ou"), None);
        assert_eq!(
            parse_staging(".out.flathand-staging-12-3-0123456789abcdef", "out"),
            Some(12)
        );
        for other in [
            ".out.flathand-staging-12-3-0123456789abcde",
            ".out.flathand-staging-12-3-0123456789abcdef-x",
            ".out.flathand-staging-x-3-0123456789abcdef",
            "out.flathand-staging-12-3-0123456789abcdef",
            ".out.previous-12",
        ] {
            assert_eq!(parse_staging(other, "out"), None, "{other}");
        }
        assert_ne!(staging_name("out"), staging_name("out"));
    }

    #[test]
    fn a_marker_of_a_newer_format_is_refused() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join(MARKER), r#"{"format": 2, "files": ["plan.json"]}"#).unwrap();
        std::fs::write(dir.join("plan.json"), "new").unwrap();
        let error = write_directory(&dir, &[("plan.json", b"{}".to_vec())]).unwrap_err();
        assert!(error.to_string().contains("newer flathand"), "{error}");
        assert_eq!(std::fs::read(dir.join("plan.json")).unwrap(), b"new");
    }

    #[test]
    fn a_marker_never_makes_a_foreign_name_flathands() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(
            dir.join(MARKER),
            r#"{"format": 1, "files": ["thesis.tex", "../x", "plan.json"]}"#,
        )
        .unwrap();
        std::fs::write(dir.join("thesis.tex"), "mine").unwrap();
        write_directory(&dir, &[("trajectory.csv", b"1".to_vec())]).unwrap();
        assert_eq!(std::fs::read(dir.join("thesis.tex")).unwrap(), b"mine");
    }
}
