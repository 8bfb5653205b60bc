//! The worker-process executor: spawns one worker process per slot, ships jobs over iceoryx2
//! request-response, collects results, and supervises — a worker that exits or is killed
//! (child exit, iceoryx2 dead-node state), hangs past the job time limit, or answers garbage is
//! killed, its shared-memory resources cleaned, a replacement spawned, and its in-flight jobs
//! re-queued; a job that failed `max_attempts` times is reported failed with its reason.
//! Results are idempotent by job id: a job's first valid result counts, later ones are ignored.
//!
//! One thread owns every iceoryx2 port (they are `!Send`) and blocks on a wait set fed by the
//! workers' "done" notifications, with a short timeout to look at child processes and job
//! deadlines; SIGINT/SIGTERM end the wait (iceoryx2's signal handling), stop the workers and
//! keep what has finished.

use super::ipc::{self, JobsClient, JobsFactory, Pending, Svc};
use super::payload::{decode_report, encode_job};
use super::progress::Display;
use super::schedule::{Schedule, Slot};
use super::stats::WorkerStats;
use crate::executor::{Executor, JobFailure, JobResult, Progress};
use iceoryx2::node::NodeView;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::codec::decode;
use smallgain_protocol::limits::MAX_RESPONSE_BYTES;
use smallgain_protocol::{names, JobRequest, JobResponse, JobStatus, Request, Response};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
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
}

impl Default for PoolOptions {
    fn default() -> Self {
        PoolOptions {
            workers: default_workers(),
            in_flight: 2,
            max_attempts: 3,
            job_time_limit: Duration::from_secs(600),
            startup_limit: Duration::from_secs(30),
        }
    }
}

/// Available cores (the default worker count).
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The cores this process may run on (its affinity mask: all online cores, or what `taskset`
/// or systemd's `CPUAffinity=` allowed). Read in the coordinator, which never pins itself, so
/// the workers it spawns get the whole allowed set, worker k on the k-th allowed core.
fn allowed_cores() -> Vec<usize> {
    let mut ids: Vec<usize> = core_affinity::get_core_ids()
        .unwrap_or_default()
        .into_iter()
        .map(|c| c.id)
        .collect();
    ids.sort_unstable();
    if ids.is_empty() {
        ids.push(0);
    }
    ids
}

/// A fresh run id: pid and clock, so concurrent runs never share service names.
pub fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos() as u64 ^ (d.as_secs() << 30));
    format!("{:x}-{:x}", std::process::id(), nanos & 0xffff_ffff_ffff)
}

/// The executor.
pub struct WorkerPool {
    opts: PoolOptions,
    exe: PathBuf,
    run_id: String,
    prefix: String,
    cores: Vec<usize>,
    stats: Vec<WorkerStats>,
    /// Results that arrived for a job already resolved (ignored).
    pub duplicates_ignored: usize,
    /// Whether the last run was interrupted.
    pub interrupted: bool,
}

impl WorkerPool {
    /// A pool running this executable's hidden `worker` subcommand.
    pub fn new(opts: PoolOptions) -> anyhow::Result<WorkerPool> {
        let exe = std::env::current_exe()
            .map_err(|e| anyhow::anyhow!("cannot locate the smallgain executable: {e}"))?;
        Ok(WorkerPool {
            opts,
            exe,
            run_id: new_run_id(),
            prefix: ipc::file_prefix(),
            cores: allowed_cores(),
            stats: Vec::new(),
            duplicates_ignored: 0,
            interrupted: false,
        })
    }
}

struct InFlight {
    job: usize,
    attempt: u32,
    correlation_id: u64,
    sent_ns: u64,
    pending: Pending,
}

struct Worker {
    generation: u32,
    child: Child,
    pid: u32,
    factory: JobsFactory,
    client: JobsClient,
    wake: Notifier<Svc>,
    // Keeps the wake service alive while the worker uses it.
    _wake_factory: iceoryx2::service::port_factory::event::PortFactory<Svc>,
    spawned: Instant,
    hello: Option<Pending>,
    ready: bool,
    in_flight: Vec<InFlight>,
    head_since: Instant,
    start_failures: u32,
    retired: bool,
}

/// Mutable bookkeeping of one `solve_all`.
struct Books {
    results: Vec<Option<JobResult>>,
    attempts: Vec<u32>,
    resolved: usize,
}

impl Books {
    fn resolve(&mut self, job: usize, r: JobResult) -> bool {
        if self.results[job].is_some() {
            return false;
        }
        self.results[job] = Some(r);
        self.resolved += 1;
        true
    }
}

fn summary(r: &Response) -> String {
    match r {
        Response::Hello(h) => format!("hello from worker {}", h.index),
        Response::Result(j) => format!(
            "result for job {} attempt {} correlation {}",
            j.job_id, j.attempt, j.correlation_id
        ),
        Response::Heartbeat { correlation_id, .. } => format!("heartbeat {correlation_id}"),
    }
}

impl WorkerPool {
    fn spawn(&self, node: &Node<Svc>, k: usize, generation: u32) -> Result<Worker, String> {
        let jobs_name = ipc::service_name(&names::jobs_service(&self.run_id, k, generation))?;
        let factory = node
            .service_builder(&jobs_name)
            .request_response::<[u8], [u8]>()
            .max_active_requests_per_client(ipc::MAX_ACTIVE_REQUESTS)
            .max_clients(1)
            .max_servers(1)
            .create()
            .map_err(|e| format!("worker {k}: cannot create the jobs service: {e:?}"))?;
        let client = factory
            .client_builder()
            .initial_max_slice_len(64 << 10)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| format!("worker {k}: cannot create the client: {e:?}"))?;
        let wake_name = ipc::service_name(&names::wake_service(&self.run_id, k, generation))?;
        let wake_factory = node
            .service_builder(&wake_name)
            .event()
            .create()
            .map_err(|e| format!("worker {k}: cannot create the wake service: {e:?}"))?;
        let wake = wake_factory
            .notifier_builder()
            .create()
            .map_err(|e| format!("worker {k}: cannot create the notifier: {e:?}"))?;
        let core = self.cores[k % self.cores.len()];
        let child = Command::new(&self.exe)
            .arg("worker")
            .args(["--run-id", &self.run_id])
            .args(["--index", &k.to_string()])
            .args(["--generation", &generation.to_string()])
            .args(["--core", &core.to_string()])
            .args(["--parent", &std::process::id().to_string()])
            .args(["--ipc-prefix", &self.prefix])
            .env("OPENBLAS_NUM_THREADS", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            // Own process group: a terminal's Ctrl-C reaches the coordinator only, which then
            // stops the workers itself.
            .process_group(0)
            .spawn()
            .map_err(|e| format!("worker {k}: cannot spawn {}: {e}", self.exe.display()))?;
        let now = Instant::now();
        Ok(Worker {
            generation,
            pid: child.id(),
            child,
            factory,
            client,
            wake,
            _wake_factory: wake_factory,
            spawned: now,
            hello: None,
            ready: false,
            in_flight: Vec::new(),
            head_since: now,
            start_failures: 0,
            retired: false,
        })
    }

    fn run(
        &mut self,
        jobs: &[SubsystemJob],
        progress: &mut Progress,
    ) -> Result<Vec<JobResult>, String> {
        let t_start = Instant::now();
        let n = jobs.len();
        let mut books = Books {
            results: vec![None; n],
            attempts: vec![0; n],
            resolved: 0,
        };
        let mut display = Display::new();
        let payloads: Vec<Option<Vec<u8>>> = jobs
            .iter()
            .enumerate()
            .map(|(j, job)| match encode_job(job) {
                Ok(p) => Some(p),
                Err(e) => {
                    books.resolve(j, Err(JobFailure::Input(e)));
                    None
                }
            })
            .collect();
        let keys: Vec<String> = jobs.iter().map(SubsystemJob::content_key).collect();
        let todo: Vec<usize> = (0..n).filter(|&j| payloads[j].is_some()).collect();
        let n_workers = self.opts.workers.clamp(1, todo.len().max(1));
        self.stats = (0..n_workers)
            .map(|index| WorkerStats {
                index,
                ..WorkerStats::default()
            })
            .collect();
        if todo.is_empty() {
            return Ok(books.results.into_iter().flatten().collect());
        }
        let slots: Vec<Slot> = todo
            .iter()
            .map(|&j| Slot {
                job: j,
                position: jobs[j].subsystem,
                size: jobs[j].size_hint(),
            })
            .collect();
        let mut schedule = Schedule::new(&slots, n_workers);

        let config = ipc::config(&self.prefix)?;
        let node = NodeBuilder::new()
            .name(&ipc::node_name(&format!(
                "smallgain-{}-coordinator",
                self.run_id
            ))?)
            .config(&config)
            .create::<Svc>()
            .map_err(|e| format!("cannot create the iceoryx2 node: {e:?}"))?;
        // Leftovers of crashed runs (of any run id) are removed here.
        let _ = node.try_cleanup_dead_nodes();
        let done_factory = node
            .service_builder(&ipc::service_name(&names::done_service(&self.run_id))?)
            .event()
            .max_notifiers(256)
            .create()
            .map_err(|e| format!("cannot create the done service: {e:?}"))?;
        let done = done_factory
            .listener_builder()
            .create()
            .map_err(|e| format!("cannot create the done listener: {e:?}"))?;
        let waitset = WaitSetBuilder::new()
            .create::<Svc>()
            .map_err(|e| format!("cannot create the wait set: {e:?}"))?;
        let _guard = waitset
            .attach_notification(&done)
            .map_err(|e| format!("cannot attach the done listener: {e:?}"))?;

        let mut workers: Vec<Worker> = Vec::with_capacity(n_workers);
        for k in 0..n_workers {
            let w = self.spawn(&node, k, 0)?;
            self.stats[k].pids.push(w.pid);
            display.log(&format!(
                "worker {k} started: pid {} (run {})",
                w.pid, self.run_id
            ));
            workers.push(w);
        }

        let mut correlation: u64 = 0;
        let mut last_dead_check = Instant::now();
        let mut interrupted = false;
        while books.resolved < n {
            if workers.iter().all(|w| w.retired) {
                for j in schedule.drain() {
                    let reason = "no worker process could be started".to_string();
                    let attempts = books.attempts[j];
                    if books.resolve(j, Err(JobFailure::Failed { attempts, reason })) {
                        progress(
                            books.resolved,
                            n,
                            j,
                            books.results[j].as_ref().expect("set"),
                        );
                    }
                }
                break;
            }
            match waitset
                .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, TICK)
            {
                Ok(WaitSetRunResult::TerminationRequest) | Ok(WaitSetRunResult::Interrupt) => {
                    interrupted = true;
                    break;
                }
                Ok(_) => {}
                Err(e) => return Err(format!("waiting for workers failed: {e:?}")),
            }
            let _ = done.try_wait(|_| {});

            // Dead iceoryx2 nodes of this run's workers.
            let mut dead_nodes: Vec<String> = Vec::new();
            if last_dead_check.elapsed() >= DEAD_NODE_CHECK {
                last_dead_check = Instant::now();
                let _ = Node::<Svc>::list(&config, |state| {
                    if let NodeState::Dead(view) = state {
                        if let Some(d) = view.details() {
                            dead_nodes.push(d.name().as_str().to_string());
                        }
                    }
                    CallbackProgression::Continue
                });
            }

            for k in 0..workers.len() {
                if workers[k].retired {
                    continue;
                }
                let (completed, mut failure) =
                    self.poll(k, &mut workers[k], &dead_nodes, &mut display);
                let mut extra_failed = Vec::new();
                for (f, r, recv_ns) in completed {
                    match self.accept(k, &f, r, recv_ns, jobs, &mut books, t_start) {
                        Ok(true) => {
                            let res = books.results[f.job].as_ref().expect("just resolved");
                            progress(books.resolved, n, f.job, res);
                        }
                        Ok(false) => self.duplicates_ignored += 1,
                        Err(reason) => {
                            extra_failed.push(f.job);
                            failure.get_or_insert(reason);
                        }
                    }
                }
                display.update(books.resolved, n, &self.stats);
                if let Some(reason) = failure {
                    self.replace(
                        &node,
                        k,
                        &mut workers,
                        reason,
                        extra_failed,
                        &mut books,
                        &mut schedule,
                        progress,
                        &mut display,
                    );
                }
            }

            // Dispatch.
            for (k, w) in workers.iter_mut().enumerate() {
                if !w.ready || w.retired {
                    continue;
                }
                let mut sent = false;
                while w.in_flight.len() < self.opts.in_flight.max(1) {
                    let Some(j) = schedule.next_for(k) else { break };
                    let Some(payload) = &payloads[j] else {
                        continue;
                    };
                    books.attempts[j] += 1;
                    correlation += 1;
                    let sent_ns = ipc::monotonic_ns();
                    let req = Request::Job(JobRequest {
                        job_id: j as u64,
                        attempt: books.attempts[j],
                        correlation_id: correlation,
                        content_key: keys[j].clone(),
                        time_limit_seconds: self.opts.job_time_limit.as_secs_f64(),
                        sent_ns,
                        payload: payload.clone(),
                    });
                    match ipc::send_request(&w.client, &req) {
                        Ok(pending) => {
                            if w.in_flight.is_empty() {
                                w.head_since = Instant::now();
                            }
                            w.in_flight.push(InFlight {
                                job: j,
                                attempt: books.attempts[j],
                                correlation_id: correlation,
                                sent_ns,
                                pending,
                            });
                            sent = true;
                        }
                        Err(e) => {
                            books.attempts[j] -= 1;
                            schedule.requeue(j, usize::MAX);
                            display.log(&format!("worker {k}: {e}; job {j} re-queued"));
                            break;
                        }
                    }
                }
                if sent {
                    let _ = w.wake.notify();
                }
            }
        }

        if interrupted {
            self.interrupted = true;
            display.log("interrupted: stopping workers; finished results are kept as partial");
            for j in 0..n {
                books.resolve(j, Err(JobFailure::Interrupted));
            }
        }
        self.shutdown(&mut workers);
        drop(workers);
        let _ = node.blocking_cleanup_dead_nodes(Duration::from_secs(1));
        display.update(books.resolved, n, &self.stats);
        Ok(books
            .results
            .into_iter()
            .map(|r| r.unwrap_or(Err(JobFailure::Interrupted)))
            .collect())
    }

    /// Reads a worker's responses and checks its health. Returns the completed jobs and, if the
    /// worker must be replaced, why.
    #[allow(clippy::type_complexity)]
    fn poll(
        &mut self,
        k: usize,
        w: &mut Worker,
        dead_nodes: &[String],
        display: &mut Display,
    ) -> (Vec<(InFlight, JobResponse, u64)>, Option<String>) {
        let mut completed = Vec::new();
        // Hello.
        if let Some(p) = &w.hello {
            let got = match p.receive() {
                Ok(Some(resp)) => Some(decode::<Response>(resp.payload(), MAX_RESPONSE_BYTES)),
                Ok(None) => None,
                Err(e) => return (completed, Some(format!("hello channel failed: {e:?}"))),
            };
            match got {
                Some(Ok(Response::Hello(h))) if h.index as usize == k && h.pid == w.pid => {
                    w.hello = None;
                    w.ready = true;
                    w.start_failures = 0;
                    self.stats[k].core = h.core;
                    display.log(&format!(
                        "worker {k} ready: pid {} (core {}, generation {})",
                        h.pid,
                        h.core.map_or("unpinned".to_string(), |c| c.to_string()),
                        w.generation
                    ));
                }
                Some(Ok(other)) => {
                    return (
                        completed,
                        Some(format!("answered garbage to hello: {}", summary(&other))),
                    )
                }
                Some(Err(e)) => {
                    return (completed, Some(format!("answered garbage to hello: {e}")))
                }
                None => {}
            }
        } else if !w.ready && w.factory.dynamic_config().number_of_servers() > 0 {
            let hello = Request::Hello {
                run_id: self.run_id.clone(),
                index: k as u32,
            };
            match ipc::send_request(&w.client, &hello) {
                Ok(p) => {
                    w.hello = Some(p);
                    let _ = w.wake.notify();
                }
                Err(e) => return (completed, Some(e)),
            }
        }
        if !w.ready && w.spawned.elapsed() > self.opts.startup_limit {
            return (
                completed,
                Some(format!(
                    "did not start within {:?}",
                    self.opts.startup_limit
                )),
            );
        }
        // Results.
        let mut i = 0;
        while i < w.in_flight.len() {
            let got = match w.in_flight[i].pending.receive() {
                Ok(Some(resp)) => Some(decode::<Response>(resp.payload(), MAX_RESPONSE_BYTES)),
                Ok(None) => None,
                Err(e) => return (completed, Some(format!("response channel failed: {e:?}"))),
            };
            match got {
                None => i += 1,
                Some(Ok(Response::Result(r)))
                    if r.job_id == w.in_flight[i].job as u64
                        && r.attempt == w.in_flight[i].attempt
                        && r.correlation_id == w.in_flight[i].correlation_id =>
                {
                    let recv_ns = ipc::monotonic_ns();
                    let f = w.in_flight.remove(i);
                    if i == 0 {
                        w.head_since = Instant::now();
                    }
                    completed.push((f, r, recv_ns));
                }
                Some(Ok(other)) => {
                    return (
                        completed,
                        Some(format!("answered garbage: {}", summary(&other))),
                    )
                }
                Some(Err(e)) => return (completed, Some(format!("answered garbage: {e}"))),
            }
        }
        // Process and node state.
        match w.child.try_wait() {
            Ok(Some(status)) => return (completed, Some(format!("exited ({status})"))),
            Ok(None) => {}
            Err(e) => return (completed, Some(format!("cannot be waited for: {e}"))),
        }
        let name = ipc::worker_node_name(&self.run_id, k, w.generation);
        if dead_nodes.contains(&name) {
            return (completed, Some("its iceoryx2 node is dead".to_string()));
        }
        if let Some(head) = w.in_flight.first() {
            if w.head_since.elapsed() > self.opts.job_time_limit {
                return (
                    completed,
                    Some(format!(
                        "job {} exceeded the time limit of {:.1} s",
                        head.job,
                        self.opts.job_time_limit.as_secs_f64()
                    )),
                );
            }
        }
        (completed, None)
    }

    /// Counts a valid response. `Ok(true)`: resolved now; `Ok(false)`: a duplicate; `Err`: the
    /// payload is garbage (the worker is replaced and the job retried).
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        k: usize,
        f: &InFlight,
        r: JobResponse,
        recv_ns: u64,
        jobs: &[SubsystemJob],
        books: &mut Books,
        t_start: Instant,
    ) -> Result<bool, String> {
        if books.results[f.job].is_some() {
            return Ok(false);
        }
        let result = match r.status {
            JobStatus::Solved => Ok(decode_report(&r.payload, &jobs[f.job])
                .map_err(|e| format!("answered garbage for job {}: {e}", f.job))?),
            JobStatus::Rejected { reason } => Err(JobFailure::Input(reason)),
        };
        let t = &r.timings;
        let busy = t.decode_seconds + t.solve_seconds + t.encode_seconds;
        // Delivery counts from the later of the send and the worker becoming free (before that
        // the request waits in the worker's queue, which is pipelining, not IPC).
        let delivery = t.received_ns.saturating_sub(f.sent_ns.max(t.free_since_ns));
        let back = recv_ns.saturating_sub(t.responded_ns);
        let ipc_s = (delivery + back) as f64 * 1e-9;
        self.stats[k].record(busy, ipc_s, t_start.elapsed().as_secs_f64());
        Ok(books.resolve(f.job, result))
    }

    /// Kills worker `k`, re-queues or fails its jobs, cleans its resources, spawns a
    /// replacement.
    #[allow(clippy::too_many_arguments)]
    fn replace(
        &mut self,
        node: &Node<Svc>,
        k: usize,
        workers: &mut [Worker],
        reason: String,
        extra_failed: Vec<usize>,
        books: &mut Books,
        schedule: &mut Schedule,
        progress: &mut Progress,
        display: &mut Display,
    ) {
        let w = &mut workers[k];
        let _ = w.child.kill();
        let _ = w.child.wait();
        let started = w.ready;
        // The worker solves its requests in order: only the head was running, so only the head
        // (and a job whose answer was garbage) is charged an attempt; the rest never started.
        let mut charged: Vec<(usize, bool)> = w
            .in_flight
            .drain(..)
            .enumerate()
            .map(|(i, f)| (f.job, i == 0))
            .collect();
        charged.extend(extra_failed.into_iter().map(|j| (j, true)));
        w.hello = None;
        let mut requeued = Vec::new();
        for (j, charge) in charged {
            if books.results[j].is_some() {
                continue;
            }
            if !charge {
                books.attempts[j] -= 1;
                schedule.requeue(j, k);
                requeued.push(j);
            } else if books.attempts[j] >= self.opts.max_attempts {
                let failure = JobFailure::Failed {
                    attempts: books.attempts[j],
                    reason: format!("worker {k} {reason}"),
                };
                display.log(&format!("job {j}: {failure}"));
                if books.resolve(j, Err(failure)) {
                    let n = books.results.len();
                    progress(
                        books.resolved,
                        n,
                        j,
                        books.results[j].as_ref().expect("set"),
                    );
                }
            } else {
                schedule.requeue(j, k);
                requeued.push(j);
            }
        }
        display.log(&format!(
            "worker {k} (pid {}, generation {}) {reason}; re-queued job(s) {requeued:?}",
            w.pid, w.generation
        ));
        let start_failures = if started { 0 } else { w.start_failures + 1 };
        let generation = w.generation + 1;
        // Free the dead worker's shared memory before its replacement opens new services.
        let _ = node.try_cleanup_dead_nodes();
        if start_failures >= MAX_START_FAILURES || books.resolved == books.results.len() {
            w.retired = true;
            if start_failures >= MAX_START_FAILURES {
                display.log(&format!(
                    "worker {k}: failed to start {start_failures} times in a row; slot given up"
                ));
            }
            return;
        }
        match self.spawn(node, k, generation) {
            Ok(mut fresh) => {
                fresh.start_failures = start_failures;
                self.stats[k].restarts += 1;
                self.stats[k].pids.push(fresh.pid);
                display.log(&format!(
                    "worker {k} replaced: pid {} (generation {generation})",
                    fresh.pid
                ));
                workers[k] = fresh;
            }
            Err(e) => {
                display.log(&format!("worker {k}: cannot spawn a replacement: {e}"));
                workers[k].retired = true;
            }
        }
    }

    /// Stops every worker: a Shutdown request to idle ones, SIGTERM to busy ones, SIGKILL to
    /// whatever is still alive after a grace period; reaps them all.
    fn shutdown(&self, workers: &mut [Worker]) {
        // A worker still starting is not killed half-way through creating its iceoryx2 node
        // (that would leave files no dead-node cleanup recognises): wait until its server is
        // up (or it exited), then it gets Shutdown like an idle one.
        let settle = Instant::now() + Duration::from_secs(2);
        while Instant::now() < settle
            && workers.iter_mut().any(|w| {
                !w.ready
                    && !w.retired
                    && w.factory.dynamic_config().number_of_servers() == 0
                    && matches!(w.child.try_wait(), Ok(None))
            })
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        for w in workers.iter_mut() {
            if w.retired {
                // Killed and reaped when it was given up: its pid may belong to another
                // process by now.
                continue;
            }
            if !w.ready
                && w.in_flight.is_empty()
                && w.factory.dynamic_config().number_of_servers() > 0
                && ipc::send_request(&w.client, &Request::Shutdown).is_ok()
            {
                let _ = w.wake.notify();
                continue;
            }
            if w.ready
                && w.in_flight.is_empty()
                && ipc::send_request(&w.client, &Request::Shutdown).is_ok()
            {
                let _ = w.wake.notify();
                continue;
            }
            // SAFETY: kill(2) on our own child's pid.
            unsafe { libc::kill(w.pid as libc::pid_t, libc::SIGTERM) };
        }
        let deadline = Instant::now() + Duration::from_secs(2);
        for w in workers.iter_mut() {
            loop {
                match w.child.try_wait() {
                    Ok(Some(_)) | Err(_) => break,
                    Ok(None) if Instant::now() < deadline => {
                        std::thread::sleep(Duration::from_millis(10))
                    }
                    Ok(None) => {
                        let _ = w.child.kill();
                        let _ = w.child.wait();
                        break;
                    }
                }
            }
        }
    }
}

impl WorkerPool {
    /// IPC round trips without solving: one worker, `count` pings one after another, each with
    /// a request of `payload.len()` bytes of ballast and an answer of `reply_bytes` bytes (the
    /// sizes of a real job and its result). Returns the round-trip seconds of each.
    pub fn ping_round_trips(
        &mut self,
        payload: &[u8],
        reply_bytes: usize,
        count: usize,
    ) -> Result<Vec<f64>, String> {
        let config = ipc::config(&self.prefix)?;
        let node = NodeBuilder::new()
            .name(&ipc::node_name(&format!(
                "smallgain-{}-coordinator",
                self.run_id
            ))?)
            .config(&config)
            .create::<Svc>()
            .map_err(|e| format!("cannot create the iceoryx2 node: {e:?}"))?;
        let done_factory = node
            .service_builder(&ipc::service_name(&names::done_service(&self.run_id))?)
            .event()
            .create()
            .map_err(|e| format!("cannot create the done service: {e:?}"))?;
        let done = done_factory
            .listener_builder()
            .create()
            .map_err(|e| format!("cannot create the done listener: {e:?}"))?;
        self.stats = vec![WorkerStats::default()];
        let mut display = Display::new();
        let mut w = self.spawn(&node, 0, 0)?;
        let start = Instant::now();
        while !w.ready {
            let _ = done.timed_wait(|_| {}, TICK);
            let (_, failure) = self.poll(0, &mut w, &[], &mut display);
            if let Some(f) = failure {
                let _ = w.child.kill();
                let _ = w.child.wait();
                return Err(format!("worker {f}"));
            }
            if start.elapsed() > self.opts.startup_limit {
                return Err("worker did not start".into());
            }
        }
        let mut out = Vec::with_capacity(count);
        for c in 0..count as u64 {
            let req = Request::Ping {
                correlation_id: c,
                payload: payload.to_vec(),
                reply_bytes: reply_bytes as u32,
            };
            let t = Instant::now();
            let pending = ipc::send_request(&w.client, &req)?;
            let _ = w.wake.notify();
            loop {
                let got = pending
                    .receive()
                    .map_err(|e| format!("receive: {e:?}"))?
                    .map(|r| decode::<Response>(r.payload(), MAX_RESPONSE_BYTES));
                match got {
                    Some(Ok(Response::Heartbeat { correlation_id, .. })) if correlation_id == c => {
                        break
                    }
                    Some(Ok(other)) => {
                        return Err(format!("unexpected answer to a ping: {}", summary(&other)))
                    }
                    Some(Err(e)) => return Err(format!("answer to a ping: {e}")),
                    None => {
                        let _ = done.timed_wait(|_| {}, TICK);
                    }
                }
            }
            out.push(t.elapsed().as_secs_f64());
        }
        self.shutdown(std::slice::from_mut(&mut w));
        drop(w);
        let _ = node.try_cleanup_dead_nodes();
        Ok(out)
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
