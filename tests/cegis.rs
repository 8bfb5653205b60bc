//! `method = "cegis"` end to end: a certificate for dynamics with `sin`, found by the learner LP
//! and the interval verifier, reported like an SOS one and re-checked by `smallgain verify`.

use crate::report_schema;

use crate::common::*;

/// The Kuramoto oscillator with the exact sin coupling (examples/kuramoto-sin.toml).
fn kuramoto_sin() -> String {
    std::fs::read_to_string(root().join("examples/kuramoto-sin.toml")).expect("example")
}

/// The same oscillator with the neighbours' phases pinned to constants (no internal inputs),
/// so every condition is one-dimensional and the test stays fast; the dynamics keep `sin`.
fn pinned_sin() -> String {
    kuramoto_sin()
        .replace(
            "internal_inputs = [\"w1\", \"w2\"]   # the two neighbours' phases",
            "internal_inputs = []",
        )
        .replace("outputs = [\"theta\"]", "outputs = []")
        .replace(
            "sin(w1 - theta) + sin(w2 - theta)",
            "sin(1 - theta) + sin(2 - theta)",
        )
        .replace("topology = \"ring\"", "topology = \"complete\"")
        .replace("count = 100", "count = 3")
}

#[test]
fn cegis_certifies_sin_dynamics_and_verify_rechecks_and_catches_tampering() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "pinned-sin.toml", &pinned_sin());
    let out = dir.path().join("out").to_string_lossy().into_owned();
    let o = smallgain(&["run", &case, "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let file = dir.path().join("out/report.json");
    // The CEGIS evidence is part of the typed schema.
    report_schema::assert_round_trip(&file);
    let text = std::fs::read_to_string(&file).expect("report");
    let r: serde_json::Value = serde_json::from_str(&text).expect("json");
    let cert = &r["classes"][0]["report"]["outcome"]["certificate"];
    assert_eq!(cert["proof"]["form"], "cegis", "{cert}");
    assert!(cert["proof"]["cegis"]["delta"].as_f64().expect("delta") > 0.0);
    let bound = cert["bound"]["value"].as_f64().expect("bound");
    assert!(bound > 0.0 && bound < 0.05, "{bound}");
    // Every condition proved with a rigorous lower bound, by the CEGIS verifier.
    for c in cert["verification"]["conditions"]
        .as_array()
        .expect("checks")
    {
        assert_eq!(c["proved"], true, "{c}");
    }

    let ok = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(ok.status.code(), Some(0), "{}", stdout(&ok));
    assert!(
        stdout(&ok).contains("ok     class 0: sos4"),
        "{}",
        stdout(&ok)
    );

    // c̄ edited to 0: the decrease condition fails against the sin dynamics.
    let mut t: serde_json::Value = serde_json::from_str(&text).expect("json");
    t["classes"][0]["report"]["outcome"]["certificate"]["proof"]["sum_form"]["c_bar"] = 0.0.into();
    let tampered = dir.path().join("tampered.json");
    std::fs::write(&tampered, t.to_string()).expect("write");
    let bad = smallgain(&["verify", &tampered.to_string_lossy()]);
    assert_eq!(bad.status.code(), Some(4), "{}", stdout(&bad));
    assert!(
        stdout(&bad).contains("FAILED class 0: sos4"),
        "{}",
        stdout(&bad)
    );

    // The same report claiming to be an SOS certificate is refused: sin is not polynomial.
    let mut t: serde_json::Value = serde_json::from_str(&text).expect("json");
    t["classes"][0]["report"]["outcome"]["certificate"]["proof"]["form"] = "sos".into();
    let relabelled = dir.path().join("relabelled.json");
    std::fs::write(&relabelled, t.to_string()).expect("write");
    // It still carries the CEGIS evidence, a field the SOS form's type does not have: the
    // report is malformed (exit 2) before any condition is re-proved.
    let bad = smallgain(&["verify", &relabelled.to_string_lossy()]);
    assert_eq!(bad.status.code(), Some(2), "{}", stdout(&bad));
    assert!(
        stderr(&bad).contains("unknown field `cegis`"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn sos_methods_refuse_sin_dynamics_and_point_to_cegis() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = write_case(&dir, "sin.toml", &pinned_sin());
    let o = smallgain(&["csbc", &case, "--method", "sos"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("method = \"cegis\""), "{}", stderr(&o));
    // `check` accepts the case as written (method = "cegis").
    let o = smallgain(&["check", &case]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn cegis_needs_a_controller_and_additive_noise() {
    let dir = tempfile::tempdir().expect("tmp");
    let no_controller = pinned_sin().replace(
        "controller = { u = \"-0.532*theta^2 + 1.69\" }   # the paper's controller, kept fixed by CEGIS\n",
        "",
    );
    let case = write_case(&dir, "no-controller.toml", &no_controller);
    let o = smallgain(&["check", &case]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("method `cegis` needs a controller"),
        "{}",
        stderr(&o)
    );

    let multiplicative = pinned_sin().replace("+ 0.01*s\"", "+ 0.01*theta*s\"");
    let case = write_case(&dir, "multiplicative.toml", &multiplicative);
    let o = smallgain(&["csbc", &case]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("additive noise"), "{}", stderr(&o));
}

/// Issue 8's acceptance case: the ring oscillator with the exact sin coupling of its two
/// neighbours' phases (conditions over (θ, w1, w2)); certificate found, verified, re-checked.
/// The slowest test here (about 20 s: the 3-D decrease condition).
#[test]
fn kuramoto_ring_with_exact_sin_coupling_is_certified_and_rechecked() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&["run", "examples/kuramoto-sin.toml", "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let file = dir.path().join("report.json");
    report_schema::assert_round_trip(&file);
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("report")).expect("json");
    let cert = &r["classes"][0]["report"]["outcome"]["certificate"];
    assert_eq!(cert["proof"]["form"], "cegis");
    let names: Vec<&str> = cert["verification"]["conditions"]
        .as_array()
        .expect("checks")
        .iter()
        .map(|c| c["name"].as_str().unwrap_or(""))
        .collect();
    assert!(names.contains(&"sos4[0]"), "{names:?}");
    assert!(cert["bound"]["value"].as_f64().expect("bound") < 0.01);
    assert!(r["lower_bound"].as_f64().expect("lower") > 0.0);
    let ok = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(ok.status.code(), Some(0), "{}", stdout(&ok));
}
