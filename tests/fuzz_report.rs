//! Fuzzing the report reader: a real `report.json` (written by `smallgain run`) mutated by
//! proptest strategies — structured (a JSON value anywhere in the tree replaced by a hostile
//! one: huge or negative numbers, wrong types, deep nesting, long arrays) and byte-level
//! (flips, deletions, insertions) — goes through the typed schema's `parse` in-process, and a
//! sample of the mutants through `smallgain verify` (the public read path: schema, the
//! embedded case, the classes). No mutant may panic; `verify` exits 0, 2 or 4, never with a
//! crash. The run is bounded by `SMALLGAIN_FUZZ_SECONDS` (default 8), seeded by
//! `SMALLGAIN_FUZZ_SEED`; see docs/case-format.md ("Limits") for a longer run.
#![allow(dead_code)]

use crate::report_schema::schema;

use crate::common::*;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use serde_json::Value;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

fn budget() -> Duration {
    let s: f64 = std::env::var("SMALLGAIN_FUZZ_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8.0);
    Duration::from_secs_f64(s.max(0.1))
}

/// Hostile JSON values.
fn hostile(k: usize) -> Value {
    let deep = (0..200).fold(Value::Null, |v, _| Value::Array(vec![v]));
    let all = [
        serde_json::json!(1e308),
        serde_json::json!(-1e308),
        serde_json::json!(u64::MAX),
        serde_json::json!(i64::MIN),
        serde_json::json!(-1),
        serde_json::json!(0),
        serde_json::json!(0.5),
        serde_json::json!("⊥"),
        serde_json::json!(""),
        serde_json::json!("/dev/zero"),
        Value::Null,
        serde_json::json!(true),
        serde_json::json!([]),
        serde_json::json!({}),
        serde_json::json!(vec![0u8; 1000]),
        deep,
        serde_json::json!("count = 9223372036854775807"),
    ];
    all[k % all.len()].clone()
}

/// Replaces the `n`-th node (pre-order, modulo the node count) of `v` by `with`.
fn replace_nth(v: &mut Value, n: &mut usize, with: &Value) -> bool {
    if *n == 0 {
        *v = with.clone();
        return true;
    }
    *n -= 1;
    match v {
        Value::Array(a) => a.iter_mut().any(|x| replace_nth(x, n, with)),
        Value::Object(o) => o.values_mut().any(|x| replace_nth(x, n, with)),
        _ => false,
    }
}

fn count(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

#[derive(Clone, Debug)]
enum Op {
    Node(usize, usize),
    Flip(usize, u8),
    Delete(usize, usize),
    Insert(usize, Vec<u8>),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (any::<usize>(), any::<usize>()).prop_map(|(n, k)| Op::Node(n, k)),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Op::Flip(i, b)),
        1 => (any::<usize>(), 0usize..64).prop_map(|(i, n)| Op::Delete(i, n)),
        1 => (any::<usize>(), vec(any::<u8>(), 1..8)).prop_map(|(i, b)| Op::Insert(i, b)),
    ]
}

fn mutate(text: &str, ops: &[Op]) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    for o in ops {
        let n = b.len().max(1);
        match o {
            Op::Node(i, k) => {
                if let Ok(mut v) = serde_json::from_slice::<Value>(&b) {
                    let mut at = i % count(&v);
                    replace_nth(&mut v, &mut at, &hostile(*k));
                    b = serde_json::to_vec_pretty(&v).expect("serialises");
                }
            }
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
        }
    }
    b
}

#[test]
fn the_report_reader_never_panics_on_mutated_reports() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let o = smallgain(&[
        "run",
        "--in-process",
        "--out",
        &out.to_string_lossy(),
        "examples/room.toml",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("report.json")).expect("report");
    assert!(schema::parse(&text).is_ok(), "the real report parses");
    let seed = std::env::var("SMALLGAIN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(0x5eed_2026);
    let mut rng_seed = [7u8; 32];
    rng_seed[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &rng_seed),
    );
    let strategy = vec(op(), 1..4);
    let (start, budget) = (Instant::now(), budget());
    let (mut tried, mut verified) = (0, 0);
    let file = dir.path().join("report.json");
    while start.elapsed() < budget {
        let ops = strategy.new_tree(&mut runner).expect("value").current();
        let bytes = mutate(&text, &ops);
        tried += 1;
        let parsed = catch_unwind(AssertUnwindSafe(|| {
            std::str::from_utf8(&bytes).map(|t| schema::parse(t).is_ok())
        }));
        let Ok(parsed) = parsed else {
            panic!(
                "schema::parse panics on: {}",
                String::from_utf8_lossy(&bytes)
            );
        };
        // Through the binary: every mutant that still parses (they re-prove, so they take
        // longer) and one in fifty of the others, for a third of the budget.
        let through_binary = parsed == Ok(true) || tried % 50 == 0;
        if through_binary && start.elapsed() < budget / 3 {
            std::fs::write(&file, &bytes).expect("write");
            let o = smallgain(&["verify", &file.to_string_lossy()]);
            let err = stderr(&o);
            assert!(
                matches!(o.status.code(), Some(0 | 2 | 4)) && !err.contains("panicked"),
                "verify exits {:?} on mutant {tried} ({ops:?}): {err}",
                o.status.code()
            );
            verified += 1;
        }
    }
    eprintln!(
        "report: {tried} mutants parsed, {verified} through `smallgain verify`, in {:.1?}",
        start.elapsed()
    );
    assert!(tried > 0 && verified > 0);
}
