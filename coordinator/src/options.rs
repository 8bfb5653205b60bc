//! The commands' options as typed, validated values. The library never reads command-line
//! text: the `smallgain` binary (`coordinator/cli`) parses its flags with clap and converts
//! them into these types (rejecting what does not fit, as bad input), and the Python front
//! (`python/`) builds them directly. A value of these types is already checked: a positive
//! timeout, a probability in [0, 1], a NATS namespace that names streams.

use crate::pipeline::Host;
use crate::robust::ClassMode;
use crate::runtime::nats::NatsTarget;
use smallgain_barrier::forms::Form;
use smallgain_model::ControllerMethod;
use std::num::{NonZeroU32, NonZeroU64, NonZeroUsize};
use std::path::PathBuf;
use std::time::Duration;

/// A probability in [0, 1] (`run --require P`).
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
pub struct Probability(f64);

impl Probability {
    /// `p` if it is a probability (finite, in [0, 1]).
    pub fn new(p: f64) -> Option<Probability> {
        (0.0..=1.0).contains(&p).then_some(Probability(p))
    }

    /// The number.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// `v` seconds as a duration, if `v` is a positive finite number (`--job-timeout`,
/// `--ack-wait`).
pub fn positive_seconds(v: f64) -> Option<Duration> {
    (v.is_finite() && v > 0.0)
        .then(|| Duration::try_from_secs_f64(v).ok())
        .flatten()
}

/// Where `run` solves the jobs it did not find in the cache.
#[derive(Clone, Debug, PartialEq)]
pub enum ExecutorChoice {
    /// On this thread (debugging).
    InProcess,
    /// On local worker processes: this many (`None`: one per available core).
    Workers(Option<NonZeroUsize>),
    /// On the agents of other hosts through this NATS JetStream server (`run --nats`).
    Nats(NatsTarget),
}

/// Where `run` keeps job results between runs.
#[derive(Clone, Debug, PartialEq)]
pub enum CacheChoice {
    /// A directory (`--cache DIR`).
    Dir(PathBuf),
    /// The JetStream KV bucket of this server and namespace (`--cache nats`).
    Nats(NatsTarget),
}

/// How `run` executes its jobs.
#[derive(Clone, Debug)]
pub struct RuntimeOptions {
    /// The executor.
    pub executor: ExecutorChoice,
    /// The result cache (`None`: none).
    pub cache: Option<CacheChoice>,
    /// Wall-clock limit of one job on a worker (a worker past it is replaced).
    pub job_timeout: Duration,
    /// Tries per job before it is reported failed.
    pub max_attempts: NonZeroU32,
    /// What a host embedding the library adds (the command line: nothing).
    pub host: Host,
}

/// The default job timeout (`--job-timeout`).
pub const DEFAULT_JOB_TIMEOUT: Duration = Duration::from_secs(600);
/// The default tries per job (`--max-attempts`).
pub const DEFAULT_MAX_ATTEMPTS: NonZeroU32 = NonZeroU32::new(3).expect("3 is not 0");

impl Default for RuntimeOptions {
    /// Local worker processes, one per core; no cache; the command line's defaults.
    fn default() -> RuntimeOptions {
        RuntimeOptions {
            executor: ExecutorChoice::Workers(None),
            cache: None,
            job_timeout: DEFAULT_JOB_TIMEOUT,
            max_attempts: DEFAULT_MAX_ATTEMPTS,
            host: Host::default(),
        }
    }
}

impl RuntimeOptions {
    /// Threads a run may use beside the executor's own (the robust clustering's solves): one
    /// in-process, else the worker count (one per core by default).
    pub fn threads(&self) -> usize {
        match &self.executor {
            ExecutorChoice::InProcess => 1,
            ExecutorChoice::Workers(Some(w)) => w.get(),
            ExecutorChoice::Workers(None) | ExecutorChoice::Nats(_) => {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            }
        }
    }

    /// Whether the jobs are solved on this thread.
    pub fn in_process(&self) -> bool {
        self.executor == ExecutorChoice::InProcess
    }
}

/// When `run` diagnoses the result (`--diagnose`, `--no-diagnose`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Diagnose {
    /// Briefly, when the bound of a complete run is trivial (default).
    #[default]
    WhenTrivial,
    /// Always, in full.
    Always,
    /// Never (no extra solves).
    Never,
}

/// `smallgain run`'s options.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The case file (`None`: the embedded room network).
    pub case: Option<PathBuf>,
    /// The output directory of report.json.
    pub out: PathBuf,
    /// The controller method, overriding the case's `[synthesis] method`.
    pub method: Option<ControllerMethod>,
    /// The certificate forms to try, overriding `[synthesis] forms` (never empty).
    pub forms: Option<Vec<Form>>,
    /// Rounds of the small-gain loop (0: never re-solve).
    pub gain_rounds: usize,
    /// How subsystems share certificates.
    pub classes: ClassMode,
    /// Robust classes: at most this many parameter boxes.
    pub max_boxes: NonZeroUsize,
    /// How the jobs are executed.
    pub runtime: RuntimeOptions,
    /// Also write the plots.
    pub plots: bool,
    /// Subsystems drawn in the network trajectory plot.
    pub plot_subsystems: usize,
    /// Also write DIR/tables.tex.
    pub latex: bool,
    /// Exit 5 when the proved P(satisfy) is below this (overrides the case's `require`).
    pub require: Option<Probability>,
    /// When to diagnose the result.
    pub diagnose: Diagnose,
    /// The time budget of the synthesis passes (`--budget`; `None`: the case's `[synthesis]
    /// budget`, else [`DEFAULT_BUDGET`]): no further pass starts after it, running jobs finish.
    pub budget: Option<std::time::Duration>,
}

/// The default time budget of `run`'s synthesis passes (`--budget`, `[synthesis] budget`).
pub const DEFAULT_BUDGET: std::time::Duration = std::time::Duration::from_secs(60);

impl RunOptions {
    /// The run's time budget: `--budget`, else the case's `[synthesis] budget`, else
    /// [`DEFAULT_BUDGET`].
    pub fn budget_for(&self, case: &smallgain_model::Case) -> std::time::Duration {
        self.budget
            .or_else(|| case.synthesis.budget.and_then(positive_seconds))
            .unwrap_or(DEFAULT_BUDGET)
    }
}

/// The default largest number of parameter boxes (`--max-boxes`).
pub const DEFAULT_MAX_BOXES: NonZeroUsize = NonZeroUsize::new(64).expect("64 is not 0");

impl RunOptions {
    /// The command line's defaults for `case` (`None`: the embedded room) written to `out`.
    pub fn new(case: Option<PathBuf>, out: PathBuf) -> RunOptions {
        RunOptions {
            case,
            out,
            method: None,
            forms: None,
            gain_rounds: crate::gain_loop::DEFAULT_ROUNDS,
            classes: ClassMode::default(),
            max_boxes: DEFAULT_MAX_BOXES,
            runtime: RuntimeOptions::default(),
            plots: false,
            plot_subsystems: crate::figures::DEFAULT_SUBSYSTEMS,
            latex: false,
            require: None,
            diagnose: Diagnose::default(),
            budget: None,
        }
    }
}

/// `smallgain csbc`'s options.
#[derive(Clone, Debug)]
pub struct CsbcOptions {
    /// The case file (`None`: the embedded room network).
    pub case: Option<PathBuf>,
    /// The subsystems solved.
    pub which: Which,
    /// The controller method, overriding the case's.
    pub method: Option<ControllerMethod>,
    /// The certificate forms to try, overriding the case's (never empty).
    pub forms: Option<Vec<Form>>,
    /// JSON (docs/csbc-schema.md) instead of text.
    pub json: bool,
}

/// Which subsystems `csbc` solves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// This one (0-based).
    One(usize),
    /// Every subsystem: one representative per class of identical subsystems is solved, and
    /// its certificate covers the class.
    All,
}

/// `smallgain simulate`'s options.
#[derive(Clone, Debug)]
pub struct SimulateOptions {
    /// The report (DIR/report.json).
    pub report: PathBuf,
    /// Monte Carlo runs.
    pub runs: NonZeroU64,
    /// The seed (results depend on it only, not on the thread count).
    pub seed: u64,
    /// Threads (`None`: one per core).
    pub threads: Option<NonZeroUsize>,
    /// Also write DIR/tables.tex.
    pub latex: bool,
    /// The stress test: every subsystem's internal inputs and parameters at the corner worst
    /// for its certificate.
    pub adversarial: bool,
}

/// Which case `verify` checks a report against.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum VerifyAgainst {
    /// The case file the report names (its SHA-256 must match).
    NamedFile,
    /// This case file (likewise).
    File(PathBuf),
    /// The copy of the case embedded in the report (its hash checked).
    Embedded,
}

/// `smallgain export --to`: the file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportTarget {
    /// JSON.
    Json,
    /// A MATLAB function file.
    Matlab,
    /// Julia (DynamicPolynomials).
    Julia,
    /// sympy.
    Sympy,
    /// C.
    C,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_and_timeouts_are_checked() {
        assert_eq!(Probability::new(0.5).map(Probability::get), Some(0.5));
        assert!(Probability::new(0.0).is_some() && Probability::new(1.0).is_some());
        assert!(Probability::new(1.5).is_none() && Probability::new(-0.1).is_none());
        assert!(Probability::new(f64::NAN).is_none());
        assert_eq!(positive_seconds(2.5), Some(Duration::from_millis(2500)));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            assert_eq!(positive_seconds(bad), None, "{bad}");
        }
    }

    #[test]
    fn the_defaults_are_the_command_lines() {
        let o = RunOptions::new(None, "out".into());
        assert_eq!(o.runtime.job_timeout, Duration::from_secs(600));
        assert_eq!(o.runtime.max_attempts.get(), 3);
        assert_eq!(o.max_boxes.get(), 64);
        assert_eq!(o.diagnose, Diagnose::WhenTrivial);
        assert_eq!(o.classes, ClassMode::Robust);
        assert!(!o.runtime.in_process());
        let in_process = RuntimeOptions {
            executor: ExecutorChoice::InProcess,
            ..RuntimeOptions::default()
        };
        assert_eq!(in_process.threads(), 1);
    }
}
