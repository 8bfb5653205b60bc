//! Acceptance test of `smallgain verify`: every numeric, boolean and text field of real reports
//! (a 10-room safety case and the room spec), changed one at a time, and the case (its embedded
//! source, its hash, the file on disk, `--case`) changed: every change that alters a claim is
//! rejected (exit 4, or 2 for a report that no longer reads), and only the fields
//! docs/report-schema.md lists as "not claims" are accepted (exit 0; a text that is not one of
//! the schema's words may be exit 2). Zero false accepts; the number of mutants tried is printed.

use crate::common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The top-level fields that are not claims (docs/report-schema.md): read strictly, never
/// compared (`case` and `case_file` say where to find the case, whose content is hash-checked).
const TOP_LEVEL_NON_CLAIMS: &[&str] = &["case", "case_file", "seconds"];

/// The nested fields that are not claims, as paths with array indices written `[]`: a pattern
/// ending in `.` covers everything under it, any other ends the path.
const NON_CLAIMS: &[&str] = &[
    "execution.",
    "workers[].",
    "gain_rounds[].",
    "report.solves",
    "report.synthesis_seconds",
    "report.verification_seconds",
    "certificate.proof.solver.",
    "certificate.verification.seconds",
    "certificate.proof.cegis.",
    "certificate.proof.sdp.",
    "robust.",
    "effort.",
];

fn is_non_claim(path: &str) -> bool {
    TOP_LEVEL_NON_CLAIMS.contains(&path)
        || NON_CLAIMS.iter().any(|p| {
            if p.ends_with('.') {
                path.starts_with(p) || path.contains(&format!(".{p}"))
            } else {
                path == *p || path.ends_with(&format!(".{p}"))
            }
        })
}

#[test]
fn the_non_claim_list_is_precise() {
    for p in [
        "seconds",
        "case",
        "execution.jobs",
        "classes[].report.solves",
        "classes[].effort.passes[].bound",
        "classes[].report.outcome.certificate.proof.solver.status",
        "spec.partition_sets[].classes[].report.outcome.certificate.verification.seconds",
    ] {
        assert!(is_non_claim(p), "{p}");
    }
    for p in [
        "case_source",
        "case_sha256",
        "horizon",
        "classes[].report.outcome.certificate.bound.case",
        "classes[].report.outcome.certificate.verification.verified",
        "classes[].report.outcome.certificate.verification.conditions[].boxes",
        "bound.paper_theorem_4_2.ok.bound.value",
    ] {
        assert!(!is_non_claim(p), "{p}");
    }
}

/// Arrays longer than this are mutated at a few entries only (see [`sampled_out`]).
const LONG_ARRAY: usize = 16;

/// Whether entry `i` of an array of `n` is skipped: a long array (a grid table's row of a
/// thousand cells, a per-subsystem list) is one check applied entry by entry, so its first,
/// middle and last entries stand for it (the grid's own test lowers a cell in the middle of
/// the table); a verify run per entry would take the suite an hour.
fn sampled_out(i: usize, n: usize) -> bool {
    n > LONG_ARRAY && i != 0 && i != n / 2 && i != n - 1
}

/// Every numeric, boolean and text leaf: (JSON pointer, path with `[]` for indices), with
/// long arrays sampled ([`sampled_out`]).
fn leaves(v: &Value, pointer: &str, path: &str, out: &mut Vec<(String, String)>) {
    walk_leaves(v, pointer, path, true, out);
}

/// Every leaf, long arrays included (what a mutant changed).
fn all_leaves(v: &Value, out: &mut Vec<(String, String)>) {
    walk_leaves(v, "", "", false, out);
}

fn walk_leaves(
    v: &Value,
    pointer: &str,
    path: &str,
    sample: bool,
    out: &mut Vec<(String, String)>,
) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                walk_leaves(x, &format!("{pointer}/{k}"), &p, sample, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                if sample && sampled_out(i, a.len()) {
                    continue;
                }
                walk_leaves(
                    x,
                    &format!("{pointer}/{i}"),
                    &format!("{path}[]"),
                    sample,
                    out,
                );
            }
        }
        Value::Number(_) | Value::Bool(_) | Value::String(_) => {
            out.push((pointer.to_string(), path.to_string()))
        }
        Value::Null => {}
    }
}

/// The changes tried on one leaf: a flip, `+1` for an integer, for a float a large and a
/// small relative change (`0` becomes `1` and `1e-4`), and for a text one more character.
fn mutations(v: &Value) -> Vec<Value> {
    match v {
        Value::String(s) => vec![Value::String(format!("{s}x"))],
        Value::Bool(b) => vec![Value::Bool(!b)],
        Value::Number(n) if n.is_u64() || n.is_i64() => {
            let x = n.as_i64().unwrap_or(0);
            vec![Value::from(x + 1)]
        }
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(0.0);
            if x == 0.0 {
                vec![Value::from(1.0), Value::from(1e-4)]
            } else {
                vec![Value::from(x * 1.5), Value::from(x * (1.0 - 1e-4))]
            }
        }
        _ => Vec::new(),
    }
}

/// The tally of one mutation campaign.
#[derive(Default)]
struct Tally {
    tried: usize,
    rejected: usize,
    non_claims_accepted: usize,
    false_accepts: Vec<String>,
    non_claims_rejected: Vec<String>,
}

fn verify(report: &Path, extra: &[&str]) -> std::process::Output {
    let f = report.to_string_lossy().into_owned();
    let mut a = vec!["verify", f.as_str()];
    a.extend_from_slice(extra);
    smallgain(&a)
}

/// Writes `v` to `file` and runs `verify` on it.
fn verify_value(v: &Value, file: &Path, extra: &[&str]) -> std::process::Output {
    std::fs::write(file, serde_json::to_string_pretty(v).expect("json")).expect("write");
    verify(file, extra)
}

/// Whether the leaf at `pointer` is a certificate's solver evidence that its form fixes (a
/// tube's or an exponential barrier's: no solver ran), so a change must be refused although
/// the solver evidence of other forms is not a claim.
fn fixed_by_form(report: &Value, pointer: &str) -> bool {
    let Some(i) = pointer.find("/certificate/proof/solver/") else {
        return false;
    };
    let method = report
        .pointer(&format!("{}/certificate/proof/form", &pointer[..i]))
        .and_then(Value::as_str);
    matches!(method, Some("tube" | "exp"))
}

/// Whether the mutant `m` of a grid certificate's field at `pointer` is another *valid* grid
/// certificate, which `verify` re-proves rather than compares: the table is the certificate, so
/// a raised cell value, moved cuts (every cell re-proved on them) or a raised stated bound (a
/// weaker claim, still true) may be accepted. A lowered value below 1, a lowered bound and
/// every other field still must be rejected (a lowered cell: `tests/grid_form.rs`).
fn weakens_a_grid_table(report: &Value, pointer: &str, original: &Value, m: &Value) -> bool {
    let Some(i) = pointer.find("/certificate/proof/") else {
        return false;
    };
    let form = report
        .pointer(&format!("{}/certificate/proof/form", &pointer[..i]))
        .and_then(Value::as_str);
    if form != Some("grid") {
        return false;
    }
    let field = pointer[i + "/certificate/proof/".len()..]
        .split('/')
        .next()
        .unwrap_or("");
    let (o, n) = (original.as_f64(), m.as_f64());
    let raised = matches!((o, n), (Some(o), Some(n)) if n >= o);
    match field {
        "cuts" => true,
        // log10 B ≥ 0 is B ≥ 1 and log10 B ≤ −1e300 is B = 0 (a cell past the horizon's
        // free end): changing either keeps every inequality (the bound reads min(B, 1)).
        "log10_b" => raised || o.is_some_and(|o| o >= 0.0 || o <= -1e299),
        "bound" | "log10_bound" => raised,
        _ => false,
    }
}

/// Mutates every numeric, boolean and text field of `report` one at a time.
fn mutate_every_field(report: &Value, scratch: &Path, t: &mut Tally) {
    let mut ls = Vec::new();
    leaves(report, "", "", &mut ls);
    for (pointer, path) in ls {
        let original = report.pointer(&pointer).cloned().expect("leaf");
        for m in mutations(&original) {
            let mut v = report.clone();
            *v.pointer_mut(&pointer).expect("leaf") = m.clone();
            let o = verify_value(&v, scratch, &[]);
            let code = o.status.code();
            t.tried += 1;
            let what = format!("{pointer}: {original} -> {m} (exit {code:?})");
            if is_non_claim(&path) && !fixed_by_form(report, &pointer) {
                if code == Some(0) || (m.is_string() && code == Some(2)) {
                    t.non_claims_accepted += 1;
                } else {
                    t.non_claims_rejected.push(what);
                }
            } else if matches!(code, Some(4) | Some(2)) {
                t.rejected += 1;
            } else if weakens_a_grid_table(report, &pointer, &original, &m) {
                t.non_claims_accepted += 1;
            } else {
                t.false_accepts.push(format!("{what}\n{}", stdout(&o)));
            }
        }
    }
}

/// One mutant that must be rejected with `code`; `needle`, if given, must be in the output.
fn expect(t: &mut Tally, what: &str, o: &std::process::Output, code: i32, needle: Option<&str>) {
    t.tried += 1;
    let out = format!("{}{}", stdout(o), stderr(o));
    let ok = o.status.code() == Some(code) && needle.is_none_or(|n| out.contains(n));
    if ok {
        if code != 0 {
            t.rejected += 1;
        }
    } else {
        t.false_accepts.push(format!(
            "{what}: expected exit {code}{}, got {:?}\n{out}",
            needle.map(|n| format!(" with `{n}`")).unwrap_or_default(),
            o.status.code()
        ));
    }
}

/// The case and its report: `run CASE --in-process --out DIR`.
fn run_case(case: &Path, out: &Path) -> Value {
    run_case_with(case, out, &[])
}

/// `run CASE --in-process --out DIR EXTRA…`.
fn run_case_with(case: &Path, out: &Path, extra: &[&str]) -> Value {
    let c = case.to_string_lossy().into_owned();
    let d = out.to_string_lossy().into_owned();
    let mut args = vec!["run", &c, "--in-process", "--out", &d];
    args.extend_from_slice(extra);
    let o = smallgain(&args);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let text = std::fs::read_to_string(out.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("JSON")
}

/// The case and its hash: edited in the report, on disk, given with `--case`, missing.
fn mutate_the_case(case: &Path, report: &Value, dir: &Path, t: &mut Tally) {
    let scratch = dir.join("case-mutant.json");
    let src = report["case_source"]
        .as_str()
        .expect("case_source")
        .to_string();
    assert!(src.contains("0.1*s"), "fixture changed");
    let noisy = src.replace("0.1*s", "0.01*s");
    // The embedded source edited: it no longer is the case file.
    let mut v = report.clone();
    v["case_source"] = noisy.clone().into();
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "case_source edited", &o, 4, Some("case_source"));
    // The stored hash edited.
    let mut v = report.clone();
    v["case_sha256"] = "0".repeat(64).into();
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "case_sha256 edited", &o, 4, Some("sha256"));
    // A consistent forgery (source and hash) is caught by the case file.
    let mut v = report.clone();
    v["case_source"] = noisy.clone().into();
    v["case_sha256"] = sha256_of(&noisy).into();
    let o = verify_value(&v, &scratch, &[]);
    expect(
        t,
        "case_source and hash forged",
        &o,
        4,
        Some("the file changed"),
    );
    // `--case` with another case: exit 4, its own hash printed.
    let other = dir.join("other.toml");
    std::fs::write(&other, &noisy).expect("write");
    let good = dir.join("report.json");
    let other_s = other.to_string_lossy().into_owned();
    let o = verify(&good, &["--case", &other_s]);
    expect(t, "--case another case", &o, 4, Some(&sha256_of(&noisy)));
    // `--case` with a copy of the case elsewhere: accepted and said so.
    let copy = dir.join("copy").join("case.toml");
    std::fs::create_dir_all(copy.parent().expect("dir")).expect("mkdir");
    std::fs::write(&copy, &src).expect("write");
    let copy_s = copy.to_string_lossy().into_owned();
    let o = verify(&good, &["--case", &copy_s]);
    expect(t, "--case a copy", &o, 0, Some("(--case)"));
    // The case file edited on disk: the report is for another case.
    let original = std::fs::read_to_string(case).expect("case");
    std::fs::write(case, &noisy).expect("write");
    let o = verify(&good, &[]);
    expect(t, "case file edited", &o, 4, Some("the file changed"));
    // The case file gone: exit 6 naming it; the embedded copy only with --embedded-case,
    // loudly, after its hash is checked.
    std::fs::remove_file(case).expect("rm");
    let o = verify(&good, &[]);
    expect(t, "case file missing", &o, 6, None);
    let o = verify(&good, &["--embedded-case"]);
    expect(
        t,
        "case file missing, --embedded-case",
        &o,
        0,
        Some("EMBEDDED COPY"),
    );
    let mut v = report.clone();
    v["case_source"] = noisy.clone().into();
    let o = verify_value(&v, &scratch, &["--embedded-case"]);
    expect(t, "case file missing, source edited", &o, 4, Some("sha256"));
    let mut v = report.clone();
    v["case_source"] = noisy.clone().into();
    v["case_sha256"] = sha256_of(&noisy).into();
    let o = verify_value(&v, &scratch, &["--embedded-case"]);
    expect(t, "case file missing, source and hash forged", &o, 4, None);
    std::fs::write(case, original).expect("restore");
    // A report claiming to be of the built-in room: this binary's room is another case.
    let mut v = report.clone();
    v["case"] = "<embedded examples/room.toml>".into();
    v["case_file"] = Value::Null;
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "built-in room claimed", &o, 4, Some("built-in room"));
}

/// Unknown and missing fields, top level and nested: exit 2 with the place.
fn mutate_the_structure(report: &Value, dir: &Path, t: &mut Tally, cert: &str) {
    let scratch = dir.join("structure-mutant.json");
    let mut v = report.clone();
    v["extra"] = 1.into();
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "unknown top-level field", &o, 2, Some("unknown field"));
    let mut v = report.clone();
    v.pointer_mut(cert).expect("certificate")["note"] = "x".into();
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "unknown nested field", &o, 2, Some("note"));
    for field in ["case_sha256", "case_file", "status", "horizon"] {
        let mut v = report.clone();
        v.as_object_mut().expect("object").remove(field);
        let o = verify_value(&v, &scratch, &[]);
        expect(t, &format!("missing `{field}`"), &o, 2, Some(field));
    }
    let mut v = report.clone();
    v.pointer_mut(&format!("{cert}/proof"))
        .and_then(Value::as_object_mut)
        .expect("certificate")
        .remove("form");
    let o = verify_value(&v, &scratch, &[]);
    expect(t, "missing nested `form`", &o, 2, Some("form"));
}

/// SHA-256 of a text, lowercase hex (what the report's `case_sha256` holds).
fn sha256_of(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn report_tally(name: &str, t: &Tally) {
    println!(
        "{name}: {} mutants tried: {} rejected, {} non-claim changes accepted, {} false accepts",
        t.tried,
        t.rejected,
        t.non_claims_accepted,
        t.false_accepts.len()
    );
    assert!(
        t.false_accepts.is_empty(),
        "{name}: false accepts:\n{}",
        t.false_accepts.join("\n")
    );
    assert!(
        t.non_claims_rejected.is_empty(),
        "{name}: a field documented as not a claim was compared:\n{}",
        t.non_claims_rejected.join("\n")
    );
}

/// The 10-room case at barrier degree 2 (quick), written to `dir`.
fn room10(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("examples/room.toml"))
        .expect("example")
        .replace("count = 1000", "count = 10")
        .replace("barrier_degree = 4", "barrier_degree = 2");
    assert!(text.contains("count = 10\n"), "fixture changed");
    let p = dir.join("room10.toml");
    std::fs::write(&p, text).expect("write");
    p
}

#[test]
fn every_changed_claim_of_a_safety_report_is_rejected() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = room10(tmp.path());
    let out = tmp.path().join("out");
    let report = run_case(&case, &out);
    let ok = verify(&out.join("report.json"), &[]);
    assert_eq!(ok.status.code(), Some(0), "{}", stdout(&ok));
    assert!(stdout(&ok).contains("(the file the report names)"));
    let mut t = Tally::default();
    mutate_every_field(&report, &tmp.path().join("mutant.json"), &mut t);
    mutate_the_case(&case, &report, &out, &mut t);
    mutate_the_structure(
        &report,
        &out,
        &mut t,
        "/classes/0/report/outcome/certificate",
    );
    report_tally("safety report", &t);
}

#[test]
fn every_changed_claim_of_an_sos_safety_report_is_rejected() {
    // The paper's polynomial form (the default portfolio's tube wins on the room).
    let tmp = tempfile::tempdir().expect("tmp");
    let case = room10(tmp.path());
    let out = tmp.path().join("out");
    let report = run_case_with(&case, &out, &["--forms", "sos"]);
    assert_eq!(
        report["classes"][0]["report"]["outcome"]["certificate"]["proof"]["form"], "sos",
        "an SOS certificate"
    );
    let mut t = Tally::default();
    mutate_every_field(&report, &tmp.path().join("mutant.json"), &mut t);
    report_tally("SOS safety report", &t);
}

#[test]
fn every_changed_claim_of_a_spec_report_is_rejected() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = tmp.path().join("room-spec.toml");
    std::fs::copy(root().join("examples/room-spec.toml"), &case).expect("copy");
    let out = tmp.path().join("out");
    let report = run_case(&case, &out);
    let mut t = Tally::default();
    mutate_every_field(&report, &tmp.path().join("mutant.json"), &mut t);
    mutate_the_structure(
        &report,
        &out,
        &mut t,
        "/spec/partition_sets/0/classes/0/report/outcome/certificate",
    );
    report_tally("spec report", &t);
}

/// A case naming a file by a relative path, run from its folder, verified from elsewhere:
/// the coupling file resolves against the case file's folder.
#[test]
fn verify_works_from_any_directory() {
    let tmp = tempfile::tempdir().expect("tmp");
    let work = tmp.path().join("work");
    std::fs::create_dir_all(&work).expect("mkdir");
    let text = std::fs::read_to_string(root().join("examples/room-monolithic.toml"))
        .expect("example")
        .replace("count = 1000", "count = 10")
        .replace("room-A.txt", "A.txt");
    let mut entries = String::new();
    for i in 0..10 {
        entries += &format!("{i} {i} 0.9299999999999999\n");
        entries += &format!("{i} {} 0.005\n", (i + 9) % 10);
        entries += &format!("{i} {} 0.005\n", (i + 1) % 10);
    }
    std::fs::write(work.join("A.txt"), entries).expect("write");
    std::fs::write(work.join("case.toml"), text).expect("write");
    let o = smallgain_in(
        &work,
        &[
            "run",
            "case.toml",
            "--in-process",
            "--method",
            "fixed",
            "--out",
            "out",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let report = work.join("out").join("report.json");
    let f = report.to_string_lossy().into_owned();
    let elsewhere = tempfile::tempdir().expect("tmp");
    let v = smallgain_in(elsewhere.path(), &["verify", &f]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    assert!(
        stdout(&v).contains("(the file the report names)"),
        "{}",
        stdout(&v)
    );
    // The case file gone: its embedded copy (asked for) still finds A.txt beside where it was.
    std::fs::remove_file(work.join("case.toml")).expect("rm");
    let v = smallgain_in(elsewhere.path(), &["verify", &f, "--embedded-case"]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    assert!(stdout(&v).contains("EMBEDDED COPY"), "{}", stdout(&v));
}

/// The JSON pointers of every certificate object of a report (safety classes and spec
/// partition sets).
fn certificate_pointers(v: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let classes = |at: &str, out: &mut Vec<String>| {
        let n = v.pointer(at).and_then(Value::as_array).map_or(0, Vec::len);
        for k in 0..n {
            let p = format!("{at}/{k}/report/outcome/certificate");
            if v.pointer(&p).is_some_and(Value::is_object) {
                out.push(p);
            }
        }
    };
    classes("/classes", &mut out);
    let sets = v
        .pointer("/spec/partition_sets")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    for k in 0..sets {
        classes(&format!("/spec/partition_sets/{k}/classes"), &mut out);
    }
    out
}

/// The JSON pointers of every array of two or more distinct entries outside the non-claims
/// (names, state lists, words, transitions, ...): the lists a permutation changes.
fn named_lists(v: &Value, pointer: &str, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                named_lists(x, &format!("{pointer}/{k}"), &p, out);
            }
        }
        Value::Array(a) => {
            let distinct = a.iter().any(|x| x != &a[0]);
            if a.len() >= 2 && distinct && !is_non_claim(&format!("{path}[]")) {
                out.push(pointer.to_string());
            }
            for (i, x) in a.iter().enumerate() {
                named_lists(x, &format!("{pointer}/{i}"), &format!("{path}[]"), out);
            }
        }
        _ => {}
    }
}

/// Whether `b` differs from `a` in a claim (a leaf outside the non-claims changed, appeared
/// or disappeared).
fn changes_a_claim(a: &Value, b: &Value) -> bool {
    let (mut la, mut lb) = (Vec::new(), Vec::new());
    all_leaves(a, &mut la);
    all_leaves(b, &mut lb);
    let ma: std::collections::BTreeMap<_, _> = la.into_iter().collect();
    let mb: std::collections::BTreeMap<_, _> = lb.into_iter().collect();
    let differs = |p: &String| a.pointer(p) != b.pointer(p);
    ma.iter()
        .chain(mb.iter())
        .any(|(p, path)| differs(p) && !is_non_claim(path))
}

/// One coherent multi-field mutation of `v`, chosen by `pick` (seeded), with a description;
/// `donor` is a certificate of another form. `must_reject`: it adds a field of another form
/// (rejected whatever the field, claims or not).
fn coherent_mutant(
    v: &Value,
    donor: &Value,
    pick: &mut dyn FnMut(usize) -> usize,
) -> (String, Value, bool) {
    let certs = certificate_pointers(v);
    let mut m = v.clone();
    let cert_fields = |c: &str| -> Vec<String> {
        v.pointer(c)
            .and_then(Value::as_object)
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default()
    };
    match pick(4) {
        // Swap a set of certificate fields between two certificates (classes, partition sets).
        0 if certs.len() >= 2 => {
            let a = &certs[pick(certs.len())];
            let b = &certs[pick(certs.len())];
            let fields = cert_fields(a);
            let chosen: Vec<&String> = fields.iter().filter(|_| pick(3) == 0).collect();
            for f in &chosen {
                let (x, y) = (
                    v.pointer(a).and_then(|c| c.get(*f)),
                    v.pointer(b).and_then(|c| c.get(*f)),
                );
                if let (Some(x), Some(y)) = (x.cloned(), y.cloned()) {
                    m.pointer_mut(a).expect("a")[f.as_str()] = y;
                    m.pointer_mut(b).expect("b")[f.as_str()] = x;
                }
            }
            (format!("swap {chosen:?} between {a} and {b}"), m, false)
        }
        // Fields of another form's certificate written into one (several at once).
        1 => {
            let a = &format!("{}/proof", certs[pick(certs.len())]);
            let donor = &donor["proof"];
            let fields: Vec<String> = donor
                .as_object()
                .map(|o| o.keys().filter(|k| *k != "form").cloned().collect())
                .unwrap_or_default();
            let mut chosen = Vec::new();
            for f in &fields {
                if pick(3) == 0 && m.pointer(a).and_then(|c| c.get(f)) != donor.get(f) {
                    m.pointer_mut(a).expect("a")[f.as_str()] = donor[f.as_str()].clone();
                    chosen.push(f.clone());
                }
            }
            (
                format!("{chosen:?} of a {} certificate into {a}", donor["form"]),
                m,
                false,
            )
        }
        // A field only another form has, added.
        2 => {
            let a = &format!("{}/proof", certs[pick(certs.len())]);
            let donor = &donor["proof"];
            let foreign: Vec<&str> = ["tube", "sdp", "cegis", "centring"]
                .into_iter()
                .filter(|f| {
                    let here = v.pointer(a).and_then(|c| c.get(*f));
                    let there = donor.get(*f);
                    let empty = |x: Option<&Value>| {
                        x.is_none_or(|x| x.is_null() || x == &Value::Array(vec![]))
                    };
                    empty(here) && !empty(there)
                })
                .collect();
            if foreign.is_empty() {
                return (String::new(), m, false);
            }
            let f = foreign[pick(foreign.len())];
            m.pointer_mut(a).expect("a")[f] = donor[f].clone();
            (
                format!("{f} of a {} certificate added to {a}", donor["form"]),
                m,
                true,
            )
        }
        // A named list permuted (reversed or rotated).
        _ => {
            let mut lists = Vec::new();
            named_lists(v, "", "", &mut lists);
            if lists.is_empty() {
                return (String::new(), m, false);
            }
            let p = &lists[pick(lists.len())];
            let how = pick(2);
            if let Some(a) = m.pointer_mut(p).and_then(Value::as_array_mut) {
                if how == 0 {
                    a.reverse();
                } else {
                    a.rotate_left(1);
                }
            }
            (
                format!("{p} {}", if how == 0 { "reversed" } else { "rotated" }),
                m,
                false,
            )
        }
    }
}

/// Coherent multi-field forgeries of real reports (certificate fields swapped between
/// classes and between partition sets, fields of another form written in or added, named
/// lists permuted), chosen by a seeded proptest runner within `SMALLGAIN_FUZZ_SECONDS`
/// (default 10) per report, at least 8 mutants each: every mutant that changes a claim, and every one that adds a
/// field of another form, is refused. Zero false accepts.
#[test]
fn coherent_multi_field_forgeries_are_rejected() {
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let tmp = tempfile::tempdir().expect("tmp");
    let rooms = tmp.path().join("rooms3.toml");
    std::fs::write(&rooms, rooms_text(3)).expect("write");
    let room = room10(tmp.path());
    let spec = tmp.path().join("room-spec.toml");
    std::fs::copy(root().join("examples/room-spec.toml"), &spec).expect("copy");
    let hetero = run_case_with(&rooms, &tmp.path().join("hetero"), &["--classes", "exact"]);
    let sos = run_case_with(&room, &tmp.path().join("sos"), &["--forms", "sos"]);
    let spec_report = run_case(&spec, &tmp.path().join("spec"));
    let first = |v: &Value| {
        let p = certificate_pointers(v)[0].clone();
        v.pointer(&p).expect("certificate").clone()
    };
    let (sos_cert, tube_cert) = (first(&sos), first(&hetero));
    assert_eq!(sos_cert["proof"]["form"], "sos");
    let seconds: f64 = std::env::var("SMALLGAIN_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[26u8; 32]),
    );
    let mut t = Tally::default();
    for (name, report, donor) in [
        ("heterogeneous rooms", &hetero, &sos_cert),
        ("SOS room", &sos, &tube_cert),
        ("spec", &spec_report, &sos_cert),
    ] {
        let scratch = tmp.path().join(format!("{}.json", name.replace(' ', "-")));
        let start = std::time::Instant::now();
        let mut tried = 0;
        while start.elapsed().as_secs_f64() < seconds || tried < 8 {
            let choices = proptest::collection::vec(0usize..1_000_000, 64)
                .new_tree(&mut runner)
                .expect("choices")
                .current();
            let mut it = choices.into_iter();
            let mut pick = |n: usize| it.next().unwrap_or(0) % n.max(1);
            let (what, m, must_reject) = coherent_mutant(report, donor, &mut pick);
            if !must_reject && !changes_a_claim(report, &m) {
                continue;
            }
            tried += 1;
            let o = verify_value(&m, &scratch, &[]);
            expect_refused(&mut t, &format!("{name}: {what}"), &o);
        }
    }
    report_tally("coherent forgeries", &t);
    assert!(t.tried >= 24, "{} mutants", t.tried);
}

/// A mutant that must not verify: exit 4 or 2.
fn expect_refused(t: &mut Tally, what: &str, o: &std::process::Output) {
    t.tried += 1;
    if matches!(o.status.code(), Some(4) | Some(2)) {
        t.rejected += 1;
    } else {
        t.false_accepts
            .push(format!("{what}: exit {:?}\n{}", o.status.code(), stdout(o)));
    }
}
