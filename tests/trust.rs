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
    // One pass (`fixed_run_args`' budget), so each job, forged or tampered, is met once.
    let mut extra = vec!["--forms", forms];
    extra.extend_from_slice(args);
    c.args(fixed_run_args(case, &o, &extra))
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
        let text = certificate(&honest, class)["proof"]["barrier_text"]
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
    let text = certificate(&honest, 0)["proof"]["barrier_centred_text"]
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
    let two = certificate(&honest, 2)["proof"]["barrier_text"]
        .as_str()
        .expect("text");
    let three = certificate(&honest, 3)["proof"]["barrier_text"]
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
        certificate(&honest, 1)["proof"]["form"],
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

/// A two-state case: each state contracting to its own point (`x → 0.5`, `y → 5.5`; unsafe:
/// `x ≥ 3`), or (`swapped`) each driven by the other's value, so that `x` jumps to about 5.5,
/// into the unsafe region, at the first step.
fn two_states(swapped: bool) -> String {
    let (fx, fy) = if swapped {
        ("0.5*y + 2.75 + 0.001*s1", "0.5*x + 0.25 + 0.001*s2")
    } else {
        ("0.5*x + 0.25 + 0.001*s1", "0.5*y + 2.75 + 0.001*s2")
    };
    format!(
        "name = \"two states\"\n\
         [subsystem]\nstates = [\"x\", \"y\"]\nnoise = {{ s1 = \"normal\", s2 = \"normal\" }}\n\
         [subsystem.dynamics]\nx = \"{fx}\"\ny = \"{fy}\"\n\
         [subsystem.sets]\nstate = {{ x = [0, 10], y = [0, 10] }}\n\
         [regions]\n\
         start = {{ box = {{ x = [0.4, 0.6], y = [5.4, 5.6] }}, quantifier = \"all\" }}\n\
         far = {{ box = {{ x = [3, 10], y = [0, 10] }}, quantifier = \"any\" }}\n\
         [safety]\ninitial = \"start\"\nunsafe = [\"far\"]\nhorizon = 5\n\
         [synthesis]\nbarrier_degree = 2\n"
    )
}

/// The honest tube run of [`two_states`]`(false)` written to `dir/two.toml`: its report.
fn honest_two_states(dir: &tempfile::TempDir, test: &str, args: &[&str]) -> (String, Value) {
    let case = write_case(dir, "two.toml", &two_states(false));
    let out = dir.path().join(format!("{test}-honest"));
    let o = run_forms(test, &case, &out, args, &[], "tube");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = report(&out);
    let t = &certificate(&r, 0)["proof"]["tube"];
    assert_eq!(t[0][0], "x", "{t}");
    assert_eq!(t[1][0], "y", "{t}");
    (case, r)
}

#[test]
fn a_report_whose_tube_lists_the_states_in_another_order_fails_verify() {
    let dir = tempfile::tempdir().expect("tmp");
    let (case, honest) = honest_two_states(&dir, "order", &["--in-process"]);
    assert!(
        certificate(&honest, 0)["bound"]["value"]
            .as_f64()
            .is_some_and(|b| b < 1e-100),
        "{honest}"
    );
    // The swapped system's own run: no tube (its class key is what a forger copies).
    let swapped = write_case(&dir, "swapped.toml", &two_states(true));
    let out = dir.path().join("swapped");
    let o = run_forms("oswap", &swapped, &out, &["--in-process"], &[], "tube");
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let key = report(&out)["classes"][0]["key"].clone();
    // The coherent forgery: the swapped system's case (text, hash, file, class key) with the
    // honest tube's entries listed y first, and its conditions in that order. Paired by
    // position, each interval would be proved against the other state's dynamics, which are
    // the honest ones (the code before the fix printed `all checks hold` here).
    let forged_text = two_states(true);
    std::fs::write(&case, &forged_text).expect("case");
    let mut v = honest.clone();
    v["case_source"] = forged_text.clone().into();
    v["case_sha256"] = smallgain::report::load::sha256_hex(&forged_text).into();
    v["classes"][0]["key"] = key;
    let cert = &mut v["classes"][0]["report"]["outcome"]["certificate"];
    cert["proof"]["tube"]
        .as_array_mut()
        .expect("entries")
        .reverse();
    let c = cert
        .pointer_mut("/verification/conditions")
        .and_then(Value::as_array_mut)
        .expect("conditions");
    // [3, 4] are x's two conditions, [5, 6] y's: y's first.
    c[3..7].rotate_left(2);
    let file = dir.path().join("forged.json");
    std::fs::write(&file, serde_json::to_string_pretty(&v).expect("json")).expect("write");
    let o = smallgain(&["verify", &file.to_string_lossy()]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(4), "{out}\n{}", stderr(&o));
    assert!(
        out.contains("FAILED class 0: certificate.proof.tube[0][0]: `y` where"),
        "{out}"
    );
}

#[test]
fn a_cache_entry_whose_tube_lists_the_states_in_another_order_is_rejected() {
    use smallgain_barrier::{Certificate, SubsystemJob, SynthesisOutcome, SynthesisReport};
    let dir = tempfile::tempdir().expect("tmp");
    let (_, honest) = honest_two_states(&dir, "corder", &["--in-process"]);
    // The swapped system's run fills the cache with its own entry (the key material a
    // forger needs): the tube form finds nothing for it.
    let swapped = write_case(&dir, "swapped.toml", &two_states(true));
    let cache = dir.path().join("cache");
    let c = cache.to_string_lossy().into_owned();
    let args = ["--in-process", "--cache", c.as_str()];
    let o = run_forms(
        "cfill",
        &swapped,
        &dir.path().join("fill"),
        &args,
        &[],
        "tube",
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let entries: Vec<PathBuf> = std::fs::read_dir(&cache)
        .expect("cache")
        .flatten()
        .map(|e| e.path())
        .collect();
    assert!(!entries.is_empty());
    // The honest certificate of the other system, its tube entries listed y first.
    let mut cert: Certificate =
        serde_json::from_value(certificate(&honest, 0).clone()).expect("certificate");
    if let Some(t) = cert.tube.as_mut() {
        t.tube.reverse();
    }
    let store = smallgain::cache::Cache::open(&cache).expect("cache");
    for entry in &entries {
        // The entry's job, from its key material (the job's canonical JSON bytes).
        let bytes = std::fs::read(entry).expect("entry");
        let at = bytes
            .windows(2)
            .position(|w| w == b"[{")
            .expect("key material");
        let mut json = serde_json::Deserializer::from_slice(&bytes[at..]).into_iter::<Value>();
        json.next().expect("one value").expect("JSON");
        let end = at + json.byte_offset();
        let (case, settings) = serde_json::from_slice(&bytes[at..end]).expect("job");
        let mut job = SubsystemJob {
            subsystem: 0,
            case,
            settings,
        };
        job.restore().expect("restores");
        let key = entry.file_stem().expect("stem").to_string_lossy();
        assert_eq!(job.content_key(), key, "the entry's own job");
        // The forged certificate stored as that job's result by the project's own codec.
        let mut cert = cert.clone();
        cert.restore(&job.case.subsystem.states).expect("restores");
        let forged = SynthesisReport {
            subsystem: 0,
            outcome: SynthesisOutcome::Verified {
                certificate: Box::new(cert),
            },
            solves: 0,
            synthesis_seconds: 0.0,
            verification_seconds: 0.0,
        };
        store.put(&job, &forged).expect("stored");
    }
    let out = dir.path().join("again");
    let o = run_forms("cagain", &swapped, &out, &args, &[], "tube");
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{log}");
    let r = report(&out);
    let rej = rejected(&r);
    assert!(!rej.is_empty(), "{log}");
    for e in &rej {
        assert_eq!(e["source"], "cache");
        let why = e["reason"].as_str().expect("reason");
        assert!(why.contains("certificate.proof.tube[0][0]"), "{why}");
    }
    assert_eq!(r["lower_bound"], 0.0, "{log}");
}

#[test]
fn a_report_computed_next_to_another_coupling_file_fails_verify() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room-monolithic.toml"))
        .expect("example")
        .replace("count = 1000", "count = 3")
        .replace("room-A.txt", "A.txt");
    let chain = |own: f64| {
        format!("0 0 {own}\n0 1 0.005\n1 0 0.005\n1 1 {own}\n1 2 0.005\n2 1 0.005\n2 2 {own}\n")
    };
    let run_in = |sub: &str, own: f64| -> (PathBuf, Value) {
        let work = dir.path().join(sub);
        std::fs::create_dir_all(&work).expect("mkdir");
        std::fs::write(work.join("A.txt"), chain(own)).expect("write");
        std::fs::write(work.join("case.toml"), &text).expect("write");
        let out = work.join("out").to_string_lossy().into_owned();
        let args = [
            "run",
            "case.toml",
            "--in-process",
            "--method",
            "fixed",
            "--forms",
            "tube",
            "--out",
            &out,
        ];
        let o = smallgain_in(&work, &args);
        assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
        (work.clone(), report(&work.join("out")))
    };
    let (orig, honest) = run_in("orig", 0.93);
    let files = &honest["case_files"];
    assert_eq!(files[0]["name"], "A.txt", "{files}");
    assert_eq!(files.as_array().map(Vec::len), Some(1), "{files}");
    // The copy: the same case text (so the same case_sha256) next to another matrix.
    let (_copy, other) = run_in("copy", 0.5);
    assert_eq!(other["case_sha256"], honest["case_sha256"]);
    assert_ne!(other["case_files"], honest["case_files"]);
    let verify = |v: &Value, extra: &[&str]| {
        let file = dir.path().join("forged.json");
        std::fs::write(&file, serde_json::to_string_pretty(v).expect("json")).expect("write");
        let f = file.to_string_lossy().into_owned();
        let mut a = vec!["verify", f.as_str()];
        a.extend_from_slice(extra);
        smallgain(&a)
    };
    // Coherent: every hash the honest case's, the claims the copy's (its case file named).
    let mut v = other.clone();
    v["case_files"] = honest["case_files"].clone();
    let o = verify(&v, &[]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(4), "{out}\n{}", stderr(&o));
    assert!(
        out.contains("FAILED the file `A.txt` the case reads has sha256"),
        "{out}"
    );
    // Without the files: unreadable (exit 2); with none recorded: another case.
    let mut v = other.clone();
    v.as_object_mut().expect("object").remove("case_files");
    let o = verify(&v, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("missing field `case_files`"),
        "{}",
        stderr(&o)
    );
    v["case_files"] = Value::Array(Vec::new());
    let o = verify(&v, &[]);
    assert_eq!(o.status.code(), Some(4), "{}", stdout(&o));
    assert!(stdout(&o).contains("which the report's case_files does not record"));
    // The copy's honest report verifies against the copy only.
    assert_eq!(verify(&other, &[]).status.code(), Some(0));
    let orig_case = orig.join("case.toml").to_string_lossy().into_owned();
    let o = verify(&other, &["--case", &orig_case]);
    assert_eq!(o.status.code(), Some(4), "{}", stdout(&o));
}

#[test]
fn a_worker_that_answers_no_certificate_is_counted_and_said() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 3);
    let out = dir.path().join("declined");
    let o = run_forms(
        "decline",
        &case,
        &out,
        &["--workers", "2"],
        &[("SMALLGAIN_FAULT_DECLINE_SUBSYSTEM", "1")],
        "tube",
    );
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{log}");
    let r = report(&out);
    assert_eq!(r["execution"]["executor"], "workers");
    assert!(rejected(&r).is_empty(), "{r}");
    let declined = r["execution"]["declined"].as_array().expect("declined");
    assert_eq!(declined.len(), 1, "{declined:?}\n{log}");
    assert_eq!(declined[0]["subsystem"], 1);
    assert_eq!(declined[0]["source"], "worker");
    assert!(
        declined[0]["reason"]
            .as_str()
            .is_some_and(|s| s.contains("no certificate: declined")),
        "{declined:?}"
    );
    assert!(
        log.contains("(subsystem 1): the worker answered without a verified certificate"),
        "{log}"
    );
    assert!(log.contains("1 without a certificate"), "{log}");
    // The class counts with bound 1.
    assert_eq!(
        certificate(&r, 1),
        &Value::Null,
        "{}",
        r["classes"][1]["report"]
    );
}

#[test]
fn verify_uses_the_embedded_case_only_when_asked_and_exits_6_without_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/tank-leaves-x.toml")).expect("case");
    let case = write_case(&dir, "tank.toml", &text);
    let out = dir.path().join("out");
    let o = run_forms("embedded", &case, &out, &["--in-process"], &[], "tube");
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let file = out.join("report.json").to_string_lossy().into_owned();
    assert_eq!(smallgain(&["verify", &file]).status.code(), Some(0));
    std::fs::remove_file(&case).expect("rm");
    let o = smallgain(&["verify", &file]);
    assert_eq!(o.status.code(), Some(6), "{}\n{}", stdout(&o), stderr(&o));
    assert!(
        stderr(&o).contains("tank.toml") && stderr(&o).contains("--embedded-case"),
        "{}",
        stderr(&o)
    );
    assert!(!stdout(&o).contains("EMBEDDED COPY"), "{}", stdout(&o));
    let o = smallgain(&["verify", &file, "--embedded-case"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("EMBEDDED COPY"), "{}", stdout(&o));
}
