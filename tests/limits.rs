//! Input limits and hostile input, end to end: every case that once crashed, aborted, ran for
//! minutes or echoed another file's content is refused by `check` (and `csbc`) with exit 2
//! and a located message (FILE:LINE:COL, the key, the limit, how to raise it), quickly.

use crate::common::*;
use std::time::{Duration, Instant};

/// `examples/NAME` with `replace` replaced by `with` (which must occur), written to a temp dir
/// as `bad.toml`; the example's neighbour files are copied along.
fn case(dir: &tempfile::TempDir, name: &str, replace: &str, with: &str) -> String {
    let text = std::fs::read_to_string(root().join("examples").join(name)).expect("example");
    assert!(text.contains(replace), "`{replace}` not in {name}");
    std::fs::copy(
        root().join("examples/room-A.txt"),
        dir.path().join("room-A.txt"),
    )
    .expect("A");
    write_case(dir, "bad.toml", &text.replacen(replace, with, 1))
}

/// Runs `smallgain ARGS CASE` with extra environment; (exit code, stderr, wall time).
fn run(args: &[&str], path: &str, env: &[(&str, &str)]) -> (i32, String, Duration) {
    let start = Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .arg(path)
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .envs(env.iter().copied())
        .output()
        .expect("runs");
    (o.status.code().unwrap_or(-1), stderr(&o), start.elapsed())
}

/// Exit 2 within a few seconds, with `bad.toml:LINE:COL: key `KEY`` and every `needles`.
fn refused(args: &[&str], path: &str, key: &str, needles: &[&str]) -> String {
    let (code, err, took) = run(args, path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(took < Duration::from_secs(5), "took {took:?}: {err}");
    let at = err
        .find("bad.toml:")
        .unwrap_or_else(|| panic!("no location: {err}"));
    let rest = &err[at + "bad.toml:".len()..];
    let mut parts = rest.splitn(3, ':');
    for what in ["line", "column"] {
        let n = parts.next().unwrap_or("");
        assert!(n.parse::<usize>().is_ok(), "no {what} in {err}");
    }
    assert!(err.contains(&format!("key `{key}`")), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in {err}");
    }
    err
}

#[test]
fn huge_networks_are_refused_up_front_and_the_limit_can_be_moved() {
    let dir = tempfile::tempdir().expect("tmp");
    // Used to panic with "capacity overflow" (monolithic) or exhaust memory.
    for (name, count) in [
        ("room-monolithic.toml", "9223372036854775807"),
        ("room-monolithic.toml", "1000000000"),
        ("room.toml", "1000000000"),
    ] {
        let p = case(&dir, name, "count = 1000\n", &format!("count = {count}\n"));
        refused(
            &["check"],
            &p,
            "network.count",
            &["SMALLGAIN_MAX_MEMORY", "limit of 4.0 GiB"],
        );
    }
    // The limit is the user's (the environment), not the case's: 1000 rooms need ~640 KiB.
    let p = root()
        .join("examples/room.toml")
        .to_string_lossy()
        .into_owned();
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "100K")]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("room.toml:12:9: key `network.count`"), "{err}");
    assert!(err.contains("limit of 100.0 KiB"), "{err}");
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "1M")]);
    assert_eq!(code, 0, "{err}");
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "lots")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("SMALLGAIN_MAX_MEMORY: `lots` is not a size"),
        "{err}"
    );
}

#[test]
fn degrees_are_capped_by_the_size_of_the_sdp() {
    let dir = tempfile::tempdir().expect("tmp");
    // Passed `check`, then `csbc` ran for minutes.
    let p = case(
        &dir,
        "room.toml",
        "barrier_degree = 4",
        "barrier_degree = 1000",
    );
    for cmd in ["check", "csbc"] {
        refused(
            &[cmd],
            &p,
            "synthesis.barrier_degree",
            &[
                "the barrier of degree 1000",
                "Gram block of side 501",
                "SMALLGAIN_MAX_GRAM",
            ],
        );
    }
    // Aborted on a 5.7 GB allocation.
    let p = case(
        &dir,
        "room.toml",
        "margin = 1e-6",
        "margin = 1e-6\nmultiplier_degree = 40",
    );
    refused(
        &["csbc"],
        &p,
        "synthesis.multiplier_degree",
        &["degree 40", "limit of 200"],
    );
    // The limit is the user's: raised, the same case passes `check`.
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_GRAM", "5000")]);
    assert_eq!(code, 0, "{err}");
    // A high power in the dynamics: `check` took over 30 s.
    let p = case(
        &dir,
        "room.toml",
        "T = \"(1 - 2*eps - iota)*T + mu*u*(TH - T) + eps*(w1 + w2) + iota*TE + 0.1*s\"",
        "T = \"(T+u+w1+w2+s)^20\"",
    );
    refused(
        &["check"],
        &p,
        "subsystem.dynamics.T",
        &["degree 80", "Gram block"],
    );
}

/// `room.toml` with its state set a union of `n` boxes tiling [1, 50].
fn boxes(dir: &tempfile::TempDir, n: usize) -> String {
    let w = 49.0 / n as f64;
    let list: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "{{ T = [{}, {}] }}",
                1.0 + i as f64 * w,
                1.0 + (i + 1) as f64 * w
            )
        })
        .collect();
    case(
        dir,
        "room.toml",
        "state = { T = [1, 50] }",
        &format!("state = [{}]", list.join(", ")),
    )
}

#[test]
fn a_state_set_of_1000_boxes_is_checked_within_a_second_and_2001_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = boxes(&dir, 1000);
    let (code, err, took) = run(&["check"], &p, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(took <= Duration::from_secs(1), "check took {took:?}");
    let p = boxes(&dir, 2001);
    refused(
        &["check"],
        &p,
        "subsystem.sets.state",
        &["2001 boxes", "limit of 2000"],
    );
}

#[test]
fn no_message_echoes_the_content_of_a_file_the_case_names() {
    let dir = tempfile::tempdir().expect("tmp");
    let secret = dir.path().join("secret");
    std::fs::write(&secret, "root:$y$j9T$SECRETHASH:19000:0:99999:7:::\n").expect("write");
    let s = secret.to_string_lossy().into_owned();
    for target in [s.as_str(), "/proc/self/environ", "/etc/shadow"] {
        let p = case(
            &dir,
            "room-monolithic.toml",
            "entries = \"room-A.txt\"",
            &format!("matrix = \"{target}\""),
        );
        let (code, err, _) = run(
            &["check"],
            &p,
            &[("SMALLGAIN_TEST_SECRET", "TOPSECRETVALUE")],
        );
        assert_eq!(code, 2, "{err}");
        for leak in ["SECRETHASH", "TOPSECRETVALUE", "j9T", "root:", "PATH="] {
            assert!(!err.contains(leak), "{target}: `{leak}` echoed: {err}");
        }
        assert!(err.contains(":1:") || err.contains("cannot read"), "{err}");
    }
    // An automaton file: located in that file, its content not echoed beyond a short token.
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let text = format!("{}hoa = \"{s}\"{}", &spec[..i], &spec[j..]);
    let p = write_case(&dir, "bad.toml", &text);
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("SECRETHASH"), "{err}");
}

#[test]
fn reserved_names_are_refused_where_the_user_writes_them() {
    let dir = tempfile::tempdir().expect("tmp");
    // A DFA state named like the sink the completion adds: the report would list two `⊥`.
    let p = case(&dir, "room-spec.toml", "\"q2\"]", "\"⊥\"]");
    refused(
        &["check"],
        &p,
        "spec.dfa.states[2]",
        &["reserved for the rejecting sink"],
    );
    // A region named `else` (the label of states in no region), with or without a [spec].
    let p = case(&dir, "room.toml", "p2 = {", "else = {");
    refused(&["check"], &p, "regions.else", &["reserved"]);
    // An HOA state named `⊥`.
    let hoa = std::fs::read_to_string(root().join("examples/spec/room.hoa")).expect("hoa");
    let named = hoa.replacen("State: 2", "State: 2 \"⊥\"", 1);
    assert_ne!(named, hoa);
    std::fs::write(dir.path().join("named.hoa"), named).expect("hoa");
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}hoa = \"named.hoa\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("named.hoa:"), "{err}");
    assert!(err.contains("reserved for the rejecting sink"), "{err}");
}

#[test]
fn errors_found_while_building_the_problem_are_located_too() {
    let dir = tempfile::tempdir().expect("tmp");
    // The initial region outside the state set: found by the problem, not the parser.
    let p = case(
        &dir,
        "room.toml",
        "p0 = { box = { T = [19.5, 20] }",
        "p0 = { box = { T = [60, 70] }",
    );
    for args in [
        &["check"][..],
        &["csbc"],
        &["run", "--in-process", "--out", "/nonexistent"],
    ] {
        refused(args, &p, "safety.initial", &["does not meet the state set"]);
    }
    // A sin in the dynamics with an SOS method, set on the command line.
    let p = root()
        .join("examples/kuramoto-sin.toml")
        .to_string_lossy()
        .into_owned();
    let (code, err, _) = run(&["csbc", "--method", "search"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("kuramoto-sin.toml:34:9: key `subsystem.dynamics.theta`"),
        "{err}"
    );
}

#[test]
fn oversized_formulas_and_automata_are_located_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let deep = format!("{}p0", "!".repeat(100_000));
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}ltlf = \"{deep}\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:"), "{err}");
    assert!(err.contains("more than 1000 tokens"), "{err}");
    let hoa = "HOA: v1\nStates: 99999999999\nStart: 0\nAP: 1 \"p0\"\nAcceptance: 0 t\n--BODY--\n--END--\n";
    std::fs::write(dir.path().join("big.hoa"), hoa).expect("hoa");
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}hoa = \"big.hoa\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("big.hoa:2:9"), "{err}");
    assert!(err.contains("above the limit of 100000"), "{err}");
}
