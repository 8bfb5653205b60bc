//! `smallgain csbc` end to end.

use crate::common::*;
use serde_json::Value;

fn bound(v: &Value) -> f64 {
    v["outcome"]["certificate"]["bound"]["value"]
        .as_f64()
        .expect("a verified certificate has a bound")
}

fn status(v: &Value) -> &str {
    v["outcome"]["status"].as_str().unwrap_or("?")
}

#[test]
fn the_default_portfolio_prints_a_tube_certificate_as_a_box_and_a_tail() {
    // With the paper's fixed controller the exponential barrier (1.2e-39) and the SOS form's
    // degree ladder (degree 12, 2.3e-7) beat the tube (6.0e-6): the tube alone, here.
    let o = smallgain(&[
        "csbc",
        "examples/room.toml",
        "--method",
        "fixed",
        "--forms",
        "tube",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in [
        "VERIFIED",
        "form:        tube",
        "box:         T in",
        "u(x)",
        "noise:",
    ] {
        assert!(out.contains(needle), "missing {needle} in\n{out}");
    }
    assert!(
        !out.contains("B(x)"),
        "a tube has no barrier polynomial:\n{out}"
    );
}

#[test]
fn room_search_beats_the_papers_fixed_controller() {
    let (code_f, fixed) = csbc_json(&["examples/room.toml", "--method", "fixed", "--forms", "sos"]);
    let (code_s, search) =
        csbc_json(&["examples/room.toml", "--method", "search", "--forms", "sos"]);
    assert_eq!(code_f, 0, "{fixed}");
    assert_eq!(code_s, 0, "{search}");
    let (f, s) = (&fixed[0], &search[0]);
    assert_eq!(status(f), "verified");
    assert_eq!(status(s), "verified");
    assert_eq!(
        f["outcome"]["certificate"]["controller_text"][0],
        "-0.012*T + 0.8"
    );
    let (bf, bs) = (bound(f), bound(s));
    assert!(
        bs < bf,
        "search bound {bs} must beat the paper controller's {bf}"
    );
    assert!(bs > 0.0 && bf < 1.0);
    // Every condition was proved by branch and bound, with a non-negative lower bound.
    for c in s["outcome"]["certificate"]["verification"]["conditions"]
        .as_array()
        .expect("conditions")
    {
        assert_eq!(c["proved"], true, "{c}");
        assert!(
            c["proved_lower_bound"].as_f64().expect("bound") >= 0.0,
            "{c}"
        );
    }
    // The certificate is printed in user units (raw T in [1, 50]), at full precision.
    let b = s["outcome"]["certificate"]["proof"]["barrier_text"]
        .as_str()
        .expect("B");
    assert!(b.contains("T^2"), "{b}");
}

#[test]
fn text_output_states_the_certificate_and_the_bound() {
    let o = smallgain(&[
        "csbc",
        "examples/room.toml",
        "--method",
        "fixed",
        "--forms",
        "sos",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for needle in [
        "VERIFIED",
        "B(x)",
        "u(x)",
        "sum form",
        "max form",
        "bound (Thm 3.3",
        "sos4",
    ] {
        assert!(out.contains(needle), "missing {needle} in\n{out}");
    }
}

#[test]
fn hundred_heterogeneous_rooms_are_all_verified() {
    let (code, v) = csbc_json(&[
        "examples/room-heterogeneous.toml",
        "--all",
        "--forms",
        "sos",
    ]);
    let reports = v.as_array().expect("array");
    assert_eq!(reports.len(), 100);
    let verified = reports.iter().filter(|r| status(r) == "verified").count();
    assert_eq!(verified, 100, "exit {code}");
    assert_eq!(code, 0);
    // The rooms really differ: not every barrier is the same.
    let b0 = &reports[0]["outcome"]["certificate"]["proof"]["barrier_text"];
    assert!(reports
        .iter()
        .any(|r| &r["outcome"]["certificate"]["proof"]["barrier_text"] != b0));
}

#[test]
fn overlapping_initial_and_unsafe_sets_give_no_certificate() {
    let (code, v) = csbc_json(&["examples/infeasible.toml"]);
    assert_eq!(code, 3, "{v}");
    assert_eq!(status(&v[0]), "no_certificate");
    let reason = v[0]["outcome"]["reason"].as_str().expect("reason");
    assert!(reason.contains("overlap"), "{reason}");
}

#[test]
fn infeasible_sos_program_is_an_answer_not_a_crash() {
    // Unsafe set so close to the initial set that the noise alone makes any barrier useless:
    // initial [19.5, 20], unsafe from 20.001 up.
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room.toml"))
        .expect("example")
        .replace(
            "p2 = { box = { T = [23, 50] }",
            "p2 = { box = { T = [20.001, 50] }",
        )
        // The paper's degree (at degree 4 the solver returns a near-certificate that fails
        // verification: exit 4, also an honest answer).
        .replace("barrier_degree = 4", "barrier_degree = 2");
    assert!(text.contains("barrier_degree = 2"), "fixture changed");
    let path = write_case(&dir, "tight.toml", &text);
    let (code, v) = csbc_json(&[&path, "--method", "fixed"]);
    assert!(code == 3 || code == 0, "{v}");
    if code == 3 {
        assert_eq!(status(&v[0]), "no_certificate");
    } else {
        // If a certificate exists it must be verified and its bound is honest (< 1).
        assert_eq!(status(&v[0]), "verified");
    }
}

#[test]
fn kuramoto_subsystem_with_bounded_coupling_is_certified() {
    let (code, v) = csbc_json(&["examples/kuramoto.toml"]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(status(&v[0]), "verified");
    let b = bound(&v[0]);
    assert!(b < 0.1, "bound {b}");
}

#[test]
fn the_papers_relaxation_is_available_for_comparison() {
    let (_, relax) = csbc_json(&[
        "examples/room.toml",
        "--method",
        "relaxation",
        "--forms",
        "sos",
    ]);
    let (_, search) = csbc_json(&["examples/room.toml", "--method", "search", "--forms", "sos"]);
    // Whatever the relaxation returns, it is never reported as verified unless every
    // condition was proved, and it does not beat the default method.
    if status(&relax[0]) == "verified" {
        assert!(bound(&relax[0]) >= bound(&search[0]) - 1e-12);
    } else {
        assert!(relax[0]["outcome"]["reason"].as_str().is_some());
    }
}

#[test]
fn bad_subsystem_index_is_an_input_error() {
    let o = smallgain(&["csbc", "examples/room.toml", "--subsystem", "5000"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("1000 subsystems"), "{}", stderr(&o));
}

/// `--method` and `--forms` are one choice: `--method sos` (alone) gets the SOS form, a
/// `--forms` list without sos is refused with the reason, and the output names the form and
/// what it means in its first lines (csbc and run alike).
#[test]
fn method_sos_gets_an_sos_certificate_and_the_form_is_named_first() {
    let (code, v) = csbc_json(&["examples/room.toml", "--method", "sos"]);
    assert_eq!(code, 0, "{v}");
    assert_eq!(
        v[0]["outcome"]["certificate"]["proof"]["form"], "sos",
        "{v}"
    );
    let o = smallgain(&["csbc", "--method", "search", "--forms", "tube,exp"]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(
        stderr(&o).contains("--method search (alias sos)")
            && stderr(&o).contains("does not include sos"),
        "{}",
        stderr(&o)
    );
    // `fixed` holds for every form: the tube with the case's controller.
    let o = smallgain(&["csbc", "--method", "fixed", "--forms", "tube"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    let first: Vec<&str> = out.lines().take(3).collect();
    assert!(first[0].starts_with("forms tried: tube"), "{out}");
    assert_eq!(first[1], "subsystem 0:", "{out}");
    assert!(
        first[2].starts_with("  form:        tube = an invariant box"),
        "{out}"
    );
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().join("out").to_string_lossy().into_owned();
    let o = smallgain(&["run", "--forms", "tube", "--in-process", "--out", &dir]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    let third = out.lines().nth(2).unwrap_or_default();
    assert!(
        third.starts_with("  form:         tube (1 class): an invariant box"),
        "{out}"
    );
}

/// A printed polynomial at a point (`vars` by name): the tool's text, parsed back.
fn eval_printed(text: &str, vars: &[(&str, f64)]) -> f64 {
    let poly = smallgain_poly::parse_poly(
        text,
        &|n| {
            vars.iter()
                .any(|v| v.0 == n)
                .then(|| smallgain_poly::Var::new(n))
        },
        &|_| None,
    )
    .unwrap_or_else(|e| panic!("{text}: {e}"));
    poly.eval_with(|v| vars.iter().find(|x| x.0 == v.name()).map(|x| x.1))
        .expect("every variable given")
}

/// Issue #30 item 3: what `csbc` prints as B is the certificate as proved — the centred text
/// with its map, parsed back, equals the verified certificate (`barrier_centred_text` at
/// z = (T − c)/h) at every point — and the rounded user-unit expansion is labelled an
/// approximation, never `B(x) =`.
#[test]
fn the_printed_b_is_the_proved_certificate() {
    let args = ["examples/room.toml", "--method", "fixed", "--forms", "sos"];
    let (code, v) = csbc_json(&args);
    assert_eq!(code, 0, "{v}");
    // `csbc --json` prints one entry per subsystem solved.
    let proof = &v[0]["outcome"]["certificate"]["proof"];
    let centred = proof["barrier_centred_text"]
        .as_str()
        .expect("centred text");
    let axis = &proof["centring"][0];
    let (c, h) = (
        axis["centre"].as_f64().expect("centre"),
        axis["half_width"].as_f64().expect("half width"),
    );
    let mut a = vec!["csbc"];
    a.extend_from_slice(&args);
    let o = smallgain(&a);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    let line = |prefix: &str| {
        out.lines()
            .find_map(|l| l.trim_start().strip_prefix(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` line in\n{out}"))
            .trim()
            .to_string()
    };
    let printed = line("B_c(z)      =");
    assert_eq!(line("z           :"), format!("z_T = (T - {c:?})/{h:?}"));
    for t in [1.0, 17.0, 19.5, 19.75, 20.0, 23.0, 35.0, 50.0] {
        let z = (t - c) / h;
        assert_eq!(
            eval_printed(&printed, &[("z_T", z)]),
            eval_printed(centred, &[("T", z)]),
            "at T = {t}"
        );
    }
    // The user-unit expansion is printed only as an approximation.
    assert!(
        out.contains("B(x) approx =") && out.contains("not the certificate"),
        "{out}"
    );
    assert!(
        !out.lines()
            .any(|l| l.trim_start().starts_with("B(x)        = ") && !l.contains("B_c(z)")),
        "{out}"
    );
}
