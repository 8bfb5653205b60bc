//! The binary's typed `report.json` schema (coordinator/src/report/schema), included here so
//! the end-to-end tests can check it against the reports the real binary writes: parsing a
//! report and serialising it again gives back the same JSON value and the same text (so the
//! schema covers every field, in the order written).

#![allow(dead_code)]

#[path = "../coordinator/src/report/schema/mod.rs"]
pub(crate) mod schema;

use std::path::Path;

/// Parses `file` with the typed schema and checks the round trip: the same JSON value, and
/// the same pretty-printed text as the writer's.
pub fn assert_round_trip(file: &Path) {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let report = schema::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let original: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let again = serde_json::to_value(&report).expect("serialises");
    if again != original {
        panic!(
            "{}: the typed report differs from the file: {}",
            file.display(),
            first_difference(&original, &again, "")
        );
    }
    let pretty = serde_json::to_string_pretty(&report).expect("serialises");
    assert!(
        pretty == text,
        "{}: same value but not the same text (field order?)",
        file.display()
    );
}

/// Every `report.json` under `dir` (recursively); each must round-trip.
pub fn assert_round_trip_all(dir: &Path) -> usize {
    let mut n = 0;
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|f| f == "report.json") {
                assert_round_trip(&p);
                n += 1;
            }
        }
    }
    n
}

/// The path and values of the first place where two JSON values differ.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> String {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                match y.get(k) {
                    Some(w) if v == w => {}
                    Some(w) => return first_difference(v, w, &format!("{at}.{k}")),
                    None => return format!("{at}.{k}: missing after the round trip"),
                }
            }
            match y.keys().find(|k| !x.contains_key(*k)) {
                Some(k) => format!("{at}.{k}: added by the round trip"),
                None => format!("{at}: objects differ"),
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find(|(_, (v, w))| v != w)
            .map(|(i, (v, w))| first_difference(v, w, &format!("{at}[{i}]")))
            .unwrap_or_else(|| format!("{at}: arrays differ")),
        _ => format!("{at}: {a} in the file, {b} after the round trip"),
    }
}
