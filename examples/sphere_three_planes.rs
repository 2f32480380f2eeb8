//! The sphere between three planes (Example 2, Section 4.3, Figures 10–11 of seed 003) through the
//! library: the integral variables y_c1, z_c1, z_c2 (quadratures), the algebraic contact coordinates of
//! (18) and the plane positions of (15) at the end of the plan.
//!
//! Run: `cargo run --release --example sphere_three_planes`.

use flathand::{plan_and_verify, Hand};

fn main() -> flathand::Result<()> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/hands/sphere_three_planes.toml"
    );
    let verified = plan_and_verify(&Hand::from_file(path)?)?;
    let table = &verified.plan.trajectory;
    let last = |name: &str| {
        *table
            .column(name)
            .expect("a column of the output contract")
            .last()
            .unwrap()
    };
    println!("contact points in the planes' frames at t_F (m):");
    for (a, b) in [("y_c1", "z_c1"), ("x_c2", "z_c2"), ("x_c3", "y_c3")] {
        println!("  ({a}, {b}) = ({:+.6e}, {:+.6e})", last(a), last(b));
    }
    println!("plane positions at t_F (m), (15):");
    for i in 1..=3 {
        println!(
            "  plane {i}: ({:+.6e}, {:+.6e}, {:+.6e})",
            last(&format!("x_d{i}")),
            last(&format!("y_d{i}")),
            last(&format!("z_d{i}"))
        );
    }
    for check in &verified.report.checks {
        println!(
            "  {:<24} {:.3e} (≤ {:.0e})",
            check.name, check.relative, check.tolerance
        );
    }
    Ok(())
}
