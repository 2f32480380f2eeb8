//! Regenerates the paper's figures from the hand files: plans every `hands/*.toml` through the
//! library, writes the plan into a temporary directory (the output contract), and renders its figures
//! (PNG and PDF) and its animation (SVG) into `OUT/<hand>/` — default `docs/figures/`.
//!
//! Run: `cargo run --release --example paper_figures [OUT]`.
//!
//! A hand file whose structure this build does not know (or that does not plan, e.g. the
//! `*infeasible*` files) is skipped with a message, so the example runs on every branch.

use flathand::figures::{self, Format, PlanFiles};
use flathand::{output, plan_and_verify, Hand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/figures"));
    let mut hands: Vec<PathBuf> = match std::fs::read_dir(root.join("hands")) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect(),
        Err(e) => {
            eprintln!("paper_figures: cannot list hands/: {e}");
            return ExitCode::FAILURE;
        }
    };
    hands.sort();
    let scratch = match tempfile::tempdir() {
        Ok(dir) => dir,
        Err(e) => {
            eprintln!("paper_figures: cannot create a temporary directory: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut failed = false;
    for path in &hands {
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        match draw(path, &scratch.path().join(&*stem), &out.join(&*stem)) {
            Ok(Some(files)) => {
                for f in files {
                    println!("wrote {}", f.display());
                }
            }
            Ok(None) => {}
            Err(e) => {
                eprintln!("paper_figures: {}: {e}", path.display());
                failed = true;
            }
        }
    }
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Plans one hand file and draws it; `Ok(None)` when the hand is skipped.
fn draw(hand_file: &Path, plan_dir: &Path, out: &Path) -> flathand::Result<Option<Vec<PathBuf>>> {
    let hand = match Hand::from_file(hand_file) {
        Ok(hand) => hand,
        Err(e) => {
            println!("skipping {}: {e}", hand_file.display());
            return Ok(None);
        }
    };
    let verified = match plan_and_verify(&hand) {
        Ok(v) => v,
        Err(e) => {
            println!("skipping {}: it does not plan: {e}", hand_file.display());
            return Ok(None);
        }
    };
    output::write_plan(plan_dir, &verified)?;
    let plan = PlanFiles::read(plan_dir)?;
    let write = |path: PathBuf, bytes: &[u8]| {
        std::fs::write(&path, bytes)
            .map(|()| path.clone())
            .map_err(|e| flathand::Error::Output {
                path,
                reason: e.to_string(),
            })
    };
    std::fs::create_dir_all(out).map_err(|e| flathand::Error::Output {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })?;
    let mut written = Vec::new();
    for figure in figures::figures(&plan)? {
        for format in [Format::Png, Format::Pdf] {
            let bytes = figures::render(&plan, &figure, format)?;
            let file = format!("{}.{}", figure.name, format.extension());
            written.push(write(out.join(file), &bytes)?);
        }
    }
    let svg = figures::animation_svg(&plan)?;
    written.push(write(out.join("animation.svg"), svg.as_bytes())?);
    Ok(Some(written))
}
