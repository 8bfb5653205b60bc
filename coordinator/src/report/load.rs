//! A report read back with the case it was computed for (its embedded `case_source`) and the
//! classes recomputed from that case; the SHA-256 content hash reports store for their case
//! (`smallgain verify` resolves and checks the case itself, `crate::recheck::case`).

use super::schema::{self, ReadError, Report};
use crate::case_input::EMBEDDED_NAME;
use smallgain_barrier::SynthesisReport;
use smallgain_compose::{classes, Class};
use smallgain_model::case_file::{self, CaseError};
use smallgain_model::Case;
use std::fmt;
use std::path::{Path, PathBuf};

/// A report read back, with the case it was computed for.
pub struct Loaded {
    /// The report.
    pub report: Report,
    /// The case (parsed from `case_source`).
    pub case: Case,
    /// Classes, recomputed from the case (a robust report's: its own, from `class_of`).
    pub classes: Vec<Class>,
    /// The classes' synthesis reports (empty for a spec report: its certificates live in
    /// `spec.partition_sets[*].classes`).
    pub reports: Vec<SynthesisReport>,
}

/// Why a report could not be loaded (every variant is an input error).
#[derive(Debug)]
pub enum LoadError {
    /// The file is not a readable report.
    Read(ReadError),
    /// The report's case does not load.
    Case(CaseError),
    /// The case's network has no classes (a topology error).
    Network(Box<dyn std::error::Error + Send + Sync>),
    /// The report does not fit the case it names.
    Mismatch {
        /// The report file.
        file: PathBuf,
        /// What differs.
        what: Mismatch,
    },
}

/// How a report differs from its case.
#[derive(Debug)]
pub enum Mismatch {
    /// `classes` has another length than the recomputed classes.
    ClassCount {
        /// Entries in the report.
        stored: usize,
        /// Classes of the case.
        recomputed: usize,
    },
    /// `classes[index].key` is not the recomputed key.
    ClassKey {
        /// The class.
        index: usize,
        /// Recomputed from the case.
        expected: String,
        /// In the report.
        found: String,
    },
    /// The case has a `[spec]` and the report no `spec` section, or the other way round.
    Kind {
        /// Whether the case has a `[spec]`.
        case_has_spec: bool,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Read(e) => write!(f, "{e}"),
            LoadError::Case(e) => write!(f, "{e}"),
            LoadError::Network(e) => write!(f, "network: {e}"),
            LoadError::Mismatch { file, what } => write!(f, "{}: {what}", file.display()),
        }
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mismatch::ClassCount { stored, recomputed } => write!(
                f,
                "field `classes`: {stored} entries, but the case has {recomputed} classes"
            ),
            Mismatch::ClassKey {
                index,
                expected,
                found,
            } => write!(
                f,
                "classes[{index}].key: expected {expected} (recomputed from the case), found {}",
                super::json_string(found)
            ),
            Mismatch::Kind {
                case_has_spec: true,
            } => write!(
                f,
                "the case has a [spec] but the report has no `spec` section"
            ),
            Mismatch::Kind {
                case_has_spec: false,
            } => write!(
                f,
                "the report has a `spec` section but its case has no [spec]"
            ),
        }
    }
}

impl std::error::Error for LoadError {}

/// The case a report was computed for, parsed from its `case_source` under
/// [`source_name`] (so files it names, a coupling matrix or an automaton, resolve as when the
/// report was made, from any working directory).
pub fn case_of(report: &Report) -> Result<Case, CaseError> {
    case_file::parse(report.case_source(), &source_name(report))
}

/// The file name a report's case source is parsed under: the case file's absolute path when
/// the run was made, else the `case` path as given (the embedded room's name for the built-in
/// case). Relative paths inside the case resolve against its folder.
pub fn source_name(report: &Report) -> String {
    match report.case_file() {
        Some(f) => f.to_string(),
        None if report.case().is_empty() => EMBEDDED_NAME.to_string(),
        None => report.case().to_string(),
    }
}

/// SHA-256 of a case's text, lowercase hex (the report's `case_sha256`).
pub fn sha256_hex(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The absolute path of a case file for the report's `case_file` (`None`: the embedded room).
pub fn absolute_case_file(path: Option<&Path>) -> Option<String> {
    let p = path?;
    let abs = std::fs::canonicalize(p)
        .or_else(|_| std::env::current_dir().map(|d| d.join(p)))
        .unwrap_or_else(|_| p.to_path_buf());
    Some(abs.display().to_string())
}

/// Reads `file` (a `report.json`) with its case; a safety report's classes must be the
/// case's (count and keys). Every error is an input error naming the file and field.
pub fn load_report(file: &Path) -> Result<Loaded, LoadError> {
    let report = schema::read(file).map_err(LoadError::Read)?;
    let case = case_of(&report).map_err(LoadError::Case)?;
    let mut classes = classes(&case).map_err(|e| LoadError::Network(Box::new(e)))?;
    let mismatch = |what| LoadError::Mismatch {
        file: file.to_path_buf(),
        what,
    };
    // Robust classes are the report's own (`verify` checks them).
    if let Report::Safety(r) = &report {
        if crate::robust::verify::is_robust(r) {
            classes = crate::robust::verify::loaded_classes(r, case.network.count).ok_or(
                mismatch(Mismatch::ClassCount {
                    stored: r.classes.len(),
                    recomputed: classes.len(),
                }),
            )?;
        }
    }
    let reports = match (&report, case.spec.is_some()) {
        (Report::Spec(_), true) => Vec::new(),
        (Report::Safety(r), false) => {
            if r.classes.len() != classes.len() {
                return Err(mismatch(Mismatch::ClassCount {
                    stored: r.classes.len(),
                    recomputed: classes.len(),
                }));
            }
            for (index, (entry, c)) in r.classes.iter().zip(&classes).enumerate() {
                if entry.key != c.key {
                    return Err(mismatch(Mismatch::ClassKey {
                        index,
                        expected: c.key.clone(),
                        found: entry.key.clone(),
                    }));
                }
            }
            r.classes.iter().map(|e| e.report.clone()).collect()
        }
        (_, case_has_spec) => return Err(mismatch(Mismatch::Kind { case_has_spec })),
    };
    Ok(Loaded {
        report,
        case,
        classes,
        reports,
    })
}

/// Networks up to this many subsystems list `class_of` per subsystem in the report; larger
/// ones write it as runs (`class_runs`), so the report stays bounded by the classes.
pub const CLASS_OF_LISTED: usize = 100_000;

/// The report's `class_of` and `class_runs` for `classes` of `n` subsystems: the per-subsystem
/// list up to [`CLASS_OF_LISTED`] (runs empty), else no list and the maximal runs
/// `[first, count, class]` of consecutive subsystems in one class, by `first`. Built from the
/// classes' member lists, without a per-subsystem table beyond the listed size.
pub fn class_of_fields(classes: &[Class], n: usize) -> (Vec<usize>, Vec<[usize; 3]>) {
    if n <= CLASS_OF_LISTED {
        return (class_of(classes, n), Vec::new());
    }
    let mut runs: Vec<[usize; 3]> = Vec::new();
    for (k, c) in classes.iter().enumerate() {
        let mut members = c.members.iter().copied();
        let Some(first) = members.next() else {
            continue;
        };
        let mut run = [first, 1, k];
        for i in members {
            if i == run[0] + run[1] {
                run[1] += 1;
            } else {
                runs.push(run);
                run = [i, 1, k];
            }
        }
        runs.push(run);
    }
    runs.sort_unstable();
    (Vec::new(), runs)
}

/// Subsystem `i`'s class, for every subsystem.
pub fn class_of(classes: &[Class], n: usize) -> Vec<usize> {
    let mut out = vec![0; n];
    for (k, c) in classes.iter().enumerate() {
        for &i in &c.members {
            out[i] = k;
        }
    }
    out
}

/// The subsystem whose trajectories are plotted: the representative of the largest class.
pub fn representative(l: &Loaded) -> usize {
    l.classes
        .iter()
        .max_by_key(|c| c.members.len())
        .map_or(0, |c| c.representative)
}

#[cfg(test)]
mod tests {
    use smallgain_compose::Class;

    #[test]
    fn class_of_is_listed_up_to_the_limit_and_run_length_coded_beyond() {
        let class = |k: usize, members: Vec<usize>| Class {
            key: format!("{k}"),
            representative: members[0],
            members,
        };
        let small = [class(0, vec![0, 2]), class(1, vec![1])];
        assert_eq!(super::class_of_fields(&small, 3), (vec![0, 1, 0], vec![]));
        let n = super::CLASS_OF_LISTED + 10;
        let odd: Vec<usize> = (5..n).collect();
        let big = [class(0, (0..5).collect()), class(1, odd)];
        assert_eq!(
            super::class_of_fields(&big, n),
            (vec![], vec![[0, 5, 0], [5, n - 5, 1]])
        );
        let split = [
            class(0, vec![0, 1, 4]),
            class(1, (2..4).chain(5..n).collect()),
        ];
        let (list, runs) = super::class_of_fields(&split, n);
        assert!(list.is_empty());
        assert_eq!(runs, vec![[0, 2, 0], [2, 2, 1], [4, 1, 0], [5, n - 5, 1]]);
    }

    #[test]
    fn sha256_of_known_texts() {
        assert_eq!(
            super::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            super::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
