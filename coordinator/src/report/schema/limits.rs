//! What a report may hold before anything is built from it, and the one rule every
//! certificate in it keeps. `verify`, `simulate` and `export` (and the Python package) read a
//! report only through [`super::read`], which applies all of it:
//!
//! - the file is a regular file of at most [`MAX_REPORT_BYTES`], checked before it is read
//!   (and never read past the cap);
//! - every text in it is at most [`MAX_TEXT_BYTES`] long (a barrier or controller polynomial, a
//!   name, a reason), the embedded case source at most [`MAX_CASE_SOURCE_BYTES`], checked on the
//!   JSON value before any typed structure, polynomial or message is built from it;
//! - every certificate carries only the fields of its form
//!   (`smallgain_barrier::forms::certified`: one type per form, unknown fields refused);
//! - an error quotes at most [`EXCERPT_CHARS`] characters of the input ([`excerpt`]).
//!
//! docs/security.md ("Report caps") lists these limits.

use serde_json::Value;

/// The largest report file: 64 MiB (the 1000-room reports are about 100 KiB; a network's
/// per-subsystem lists stop at 100 000 entries).
pub const MAX_REPORT_BYTES: u64 = 64 << 20;
/// The longest text field (a barrier or controller polynomial, a state or label name, a
/// reason): 1 MiB (a degree-12 barrier in 6 variables is about 0.6 MiB).
pub const MAX_TEXT_BYTES: usize = 1 << 20;
/// The longest embedded case source (`case_source`): the case file's own limit, 64 MiB.
pub const MAX_CASE_SOURCE_BYTES: usize = 64 << 20;
/// The most characters of input an error message quotes.
pub const EXCERPT_CHARS: usize = 120;

/// `s` for a message: at most [`EXCERPT_CHARS`] characters, then `…` and the full length.
pub fn excerpt(s: &str) -> String {
    match s.char_indices().nth(EXCERPT_CHARS) {
        Some((i, _)) => format!("{}… ({} bytes)", &s[..i], s.len()),
        None => s.to_string(),
    }
}

/// The first text of `v` longer than its cap, as `` `PATH`: a text of N bytes, above the limit
/// of M bytes ``.
pub fn oversized_text(v: &Value, at: &str) -> Option<String> {
    match v {
        Value::String(s) => {
            let cap = if at == "case_source" {
                MAX_CASE_SOURCE_BYTES
            } else {
                MAX_TEXT_BYTES
            };
            (s.len() > cap).then(|| {
                format!(
                    "`{}`: a text of {} bytes, above the limit of {cap} bytes for a report field",
                    if at.is_empty() { "the top level" } else { at },
                    s.len()
                )
            })
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| oversized_text(x, &format!("{at}[{i}]"))),
        Value::Object(o) => o.iter().find_map(|(k, x)| {
            let path = if at.is_empty() {
                excerpt(k)
            } else {
                format!("{at}.{}", excerpt(k))
            };
            if k.len() > MAX_TEXT_BYTES {
                return Some(format!("`{path}`: a key of {} bytes", k.len()));
            }
            oversized_text(x, &path)
        }),
        _ => None,
    }
}

/// serde_json's message for `e` with the quoted input cut to an excerpt (its line and column
/// kept).
pub fn short_json_error(e: &serde_json::Error) -> String {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    match full.strip_suffix(&suffix) {
        Some(msg) if e.line() > 0 => format!("{}{suffix}", excerpt(msg)),
        _ => excerpt(&full),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excerpts_are_short_and_say_how_long_the_text_was() {
        assert_eq!(excerpt("abc"), "abc");
        let long = "é".repeat(1000);
        let e = excerpt(&long);
        assert!(e.chars().count() < EXCERPT_CHARS + 20, "{e}");
        assert!(e.ends_with("… (2000 bytes)"), "{e}");
    }

    #[test]
    fn an_oversized_text_is_named_by_its_path() {
        let v = serde_json::json!({"a": [{"b": "x".repeat(MAX_TEXT_BYTES + 1)}], "case_source": "y".repeat(MAX_TEXT_BYTES + 1)});
        let e = oversized_text(&v, "").unwrap_or_default();
        assert!(e.starts_with("`a[0].b`: a text of 1048577 bytes"), "{e}");
        let ok = serde_json::json!({"case_source": "y".repeat(MAX_TEXT_BYTES + 1)});
        assert_eq!(oversized_text(&ok, ""), None);
    }
}
