//! The `flathand` command: a thin layer over the library.
//!
//! * `flathand` — plans the default hand into `./out/` and prints a summary;
//! * `flathand plan HAND.toml [--out DIR]` — plans a hand file;
//! * `flathand analyze SYSTEM [--param k=v]… [--at q1,q2,…]` — nonholonomy analysis of a catalogue
//!   system;
//! * `flathand plot DIR [--out FIGDIR]` — draws the plan in DIR (PNG and SVG, the paper's figures);
//! * `flathand animate DIR [--out FILE]` — writes an animation of the plan in DIR (one SVG file).
//!
//! Bad input prints one line on stderr and exits with code 2; a plan that fails its own verification
//! exits with code 1. Nothing is written unless the plan is complete and verified.

use clap::{Parser, Subcommand};
use flathand::{figures, output, plan_and_verify, Error, Hand, VerifiedPlan};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
        /// Output directory (replaced as a whole when the plan succeeds).
        #[arg(long, short, default_value = "out")]
        out: PathBuf,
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
            Hand::from_toml_str(DEFAULT_HAND, DEFAULT_HAND_NAME),
            Path::new("out"),
        ),
        Some(Command::Plan { hand, out }) => {
            plan_command(&hand.display().to_string(), Hand::from_file(&hand), &out)
        }
        Some(Command::Analyze { system, params, at }) => {
            run_analyze(&system, &params, at.as_deref())
        }
        Some(Command::Plot { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("figures"));
            report(figures::plot_directory(&dir, &out).map(|files| {
                for file in files {
                    println!("wrote {}", file.display());
                }
            }))
        }
        Some(Command::Animate { dir, out }) => {
            let out = out.unwrap_or_else(|| dir.join("animation.svg"));
            report(
                figures::animate_directory(&dir, &out)
                    .map(|file| println!("wrote {}", file.display())),
            )
        }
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
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("flathand: error: {error}");
            ExitCode::from(error.exit_code() as u8)
        }
    }
}

/// Exit status of a drawing command: an error is one line on stderr.
fn report(result: Result<(), Error>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("flathand: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// Plans a loaded hand into `out`; an error is one line on stderr (naming the hand file) and its
/// exit code.
fn plan_command(name: &str, hand: Result<Hand, Error>, out: &Path) -> ExitCode {
    match hand.and_then(|hand| run_plan(&hand, name, out)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            match e {
                Error::Parse { .. } | Error::Read { .. } | Error::Output { .. } => {
                    eprintln!("flathand: error: {e}")
                }
                _ => eprintln!("flathand: error: {name}: {e}"),
            }
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run_plan(hand: &Hand, name: &str, out: &Path) -> Result<(), Error> {
    let verified = plan_and_verify(hand)?;
    output::write_plan(out, &verified)?;
    print_summary(name, out, &verified);
    Ok(())
}

fn print_summary(name: &str, out: &Path, verified: &VerifiedPlan) {
    let table = &verified.plan.trajectory;
    let times = table.times();
    println!(
        "{name}: {} — {} samples over [{}, {}] s, {} columns",
        verified.plan.hand.structure_name(),
        table.rows(),
        times[0],
        times[times.len() - 1],
        table.columns()
    );
    println!("verification (relative figure ≤ tolerance):");
    for check in &verified.report.checks {
        println!(
            "  {:<26} {:>10.3e}  ≤ {:.0e}  {}",
            check.name,
            check.relative,
            check.tolerance,
            if check.passed { "ok" } else { "FAILED" }
        );
    }
    if let Some(counts) = &verified.report.force_solver {
        if counts.method == "friction_cone" {
            println!(
                "forces: friction cones (Clarabel) — {} samples solved, {} to reduced accuracy, at \
                 most {} iterations",
                counts.solved, counts.almost_solved, counts.max_iterations
            );
        } else {
            println!("forces: minimum norm (73)–(74)");
        }
    }
    if !verified.report.contact_forces.is_empty() {
        println!("contact forces (normal force f_i·n_i > 0 means the finger pushes, (25)):");
        for c in &verified.report.contact_forces {
            println!(
                "  contact {}: min f·n = {:.6} N at t = {:.3} s; max |f_t|/f_n = {:.4}{}",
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
            for v in table.expect(name) {
                peak = peak.max(v.abs());
            }
        }
        println!(
            "joint torques: {} columns, peak |τ| = {peak:.6}",
            torques.len()
        );
    }
    println!("wrote {}/", out.display());
}
