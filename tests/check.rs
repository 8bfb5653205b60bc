//! `smallgain check`: every example validates; bad input gets a located error and exit 2.

use crate::common::*;

#[test]
fn every_example_validates() {
    for f in [
        "room.toml",
        "room-heterogeneous.toml",
        "room-grid.toml",
        "room-monolithic.toml",
        "kuramoto.toml",
        "infeasible.toml",
    ] {
        let o = smallgain(&["check", &format!("examples/{f}")]);
        assert_eq!(o.status.code(), Some(0), "{f}: {}", stderr(&o));
        assert!(stdout(&o).contains("ok"));
    }
}

fn broken(replace: &str, with: &str) -> (i32, String) {
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room.toml")).expect("example");
    assert!(
        text.contains(replace),
        "fixture text `{replace}` not in room.toml"
    );
    let path = write_case(&dir, "bad.toml", &text.replacen(replace, with, 1));
    let o = smallgain(&["check", &path]);
    (o.status.code().unwrap_or(-1), stderr(&o))
}

#[test]
fn unknown_key_names_file_line_and_key() {
    let (code, err) = broken("horizon = 10", "horizon = 10\nhorizn = 3");
    assert_eq!(code, 2);
    assert!(err.contains("bad.toml:"), "{err}");
    assert!(err.contains("horizn"), "{err}");
}

#[test]
fn inverted_interval_is_rejected() {
    let (code, err) = broken("state = { T = [1, 50] }", "state = { T = [50, 1] }");
    assert_eq!(code, 2);
    assert!(err.contains("state"), "{err}");
}

#[test]
fn undeclared_symbol_in_dynamics_is_named() {
    let (code, err) = broken("+ iota*TE +", "+ iota*TX +");
    assert_eq!(code, 2);
    assert!(err.contains("TX"), "{err}");
}

#[test]
fn missing_file_is_an_input_error() {
    let o = smallgain(&["check", "examples/does-not-exist.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("does-not-exist.toml"));
}

/// A monolithic case over a dense coupling matrix written next to it.
fn monolithic(matrix: &str) -> (i32, String, String) {
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room-monolithic.toml"))
        .expect("example")
        .replace("count = 1000", "count = 3")
        .replace("entries = \"room-A.txt\"", "matrix = \"A.csv\"");
    std::fs::write(dir.path().join("A.csv"), matrix).expect("matrix");
    let path = write_case(&dir, "mono.toml", &text);
    let o = smallgain(&["check", &path]);
    (o.status.code().unwrap_or(-1), stdout(&o), stderr(&o))
}

#[test]
fn a_monolithic_matrix_is_partitioned_and_its_errors_are_located() {
    let (code, out, err) = monolithic("0.9 0.05 0\n0.05 0.9 0.05\n0 0.05 0.9\n");
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 explicit edges"), "{out}");
    assert!(out.contains("internal inputs w_1, w_2;"), "{out}");
    assert!(
        !out.contains("[\""),
        "a name list printed as a Rust list: {out}"
    );
    let (code, _, err) = monolithic("0.9 0.05 0\n0.05 0.9\n0 0.05 0.9\n");
    assert_eq!(code, 2);
    assert!(
        err.contains("A.csv:2:1: row 2 has 2 entries; expected 3"),
        "{err}"
    );
    let (code, _, err) = monolithic("0.9 0.05 0\n0.05 0.9 nan\n0 0.05 0.9\n");
    assert_eq!(code, 2);
    assert!(err.contains("A.csv:2:10: not a finite number"), "{err}");
}

#[test]
fn devices_named_as_files_are_located_input_errors_not_reads() {
    // The case file itself.
    let o = smallgain(&["check", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
    // A coupling matrix: the key's place in the case file, the path, the reason.
    let dir = tempfile::tempdir().expect("tmp");
    let text = std::fs::read_to_string(root().join("examples/room-monolithic.toml"))
        .expect("example")
        .replace("entries = \"room-A.txt\"", "matrix = \"/dev/zero\"");
    let path = write_case(&dir, "mono.toml", &text);
    let o = smallgain(&["check", &path]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("mono.toml:19:"), "{err}");
    assert!(err.contains("/dev/zero: not a regular file"), "{err}");
    // An automaton file of a [spec].
    let text = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("example");
    let i = text.find("dfa = {").expect("inline dfa");
    let j = text[i..].find("] }").expect("end") + i + 3;
    let case = format!("{}hoa = \"/dev/zero\"{}", &text[..i], &text[j..]);
    let path = write_case(&dir, "spec.toml", &case);
    let o = smallgain(&["check", &path]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("spec.toml:"), "{err}");
    assert!(err.contains("not a regular file"), "{err}");
}
