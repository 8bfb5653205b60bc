//! Fuzzing the input parsers: the case parser (`case_file::parse` / `load`, which reads the
//! coupling matrices and the HOA and MONA files a case names, and the inline DFA and LTLf
//! formulas it contains) and the spec parsers on their own (HOA, MONA, LTLf and its
//! translation). Inputs are the example files mutated by proptest strategies, structured (a
//! TOML value replaced by a hostile one, lines deleted, duplicated or swapped) and byte-level
//! (bytes flipped, deleted, inserted, ranges duplicated, dictionary tokens spliced in).
//!
//! Every input must come back as a value or a located error — no panic, no stack overflow
//! (that aborts the test), and no input may take more than [`SLOW`] to be refused. A failing
//! input is shrunk, written to `target/fuzz-failure-*`, and reported; it then belongs in a
//! regression test next to the parser.
//!
//! The run is bounded in time: `SMALLGAIN_FUZZ_SECONDS` (default 8, spread over the targets)
//! and reproducible: `SMALLGAIN_FUZZ_SEED` (default fixed). A longer run:
//! `SMALLGAIN_FUZZ_SECONDS=600 SMALLGAIN_FUZZ_SEED=$RANDOM cargo test --release -p
//! smallgain-model --test fuzz -- --nocapture`.
#![allow(unused_crate_dependencies)]

use proptest::collection::vec;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use smallgain_model::case_file;
use smallgain_spec::{hoa, ltlf, mona};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The longest any single input may take.
const SLOW: Duration = Duration::from_secs(3);

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn budget() -> Duration {
    let s: f64 = std::env::var("SMALLGAIN_FUZZ_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8.0);
    Duration::from_secs_f64(s.max(0.1))
}

fn seed() -> u64 {
    std::env::var("SMALLGAIN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed_2026)
}

/// Tokens spliced into inputs: limits, reserved names, hostile paths, syntax of every format.
const DICT: &[&str] = &[
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "0",
    "-1",
    "1e308",
    "-1e308",
    "5e-324",
    "nan",
    "inf",
    "1000000000",
    "⊥",
    "\"⊥\"",
    "else",
    "\"else\"",
    "[]",
    "{}",
    "[[",
    "]]",
    "{ a = 1 }",
    "\"\"",
    "^1024",
    "^99999999999",
    "(",
    ")",
    "((((((((((((((((",
    "sin(",
    "/0",
    "*0",
    "\n[network]\n",
    "\n[spec]\n",
    "\n[limits]\n",
    "count = 1000000000",
    "barrier_degree = 1000",
    "multiplier_degree = 40",
    "controller_degree = 500",
    "\"/dev/zero\"",
    "\"/etc/passwd\"",
    "\"/proc/self/environ\"",
    "\"room-A.txt\"",
    "\"spec/room.hoa\"",
    "\"spec/room.mona.txt\"",
    "\u{0}",
    "\u{feff}",
    "é",
    "\"\\u0000\"",
    "State: ",
    "State: 0 \"⊥\"",
    "--BODY--",
    "--END--",
    "AP: 99999999",
    "States: 99999999",
    "Start: 0",
    "Acceptance: 1 Inf(0)",
    "[0&1]",
    "[!0|!!1]",
    "&",
    "|",
    "!",
    " X ",
    " U ",
    " G ",
    " F ",
    "->",
    "<->",
    "true",
    "DFA for formula",
    "Initial state: 0",
    "Accepting states: 1",
    "Transitions:",
    "State 0: X -> state 99999999",
];

/// One mutation; indices are taken modulo the input's length.
#[derive(Clone, Debug)]
enum Op {
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, Vec<u8>),
    Dict(usize, usize),
    Duplicate(usize, usize, usize),
    LineValue(usize, usize),
    LineDelete(usize),
    LineDuplicate(usize, usize),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Op::Flip(i, b)),
        (any::<usize>(), 0usize..64).prop_map(|(i, n)| Op::Delete(i, n)),
        (any::<usize>(), vec(any::<u8>(), 1..12)).prop_map(|(i, b)| Op::Insert(i, b)),
        (any::<usize>(), 0..DICT.len()).prop_map(|(i, k)| Op::Dict(i, k)),
        (any::<usize>(), 1usize..200, any::<usize>()).prop_map(|(i, n, d)| Op::Duplicate(i, n, d)),
        (any::<usize>(), 0..DICT.len()).prop_map(|(l, k)| Op::LineValue(l, k)),
        any::<usize>().prop_map(Op::LineDelete),
        (any::<usize>(), any::<usize>()).prop_map(|(l, d)| Op::LineDuplicate(l, d)),
    ]
}

/// Applies `ops` to `bytes`.
fn mutate(bytes: &[u8], ops: &[Op]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for o in ops {
        let n = b.len().max(1);
        match o {
            Op::Flip(i, x) if !b.is_empty() => b[i % n] ^= x | 1,
            Op::Flip(..) => {}
            Op::Delete(i, k) => {
                let s = (i % n).min(b.len());
                let e = (s + k).min(b.len());
                b.drain(s..e);
            }
            Op::Insert(i, x) => {
                let s = (i % n).min(b.len());
                b.splice(s..s, x.iter().copied());
            }
            Op::Dict(i, k) => {
                let s = (i % n).min(b.len());
                b.splice(s..s, DICT[*k].bytes());
            }
            Op::Duplicate(i, k, d) => {
                let s = (i % n).min(b.len());
                let e = (s + k).min(b.len());
                let piece: Vec<u8> = b[s..e].to_vec();
                let at = (d % n).min(b.len());
                b.splice(at..at, piece);
            }
            Op::LineValue(l, _) | Op::LineDelete(l) | Op::LineDuplicate(l, _) => {
                let mut lines: Vec<Vec<u8>> =
                    b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
                let m = lines.len();
                let li = l % m;
                match o {
                    Op::LineValue(_, k) => {
                        if let Some(eq) = lines[li].iter().position(|&c| c == b'=') {
                            lines[li].truncate(eq + 1);
                            lines[li].push(b' ');
                            lines[li].extend_from_slice(DICT[*k].as_bytes());
                        }
                    }
                    Op::LineDelete(_) => {
                        lines.remove(li);
                    }
                    Op::LineDuplicate(_, d) => {
                        let line = lines[li].clone();
                        lines.insert(d % m, line);
                    }
                    _ => {}
                }
                b = lines.join(&b'\n');
            }
        }
    }
    b
}

/// What a target does with an input; `Err` describes a failure (not an input error).
type Check = fn(&[u8], &Path) -> Result<(), String>;

fn check_case(bytes: &[u8], dir: &Path) -> Result<(), String> {
    let result = match std::str::from_utf8(bytes) {
        // Relative file names resolve next to the examples.
        Ok(text) => {
            let name = root().join("examples/fuzz.toml");
            case_file::parse(text, &name.to_string_lossy())
        }
        Err(_) => {
            let p = dir.join("fuzz.toml");
            std::fs::write(&p, bytes).map_err(|e| e.to_string())?;
            case_file::load(&p)
        }
    };
    match result {
        Ok(case) => {
            smallgain_model::labels::label_coverage(&case);
            if case.network.count <= 100_000 {
                let _ = smallgain_model::in_neighbours(&case.network);
            }
            Ok(())
        }
        Err(case_file::CaseError::Invalid { line, column, .. }) if line >= 1 && column >= 1 => {
            Ok(())
        }
        Err(e @ case_file::CaseError::Invalid { .. }) => Err(format!("unlocated error: {e}")),
        Err(_) => Ok(()),
    }
}

fn alphabet() -> Vec<String> {
    ["p0", "p1", "p2", "else"].map(String::from).to_vec()
}

fn located(line: usize, column: usize, what: &str) -> Result<(), String> {
    if line >= 1 && column >= 1 {
        Ok(())
    } else {
        Err(format!("unlocated error: {what}"))
    }
}

fn check_hoa(bytes: &[u8], _: &Path) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    match hoa::parse(&text, &alphabet()) {
        Err(hoa::HoaError::Parse(e)) => located(e.line, e.column, &e.to_string()),
        _ => Ok(()),
    }
}

fn check_mona(bytes: &[u8], _: &Path) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    match mona::parse(&text, &alphabet()) {
        Err(mona::MonaError::Parse(e)) => located(e.line, e.column, &e.to_string()),
        _ => Ok(()),
    }
}

fn check_ltlf(bytes: &[u8], _: &Path) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    match ltlf::parse(&text) {
        Ok(f) => {
            let _ = ltlf::to_dfa(&f, &alphabet());
            Ok(())
        }
        Err(e) => located(e.line, e.column, &e.to_string()),
    }
}

/// Runs `check` on `input`, catching panics and timing it (on the test thread's small stack:
/// deeper recursion than that is a failure too).
fn run_one(check: Check, input: &[u8], dir: &Path) -> Result<(), String> {
    let start = Instant::now();
    let r = catch_unwind(AssertUnwindSafe(|| check(input, dir))).unwrap_or_else(|p| {
        let m = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Err(format!("panic: {m}"))
    });
    let took = start.elapsed();
    if r.is_ok() && took > SLOW {
        return Err(format!("took {took:?} (more than {SLOW:?})"));
    }
    r
}

/// Mutants of `seeds` through `check` until `budget` has passed; returns the count tried.
fn fuzz(name: &str, seeds: &[Vec<u8>], check: Check, budget: Duration) -> usize {
    let dir = std::env::temp_dir().join(format!("smallgain-fuzz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut rng_seed = [0u8; 32];
    rng_seed[..8].copy_from_slice(&seed().to_le_bytes());
    rng_seed[8..8 + name.len().min(24)].copy_from_slice(&name.as_bytes()[..name.len().min(24)]);
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &rng_seed),
    );
    let strategy = (0..seeds.len(), vec(op(), 1..6));
    let start = Instant::now();
    let mut tried = 0;
    // The unmutated seeds first: they must pass as they are.
    for s in seeds {
        if let Err(why) = run_one(check, s, &dir) {
            panic!("{name}: a seed fails: {why}");
        }
    }
    while start.elapsed() < budget {
        let mut tree = strategy.new_tree(&mut runner).expect("a value");
        let (k, ops) = tree.current();
        tried += 1;
        let Err(why) = run_one(check, &mutate(&seeds[k], &ops), &dir) else {
            continue;
        };
        // Shrink: keep simplifying while it still fails.
        let mut failing = (mutate(&seeds[k], &ops), why);
        for _ in 0..300 {
            if !tree.simplify() {
                break;
            }
            let (k, ops) = tree.current();
            let input = mutate(&seeds[k], &ops);
            match run_one(check, &input, &dir) {
                Err(w) => failing = (input, w),
                Ok(()) => {
                    if !tree.complicate() {
                        break;
                    }
                }
            }
        }
        let out = root().join(format!("target/fuzz-failure-{name}-{tried}.bin"));
        let _ = std::fs::write(&out, &failing.0);
        panic!(
            "{name}: mutant {tried} fails: {}\ninput ({}): {:?}",
            failing.1,
            out.display(),
            String::from_utf8_lossy(&failing.0)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{name}: {tried} mutants in {:.1?}", start.elapsed());
    tried
}

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

#[test]
fn case_parser_never_panics_and_locates_every_error() {
    let mut seeds = Vec::new();
    for e in std::fs::read_dir(root().join("examples")).expect("examples") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            seeds.push(std::fs::read(&p).expect("example"));
        }
    }
    seeds.sort();
    let n = fuzz("case", &seeds, check_case, budget().mul_f64(0.55));
    assert!(n > 0);
}

#[test]
fn spec_parsers_never_panic_and_locate_every_error() {
    let b = budget().mul_f64(0.15);
    assert!(fuzz("hoa", &[read("examples/spec/room.hoa")], check_hoa, b) > 0);
    assert!(
        fuzz(
            "mona",
            &[read("examples/spec/room.mona.txt")],
            check_mona,
            b
        ) > 0
    );
    let formulas = [
        "G !(p1 | p2)",
        "p0 & X (p1 U p2) -> F G else",
        "(p0 W p1) <-> !(N p2 R p0)",
    ]
    .map(|f| f.as_bytes().to_vec());
    assert!(fuzz("ltlf", &formulas, check_ltlf, b) > 0);
}
