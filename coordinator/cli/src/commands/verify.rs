//! `smallgain verify`: which case [`VerifyArgs`] name ([`VerifyAgainst`]).

use crate::cli::VerifyArgs;
use smallgain::options::VerifyAgainst;

impl From<&VerifyArgs> for VerifyAgainst {
    fn from(a: &VerifyArgs) -> VerifyAgainst {
        // clap rejects --case with --embedded-case.
        match (&a.case, a.embedded_case) {
            (Some(f), _) => VerifyAgainst::File(f.clone()),
            (None, true) => VerifyAgainst::Embedded,
            (None, false) => VerifyAgainst::NamedFile,
        }
    }
}
