//! The `flathand` command-line tool.

use clap::{Parser, Subcommand};

/// Motion planning for robot hands with permanent rolling contacts, by differential flatness.
#[derive(Parser)]
#[command(name = "flathand", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Nonholonomy analysis of a catalogue system at a point: Lie brackets, ranks, growth vector,
    /// degree of nonholonomy, rank condition.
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
}

fn main() {
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Analyze { system, params, at } => run_analyze(&system, &params, at.as_deref()),
    };
    std::process::exit(code);
}

/// `flathand analyze`: prints the report on stdout (exit 0) or the error on one line on stderr
/// (exit 2 for bad input).
fn run_analyze(system: &str, params: &[String], at: Option<&str>) -> i32 {
    match flathand::nonholonomy::cli::analyze(system, params, at) {
        Ok(report) => {
            print!("{report}");
            0
        }
        Err(error) => {
            eprintln!("error: {error}");
            error.exit_code()
        }
    }
}
