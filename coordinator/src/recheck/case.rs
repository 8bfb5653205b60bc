//! Which case `smallgain verify` checks a report against, and the check that it is the case the
//! report was computed for: its SHA-256 must be the report's `case_sha256`.
//!
//! Resolution, in order: the file given with `--case`; with `--embedded-case`, the report's
//! embedded `case_source` (after its own hash is checked; the output says so loudly); for a
//! report of the built-in case, this binary's embedded room example; the case file the report
//! names (its absolute path when the run was made, then the `case` path as given, relative to
//! the working directory). When none of those can be read, `verify` stops with its own exit
//! code naming the files it tried ([`CaseProblem::Missing`]): the embedded copy is used only
//! when asked for. Files the case names (a coupling matrix, an automaton) resolve against the
//! folder of the case file used, or of the original case file for the embedded copy, so
//! `verify` works from any working directory; each is hashed as it is read, and the names and
//! hashes must be the report's `case_files` exactly ([`check_files`]).

use crate::case_input::{EMBEDDED_NAME, EMBEDDED_ROOM};
use crate::report::load::sha256_hex;
use crate::report::schema::Report;
use smallgain_model::case_file::{self, CaseError};
use smallgain_model::Case;
use std::fmt;
use std::path::{Path, PathBuf};

/// Where the case `verify` used came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CaseOrigin {
    /// The file given with `--case`.
    Given(PathBuf),
    /// The case file the report names.
    Named(PathBuf),
    /// This binary's embedded room example (the report is of the built-in case).
    Builtin,
    /// The copy embedded in the report (`case_source`), asked for with `--embedded-case`.
    EmbeddedCopy,
}

/// The case `verify` checks a report against.
pub struct UsedCase {
    /// The parsed case.
    pub case: Case,
    /// Its text.
    pub text: String,
    /// SHA-256 of the text, lowercase hex.
    pub sha256: String,
    /// Where it came from.
    pub origin: CaseOrigin,
}

impl fmt::Display for UsedCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_origin(f)?;
        for file in &self.case.files {
            write!(f, "; file `{}` sha256 {}", file.name, file.sha256)?;
        }
        Ok(())
    }
}

impl UsedCase {
    fn fmt_origin(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.origin {
            CaseOrigin::Given(p) => {
                write!(f, "case: {} (--case), sha256 {}", p.display(), self.sha256)
            }
            CaseOrigin::Named(p) => write!(
                f,
                "case: {} (the file the report names), sha256 {}",
                p.display(),
                self.sha256
            ),
            CaseOrigin::Builtin => write!(
                f,
                "case: this binary's embedded room example ({EMBEDDED_NAME}), sha256 {}",
                self.sha256
            ),
            CaseOrigin::EmbeddedCopy => write!(
                f,
                "case: EMBEDDED COPY in the report (case_source, --embedded-case), sha256 {} \
                 (pass --case FILE to check against a file)",
                self.sha256
            ),
        }
    }
}

/// Why no case could be used.
#[derive(Debug)]
pub enum CaseProblem {
    /// The case found is not the one the report was computed for (exit 4).
    OtherCase(String),
    /// A case file cannot be read or does not parse (exit 2).
    Bad(String),
    /// No case file the report names can be read, and `--embedded-case` was not given (exit 6).
    Missing(String),
}

impl From<CaseError> for CaseProblem {
    fn from(e: CaseError) -> CaseProblem {
        CaseProblem::Bad(e.to_string())
    }
}

/// Reads a case file (regular, capped as every file a case names).
fn read(path: &Path) -> std::io::Result<String> {
    smallgain_model::files::read_text(path)
}

/// Resolves the case for `report` (`given`: the `--case` file; `embedded`: `--embedded-case`),
/// checks its hash against the stored one, parses it, and checks the files it read against
/// the report's `case_files`.
pub fn resolve(
    report: &Report,
    given: Option<&Path>,
    embedded: bool,
) -> Result<UsedCase, CaseProblem> {
    let used = resolve_text(report, given, embedded)?;
    check_files(report, &used)?;
    Ok(used)
}

/// The files the case read (name as written, SHA-256 of the bytes) must be exactly the ones
/// the report records, in the same order: a changed coupling matrix or automaton next to an
/// unchanged case text is another case.
pub fn check_files(report: &Report, used: &UsedCase) -> Result<(), CaseProblem> {
    let stored = report.case_files();
    let read = &used.case.files;
    if stored == read.as_slice() {
        return Ok(());
    }
    let show = |f: &[smallgain_model::CaseFile]| {
        if f.is_empty() {
            "none".to_string()
        } else {
            f.iter()
                .map(|f| format!("`{}` sha256 {}", f.name, f.sha256))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let first = read
        .iter()
        .zip(stored)
        .position(|(a, b)| a != b)
        .unwrap_or(read.len().min(stored.len()));
    let why = match (read.get(first), stored.get(first)) {
        (Some(a), Some(b)) if a.name == b.name => format!(
            "the file `{}` the case reads has sha256 {}, but the report's case_files[{first}] \
             records sha256 {}: the file changed since the run, or the report was edited",
            a.name, a.sha256, b.sha256
        ),
        (Some(a), Some(b)) => format!(
            "the case reads the file `{}`, but the report's case_files[{first}] names `{}`",
            a.name, b.name
        ),
        (Some(a), None) => format!(
            "the case reads the file `{}` (sha256 {}), which the report's case_files does not \
             record",
            a.name, a.sha256
        ),
        (None, Some(b)) => format!(
            "the report's case_files[{first}] records `{}`, which the case does not read",
            b.name
        ),
        (None, None) => "the case's files differ from the report's case_files".to_string(),
    };
    Err(CaseProblem::OtherCase(format!(
        "{why} (the case read: {}; the report records: {})",
        show(read),
        show(stored)
    )))
}

/// The case text and its parse, hash-checked (the files it read not yet compared).
fn resolve_text(
    report: &Report,
    given: Option<&Path>,
    embedded: bool,
) -> Result<UsedCase, CaseProblem> {
    let stored = report.case_sha256();
    if let Some(p) = given {
        let text = read(p).map_err(|e| CaseProblem::Bad(format!("{}: {e}", p.display())))?;
        let sha256 = sha256_hex(&text);
        if sha256 != stored {
            return Err(CaseProblem::OtherCase(format!(
                "the report is for another case: {} has sha256 {sha256}, the report was \
                 computed for a case with sha256 {stored}",
                p.display()
            )));
        }
        let case = case_file::parse(&text, &p.display().to_string())?;
        return Ok(UsedCase {
            case,
            text,
            sha256,
            origin: CaseOrigin::Given(p.to_path_buf()),
        });
    }
    if embedded {
        return embedded_copy(report);
    }
    if report.case() == EMBEDDED_NAME && report.case_file().is_none() {
        let text = EMBEDDED_ROOM.to_string();
        let sha256 = sha256_hex(&text);
        if sha256 != stored {
            return Err(CaseProblem::OtherCase(format!(
                "the report is of the built-in room example with sha256 {stored}, but this \
                 binary's embedded room has sha256 {sha256} (another version); pass --case FILE"
            )));
        }
        let case = case_file::parse(&text, EMBEDDED_NAME)?;
        return Ok(UsedCase {
            case,
            text,
            sha256,
            origin: CaseOrigin::Builtin,
        });
    }
    named(report)
}

/// The case file the report names (hash-checked); [`CaseProblem::Missing`] if none can be
/// read.
fn named(report: &Report) -> Result<UsedCase, CaseProblem> {
    let stored = report.case_sha256();
    let mut tried: Vec<String> = Vec::new();
    let candidates = report
        .case_file()
        .into_iter()
        .chain(std::iter::once(report.case()))
        .filter(|s| !s.is_empty());
    for name in candidates {
        let p = PathBuf::from(name);
        match read(&p) {
            Ok(text) => {
                let sha256 = sha256_hex(&text);
                if sha256 != stored {
                    return Err(CaseProblem::OtherCase(format!(
                        "the case file {} has sha256 {sha256}, but the report was computed for \
                         a case with sha256 {stored}: the file changed since the run, or the \
                         report was edited (pass --case FILE to check against another copy)",
                        p.display()
                    )));
                }
                let case = case_file::parse(&text, name)?;
                return Ok(UsedCase {
                    case,
                    text,
                    sha256,
                    origin: CaseOrigin::Named(p),
                });
            }
            Err(e) => tried.push(format!("{}: {e}", p.display())),
        }
    }
    Err(CaseProblem::Missing(format!(
        "the case file the report names cannot be read ({}); pass --case FILE to check \
         against a copy, or --embedded-case to check against the copy embedded in the report",
        tried.join("; ")
    )))
}

/// The report's embedded copy of its case (`--embedded-case`), after its own hash is checked.
fn embedded_copy(report: &Report) -> Result<UsedCase, CaseProblem> {
    let stored = report.case_sha256();
    let text = report.case_source().to_string();
    let sha256 = sha256_hex(&text);
    if sha256 != stored {
        return Err(CaseProblem::OtherCase(format!(
            "the report's embedded case_source has sha256 {sha256}, but its case_sha256 is \
             {stored}: the report was edited"
        )));
    }
    let name = report.case_file().unwrap_or(report.case()).to_string();
    let case = case_file::parse(&text, &name)?;
    Ok(UsedCase {
        case,
        text,
        sha256,
        origin: CaseOrigin::EmbeddedCopy,
    })
}
