//! The `flathand` command: a thin layer over the library.
//!
//! * `flathand` — plans the default hand into `./out/` and prints a summary;
//! * `flathand plan HAND.toml… [--out DIR] [--set KEY=VALUE]…` — plans hand files (several with
//!   `{name}` in `--out`), with values of the files changed;
//! * `flathand sweep HAND.toml --set KEY=START:END:COUNT … --out DIR` — one plan per value and
//!   `DIR/sweep.csv`;
//! * `flathand analyze SYSTEM [--param k=v]… [--at q1,q2,…]` — nonholonomy analysis of a catalogue
//!   system; `flathand analyze --list` lists the catalogue;
//! * `flathand verify DIR [--tol-scale S]` — re-verifies a plan directory from its files alone;
//! * `flathand plot DIR [--out FIGDIR] [--format png,svg,pdf] [--width PX] [--dpi D]` — draws the
//!   plan in DIR (the paper's figures);
//! * `flathand export-mjcf DIR [--out FILE]` — writes a MuJoCo model of the plan in DIR;
//! * `flathand animate DIR [--out FILE]` — writes an animation of the plan in DIR (one SVG file).
//!
//! Bad input prints one line on stderr and exits with code 2; a plan that fails its own verification
//! exits with code 1. Nothing is written unless the plan is complete and verified, and nothing that
//! flathand did not write is replaced (see [`flathand::output::write_directory_with`]).
//!
//! Standard output that is closed (`flathand plan … | head -n 1`) ends the command quietly with exit
//! code 141 (128 + SIGPIPE, as a shell reports a process killed by a broken pipe); standard output
//! that cannot be written otherwise (`> /dev/full`) prints one line on stderr and exits with code 1.
//! Either way the plan files are already written: the summary is printed after them.

use clap::{Parser, Subcommand};
use flathand::{figures, output, plan_and_verify, Error, Hand, VerifiedPlan};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code when standard output is closed before the summary is printed (128 + SIGPIPE).
const EXIT_CLOSED_STDOUT: u8 = 141;

/// The default hand, planned by `flathand` without arguments.
const DEFAULT_HAND: &str = include_str!("../hands/special_hand.toml");
const DEFAULT_HAND_NAME: &str = "hands/special_hand.toml";

#[derive(Parser)]
#[command(
    name = "flathand",
    version,
    about = "Motion planning for robot hands with rolling contacts, by differential flatness",
    long_about = "Motion planning for robot hands with permanent rolling contacts, by differential \
                  flatness (Kiss, Lévine & Lantos, IJRR 2002). Without a command, plans the default \
                  hand (hands/special_hand.toml, Example 6) into ./out/."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a hand file: writes trajectory.csv, torques.csv, plan.json and report.json into DIR.
    Plan {
        /// The hand descriptions (TOML; see docs/hand-format.md): one file, or several with an
        /// `--out` containing `{name}`.
        #[arg(required = true, num_args = 1.., value_name = "HAND")]
        hands: Vec<PathBuf>,
        /// Output directory, created with its missing parents; `{name}` in it is replaced by each
        /// hand file's name without `.toml` (`--out runs/{name}`). An existing one is written only
        /// if it is empty or flathand wrote it (it holds `.flathand-plan.json`); only the plan's
        /// files are replaced there, everything else (figures, notes) is kept.
        #[arg(long, short, default_value = "out")]
        out: PathBuf,
        /// Change a value of the hand file before it is read, by its dotted key (repeatable):
        /// `--set motion.duration=2 --set object.mass=0.5`, `--set fingers[0].tip_radius=0.03`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write into an existing non-empty directory that flathand did not write: the plan's files
        /// are overwritten there, nothing else is touched. Never `/`, `$HOME`, the current directory
        /// or a parent of it, the hand file's directory or a parent of it.
        #[arg(long)]
        force: bool,
    },
    /// Plan a hand file for each value of a range, in parallel: `--set object.mass=0.1:1.0:10`
    /// writes ten plan directories into DIR and `DIR/sweep.csv` (per value: feasible, the smallest
    /// normal force, the friction needed, the peak |τ| of each joint). An infeasible value is a row
    /// of sweep.csv, not a failure: exit 0 when sweep.csv is written, 2 for bad input (nothing
    /// written), 1 when writing fails.
    Sweep {
        /// The hand description (TOML).
        hand: PathBuf,
        /// `KEY=START:END:COUNT` for the swept value (exactly one), `KEY=VALUE` for fixed changes.
        #[arg(long = "set", value_name = "KEY=VALUE", required = true)]
        set: Vec<String>,
        /// The sweep's directory: missing, empty, or an earlier sweep's (it holds a sweep.csv
        /// written by flathand).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Re-verify a plan directory from its files alone (trajectory.csv, torques.csv, plan.json), with
    /// no access to the planner: exit 0 when every check passes, 1 naming the failed checks, 2 when
    /// the directory or its files are unusable. Works on plans written by any tool that follows
    /// docs/output-contract.md.
    Verify {
        /// A plan directory (written by `flathand plan` or by another tool).
        dir: PathBuf,
        /// Multiply every tolerance by this factor (for plans from tools that work to a looser
        /// precision).
        #[arg(long, value_name = "S", default_value_t = 1.0)]
        tol_scale: f64,
    },
    /// Nonholonomy analysis of a catalogue system at a point: Lie brackets, ranks, growth vector,
    /// degree of nonholonomy, rank condition (see docs/nonholonomy.md).
    Analyze {
        /// Catalogue system (e.g. unicycle, car_rear_drive, n_trailer, sphere_three_planes); see
        /// `--list`.
        #[arg(required_unless_present = "list")]
        system: Option<String>,
        /// List the catalogue: each system's name, dimension n, number of inputs m, parameters and
        /// its source in the seed documents.
        #[arg(long, conflicts_with_all = ["params", "at"])]
        list: bool,
        /// Parameter `name=value` (repeatable), e.g. `--param trailers=3`.
        #[arg(long = "param", value_name = "K=V")]
        params: Vec<String>,
        /// The point q as comma-separated coordinates (default q_k = 0.1 k).
        #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
        at: Option<String>,
    },
    /// Draw the plan in DIR: the paper's figures for its structure and the joint torques, as PNG,
    /// SVG and PDF files in FIGDIR.
    Plot {
        /// A plan directory written by `flathand plan`.
        dir: PathBuf,
        /// Where the figures go (created if needed); default DIR/figures.
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// The formats, comma-separated: png (anti-aliased), svg, pdf (vector).
        #[arg(long, value_name = "LIST", default_value = "png,svg")]
        format: String,
        /// Lay every figure out this many pixels wide (200 to 10000; its height in proportion, the
        /// text keeps its size); default each figure's own width.
        #[arg(long, value_name = "PX")]
        width: Option<u32>,
        /// Resolution of the PNG files, dots per inch (the layout is at 96: `--dpi 192` doubles the
        /// pixels); SVG and PDF are vector files.
        #[arg(long, default_value_t = 96.0)]
        dpi: f64,
    },
    /// Write a MuJoCo model (MJCF) of the hand and object of the plan in DIR (docs/mujoco.md).
    ExportMjcf {
        /// A plan directory (plan.json and trajectory.csv).
        dir: PathBuf,
        /// The model file; default DIR/model.xml.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Animate the plan in DIR: one self-contained SVG file (SMIL; open it in a browser).
    Animate {
        /// A plan directory written by `flathand plan`.
        dir: PathBuf,
        /// The animation file; default DIR/animation.svg.
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => return usage_error(error),
    };
    match cli.command {
        None => plan_command(
            DEFAULT_HAND_NAME,
            || Hand::from_toml_str(DEFAULT_HAND, DEFAULT_HAND_NAME),
            Path::new("out"),
            &output::WriteOptions::default(),
        ),
        Some(Command::Plan {
            hands,
            out,
            force,
            set,
        }) => plan_files_command(&hands, &out, force, &set),
        Some(Command::Sweep { hand, set, out }) => sweep_command(&hand, &set, &out),
        Some(Command::Verify { dir, tol_scale }) => verify_command(&dir, tol_scale),
        Some(Command::Analyze {
            system,
            list,
            params,
            at,
        }) => match (list, system) {
            (false, Some(system)) => run_analyze(&system, &params, at.as_deref()),
            _ => match flathand::nonholonomy::cli::catalogue_list() {
                Ok(text) => finish(&text),
                Err(error) => {
                    print_error(&error.to_string());
                    ExitCode::from(error.exit_code() as u8)
                }
            },
        },
        Some(Command::Plot {
            dir,
            out,
            format,
            width,
            dpi,
        }) => {
            let out = out.unwrap_or_else(|| dir.join("figures"));
            let options = plot_options(&format, width, dpi);
            let plotted = options.and_then(|o| figures::plot_directory_with(&dir, &out, &o));
            report(plotted.map(|files| {
                let mut text = String::new();
                for file in files {
                    let _ = writeln!(text, "wrote {}", file.display());
                }
                text
            }))
        }
        Some(Command::ExportMjcf { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("model.xml"));
            report(flathand::mjcf::export_directory(&dir, &out))
        }
        Some(Command::Animate { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("animation.svg"));
            report(
                figures::animate_directory(&dir, &out)
                    .map(|file| format!("wrote {}\n", file.display())),
            )
        }
    }
}

/// The [`figures::PlotOptions`] of `plot --format LIST --width PX --dpi D`.
fn plot_options(list: &str, width: Option<u32>, dpi: f64) -> Result<figures::PlotOptions, Error> {
    let mut formats = Vec::new();
    for name in list.split(',').filter(|n| !n.trim().is_empty()) {
        let format = figures::Format::from_name(name).ok_or_else(|| {
            Error::field(
                "--format",
                format!(
                    "names `{}`; the formats are png, svg and pdf",
                    flathand::error::one_line(name, flathand::error::MAX_VALUE_CHARS)
                ),
            )
        })?;
        if !formats.contains(&format) {
            formats.push(format);
        }
    }
    let options = figures::PlotOptions {
        formats,
        width,
        dpi,
    };
    options.validate()?;
    Ok(options)
}

/// Prints `text` on standard output: `Ok` when it was written; a closed standard output is exit code
/// [`EXIT_CLOSED_STDOUT`] without a message, any other failure one line on stderr and exit code 1.
fn print_stdout(text: &str) -> Result<(), ExitCode> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            Err(ExitCode::from(EXIT_CLOSED_STDOUT))
        }
        Err(e) => {
            print_error(&format!("cannot write to standard output: {e}"));
            Err(ExitCode::from(1))
        }
    }
}

/// Prints `flathand: error: {message}` on one line on stderr (a failing stderr is ignored: there is
/// nowhere left to report it).
fn print_error(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "flathand: error: {message}");
}

/// Exit code of a finished command whose standard output is `text`.
fn finish(text: &str) -> ExitCode {
    match print_stdout(text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// A command line clap refuses: `--help` and `--version` print as usual (exit 0); any other error is
/// one line on stderr, `flathand: error: …` with clap's first line and a pointer to `--help`
/// (exit 2).
fn usage_error(error: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        error.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        // Help is what the user asked for: print it whole, on stdout (or stderr as clap chooses).
        let _ = error.print();
        return if error.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
            ExitCode::from(2)
        } else {
            ExitCode::SUCCESS
        };
    }
    // clap's message: the lines before its usage block, joined into one.
    let rendered = error.render().to_string();
    let message: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|line| !line.starts_with("Usage:"))
        .filter(|line| !line.is_empty())
        .collect();
    let message = message.join(" ");
    let message = message.strip_prefix("error:").unwrap_or(&message).trim();
    eprintln!(
        "flathand: error: {} (see `flathand --help`)",
        flathand::error::one_line(message, flathand::error::MAX_MESSAGE_CHARS)
    );
    ExitCode::from(2)
}

/// `flathand analyze`: prints the report on stdout, or the error on one line on stderr (exit 2).
fn run_analyze(system: &str, params: &[String], at: Option<&str>) -> ExitCode {
    match flathand::nonholonomy::cli::analyze(system, params, at) {
        Ok(report) => finish(&report.to_string()),
        Err(error) => {
            print_error(&error.to_string());
            ExitCode::from(error.exit_code() as u8)
        }
    }
}

/// `flathand verify`: the checks on stdout; exit 0 when all pass, 1 (and one line on stderr naming
/// each failed check, its worst time and column) when one fails, 2 for an unusable directory.
fn verify_command(dir: &Path, tolerance_scale: f64) -> ExitCode {
    let settings = flathand::verification::VerifySettings { tolerance_scale };
    match flathand::verify_dir(dir, &settings) {
        Ok(report) => {
            let mut text = String::new();
            let _ = writeln!(
                text,
                "{}: {} — {} samples",
                dir.display(),
                report.structure,
                report.samples
            );
            checks_text(&mut text, &report);
            if report.passed {
                let _ = writeln!(text, "every check passed");
                return finish(&text);
            }
            if let Err(code) = print_stdout(&text) {
                return code;
            }
            let failed: Vec<String> = report
                .checks
                .iter()
                .filter(|c| !c.passed)
                .map(|c| c.to_string())
                .collect();
            let _ = writeln!(
                std::io::stderr().lock(),
                "flathand: verify: {} fails: {}",
                flathand::error::one_line(
                    &dir.display().to_string(),
                    flathand::error::MAX_PATH_CHARS
                ),
                failed.join("; ")
            );
            ExitCode::from(1)
        }
        Err(e) => {
            print_error(&e.to_string());
            ExitCode::from(2)
        }
    }
}

/// The checks of a report, one line each (relative figure against tolerance).
fn checks_text(text: &mut String, report: &flathand::Report) {
    let _ = writeln!(text, "verification (relative figure ≤ tolerance):");
    for check in &report.checks {
        let _ = writeln!(
            text,
            "  {:<26} {:>10.3e}  ≤ {:.0e}  {}",
            check.name,
            check.relative,
            check.tolerance,
            if check.passed { "ok" } else { "FAILED" }
        );
    }
}

/// Exit status of a drawing command: its standard output, or an error on one line on stderr.
fn report(result: Result<String, Error>) -> ExitCode {
    match result {
        Ok(text) => finish(&text),
        Err(e) => {
            print_error(&e.to_string());
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// Plans the hand that `load` reads into `out`; an error is one line on stderr (naming the hand file)
/// and its exit code. The output directory is checked before planning, so a refused `--out` costs no
/// planning time.
fn plan_command(
    name: &str,
    load: impl FnOnce() -> Result<Hand, Error>,
    out: &Path,
    options: &output::WriteOptions,
) -> ExitCode {
    let result = output::check_plan_directory(out, options)
        .and_then(|()| load())
        .and_then(|hand| run_plan(&hand, out, options));
    match result {
        Ok(verified) => finish(&summary(name, out, &verified)),
        Err(e) => ExitCode::from(hand_error(name, &e)),
    }
}

/// Prints `error` on one line on stderr, naming `name` (a hand file) unless the message already
/// names a file, and returns its exit code.
fn hand_error(name: &str, e: &Error) -> u8 {
    match e {
        Error::Parse { .. }
        | Error::Read { .. }
        | Error::Output { .. }
        | Error::OutputRefused { .. }
        | Error::OutputIncomplete { .. } => print_error(&e.to_string()),
        _ => print_error(&format!(
            "{}: {e}",
            flathand::error::one_line(name, flathand::error::MAX_PATH_CHARS)
        )),
    }
    e.exit_code() as u8
}

/// The `--set` settings, parsed.
fn settings(set: &[String]) -> Result<Vec<flathand::sweep::Setting>, Error> {
    set.iter()
        .map(|s| flathand::sweep::Setting::parse(s))
        .collect()
}

/// `flathand plan HAND… [--set K=V]… --out DIR`: every hand file is read (with the settings) and
/// every output directory checked before the first plan, so bad input writes nothing (exit 2).
/// Then each hand is planned and written in turn; one that fails is reported on one line and the
/// others still run; the exit code is the largest of theirs.
fn plan_files_command(hands: &[PathBuf], out: &Path, force: bool, set: &[String]) -> ExitCode {
    let settings = match settings(set) {
        Ok(s) => s,
        Err(e) => return ExitCode::from(hand_error("--set", &e)),
    };
    let pattern = out.to_string_lossy();
    if hands.len() > 1 && !pattern.contains("{name}") {
        print_error(&format!(
            "invalid `--out`: {} hand files need an --out containing {{name}} (e.g. --out \
             runs/{{name}}), one directory each",
            hands.len()
        ));
        return ExitCode::from(2);
    }
    let mut jobs = Vec::with_capacity(hands.len());
    for hand in hands {
        let name = hand.display().to_string();
        let stem = hand.file_stem().unwrap_or_default().to_string_lossy();
        let dir = PathBuf::from(pattern.replace("{name}", &stem));
        if let Some((other, _, _)) = jobs
            .iter()
            .find(|(_, d, _): &&(String, PathBuf, _)| *d == dir)
        {
            print_error(&format!(
                "invalid `--out`: {name} and {other} would both be written into {}",
                dir.display()
            ));
            return ExitCode::from(2);
        }
        let options = output::WriteOptions {
            force,
            hand: Some(hand.clone()),
        };
        let loaded = output::check_plan_directory(&dir, &options)
            .and_then(|()| flathand::hand::read_hand_file(hand))
            .and_then(|text| flathand::sweep::hand_with(&text, &name, &settings));
        match loaded {
            Ok(loaded) => jobs.push((name, dir, (loaded, options))),
            Err(e) => return ExitCode::from(hand_error(&name, &e)),
        }
    }
    let mut code = 0;
    for (name, dir, (hand, options)) in &jobs {
        match run_plan(hand, dir, options) {
            Ok(verified) => {
                if let Err(c) = print_stdout(&summary(name, dir, &verified)) {
                    return c;
                }
            }
            Err(e) => code = code.max(hand_error(name, &e)),
        }
    }
    ExitCode::from(code)
}

/// `flathand sweep HAND --set KEY=START:END:COUNT [--set K=V]… --out DIR`.
///
/// Before planning: the settings parse, exactly one is a range, the hand is read and validated
/// with every value, and DIR and every plan directory in it may be written (exit 2 otherwise,
/// nothing written). Then the values are planned in parallel (rayon), each feasible plan written
/// into its directory; a value whose plan fails (forces outside the cones, a singular
/// configuration, a failed verification) is a row `feasible = false` with the reason. Last,
/// `DIR/sweep.csv`. A progress bar is drawn on stderr when it is a terminal.
fn sweep_command(hand: &Path, set: &[String], out: &Path) -> ExitCode {
    match sweep(hand, set, out) {
        Ok(text) => finish(&text),
        Err(e) => ExitCode::from(hand_error(&hand.display().to_string(), &e)),
    }
}

fn sweep(hand: &Path, set: &[String], out: &Path) -> Result<String, Error> {
    use flathand::sweep::{self, Outcome, Row, Setting, Summary};
    use rayon::prelude::*;
    let settings = settings(set)?;
    let mut swept: Option<(usize, Vec<f64>)> = None;
    for (k, setting) in settings.iter().enumerate() {
        if let Some(values) = sweep::range(&format!("--set {}", setting.key), &setting.value)? {
            if let Some((first, _)) = &swept {
                return Err(Error::field(
                    "--set",
                    format!(
                        "both {} and {} are ranges; a sweep varies one value",
                        settings[*first].key, setting.key
                    ),
                ));
            }
            swept = Some((k, values));
        }
    }
    let Some((at, values)) = swept else {
        return Err(Error::field(
            "--set",
            "names no range KEY=START:END:COUNT to sweep (e.g. --set object.mass=0.1:1.0:10)",
        ));
    };
    let key = settings[at].key.clone();
    let name = hand.display().to_string();
    let text = flathand::hand::read_hand_file(hand)?;
    check_sweep_directory(out)?;
    let options = output::WriteOptions {
        force: false,
        hand: Some(hand.to_path_buf()),
    };
    let mut jobs = Vec::with_capacity(values.len());
    for (index, &value) in values.iter().enumerate() {
        let mut these = settings.clone();
        these[at] = Setting {
            key: key.clone(),
            value: ryu::Buffer::new().format(value).to_string(),
        };
        let hand = sweep::hand_with(&text, &name, &these)?;
        let dir = sweep::plan_dir_name(&key, index, values.len(), value);
        output::check_plan_directory(&out.join(&dir), &options)?;
        jobs.push((value, dir, hand));
    }
    let bar = progress_bar(jobs.len());
    let rows: Vec<Result<Row, Error>> = jobs
        .par_iter()
        .map(|(value, dir, hand)| {
            let outcome = match plan_and_verify(hand) {
                Ok(verified) => {
                    output::write_plan_with(&out.join(dir), &verified, &options)?;
                    Outcome::Feasible(Summary::of(&verified))
                }
                Err(e) => Outcome::Infeasible(flathand::error::one_line(
                    &e.to_string(),
                    flathand::error::MAX_MESSAGE_CHARS,
                )),
            };
            bar.inc(1);
            Ok(Row {
                value: *value,
                dir: dir.clone(),
                outcome,
            })
        })
        .collect();
    bar.finish_and_clear();
    let rows: Vec<Row> = rows.into_iter().collect::<Result<_, _>>()?;
    let csv = sweep::sweep_csv(&rows);
    output::replace_files(out, &[("sweep.csv".to_string(), csv.into_bytes())])?;
    let feasible = rows
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Feasible(_)))
        .count();
    let mut text = format!(
        "{name}: swept {key} over {} values: {feasible} feasible, {} infeasible\n",
        rows.len(),
        rows.len() - feasible
    );
    for row in &rows {
        if let Outcome::Infeasible(reason) = &row.outcome {
            let _ = writeln!(text, "  {key} = {}: {reason}", row.value);
        }
    }
    let _ = writeln!(text, "wrote {}", out.join("sweep.csv").display());
    Ok(text)
}

/// A sweep writes into a missing or empty directory, or one holding a `sweep.csv` that flathand
/// wrote (its first columns are [`flathand::sweep::SWEEP_CSV_FIRST_COLUMNS`]): never over a
/// user's file of that name.
fn check_sweep_directory(out: &Path) -> Result<(), Error> {
    let refuse = |reason: &str| Error::OutputRefused {
        path: out.to_path_buf(),
        reason: reason.to_string(),
    };
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        return Err(refuse("is not a directory"));
    }
    let csv = out.join("sweep.csv");
    if csv.exists() {
        let first = std::fs::read_to_string(&csv).unwrap_or_default();
        if first.starts_with(flathand::sweep::SWEEP_CSV_FIRST_COLUMNS) {
            return Ok(());
        }
        return Err(refuse(
            "holds a sweep.csv that flathand did not write; choose another --out",
        ));
    }
    let empty = std::fs::read_dir(out)
        .map(|mut entries| entries.next().is_none())
        .unwrap_or(false);
    if empty {
        Ok(())
    } else {
        Err(refuse(
            "is not empty and holds no sweep of flathand (sweep.csv); choose another --out",
        ))
    }
}

/// A progress bar on stderr when it is a terminal, else a hidden one.
fn progress_bar(count: usize) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(count as u64)
    } else {
        indicatif::ProgressBar::hidden()
    }
}

fn run_plan(
    hand: &Hand,
    out: &Path,
    options: &output::WriteOptions,
) -> Result<VerifiedPlan, Error> {
    output::plan_verify_and_write(hand, out, options)
}

/// The summary printed after a plan was written: structure, samples, every verification figure, the
/// contact forces and the peak torque of every joint with its unit.
fn summary(name: &str, out: &Path, verified: &VerifiedPlan) -> String {
    let mut text = String::new();
    let table = &verified.plan.trajectory;
    let times = table.column("t").unwrap_or_default();
    let _ = writeln!(
        text,
        "{name}: {} — {} samples over [{}, {}] s, {} columns",
        verified.plan.hand.structure_name(),
        table.rows(),
        times[0],
        times[times.len() - 1],
        table.columns()
    );
    checks_text(&mut text, &verified.report);
    if let Some(counts) = &verified.report.force_solver {
        if counts.method == "friction_cone" {
            let _ = writeln!(
                text,
                "forces: friction cones — {} samples solved ({} by the reduced method, the others \
                 by Clarabel), {} to reduced accuracy",
                counts.solved + counts.almost_solved,
                counts.fast_solved,
                counts.almost_solved
            );
            if let Some(needed) = &verified.report.friction_needed {
                let _ = match (needed.at_time, needed.contact) {
                    (Some(t), Some(contact)) => writeln!(
                        text,
                        "friction needed: μ* = {:.6}, binding at t = {t:.4} s at contact {contact}",
                        needed.value
                    ),
                    _ => writeln!(text, "friction needed: none (μ* = 0)"),
                };
            }
        } else {
            let _ = writeln!(text, "forces: minimum norm (73)–(74)");
        }
    }
    if !verified.report.contact_forces.is_empty() {
        let _ = writeln!(
            text,
            "contact forces (normal force f_i·n_i > 0 means the finger pushes, (25)):"
        );
        for c in &verified.report.contact_forces {
            let needed = c
                .friction_needed
                .as_ref()
                .map(|n| format!("; needs μ ≥ {:.6}", n.value))
                .unwrap_or_default();
            let _ = writeln!(
                text,
                "  contact {}: min f·n = {:.6} N at t = {:.3} s; max |f_t|/f_n = {:.4}{needed}{}",
                c.contact,
                c.min_normal_force,
                c.at_time,
                c.max_tangential_ratio,
                if c.pushes_everywhere {
                    ""
                } else {
                    "  — the finger PULLS: (25) fails"
                }
            );
        }
    }
    let peaks = &verified.report.peak_joint_torques;
    if !peaks.is_empty() {
        let _ = writeln!(
            text,
            "peak joint torques |τ_ij| (N for prismatic joints, N·m for revolute ones):"
        );
        let mut finger = 0;
        for peak in peaks {
            if peak.finger != finger {
                if finger != 0 {
                    text.push('\n');
                }
                finger = peak.finger;
                let _ = write!(text, "  finger {finger}:");
            }
            let _ = write!(text, "  τ{} = {:.6} {}", peak.joint, peak.peak, peak.unit);
        }
        text.push('\n');
    }
    let _ = writeln!(text, "wrote {}/", out.display());
    text
}
