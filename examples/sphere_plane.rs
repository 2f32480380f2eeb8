//! The sphere rolling on a plane (Example 1, Section 4.2, Figure 9 of seed 003) through the library:
//! the two-input plan of the paper's case, whose contact point is an integral variable (a quadrature),
//! then the three-input plan that reaches a full five-dimensional state.
//!
//! Run: `cargo run --release --example sphere_plane`.

use flathand::{plan_and_verify, Hand};

fn main() -> flathand::Result<()> {
    for file in ["sphere_plane.toml", "sphere_plane_three_inputs.toml"] {
        let path = format!("{}/hands/{file}", env!("CARGO_MANIFEST_DIR"));
        let verified = plan_and_verify(&Hand::from_file(&path)?)?;
        let table = &verified.plan.trajectory;
        let last = |name: &str| {
            *table
                .column(name)
                .expect("a column of the output contract")
                .last()
                .unwrap()
        };
        println!("{file}:");
        println!(
            "  final orientation (φ, θ, ψ) = ({:.6}, {:.6}, {:.6}) rad",
            last("phi"),
            last("theta"),
            last("psi")
        );
        println!(
            "  final contact point on the plane (x_c, y_c) = ({:.6e}, {:.6e}) m",
            last("x_c"),
            last("y_c")
        );
        for name in [
            "reintegration",
            "rolling_tangential",
            "quadrature",
            "boundary",
        ] {
            if let Some(check) = verified.report.check(name) {
                println!(
                    "  {name:<20} {:.3e} (≤ {:.0e})",
                    check.relative, check.tolerance
                );
            }
        }
    }
    Ok(())
}
