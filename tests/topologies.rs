//! Topologies users bring: a path given as a networkx edge list with weights runs end to end,
//! its weights make classes, the file is hashed into the report, and `verify` re-checks it.

use crate::common::*;

/// The room example on a path of four rooms read from `edges.txt` (undirected, as networkx
/// writes a `Graph`), end rooms facing the corridor at 20 degrees.
fn path_case() -> String {
    let text = std::fs::read_to_string(root().join("examples/room.toml")).expect("example");
    for fixture in [
        "count = 1000\ntopology = \"ring\"",
        "noise = { s = \"normal\" }",
    ] {
        assert!(
            text.contains(fixture),
            "fixture `{fixture}` not in room.toml"
        );
    }
    text.replace(
        "count = 1000\ntopology = \"ring\"",
        "count = 4\ntopology = { edges = \"edges.txt\", undirected = true }",
    )
    .replace(
        "noise = { s = \"normal\" }",
        "noise = { s = \"normal\" }\nunconnected = 20",
    )
}

#[test]
fn a_weighted_networkx_edge_list_runs_and_verifies() {
    let dir = tempfile::tempdir().expect("tmp");
    let work = dir.path();
    std::fs::write(work.join("case.toml"), path_case()).expect("write");
    // nx.write_edgelist of a path 0 – 1 – 2 – 3 whose middle wall conducts half as well.
    let edges = "0 1 {'weight': 1.0}\n1 2 {'weight': 0.5}\n2 3 {'weight': 1.0}\n";
    std::fs::write(work.join("edges.txt"), edges).expect("write");
    let out = work.join("out").to_string_lossy().into_owned();
    let o = smallgain_in(
        work,
        &[
            "run",
            "case.toml",
            "--in-process",
            "--method",
            "fixed",
            "--out",
            &out,
        ],
    );
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", stderr(&o));
    let r = report(&work.join("out"));
    // Rooms 0 and 3 (corridor + weight 1) are one class; rooms 1 and 2 each receive a weight
    // 0.5 from the middle wall, in a different position: three classes in all.
    let class_of: Vec<usize> = serde_json::from_value(r["class_of"].clone()).expect("class_of");
    assert_eq!(class_of.len(), 4, "{class_of:?}");
    assert_eq!(class_of[0], class_of[3], "{class_of:?}");
    assert_ne!(class_of[1], class_of[0], "{class_of:?}");
    assert_ne!(class_of[1], class_of[2], "{class_of:?}");
    let files = &r["case_files"];
    assert_eq!(files[0]["name"], "edges.txt", "{files}");
    let bound = r["bound"]["upper_bound"].as_f64().unwrap_or(1.0);
    assert!(
        bound < 1e-3,
        "a path of four rooms gets a useful bound: {bound}"
    );
    let report_file = work.join("out/report.json").to_string_lossy().into_owned();
    let ok = smallgain_in(work, &["verify", &report_file]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    // The same report beside another edge list does not verify: the file is input too.
    std::fs::write(work.join("edges.txt"), edges.replace("0.5", "0.6")).expect("write");
    let bad = smallgain_in(work, &["verify", &report_file]);
    assert_ne!(bad.status.code(), Some(0), "{}", stdout(&bad));
}

#[test]
fn a_bad_edge_list_is_located_and_exits_2() {
    let dir = tempfile::tempdir().expect("tmp");
    let work = dir.path();
    std::fs::write(work.join("case.toml"), path_case()).expect("write");
    std::fs::write(work.join("edges.txt"), "0 1\n1 2\n2 4\n").expect("write");
    let o = smallgain_in(work, &["check", "case.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(err.contains("edges.txt:3:3"), "{err}");
    assert!(err.contains("from 0 to 3"), "{err}");
}
