//! Coherent forgeries of real reports that `smallgain verify` must refuse (issue 26): fields
//! of another certificate form (also refused by `simulate` and `export`), network bounds a
//! little better than proved in every report type (the comparison is exact, no tolerance), the
//! stored decimals on the proved side, failed jobs that keep their certificates (one rule for
//! safety and spec reports), and reports over the caps (file size, text length) with errors
//! that quote only an excerpt.

use crate::common::*;
use serde_json::Value;
use smallgain_spec::upward::{decimal_below, sub_down};
use std::path::{Path, PathBuf};

/// `run CASE --in-process --out DIR EXTRA…`: the report (the run may exit 0 or, for a trivial
/// bound, another code; the report must be written).
fn run_report(case: &Path, out: &Path, extra: &[&str]) -> Value {
    let c = case.to_string_lossy().into_owned();
    let d = out.to_string_lossy().into_owned();
    let mut args = vec!["run", &c, "--in-process", "--out", &d];
    args.extend_from_slice(extra);
    let o = smallgain(&args);
    let text = std::fs::read_to_string(out.join("report.json"))
        .unwrap_or_else(|_| panic!("no report: {}\n{}", stdout(&o), stderr(&o)));
    serde_json::from_str(&text).expect("JSON")
}

/// Writes `v` to `file` and runs `smallgain ARGS…` with the file's path in place of `{}`.
fn on_value(v: &Value, file: &Path, args: &[&str]) -> std::process::Output {
    std::fs::write(file, serde_json::to_string_pretty(v).expect("json")).expect("write");
    let f = file.to_string_lossy().into_owned();
    let a: Vec<&str> = args
        .iter()
        .map(|a| if *a == "{}" { f.as_str() } else { a })
        .collect();
    smallgain(&a)
}

fn verify_value(v: &Value, file: &Path) -> std::process::Output {
    on_value(v, file, &["verify", "{}"])
}

fn both(o: &std::process::Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}

/// A case from an example with textual replacements, written to `dir/name`.
fn case_from(dir: &Path, example: &str, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("examples").join(example)).expect("example");
    for (a, b) in edits {
        assert!(text.contains(a), "{example}: fixture changed ({a})");
        text = text.replace(a, b);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

fn room10(dir: &Path) -> PathBuf {
    case_from(
        dir,
        "room.toml",
        "room10.toml",
        &[
            ("count = 1000", "count = 10"),
            ("barrier_degree = 4", "barrier_degree = 2"),
        ],
    )
}

fn certificate_mut<'a>(v: &'a mut Value, at: &str) -> &'a mut serde_json::Map<String, Value> {
    v.pointer_mut(at)
        .and_then(Value::as_object_mut)
        .expect("certificate")
}

#[test]
fn fields_of_another_form_are_refused_by_the_form_types_in_verify_simulate_and_export() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = room10(tmp.path());
    let tube = run_report(&case, &tmp.path().join("tube"), &["--forms", "tube"]);
    let sos = run_report(&case, &tmp.path().join("sos"), &["--forms", "sos"]);
    let at = "/classes/0/report/outcome/certificate";
    assert_eq!(tube.pointer(at).expect("cert")["proof"]["form"], "tube");
    assert_eq!(sos.pointer(at).expect("cert")["proof"]["form"], "sos");
    let scratch = tmp.path().join("tube").join("forged.json");
    let sos_scratch = tmp.path().join("sos").join("forged.json");
    let sos_cert = sos.pointer(at).expect("cert")["proof"].clone();
    let tube_cert = tube.pointer(at).expect("cert")["proof"].clone();
    // (report, field, value taken from the other form's certificate, the path named)
    let forgeries: Vec<(&Value, &Path, &str, Value)> = vec![
        (&sos, &sos_scratch, "tube", tube_cert["tube"].clone()),
        (&tube, &scratch, "sdp", sos_cert["sdp"].clone()),
        (&tube, &scratch, "solver", sos_cert["solver"].clone()),
        (
            &tube,
            &scratch,
            "barrier_text",
            sos_cert["barrier_text"].clone(),
        ),
        (&tube, &scratch, "eta", sos_cert["eta"].clone()),
        (&tube, &scratch, "sum_form", sos_cert["sum_form"].clone()),
        (&tube, &scratch, "alpha", Value::from(0.25)),
    ];
    // Into the form's own fields (`proof`) and beside them (the shared part): both types deny
    // unknown fields, so another form's field is an error by construction.
    let proof_at = format!("{at}/proof");
    let forgeries = forgeries.into_iter().flat_map(|(r, f, field, value)| {
        [
            (r, f, field, value.clone(), proof_at.as_str()),
            (r, f, field, value, at),
        ]
    });
    for (report, file, field, value, into) in forgeries {
        let mut v = report.clone();
        certificate_mut(&mut v, into).insert(field.into(), value);
        let o = verify_value(&v, file);
        let path = format!("unknown field `{field}`");
        assert!(
            o.status.code() == Some(2) && both(&o).contains(&path),
            "{field}: exit {:?}\n{}",
            o.status.code(),
            both(&o)
        );
        for args in [
            ["simulate", "{}", "--runs", "10"].as_slice(),
            ["export", "{}", "--to", "json"].as_slice(),
        ] {
            let o = on_value(&v, file, args);
            assert!(
                o.status.code() == Some(2) && both(&o).contains(&path),
                "{} {field}: exit {:?}\n{}",
                args[0],
                o.status.code(),
                both(&o)
            );
        }
    }
}

/// The bound fields of a report: (JSON pointers of lower bounds, of upper bounds).
fn bound_fields(v: &Value) -> (Vec<String>, Vec<String>) {
    let mut lower = vec!["/lower_bound".to_string(), "/bound/lower_bound".to_string()];
    let mut upper = vec!["/bound/upper_bound".to_string()];
    let n = |p: &str| v.pointer(p).and_then(Value::as_array).map_or(0, Vec::len);
    if v.get("spec").is_some() {
        lower.push("/spec/lower_bound".into());
        for i in 0..n("/spec/initial_labels") {
            lower.push(format!("/spec/initial_labels/{i}/lower_bound"));
            upper.push(format!("/spec/initial_labels/{i}/upper_bound_dp"));
            if v["spec"]["initial_labels"][i]["upper_bound_enumerated"].is_number() {
                upper.push(format!("/spec/initial_labels/{i}/upper_bound_enumerated"));
            }
        }
        for i in 0..n("/spec/elements") {
            upper.push(format!("/spec/elements/{i}/bound"));
        }
    } else {
        for i in 0..n("/elements") {
            upper.push(format!("/elements/{i}/upper_bound"));
        }
    }
    (lower, upper)
}

fn number(v: &Value, p: &str) -> f64 {
    v.pointer(p).and_then(Value::as_f64).expect("number")
}

/// Every bound field of `v` moved coherently: lower bounds by `lo`, upper bounds by `up`.
fn moved(v: &Value, lo: &dyn Fn(f64) -> f64, up: &dyn Fn(f64) -> f64) -> Value {
    let (lower, upper) = bound_fields(v);
    let mut m = v.clone();
    for p in &lower {
        *m.pointer_mut(p).expect("field") = Value::from(lo(number(v, p)));
    }
    for p in &upper {
        *m.pointer_mut(p).expect("field") = Value::from(up(number(v, p)));
    }
    m
}

/// One report type: the honest report verifies, prints its bounds in scientific notation or
/// rounded on the proved side, stores decimals on the proved side, and every coherent
/// forgery of its bounds a little better than proved is refused.
fn bounds_are_exact(name: &str, report: &Value, scratch: &Path) {
    let o = verify_value(report, scratch);
    assert_eq!(o.status.code(), Some(0), "{name}: honest\n{}", both(&o));
    let out = stdout(&o);
    for line in out.lines().filter(|l| l.contains("P(violation) <=")) {
        assert!(!line.contains("0.000000"), "{name}: {line}");
    }
    for line in out.lines().filter(|l| l.contains("P(satisfy) >=")) {
        assert!(!line.contains(">= 1.000000"), "{name}: {line}");
    }
    // A safety report's lower bound is `1 − upper` rounded down, stored as the float whose
    // shortest decimal (what the file holds) is at most that value.
    if report.get("spec").is_none() {
        let proved = sub_down(1.0, number(report, "/bound/upper_bound"));
        for p in ["/lower_bound", "/bound/lower_bound"] {
            let x = number(report, p);
            assert_eq!(
                x,
                decimal_below(proved),
                "{name}: {p} = {x} prints above the proved {proved}"
            );
        }
    }
    let forgeries: [(&str, Value); 5] = [
        ("P(satisfy) >= 1", moved(report, &|_| 1.0, &|_| 0.0)),
        (
            "P(satisfy) >= 1 + 9e-13",
            moved(report, &|_| 1.0 + 9e-13, &|_| 0.0),
        ),
        (
            "lower bounds + 9e-13 relative",
            moved(report, &|x| (x * (1.0 + 9e-13)).max(9e-13), &|x| x),
        ),
        (
            "upper bounds one float lower",
            moved(report, &|x| x, &|x| if x > 0.0 { x.next_down() } else { x }),
        ),
        (
            "upper bounds 1e-13 relative lower, lower bounds one float higher",
            moved(report, &|x| x.next_up(), &|x| x * (1.0 - 1e-13)),
        ),
    ];
    for (what, v) in forgeries {
        if v == *report {
            continue;
        }
        let o = verify_value(&v, scratch);
        assert!(
            matches!(o.status.code(), Some(4) | Some(2)),
            "{name}: {what} accepted (exit {:?})\n{}",
            o.status.code(),
            both(&o)
        );
    }
}

#[test]
fn network_bounds_are_compared_exactly_in_every_report_type() {
    let tmp = tempfile::tempdir().expect("tmp");
    let d = tmp.path();
    let room = room10(d);
    let all = case_from(
        d,
        "room.toml",
        "room10-all.toml",
        &[
            ("count = 1000", "count = 10"),
            ("barrier_degree = 4", "barrier_degree = 2"),
            (
                "T = [1, 17] }, quantifier = \"any\"",
                "T = [1, 17] }, quantifier = \"all\"",
            ),
            (
                "T = [23, 50] }, quantifier = \"any\"",
                "T = [23, 50] }, quantifier = \"all\"",
            ),
        ],
    );
    let rooms = d.join("rooms6.toml");
    std::fs::write(&rooms, rooms_text(6)).expect("write");
    let mono_dir = d.join("mono");
    std::fs::create_dir_all(&mono_dir).expect("mkdir");
    let mut entries = String::new();
    for i in 0..10 {
        entries += &format!("{i} {i} 0.9299999999999999\n");
        entries += &format!("{i} {} 0.005\n", (i + 9) % 10);
        entries += &format!("{i} {} 0.005\n", (i + 1) % 10);
    }
    std::fs::write(mono_dir.join("A.txt"), entries).expect("write");
    let mono = case_from(
        &mono_dir,
        "room-monolithic.toml",
        "case.toml",
        &[("count = 1000", "count = 10"), ("room-A.txt", "A.txt")],
    );
    let spec = d.join("room-spec.toml");
    std::fs::copy(root().join("examples/room-spec.toml"), &spec).expect("copy");
    let infeasible = d.join("infeasible.toml");
    std::fs::copy(root().join("examples/infeasible.toml"), &infeasible).expect("copy");
    // The seven report types: the union bound with a tube and with an SOS certificate, the
    // best single subsystem (`all` regions), robust classes, a monolithic system's partition,
    // a specification, and the trivial bound.
    let types: [(&str, &PathBuf, &[&str]); 7] = [
        ("union bound, tube", &room, &[]),
        ("union bound, sos", &room, &["--forms", "sos"]),
        ("best single subsystem", &all, &[]),
        ("robust classes", &rooms, &["--classes", "robust"]),
        ("monolithic", &mono, &["--method", "fixed"]),
        ("spec", &spec, &[]),
        ("trivial bound", &infeasible, &[]),
    ];
    for (k, (name, case, extra)) in types.into_iter().enumerate() {
        let out = d.join(format!("out{k}"));
        let report = run_report(case, &out, extra);
        bounds_are_exact(name, &report, &out.join("forged.json"));
    }
}

#[test]
fn failed_jobs_keep_no_certificate_in_safety_and_spec_reports() {
    let tmp = tempfile::tempdir().expect("tmp");
    let spec = tmp.path().join("room-spec.toml");
    std::fs::copy(root().join("examples/room-spec.toml"), &spec).expect("copy");
    let safety = room10(tmp.path());
    for (case, at) in [
        (&spec, "/spec/partition_sets/0/classes/0"),
        (&safety, "/classes/0"),
    ] {
        let out = tmp.path().join(case.file_stem().expect("stem"));
        let report = run_report(case, &out, &[]);
        let mut v = report.clone();
        v.pointer_mut(at)
            .and_then(Value::as_object_mut)
            .expect("entry")
            .insert(
                "failure".into(),
                "failed after 3 attempt(s): worker 0 exited (signal: 6 (SIGABRT))".into(),
            );
        v["status"] = "incomplete".into();
        let o = verify_value(&v, &out.join("forged.json"));
        assert!(
            o.status.code() == Some(4) && stdout(&o).contains("failed, so no certificate"),
            "{}: exit {:?}\n{}",
            case.display(),
            o.status.code(),
            both(&o)
        );
    }
}

#[test]
fn reports_over_the_caps_are_refused_before_they_are_built_with_short_errors() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = room10(tmp.path());
    let out = tmp.path().join("out");
    let report = run_report(&case, &out, &["--forms", "sos"]);
    let scratch = out.join("forged.json");
    let commands: [&[&str]; 3] = [
        &["verify", "{}"],
        &["simulate", "{}", "--runs", "10"],
        &["export", "{}", "--to", "json"],
    ];
    // A file over the size cap (sparse: nothing is written, and nothing may be read).
    let big = out.join("big.json");
    let f = std::fs::File::create(&big).expect("create");
    f.set_len((64 << 20) + 1).expect("set_len");
    for args in commands {
        let a: Vec<String> = args
            .iter()
            .map(|a| {
                if *a == "{}" {
                    big.display().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = smallgain(&a);
        assert!(
            o.status.code() == Some(2) && stderr(&o).contains("larger than the limit"),
            "{}: exit {:?}\n{}",
            args[0],
            o.status.code(),
            both(&o)
        );
    }
    // A barrier text over the text cap, a long text where a word is expected, a long
    // unparsable barrier within the cap: exit 2, and no output line quotes more than an
    // excerpt of the report.
    let at = "/classes/0/report/outcome/certificate/proof";
    let long = "T*".repeat(600_000) + "T";
    let mut over = report.clone();
    certificate_mut(&mut over, at).insert("barrier_centred_text".into(), long.clone().into());
    let mut word = report.clone();
    word["status"] = "x".repeat(200_000).into();
    let mut garbled = report.clone();
    certificate_mut(&mut garbled, at).insert(
        "barrier_centred_text".into(),
        ("T + ".repeat(50_000) + "?").into(),
    );
    for (what, v, needle, commands) in [
        (
            "oversized barrier",
            &over,
            Some("barrier_centred_text`: a text of"),
            &commands[..],
        ),
        ("long word", &word, None, &commands[..]),
        // (Only `verify` parses the barrier.)
        ("unparsable barrier", &garbled, None, &commands[..1]),
    ] {
        for &args in commands {
            let o = on_value(v, &scratch, args);
            let text = both(&o);
            let longest = text.lines().map(str::len).max().unwrap_or(0);
            assert!(
                o.status.code() == Some(2)
                    && longest < 1000
                    && needle.is_none_or(|n| text.contains(n)),
                "{what}, {}: exit {:?}, longest line {longest}\n{}",
                args[0],
                o.status.code(),
                &text[..text.len().min(2000)]
            );
        }
    }
}
