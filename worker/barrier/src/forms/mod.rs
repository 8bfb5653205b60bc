//! Certificate forms beyond the paper's polynomial barrier, and the portfolio that picks among
//! them. Each form certifies one subsystem against internal inputs anywhere in `W` and bounds
//! the probability that the subsystem (stopped at the network's first violation) reaches its
//! unsafe set within the horizon, so the network's union bound (docs/soundness.md) takes any of
//! them.
//!
//! - `sos`: the paper's Lemma 6.1 polynomial barrier ([`crate::synthesis`]).
//! - `tube`: an interval-proved invariant box plus the Gaussian tail over the noise draws
//!   ([`tube`]).
//!
//! The portfolio tries the forms cheapest first (`tube`, then `sos`) and keeps the smallest
//! verified bound.

pub mod tube;

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// One certificate form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Form {
    /// An invariant box proved by interval arithmetic, plus the Gaussian tail.
    Tube,
    /// The paper's polynomial SOS barrier (Lemma 6.1).
    Sos,
}

impl Form {
    /// Every form, cheapest first (the order the portfolio tries them).
    pub const ALL: [Form; 2] = [Form::Tube, Form::Sos];

    /// The form's name as `--forms` and `[synthesis] forms` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Form::Tube => "tube",
            Form::Sos => "sos",
        }
    }
}

impl fmt::Display for Form {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A form name that is not one of [`Form::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown certificate form `{0}`; expected one of: tube, sos")]
pub struct UnknownForm(pub String);

impl FromStr for Form {
    type Err = UnknownForm;
    fn from_str(s: &str) -> Result<Form, UnknownForm> {
        Form::ALL
            .into_iter()
            .find(|f| f.name() == s.trim())
            .ok_or_else(|| UnknownForm(s.trim().to_string()))
    }
}

/// Parses a comma-separated list (`"sos"`, `"tube,sos"`) into the forms in portfolio order,
/// without duplicates.
pub fn parse_forms(list: &str) -> Result<Vec<Form>, UnknownForm> {
    let mut out: Vec<Form> = list
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(Form::from_str)
        .collect::<Result<_, _>>()?;
    out.sort();
    out.dedup();
    if out.is_empty() {
        return Err(UnknownForm(list.to_string()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_in_portfolio_order() {
        assert_eq!(parse_forms("sos").unwrap(), vec![Form::Sos]);
        assert_eq!(
            parse_forms("sos, tube").unwrap(),
            vec![Form::Tube, Form::Sos]
        );
        assert_eq!(parse_forms("tube,tube").unwrap(), vec![Form::Tube]);
        assert!(parse_forms("exp").is_err());
        assert!(parse_forms("").is_err());
    }
}
