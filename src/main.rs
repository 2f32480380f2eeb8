//! The `flathand` command: a thin layer over the library.
//!
//! * `flathand` — plans the default hand into `./out/` and prints a summary;
//! * `flathand plan HAND.toml [--out DIR]` — plans a hand file;
//! * `flathand analyze SYSTEM [--param k=v]… [--at q1,q2,…]` — nonholonomy analysis of a catalogue
//!   system;
//! * `flathand verify DIR [--tol-scale S]` — re-verifies a plan directory from its files alone;
//! * `flathand plot DIR [--out FIGDIR]` — draws the plan in DIR (PNG and SVG, the paper's figures);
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
        /// The hand description (TOML; see docs/hand-format.md).
        hand: PathBuf,
        /// Output directory, created with its missing parents. An existing one is written only if
        /// it is empty or flathand wrote it (it holds `.flathand-plan.json`); only the plan's files
        /// are replaced there, everything else (figures, notes) is kept.
        #[arg(long, short, default_value = "out")]
        out: PathBuf,
        /// Write into an existing non-empty directory that flathand did not write: the plan's files
        /// are overwritten there, nothing else is touched. Never `/`, `$HOME`, the current directory
        /// or a parent of it, the hand file's directory or a parent of it.
        #[arg(long)]
        force: bool,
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
        /// Catalogue system (e.g. unicycle, car_rear_drive, n_trailer, sphere_three_planes).
        system: String,
        /// Parameter `name=value` (repeatable), e.g. `--param trailers=3`.
        #[arg(long = "param", value_name = "K=V")]
        params: Vec<String>,
        /// The point q as comma-separated coordinates (default q_k = 0.1 k).
        #[arg(long, value_name = "Q1,Q2,...", allow_hyphen_values = true)]
        at: Option<String>,
    },
    /// Draw the plan in DIR: the paper's figures for its structure and the joint torques, as PNG and
    /// SVG files in FIGDIR.
    Plot {
        /// A plan directory written by `flathand plan`.
        dir: PathBuf,
        /// Where the figures go (created if needed); default DIR/figures.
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
        Some(Command::Plan { hand, out, force }) => {
            let options = output::WriteOptions {
                force,
                hand: Some(hand.clone()),
            };
            plan_command(
                &hand.display().to_string(),
                || Hand::from_file(&hand),
                &out,
                &options,
            )
        }
        Some(Command::Verify { dir, tol_scale }) => verify_command(&dir, tol_scale),
        Some(Command::Analyze { system, params, at }) => {
            run_analyze(&system, &params, at.as_deref())
        }
        Some(Command::Plot { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("figures"));
            report(figures::plot_directory(&dir, &out).map(|files| {
                let mut text = String::new();
                for file in files {
                    let _ = writeln!(text, "wrote {}", file.display());
                }
                text
            }))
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
        Err(e) => {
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
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run_plan(
    hand: &Hand,
    out: &Path,
    options: &output::WriteOptions,
) -> Result<VerifiedPlan, Error> {
    let verified = plan_and_verify(hand)?;
    output::write_plan_with(out, &verified, options)?;
    Ok(verified)
}

/// The summary printed after a plan was written: structure, samples, every verification figure, the
/// contact forces and the peak joint torque.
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
    let torques = verified.plan.torque_columns();
    if !torques.is_empty() {
        let mut peak = 0.0_f64;
        for name in &torques {
            for v in table.column(name).unwrap_or_default() {
                peak = peak.max(v.abs());
            }
        }
        let _ = writeln!(
            text,
            "joint torques: {} columns, peak |τ| = {peak:.6}",
            torques.len()
        );
    }
    let _ = writeln!(text, "wrote {}/", out.display());
    text
}
