//! `run` trusts no result it did not compute itself: a worker that returns a certificate for
//! other dynamics or a lowered bound, and a tampered `--cache` entry, are re-proved against the
//! coordinator's own job, rejected, reported (stderr and `execution.rejected`) and solved again;
//! the final bound is the undisturbed run's. Real binary, real worker processes.

use crate::common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `smallgain run CASE --method fixed --out OUT ARGS` with its own iceoryx2 prefix.
fn run(test: &str, case: &str, out: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    run_forms(test, case, out, args, env, "sos")
}

fn run_forms(
    test: &str,
    case: &str,
    out: &Path,
    args: &[&str],
    env: &[(&str, &str)],
    forms: &str,
) -> Output {
    let o = out.to_string_lossy().into_owned();
    let mut c = Command::new(env!("CARGO_BIN_EXE_smallgain"));
    // The paper's SOS form alone: these tests tamper with a barrier's printed coefficients.
    c.args([
        "run",
        case,
        "--method",
        "fixed",
        "--classes",
        "exact",
        "--forms",
        forms,
        "--out",
        &o,
    ])
    .args(args)
    .current_dir(root())
    .env("OPENBLAS_NUM_THREADS", "1")
    .env(
        "SMALLGAIN_IPC_PREFIX",
        format!("sgt{}{test}_", std::process::id()),
    );
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("smallgain runs")
}

fn rejected(r: &Value) -> Vec<Value> {
    r["execution"]["rejected"]
        .as_array()
        .expect("execution.rejected")
        .clone()
}

fn certificate(r: &Value, class: usize) -> &Value {
    &r["classes"][class]["report"]["outcome"]["certificate"]
}

#[test]
fn a_forging_worker_is_caught_its_jobs_solved_in_process_and_the_bound_is_the_honest_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 6);
    let honest_out = dir.path().join("honest");
    let o = run("honest", &case, &honest_out, &["--in-process"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let honest = report(&honest_out);
    assert!(rejected(&honest).is_empty());

    let out = dir.path().join("forged");
    let o = run(
        "forge",
        &case,
        &out,
        &["--workers", "2"],
        &[
            ("SMALLGAIN_FAULT_FORGE_SUBSYSTEM", "2"),
            ("SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM", "4"),
        ],
    );
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{log}");
    let r = report(&out);
    assert_eq!(r["execution"]["executor"], "workers");
    assert_eq!(r["status"], "complete");
    let rej = rejected(&r);
    assert_eq!(rej.len(), 2, "{rej:?}\n{log}");
    for e in &rej {
        assert_eq!(e["source"], "worker", "{e}");
        assert_eq!(e["key"].as_str().map(str::len), Some(64), "{e}");
        let why = e["reason"].as_str().expect("reason");
        match e["subsystem"].as_u64() {
            // Noise-free dynamics: the certificate does not prove the real problem.
            Some(2) => assert!(why.contains("not proved"), "{why}"),
            // A lowered claim: recomputed from the proved constants.
            Some(4) => assert!(why.contains("claimed"), "{why}"),
            other => panic!("unexpected rejection of subsystem {other:?}: {e}"),
        }
    }
    assert!(
        log.contains("(subsystem 2): result from worker rejected")
            && log.contains("(subsystem 4): result from worker rejected"),
        "{log}"
    );
    // The forgeries are gone: the report is the in-process one, bound for bound.
    assert_eq!(r["lower_bound"], honest["lower_bound"]);
    assert_eq!(strip(&r), strip(&honest));
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(md.contains("**rejected** result of job"), "{md}");

    // With the other classes from the cache, only the forged jobs go to the workers; their
    // rejections name their index among the run's jobs, not among those sent.
    let cache = dir.path().join("cache");
    let c = cache.to_string_lossy().into_owned();
    let o = run(
        "fill",
        &case,
        &dir.path().join("fill"),
        &["--in-process", "--cache", &c, "--gain-rounds", "0"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for class in [2, 4] {
        let text = certificate(&honest, class)["barrier_text"]
            .as_str()
            .expect("text");
        std::fs::remove_file(entry_with(&cache, text.as_bytes())).expect("removed");
    }
    let out = dir.path().join("forged-cached");
    let o = run(
        "forgec",
        &case,
        &out,
        &["--workers", "2", "--cache", &c],
        &[
            ("SMALLGAIN_FAULT_FORGE_SUBSYSTEM", "2"),
            ("SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM", "4"),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = report(&out);
    assert_eq!(r["execution"]["from_cache"], 4);
    let jobs: Vec<(u64, u64)> = rejected(&r)
        .iter()
        .map(|e| {
            (
                e["job"].as_u64().unwrap_or(99),
                e["subsystem"].as_u64().unwrap_or(99),
            )
        })
        .collect();
    assert_eq!(jobs, [(2, 2), (4, 4)], "{}", stderr(&o));
    assert_eq!(strip(&r), strip(&honest));
}

/// The cache file whose bytes contain `needle`.
fn entry_with(cache: &Path, needle: &[u8]) -> PathBuf {
    let hits: Vec<PathBuf> = std::fs::read_dir(cache)
        .expect("cache dir")
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let b = std::fs::read(p).expect("entry");
            b.windows(needle.len()).any(|w| w == needle)
        })
        .collect();
    assert_eq!(hits.len(), 1, "{hits:?}");
    hits[0].clone()
}

/// Replaces the one occurrence of `from` in `file` by `to` (same length).
fn patch(file: &Path, from: &[u8], to: &[u8]) {
    assert_eq!(from.len(), to.len());
    let mut b = std::fs::read(file).expect("entry");
    let at = b
        .windows(from.len())
        .position(|w| w == from)
        .expect("bytes found");
    b[at..at + to.len()].copy_from_slice(to);
    std::fs::write(file, b).expect("patched");
}

#[test]
fn tampered_cache_entries_are_rejected_or_re_proved_never_used() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 4);
    let cache = dir.path().join("cache");
    let c = cache.to_string_lossy().into_owned();
    let first = dir.path().join("first");
    let o = run(
        "cache1",
        &case,
        &first,
        &["--in-process", "--cache", &c, "--gain-rounds", "0"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let honest = report(&first);
    assert_eq!(std::fs::read_dir(&cache).expect("cache").count(), 4);

    // Class 0: the barrier's constant term raised (its leading digit counted up), in the
    // centred text that is the certificate (`barrier_text` is its rounded expansion).
    let text = certificate(&honest, 0)["barrier_centred_text"]
        .as_str()
        .expect("barrier text")
        .to_string();
    let at = text.rfind("+ ").expect("a constant term") + 2;
    let lead = text.as_bytes()[at];
    assert!(lead.is_ascii_digit() && lead < b'9', "{text}");
    let mut raised = text.clone().into_bytes();
    raised[at] += 1;
    patch(
        &entry_with(&cache, text.as_bytes()),
        text.as_bytes(),
        &raised,
    );

    // Class 1: the cached bound set to 1e-30 (the f64's bytes, allowing for one ulp of JSON
    // parsing).
    let v = certificate(&honest, 1)["bound"]["value"]
        .as_f64()
        .expect("bound");
    let bytes = [
        v,
        f64::from_bits(v.to_bits() + 1),
        f64::from_bits(v.to_bits() - 1),
    ]
    .into_iter()
    .map(f64::to_le_bytes)
    .find(|b| {
        std::fs::read_dir(&cache)
            .expect("cache")
            .flatten()
            .any(|e| {
                let f = std::fs::read(e.path()).expect("entry");
                f.windows(8).any(|w| w == b)
            })
    })
    .expect("the bound's bytes are in an entry");
    patch(&entry_with(&cache, &bytes), &bytes, &1e-30f64.to_le_bytes());

    // Class 3's entry replaced by class 2's (right format, wrong key material).
    let two = certificate(&honest, 2)["barrier_text"]
        .as_str()
        .expect("text");
    let three = certificate(&honest, 3)["barrier_text"]
        .as_str()
        .expect("text");
    std::fs::copy(
        entry_with(&cache, two.as_bytes()),
        entry_with(&cache, three.as_bytes()),
    )
    .expect("copied");

    let again = dir.path().join("again");
    let o = run(
        "cache2",
        &case,
        &again,
        &["--in-process", "--cache", &c, "--gain-rounds", "0"],
        &[],
    );
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{log}");
    let r = report(&again);
    let rej = rejected(&r);
    assert_eq!(rej.len(), 2, "{rej:?}\n{log}");
    assert!(rej.iter().all(|e| e["source"] == "cache"), "{rej:?}");
    let why = |s: u64| {
        rej.iter()
            .find(|e| e["subsystem"] == s)
            .and_then(|e| e["reason"].as_str())
            .unwrap_or_else(|| panic!("subsystem {s} rejected: {rej:?}"))
            .to_string()
    };
    assert!(why(0).contains("not proved"), "{}", why(0));
    assert!(why(1).contains("claimed bound"), "{}", why(1));
    assert!(log.contains("key material is not this job's"), "{log}");
    assert_eq!(r["execution"]["from_cache"], 1, "{log}");
    assert_eq!(r["execution"]["solved"], 3);
    assert_eq!(r["lower_bound"], honest["lower_bound"]);
    assert_eq!(strip(&r), strip(&honest));
    // The bad entries were replaced by the re-solved results: a third run uses all four.
    let third = dir.path().join("third");
    let o = run(
        "cache3",
        &case,
        &third,
        &["--in-process", "--cache", &c, "--gain-rounds", "0"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = report(&third);
    assert_eq!(r["execution"]["from_cache"], 4, "{}", stderr(&o));
    assert!(rejected(&r).is_empty());
    assert_eq!(strip(&r), strip(&honest));
}

#[test]
fn a_forged_tube_bound_from_a_worker_is_rejected_and_re_solved() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 3);
    let honest_out = dir.path().join("honest");
    let o = run_forms(
        "thonest",
        &case,
        &honest_out,
        &["--in-process"],
        &[],
        "tube",
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let honest = report(&honest_out);
    assert_eq!(
        certificate(&honest, 1)["method"],
        "tube",
        "the tube form is tried"
    );
    let out = dir.path().join("forged");
    let o = run_forms(
        "tforge",
        &case,
        &out,
        &["--workers", "2"],
        &[("SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM", "1")],
        "tube",
    );
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{log}");
    let r = report(&out);
    let rej = rejected(&r);
    assert_eq!(rej.len(), 1, "{rej:?}\n{log}");
    assert_eq!(rej[0]["subsystem"], 1, "{log}");
    assert!(
        rej[0]["reason"]
            .as_str()
            .expect("reason")
            .contains("claimed"),
        "{rej:?}"
    );
    assert_eq!(r["lower_bound"], honest["lower_bound"]);
    assert_eq!(strip(&r), strip(&honest));
}
