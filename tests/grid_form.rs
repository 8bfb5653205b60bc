//! The grid form end to end (issue 29): `examples/room-noise05.toml` (10 rooms, noise 0.5, band
//! [18, 22]) with the controller the default portfolio's search finds for it, certified by the
//! grid form alone; the printed network bound is within 1.5× of the Monte Carlo estimate
//! (docs/grid-form.md), `verify` re-proves the report, and a lowered cell value — in
//! report.json or in a cache entry — is rejected.

use crate::common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The controller the default portfolio found for `room-noise05.toml` (its `sos` search).
const SEARCHED: &str = "-0.2354893893034849*T + 5.236928491286365";

/// `room-noise05.toml` with [`SEARCHED`] as its fixed controller.
fn case(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("examples/room-noise05.toml")).expect("case");
    let (from, to) = (
        "controller = { u = \"-0.012*T + 0.8\" }",
        format!("controller = {{ u = \"{SEARCHED}\" }}"),
    );
    assert!(text.contains(from), "fixture changed");
    let text = text.replace(from, &to);
    let p = dir.join("room-noise05-searched.toml");
    std::fs::write(&p, text).expect("write");
    p
}

fn run(case: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let (c, o) = (
        case.to_string_lossy().into_owned(),
        out.to_string_lossy().into_owned(),
    );
    let mut args = vec![
        "run", &c, "--method", "fixed", "--forms", "grid", "--out", &o,
    ];
    args.extend_from_slice(extra);
    smallgain(&args)
}

/// The table's step 3 and the index of its largest value below 1 (a free cell near `X0`).
fn free_cell(r: &Value) -> (f64, usize) {
    let row = r
        .pointer("/classes/0/report/outcome/certificate/proof/log10_b/3")
        .and_then(Value::as_array)
        .expect("a table");
    let (i, v) = row
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .enumerate()
        .filter(|(_, v)| *v < 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a free cell");
    (v, i)
}

#[test]
fn the_grid_form_bounds_the_noisy_rooms_within_1_5_of_monte_carlo_and_a_lowered_cell_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let case = case(dir.path());
    let out = dir.path().join("out");
    let o = run(&case, &out, &["--in-process"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("form:         grid"), "{}", stdout(&o));
    let r = report(&out);
    let cert = &r["classes"][0]["report"]["outcome"]["certificate"];
    assert_eq!(cert["proof"]["form"], "grid");
    assert_eq!(cert["bound"]["case"], "grid");
    // Monte Carlo with this controller (10⁶ runs): 0.014334, 95% CI [0.014102, 0.014569].
    // A true bound is above the interval's lower end; the issue asks for ≤ 1.5 × the estimate.
    let bound = r["bound"]["upper_bound"].as_f64().expect("bound");
    assert!((0.014102..=1.5 * 0.014334).contains(&bound), "{bound}");
    let report_file = out.join("report.json");
    let size = std::fs::metadata(&report_file).expect("report").len();
    // One class's table: about 1 000 refined cells × 11 steps, full-precision numbers.
    assert!(size < 1_000_000, "report.json of {size} bytes");
    let v = smallgain(&["verify", &report_file.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}{}", stdout(&v), stderr(&v));

    // A lowered cell value (log10 B down by 0.01) fails the Bellman inequality.
    let (value, i) = free_cell(&r);
    let mut forged = r.clone();
    forged["classes"][0]["report"]["outcome"]["certificate"]["proof"]["log10_b"][3][i] =
        serde_json::json!(value - 0.01);
    let file = dir.path().join("forged.json");
    std::fs::write(&file, serde_json::to_string(&forged).expect("json")).expect("write");
    let v = smallgain(&["verify", &file.to_string_lossy()]);
    let said = format!("{}{}", stdout(&v), stderr(&v));
    assert_ne!(v.status.code(), Some(0), "{said}");
    assert!(
        said.contains(&format!("certificate.log10_b[3][{i}]")) && said.contains("Bellman"),
        "{said}"
    );
    // A lowered stated bound is refused too.
    let mut low = r.clone();
    let proof = &mut low["classes"][0]["report"]["outcome"]["certificate"]["proof"];
    proof["bound"] = serde_json::json!(proof["bound"].as_f64().expect("bound") * 0.5);
    std::fs::write(&file, serde_json::to_string(&low).expect("json")).expect("write");
    let v = smallgain(&["verify", &file.to_string_lossy()]);
    assert_ne!(v.status.code(), Some(0), "{}", stdout(&v));

    // The same lowered cell in a cache entry: re-proved on receipt, rejected, solved again.
    let cache = dir.path().join("cache");
    let c = cache.to_string_lossy().into_owned();
    let o = run(
        &case,
        &dir.path().join("fill"),
        &["--in-process", "--cache", &c],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let entries: Vec<PathBuf> = std::fs::read_dir(&cache)
        .expect("cache")
        .flatten()
        .map(|e| e.path())
        .collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
    let mut bytes = std::fs::read(&entries[0]).expect("entry");
    let needle = value.to_le_bytes();
    let at: Vec<usize> = (0..bytes.len().saturating_sub(7))
        .filter(|&k| bytes[k..k + 8] == needle)
        .collect();
    assert_eq!(at.len(), 1, "the cell's value once in the entry");
    bytes[at[0]..at[0] + 8].copy_from_slice(&(value - 0.01).to_le_bytes());
    std::fs::write(&entries[0], bytes).expect("patched");
    let again = dir.path().join("again");
    let o = run(&case, &again, &["--in-process", "--cache", &c]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r2 = report(&again);
    let rejected = r2["execution"]["rejected"].as_array().expect("rejected");
    assert_eq!(rejected.len(), 1, "{}", stderr(&o));
    assert_eq!(rejected[0]["source"], "cache");
    let why = rejected[0]["reason"].as_str().expect("reason");
    assert!(why.contains("Bellman inequality"), "{why}");
    assert_eq!(r2["bound"]["upper_bound"], r["bound"]["upper_bound"]);
}
