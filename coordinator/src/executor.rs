//! Where subsystem jobs are solved. `run` hands the executor every class's job and gets one
//! result per job, in job order. The in-process executor solves them one after another on this
//! thread; the worker-process executor (`crate::runtime::WorkerPool`) ships them to worker
//! processes. Only the in-process executor is [`Executor::trusted`]: the pipeline re-proves
//! every other executor's results. This module (the interface, its result types and the in-process executor) depends
//! on nothing of the runtime; the runtime depends on it.

use serde::Serialize;
use smallgain_barrier::{SubsystemJob, SynthesisReport};

/// Why a job has no report.
#[derive(Clone, Debug, PartialEq)]
pub enum JobFailure {
    /// The job is the input's fault (it fails the same way anywhere; never retried).
    Input(String),
    /// The job was tried `attempts` times and failed every time (worker crashed, hung past
    /// the time limit, or answered garbage).
    Failed {
        /// Tries spent.
        attempts: u32,
        /// The last failure.
        reason: String,
    },
    /// The run was interrupted (Ctrl-C) before the job finished.
    Interrupted,
}

impl std::fmt::Display for JobFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JobFailure::Input(e) => write!(f, "{e}"),
            JobFailure::Failed { attempts, reason } => {
                write!(f, "failed after {attempts} attempt(s): {reason}")
            }
            JobFailure::Interrupted => write!(f, "interrupted before it finished"),
        }
    }
}

/// The result of one job.
pub type JobResult = Result<SynthesisReport, JobFailure>;

/// Progress callback: `(done, total, job index, result)`, called as each job finishes (in
/// completion order, which a worker pool does not keep).
pub type Progress<'a> = dyn FnMut(usize, usize, usize, &JobResult) + 'a;

/// Statistics of one worker slot, as written to the `workers` section of report.json (a slot
/// keeps its index over replacements).
#[derive(Clone, Debug, Default, Serialize)]
pub struct WorkerStats {
    /// Worker index (pinned to the `index mod n`-th of the n cores the coordinator may use).
    pub index: usize,
    /// Process ids, one per generation (the first is the original, later ones replacements).
    pub pids: Vec<u32>,
    /// The core the worker pinned itself to (last generation), if pinning succeeded.
    pub core: Option<u32>,
    /// Jobs whose result this worker delivered (and that were counted).
    pub jobs_done: usize,
    /// Seconds the worker spent on jobs (decode + solve + encode, as it measured them).
    pub busy_seconds: f64,
    /// `jobs_done / busy_seconds`.
    pub jobs_per_second: f64,
    /// Mean IPC latency per job: request delivery (coordinator send → worker receive, from when
    /// the worker was free) plus response delivery (worker send → coordinator receive),
    /// measured on the host's monotonic clock.
    pub mean_ipc_latency_seconds: f64,
    /// Replacements spawned for this slot (after a crash, a hang or garbage).
    pub restarts: u32,
    /// Completion times of its jobs, seconds since the run started (for throughput plots).
    pub completions: Vec<f64>,
    /// The host, for an agent of the NATS executor (one entry per agent; `pids` is the
    /// agent's); `None` for a local worker.
    pub host: Option<String>,
    /// The agent's local worker processes (NATS executor only).
    pub agent_workers: Option<u32>,
    /// Sum of IPC latencies (for the mean; not written).
    #[serde(skip)]
    pub ipc_seconds_total: f64,
    /// Each job's IPC latency (for medians in benchmarks; not written).
    #[serde(skip)]
    pub ipc_samples: Vec<f64>,
}

impl WorkerStats {
    /// Counts one delivered job.
    pub fn record(&mut self, busy: f64, ipc: f64, at: f64) {
        self.jobs_done += 1;
        self.busy_seconds += busy;
        self.ipc_seconds_total += ipc;
        self.ipc_samples.push(ipc);
        self.completions.push(at);
        self.jobs_per_second = if self.busy_seconds > 0.0 {
            self.jobs_done as f64 / self.busy_seconds
        } else {
            0.0
        };
        self.mean_ipc_latency_seconds = self.ipc_seconds_total / self.jobs_done as f64;
    }
}

/// Solves subsystem jobs.
pub trait Executor {
    /// Solves every job; returns one result per job, in job order.
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult>;

    /// Per-worker statistics of the last `solve_all` (none for in-process execution).
    fn worker_stats(&self) -> Option<Vec<WorkerStats>> {
        None
    }

    /// Whether the results are computed in this process (and need no re-proof). Every other
    /// executor's results are re-proved by the pipeline before they are used.
    fn trusted(&self) -> bool {
        false
    }
}

/// Solves jobs on the calling thread.
pub struct InProcess;

impl Executor for InProcess {
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult> {
        let mut out = Vec::with_capacity(jobs.len());
        for (k, job) in jobs.iter().enumerate() {
            // A long job says how far it is (SDP solves, CEGIS rounds) every few seconds.
            smallgain_barrier::progress::set_observer(Some(
                smallgain_barrier::progress::stderr_observer(
                    format!(
                        "  job {}/{} (subsystem {})",
                        k + 1,
                        jobs.len(),
                        job.subsystem
                    ),
                    std::time::Duration::from_secs(3),
                ),
            ));
            let r = job.solve().map_err(|e| JobFailure::Input(e.to_string()));
            smallgain_barrier::progress::set_observer(None);
            progress(k + 1, jobs.len(), k, &r);
            out.push(r);
        }
        out
    }

    fn trusted(&self) -> bool {
        true
    }
}
