//! End to end, for every shipped hand in `hands/` but the infeasible ones: the hand read from its
//! file once, then per iteration [`flathand::plan_and_verify`] and [`flathand::output::write_plan`]
//! into a temporary directory — what `flathand plan hands/X.toml --out DIR` does after reading
//! the file (`benches/README.md`).

use criterion::{criterion_group, criterion_main, Criterion};
use flathand::Hand;
use std::hint::black_box;
use std::path::PathBuf;

/// The shipped hands that plan (every `hands/*.toml` whose name has no `infeasible`), by name.
fn shipped_hands() -> Vec<(String, Hand)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("hands");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("the hands directory")
        .map(|entry| entry.expect("a directory entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .filter_map(|path| {
            let name = path.file_stem()?.to_string_lossy().into_owned();
            if name.contains("infeasible") {
                return None;
            }
            let hand = Hand::from_file(&path).expect("a shipped hand reads");
            Some((name, hand))
        })
        .collect()
}

fn end_to_end(c: &mut Criterion) {
    let temporary = tempfile::tempdir().expect("a temporary directory");
    for (name, hand) in shipped_hands() {
        let out = temporary.path().join(&name);
        c.bench_function(&format!("end_to_end/{name}"), |b| {
            b.iter(|| {
                let verified = flathand::plan_and_verify(black_box(&hand)).unwrap();
                flathand::output::write_plan(&out, &verified).unwrap();
                black_box(verified)
            })
        });
    }
}

criterion_group!(benches, end_to_end);
criterion_main!(benches);
