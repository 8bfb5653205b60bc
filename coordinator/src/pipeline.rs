//! The one way a run solves its jobs, for safety cases and `[spec]` cases alike: the jobs
//! (one per class, or per (partition set, class)) are looked up in the `--cache`, the rest go
//! to the executor (`--workers N` worker processes or `--in-process`), the results are stored
//! back in the cache and collected into one synthesis report per job (a job that failed every
//! attempt, or was interrupted, counts as "no certificate", bound 1). The small-gain loop
//! re-solves through the same executor.
//!
//! Every result this process did not compute itself — a cache entry, or an answer of an
//! executor that is not [`Executor::trusted`] (worker processes, later other hosts) — is
//! re-proved by [`admit`] against this process's own copy of the job before it is used
//! (`smallgain_barrier::reprove`: the certificate re-parsed, every condition re-proved, the
//! max form, gain and bound recomputed). A result that fails is discarded, reported on stderr
//! and in the report's `execution.rejected`, and solved again: a cache entry by the executor, a
//! worker's answer in-process. An answer without a verified certificate has nothing to re-prove
//! and supports only the trivial bound 1: it is used as it is, but listed on stderr and in
//! `execution.declined`, so a worker that declines is seen.

use crate::cache::Cache;
use crate::case_input::BadInput;
use crate::executor::{Executor, InProcess, JobFailure, JobResult, Progress};
use crate::exit::Outcome;
use crate::gain_loop::{tighten_gains, GainRound};
use crate::options::{ExecutorChoice, RuntimeOptions};
use crate::report::schema::safety::Executor as ExecutorKind;
use crate::report::schema::safety::{RejectedResult, ResultSource};
use crate::report::schema::{Execution, Status, Worker};
use crate::runtime::nats::dispatcher::NatsExecutor;
use crate::runtime::stats::WorkerStats;
use crate::runtime::{PoolOptions, WorkerPool, WorkerProgram};
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::{Class, NetworkBound};
use smallgain_model::Case;
use std::io::IsTerminal;
use std::sync::Arc;
use std::time::Instant;

/// What a host that embeds the library (the Python extension) adds to a run; the command line
/// leaves it empty.
#[derive(Clone, Default)]
pub struct Host {
    /// What starts a worker process, if not this executable's `worker` subcommand.
    pub worker_program: Option<WorkerProgram>,
    /// Told `(done, total)` as each job the executor solves finishes, whatever stderr is.
    pub progress: Option<Arc<dyn Fn(usize, usize) + Send + Sync>>,
}

impl std::fmt::Debug for Host {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Host")
            .field("worker_program", &self.worker_program)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// The cache and the executor of a run.
pub struct Pipeline {
    executor: Box<dyn Executor>,
    cache: Option<Cache>,
    in_process: bool,
    /// One progress line per finished job (in-process, or stderr is not a terminal; on a
    /// terminal the worker pool draws a progress bar instead).
    lines: bool,
    /// What the re-proof of outside results found so far.
    reproofs: Reproofs,
    /// The host's progress observer.
    observer: Option<Arc<dyn Fn(usize, usize) + Send + Sync>>,
}

/// The re-proofs of a run: how many, how long, and the results rejected.
#[derive(Default)]
struct Reproofs {
    /// Results re-proved.
    checked: usize,
    /// Seconds spent re-proving.
    seconds: f64,
    /// The results that failed.
    rejected: Vec<RejectedResult>,
    /// The answers without a verified certificate (nothing to re-prove; bound 1).
    declined: Vec<RejectedResult>,
}

/// Re-proves `report`, job `k`'s result from `source`, against `job` (this process's own copy):
/// the report to use, or `None` (recorded in `log` and on stderr) if it must be discarded.
fn admit(
    k: usize,
    job: &SubsystemJob,
    mut report: SynthesisReport,
    source: ResultSource,
    log: &mut Reproofs,
) -> Option<SynthesisReport> {
    let t0 = Instant::now();
    let verdict = smallgain_barrier::reprove(job, &mut report);
    log.checked += 1;
    log.seconds += t0.elapsed().as_secs_f64();
    match verdict {
        Ok(()) => {
            if let Some(reason) = without_certificate(&report) {
                eprintln!(
                    "warning: job {k} (subsystem {}): the {source} answered without a verified \
                     certificate ({reason}); nothing to re-prove, counted with bound 1",
                    job.subsystem
                );
                log.declined.push(RejectedResult {
                    job: k,
                    subsystem: job.subsystem,
                    key: job.content_key(),
                    source,
                    reason,
                });
            }
            Some(report)
        }
        Err(why) => {
            let again = match source {
                ResultSource::Cache => "solving it again",
                ResultSource::Worker => "solving it in-process",
            };
            eprintln!(
                "warning: job {k} (subsystem {}): result from {source} rejected: {why}; {again}",
                job.subsystem
            );
            log.rejected.push(RejectedResult {
                job: k,
                subsystem: job.subsystem,
                key: job.content_key(),
                source,
                reason: why.to_string(),
            });
            None
        }
    }
}

/// Why `report` has no verified certificate (`None`: it has one).
fn without_certificate(report: &SynthesisReport) -> Option<String> {
    match &report.outcome {
        SynthesisOutcome::Verified { .. } => None,
        SynthesisOutcome::NoCertificate { reason } => Some(format!("no certificate: {reason}")),
        SynthesisOutcome::Unverified { reason, .. } => {
            Some(format!("a certificate it did not verify: {reason}"))
        }
    }
}

/// An executor whose untrusted results go through [`admit`]; a rejected one is solved again
/// in-process. Itself trusted.
struct Reproving<'a> {
    inner: &'a mut dyn Executor,
    log: &'a mut Reproofs,
    /// `positions[k]`: the index a rejection of the `k`-th job is recorded under (its index in
    /// the caller's batch); `None`: `k`.
    positions: Option<&'a [usize]>,
}

impl Executor for Reproving<'_> {
    /// The executor's results are re-proved on a thread of their own as they arrive (each
    /// finished job's result is cloned from the progress callback), so the re-proofs overlap
    /// with the workers' solving instead of following it. Whatever the thread admitted is a
    /// certificate re-proved against this process's copy of job `k`; a result the thread did
    /// not see (or a thread that failed) is re-proved here afterwards, as before.
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult> {
        if self.inner.trusted() {
            return self.inner.solve_all(jobs, progress);
        }
        let positions = self.positions;
        let at = |k: usize| positions.map_or(k, |p| p[k]);
        let (tx, rx) = std::sync::mpsc::channel::<(usize, SynthesisReport)>();
        let inner = &mut *self.inner;
        let (out, early) = std::thread::scope(|scope| {
            let checker = scope.spawn(move || {
                let mut log = Reproofs::default();
                let mut admitted: Vec<Option<Option<SynthesisReport>>> = vec![None; jobs.len()];
                for (k, report) in rx {
                    let verdict = admit(at(k), &jobs[k], report, ResultSource::Worker, &mut log);
                    admitted[k] = Some(verdict);
                }
                (admitted, log)
            });
            let mut forward = |done: usize, total: usize, k: usize, r: &JobResult| {
                if let (Ok(report), true) = (r, k < jobs.len()) {
                    // A closed channel (the thread is gone) leaves the result to the check below.
                    let _ = tx.send((k, report.clone()));
                }
                progress(done, total, k, r);
            };
            let out = inner.solve_all(jobs, &mut forward);
            drop(tx);
            (out, checker.join().ok())
        });
        let (mut admitted, log) = early.unwrap_or_default();
        self.log.checked += log.checked;
        self.log.seconds += log.seconds;
        let first = self.log.rejected.len();
        self.log.rejected.extend(log.rejected);
        let first_declined = self.log.declined.len();
        self.log.declined.extend(log.declined);
        admitted.resize(jobs.len(), None);
        let results = jobs
            .iter()
            .zip(out)
            .zip(admitted)
            .enumerate()
            .map(|(k, ((job, r), early))| {
                let report = r?;
                let verdict = match early {
                    Some(v) => v,
                    None => admit(at(k), job, report, ResultSource::Worker, self.log),
                };
                match verdict {
                    Some(r) => Ok(r),
                    None => job.solve().map_err(|e| JobFailure::Input(e.to_string())),
                }
            })
            .collect();
        // This batch's rejections in job order, as when the re-proofs followed the batch (the
        // thread sees results in completion order, which the workers do not keep).
        self.log.rejected[first..].sort_by_key(|r| r.job);
        self.log.declined[first_declined..].sort_by_key(|r| r.job);
        results
    }

    fn worker_stats(&self) -> Option<Vec<WorkerStats>> {
        self.inner.worker_stats()
    }

    fn trusted(&self) -> bool {
        true
    }
}

/// What [`Pipeline::solve`] got back.
pub struct Solved {
    /// One result per job, in job order.
    pub results: Vec<JobResult>,
    /// Jobs answered by the cache.
    pub from_cache: usize,
    /// Jobs sent to the executor.
    pub sent: usize,
    /// Per-worker statistics (none in-process).
    pub workers: Option<Vec<WorkerStats>>,
}

/// The results as synthesis reports, one per job.
pub struct Collected {
    /// The reports; a job without one has a "not solved" no-certificate report.
    pub reports: Vec<SynthesisReport>,
    /// Why a job has no solved report.
    pub failures: Vec<Option<String>>,
    /// Jobs that failed after every attempt.
    pub failed: usize,
    /// Jobs not finished because of Ctrl-C.
    pub interrupted: usize,
    /// Jobs sent to the executor / answered by the cache.
    sent: usize,
    from_cache: usize,
}

/// A finished job's progress line: `(done, total, job index, result)`.
pub type ProgressLine<'a> = dyn FnMut(usize, usize, usize, &JobResult) + 'a;

impl Pipeline {
    /// Opens the cache and starts the executor the options ask for. A cache directory that
    /// cannot be created is bad input.
    pub fn open(rt: &RuntimeOptions) -> anyhow::Result<Pipeline> {
        let cache = Cache::from_choice(rt.cache.as_ref())
            .map_err(|e| BadInput::new(format!("cache directory {e}")))?;
        let executor: Box<dyn Executor> = match &rt.executor {
            ExecutorChoice::InProcess => Box::new(InProcess),
            ExecutorChoice::Nats(target) => Box::new(NatsExecutor::connect(target.clone())?),
            ExecutorChoice::Workers(workers) => {
                Box::new(WorkerPool::new(pool_options(rt, *workers))?)
            }
        };
        let in_process = rt.in_process();
        Ok(Pipeline {
            executor,
            cache,
            in_process,
            lines: in_process || !std::io::stderr().is_terminal(),
            reproofs: Reproofs::default(),
            observer: rt.host.progress.clone(),
        })
    }

    /// Solves `jobs`: cached results first (each re-proved; one that fails is solved like a
    /// miss), the rest on the executor (results re-proved unless the executor is trusted, and
    /// stored back in the cache). `progress` gets the job's index in `jobs`.
    pub fn solve(&mut self, jobs: &[SubsystemJob], progress: &mut ProgressLine) -> Solved {
        let cache = self.cache.as_ref();
        let log = &mut self.reproofs;
        let mut results: Vec<Option<JobResult>> = jobs
            .iter()
            .enumerate()
            .map(|(k, j)| {
                let cached = cache.and_then(|c| c.get(j))?;
                admit(k, j, cached, ResultSource::Cache, log).map(Ok)
            })
            .collect();
        let from_cache = results.iter().filter(|r| r.is_some()).count();
        let todo: Vec<usize> = (0..jobs.len()).filter(|&k| results[k].is_none()).collect();
        let todo_jobs: Vec<SubsystemJob> = todo.iter().map(|&k| jobs[k].clone()).collect();
        let lines = self.lines;
        let observer = self.observer.clone();
        let mut local = |done: usize, total: usize, l: usize, r: &JobResult| {
            if let Some(o) = &observer {
                o(done, total);
            }
            if lines {
                progress(done, total, todo[l], r);
            }
        };
        let mut executor = Reproving {
            inner: self.executor.as_mut(),
            log,
            positions: Some(&todo),
        };
        let solved = executor.solve_all(&todo_jobs, &mut local);
        let workers = executor.worker_stats();
        for (&k, r) in todo.iter().zip(solved) {
            if let (Ok(report), Some(c)) = (&r, cache) {
                if let Err(e) = c.put(&jobs[k], report) {
                    eprintln!("warning: cache: {e}");
                }
            }
            results[k] = Some(r);
        }
        eprintln!(
            "{} job(s): {} sent to the executor, {} from cache",
            jobs.len(),
            todo.len(),
            from_cache
        );
        self.report_reproofs();
        Solved {
            results: results
                .into_iter()
                .map(|r| r.unwrap_or(Err(JobFailure::Interrupted)))
                .collect(),
            from_cache,
            sent: todo.len(),
            workers,
        }
    }

    /// One stderr line on the re-proofs so far (none if there were none).
    fn report_reproofs(&self) {
        let r = &self.reproofs;
        if r.checked > 0 {
            eprintln!(
                "re-proved {} result(s) from workers or the cache in {:.3} s: {} rejected, {} \
                 without a certificate (not re-proved, bound 1)",
                r.checked,
                r.seconds,
                r.rejected.len(),
                r.declined.len()
            );
        }
    }

    /// The small-gain loop (`crate::gain_loop`) on this pipeline's executor.
    pub fn tighten_gains(
        &mut self,
        case: &Case,
        classes: &[Class],
        jobs: &mut [SubsystemJob],
        reports: &mut [SynthesisReport],
        rounds: usize,
    ) -> (NetworkBound, Vec<GainRound>) {
        let before = self.reproofs.checked;
        let mut executor = Reproving {
            inner: self.executor.as_mut(),
            log: &mut self.reproofs,
            positions: None,
        };
        let out = tighten_gains(case, classes, jobs, reports, &mut executor, rounds);
        if self.reproofs.checked > before {
            self.report_reproofs();
        }
        out
    }

    /// The report's `execution` section for `collected`.
    pub fn execution(&self, collected: &Collected) -> Execution {
        Execution {
            executor: if self.in_process {
                ExecutorKind::InProcess
            } else {
                ExecutorKind::Workers
            },
            jobs: collected.reports.len(),
            solved: collected
                .sent
                .saturating_sub(collected.failed + collected.interrupted),
            from_cache: collected.from_cache,
            failed: collected.failed,
            interrupted: collected.interrupted,
            rejected: self.reproofs.rejected.clone(),
            declined: self.reproofs.declined.clone(),
        }
    }
}

/// The worker pool's options: `workers` processes (`None`: the pool's default, one per core).
fn pool_options(rt: &RuntimeOptions, workers: Option<std::num::NonZeroUsize>) -> PoolOptions {
    let mut opts = PoolOptions::default();
    if let Some(w) = workers {
        opts.workers = w.get();
    }
    opts.job_time_limit = rt.job_timeout;
    opts.max_attempts = rt.max_attempts.get();
    opts.worker_program = rt.host.worker_program.clone();
    opts
}

impl Solved {
    /// One report per job. An input error of a job is bad input (it fails the same way
    /// anywhere); a job that failed every attempt is reported (`error: <what>: …`, `what`
    /// names job `k`) and, like an interrupted one, gets a no-certificate report.
    pub fn collect(
        self,
        jobs: &[SubsystemJob],
        what: &dyn Fn(usize) -> String,
    ) -> Result<Collected, BadInput> {
        let n = self.results.len();
        let mut c = Collected {
            reports: Vec::with_capacity(n),
            failures: Vec::with_capacity(n),
            failed: 0,
            interrupted: 0,
            sent: self.sent,
            from_cache: self.from_cache,
        };
        for (k, r) in self.results.into_iter().enumerate() {
            match r {
                Ok(report) => {
                    c.reports.push(report);
                    c.failures.push(None);
                }
                Err(JobFailure::Input(e)) => return Err(BadInput(e)),
                Err(f) => {
                    if matches!(f, JobFailure::Interrupted) {
                        c.interrupted += 1;
                    } else {
                        c.failed += 1;
                        eprintln!("error: {}: {f}", what(k));
                    }
                    c.failures.push(Some(f.to_string()));
                    c.reports.push(not_solved(jobs[k].subsystem, &f));
                }
            }
        }
        Ok(c)
    }
}

/// No certificate for this job: its subsystems count with the trivial bound.
fn not_solved(subsystem: usize, f: &JobFailure) -> SynthesisReport {
    SynthesisReport {
        subsystem,
        outcome: SynthesisOutcome::NoCertificate {
            reason: format!("not solved: {f}"),
        },
        solves: 0,
        synthesis_seconds: 0.0,
        verification_seconds: 0.0,
    }
}

impl Collected {
    /// The report's `status`: `complete`, `incomplete` (some jobs failed) or `partial`
    /// (interrupted).
    pub fn status(&self) -> Status {
        if self.interrupted > 0 {
            Status::Partial
        } else if self.failed > 0 {
            Status::Incomplete
        } else {
            Status::Complete
        }
    }

    /// How the run ended: interrupted (130), jobs failed (1), else by the certificates.
    pub fn outcome(&self) -> Outcome {
        if self.interrupted > 0 {
            Outcome::Interrupted
        } else if self.failed > 0 {
            Outcome::Failed
        } else {
            Outcome::of_reports(&self.reports)
        }
    }
}

/// The report's `workers` entries of the pool's statistics.
pub fn worker_entries(stats: &[WorkerStats]) -> Vec<Worker> {
    stats
        .iter()
        .map(|w| Worker {
            index: w.index,
            pids: w.pids.clone(),
            core: w.core,
            jobs_done: w.jobs_done,
            busy_seconds: w.busy_seconds,
            jobs_per_second: w.jobs_per_second,
            mean_ipc_latency_seconds: w.mean_ipc_latency_seconds,
            restarts: w.restarts,
            completions: w.completions.clone(),
            host: w.host.clone(),
            agent_workers: w.agent_workers,
        })
        .collect()
}
