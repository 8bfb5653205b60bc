//! Where subsystem jobs are solved. `run` hands the executor every class's job and gets one
//! result per job, in order. The in-process executor solves them one after another on this
//! thread; the worker-process executor (issue 5) ships them to worker processes.

use smallgain_worker::barrier::{SubsystemJob, SynthesisReport};

/// The result of one job: a report, or the reason the job could not be run (input error or,
/// for worker processes, a job that failed every retry).
pub type JobResult = Result<SynthesisReport, String>;

/// Solves subsystem jobs.
pub trait Executor {
    /// Solves every job; `progress(done, total, result)` is called as each finishes.
    fn solve_all(
        &mut self,
        jobs: &[SubsystemJob],
        progress: &mut dyn FnMut(usize, usize, &SubsystemJob, &JobResult),
    ) -> Vec<JobResult>;
}

/// Solves jobs on the calling thread.
pub struct InProcess;

impl Executor for InProcess {
    fn solve_all(
        &mut self,
        jobs: &[SubsystemJob],
        progress: &mut dyn FnMut(usize, usize, &SubsystemJob, &JobResult),
    ) -> Vec<JobResult> {
        let mut out = Vec::with_capacity(jobs.len());
        for (k, job) in jobs.iter().enumerate() {
            let r = job.solve().map_err(|e| e.to_string());
            progress(k + 1, jobs.len(), job, &r);
            out.push(r);
        }
        out
    }
}
