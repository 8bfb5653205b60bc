//! Which job runs where and what becomes of it: encodes the jobs once, hands them to ready
//! workers in [`Schedule`] order (a few in flight per worker), counts attempts, re-queues the
//! jobs of a failed worker (charging an attempt only to the one that was running), and fails a
//! job that used up its attempts. Results are idempotent by job id: a job's first valid result
//! counts, later ones are ignored.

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

/// The jobs of one `solve_all` and their state.
pub struct Dispatcher<'j> {
    jobs: &'j [SubsystemJob],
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
    /// Results that arrived for a job already resolved (ignored).
    pub duplicates: usize,
}

impl<'j> Dispatcher<'j> {
    /// Encodes `jobs` (a job that does not encode is the input's fault and resolved at once)
    /// and splits the rest over `opts.workers` slots (fewer if there are fewer jobs).
    pub fn new(jobs: &'j [SubsystemJob], opts: &PoolOptions) -> Dispatcher<'j> {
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
        let workers = opts.workers.clamp(1, slots.len().max(1));
        Dispatcher {
            jobs,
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
            duplicates: 0,
        }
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

    /// Records `r` as job `j`'s result unless it has one; whether it was recorded.
    fn resolve(&mut self, j: usize, r: JobResult) -> bool {
        if self.results[j].is_some() {
            return false;
        }
        self.results[j] = Some(r);
        self.resolved += 1;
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
            JobStatus::Solved => Ok(decode_report(&r.payload, &self.jobs[j])
                .map_err(|source| WorkerFault::GarbageResult { job: j, source })?),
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
