//! The planar disc of Examples 3 and 5 (seed 003, Figure 8) through the library API: parse the hand
//! file, plan, verify, and print what a user checks first — the verification residuals, the smallest
//! normal force of each contact (constraint (25)) and the peak joint torques.
//!
//! Run: `cargo run --release --example planar_disc [HAND.toml]` (default `hands/planar_disc.toml`).
//!
//! This is the shape of every structure's example: only the default hand file changes, because
//! everything printed comes from the structure-independent [`flathand::Report`] and the `tau…` columns.

use flathand::{plan_and_verify, Hand};
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/hands/planar_disc.toml").to_string()
    });
    match run(&path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("planar_disc: {path}: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(path: &str) -> flathand::Result<()> {
    let hand = Hand::from_file(path)?;
    let verified = plan_and_verify(&hand)?;
    let (plan, report) = (&verified.plan, &verified.report);
    let times = plan.trajectory.column("t").expect("the sample times");
    println!(
        "{}: {} samples over [{}, {}] s",
        report.structure,
        plan.trajectory.rows(),
        times[0],
        times[times.len() - 1]
    );
    println!("residuals (relative, each ≤ its tolerance):");
    for check in &report.checks {
        println!(
            "  {:<26} {:>10.3e} ≤ {:.0e}  {}",
            check.name,
            check.relative,
            check.tolerance,
            if check.passed { "ok" } else { "FAILED" }
        );
    }
    println!("normal forces f_i·n_i (constraint (25): positive = the finger pushes):");
    for c in &report.contact_forces {
        println!(
            "  contact {}: min {:.4} N at t = {:.3} s, friction needed |f_t|/f_n ≤ {:.3}",
            c.contact, c.min_normal_force, c.at_time, c.max_tangential_ratio
        );
    }
    println!("peak joint torques |τ| (prismatic joints: N):");
    for name in plan.torque_columns() {
        let values = plan
            .trajectory
            .column(name)
            .expect("a column of the output contract");
        let (at, peak) = values
            .iter()
            .enumerate()
            .map(|(k, v)| (k, v.abs()))
            .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
        println!("  {name:<8} {peak:.4} at t = {:.3} s", times[at]);
    }
    Ok(())
}
