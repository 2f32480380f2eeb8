//! Same input, same output (issue 16, item 6): every shipped hand planned twice, and with one and
//! two worker threads (the friction-cone solves run in parallel), writes byte-identical files.

use std::path::Path;
use std::process::Command;

fn plan(hand: &Path, out: &Path, threads: &str) {
    let status = Command::new(env!("CARGO_BIN_EXE_flathand"))
        .env("RAYON_NUM_THREADS", threads)
        .arg("plan")
        .arg(hand)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}: {}",
        hand.display(),
        String::from_utf8_lossy(&status.stderr)
    );
}

#[test]
fn a_plan_is_byte_for_byte_the_same_whatever_the_run_or_thread_count() {
    let root = tempfile::tempdir().unwrap();
    let hands = Path::new(env!("CARGO_MANIFEST_DIR")).join("hands");
    let mut names: Vec<String> = std::fs::read_dir(&hands)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml") && !n.contains("infeasible"))
        .collect();
    names.sort();
    assert!(names.len() >= 8, "{names:?}");
    for name in &names {
        let runs = [("1", "a"), ("2", "b"), ("2", "c")].map(|(threads, run)| {
            let out = root.path().join(format!("{name}-{run}"));
            plan(&hands.join(name), &out, threads);
            out
        });
        for file in ["trajectory.csv", "torques.csv", "plan.json", "report.json"] {
            let read = |dir: &Path| std::fs::read(dir.join(file)).ok();
            let first = read(&runs[0]);
            if file != "torques.csv" {
                assert!(first.is_some(), "{name}: no {file}");
            }
            for other in &runs[1..] {
                assert!(read(other) == first, "{name}: {file} differs between runs");
            }
        }
    }
}
