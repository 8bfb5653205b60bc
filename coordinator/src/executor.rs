//! Where subsystem jobs are solved. `run` hands the executor every class's job and gets one
//! result per job, in job order. The in-process executor solves them one after another on this
//! thread; the worker-process executor (`crate::runtime`) ships them to worker processes.

use crate::runtime::stats::WorkerStats;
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

/// Solves subsystem jobs.
pub trait Executor {
    /// Solves every job; returns one result per job, in job order.
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult>;

    /// Per-worker statistics of the last `solve_all` (none for in-process execution).
    fn worker_stats(&self) -> Option<Vec<WorkerStats>> {
        None
    }
}

/// Solves jobs on the calling thread.
pub struct InProcess;

impl Executor for InProcess {
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult> {
        let mut out = Vec::with_capacity(jobs.len());
        for (k, job) in jobs.iter().enumerate() {
            let r = job.solve().map_err(|e| JobFailure::Input(e.to_string()));
            progress(k + 1, jobs.len(), k, &r);
            out.push(r);
        }
        out
    }
}
