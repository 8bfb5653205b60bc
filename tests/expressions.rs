//! Expressions (`**`, `pi`, `tanh`, `sqrt`, `abs`, `sat`), every error of a file reported,
//! class keys that include the dynamics, `csbc --all` solving one subsystem per class, and
//! named noise distributions (exponential) certified and simulated.

use crate::common::*;

/// A small network whose dynamics use the new functions; CEGIS certifies it in well under a
/// second.
const SATURATED: &str = r#"
name = "saturated tanh loop"
[network]
count = 3
topology = "ring"
[subsystem]
states = ["x"]
inputs = ["u"]
internal_inputs = ["w1", "w2"]
outputs = ["x"]
parameters = { a = 0.5, c = 0.01 }
noise = { s = "normal" }
[subsystem.dynamics]
x = "a*tanh(x) + c*sat(w1, -1, 1) + 0*abs(w2) + 0.1*sat(u, -0.5, 0.5) + 0.02*sqrt(4)/2*s**1"
[subsystem.sets]
state = { x = [-1, 1] }
input = { u = [-1, 1] }
[regions]
p0 = { box = { x = [-0.1, 0.1] }, quantifier = "all" }
p1 = { box = { x = [0.8, 1] }, quantifier = "any" }
p2 = { box = { x = [-1, -0.8] }, quantifier = "any" }
[safety]
initial = "p0"
unsafe = ["p1", "p2"]
horizon = 5
[synthesis]
method = "cegis"
barrier_degree = 2
controller = { u = "-0.5*x**1 + 0*sin(pi)" }
gain_budget = 0.99
margin = 1e-6
"#;

fn room_with(replace: &str, with: &str) -> String {
    let text = std::fs::read_to_string(root().join("examples/room.toml")).expect("example");
    assert!(
        text.contains(replace),
        "fixture text `{replace}` not in room.toml"
    );
    text.replacen(replace, with, 1)
}

#[test]
fn new_functions_and_double_star_are_certified_by_cegis_and_csbc_all_covers_the_class() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = write_case(&dir, "sat.toml", SATURATED);
    let o = smallgain(&["check", &path]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("sat.toml: ok"), "{}", stdout(&o));
    // Three identical subsystems: one is solved, its certificate covers all three.
    let o = smallgain(&["csbc", &path, "--all"]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}\n{}", stderr(&o));
    assert_eq!(out.matches("status:      VERIFIED").count(), 1, "{out}");
    assert!(
        out.contains("covers:     subsystems 0-2 (3 identical)"),
        "{out}"
    );
    assert!(
        out.contains("1/1 verified certificates (1 classes of identical subsystems, 3 subsystems)"),
        "{out}"
    );
    // The controller `-0.5*x**1 + 0*sin(pi)` is the polynomial it denotes.
    assert!(out.contains("u(x)        = -0.5*x\n"), "{out}");
}

#[test]
fn every_bad_expression_of_a_file_is_reported_each_located() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = room_with("+ 0.1*s\"", "+ 0.1*s + zeta\"").replacen(
        "\"-0.012*T + 0.8\"",
        "\"-0.012*T + (0.8\"",
        1,
    );
    let path = write_case(&dir, "bad.toml", &text);
    let o = smallgain(&["check", &path]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(!stdout(&o).contains("ok"), "{}", stdout(&o));
    let err = stderr(&o);
    let located: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("bad.toml:") && l.contains("key `"))
        .collect();
    assert_eq!(located.len(), 2, "{err}");
    assert!(
        located[0].contains("subsystem.dynamics.T")
            && located[0].contains("undeclared symbol `zeta`"),
        "{err}"
    );
    assert!(
        located[1].contains("synthesis.controller.u") && located[1].contains("expected `)`"),
        "{err}"
    );
}

#[test]
fn non_polynomial_dynamics_under_sos_are_refused_before_ok_with_the_method_that_takes_them() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = room_with("+ iota*TE", "+ iota*TE + 0.001*tanh(T - 20)");
    let path = write_case(&dir, "tanh.toml", &text);
    let o = smallgain(&["check", &path]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(
        !stdout(&o).contains("ok"),
        "ok printed before the error:\n{}",
        stdout(&o)
    );
    let err = stderr(&o);
    assert!(
        err.contains("tanh.toml:") && err.contains("`tanh`"),
        "{err}"
    );
    assert!(err.contains("cegis"), "{err}");
}

/// The class key of `report.json`'s first class after `run` (in-process).
fn class_key(dir: &tempfile::TempDir, name: &str, text: &str) -> (String, usize) {
    let path = write_case(dir, name, text);
    let out = dir.path().join(format!("{name}.out"));
    let o = smallgain(&["run", &path, "--in-process", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).expect("report"))
            .expect("json");
    let classes = report["classes"].as_array().expect("classes");
    (
        classes[0]["key"].as_str().expect("key").to_string(),
        classes.len(),
    )
}

#[test]
fn cases_that_differ_only_in_the_dynamics_get_different_classes() {
    let dir = tempfile::tempdir().expect("tmp");
    let (tanh_key, n) = class_key(&dir, "tanh.toml", SATURATED);
    assert_eq!(n, 1, "three identical subsystems share one class");
    let other = SATURATED.replace("a*tanh(x)", "a*sin(x)");
    let (sin_key, _) = class_key(&dir, "sin.toml", &other);
    assert_ne!(tanh_key, sin_key);
    // Spacing is not part of the dynamics.
    let spaced = SATURATED.replace("a*tanh(x)", "a * tanh( x )");
    let (spaced_key, _) = class_key(&dir, "spaced.toml", &spaced);
    assert_eq!(tanh_key, spaced_key);
}

#[test]
fn exponential_noise_is_certified_and_simulated() {
    let dir = tempfile::tempdir().expect("tmp");
    let text = room_with(
        "noise = { s = \"normal\" }",
        "noise = { s = { exponential = 2 } }",
    )
    .replacen("0.1*s\"", "0.2*(s - 0.5)\"", 1)
    .replacen("count = 1000", "count = 2", 1)
    .replacen("barrier_degree = 4", "barrier_degree = 2", 1);
    let path = write_case(&dir, "expo.toml", &text);
    let out = dir.path().join("out");
    let o = smallgain(&["run", &path, "--in-process", "--out", out.to_str().unwrap()]);
    let s = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{s}\n{}", stderr(&o));
    assert!(s.contains("PROVED:"), "{s}");
    let report = out.join("report.json");
    let o = smallgain(&[
        "simulate",
        report.to_str().unwrap(),
        "--runs",
        "2000",
        "--threads",
        "1",
    ]);
    let s = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{s}\n{}", stderr(&o));
    assert!(s.contains("not contradicted by the simulation"), "{s}");
}
