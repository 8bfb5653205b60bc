//! What the pool tells the operator, apart from what it does: lifecycle events (one type, one
//! wording each, written as log lines), the caller's progress callback and the live display.

use super::handle::{SpawnError, WorkerFault};
use crate::executor::{JobFailure, JobResult, Progress, WorkerStats};
use crate::runtime::progress::Display;
use smallgain_worker::ipc::IpcError;
use std::fmt;

/// A lifecycle event of the pool.
pub enum Event<'a> {
    /// A worker process was spawned.
    Started {
        /// Slot.
        slot: usize,
        /// Its pid.
        pid: u32,
        /// The run.
        run_id: &'a str,
    },
    /// A worker answered its hello.
    Ready {
        /// Slot.
        slot: usize,
        /// The pid it reported.
        pid: u32,
        /// The core it pinned itself to.
        core: Option<u32>,
        /// Its generation.
        generation: u32,
    },
    /// A job could not be sent and went back to the queue.
    SendFailed {
        /// Slot.
        slot: usize,
        /// Why.
        error: &'a IpcError,
        /// The job.
        job: usize,
    },
    /// A job ran out of attempts.
    JobFailed {
        /// The job.
        job: usize,
        /// Its failure.
        failure: &'a JobFailure,
    },
    /// A worker was killed for a fault; its unfinished jobs went back to the queue.
    WorkerFailed {
        /// Slot.
        slot: usize,
        /// Its pid.
        pid: u32,
        /// Its generation.
        generation: u32,
        /// Why it was killed.
        fault: &'a WorkerFault,
        /// Jobs re-queued.
        requeued: &'a [usize],
    },
    /// A slot whose workers kept failing to start is given up.
    GivenUp {
        /// Slot.
        slot: usize,
        /// Failed starts in a row.
        start_failures: u32,
    },
    /// A replacement worker was spawned.
    Replaced {
        /// Slot.
        slot: usize,
        /// Its pid.
        pid: u32,
        /// Its generation.
        generation: u32,
    },
    /// No replacement could be spawned; the slot is given up.
    ReplacementFailed {
        /// Slot.
        slot: usize,
        /// Why.
        error: &'a SpawnError,
    },
    /// Ctrl-C (or SIGTERM): the run stops and keeps what finished.
    Interrupted,
}

impl fmt::Display for Event<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Event::Started { slot, pid, run_id } => {
                write!(f, "worker {slot} started: pid {pid} (run {run_id})")
            }
            Event::Ready {
                slot,
                pid,
                core,
                generation,
            } => write!(
                f,
                "worker {slot} ready: pid {pid} (core {}, generation {generation})",
                core.map_or("unpinned".to_string(), |c| c.to_string())
            ),
            Event::SendFailed { slot, error, job } => {
                write!(f, "worker {slot}: {error}; job {job} re-queued")
            }
            Event::JobFailed { job, failure } => write!(f, "job {job}: {failure}"),
            Event::WorkerFailed {
                slot,
                pid,
                generation,
                fault,
                requeued,
            } => write!(
                f,
                "worker {slot} (pid {pid}, generation {generation}) {fault}; re-queued job(s) {requeued:?}"
            ),
            Event::GivenUp {
                slot,
                start_failures,
            } => write!(
                f,
                "worker {slot}: failed to start {start_failures} times in a row; slot given up"
            ),
            Event::Replaced {
                slot,
                pid,
                generation,
            } => write!(f, "worker {slot} replaced: pid {pid} (generation {generation})"),
            Event::ReplacementFailed { slot, error } => {
                write!(f, "worker {slot}: cannot spawn a replacement: {error}")
            }
            Event::Interrupted => write!(
                f,
                "interrupted: stopping workers; finished results are kept as partial"
            ),
        }
    }
}

/// Where events, results and the live display go.
pub struct Reporter<'a, 'b> {
    display: Display,
    progress: &'a mut Progress<'b>,
}

impl<'a, 'b> Reporter<'a, 'b> {
    /// Reports to `progress` and to a display on stderr.
    pub fn new(progress: &'a mut Progress<'b>) -> Reporter<'a, 'b> {
        Reporter {
            display: Display::new(),
            progress,
        }
    }

    /// Logs a lifecycle event.
    pub fn event(&mut self, e: Event<'_>) {
        self.display.log(&e.to_string());
        if matches!(e, Event::Interrupted) {
            self.display.interrupted();
        }
    }

    /// A job was resolved: `done` of `total` are.
    pub fn resolved(&mut self, done: usize, total: usize, job: usize, result: &JobResult) {
        (self.progress)(done, total, job, result);
    }

    /// Redraws the live display.
    pub fn update(&mut self, done: usize, total: usize, workers: &[WorkerStats]) {
        self.display.update(done, total, workers);
    }
}
