//! The field-by-field comparison behind `smallgain verify`: the report as stored against the
//! report as recomputed from the case and the re-proved certificates (the non-claim fields
//! copied from the stored report, docs/report-schema.md). Every difference is a failed check
//! naming its JSON path.

use serde::Serialize;
use serde_json::Value;

/// Relative tolerance for numbers: the recomputation runs the same arithmetic on the same
/// inputs, so only the last bits of a float may differ (a JSON round trip).
pub const RELATIVE_TOLERANCE: f64 = 1e-12;

/// The network-level bounds (paths with `[]` for indices): recomputed by the run's own
/// deterministic arithmetic (upward-rounded sums and products, `1 − p` rounded down, the
/// stored decimal on the proved side), so compared exactly, with no tolerance
/// (docs/security.md, "Comparison rule for bounds").
pub const EXACT: &[&str] = &[
    "lower_bound",
    "bound.upper_bound",
    "bound.lower_bound",
    "elements[].upper_bound",
    "spec.elements[].bound",
    "spec.initial_labels[].upper_bound_dp",
    "spec.initial_labels[].upper_bound_enumerated",
    "spec.initial_labels[].lower_bound",
    "spec.lower_bound",
];

/// `at` with every array index written `[]`.
fn pattern(at: &str) -> String {
    let mut out = String::with_capacity(at.len());
    let mut in_index = false;
    for ch in at.chars() {
        match ch {
            '[' => {
                in_index = true;
                out.push('[');
            }
            ']' => {
                in_index = false;
                out.push(']');
            }
            _ if in_index => {}
            _ => out.push(ch),
        }
    }
    out
}

/// Whether two JSON numbers at `at` agree: equal, or (outside [`EXACT`]) floats within
/// [`RELATIVE_TOLERANCE`].
fn numbers_agree(a: &serde_json::Number, b: &serde_json::Number, at: &str) -> bool {
    if a == b {
        return true;
    }
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) if x == y => true,
        (Some(_), Some(_)) if EXACT.contains(&pattern(at).as_str()) => false,
        (Some(x), Some(y)) => (x - y).abs() <= RELATIVE_TOLERANCE * x.abs().max(y.abs()),
        _ => false,
    }
}

/// A JSON value for a message, cut to 80 characters.
fn short(v: &Value) -> String {
    let s = v.to_string();
    match s.char_indices().nth(80) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s,
    }
}

/// Every place where `stored` and `recomputed` differ, with its JSON path.
pub fn differences(stored: &Value, recomputed: &Value, at: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (stored, recomputed) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, a) in x {
                match y.get(k) {
                    Some(b) => differences(a, b, &join(k), out),
                    None => out.push(format!("`{}`: not in the recomputed report", join(k))),
                }
            }
            for k in y.keys().filter(|k| !x.contains_key(*k)) {
                out.push(format!("`{}`: missing from the report", join(k)));
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (a, b)) in x.iter().zip(y).enumerate() {
                differences(a, b, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Array(x), Value::Array(y)) => out.push(format!(
            "`{at}`: {} entries in the report, {} recomputed",
            x.len(),
            y.len()
        )),
        (Value::Number(a), Value::Number(b)) if numbers_agree(a, b, at) => {}
        (a, b) if a == b => {}
        (a, b) => out.push(format!(
            "`{at}`: the report says {}, recomputed {}",
            short(a),
            short(b)
        )),
    }
}

/// Compares a stored report with its recomputation and records one check per difference
/// (at most `shown` printed individually, the rest counted), or one passing check.
pub fn compare<T: Serialize>(
    stored: &T,
    recomputed: &T,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) {
    let (a, b) = match (
        serde_json::to_value(stored),
        serde_json::to_value(recomputed),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            check(false, format!("{what}: cannot be serialised: {e}"));
            return;
        }
    };
    let mut diffs = Vec::new();
    differences(&a, &b, "", &mut diffs);
    if diffs.is_empty() {
        check(
            true,
            format!("{what}: every claim equals its recomputation (the network bounds exactly, other numbers to relative tolerance {RELATIVE_TOLERANCE:e})"),
        );
        return;
    }
    const SHOWN: usize = 40;
    let n = diffs.len();
    for d in diffs.into_iter().take(SHOWN) {
        check(false, d);
    }
    if n > SHOWN {
        check(false, format!("{what}: {} more field(s) differ", n - SHOWN));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diffs(a: &str, b: &str) -> Vec<String> {
        let (a, b): (Value, Value) = (
            serde_json::from_str(a).unwrap_or_default(),
            serde_json::from_str(b).unwrap_or_default(),
        );
        let mut out = Vec::new();
        differences(&a, &b, "", &mut out);
        out
    }

    #[test]
    fn every_difference_is_named_by_its_path() {
        assert!(diffs(
            r#"{"a": [1, 2.0], "b": true}"#,
            r#"{"a": [1.0, 2], "b": true}"#
        )
        .is_empty());
        assert_eq!(
            diffs(
                r#"{"a": [1, 2.5], "b": true}"#,
                r#"{"a": [1, 2.6], "b": false}"#
            ),
            vec![
                "`a[1]`: the report says 2.5, recomputed 2.6".to_string(),
                "`b`: the report says true, recomputed false".to_string()
            ]
        );
        assert_eq!(
            diffs(r#"{"x": {"y": [1]}}"#, r#"{"x": {"y": [1, 2]}, "z": null}"#),
            vec![
                "`x.y`: 1 entries in the report, 2 recomputed".to_string(),
                "`z`: missing from the report".to_string()
            ]
        );
    }

    #[test]
    fn network_bounds_are_compared_exactly() {
        let one = 1.0f64.next_down();
        let stored = r#"{"lower_bound": 1.0, "bound": {"upper_bound": 1e-17}, "spec": {"initial_labels": [{"lower_bound": 1.0}]}, "x": 1.0}"#;
        let recomputed = format!(
            r#"{{"lower_bound": {one}, "bound": {{"upper_bound": 1.0000000000001e-17}}, "spec": {{"initial_labels": [{{"lower_bound": {one}}}]}}, "x": {one}}}"#
        );
        assert_eq!(
            diffs(stored, &recomputed),
            vec![
                format!(
                    "`bound.upper_bound`: the report says 1e-17, recomputed 1.0000000000001e-17"
                ),
                format!("`lower_bound`: the report says 1.0, recomputed {one}"),
                format!(
                    "`spec.initial_labels[0].lower_bound`: the report says 1.0, recomputed {one}"
                ),
            ]
        );
        assert_eq!(pattern("spec.elements[12].bound"), "spec.elements[].bound");
    }

    #[test]
    fn the_tolerance_is_relative_and_tight() {
        assert!(diffs("[0.1]", "[0.10000000000000002]").is_empty());
        assert_eq!(diffs("[0.1]", "[0.1000000001]").len(), 1);
        assert_eq!(diffs("[0]", "[1e-300]").len(), 1);
        assert_eq!(diffs("[3]", "[4]").len(), 1);
    }
}
