//! The three-finger hand of Example 6 (seed 003, Figures 12–13) through the library: minimum-norm
//! forces — every finger carries m g/3 at rest and finger 3 pulls (docs/output-contract.md, misprint 9) — and
//! the same motion with forces inside friction cones, where every finger pushes.
//!
//! Run: `cargo run --release --example special_hand`.

use flathand::{plan_and_verify, Hand};

fn main() -> flathand::Result<()> {
    for file in ["special_hand.toml", "special_hand_friction.toml"] {
        let path = format!("{}/hands/{file}", env!("CARGO_MANIFEST_DIR"));
        let verified = plan_and_verify(&Hand::from_file(&path)?)?;
        let table = &verified.plan.trajectory;
        println!("{file}:");
        let at_start = |name: &str| table.column(name).expect("a column of the output contract")[0];
        for i in 1..=3 {
            println!(
                "  f{i}(0) = ({:+.4}, {:+.4}, {:+.4}) N, cos_{i}(0) = {:+.4}",
                at_start(&format!("f{i}_x")),
                at_start(&format!("f{i}_y")),
                at_start(&format!("f{i}_z")),
                at_start(&format!("cos_{i}"))
            );
        }
        for c in &verified.report.contact_forces {
            println!(
                "  contact {}: min f·n = {:+.4} N at t = {:.3} s{}",
                c.contact,
                c.min_normal_force,
                c.at_time,
                if c.pushes_everywhere {
                    ""
                } else {
                    " — pulls: (25) fails"
                }
            );
        }
        let worst = verified
            .report
            .checks
            .iter()
            .max_by(|a, b| (a.relative / a.tolerance).total_cmp(&(b.relative / b.tolerance)))
            .unwrap();
        println!(
            "  closest check to its tolerance: {} = {:.3e} (≤ {:.0e})",
            worst.name, worst.relative, worst.tolerance
        );
    }
    Ok(())
}
