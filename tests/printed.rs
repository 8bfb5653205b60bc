//! Printed means proved. Perturb one printed coefficient of a certificate in its last digit:
//! `smallgain verify` either proves the result with its own recomputed bound (every condition
//! re-proved, the printed bound at least the recomputation), or rejects it (exit 4). It is
//! never accepted with a bound its proof does not give. For the polynomial SOS form (every
//! number of the printed centred barrier and controller, the constants, the bound) and the tube
//! form (the radius, the box, the controller, the bound), on the embedded room. A printed
//! number's last decimal digit can be below one unit in the last place of its `f64` (then it
//! parses to the same number, or the next); the checks that must reject therefore move the
//! `f64` itself: a bound 4 units lower, a tube radius 1 unit lower with the old bound kept.

use crate::common::*;
use serde_json::Value;
use std::path::Path;

/// `smallgain run --method fixed --forms FORMS --in-process` on the embedded room.
fn run(forms: &str, out: &Path) -> Value {
    let o = out.to_string_lossy().into_owned();
    let r = smallgain(&[
        "run",
        "--method",
        "fixed",
        "--forms",
        forms,
        "--in-process",
        "--out",
        &o,
    ]);
    assert!(r.status.success(), "{}\n{}", stdout(&r), stderr(&r));
    let text = std::fs::read_to_string(out.join("report.json")).expect("report");
    serde_json::from_str(&text).expect("JSON")
}

/// Every decimal number in `text` with its byte range (mantissa digits only: the exponent is
/// not "the last digit").
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'^'))
        {
            let s = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// `text` with the last mantissa digit of its number at `range` moved one up or down (`None`
/// when it cannot move that way).
fn nudge(text: &str, range: (usize, usize), up: bool) -> Option<String> {
    let mut b = text.as_bytes().to_vec();
    let last = range.1 - 1;
    let d = b[last];
    if !d.is_ascii_digit() || (up && d == b'9') || (!up && d == b'0') {
        return None;
    }
    b[last] = if up { d + 1 } else { d - 1 };
    String::from_utf8(b).ok()
}

/// A JSON number's last digit nudged (through its shortest decimal text).
fn nudge_number(v: &Value, up: bool) -> Option<Value> {
    let text = v.to_string();
    let (s, e) = *numbers(&text).first()?;
    let t = nudge(&text, (s, e), up)?;
    serde_json::from_str(&t).ok()
}

/// Writes `report`, runs `verify`, and checks the property: exit 0 with every check `ok` and
/// every bound check's printed value at least its recomputation, or exit 4 (rejected).
/// Returns whether it was accepted.
fn judge(report: &Value, dir: &Path, what: &str) -> bool {
    let path = dir.join("perturbed.json");
    std::fs::write(&path, serde_json::to_string_pretty(report).expect("JSON")).expect("write");
    let o = smallgain(&["verify", &path.to_string_lossy()]);
    let out = stdout(&o);
    match o.status.code() {
        Some(0) => {
            assert!(
                !out.contains("FAILED"),
                "{what}: accepted with a failed check\n{out}"
            );
            assert!(out.contains("all checks hold"), "{what}\n{out}");
            for line in out
                .lines()
                .filter(|l| l.contains(": bound ") && l.contains("recomputed"))
            {
                assert!(line.trim_start().starts_with("ok"), "{what}: {line}");
            }
            true
        }
        Some(4) => {
            assert!(
                out.contains("FAILED"),
                "{what}: exit 4 without a failed check\n{out}"
            );
            false
        }
        c => panic!("{what}: verify exited {c:?}\n{out}\n{}", stderr(&o)),
    }
}

const CERT: &str = "/classes/0/report/outcome/certificate";

/// Perturbs every number of the string field `field` of the certificate, both ways.
fn perturb_text(report: &Value, field: &str, dir: &Path) -> (usize, usize) {
    let ptr = format!("{CERT}/{field}");
    let text = report
        .pointer(&ptr)
        .and_then(Value::as_str)
        .expect(field)
        .to_string();
    let (mut accepted, mut rejected) = (0, 0);
    for range in numbers(&text) {
        for up in [true, false] {
            let Some(t) = nudge(&text, range, up) else {
                continue;
            };
            let mut r = report.clone();
            *r.pointer_mut(&ptr).expect("field") = Value::String(t.clone());
            if judge(&r, dir, &format!("{field} = {t}")) {
                accepted += 1;
            } else {
                rejected += 1;
            }
        }
    }
    (accepted, rejected)
}

/// Moves the number at `ptr` (under the certificate) `k` units in the last place of its `f64`
/// down (`k < 0`) or up; returns whether the result was accepted.
fn perturb_ulps(report: &Value, ptr: &str, k: i32, dir: &Path) -> bool {
    let ptr = format!("{CERT}{ptr}");
    let v = report
        .pointer(&ptr)
        .and_then(Value::as_f64)
        .expect("number");
    let mut x = v;
    for _ in 0..k.unsigned_abs() {
        x = if k < 0 { x.next_down() } else { x.next_up() };
    }
    let mut r = report.clone();
    *r.pointer_mut(&ptr).expect("number") = Value::from(x);
    judge(&r, dir, &format!("{ptr} = {x:e} (was {v:e}, {k} ulp)"))
}

/// Perturbs the number at `ptr` (under the certificate) one way; returns whether accepted.
fn perturb_number(report: &Value, ptr: &str, up: bool, dir: &Path) -> Option<bool> {
    let ptr = format!("{CERT}{ptr}");
    let v = report.pointer(&ptr).expect("number").clone();
    let n = nudge_number(&v, up)?;
    let mut r = report.clone();
    *r.pointer_mut(&ptr).expect("number") = n.clone();
    Some(judge(&r, dir, &format!("{ptr} = {n} (was {v})")))
}

#[test]
fn a_perturbed_sos_certificate_is_re_proved_with_its_own_bound_or_rejected() {
    let dir = tempfile::tempdir().expect("tempdir");
    let report = run("sos", &dir.path().join("out"));
    assert_eq!(
        report.pointer(&format!("{CERT}/proof/form")),
        Some(&Value::from("sos"))
    );
    assert!(judge(&report, dir.path(), "the honest report"));
    let (a1, r1) = perturb_text(&report, "proof/barrier_centred_text", dir.path());
    assert!(a1 + r1 >= 8, "the barrier has numbers to perturb");
    for k in 0..report
        .pointer(&format!("{CERT}/controller_text"))
        .and_then(Value::as_array)
        .map_or(0, Vec::len)
    {
        perturb_text(&report, &format!("controller_text/{k}"), dir.path());
    }
    for c in [
        "/proof/eta",
        "/proof/alpha",
        "/proof/sum_form/kappa_bar",
        "/proof/sum_form/c_bar",
    ] {
        for up in [true, false] {
            perturb_number(&report, c, up, dir.path());
        }
    }
    for up in [true, false] {
        perturb_number(&report, "/bound/value", up, dir.path());
    }
    // A printed bound a few units in the last place below its recomputation is not proved
    // (the recomputation is already rounded up; a JSON round trip moves at most one unit).
    assert!(!perturb_ulps(&report, "/bound/value", -4, dir.path()));
}

#[test]
fn a_perturbed_tube_certificate_is_re_proved_with_its_own_bound_or_rejected() {
    let dir = tempfile::tempdir().expect("tempdir");
    let report = run("tube", &dir.path().join("out"));
    assert_eq!(
        report.pointer(&format!("{CERT}/proof/form")),
        Some(&Value::from("tube"))
    );
    assert!(judge(&report, dir.path(), "the honest report"));
    // A smaller radius is still an invariant tube, but its tail (the bound) is larger: a report
    // keeping the old bound is rejected, never accepted.
    assert!(!perturb_ulps(&report, "/proof/radius", -1, dir.path()));
    for up in [true, false] {
        perturb_number(&report, "/proof/radius", up, dir.path());
    }
    let sides = report
        .pointer(&format!("{CERT}/proof/tube"))
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    assert!(sides > 0);
    for k in 0..sides {
        for end in [1, 2] {
            for up in [true, false] {
                perturb_number(&report, &format!("/proof/tube/{k}/{end}"), up, dir.path());
            }
        }
    }
    let (a, r) = perturb_text(&report, "controller_text/0", dir.path());
    assert!(a + r > 0, "the controller has numbers to perturb");
    for up in [true, false] {
        perturb_number(&report, "/bound/value", up, dir.path());
    }
    assert!(!perturb_ulps(&report, "/bound/value", -4, dir.path()));
}
