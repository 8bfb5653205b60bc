//! Which job runs where and what becomes of it: encodes the jobs once, hands them to ready
//! workers in [`Schedule`] order (a few in flight per worker), counts attempts, re-queues the
//! jobs of a failed worker (charging an attempt only to the one that was running), and fails a
//! job that used up its attempts. Results are idempotent by job id: a job's first valid result
//! counts, later ones are ignored. A dispatcher is made for one batch ([`Dispatcher::new`]) or
//! fed job by job ([`Dispatcher::streaming`], [`Dispatcher::push`]); a fed one hands each result
//! out as it arrives ([`Dispatcher::take_resolved`]) and forgets the job.

use super::events::{Event, Reporter};
use super::handle::{Completed, JobSent, WorkerFault, WorkerHandle};
use super::PoolOptions;
use crate::executor::{JobFailure, JobResult, WorkerStats};
use crate::runtime::schedule::{Schedule, Slot};
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::{JobRequest, JobStatus, Request};
use smallgain_worker::ipc;
use smallgain_worker::payload::{check_key, decode_report, encode_job};
use std::time::{Duration, Instant};

/// A job resolved since the last [`Dispatcher::take_resolved`].
pub struct Resolved {
    /// The job's index (the order it was pushed in, from 0).
    pub index: usize,
    /// The job.
    pub job: SubsystemJob,
    /// Its result.
    pub result: JobResult,
    /// Seconds the worker spent on it (decode, solve, encode); 0 if no worker answered.
    pub worker_seconds: f64,
}

/// The jobs of one `solve_all` (or of a fed stream) and their state.
pub struct Dispatcher {
    jobs: Vec<Option<SubsystemJob>>,
    payloads: Vec<Option<Vec<u8>>>,
    keys: Vec<String>,
    results: Vec<Option<JobResult>>,
    attempts: Vec<u32>,
    resolved: usize,
    schedule: Schedule,
    workers: usize,
    correlation: u64,
    max_attempts: u32,
    job_time_limit: Duration,
    in_flight: usize,
    /// Worker seconds of each job's accepted answer.
    worker_seconds: Vec<f64>,
    /// Jobs resolved and not yet taken (fed dispatchers only).
    fresh: Option<Vec<usize>>,
    /// Results that arrived for a job already resolved (ignored).
    pub duplicates: usize,
}

impl Dispatcher {
    /// Encodes `jobs` (a job that does not encode is the input's fault and resolved at once)
    /// and splits the rest over `opts.workers` slots (fewer if there are fewer jobs), or over
    /// `at_least` slots if that is more (workers already running).
    pub fn new(jobs: &[SubsystemJob], opts: &PoolOptions, at_least: usize) -> Dispatcher {
        let n = jobs.len();
        let mut results: Vec<Option<JobResult>> = vec![None; n];
        let mut resolved = 0;
        let payloads: Vec<Option<Vec<u8>>> = jobs
            .iter()
            .enumerate()
            .map(|(j, job)| match encode_job(job) {
                Ok(p) => Some(p),
                Err(e) => {
                    results[j] = Some(Err(JobFailure::Input(e.to_string())));
                    resolved += 1;
                    None
                }
            })
            .collect();
        let keys: Vec<String> = jobs.iter().map(SubsystemJob::content_key).collect();
        let slots: Vec<Slot> = (0..n)
            .filter(|&j| payloads[j].is_some())
            .map(|j| Slot {
                job: j,
                position: jobs[j].subsystem,
                size: jobs[j].size_hint(),
            })
            .collect();
        let workers = opts.workers.clamp(1, slots.len().max(1)).max(at_least);
        Dispatcher {
            jobs: jobs.iter().cloned().map(Some).collect(),
            payloads,
            keys,
            results,
            attempts: vec![0; n],
            resolved,
            schedule: Schedule::new(&slots, workers),
            workers,
            correlation: 0,
            max_attempts: opts.max_attempts,
            job_time_limit: opts.job_time_limit,
            in_flight: opts.in_flight,
            worker_seconds: vec![0.0; n],
            fresh: None,
            duplicates: 0,
        }
    }

    /// An empty dispatcher for `opts.workers` slots, fed with [`Self::push`].
    pub fn streaming(opts: &PoolOptions) -> Dispatcher {
        let mut d = Dispatcher::new(&[], opts, opts.workers.max(1));
        d.fresh = Some(Vec::new());
        d
    }

    /// Adds a job (queued after the others); returns its index.
    pub fn push(&mut self, job: SubsystemJob) -> usize {
        let j = self.results.len();
        self.keys.push(job.content_key());
        self.attempts.push(0);
        self.worker_seconds.push(0.0);
        self.results.push(None);
        match encode_job(&job) {
            Ok(p) => {
                self.payloads.push(Some(p));
                self.schedule.requeue(j, usize::MAX);
                self.jobs.push(Some(job));
            }
            Err(e) => {
                self.payloads.push(None);
                self.jobs.push(Some(job));
                self.resolve(j, Err(JobFailure::Input(e.to_string())));
            }
        }
        j
    }

    /// The jobs resolved since the last call, each handed out once and then forgotten (fed
    /// dispatchers; empty otherwise).
    pub fn take_resolved(&mut self) -> Vec<Resolved> {
        let Some(fresh) = self.fresh.as_mut() else {
            return Vec::new();
        };
        let fresh = std::mem::take(fresh);
        fresh
            .into_iter()
            .filter_map(|j| {
                let job = self.jobs[j].take()?;
                let result = self.results[j].take()?;
                // Marks it resolved for good (a late duplicate is still recognised).
                self.results[j] = Some(Err(JobFailure::Interrupted));
                self.keys[j] = String::new();
                Some(Resolved {
                    index: j,
                    job,
                    result,
                    worker_seconds: self.worker_seconds[j],
                })
            })
            .collect()
    }

    /// Worker slots to use.
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Jobs resolved so far.
    pub fn resolved(&self) -> usize {
        self.resolved
    }

    /// Jobs in all.
    pub fn total(&self) -> usize {
        self.results.len()
    }

    /// Whether every job is resolved.
    pub fn done(&self) -> bool {
        self.resolved == self.results.len()
    }

    /// Whether no more work can come: every job resolved and the dispatcher not fed (a fed
    /// one may get more jobs at any time).
    pub fn finished(&self) -> bool {
        self.done() && self.fresh.is_none()
    }

    /// Records `r` as job `j`'s result unless it has one; whether it was recorded.
    fn resolve(&mut self, j: usize, r: JobResult) -> bool {
        if self.results[j].is_some() {
            return false;
        }
        self.results[j] = Some(r);
        self.payloads[j] = None;
        self.resolved += 1;
        if let Some(f) = self.fresh.as_mut() {
            f.push(j);
        }
        true
    }

    /// [`Self::resolve`], and tells the reporter.
    fn resolve_and_report(&mut self, j: usize, r: JobResult, rep: &mut Reporter) {
        if self.resolve(j, r) {
            let result = self.results[j].as_ref().expect("just resolved");
            rep.resolved(self.resolved, self.results.len(), j, result);
        }
    }

    /// Sends worker `slot` jobs until it has its share in flight (if it is ready).
    pub fn fill(&mut self, slot: usize, w: &mut WorkerHandle, rep: &mut Reporter) {
        if !w.is_ready() || w.retired {
            return;
        }
        let mut sent = false;
        while w.in_flight() < self.in_flight.max(1) {
            let Some(j) = self.schedule.next_for(slot) else {
                break;
            };
            let Some(payload) = &self.payloads[j] else {
                continue;
            };
            self.attempts[j] += 1;
            self.correlation += 1;
            let job = JobSent {
                job: j,
                attempt: self.attempts[j],
                correlation_id: self.correlation,
                sent_ns: ipc::monotonic_ns(),
            };
            let req = Request::Job(JobRequest {
                job_id: j as u64,
                attempt: job.attempt,
                correlation_id: job.correlation_id,
                content_key: self.keys[j].clone(),
                time_limit_seconds: self.job_time_limit.as_secs_f64(),
                sent_ns: job.sent_ns,
                payload: payload.clone(),
            });
            match w.send_job(&req, job) {
                Ok(()) => sent = true,
                Err(error) => {
                    self.attempts[j] -= 1;
                    self.schedule.requeue(j, usize::MAX);
                    rep.event(Event::SendFailed {
                        slot,
                        error: &error,
                        job: j,
                    });
                    break;
                }
            }
        }
        if sent {
            w.wake();
        }
    }

    /// Counts an answer from worker `slot` (into its `stats`); reports the job if it is
    /// resolved now. `Ok(false)`: a duplicate; `Err`: the payload is garbage or the echoed job key
    /// is not the job's (the worker is replaced and the job retried).
    pub fn accept(
        &mut self,
        c: Completed,
        stats: &mut WorkerStats,
        t_start: Instant,
        rep: &mut Reporter,
    ) -> Result<bool, WorkerFault> {
        let j = c.job;
        if self.results[j].is_some() {
            self.duplicates += 1;
            return Ok(false);
        }
        let r = c.response;
        check_key(&r.content_key, &self.keys[j])
            .map_err(|source| WorkerFault::GarbageResult { job: j, source })?;
        let result = match r.status {
            JobStatus::Solved => {
                let job = self.jobs[j].as_ref().expect("an unresolved job is kept");
                Ok(decode_report(&r.payload, job)
                    .map_err(|source| WorkerFault::GarbageResult { job: j, source })?)
            }
            JobStatus::Rejected { reason } => Err(JobFailure::Input(reason)),
        };
        let t = &r.timings;
        let busy = t.decode_seconds + t.solve_seconds + t.encode_seconds;
        // Delivery counts from the later of the send and the worker becoming free (before that
        // the request waits in the worker's queue, which is pipelining, not IPC).
        let delivery = t.received_ns.saturating_sub(c.sent_ns.max(t.free_since_ns));
        let back = c.received_ns.saturating_sub(t.responded_ns);
        let ipc_s = (delivery + back) as f64 * 1e-9;
        stats.record(busy, ipc_s, t_start.elapsed().as_secs_f64());
        self.worker_seconds[j] = busy;
        self.resolve_and_report(j, result, rep);
        Ok(true)
    }

    /// The jobs of worker `slot`, killed for `fault`: `charged` are its unanswered jobs with
    /// whether they cost an attempt (the running one, and one whose answer was garbage). A job
    /// out of attempts fails; the others are re-queued (returned).
    pub fn worker_failed(
        &mut self,
        slot: usize,
        charged: Vec<(usize, bool)>,
        fault: &WorkerFault,
        rep: &mut Reporter,
    ) -> Vec<usize> {
        let mut requeued = Vec::new();
        for (j, charge) in charged {
            if self.results[j].is_some() {
                continue;
            }
            if !charge {
                self.attempts[j] -= 1;
                self.schedule.requeue(j, slot);
                requeued.push(j);
            } else if self.attempts[j] >= self.max_attempts {
                let failure = JobFailure::Failed {
                    attempts: self.attempts[j],
                    reason: format!("worker {slot} {fault}"),
                };
                rep.event(Event::JobFailed {
                    job: j,
                    failure: &failure,
                });
                self.resolve_and_report(j, Err(failure), rep);
            } else {
                self.schedule.requeue(j, slot);
                requeued.push(j);
            }
        }
        requeued
    }

    /// Fails every queued job (no worker is left to run it).
    pub fn fail_queued(&mut self, reason: &str, rep: &mut Reporter) {
        for j in self.schedule.drain() {
            let failure = JobFailure::Failed {
                attempts: self.attempts[j],
                reason: reason.to_string(),
            };
            self.resolve_and_report(j, Err(failure), rep);
        }
    }

    /// Marks every unresolved job interrupted.
    pub fn interrupt(&mut self) {
        for j in 0..self.results.len() {
            self.resolve(j, Err(JobFailure::Interrupted));
        }
    }

    /// One result per job, in job order.
    pub fn finish(self) -> Vec<JobResult> {
        self.results
            .into_iter()
            .map(|r| r.unwrap_or(Err(JobFailure::Interrupted)))
            .collect()
    }
}
