//! The worker-process executor: spawns one worker process per slot, ships jobs over iceoryx2
//! request-response, collects results, and supervises — a worker that exits or is killed
//! (child exit, iceoryx2 dead-node state), hangs past the job time limit, or answers garbage is
//! killed, its shared-memory resources cleaned, a replacement spawned, and its in-flight jobs
//! re-queued; a job that failed `max_attempts` times is reported failed with its reason.
//!
//! One thread owns every iceoryx2 port (they are `!Send`) and blocks on a wait set fed by the
//! workers' "done" notifications, with a short timeout to look at child processes and job
//! deadlines; SIGINT/SIGTERM end the wait (iceoryx2's signal handling), stop the workers and
//! keep what has finished.
//!
//! The parts: [`dispatcher`] (which job goes where, attempts, re-queueing, results), [`handle`]
//! (one worker process: spawn, hello, health), [`link`] (the coordinator's node and done
//! event), [`rundir`] (the run's private directory and file prefix, and their removal), [`unix`] (cores, process groups, signals, /dev/shm cleanup) and [`events`] (what
//! the operator is told). This module runs the loop that ties them together.

pub mod dispatcher;
pub mod events;
pub mod handle;
pub mod link;
mod ping;
pub mod rundir;
pub mod serve;
pub mod unix;

use crate::executor::{Executor, JobFailure, JobResult, Progress, WorkerStats};
use dispatcher::Dispatcher;
use events::{Event, Reporter};
use handle::{Limits, SpawnError, Spawner, WorkerFault, WorkerHandle};
use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSet, WaitSetRunResult};
use link::{Link, Purpose};
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::CodecError;
use smallgain_worker::ipc::{self, IpcError, Svc};
use std::time::{Duration, Instant};

/// How long the loop blocks before it looks at children and deadlines.
const TICK: Duration = Duration::from_millis(100);
/// How often the iceoryx2 node list is read for dead workers.
const DEAD_NODE_CHECK: Duration = Duration::from_millis(500);
/// A slot that fails to start this many times in a row is given up.
const MAX_START_FAILURES: u32 = 3;

/// Pool settings.
#[derive(Clone, Debug)]
pub struct PoolOptions {
    /// Worker processes.
    pub workers: usize,
    /// Requests in flight per worker (≥ 1; 2 keeps a worker busy while a result travels).
    pub in_flight: usize,
    /// Tries per job before it is reported failed (K).
    pub max_attempts: u32,
    /// Wall-clock limit of one job on a worker.
    pub job_time_limit: Duration,
    /// Time a fresh worker has to answer its hello.
    pub startup_limit: Duration,
    /// What starts a worker process; `None`: this executable's hidden `worker` subcommand.
    pub worker_program: Option<WorkerProgram>,
}

/// A program that runs the worker loop given the `worker …` arguments after `args`: for a
/// host whose executable is not `smallgain` (the Python extension runs the interpreter with a
/// `-c` line that calls the same worker entry point).
#[derive(Clone, Debug)]
pub struct WorkerProgram {
    /// The executable.
    pub program: std::path::PathBuf,
    /// Arguments before `worker --run-id …`.
    pub args: Vec<std::ffi::OsString>,
}

impl Default for PoolOptions {
    fn default() -> Self {
        PoolOptions {
            workers: default_workers(),
            in_flight: 2,
            max_attempts: 3,
            job_time_limit: Duration::from_secs(600),
            startup_limit: Duration::from_secs(30),
            worker_program: None,
        }
    }
}

/// Available cores (the default worker count).
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A fresh run id: pid and clock, so concurrent runs never share service names.
pub fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos() as u64 ^ (d.as_secs() << 30));
    format!("{:x}-{:x}", std::process::id(), nanos & 0xffff_ffff_ffff)
}

/// Why the pool could not run (every job of the run then fails with this reason).
#[derive(Debug, thiserror::Error)]
pub enum PoolError {
    /// The executable to spawn workers from is unknown.
    #[error("cannot locate the smallgain executable: {0}")]
    Locate(#[source] std::io::Error),
    /// The run's private directory could not be set up.
    #[error("shared-memory directory: {0}")]
    RunDir(#[from] rundir::RunDirError),
    /// A name of the IPC set-up was refused, or a request could not be sent.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The coordinator's iceoryx2 node could not be created.
    #[error("cannot create the iceoryx2 node: {reason}")]
    Node {
        /// iceoryx2's reason.
        reason: String,
    },
    /// A service, port or the wait set of the coordinator could not be set up.
    #[error("cannot {action}: {reason}")]
    Setup {
        /// What was being done (`create the done service`, …).
        action: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Waiting on the wait set failed.
    #[error("waiting for workers failed: {reason}")]
    Wait {
        /// iceoryx2's reason.
        reason: String,
    },
    /// A worker could not be spawned.
    #[error(transparent)]
    Spawn(#[from] SpawnError),
    /// The benchmark's worker failed.
    #[error("worker {0}")]
    Worker(WorkerFault),
    /// The benchmark's worker did not answer its hello in time.
    #[error("worker did not start")]
    NotStarted,
    /// Receiving a ping's answer failed.
    #[error("receive: {reason}")]
    Receive {
        /// iceoryx2's reason.
        reason: String,
    },
    /// A ping was answered with another message.
    #[error("unexpected answer to a ping: {summary}")]
    UnexpectedAnswer {
        /// What came back.
        summary: String,
    },
    /// A ping's answer does not decode.
    #[error("answer to a ping: {0}")]
    BadAnswer(#[source] CodecError),
}

/// The executor. Its worker processes are started at the first `solve_all` (or
/// [`WorkerPool::serve`]) and kept across calls — a command that solves several batches (the
/// small-gain rounds, an agent's stream of jobs) starts each worker once; they are stopped when
/// the pool is dropped, or at once on Ctrl-C / SIGTERM.
pub struct WorkerPool {
    opts: PoolOptions,
    spawner: Spawner,
    stats: Vec<WorkerStats>,
    live: Option<Live>,
    /// Results that arrived for a job already resolved (ignored).
    pub duplicates_ignored: usize,
    /// Whether the last run was interrupted.
    pub interrupted: bool,
}

/// The running workers and the coordinator's endpoint (fields drop in order: the workers'
/// ports, the waker's node, then the link).
struct Live {
    workers: Vec<WorkerHandle>,
    waker: Option<serve::WakerThread>,
    link: Link,
}

impl Live {
    /// Stops the workers and the waker, frees their shared memory.
    fn stop(mut self) {
        handle::shutdown(&mut self.workers);
        drop(std::mem::take(&mut self.workers));
        if let Some(w) = self.waker.take() {
            w.stop();
        }
        unix::cleanup_dead_nodes_within(&self.link.node, Duration::from_secs(1));
    }
}

impl Drop for WorkerPool {
    fn drop(&mut self) {
        if let Some(live) = self.live.take() {
            live.stop();
        }
    }
}

impl WorkerPool {
    /// A pool running this executable's hidden `worker` subcommand (or the options'
    /// `worker_program`).
    pub fn new(opts: PoolOptions) -> Result<WorkerPool, PoolError> {
        let (exe, exe_args) = match &opts.worker_program {
            Some(w) => (w.program.clone(), w.args.clone()),
            None => (
                std::env::current_exe().map_err(PoolError::Locate)?,
                Vec::new(),
            ),
        };
        Ok(WorkerPool {
            opts,
            spawner: Spawner {
                exe,
                exe_args,
                run_id: new_run_id(),
                prefix: ipc::file_prefix(),
                cores: unix::allowed_cores(),
            },
            stats: Vec::new(),
            live: None,
            duplicates_ignored: 0,
            interrupted: false,
        })
    }

    fn limits(&self) -> Limits {
        Limits {
            startup: self.opts.startup_limit,
            job: self.opts.job_time_limit,
        }
    }

    /// Worker processes running now.
    fn live_workers(&self) -> usize {
        self.live.as_ref().map_or(0, |l| l.workers.len())
    }

    /// Opens the link if needed and makes sure slots `0..n` have a worker that is not given up
    /// (spawning the missing ones); starts this call's statistics.
    fn ensure_live(&mut self, n: usize, reporter: &mut Reporter) -> Result<(), PoolError> {
        if self.live.is_none() {
            let link = Link::open(&self.spawner.prefix, &self.spawner.run_id, Purpose::Run)?;
            self.live = Some(Live {
                workers: Vec::new(),
                waker: None,
                link,
            });
        }
        let live = self.live.as_mut().expect("just opened");
        for k in 0..n.max(live.workers.len()) {
            let generation = match live.workers.get(k) {
                Some(w) if !w.retired => continue,
                Some(w) => w.generation + 1,
                None => 0,
            };
            let w = self.spawner.spawn(&live.link, k, generation)?;
            reporter.event(Event::Started {
                slot: k,
                pid: w.pid,
                run_id: &self.spawner.run_id,
            });
            if k < live.workers.len() {
                live.workers[k] = w;
            } else {
                live.workers.push(w);
            }
        }
        let old = std::mem::take(&mut self.stats);
        self.stats = live
            .workers
            .iter()
            .enumerate()
            .map(|(index, w)| WorkerStats {
                index,
                core: old.get(index).and_then(|s| s.core),
                pids: vec![w.pid],
                ..WorkerStats::default()
            })
            .collect();
        Ok(())
    }

    /// Runs `dispatcher` on the live workers: `body` drives the session; the workers are kept
    /// for the next call unless it was interrupted (or failed), when they are stopped.
    fn with_session<T>(
        &mut self,
        dispatcher: Dispatcher,
        reporter: &mut Reporter,
        body: impl FnOnce(&mut Session, &WaitSet<Svc>) -> Result<(bool, T), PoolError>,
    ) -> Result<T, PoolError> {
        let t_start = Instant::now();
        self.ensure_live(dispatcher.workers(), reporter)?;
        let limits = self.limits();
        let live = self.live.as_mut().expect("ensured");
        let setup = |action| {
            move |e: &dyn std::fmt::Debug| PoolError::Setup {
                action,
                reason: format!("{e:?}"),
            }
        };
        let waitset = WaitSetBuilder::new()
            .create::<Svc>()
            .map_err(|e| setup("create the wait set")(&e))?;
        let guard = waitset
            .attach_notification(&live.link.done)
            .map_err(|e| setup("attach the done listener")(&e))?;
        let mut session = Session {
            limits,
            spawner: &self.spawner,
            stats: &mut self.stats,
            link: &live.link,
            workers: std::mem::take(&mut live.workers),
            waker: live.waker.as_ref().map(serve::WakerThread::waker),
            dispatcher,
            reporter,
            t_start,
            last_dead_check: Instant::now(),
        };
        let outcome = body(&mut session, &waitset);
        let interrupted = matches!(outcome, Ok((true, _)));
        if interrupted {
            session.reporter.event(Event::Interrupted);
        }
        self.duplicates_ignored = session.dispatcher.duplicates;
        let (done, total) = (session.dispatcher.resolved(), session.dispatcher.total());
        let workers = std::mem::take(&mut session.workers);
        drop(session);
        drop(guard);
        live.workers = workers;
        self.interrupted = interrupted;
        if interrupted || outcome.is_err() {
            if let Some(live) = self.live.take() {
                live.stop();
            }
        }
        reporter.update(done, total, &self.stats);
        outcome.map(|(_, t)| t)
    }

    fn run(
        &mut self,
        jobs: &[SubsystemJob],
        progress: &mut Progress,
    ) -> Result<Vec<JobResult>, PoolError> {
        let mut reporter = Reporter::new(progress);
        let dispatcher = Dispatcher::new(jobs, &self.opts, self.live_workers());
        if dispatcher.done() {
            self.stats.iter_mut().for_each(|s| {
                *s = WorkerStats {
                    index: s.index,
                    core: s.core,
                    pids: s.pids.clone(),
                    ..WorkerStats::default()
                }
            });
            return Ok(dispatcher.finish());
        }
        self.with_session(dispatcher, &mut reporter, |session, waitset| {
            let interrupted = session.drive(waitset)?;
            // Drawn before the unfinished jobs are resolved as interrupted: the bar stays
            // where the run stopped.
            let (done, total) = (session.dispatcher.resolved(), session.dispatcher.total());
            session.reporter.update(done, total, session.stats);
            if interrupted {
                session.dispatcher.interrupt();
            }
            let dispatcher = std::mem::replace(
                &mut session.dispatcher,
                Dispatcher::new(&[], &PoolOptions::default(), 0),
            );
            Ok((interrupted, dispatcher.finish()))
        })
    }
}

/// One `solve_all` (or one [`WorkerPool::serve`]) in progress.
struct Session<'a, 'r, 'p> {
    limits: Limits,
    spawner: &'a Spawner,
    stats: &'a mut Vec<WorkerStats>,
    link: &'a Link,
    workers: Vec<WorkerHandle>,
    waker: Option<serve::Waker>,
    dispatcher: Dispatcher,
    reporter: &'a mut Reporter<'r, 'p>,
    t_start: Instant,
    last_dead_check: Instant,
}

impl Session<'_, '_, '_> {
    /// Runs until every job is resolved or the run is interrupted; whether it was.
    fn drive(&mut self, waitset: &WaitSet<Svc>) -> Result<bool, PoolError> {
        while !self.dispatcher.done() {
            if self.all_retired() {
                break;
            }
            if self.step(waitset)? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Whether every slot is given up (its queued jobs are failed then).
    fn all_retired(&mut self) -> bool {
        if self.workers.iter().all(|w| w.retired) {
            self.dispatcher
                .fail_queued("no worker process could be started", self.reporter);
            return true;
        }
        false
    }

    /// Hands queued jobs to ready workers.
    fn fill(&mut self) {
        for (k, w) in self.workers.iter_mut().enumerate() {
            self.dispatcher.fill(k, w, self.reporter);
        }
    }

    /// One round: waits for an answer (or the tick), takes the answers, replaces failed
    /// workers, hands out jobs; whether the run was interrupted.
    fn step(&mut self, waitset: &WaitSet<Svc>) -> Result<bool, PoolError> {
        match waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, TICK) {
            Ok(WaitSetRunResult::TerminationRequest) | Ok(WaitSetRunResult::Interrupt) => {
                return Ok(true)
            }
            Ok(_) => {}
            Err(e) => {
                return Err(PoolError::Wait {
                    reason: format!("{e:?}"),
                })
            }
        }
        let _ = self.link.done.try_wait(|_| {});
        // Dead iceoryx2 nodes of this run's workers.
        let mut dead_nodes = Vec::new();
        if self.last_dead_check.elapsed() >= DEAD_NODE_CHECK {
            self.last_dead_check = Instant::now();
            dead_nodes = self.link.dead_nodes();
        }
        for k in 0..self.workers.len() {
            self.check(k, &dead_nodes);
        }
        self.fill();
        Ok(false)
    }
    /// Takes worker `k`'s answers; replaces it if it failed.
    fn check(&mut self, k: usize, dead_nodes: &[String]) {
        if self.workers[k].retired {
            return;
        }
        let polled = self.workers[k].poll(k, &self.spawner.run_id, &self.limits, dead_nodes);
        if let Some(h) = polled.hello {
            self.stats[k].core = h.core;
            self.reporter.event(Event::Ready {
                slot: k,
                pid: h.pid,
                core: h.core,
                generation: self.workers[k].generation,
            });
        }
        let mut fault = polled.fault;
        let mut garbage = Vec::new();
        for c in polled.completed {
            let job = c.job;
            let accepted =
                self.dispatcher
                    .accept(c, &mut self.stats[k], self.t_start, self.reporter);
            if let Err(f) = accepted {
                garbage.push(job);
                fault.get_or_insert(f);
            }
        }
        let (done, total) = (self.dispatcher.resolved(), self.dispatcher.total());
        self.reporter.update(done, total, self.stats);
        if let Some(fault) = fault {
            self.replace(k, fault, garbage);
        }
    }

    /// Kills worker `k`, re-queues or fails its jobs (and `garbage`, jobs it answered with
    /// garbage), cleans its resources, spawns a replacement.
    fn replace(&mut self, k: usize, fault: WorkerFault, garbage: Vec<usize>) {
        let w = &mut self.workers[k];
        let mut charged = w.kill();
        let started = w.is_ready();
        charged.extend(garbage.into_iter().map(|j| (j, true)));
        let requeued = self
            .dispatcher
            .worker_failed(k, charged, &fault, self.reporter);
        let w = &mut self.workers[k];
        self.reporter.event(Event::WorkerFailed {
            slot: k,
            pid: w.pid,
            generation: w.generation,
            fault: &fault,
            requeued: &requeued,
        });
        let start_failures = if started { 0 } else { w.start_failures + 1 };
        let generation = w.generation + 1;
        // Free the dead worker's shared memory before its replacement opens new services.
        unix::cleanup_dead_nodes(&self.link.node);
        if start_failures >= MAX_START_FAILURES || self.dispatcher.finished() {
            w.retired = true;
            if start_failures >= MAX_START_FAILURES {
                self.reporter.event(Event::GivenUp {
                    slot: k,
                    start_failures,
                });
            }
            return;
        }
        match self.spawner.spawn(self.link, k, generation) {
            Ok(mut fresh) => {
                fresh.start_failures = start_failures;
                self.stats[k].restarts += 1;
                self.stats[k].pids.push(fresh.pid);
                self.reporter.event(Event::Replaced {
                    slot: k,
                    pid: fresh.pid,
                    generation,
                });
                self.workers[k] = fresh;
            }
            Err(error) => {
                self.reporter.event(Event::ReplacementFailed {
                    slot: k,
                    error: &error,
                });
                self.workers[k].retired = true;
            }
        }
    }
}

impl Executor for WorkerPool {
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult> {
        self.interrupted = false;
        self.duplicates_ignored = 0;
        match self.run(jobs, progress) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: worker runtime: {e}");
                jobs.iter()
                    .map(|_| {
                        Err(JobFailure::Failed {
                            attempts: 0,
                            reason: format!("worker runtime: {e}"),
                        })
                    })
                    .collect()
            }
        }
    }

    fn worker_stats(&self) -> Option<Vec<WorkerStats>> {
        Some(self.stats.clone())
    }
}
