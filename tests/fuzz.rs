//! Fuzzing of the front door (issue 16, item 6): hand-file text → [`Hand::from_toml_str`] → plan →
//! verify ([`flathand::plan_and_verify`]), on the shipped hand files mutated structurally (a number
//! replaced by an extreme, a line deleted, a table duplicated, two values swapped, the text
//! truncated, random text inserted, the structure renamed) and bytewise (bits flipped, bytes set,
//! deleted or duplicated); text that is not UTF-8 goes through [`Hand::from_file`].
//!
//! Property of every case: no panic, an answer within [`CASE_LIMIT`], every refusal one line with
//! exit code 2 (bad input), and no exit code 1 (a plan that failed its own verification) — except
//! on a grid coarser than [`FINE_SAMPLES`] samples when the same hand plans and verifies at
//! [`FINE_SAMPLES`]: those are the known false refusals of the checks between samples on grids
//! that do not resolve the motion (docs/reliability.md, "Not yet guaranteed"); they are counted,
//! listed, and may be at most [`MAX_COARSE_GRID_SHARE`] of the planned cases.
//!
//! `cargo test --release` runs [`DEFAULT_CASES`] cases with the fixed seed [`DEFAULT_SEED`];
//! `FLATHAND_FUZZ_CASES` sets the number of cases (`.ci/run` runs more), `FLATHAND_FUZZ_SEED` the
//! seed. Each case is generated from the seed and its index alone, so a failure, which prints both,
//! reproduces with `FLATHAND_FUZZ_SEED=… FLATHAND_FUZZ_ONLY=<index> cargo test --release --test
//! fuzz -- --nocapture`; `FLATHAND_FUZZ_KEEP_GOING=1` lists every violation (and coarse-grid
//! refusal) instead of stopping at the first. Nightly Rust (`cargo fuzz`) is not needed: the cases
//! come from proptest's strategies and its ChaCha generator.
//!
//! The shipped hands are rewritten to 51 samples (9, 11 or 21 in one case of eight) before
//! mutation, and a mutated hand that validates with more than [`MAX_PLANNED_SAMPLES`] samples is
//! validated but not planned, so that a case costs milliseconds (the limits of large plans are
//! tested in `tests/strict_input.rs`).

use flathand::{plan_and_verify, Hand};
use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Cases of a normal `cargo test --release` run.
const DEFAULT_CASES: u64 = 5000;
/// Seed of a normal run.
const DEFAULT_SEED: u64 = 16;
/// Longest time one case may take before the run is declared hung.
const CASE_LIMIT: Duration = Duration::from_secs(30);
/// Largest `motion.samples` of a mutated hand that is planned (a larger one is only validated).
const MAX_PLANNED_SAMPLES: usize = 1001;
/// The grid on which a plan refused with exit code 1 on a coarser grid is planned again.
const FINE_SAMPLES: usize = 1001;
/// Largest share of the planned cases that may be [`Tally::coarse_grid_refusals`].
const MAX_COARSE_GRID_SHARE: f64 = 0.01;

/// Values a number of a hand file is replaced by: the ends of f64 and of the integers, non-finite
/// and signed zeros, TOML's other spellings, angle expressions that are not finite, and values of
/// another type.
const EXTREMES: &[&str] = &[
    "0",
    "-1",
    "1",
    "-0.0",
    "1e300",
    "-1e300",
    "1e-308",
    "-1e-308",
    "5e-324",
    "1e400",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "4294967297",
    "1e16",
    "0x10",
    "1_000",
    "\"nan\"",
    "\"pi/0\"",
    "\"1e400 deg\"",
    "\"-inf\"",
    "\"\"",
    "\"∞\"",
    "[]",
    "[1e300, 1e300, 1e300]",
    "true",
    "{}",
];

/// Names the `structure` key is changed to.
const STRUCTURES: &[&str] = &[
    "planar_disc",
    "sphere_plane",
    "sphere_three_planes",
    "special_hand",
    "",
    "Planar_Disc",
    "planar_disc\n[x]",
    "sphere_plane\u{0}",
];

/// Sample counts the shipped hands are rewritten to.
const SAMPLES: &[usize] = &[9, 11, 21, 51, 51, 51, 51, 51];

/// One mutation of a hand file's text (or bytes).
#[derive(Debug, Clone)]
enum Mutation {
    /// The `which`-th number (outside comments) replaced by an extreme.
    Extreme { which: Index, value: &'static str },
    /// A line deleted.
    DeleteLine(Index),
    /// A table (`[name]` or `[[name]]` and its lines) appended once more.
    DuplicateTable(Index),
    /// The values of two `key = value` lines swapped.
    SwapValues(Index, Index),
    /// The text cut at a byte.
    Truncate(Index),
    /// Random text inserted at a byte (at the next character boundary).
    Insert { at: Index, text: String },
    /// The structure's name changed.
    Structure(&'static str),
    /// One bit of a byte flipped.
    FlipBit { at: Index, bit: u8 },
    /// A byte set to any value.
    SetByte { at: Index, byte: u8 },
    /// Up to 16 bytes deleted.
    DeleteBytes { at: Index, len: usize },
    /// Up to 64 bytes duplicated in place.
    DuplicateBytes { at: Index, len: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<Index>(), select(EXTREMES))
            .prop_map(|(which, value)| Mutation::Extreme { which, value }),
        1 => any::<Index>().prop_map(Mutation::DeleteLine),
        1 => any::<Index>().prop_map(Mutation::DuplicateTable),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapValues(a, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        1 => (any::<Index>(), "\\PC{0,8}|[\\[\\]=\"'.,{}#\n\t\u{0}-]{1,4}")
            .prop_map(|(at, text)| Mutation::Insert { at, text }),
        1 => select(STRUCTURES).prop_map(Mutation::Structure),
        1 => (any::<Index>(), 0u8..8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        1 => (any::<Index>(), any::<u8>()).prop_map(|(at, byte)| Mutation::SetByte { at, byte }),
        1 => (any::<Index>(), 1usize..16)
            .prop_map(|(at, len)| Mutation::DeleteBytes { at, len }),
        1 => (any::<Index>(), 1usize..64)
            .prop_map(|(at, len)| Mutation::DuplicateBytes { at, len }),
    ]
}

/// One case: which shipped hand, its sample count, and up to three mutations (none in one case of
/// eight: the shipped hands themselves at few samples).
fn case() -> impl Strategy<Value = (Index, usize, Vec<Mutation>)> {
    (
        any::<Index>(),
        select(SAMPLES),
        prop_oneof![1 => Just(Vec::new()), 7 => prop::collection::vec(mutation(), 1..=3)],
    )
}

/// Byte ranges of the numbers of `text` outside comments: a run of digits with an optional sign,
/// decimal point, exponent and underscores.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    let mut in_string = false;
    while i < text.len() {
        let c = text[i];
        if c == b'\n' {
            in_comment = false;
            in_string = false;
        } else if !in_comment && c == b'"' {
            in_string = !in_string;
        } else if !in_string && c == b'#' {
            in_comment = true;
        }
        let starts_number = c.is_ascii_digit()
            || ((c == b'-' || c == b'+') && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (text[i - 1].is_ascii_alphanumeric() || text[i - 1] == b'_');
        if !in_comment && !in_string && starts_number && !after_word {
            let start = i;
            i += 1;
            while i < text.len()
                && (text[i].is_ascii_digit()
                    || matches!(text[i], b'.' | b'e' | b'E' | b'_')
                    || ((text[i] == b'-' || text[i] == b'+') && matches!(text[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            found.push((start, i));
            continue;
        }
        i += 1;
    }
    found
}

/// Byte ranges of the lines of `text` (without their newline).
fn lines(text: &[u8]) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let mut start = 0;
    for (i, &c) in text.iter().enumerate() {
        if c == b'\n' {
            found.push((start, i));
            start = i + 1;
        }
    }
    if start < text.len() {
        found.push((start, text.len()));
    }
    found
}

/// The next character boundary at or after `at` (bytes that are not UTF-8 count as boundaries).
fn boundary(text: &[u8], mut at: usize) -> usize {
    while at < text.len() && (text[at] & 0b1100_0000) == 0b1000_0000 {
        at += 1;
    }
    at
}

fn apply(text: &mut Vec<u8>, mutation: &Mutation) {
    let len = text.len();
    match mutation {
        Mutation::Extreme { which, value } => {
            let found = numbers(text);
            if !found.is_empty() {
                let (a, b) = found[which.index(found.len())];
                text.splice(a..b, value.bytes());
            }
        }
        Mutation::DeleteLine(which) => {
            let found = lines(text);
            if !found.is_empty() {
                let (a, b) = found[which.index(found.len())];
                text.drain(a..(b + 1).min(len));
            }
        }
        Mutation::DuplicateTable(which) => {
            let found = lines(text);
            let headers: Vec<usize> = (0..found.len())
                .filter(|&k| text[found[k].0..found[k].1].starts_with(b"["))
                .collect();
            if !headers.is_empty() {
                let h = headers[which.index(headers.len())];
                let end = (h + 1..found.len())
                    .find(|&k| text[found[k].0..found[k].1].starts_with(b"["))
                    .map_or(len, |k| found[k].0);
                let mut table = text[found[h].0..end].to_vec();
                if !table.ends_with(b"\n") {
                    table.push(b'\n');
                }
                if !text.ends_with(b"\n") {
                    text.push(b'\n');
                }
                text.extend_from_slice(&table);
            }
        }
        Mutation::SwapValues(first, second) => {
            let found: Vec<(usize, usize)> = lines(text)
                .into_iter()
                .filter_map(|(a, b)| {
                    let line = &text[a..b];
                    let eq = line.iter().position(|&c| c == b'=')?;
                    (!line.starts_with(b"#")).then_some((a + eq + 1, b))
                })
                .collect();
            if found.len() >= 2 {
                let (i, j) = (first.index(found.len()), second.index(found.len()));
                let (i, j) = (i.min(j), i.max(j));
                if i != j {
                    let (x, y) = (found[i], found[j]);
                    let (vx, vy) = (text[x.0..x.1].to_vec(), text[y.0..y.1].to_vec());
                    // the later one first, so that the earlier range stays valid
                    text.splice(y.0..y.1, vx);
                    text.splice(x.0..x.1, vy);
                }
            }
        }
        Mutation::Truncate(at) => text.truncate(at.index(len + 1)),
        Mutation::Insert { at, text: inserted } => {
            let at = boundary(text, at.index(len + 1));
            text.splice(at..at, inserted.bytes());
        }
        Mutation::Structure(name) => {
            let found = lines(text);
            if let Some(&(a, b)) = found
                .iter()
                .find(|(a, b)| text[*a..*b].starts_with(b"structure"))
            {
                let line = format!("structure = {:?}", name);
                text.splice(a..b, line.bytes());
            }
        }
        Mutation::FlipBit { at, bit } => {
            if len > 0 {
                text[at.index(len)] ^= 1 << bit;
            }
        }
        Mutation::SetByte { at, byte } => {
            if len > 0 {
                text[at.index(len)] = *byte;
            }
        }
        Mutation::DeleteBytes { at, len: n } => {
            if len > 0 {
                let a = at.index(len);
                text.drain(a..(a + n).min(len));
            }
        }
        Mutation::DuplicateBytes { at, len: n } => {
            if len > 0 {
                let a = at.index(len);
                let piece = text[a..(a + n).min(len)].to_vec();
                text.splice(a..a, piece);
            }
        }
    }
}

/// The shipped hand files, sorted by name: (name, text).
fn seeds() -> Vec<(String, String)> {
    let mut seeds: Vec<(String, String)> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/hands"))
            .unwrap()
            .map(|entry| entry.unwrap().path())
            .filter(|path| path.extension().is_some_and(|e| e == "toml"))
            .map(|path| {
                (
                    path.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read_to_string(&path).unwrap(),
                )
            })
            .collect();
    seeds.sort();
    assert!(seeds.len() >= 9, "the seed corpus is hands/*.toml");
    seeds
}

/// The hand text with its `samples = N` line rewritten to `samples`.
fn with_samples(text: &str, samples: usize) -> String {
    text.lines()
        .map(|line| {
            if line.trim_start().starts_with("samples") {
                format!("samples = {samples}")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The generator of case `index` of the run with `seed`: independent of every other case.
fn runner(seed: u64, index: u64) -> TestRunner {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&index.to_le_bytes());
    bytes[16..].copy_from_slice(b"flathand-fuzz-16");
    TestRunner::new_with_rng(
        Config {
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// What became of one case.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
struct Tally {
    parse_refused: u64,
    plan_refused: u64,
    planned: u64,
    not_planned_large: u64,
    /// Plans refused with exit code 1 at fewer than [`FINE_SAMPLES`] samples that plan and
    /// verify at [`FINE_SAMPLES`]: the known false refusals of the checks between samples on grids
    /// that do not resolve the motion (docs/reliability.md).
    coarse_grid_refusals: u64,
    /// The refusal of the last of them.
    last_coarse: Option<String>,
}

/// The bytes of case `index`, and a description of it for a failure message.
fn generate(seeds: &[(String, String)], seed: u64, index: u64) -> (Vec<u8>, String) {
    let mut runner = runner(seed, index);
    let (which, samples, mutations) = case().new_tree(&mut runner).unwrap().current();
    let (name, text) = &seeds[which.index(seeds.len())];
    let mut bytes = with_samples(text, samples).into_bytes();
    for m in &mutations {
        apply(&mut bytes, m);
    }
    let description = format!("{name} at {samples} samples with {mutations:?}");
    (bytes, description)
}

/// Runs one case: parse (from the text, or from a file when the bytes are not UTF-8), validate,
/// plan and verify. `Err` describes a violation of the property.
fn run_case(bytes: &[u8], tally: &mut Tally) -> Result<(), String> {
    let parsed = match std::str::from_utf8(bytes) {
        Ok(text) => Hand::from_toml_str(text, "<fuzz>"),
        Err(_) => {
            // the file path refuses text that is not UTF-8; a temporary file per such case
            let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
            let path = dir.path().join("hand.toml");
            std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
            Hand::from_file(&path)
        }
    };
    let hand = match parsed {
        Ok(hand) => hand,
        Err(e) => {
            tally.parse_refused += 1;
            return check_refusal(&e, "parse");
        }
    };
    let samples = match &hand {
        Hand::PlanarDisc(h) => h.motion.samples,
        Hand::SpherePlane(h) => h.motion.samples,
        Hand::SphereThreePlanes(h) => h.motion.samples,
        Hand::SpecialHand(h) => h.motion.samples,
    };
    if samples > MAX_PLANNED_SAMPLES {
        tally.not_planned_large += 1;
        return Ok(());
    }
    match plan_and_verify(&hand) {
        Ok(verified) => {
            if !verified.report.passed {
                return Err("a plan was returned although its report did not pass".into());
            }
            tally.planned += 1;
            Ok(())
        }
        Err(e) if e.exit_code() == 1 && samples < FINE_SAMPLES => {
            // a coarse grid: the same hand on a grid that resolves the motion
            let mut fine = hand.clone();
            match &mut fine {
                Hand::PlanarDisc(h) => h.motion.samples = FINE_SAMPLES,
                Hand::SpherePlane(h) => h.motion.samples = FINE_SAMPLES,
                Hand::SphereThreePlanes(h) => h.motion.samples = FINE_SAMPLES,
                Hand::SpecialHand(h) => h.motion.samples = FINE_SAMPLES,
            }
            match plan_and_verify(&fine) {
                Ok(_) => {
                    tally.coarse_grid_refusals += 1;
                    tally.last_coarse = Some(format!("{samples} samples: {e}"));
                    Ok(())
                }
                Err(fine_error) => Err(format!(
                    "plan: exit code 1 at {samples} samples ({e}) and at {FINE_SAMPLES} \
                     samples: {fine_error} (exit code {})",
                    fine_error.exit_code()
                )),
            }
        }
        Err(e) => {
            tally.plan_refused += 1;
            check_refusal(&e, "plan")
        }
    }
}

/// A refusal must have exit code 2 and be one line of bounded length.
fn check_refusal(error: &flathand::Error, stage: &str) -> Result<(), String> {
    let message = error.to_string();
    if error.exit_code() != 2 {
        return Err(format!(
            "{stage}: exit code {} (a validated hand whose plan failed its own verification): \
             {message}",
            error.exit_code()
        ));
    }
    if message.contains('\n') || message.chars().count() > 1000 {
        return Err(format!("{stage}: not one short line: {message:?}"));
    }
    Ok(())
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

/// The fuzz run: cases on a worker thread, watched for panics and hangs by this one.
#[test]
fn mutated_hand_files_are_planned_or_refused_with_exit_2() {
    let seed = env_u64("FLATHAND_FUZZ_SEED").unwrap_or(DEFAULT_SEED);
    let cases = env_u64("FLATHAND_FUZZ_CASES").unwrap_or(DEFAULT_CASES);
    let only = env_u64("FLATHAND_FUZZ_ONLY");
    let keep_going = env_u64("FLATHAND_FUZZ_KEEP_GOING").is_some_and(|v| v != 0);
    let mut violations = 0u64;
    let indices: Vec<u64> = match only {
        Some(index) => vec![index],
        None => (0..cases).collect(),
    };
    let seeds = seeds();
    let (sender, receiver) = mpsc::channel::<(u64, Result<(), String>, Duration, Option<String>)>();
    let worker_seeds = seeds.clone();
    let worker_indices = indices.clone();
    let worker = std::thread::spawn(move || {
        let mut tally = Tally::default();
        for index in worker_indices {
            let (bytes, _) = generate(&worker_seeds, seed, index);
            let start = Instant::now();
            let coarse_before = tally.coarse_grid_refusals;
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_case(&bytes, &mut tally)
            }))
            .unwrap_or_else(|panic| {
                let text = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                Err(format!("panic: {text}"))
            });
            let coarse = (tally.coarse_grid_refusals > coarse_before)
                .then(|| tally.last_coarse.clone().unwrap_or_default());
            if sender
                .send((index, outcome, start.elapsed(), coarse))
                .is_err()
            {
                break;
            }
        }
        tally
    });
    let start = Instant::now();
    let mut slowest = (Duration::ZERO, 0);
    let mut coarse: Vec<u64> = Vec::new();
    for &expected in &indices {
        let (index, outcome, elapsed, was_coarse) = match receiver.recv_timeout(CASE_LIMIT) {
            Ok(report) => report,
            Err(_) => {
                let (_, description) = generate(&seeds, seed, expected);
                panic!(
                    "case {expected} did not finish within {CASE_LIMIT:?} (FLATHAND_FUZZ_SEED={seed} \
                     FLATHAND_FUZZ_ONLY={expected}): {description}"
                );
            }
        };
        if elapsed > slowest.0 {
            slowest = (elapsed, index);
        }
        if let Some(refusal) = was_coarse {
            if coarse.len() < 20 {
                coarse.push(index);
            }
            if keep_going || only.is_some() {
                eprintln!("coarse-grid refusal, case {index}: {refusal}");
            }
        }
        if let Err(violation) = outcome {
            let (bytes, description) = generate(&seeds, seed, index);
            let report = format!(
                "case {index} (FLATHAND_FUZZ_SEED={seed} FLATHAND_FUZZ_ONLY={index}): {violation}\n\
                 {description}\n--- hand file ---\n{}\n--- end ---",
                String::from_utf8_lossy(&bytes)
            );
            if !keep_going {
                panic!("{report}");
            }
            eprintln!("{report}");
            violations += 1;
        }
    }
    let tally = worker
        .join()
        .expect("the worker catches the panics of the cases");
    eprintln!(
        "fuzz: {} cases (seed {seed}) in {:.1} s: {} refused at parsing or validation, {} \
         refused while planning, {} planned and verified, {} validated with more than \
         {MAX_PLANNED_SAMPLES} samples (not planned), {} refused with exit code 1 on a coarse \
         grid and verified at {FINE_SAMPLES} samples{}; slowest case {} ({:.3} s)",
        indices.len(),
        start.elapsed().as_secs_f64(),
        tally.parse_refused,
        tally.plan_refused,
        tally.planned,
        tally.not_planned_large,
        tally.coarse_grid_refusals,
        if coarse.is_empty() {
            String::new()
        } else {
            format!(" (cases {coarse:?})")
        },
        slowest.1,
        slowest.0.as_secs_f64()
    );
    assert_eq!(violations, 0, "violations of the property (listed above)");
    // (a share: one reproduced case, FLATHAND_FUZZ_ONLY, may be a coarse-grid refusal)
    assert!(
        only.is_some()
            || tally.coarse_grid_refusals as f64
                <= MAX_COARSE_GRID_SHARE * (tally.planned as f64 + 1.0),
        "{} coarse-grid refusals of {} planned cases",
        tally.coarse_grid_refusals,
        tally.planned
    );
    if only.is_none() {
        // the run exercised each stage: not everything refused at the parser
        assert!(tally.planned * 10 >= indices.len() as u64, "{tally:?}");
        assert!(
            tally.parse_refused * 10 >= indices.len() as u64,
            "{tally:?}"
        );
    }
}

/// The mutations do what they say on a small text.
#[test]
fn the_mutations_change_the_text_as_described() {
    let text = "structure = \"planar_disc\"\n[motion]\nduration = 1.5 # s\nsamples = 51\n\
                [object]\nmass = -2e-3\nname = \"x1\"\n";
    let mutated = |m: Mutation| {
        let mut bytes = text.as_bytes().to_vec();
        apply(&mut bytes, &m);
        String::from_utf8(bytes).unwrap()
    };
    let index = |k: usize, n: usize| {
        // an Index that selects k of n
        (0..u16::MAX as usize)
            .map(|i| {
                proptest::sample::Index::arbitrary()
                    .new_tree(&mut runner(i as u64, 0))
                    .unwrap()
                    .current()
            })
            .find(|ix| ix.index(n) == k)
            .unwrap()
    };
    assert_eq!(
        numbers(text.as_bytes())
            .iter()
            .map(|&(a, b)| &text[a..b])
            .collect::<Vec<_>>(),
        ["1.5", "51", "-2e-3"]
    );
    assert!(mutated(Mutation::Extreme {
        which: index(2, 3),
        value: "nan"
    })
    .contains("mass = nan\n"));
    assert!(!mutated(Mutation::DeleteLine(index(3, 7))).contains("samples"));
    let duplicated = mutated(Mutation::DuplicateTable(index(1, 2)));
    assert_eq!(duplicated.matches("[object]\nmass = -2e-3").count(), 2);
    let swapped = mutated(Mutation::SwapValues(index(1, 5), index(4, 5)));
    assert!(swapped.contains("duration = \"x1\"\n") && swapped.contains("name = 1.5 # s\n"));
    assert_eq!(
        mutated(Mutation::Truncate(index(10, text.len() + 1))),
        &text[..10]
    );
    assert!(
        mutated(Mutation::Structure("sphere_plane")).starts_with("structure = \"sphere_plane\"\n")
    );
}
