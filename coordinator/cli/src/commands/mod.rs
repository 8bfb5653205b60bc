//! The clap arguments (`crate::cli`) as the library's typed options (`smallgain::options`),
//! one file per subcommand that has options to convert: every flag is checked here, once,
//! and what does not fit is bad input (`error: …`, exit 2), so the library never sees a
//! string it must parse again. What several subcommands share is here.

pub mod agent;
pub mod csbc;
pub mod export;
pub mod run;
pub mod simulate;
pub mod verify;
pub mod worker;

use crate::cli::Method;
use smallgain::case_input::BadInput;
use smallgain_barrier::forms::{parse_forms, Form};
use smallgain_model::ControllerMethod;

/// `--method`, if given.
pub fn method(m: Option<Method>) -> Option<ControllerMethod> {
    m.map(Into::into)
}

/// `--forms LIST`, if given: the forms, never empty.
pub fn forms(list: Option<&str>) -> Result<Option<Vec<Form>>, BadInput> {
    list.map(|l| parse_forms(l).map_err(|e| BadInput::new(format!("--forms: {e}"))))
        .transpose()
}

/// `flag`'s value `v` as a duration: a positive number of seconds.
pub fn seconds(flag: &str, v: f64) -> Result<std::time::Duration, BadInput> {
    smallgain::options::positive_seconds(v)
        .ok_or_else(|| BadInput::new(format!("{flag}: expected a positive number of seconds")))
}

/// `flag`'s value `v`, at least 1.
pub fn at_least_one(flag: &str, v: usize) -> Result<std::num::NonZeroUsize, BadInput> {
    std::num::NonZeroUsize::new(v)
        .ok_or_else(|| BadInput::new(format!("{flag}: expected at least 1")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_and_numbers_are_checked_here() {
        assert_eq!(forms(None).expect("none"), None);
        assert_eq!(
            forms(Some("sos,tube")).expect("two"),
            Some(vec![Form::Tube, Form::Sos])
        );
        let e = forms(Some("bogus")).expect_err("unknown form");
        assert!(e.to_string().starts_with("--forms: "), "{e}");
        assert!(seconds("--job-timeout", 0.0).is_err());
        assert_eq!(seconds("--x", 1.5).expect("ok").as_millis(), 1500);
        assert_eq!(
            at_least_one("--workers", 0).expect_err("0").to_string(),
            "--workers: expected at least 1"
        );
    }
}
