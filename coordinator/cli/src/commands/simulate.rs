//! `smallgain simulate`: [`SimulateArgs`] as [`SimulateOptions`].

use crate::cli::SimulateArgs;
use smallgain::case_input::BadInput;
use smallgain::options::SimulateOptions;
use std::num::NonZeroU64;

impl TryFrom<&SimulateArgs> for SimulateOptions {
    type Error = BadInput;

    fn try_from(a: &SimulateArgs) -> Result<SimulateOptions, BadInput> {
        Ok(SimulateOptions {
            report: a.report.clone(),
            runs: NonZeroU64::new(a.runs).ok_or_else(|| {
                BadInput::new("--runs: expected a positive number of runs, found 0")
            })?,
            seed: a.seed,
            threads: a
                .threads
                .map(|t| super::at_least_one("--threads", t))
                .transpose()?,
            latex: a.latex,
            adversarial: a.adversarial,
        })
    }
}
