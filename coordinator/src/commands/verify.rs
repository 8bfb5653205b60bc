//! `smallgain verify DIR/report.json [--case FILE]`: re-checks a report without trusting any
//! stored verdict. The case is resolved and its SHA-256 checked against the report's
//! (`crate::recheck::case`); then the classes, every certificate (re-parsed from its printed
//! text and re-proved by interval branch and bound), every constant, bound and flag are
//! recomputed and the report compared with its recomputation field by field
//! (`crate::recheck::safety`, `crate::recheck::spec`).

use crate::exit::Outcome;
use crate::options::VerifyAgainst;
use crate::recheck::case::{resolve, CaseProblem};
use crate::report::schema::{self, Report};
use std::fmt;
use std::path::Path;

fn input_error(msg: impl fmt::Display) -> anyhow::Result<Outcome> {
    eprintln!("error: {msg}");
    Ok(Outcome::BadInput)
}

/// `smallgain verify`: exit 0 if every check holds, 4 if one fails (or the case is not the one
/// the report was computed for, its files included), 2 for a report that cannot be read (not
/// JSON, another schema, a malformed structure, an unknown or missing field, a case that does
/// not load), 6 if the case file the report names cannot be read (and neither `--case` nor
/// `--embedded-case` was given).
pub fn verify_report(file: &Path, against: &VerifyAgainst) -> anyhow::Result<Outcome> {
    let report = match schema::read(file) {
        Ok(r) => r,
        Err(e) => return input_error(e),
    };
    println!("{}: re-checking every claim", file.display());
    let (case, embedded_case) = match against {
        VerifyAgainst::NamedFile => (None, false),
        VerifyAgainst::File(f) => (Some(f.as_path()), false),
        VerifyAgainst::Embedded => (None, true),
    };
    let used = match resolve(&report, case, embedded_case) {
        Ok(u) => u,
        Err(CaseProblem::OtherCase(why)) => {
            println!("FAILED {why}");
            return Ok(Outcome::Unverified);
        }
        Err(CaseProblem::Missing(why)) => {
            eprintln!("error: {why}");
            return Ok(Outcome::CaseMissing);
        }
        Err(CaseProblem::Bad(why)) => return input_error(why),
    };
    println!("{used}");
    let result = match (&report, used.case.spec.is_some()) {
        (Report::Spec(r), true) => crate::recheck::spec::verify_spec(r, &used),
        (Report::Safety(r), false) => crate::recheck::safety::verify_safety(r, &used),
        (Report::Safety(_), true) => {
            return input_error(format!(
                "{}: the case has a [spec] but the report has no `spec` section",
                file.display()
            ))
        }
        (Report::Spec(_), false) => {
            return input_error(format!(
                "{}: the report has a `spec` section but its case has no [spec]",
                file.display()
            ))
        }
    };
    match result {
        Ok(outcome) => {
            println!("{used}");
            Ok(outcome)
        }
        Err(e) => input_error(format!("{}: {e:#}", file.display())),
    }
}
