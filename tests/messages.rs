//! Messages that say what to change (issue #28 item 6), with the real binary: the diagnosis
//! proposes only changes `check` accepts, says what it solved and what did not finish (and
//! never "none of these changes helps" for a change it did not finish), names the sets behind
//! `η ≥ β`; `csbc` never prints a bare "VERIFIED" beside a bound of 1.

use crate::common::*;

/// One subsystem `x⁺ = 0.5 x + u + σ s` on `X = [-2, 2]`, from `[-0.1, 0.1]` avoiding
/// `|x| ≥ 1` for 10 steps, `count` copies, barrier degree `degree`.
fn case_text(count: usize, sigma: f64, degree: u32) -> String {
    format!(
        r#"name = "one state"

[network]
count = {count}
topology = "ring"

[subsystem]
states = ["x"]
inputs = ["u"]
parameters = {{ sigma = {sigma} }}
noise = {{ s = "normal" }}

[subsystem.dynamics]
x = "0.5*x + u + sigma*s"

[subsystem.sets]
state = {{ x = [-2, 2] }}
input = {{ u = [-1, 1] }}

[regions]
init = {{ box = {{ x = [-0.1, 0.1] }}, quantifier = "all" }}
low = {{ box = {{ x = [-2, -1] }}, quantifier = "any" }}
high = {{ box = {{ x = [1, 2] }}, quantifier = "any" }}

[safety]
initial = "init"
unsafe = ["low", "high"]
horizon = 10

[synthesis]
barrier_degree = {degree}
controller = {{ u = "-0.2*x" }}
"#
    )
}

fn run_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_smallgain"));
    c.args(args).env("OPENBLAS_NUM_THREADS", "1");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the smallgain binary runs")
}

#[test]
fn the_diagnosis_proposes_only_what_check_accepts() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "weak.toml", &case_text(10, 0.3, 2));
    let out = dir.path().join("out").to_string_lossy().into_owned();
    // A Gram limit of 2 admits degree 2 (side 2) and refuses degree 4 (side 3).
    let gram = [("SMALLGAIN_MAX_GRAM", "2")];
    let args = ["run", &case, "--in-process", "--diagnose", "--out", &out];
    let o = run_env(&args, &gram);
    let text = stdout(&o);
    assert!(text.contains("diagnosis"), "{text}\n{}", stderr(&o));
    assert!(
        text.contains("not proposed: barrier degree 2 -> 4: `check` would refuse it")
            && text.contains("3 > 2"),
        "{text}"
    );
    assert!(
        !text.contains("    barrier degree 2 -> 4 ")
            && !text.contains("suggestion:   barrier degree"),
        "{text}"
    );
    assert!(text.contains("solved:       2 of 2 change(s)"), "{text}");
    // `check` refuses the change the diagnosis did not propose.
    let higher = write_case(&dir, "weak-4.toml", &case_text(10, 0.3, 4));
    let c = run_env(&["check", &higher], &gram);
    assert_eq!(c.status.code(), Some(2), "{}", stdout(&c));
}

#[test]
fn an_unfinished_change_is_never_called_unhelpful() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "weak.toml", &case_text(10, 0.3, 2));
    let out = dir.path().join("out").to_string_lossy().into_owned();
    // Every job of subsystem 0 (the only class) hangs past its time limit.
    let o = run_env(
        &[
            "run",
            &case,
            "--workers",
            "1",
            "--diagnose",
            "--job-timeout",
            "1",
            "--max-attempts",
            "1",
            "--out",
            &out,
        ],
        &[("SMALLGAIN_FAULT_HANG_SUBSYSTEM", "0")],
    );
    let text = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{text}\n{}", stderr(&o));
    assert!(text.contains("not finished"), "{text}");
    assert!(text.contains("solved:       0 of 3 change(s)"), "{text}");
    assert!(!text.contains("none of these changes helps"), "{text}");
    assert!(
        text.contains("no change of the sweep finished; 3 did not finish"),
        "{text}"
    );
}

#[test]
fn eta_at_least_beta_names_the_sets_and_what_to_change() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "noisy.toml", &case_text(10, 0.8, 2));
    let out = dir.path().join("out").to_string_lossy().into_owned();
    let o = smallgain(&[
        "run",
        &case,
        "--in-process",
        "--forms",
        "sos",
        "--out",
        &out,
    ]);
    let text = stdout(&o);
    assert!(text.contains("does not separate"), "{text}\n{}", stderr(&o));
    for want in [
        "cause:        eta >= beta means",
        "`init` (x in [-0.1, 0.1])",
        "`low`: x in [-2, -1]",
        "per state: x: 0.9",
        "what to change:",
        "less noise (s)",
        "now u in [-1, 1]",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
}

#[test]
fn csbc_never_prints_a_bare_verified_beside_a_trivial_bound() {
    let dir = tempfile::tempdir().expect("tmp");
    // Noise so large that the tube's bound is 1: a verified certificate proving nothing.
    let case = write_case(&dir, "loud.toml", &case_text(1, 5.0, 2));
    let o = smallgain(&["csbc", &case, "--forms", "tube"]);
    let text = stdout(&o);
    assert!(text.contains("P(reach unsafe) <= 1.000000e0"), "{text}");
    assert!(
        text.contains("status:      VERIFIED certificate, but its bound is TRIVIAL (1)"),
        "{text}"
    );
    assert!(
        !text
            .lines()
            .any(|l| l.trim_end().ends_with("VERIFIED certificate")),
        "{text}"
    );
}
