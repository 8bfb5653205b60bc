//! Robust classes end to end: `run` clusters heterogeneous rooms into parameter boxes whose
//! tube certificates `verify` re-proves over the whole box; a member moved outside its box (in
//! the report, and in the case) makes `verify` fail; `--classes exact` and an unsound case keep
//! exact classes (the latter with a note).

use crate::common::*;
use serde_json::Value;

/// The heterogeneous room example with `count` rooms, in `dir`.
fn rooms(dir: &tempfile::TempDir, count: usize) -> String {
    let text =
        std::fs::read_to_string(root().join("examples/room-heterogeneous.toml")).expect("example");
    assert!(text.contains("count = 100\n"), "fixture changed");
    write_case(
        dir,
        "rooms.toml",
        &text.replace("count = 100\n", &format!("count = {count}\n")),
    )
}

fn read(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("report")).expect("JSON")
}

fn write(path: &std::path::Path, v: &Value) {
    std::fs::write(path, serde_json::to_string_pretty(v).unwrap()).expect("write");
}

#[test]
fn box_certificates_are_reproved_and_members_must_lie_in_their_boxes() {
    let dir = tempfile::tempdir().unwrap();
    let case = rooms(&dir, 24);
    let out = dir.path().join("out");
    let o = smallgain(&[
        "run",
        &case,
        "--in-process",
        "--max-boxes",
        "4",
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let file = out.join("report.json");
    let r = read(&file);
    assert_eq!(r["robust"]["mode"], "robust", "{}", r["robust"]);
    let classes = r["classes"].as_array().unwrap();
    assert!(classes.len() < 24, "{} classes", classes.len());
    let wide = classes
        .iter()
        .position(|c| c["members"].as_u64().unwrap() > 1)
        .expect("a box with several rooms");
    let b = &classes[wide]["parameter_box"]["bounds"];
    assert!(
        b[0][1].as_f64() < b[0][2].as_f64(),
        "a box, not a point: {b}"
    );
    assert_eq!(
        classes[wide]["report"]["outcome"]["certificate"]["proof"]["form"], "tube",
        "{}",
        classes[wide]["report"]["outcome"]
    );

    // The box certificate is re-proved over its box.
    let v = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
    assert!(stdout(&v).contains("lies in the box"), "{}", stdout(&v));

    // A member moved to another box whose parameters it does not have: the counts kept
    // consistent, so only the membership can fail.
    let mut t = r.clone();
    let class_of: Vec<usize> = serde_json::from_value(t["class_of"].clone()).unwrap();
    let i = class_of.iter().position(|&k| k == wide).unwrap();
    let other = (0..classes.len())
        .find(|&k| k != wide)
        .expect("two classes");
    t["class_of"][i] = other.into();
    let dec = |x: &Value| Value::from(x.as_u64().unwrap() - 1);
    let inc = |x: &Value| Value::from(x.as_u64().unwrap() + 1);
    t["classes"][wide]["members"] = dec(&t["classes"][wide]["members"]);
    t["classes"][other]["members"] = inc(&t["classes"][other]["members"]);
    if t["classes"][wide]["representative"] == i {
        let next = class_of
            .iter()
            .enumerate()
            .position(|(j, &k)| k == wide && j != i)
            .unwrap();
        t["classes"][wide]["representative"] = next.into();
    }
    let moved = dir.path().join("moved.json");
    write(&moved, &t);
    let v = smallgain(&["verify", &moved.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(4), "{}\n{}", stdout(&v), stderr(&v));
    assert!(
        stdout(&v).contains(&format!("FAILED class {other}: every member")),
        "{}",
        stdout(&v)
    );

    // The box narrowed (key recomputed as the report would state it) so that a member falls
    // outside: rejected.
    let mut t = r.clone();
    let members: Vec<usize> = class_of
        .iter()
        .enumerate()
        .filter(|(_, &k)| k == wide)
        .map(|(j, _)| j)
        .collect();
    assert!(members.len() > 1);
    let lo = t["classes"][wide]["parameter_box"]["bounds"][0][1]
        .as_f64()
        .unwrap();
    let hi = t["classes"][wide]["parameter_box"]["bounds"][0][2]
        .as_f64()
        .unwrap();
    t["classes"][wide]["parameter_box"]["bounds"][0][1] = (lo + 0.999 * (hi - lo)).into();
    let narrowed = dir.path().join("narrowed.json");
    write(&narrowed, &t);
    let v = smallgain(&["verify", &narrowed.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(4), "{}\n{}", stdout(&v), stderr(&v));
    assert!(
        stdout(&v).contains(&format!("FAILED class {wide}: every member")),
        "{}",
        stdout(&v)
    );
}

#[test]
fn exact_classes_on_request_and_with_a_note_where_robust_is_not_sound() {
    let dir = tempfile::tempdir().unwrap();
    let case = rooms(&dir, 4);
    let out = dir.path().join("exact");
    let o = smallgain(&[
        "run",
        &case,
        "--in-process",
        "--classes",
        "exact",
        "--method",
        "fixed",
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r = read(&out.join("report.json"));
    assert_eq!(r["classes"].as_array().unwrap().len(), 4);
    assert!(r.get("robust").is_none());
    // A varying parameter in the outputs (what the neighbours' internal-input box is
    // derived from): robust classes are not sound, exact ones are used, with a note.
    let text = std::fs::read_to_string(&case)
        .unwrap()
        .replace("outputs = [\"T\"]", "outputs = [\"T + 0*eps\"]");
    let case2 = write_case(&dir, "eps-out.toml", &text);
    let out2 = dir.path().join("note");
    let o = smallgain(&[
        "run",
        &case2,
        "--in-process",
        "--method",
        "fixed",
        "--out",
        &out2.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o)
            .contains("robust classes not used: parameter `eps` varies and enters the outputs"),
        "{}",
        stderr(&o)
    );
    let r = read(&out2.join("report.json"));
    assert_eq!(r["robust"]["mode"], "exact");
    assert_eq!(r["classes"].as_array().unwrap().len(), 4);
    let v = smallgain(&["verify", &out2.join("report.json").to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
}

/// The fixed controller of the heterogeneous rooms cannot make a box certificate work (a box's
/// tube bound is 1, or far above its members' own): the k-d clustering gives up after a split
/// or two instead of splitting to its box budget, and the run falls back to exact classes
/// with a note, at their bound, and `verify` passes.
#[test]
fn boxes_that_cannot_pay_fall_back_to_exact_classes_after_few_solves() {
    let dir = tempfile::tempdir().unwrap();
    let case = rooms(&dir, 24);
    let run = |out: &str, classes: &str| {
        let out = dir.path().join(out);
        let o = smallgain(&[
            "run",
            &case,
            "--in-process",
            "--method",
            "fixed",
            "--no-diagnose",
            "--classes",
            classes,
            "--out",
            &out.to_string_lossy(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
        (out.join("report.json"), o)
    };
    let (file, o) = run("robust", "robust");
    let r = read(&file);
    let s = &r["robust"];
    assert_eq!(s["mode"], "exact", "{s}");
    let note = s["note"].as_str().unwrap();
    assert!(
        note.starts_with("robust classes not used: ") && note.ends_with("exact classes instead"),
        "{note}"
    );
    assert!(stderr(&o).contains(note), "{}", stderr(&o));
    // Before the fix this case split to its budget of 64 boxes, sampling most rooms.
    let boxes = s["boxes_solved"].as_u64().unwrap();
    assert!((1..=4).contains(&boxes), "{boxes} boxes solved: {s}");
    assert!(s["rounds"].as_u64().unwrap() <= 2, "{s}");
    assert!(s["sampled"].as_u64().unwrap() <= 6, "{s}");
    assert_eq!(r["classes"].as_array().unwrap().len(), 24);
    assert!(r["classes"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c.get("parameter_box").is_none_or(Value::is_null)));

    let (exact, _) = run("exact", "exact");
    let e = read(&exact);
    let (lb, lbe) = (
        r["lower_bound"].as_f64().unwrap(),
        e["lower_bound"].as_f64().unwrap(),
    );
    assert!(lb >= lbe, "robust fallback {lb} < exact {lbe}");
    let v = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "{}\n{}", stdout(&v), stderr(&v));
}
