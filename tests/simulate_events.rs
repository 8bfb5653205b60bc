//! What `simulate` judges is the event the certificate bounds (docs/soundness.md, §2): leaving
//! the state set X is a violation only where the certified event includes it, the X-exit
//! obligation is re-proved by `verify`, a coupling-matrix network whose end nodes have fewer
//! neighbours simulates, `check` and `run` warn when the nominal loop leaves X, and the real
//! model of a `[simulation]` section and `--adversarial` are what the simulation runs.

use crate::common::*;
use std::path::Path;

fn json(p: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).expect("JSON")
}

fn run(case: &str, dir: &Path) -> std::process::Output {
    run_with(case, dir, &[])
}

fn run_with(case: &str, dir: &Path, extra: &[&str]) -> std::process::Output {
    let out = dir.to_string_lossy().into_owned();
    let mut a = vec!["run", case, "--out", &out, "--in-process"];
    a.extend_from_slice(extra);
    let o = smallgain(&a);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    o
}

fn simulate(dir: &Path, extra: &[&str]) -> (std::process::Output, serde_json::Value) {
    let report = dir.join("report.json").to_string_lossy().into_owned();
    let mut a = vec!["simulate", &report, "--runs", "400", "--seed", "3"];
    a.extend_from_slice(extra);
    let o = smallgain(&a);
    // `--adversarial` writes files of its own (never over the real model's).
    let file = if extra.contains(&"--adversarial") {
        "simulation-adversarial.json"
    } else {
        "simulation.json"
    };
    let sim = json(&dir.join(file));
    (o, sim)
}

/// No alarm, and the estimate is consistent with the certified bound.
fn assert_consistent(o: &std::process::Output, sim: &serde_json::Value) {
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(o), stderr(o));
    assert!(!stdout(o).contains("SOUNDNESS ALARM"), "{}", stdout(o));
    let certified = sim["certified_lower_bound"].as_f64().expect("certified");
    let hi = sim["ci95"][1].as_f64().expect("ci");
    assert!(hi >= certified, "{sim}");
    assert_eq!(sim["soundness_alarm"], false);
}

fn verify(dir: &Path) -> std::process::Output {
    smallgain(&["verify", &dir.join("report.json").to_string_lossy()])
}

#[test]
fn coupling_matrix_chain_with_fewer_neighbours_simulates_consistently() {
    let tmp = tempfile::tempdir().expect("tmp");
    let o = run("examples/room-chain-3.toml", tmp.path());
    assert!(stdout(&o).contains("event:"), "{}", stdout(&o));
    let (o, sim) = simulate(tmp.path(), &[]);
    assert_consistent(&o, &sim);
    assert!(
        stdout(&o).contains("model simulated: the certified model"),
        "{}",
        stdout(&o)
    );
    // The adversary drives w to the worst corner of W: still covered by the certificate.
    let real_bound = std::fs::read(tmp.path().join("bound.png")).expect("bound.png");
    let real_sim = std::fs::read(tmp.path().join("simulation.json")).expect("simulation.json");
    let (o, sim) = simulate(tmp.path(), &["--adversarial"]);
    assert_consistent(&o, &sim);
    assert!(stdout(&o).contains("adversarial"), "{}", stdout(&o));
    // Its own files, named on stdout; the real model's are untouched.
    for f in [
        "simulation-adversarial.json",
        "bound-adversarial.png",
        "bound-adversarial.svg",
    ] {
        assert!(tmp.path().join(f).exists(), "{f}");
        assert!(stdout(&o).contains(f), "{f} not named in\n{}", stdout(&o));
    }
    assert_eq!(
        std::fs::read(tmp.path().join("bound.png")).expect("png"),
        real_bound
    );
    assert_eq!(
        std::fs::read(tmp.path().join("simulation.json")).expect("json"),
        real_sim
    );
}

#[test]
fn leaving_x_is_warned_certified_and_judged_as_certified() {
    let case = "examples/tank-leaves-x.toml";
    let c = smallgain(&["check", case]);
    assert_eq!(c.status.code(), Some(0), "{}", stderr(&c));
    assert!(
        stdout(&c).contains("warning:") && stdout(&c).contains("leaves the state set X"),
        "{}",
        stdout(&c)
    );
    let tmp = tempfile::tempdir().expect("tmp");
    let o = run(case, tmp.path());
    assert!(
        stderr(&o).contains("leaves the state set X"),
        "{}",
        stderr(&o)
    );
    let report = json(&tmp.path().join("report.json"));
    let bound = report["lower_bound"].as_f64().expect("bound");
    assert!(bound > 0.9, "the tank is certified: {bound}");
    // B grows outside X but stays below β near the lower edge: "before leaving X".
    assert_eq!(
        report["bound"]["certified_event"], "reach_unsafe_before_leaving_state_set",
        "{}",
        report["bound"]
    );
    let (o, sim) = simulate(tmp.path(), &[]);
    assert_consistent(&o, &sim);
    assert!(
        sim["stopped_at_exit"].as_u64().expect("stopped") > 300,
        "{sim}"
    );
    assert_eq!(sim["outside_state_set"], 0);
    assert_eq!(verify(tmp.path()).status.code(), Some(0));
}

#[test]
fn the_exit_obligation_is_enforced_by_verify() {
    let tmp = tempfile::tempdir().expect("tmp");
    // The polynomial barrier's exit obligation (the grid form certifies event (i) outright).
    run_with(
        "examples/tank-leaves-x.toml",
        tmp.path(),
        &["--forms", "sos"],
    );
    let path = tmp.path().join("report.json");
    let honest = std::fs::read_to_string(&path).expect("report");
    // Claiming the stronger event "reach Xu or leave X" for a barrier below β outside X.
    let forged = honest.replace(
        "\"reach_unsafe_before_leaving_state_set\"",
        "\"reach_unsafe_or_leave_state_set\"",
    );
    assert_ne!(forged, honest);
    std::fs::write(&path, &forged).expect("write");
    let v = verify(tmp.path());
    assert_eq!(v.status.code(), Some(4), "{}", stdout(&v));
    // A barrier that is negative just outside X (B − 0.2 shifts its minimum below 0 there,
    // while B − 0.2 ≥ 0 still holds on X): no event can be certified, verify rejects it.
    let mut r: serde_json::Value = serde_json::from_str(&honest).expect("json");
    let cert = &mut r["classes"][0]["report"]["outcome"]["certificate"];
    let text = cert["proof"]["barrier_centred_text"]
        .as_str()
        .expect("text")
        .to_string();
    cert["proof"]["barrier_centred_text"] = format!("{text} - 0.2").into();
    std::fs::write(&path, serde_json::to_string(&r).expect("json")).expect("write");
    let v = verify(tmp.path());
    assert_eq!(v.status.code(), Some(4), "{}", stdout(&v));
    assert!(
        stdout(&v)
            .lines()
            .any(|l| l.contains("FAILED") && l.contains("exit (ii): B >= 0 where h <=")),
        "{}",
        stdout(&v)
    );
}

#[test]
fn kuramoto_simulates_its_real_coupling() {
    let tmp = tempfile::tempdir().expect("tmp");
    run("examples/kuramoto.toml", tmp.path());
    let (o, sim) = simulate(tmp.path(), &[]);
    assert_consistent(&o, &sim);
    let method = sim["method"].to_string();
    assert!(
        method.contains("the case's [simulation] model") && method.contains("cos(theta)*S"),
        "{method}"
    );
}
