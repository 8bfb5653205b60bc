//! `smallgain simulate` and `run --plots --latex` end to end: the empirical probability of the
//! closed loop against the certified bound, the plots, report.md, tables.tex.

use crate::common::*;
use crate::report_schema::{assert_round_trip, assert_round_trip_all};
use std::path::Path;

const ROOM: &str = include_str!("../examples/room.toml");

/// `smallgain run CASE --out DIR EXTRA…`.
fn run_into(dir: &Path, case: Option<&str>, extra: &[&str]) -> std::process::Output {
    let out = dir.to_string_lossy().into_owned();
    let mut a = vec!["run"];
    if let Some(c) = case {
        a.push(c);
    }
    a.extend_from_slice(&["--out", &out]);
    a.extend_from_slice(extra);
    smallgain(&a)
}

fn simulate(dir: &Path, runs: &str, seed: &str) -> std::process::Output {
    let report = dir.join("report.json").to_string_lossy().into_owned();
    smallgain(&["simulate", &report, "--runs", runs, "--seed", seed])
}

fn json(p: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).expect("JSON")
}

/// Decodes a PNG completely; returns (width, height, distinct colours seen).
fn decode_png(p: &Path) -> (u32, u32, usize) {
    let f = std::fs::File::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut reader = png::Decoder::new(f).read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG image data decodes");
    let px = info.color_type.samples();
    let mut colours = std::collections::HashSet::new();
    for c in buf[..info.buffer_size()].chunks(px) {
        colours.insert(c.to_vec());
        if colours.len() > 50 {
            break;
        }
    }
    (info.width, info.height, colours.len())
}

/// The empirical probability must not contradict the certified bound: with `runs` runs the
/// 95 % interval's upper end is at least the bound, and (these examples are far from their
/// bounds) the point estimate is at least the bound too.
fn assert_consistent(sim: &serde_json::Value) {
    let certified = sim["certified_lower_bound"].as_f64().expect("certified");
    let empirical = sim["empirical"].as_f64().expect("empirical");
    let hi = sim["ci95"][1].as_f64().expect("ci");
    let lo = sim["ci95"][0].as_f64().expect("ci");
    assert!(lo <= empirical && empirical <= hi, "{sim}");
    assert!(
        empirical >= certified,
        "empirical {empirical} < certified {certified}"
    );
    assert!(hi >= certified);
    assert_eq!(sim["soundness_alarm"], false);
}

/// Ten rooms (so the union bound is not trivial): certified ≥ 0.7, empirical at least that.
#[test]
fn room_empirical_probability_is_at_least_the_certified_bound() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = write_case(
        &tmp,
        "room10.toml",
        &ROOM.replace("count = 1000", "count = 10"),
    );
    let dir = tmp.path().join("out");
    // In-process: no worker statistics, so the throughput plot is skipped with a note.
    let o = run_into(&dir, Some(&case), &["--plots", "--latex", "--in-process"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert_round_trip(&dir.join("report.json"));
    let report = json(&dir.join("report.json"));
    let certified = report["lower_bound"].as_f64().expect("lower bound");
    assert!(certified > 0.7, "ten rooms: union bound {certified}");
    assert_eq!(report["class_of"].as_array().map(Vec::len), Some(10));
    assert!(report["case_source"]
        .as_str()
        .expect("case_source")
        .contains("count = 10"));
    // run --plots --latex wrote the evidence next to the report.
    for f in [
        "trajectories.svg",
        "trajectories.png",
        "bound.svg",
        "bound.png",
        "report.md",
        "tables.tex",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("![trajectories](trajectories.png)"), "{md}");
    assert!(
        md.contains("no `workers` section"),
        "throughput skipped with a note: {md}"
    );
    let tex = std::fs::read_to_string(dir.join("tables.tex")).expect("tables.tex");
    assert!(
        tex.contains("\\begin{tabular}") && tex.contains("full precision"),
        "{tex}"
    );
    // The report stays verifiable (verify reads the embedded case source).
    let v = smallgain(&["verify", &dir.join("report.json").to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));

    let o = simulate(&dir, "2000", "5");
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("Clopper-Pearson"), "{}", stdout(&o));
    let sim = json(&dir.join("simulation.json"));
    assert_eq!(sim["runs"], 2000);
    assert_eq!(sim["subsystems"], 10);
    assert_consistent(&sim);
    // Bound versus horizon: recomputed for T = 1..10, decreasing, ending at the report's bound.
    let by = sim["by_horizon"].as_array().expect("by_horizon");
    assert_eq!(by.len(), 10);
    let last = by[9]["certified"].as_f64().expect("certified");
    assert!((last - certified).abs() < 1e-12, "{last} vs {certified}");
    for w in by.windows(2) {
        assert!(w[1]["certified"].as_f64() <= w[0]["certified"].as_f64());
    }
    // Every observed state x(0..=T_d) counts; the curve at T = T_d is the total.
    let first: Vec<u64> = sim["first_violation"]
        .as_array()
        .expect("first_violation")
        .iter()
        .filter_map(serde_json::Value::as_u64)
        .collect();
    assert_eq!(first.len(), 11);
    assert_eq!(
        sim["satisfied"].as_u64(),
        Some(2000 - first.iter().sum::<u64>())
    );
    assert_eq!(by[9]["empirical"], sim["empirical"], "{sim}");
    // Same seed, same result.
    let first = sim["first_violation"].clone();
    let o = simulate(&dir, "2000", "5");
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(json(&dir.join("simulation.json"))["first_violation"], first);
    // The PNGs are valid images with content.
    for f in ["trajectories.png", "bound.png"] {
        let (w, h, colours) = decode_png(&dir.join(f));
        assert_eq!((w, h), (1000, 560), "{f}");
        assert!(colours > 5, "{f}: only {colours} colours");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(
        md.contains("## Simulation") && md.contains("Clopper"),
        "{md}"
    );
}

/// The 100-oscillator Kuramoto network (paper controller, `fixed`): certified ≥ 0.9.
#[test]
fn kuramoto_empirical_probability_is_at_least_the_certified_bound() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().join("out");
    let o = run_into(&dir, Some("examples/kuramoto.toml"), &["--method", "fixed"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert_round_trip(&dir.join("report.json"));
    let o = simulate(&dir, "2000", "1");
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let sim = json(&dir.join("simulation.json"));
    assert!(
        sim["certified_lower_bound"].as_f64().expect("bound") > 0.9,
        "{sim}"
    );
    assert_eq!(sim["subsystems"], 100);
    assert_consistent(&sim);
    assert!(
        sim["method"].to_string().contains("uncertain parameters"),
        "{sim}"
    );
}

/// A spec report (LTLf): the network under the hybrid (switching) controller, every
/// initial label against its Corollary 5.8 bound.
#[test]
fn kuramoto_spec_empirical_probability_is_at_least_the_certified_bound() {
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path().join("out");
    let o = run_into(&dir, Some("examples/kuramoto-spec.toml"), &["--in-process"]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert_round_trip(&dir.join("report.json"));
    let o = simulate(&dir, "500", "1");
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert!(!stdout(&o).contains("SOUNDNESS ALARM"), "{}", stdout(&o));
    let sim = json(&dir.join("simulation.json"));
    assert_eq!(sim["schema"], "smallgain-spec-simulation/0", "{sim}");
    assert_eq!(sim["subsystems"], 100);
    assert_eq!(sim["horizon"], 7);
    assert_eq!(sim["soundness_alarm"], false, "{sim}");
    let labels = sim["labels"].as_array().expect("labels");
    let names: Vec<&str> = labels.iter().filter_map(|l| l["label"].as_str()).collect();
    assert_eq!(names, ["p1", "p4"], "{sim}");
    for l in labels {
        assert_eq!(l["runs"], 500);
        let certified = l["certified_lower_bound"].as_f64().expect("bound");
        assert!(certified > 0.9, "{l}");
        let empirical = l["empirical"].as_f64().expect("empirical");
        assert!(empirical >= certified, "{l}");
        let (lo, hi) = (
            l["ci95"][0].as_f64().unwrap(),
            l["ci95"][1].as_f64().unwrap(),
        );
        assert!(lo <= empirical && empirical <= hi, "{l}");
        // M = 7 letters L(x(0..=6)): one entry per observed state, every one counted.
        let first: Vec<u64> = l["first_violation"]
            .as_array()
            .expect("first_violation")
            .iter()
            .filter_map(serde_json::Value::as_u64)
            .collect();
        assert_eq!(first.len(), 7, "{l}");
        assert_eq!(
            l["satisfied"].as_u64(),
            Some(500 - first.iter().sum::<u64>())
        );
    }
}

/// A report whose certified bound the closed loop contradicts raises the alarm (exit 4):
/// the case source is tampered to twenty times the noise, the bound left as it was.
#[test]
fn a_contradicted_bound_raises_the_soundness_alarm() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = write_case(
        &tmp,
        "room10.toml",
        &ROOM.replace("count = 1000", "count = 10"),
    );
    let dir = tmp.path().join("out");
    let o = run_into(&dir, Some(&case), &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = dir.join("report.json");
    // With worker processes: the report has a `workers` section.
    assert_round_trip(&file);
    let mut r = json(&file);
    let src = r["case_source"]
        .as_str()
        .expect("source")
        .replace("0.1*s", "2*s");
    r["case_source"] = serde_json::Value::String(src);
    std::fs::write(&file, serde_json::to_string(&r).expect("json")).expect("write");
    // The class key covers the noise: the tampered report names the key recomputed from its
    // (tampered) case, so the check that remains is the Monte Carlo one.
    let o = simulate(&dir, "500", "2");
    let err = stderr(&o);
    let key = err
        .split("expected ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .expect("the recomputed key in the error");
    r["classes"][0]["key"] = serde_json::Value::String(key.to_string());
    std::fs::write(&file, serde_json::to_string(&r).expect("json")).expect("write");
    let o = simulate(&dir, "500", "2");
    assert_eq!(o.status.code(), Some(4), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("SOUNDNESS ALARM"), "{}", stdout(&o));
    assert_eq!(json(&dir.join("simulation.json"))["soundness_alarm"], true);
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("SOUNDNESS ALARM"));
}

#[test]
fn bad_input_is_a_clear_error() {
    let o = smallgain(&["simulate", "no/such/report.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no/such/report.json"), "{}", stderr(&o));
    let tmp = tempfile::tempdir().expect("tmp");
    let p = write_case(&tmp, "report.json", "{\"schema\": \"other\"}");
    let o = smallgain(&["simulate", &p]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("field `schema`"), "{}", stderr(&o));
    let o = smallgain(&["simulate", &p, "--runs", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--runs"), "{}", stderr(&o));
}

/// The typed schema covers the full-size reports: the room (1000 subsystems, every scaling
/// listed, worker statistics), the room spec (inline DFA) and an infeasible case (no
/// certificate, the composition not formed).
#[test]
fn the_typed_schema_round_trips_the_example_reports() {
    let tmp = tempfile::tempdir().expect("tmp");
    for (name, case) in [
        ("room", "examples/room.toml"),
        ("room-spec", "examples/room-spec.toml"),
        ("infeasible", "examples/infeasible.toml"),
    ] {
        let dir = tmp.path().join(name);
        let o = run_into(&dir, Some(case), &["--workers", "2"]);
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{name}: {}\n{}",
            stdout(&o),
            stderr(&o)
        );
        assert_round_trip(&dir.join("report.json"));
    }
}

/// A report whose structure was tampered with (a field of the wrong type, a missing field) is
/// unreadable: `verify` and `simulate` exit 2 with an error naming the place, no panic.
#[test]
fn a_malformed_report_is_an_input_error() {
    let tmp = tempfile::tempdir().expect("tmp");
    let case = write_case(
        &tmp,
        "room10.toml",
        &ROOM.replace("count = 1000", "count = 10"),
    );
    let dir = tmp.path().join("out");
    let o = run_into(&dir, Some(&case), &["--in-process"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let good = json(&dir.join("report.json"));
    let mut wrong_type = good.clone();
    wrong_type["classes"][0]["members"] = "ten".into();
    let mut missing = good.clone();
    if let Some(b) = missing["bound"].as_object_mut() {
        b.remove("upper_bound");
    }
    let mut bad_outcome = good.clone();
    bad_outcome["classes"][0]["report"]["outcome"]["status"] = "proved".into();
    for (what, t) in [
        ("wrong type", wrong_type),
        ("missing field", missing),
        ("unknown outcome", bad_outcome),
    ] {
        let f = tmp.path().join("tampered.json");
        std::fs::write(&f, serde_json::to_string_pretty(&t).expect("json")).expect("write");
        let f = f.to_string_lossy().into_owned();
        for cmd in ["verify", "simulate"] {
            let o = smallgain(&[cmd, &f]);
            assert_eq!(o.status.code(), Some(2), "{what}, {cmd}: {}", stderr(&o));
            assert!(
                stderr(&o).contains("not a valid safety report") && stderr(&o).contains("line"),
                "{what}, {cmd}: {}",
                stderr(&o)
            );
        }
    }
}

/// Every `report.json` under `$SMALLGAIN_REPORTS` round-trips through the typed schema (for
/// checking a set of reports made by hand, e.g. `tests/same-reports.sh`'s output).
#[test]
#[ignore = "needs SMALLGAIN_REPORTS=DIR"]
fn the_typed_schema_round_trips_every_report_in_a_directory() {
    let dir = std::env::var("SMALLGAIN_REPORTS").expect("SMALLGAIN_REPORTS=DIR");
    let n = assert_round_trip_all(Path::new(&dir));
    assert!(n > 0, "no report.json under {dir}");
    eprintln!("{n} report(s) round-trip");
}
