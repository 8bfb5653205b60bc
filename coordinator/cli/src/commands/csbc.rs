//! `smallgain csbc`: [`CsbcArgs`] as [`CsbcOptions`].

use crate::cli::CsbcArgs;
use smallgain::case_input::BadInput;
use smallgain::options::{CsbcOptions, Which};

impl TryFrom<&CsbcArgs> for CsbcOptions {
    type Error = BadInput;

    fn try_from(a: &CsbcArgs) -> Result<CsbcOptions, BadInput> {
        Ok(CsbcOptions {
            case: a.case.clone(),
            // clap rejects --all with --subsystem.
            which: if a.all {
                Which::All
            } else {
                Which::One(a.subsystem)
            },
            method: super::method(a.method),
            forms: super::forms(a.forms.as_deref())?,
            json: a.json,
        })
    }
}
