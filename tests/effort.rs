//! Effort follows the bound (issue #28 item 1): every class gets a first, cheap pass; a class
//! whose `members·ϰ` dominates the union bound's sum gets the full pass (the exponential
//! barrier and the degree ladder) whatever its size, a negligible class does not, and no pass
//! starts after the time budget. Asserted on what the report says was tried, not on wall time.

use crate::common::*;
use serde_json::Value;

/// 103 uncoupled subsystems in two classes: 3 with noise σ = 0.3 (bound ≈ 0.2 each: the whole
/// sum) and 100 with σ = 0.02 (bound ≈ 1e-267: negligible). `extra`: more `[synthesis]` keys.
fn case_text(extra: &str) -> String {
    let sigmas: Vec<&str> = (0..103)
        .map(|i| if i < 3 { "0.3" } else { "0.02" })
        .collect();
    format!(
        r#"name = "three noisy, a hundred quiet"

[network]
count = 103
topology = "ring"

[subsystem]
states = ["x"]
inputs = ["u"]
parameters = {{ sigma = 0.02 }}
noise = {{ s = "normal" }}

[subsystem.dynamics]
x = "0.5*x + u + sigma*s"

[subsystem.sets]
state = {{ x = [-2, 2] }}
input = {{ u = [-1, 1] }}

[heterogeneity]
sigma = {{ list = [{}] }}

[regions]
init = {{ box = {{ x = [-0.1, 0.1] }}, quantifier = "all" }}
low = {{ box = {{ x = [-2, -1] }}, quantifier = "any" }}
high = {{ box = {{ x = [1, 2] }}, quantifier = "any" }}

[safety]
initial = "init"
unsafe = ["low", "high"]
horizon = 10

[synthesis]
barrier_degree = 2
controller = {{ u = "-0.2*x" }}
{extra}
"#,
        sigmas.join(", ")
    )
}

/// Runs the case (in-process, exact classes) with `args`; the report and stdout.
fn run(dir: &tempfile::TempDir, extra: &str, args: &[&str]) -> (Value, String) {
    let case = write_case(dir, "dominant.toml", &case_text(extra));
    let out = dir.path().join("out");
    let out_s = out.to_string_lossy().into_owned();
    let mut a = vec!["run", case.as_str(), "--in-process", "--classes", "exact"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", &out_s]);
    let o = smallgain(&a);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let v = smallgain(&["verify", &out.join("report.json").to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "verify: {}", stdout(&v));
    (report(&out), stdout(&o))
}

/// The class entry with `members` members.
fn class(r: &Value, members: u64) -> &Value {
    r["classes"]
        .as_array()
        .expect("classes")
        .iter()
        .find(|c| c["members"] == members)
        .unwrap_or_else(|| panic!("a class of {members}: {r}"))
}

fn forms(pass: &Value) -> Vec<&str> {
    pass["forms"]
        .as_array()
        .expect("forms")
        .iter()
        .map(|f| f.as_str().expect("name"))
        .collect()
}

#[test]
fn a_dominant_class_of_three_gets_the_full_pass_a_negligible_class_of_a_hundred_does_not() {
    let dir = tempfile::tempdir().expect("tmp");
    let (r, out) = run(&dir, "", &[]);
    let small = &class(&r, 3)["effort"];
    let passes = small["passes"].as_array().expect("passes");
    assert_eq!(passes.len(), 2, "{small}");
    assert_eq!(passes[0]["effort"], "configured");
    assert!(!forms(&passes[0]).contains(&"exp"), "{small}");
    assert_eq!(passes[1]["effort"], "full");
    assert!(forms(&passes[1]).contains(&"exp"), "{small}");
    assert_eq!(passes[1]["ladder"], true, "{small}");
    assert_eq!(passes[1]["ladder_max_degree"], 12);
    assert!(small["share"].as_f64().expect("share") > 0.99, "{small}");
    let stopped = small["stopped"].as_str().expect("stopped");
    assert!(
        ["nothing_left_to_try", "improved_below_1_percent"].contains(&stopped),
        "{small}"
    );
    let big = &class(&r, 100)["effort"];
    let passes = big["passes"].as_array().expect("passes");
    assert_eq!(passes.len(), 1, "{big}");
    assert!(!forms(&passes[0]).contains(&"exp"), "{big}");
    assert_eq!(passes[0]["ladder"], false, "{big}");
    assert_eq!(big["stopped"], "negligible", "{big}");
    // The class keeps the smallest verified bound of its passes.
    let won = small["won"].as_u64().expect("won") as usize;
    let best = small["passes"][won]["bound"].as_f64().expect("bound");
    let used = class(&r, 3)["report"]["outcome"]["certificate"]["bound"]["value"]
        .as_f64()
        .expect("the class's bound");
    assert_eq!(best, used, "{small}");
    assert!(
        out.contains("effort:       class 0 (3 member(s))") && out.contains("negligible"),
        "{out}"
    );
    let md = std::fs::read_to_string(dir.path().join("out/report.md")).expect("report.md");
    assert!(
        md.contains("## Effort") && md.contains("full [tube, exp, sos"),
        "{md}"
    );
}

#[test]
fn no_pass_starts_after_the_budget() {
    let dir = tempfile::tempdir().expect("tmp");
    // --budget: the first pass runs for every class, the full pass for none.
    let (r, out) = run(&dir, "", &["--budget", "0.000001"]);
    let small = &class(&r, 3)["effort"];
    assert_eq!(
        small["passes"].as_array().expect("passes").len(),
        1,
        "{small}"
    );
    assert_eq!(small["stopped"], "budget", "{small}");
    assert!(out.contains("stopped: budget"), "{out}");
    // The case's `[synthesis] budget` does the same; --budget overrides it.
    let (r, _) = run(&dir, "budget = 0.000001", &[]);
    assert_eq!(class(&r, 3)["effort"]["stopped"], "budget");
    let (r, _) = run(&dir, "budget = 0.000001", &["--budget", "600"]);
    let small = &class(&r, 3)["effort"];
    assert_eq!(
        small["passes"].as_array().expect("passes").len(),
        2,
        "{small}"
    );
    // A budget that is not a positive time is located bad input.
    let case = write_case(&dir, "zero.toml", &case_text("budget = 0"));
    let o = smallgain(&["check", &case]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("zero.toml:") && stderr(&o).contains("time budget 0"),
        "{}",
        stderr(&o)
    );
}
