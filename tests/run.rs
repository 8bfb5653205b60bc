//! `smallgain run` end to end: classes, per-class certificates, the network bound, report.json.

mod common;

use common::*;

fn report(dir: &tempfile::TempDir) -> serde_json::Value {
    let text =
        std::fs::read_to_string(dir.path().join("report.json")).expect("report.json written");
    serde_json::from_str(&text).expect("report.json is JSON")
}

#[test]
fn embedded_room_network_runs_and_reports() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&["run", "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("PROVED"), "{}", stdout(&o));
    let r = report(&dir);
    assert_eq!(r["network"]["count"], 1000);
    let classes = r["classes"].as_array().expect("classes");
    assert_eq!(classes.len(), 1, "identical rooms form one class");
    assert_eq!(classes[0]["members"], 1000);
    assert_eq!(classes[0]["report"]["outcome"]["status"], "verified");
    // The proved bound is the union bound: 1000 × the room's bound, clamped to [0, 1].
    let room = classes[0]["report"]["outcome"]["certificate"]["bound"]["value"]
        .as_f64()
        .expect("room bound");
    let lower = r["lower_bound"].as_f64().expect("lower bound");
    assert!(
        (lower - (1.0 - (1000.0 * room).min(1.0))).abs() < 1e-12,
        "{lower} vs {room}"
    );
    // The paper's composition is reported and marked as not proved.
    let paper = &r["bound"]["paper_theorem_4_2"];
    assert!(
        paper["Ok"]["caveat"]
            .as_str()
            .expect("caveat")
            .contains("not proved"),
        "{paper}"
    );
}

#[test]
fn heterogeneous_rooms_form_one_class_each() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&[
        "run",
        "examples/room-heterogeneous.toml",
        "--out",
        &out,
        "--method",
        "fixed",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = report(&dir);
    let classes = r["classes"].as_array().expect("classes");
    assert_eq!(classes.len(), 100);
    let sum: f64 = classes
        .iter()
        .map(|c| {
            c["report"]["outcome"]["certificate"]["bound"]["value"]
                .as_f64()
                .expect("bound")
        })
        .sum();
    let upper = r["bound"]["upper_bound"].as_f64().expect("upper");
    assert!((upper - sum.min(1.0)).abs() < 1e-9);
}

#[test]
fn kuramoto_network_has_a_nontrivial_proved_bound() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&[
        "run",
        "examples/kuramoto.toml",
        "--out",
        &out,
        "--method",
        "fixed",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = report(&dir);
    let lower = r["lower_bound"].as_f64().expect("lower");
    // 100 oscillators, each certified with d ∈ [−99, 99]: the union bound stays useful.
    assert!(lower > 0.9, "lower bound {lower}");
}
