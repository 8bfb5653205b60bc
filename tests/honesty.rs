//! Honest output of `run`, `check` and `csbc` (the real binary): `--require P` / `require = P`
//! exit 5 below the proved bound; trivial and weak bounds are flagged with their dominant
//! reason; `--diagnose` names the binding term and a change that helps; `check` never says
//! "ok" for a case it rejects; quantities that mean nothing are not printed; no Rust debug
//! names reach the user.

use crate::common::*;

/// Four decoupled random walks with a zero controller over 40 steps: a weak bound whose
/// Theorem 3.3 growth term dominates, which a degree-4 barrier improves. Requires 0.99.
const DRIFT: &str = r#"name = "drift"

[network]
count = 4
topology = "ring"

[subsystem]
states = ["x"]
inputs = ["u"]
noise = { s = "normal" }

[subsystem.dynamics]
x = "x + 0.1*u + 0.05*s"

[subsystem.sets]
state = { x = [-1, 1] }
input = { u = [-1, 1] }

[regions]
p0 = { box = { x = [-0.1, 0.1] } }
p1 = { box = { x = [0.8, 1] }, quantifier = "any" }

[safety]
initial = "p0"
unsafe = ["p1"]
horizon = 40
require = 0.99

[synthesis]
barrier_degree = 2
controller_degree = 1
controller = { u = "0" }
"#;

/// Identifiers that are Rust names, not words for a user.
const DEBUG_NAMES: &[&str] = &[
    "Ring",
    "Complete",
    "StandardNormal",
    "Search",
    "Relaxation",
    "Martingale",
    "Contractive",
    "Supermartingale",
    "Trivial",
    "Tube",
    "Sos",
    "Direct",
    "Ok",
    "Err",
    "Some",
    "None",
    "All",
    "Any",
];

fn assert_no_debug_names(what: &str, text: &str) {
    for token in text.split(|c: char| !c.is_alphanumeric()) {
        assert!(
            !DEBUG_NAMES.contains(&token),
            "{what} contains the Rust name `{token}`:\n{text}"
        );
    }
}

fn read(dir: &std::path::Path, f: &str) -> String {
    std::fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"))
}

#[test]
fn a_bound_below_require_exits_5_is_flagged_and_diagnosed() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "drift.toml", DRIFT);
    let out = dir.path().join("out");
    let cache = dir.path().join("cache");
    let (o_s, c_s) = (out.to_string_lossy(), cache.to_string_lossy());
    // The paper's SOS form: its bound on this drifting system is weak (the exponential
    // barrier proves it near 1), which is what the flags and the diagnosis are about.
    let args = [
        "run",
        &case,
        "--out",
        &o_s,
        "--cache",
        &c_s,
        "--in-process",
        "--forms",
        "sos",
        // One pass as configured: the full pass (degree ladder) proves this system well,
        // and this test is about what a weak bound prints.
        "--budget",
        "0.000001",
    ];
    let mut with_diag = args.to_vec();
    with_diag.push("--diagnose");
    let o = smallgain(&with_diag);
    let (so, se) = (stdout(&o), stderr(&o));
    assert_eq!(o.status.code(), Some(5), "{so}{se}");
    assert!(
        so.contains("BELOW REQUIRED: the proved P(satisfy) >= 0.3"),
        "{so}"
    );
    assert!(so.contains("is below the required 0.99 (exit 5)"), "{so}");
    // Weak, with the dominant reason: the union over 4 and the growth term of Theorem 3.3.
    assert!(so.contains("WEAK BOUND: below 0.9"), "{so}");
    assert!(so.contains("the union over N = 4 subsystems"), "{so}");
    assert!(so.contains("dominated by the T*c/beta terms"), "{so}");
    // The diagnosis: what binds, the sweep with a bound per change, and a change that helps.
    assert!(so.contains("diagnosis: class 0 (4 member(s)"), "{so}");
    assert!(
        so.contains("binds:        the growth term over T = 40 steps"),
        "{so}"
    );
    for change in [
        "barrier degree 2 -> 4",
        "horizon 40 -> 20 (another task)",
        "state set X narrowed to x in [-0.55, 0.9] (another model)",
    ] {
        let line = so
            .lines()
            .find(|l| l.trim_start().starts_with(change))
            .unwrap_or_else(|| panic!("no sweep line `{change}`:\n{so}"));
        assert!(line.contains("network P(satisfy) >= "), "{line}");
    }
    let suggestion = so
        .lines()
        .find(|l| l.contains("suggestion:"))
        .unwrap_or_else(|| panic!("no suggestion:\n{so}"));
    assert!(!suggestion.contains("none of these"), "{so}");
    // Nothing meaningless without internal inputs: no Theorem 4.2 line, no gains.
    assert!(!so.contains("Thm 4.2"), "{so}");
    let md = read(&out, "report.md");
    assert!(md.contains("**WEAK BOUND: below 0.9"), "{md}");
    assert!(md.contains("**BELOW REQUIRED"), "{md}");
    for absent in ["ρ", "max form", "Theorem 4.2"] {
        assert!(!md.contains(absent), "report.md shows `{absent}`:\n{md}");
    }
    assert_no_debug_names("stdout", &so);
    assert_no_debug_names("report.md", &md);
    // --require overrides the file's `require` (from the cache: no solve).
    let mut lower = args.to_vec();
    lower.extend(["--require", "0.3"]);
    let o = smallgain(&lower);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(!stdout(&o).contains("BELOW REQUIRED"), "{}", stdout(&o));
    // Not a probability: bad input, located.
    let o = smallgain(&["run", &case, "--require", "1.5", "--out", &o_s]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("expected a probability in [0, 1]"));
    let bad = write_case(
        &dir,
        "bad.toml",
        &DRIFT.replace("require = 0.99", "require = 2"),
    );
    let o = smallgain(&["check", &bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("bad.toml:27:11") && stderr(&o).contains("expected a probability"),
        "{}",
        stderr(&o)
    );
    // csbc: no |w| term, max form or gain without internal inputs.
    let o = smallgain(&["csbc", &case]);
    let so = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{so}{}", stderr(&o));
    for absent in ["|w|", "max form", "rho/alpha", "alpha ="] {
        assert!(!so.contains(absent), "csbc prints `{absent}`:\n{so}");
    }
    assert_no_debug_names("csbc", &so);
}

#[test]
fn a_trivial_bound_is_flagged_and_diagnosed_without_asking() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    let o = smallgain(&[
        "run",
        "examples/infeasible.toml",
        "--out",
        &out.to_string_lossy(),
        "--in-process",
    ]);
    let so = stdout(&o);
    assert_eq!(o.status.code(), Some(3), "{so}{}", stderr(&o));
    assert!(
        so.contains("TRIVIAL BOUND: nothing is proved (P(satisfy) >= 0): class 0 (10 member(s), e.g. subsystem 0) has bound 1: no certificate (the initial region `p0` and the unsafe region `p1` overlap"),
        "{so}"
    );
    assert!(so.contains("diagnosis (the bound is trivial"), "{so}");
    assert!(so.contains("binds:        no certificate"), "{so}");
    assert!(so.contains("suggestion:"), "{so}");
    let md = read(&out, "report.md");
    assert!(md.contains("**TRIVIAL BOUND"), "{md}");
    // The reason the composition was not formed, as on stdout.
    assert!(
        md.contains(
            "paper Theorem 4.2: not formed (bound 1): subsystem 0 has no verified certificate"
        ),
        "{md}"
    );
    assert!(!md.contains("(?)"), "{md}");
    assert_no_debug_names("report.md", &md);
}

#[test]
fn check_rejects_sin_dynamics_under_the_default_method_without_saying_ok() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(
        &dir,
        "sin.toml",
        &DRIFT.replace("x + 0.1*u + 0.05*s", "sin(x) + 0.1*u + 0.05*s"),
    );
    let o = smallgain(&["check", &case]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!stdout(&o).contains("ok"), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("sin.toml:13:5: key `subsystem.dynamics.x`"),
        "{err}"
    );
    assert!(
        err.contains("not polynomial") && err.contains("cegis"),
        "{err}"
    );
}

#[test]
fn report_names_are_lowercase_and_the_max_form_reason_is_given() {
    // The room network of 3 with the paper's barrier alone: the composition is formed, its
    // max-form c is huge, and the report still verifies with the lowercase names.
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room.toml")).expect("room");
    let case = write_case(
        &dir,
        "room3.toml",
        &text.replace("count = 1000", "count = 3"),
    );
    let out = dir.path().join("out");
    let o = smallgain(&[
        "run",
        &case,
        "--forms",
        "sos",
        "--out",
        &out.to_string_lossy(),
        "--in-process",
    ]);
    let (so, se) = (stdout(&o), stderr(&o));
    assert_eq!(o.status.code(), Some(0), "{so}{se}");
    assert!(
        so.contains("paper Thm 4.2 (NOT proved): P(satisfy) >= 0.000000 (trivial: T * c = 10 x"),
        "{so}"
    );
    assert!(so.contains("(the max form's c is large)"), "{so}");
    let md = read(&out, "report.md");
    let json = read(&out, "report.json");
    assert!(json.contains("\"ok\": {"), "{json}");
    // Theorem 3.3's case in lowercase (which case depends on the κ̄ the search settles on).
    assert!(
        json.contains("\"case\": \"martingale\"") || json.contains("\"case\": \"contractive\""),
        "{json}"
    );
    assert!(json.contains("\"conversion\": \"direct\""), "{json}");
    assert_no_debug_names("stdout", &so);
    assert_no_debug_names("stderr", &se);
    assert_no_debug_names("report.md", &md);
    let v = smallgain(&["verify", &out.join("report.json").to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}{}", stdout(&v), stderr(&v));
}

#[test]
fn a_trivial_bound_spread_over_many_classes_is_not_swept_unless_asked() {
    // 100 different rooms under the case's fixed controller: the bounds sum to about 13, and
    // even the dominant room at 0 leaves the rest above 1, so re-solving that room cannot help.
    let dir = tempfile::tempdir().expect("tmp");
    let run = |extra: &[&str]| {
        let out = dir.path().join(format!("out{}", extra.len()));
        let mut args = vec![
            "run",
            "examples/room-heterogeneous.toml",
            "--method",
            "fixed",
            "--forms",
            "sos",
            "--in-process",
            // One pass as configured (no full pass for the dominant rooms).
            "--budget",
            "0.000001",
        ];
        args.extend_from_slice(extra);
        let o = out.to_string_lossy().into_owned();
        args.extend_from_slice(&["--out", &o]);
        stdout(&smallgain(&args))
    };
    let so = run(&[]);
    assert!(so.contains("diagnosis (the bound is trivial"), "{so}");
    assert!(
        so.contains("sweep:        not run: with class 2's bound at 0 the other classes' bounds still sum to"),
        "{so}"
    );
    assert!(!so.contains("suggestion:"), "{so}");
    // Asked for, the sweep runs anyway.
    let so = run(&["--diagnose"]);
    assert!(so.contains("sweep (class 2 alone re-solved"), "{so}");
    assert!(so.contains("suggestion:"), "{so}");
}
