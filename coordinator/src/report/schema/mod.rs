//! The typed `DIR/report.json` (docs/report-schema.md), schema id [`SCHEMA`].
//!
//! Two shapes share the schema id: the safety report ([`SafetyReport`]: the single
//! reachability element of a `[safety]` task, Theorem 3.3 per class, the network bound and the
//! paper's Theorem 4.2 composition) and the spec report ([`SpecReport`]: a `[spec]` case's
//! reachability elements, partition sets and the Theorem 5.6 / Corollary 5.8 bounds). A report
//! with a top-level `spec` field is a spec report. [`parse`] checks the `schema` field first
//! (a clear error for any other file), then reads the whole structure: a missing field, an
//! unknown field or a value of the wrong type is an error naming the line and column, never a
//! panic. Reading is strict all the way down: the parsed report is serialised again and must
//! give back the JSON value read (numbers compared as numbers), so a field the nested
//! certificate types would have ignored or defaulted is an error naming its JSON path
//! ([`ParseError::NotCanonical`]).
//!
//! Every field the writers emit is covered (serialising a parsed report gives back the same
//! JSON value, field order included), so the writers can serialise these types directly. The
//! certificate-level types are the barrier and compose crates' own (`SynthesisReport`,
//! `NetworkBound`, `LabelBound`): nothing is described twice.
//!
//! This module names no other module of the binary, so the end-to-end tests can include it
//! (`#[path]`) to check the round trip on the reports the real binary writes.

pub mod breakdown;
pub mod effort;
pub mod limits;
pub mod robust;
pub mod safety;
pub mod spec;

pub use breakdown::Breakdown;
pub use effort::ClassEffort;
pub use safety::{ClassEntry, Execution, SafetyReport, Status, Worker};
pub use spec::SpecReport;

use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// The schema id every report carries in its `schema` field.
pub const SCHEMA: &str = "smallgain-report/1";

/// A `report.json`: a safety report or a spec report.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Report {
    /// A `[safety]` case's report.
    Safety(Box<SafetyReport>),
    /// A `[spec]` case's report (it has a top-level `spec` field).
    Spec(Box<SpecReport>),
}

/// Why a text is not a report.
#[derive(Debug)]
pub enum ParseError {
    /// Not JSON at all.
    NotJson(serde_json::Error),
    /// The `schema` field is missing or names another schema (its JSON text).
    Schema(String),
    /// The structure does not match the schema (missing field, wrong type, …).
    Structure {
        /// `safety` or `spec`: which shape was expected.
        kind: &'static str,
        /// serde's description, with line and column when parsed from text.
        source: serde_json::Error,
    },
    /// A text longer than its cap ([`limits`]): its JSON path and length.
    TooLong(String),
    /// The structure reads, but serialising it again does not give back the JSON value read:
    /// a field the schema does not have, or one it would have defaulted. (A certificate with a
    /// field of another form does not even read: each form's type denies unknown fields.)
    NotCanonical {
        /// `safety` or `spec`.
        kind: &'static str,
        /// The JSON path (`classes[0].report.outcome…`) and what differs there.
        at: String,
    },
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::NotJson(e) => write!(f, "not JSON: {}", limits::short_json_error(e)),
            ParseError::TooLong(at) => write!(f, "{at} (docs/security.md, \"Report caps\")"),
            ParseError::Schema(found) => {
                write!(f, "field `schema`: expected \"{SCHEMA}\", found {found}")?;
                if found.starts_with("\"smallgain-report/") {
                    write!(
                        f,
                        " (a report of another smallgain version: run the case again)"
                    )?;
                }
                Ok(())
            }
            ParseError::Structure { kind, source } => write!(
                f,
                "not a valid {kind} report (schema {SCHEMA}, docs/report-schema.md): {}",
                limits::short_json_error(source)
            ),
            ParseError::NotCanonical { kind, at } => write!(
                f,
                "not a valid {kind} report (schema {SCHEMA}, docs/report-schema.md): {at}"
            ),
        }
    }
}

impl std::error::Error for ParseError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ParseError::NotJson(e) | ParseError::Structure { source: e, .. } => Some(e),
            ParseError::Schema(_) | ParseError::TooLong(_) | ParseError::NotCanonical { .. } => {
                None
            }
        }
    }
}

/// Why a report file could not be read.
#[derive(Debug)]
pub struct ReadError {
    /// The file.
    pub file: PathBuf,
    /// What went wrong.
    pub kind: ReadErrorKind,
}

/// What went wrong reading a report file.
#[derive(Debug)]
pub enum ReadErrorKind {
    /// The file could not be read.
    Io(std::io::Error),
    /// Its text is not a report.
    Parse(ParseError),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            ReadErrorKind::Io(e) => write!(f, "{}: {e}", self.file.display()),
            ReadErrorKind::Parse(e) => write!(f, "{}: {e}", self.file.display()),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ReadErrorKind::Io(e) => Some(e),
            ReadErrorKind::Parse(e) => Some(e),
        }
    }
}

/// Checks the `schema` field of a report's JSON value.
fn check_schema(v: &Value) -> Result<(), ParseError> {
    if v.get("schema").and_then(Value::as_str) == Some(SCHEMA) {
        Ok(())
    } else {
        Err(ParseError::Schema(limits::excerpt(
            &v.get("schema").unwrap_or(&Value::Null).to_string(),
        )))
    }
}

/// Whether a report's JSON value is a spec report (it has a top-level `spec` field).
fn is_spec(v: &Value) -> bool {
    v.get("spec").is_some()
}

/// Parses a report's text. Errors name the line and column of a structural problem, or the
/// JSON path of a field the schema does not have.
pub fn parse(text: &str) -> Result<Report, ParseError> {
    let v: Value = serde_json::from_str(text).map_err(ParseError::NotJson)?;
    check_schema(&v)?;
    check_texts(&v)?;
    let (kind, r) = if is_spec(&v) {
        let r = serde_json::from_str(text).map(|r| Report::Spec(Box::new(r)));
        ("spec", r)
    } else {
        let r = serde_json::from_str(text).map(|r| Report::Safety(Box::new(r)));
        ("safety", r)
    };
    let r = r.map_err(|source| ParseError::Structure { kind, source })?;
    check_canonical(&v, &r, kind)?;
    Ok(r)
}

/// Every text within its cap ([`limits::oversized_text`]).
fn check_texts(v: &Value) -> Result<(), ParseError> {
    match limits::oversized_text(v, "") {
        None => Ok(()),
        Some(at) => Err(ParseError::TooLong(at)),
    }
}

/// The parsed report serialised again must be the JSON value read.
fn check_canonical(v: &Value, r: &Report, kind: &'static str) -> Result<(), ParseError> {
    let again = serde_json::to_value(r).map_err(|source| ParseError::Structure { kind, source })?;
    match first_difference(v, &again, "") {
        None => Ok(()),
        Some(at) => Err(ParseError::NotCanonical { kind, at }),
    }
}

/// The first place where `read` (the file) and `again` (the typed report serialised) differ,
/// with its JSON path; numbers are compared by value (`1` and `1.0` are the same).
pub fn first_difference(read: &Value, again: &Value, at: &str) -> Option<String> {
    let here = || if at.is_empty() { "the top level" } else { at };
    match (read, again) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, a) in x {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match y.get(k) {
                    Some(b) => {
                        if let Some(d) = first_difference(a, b, &path) {
                            return Some(d);
                        }
                    }
                    None => return Some(format!("`{path}`: unknown field")),
                }
            }
            y.keys()
                .find(|k| !x.contains_key(*k))
                .map(|k| format!("`{}`: missing field `{k}`", here()))
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("`{}`: array does not read back", here()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (a, b))| first_difference(a, b, &format!("{at}[{i}]")))
        }
        (Value::Number(a), Value::Number(b)) if a.as_f64() == b.as_f64() => None,
        (a, b) if a == b => None,
        (a, b) => Some(format!(
            "`{}`: {} does not read back (reads as {})",
            here(),
            short(a),
            short(b)
        )),
    }
}

/// A JSON value for a message, cut to 60 characters.
fn short(v: &Value) -> String {
    let s = v.to_string();
    match s.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s,
    }
}

/// Reads and parses a report file.
pub fn read(file: &Path) -> Result<Report, ReadError> {
    let err = |kind| ReadError {
        file: file.to_path_buf(),
        kind,
    };
    let text = read_capped(file).map_err(|e| err(ReadErrorKind::Io(e)))?;
    parse(&text).map_err(|e| err(ReadErrorKind::Parse(e)))
}

/// The UTF-8 text of the regular file `file`, at most [`limits::MAX_REPORT_BYTES`] long
/// (checked before reading, and never read past).
fn read_capped(file: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let meta = std::fs::metadata(file)?;
    let invalid = |msg: String| std::io::Error::new(std::io::ErrorKind::InvalidData, msg);
    if !meta.is_file() {
        return Err(invalid("not a regular file".into()));
    }
    let cap = limits::MAX_REPORT_BYTES;
    let too_large = || {
        invalid(format!(
            "larger than the limit of {cap} bytes for a report (docs/security.md, \"Report caps\")"
        ))
    };
    if meta.len() > cap {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(file)?
        .take(cap + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > cap {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|_| invalid("not UTF-8 text".into()))
}

impl Report {
    /// Reads a report from a JSON value (as [`parse`], without line numbers in errors).
    pub fn from_value(v: &Value) -> Result<Report, ParseError> {
        check_schema(v)?;
        check_texts(v)?;
        let (kind, r) = if is_spec(v) {
            (
                "spec",
                SpecReport::deserialize(v).map(|r| Report::Spec(Box::new(r))),
            )
        } else {
            let r = SafetyReport::deserialize(v).map(|r| Report::Safety(Box::new(r)));
            ("safety", r)
        };
        let r = r.map_err(|source| ParseError::Structure { kind, source })?;
        check_canonical(v, &r, kind)?;
        Ok(r)
    }

    /// The case file the report was computed for (`<embedded examples/room.toml>` for the
    /// built-in case).
    pub fn case(&self) -> &str {
        match self {
            Report::Safety(r) => &r.case,
            Report::Spec(r) => &r.case,
        }
    }

    /// The case file's text, as the report carries it.
    pub fn case_source(&self) -> &str {
        match self {
            Report::Safety(r) => &r.case_source,
            Report::Spec(r) => &r.case_source,
        }
    }

    /// The stored SHA-256 of the case source (lowercase hex).
    pub fn case_sha256(&self) -> &str {
        match self {
            Report::Safety(r) => &r.case_sha256,
            Report::Spec(r) => &r.case_sha256,
        }
    }

    /// The case file's absolute path when the run was made (`None`: the embedded room).
    pub fn case_file(&self) -> Option<&str> {
        match self {
            Report::Safety(r) => r.case_file.as_deref(),
            Report::Spec(r) => r.case_file.as_deref(),
        }
    }

    /// The files the case read, as the report records them (`case_files`).
    pub fn case_files(&self) -> &[smallgain_model::CaseFile] {
        match self {
            Report::Safety(r) => &r.case_files,
            Report::Spec(r) => &r.case_files,
        }
    }

    /// The proved lower bound on the probability of satisfying the task.
    pub fn lower_bound(&self) -> f64 {
        match self {
            Report::Safety(r) => r.lower_bound,
            Report::Spec(r) => r.lower_bound,
        }
    }

    /// Wall-clock seconds of the run.
    pub fn seconds(&self) -> f64 {
        match self {
            Report::Safety(r) => r.seconds,
            Report::Spec(r) => r.seconds,
        }
    }

    /// Every class outcome of the report with its JSON path (a spec report's in its
    /// partition sets).
    pub fn outcomes(&self) -> Vec<(String, &smallgain_barrier::SynthesisOutcome)> {
        fn entries<'a>(
            at: &str,
            cs: &'a [ClassEntry],
        ) -> Vec<(String, &'a smallgain_barrier::SynthesisOutcome)> {
            cs.iter()
                .enumerate()
                .map(|(k, c)| (format!("{at}[{k}].report.outcome"), &c.report.outcome))
                .collect()
        }
        match self {
            Report::Safety(r) => entries("classes", &r.classes),
            Report::Spec(r) => {
                let mut all = entries("classes", &r.classes);
                for (k, p) in r.spec.partition_sets.iter().enumerate() {
                    let at = format!("spec.partition_sets[{k}].classes");
                    all.extend(entries(&at, &p.classes));
                }
                all
            }
        }
    }

    /// The safety report, if this is one.
    pub fn as_safety(&self) -> Option<&SafetyReport> {
        match self {
            Report::Safety(r) => Some(r),
            Report::Spec(_) => None,
        }
    }

    /// The spec report, if this is one.
    pub fn as_spec(&self) -> Option<&SpecReport> {
        match self {
            Report::Spec(r) => Some(r),
            Report::Safety(_) => None,
        }
    }
}

impl<'de> Deserialize<'de> for Report {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Report, D::Error> {
        let v = Value::deserialize(d)?;
        Report::from_value(&v).map_err(serde::de::Error::custom)
    }
}

/// A float that may have been written as `null` (serde_json writes a non-finite float so):
/// read back as NaN, which is written as `null` again.
fn nullable_f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn other_files_are_refused_clearly() {
        let e = parse("{\"schema\": 7}").err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("field `schema`: expected \"smallgain-report/1\", found 7")
        );
        let e = parse("[1, 2]").err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("field `schema`: expected \"smallgain-report/1\", found null")
        );
        assert!(matches!(parse("{"), Err(ParseError::NotJson(_))));
    }

    #[test]
    fn a_tampered_structure_is_an_error_with_its_place() {
        let text = "{\n  \"schema\": \"smallgain-report/1\",\n  \"case\": 3\n}";
        let e = parse(text).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("not a valid safety report"), "{e}");
        assert!(e.contains("line 3"), "{e}");
        let spec = "{\"schema\": \"smallgain-report/1\", \"spec\": {}}";
        let e = parse(spec).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("not a valid spec report"), "{e}");
    }

    #[test]
    fn differences_name_their_json_path() {
        let read: Value = serde_json::from_str(r#"{"a": [1, {"b": 2.0, "x": 3}], "c": true}"#)
            .unwrap_or_default();
        let again: Value = serde_json::from_str(r#"{"a": [1.0, {"b": 2}], "c": true, "d": 1}"#)
            .unwrap_or_default();
        assert_eq!(
            first_difference(&read, &again, "").as_deref(),
            Some("`a[1].x`: unknown field")
        );
        let again: Value =
            serde_json::from_str(r#"{"a": [1, {"b": 2, "x": 3}], "c": true, "d": 1}"#)
                .unwrap_or_default();
        assert_eq!(
            first_difference(&read, &again, "").as_deref(),
            Some("`the top level`: missing field `d`")
        );
        let again: Value =
            serde_json::from_str(r#"{"a": [1, {"b": 2, "x": 3}], "c": false}"#).unwrap_or_default();
        assert_eq!(
            first_difference(&read, &again, "").as_deref(),
            Some("`c`: true does not read back (reads as false)")
        );
    }
}
