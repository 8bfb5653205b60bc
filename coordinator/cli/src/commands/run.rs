//! `smallgain run`: [`RunArgs`] as [`RunOptions`], [`RuntimeArgs`] as [`RuntimeOptions`].

use crate::cli::{Classes, RunArgs, RuntimeArgs};
use smallgain::case_input::BadInput;
use smallgain::options::{
    CacheChoice, Diagnose, ExecutorChoice, Probability, RunOptions, RuntimeOptions,
};
use smallgain::robust::ClassMode;
use smallgain::runtime::nats::NatsTarget;
use std::num::{NonZeroU32, NonZeroUsize};
use std::path::Path;

impl TryFrom<&RuntimeArgs> for RuntimeOptions {
    type Error = BadInput;

    fn try_from(a: &RuntimeArgs) -> Result<RuntimeOptions, BadInput> {
        let target = |url: &str| {
            NatsTarget::new(url, &a.nats_namespace).map_err(|e| BadInput::new(e.to_string()))
        };
        // clap rejects --nats with --workers or --in-process, and --in-process with --workers.
        let executor = match (&a.nats, a.in_process) {
            (Some(url), _) => ExecutorChoice::Nats(target(url)?),
            (None, true) => ExecutorChoice::InProcess,
            (None, false) => ExecutorChoice::Workers(
                a.workers
                    .map(|w| super::at_least_one("--workers", w))
                    .transpose()?,
            ),
        };
        let cache = match (a.cache.as_deref(), a.nats.as_deref()) {
            (None, _) => None,
            (Some(dir), Some(url)) if dir == Path::new("nats") => {
                Some(CacheChoice::Nats(target(url)?))
            }
            (Some(dir), None) if dir == Path::new("nats") => {
                return Err(BadInput::new(
                    "--cache nats needs --nats URL (for a directory named nats, write ./nats)",
                ))
            }
            (Some(dir), _) => Some(CacheChoice::Dir(dir.to_path_buf())),
        };
        Ok(RuntimeOptions {
            executor,
            cache,
            job_timeout: super::seconds("--job-timeout", a.job_timeout)?,
            // Zero tries would solve nothing: at least one, as before.
            max_attempts: NonZeroU32::new(a.max_attempts.max(1)).unwrap_or(NonZeroU32::MIN),
            host: Default::default(),
        })
    }
}

impl TryFrom<&RunArgs> for RunOptions {
    type Error = BadInput;

    fn try_from(a: &RunArgs) -> Result<RunOptions, BadInput> {
        Ok(RunOptions {
            case: a.case.clone(),
            out: a.out.clone(),
            method: super::method(a.method),
            forms: super::forms(a.forms.as_deref())?,
            gain_rounds: a.gain_rounds,
            classes: match a.classes {
                Classes::Exact => ClassMode::Exact,
                Classes::Robust => ClassMode::Robust,
            },
            max_boxes: NonZeroUsize::new(a.max_boxes.max(1)).unwrap_or(NonZeroUsize::MIN),
            runtime: RuntimeOptions::try_from(&a.runtime)?,
            plots: a.plots,
            plot_subsystems: a.plot_subsystems,
            latex: a.latex,
            // clap's value parser already checked the range.
            require: match a.require {
                Some(p) => Some(Probability::new(p).ok_or_else(|| {
                    BadInput::new(format!(
                        "--require: expected a probability in [0, 1], found {p}"
                    ))
                })?),
                None => None,
            },
            diagnose: match (a.diagnose, a.no_diagnose) {
                (true, _) => Diagnose::Always,
                (false, true) => Diagnose::Never,
                (false, false) => Diagnose::WhenTrivial,
            },
            budget: a
                .budget
                .map(|b| super::seconds("--budget", b))
                .transpose()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};
    use clap::Parser;

    fn options(args: &[&str]) -> Result<RunOptions, BadInput> {
        let cli = Cli::try_parse_from(["smallgain", "run"].iter().chain(args)).expect("parses");
        let Command::Run(a) = cli.command else {
            panic!("run")
        };
        RunOptions::try_from(&a)
    }

    #[test]
    fn the_runtime_flags_become_one_choice() {
        let o = options(&[]).expect("defaults");
        assert_eq!(o.runtime.executor, ExecutorChoice::Workers(None));
        assert_eq!(o.runtime.cache, None);
        assert_eq!(o.diagnose, Diagnose::WhenTrivial);
        let o = options(&["--in-process", "--cache", "c", "--no-diagnose"]).expect("ok");
        assert_eq!(o.runtime.executor, ExecutorChoice::InProcess);
        assert_eq!(o.runtime.cache, Some(CacheChoice::Dir("c".into())));
        assert_eq!(o.diagnose, Diagnose::Never);
        let o = options(&["--nats", "nats://h:4222", "--cache", "nats"]).expect("ok");
        let t = NatsTarget::new("nats://h:4222", "smallgain").expect("target");
        assert_eq!(o.runtime.executor, ExecutorChoice::Nats(t.clone()));
        assert_eq!(o.runtime.cache, Some(CacheChoice::Nats(t)));
        let o = options(&["--cache", "./nats"]).expect("a directory named nats");
        assert_eq!(o.runtime.cache, Some(CacheChoice::Dir("./nats".into())));
    }

    #[test]
    fn unusable_flags_are_bad_input() {
        let e = |args: &[&str]| options(args).expect_err("rejected").to_string();
        assert_eq!(e(&["--workers", "0"]), "--workers: expected at least 1");
        assert!(e(&["--job-timeout", "0"]).starts_with("--job-timeout:"));
        assert!(e(&["--budget", "0"]).starts_with("--budget:"));
        assert!(e(&["--budget=-3"]).starts_with("--budget:"));
        assert!(e(&["--cache", "nats"]).starts_with("--cache nats needs --nats"));
        assert!(e(&["--forms", "tube,bogus"]).starts_with("--forms:"));
        assert!(e(&["--nats", "nats://h", "--nats-namespace", "a.b"]).contains("a.b"));
    }
}
