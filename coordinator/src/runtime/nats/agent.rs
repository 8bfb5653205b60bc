//! `smallgain agent --nats URL`: one per host. Pulls jobs from the run's work-queue stream
//! (the shared durable consumer, [`super::streams::AGENT_CONSUMER`]) and feeds them to N local
//! worker processes over the iceoryx2 pool ([`crate::runtime::WorkerPool::serve`]), so NATS is
//! between hosts and shared memory inside one. The workers are started once; a job goes to a
//! worker as soon as it is fetched, and its result is published as soon as it is in.
//!
//! - It holds at most [`HELD_PER_WORKER`] jobs per worker (one solving, one queued behind it),
//!   fetching more as results go out, so the other agents share the end of a run.
//! - A job is acked only after its result is published (and the publish acknowledged); while
//!   it is held the agent sends "in progress" every third of the ack wait, so a live agent keeps
//!   its jobs and a killed one loses them to the others after the ack wait.
//! - A job that fails on a worker is nak'ed (redelivered at once, maybe to another host); on
//!   its last allowed delivery the failure is published as its result and the job terminated.
//!   A crashed or hung worker is replaced by the pool meanwhile.
//! - SIGTERM / SIGINT: the pool stops its workers and keeps what has finished (published and
//!   acked), the rest are nak'ed, and the agent exits 0.
//! - It reports its host, its workers and their throughput on stderr every
//!   [`REPORT_EVERY`] while it works and when it stops, and each job's overhead (time held
//!   minus the worker's time) as it is published.

use super::streams::{agent_consumer, ensure_streams, key_of_subject, result_subject};
use super::{connect, host_name, js_err, runtime, NatsError, NatsTarget};
use crate::executor::{Executor, JobFailure, JobResult, WorkerStats};
use crate::runtime::pool::dispatcher::Resolved;
use crate::runtime::pool::serve::{Feed, Waker};
use crate::runtime::{PoolOptions, WorkerPool, WorkerProgram};
use async_nats::jetstream::{self, consumer::PullConsumer, AckKind, Message};
use futures_util::StreamExt;
use iceoryx2_bb_posix::signal::SignalHandler;
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::limits::MAX_REQUEST_BYTES;
use smallgain_protocol::{decode, encode_to_vec, NatsJob, NatsOutcome, NatsResult};
use smallgain_worker::payload::{decode_job, encode_report};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

/// Jobs held per local worker: the pool keeps two requests in flight per worker, so the next
/// job is on the worker when the current one finishes.
pub const HELD_PER_WORKER: usize = 2;
/// How often a working agent prints its throughput.
pub const REPORT_EVERY: Duration = Duration::from_secs(10);

/// Agent settings.
#[derive(Clone, Debug)]
pub struct AgentOptions {
    /// Server and namespace.
    pub target: NatsTarget,
    /// Local worker processes.
    pub workers: usize,
    /// The consumer's ack wait (set when the agent creates the consumer).
    pub ack_wait: Duration,
    /// The consumer's max-deliver count (likewise).
    pub max_deliver: i64,
    /// Wall-clock limit of one job on a local worker.
    pub job_time_limit: Duration,
    /// What starts a worker process (`None`: this executable's `worker` subcommand).
    pub worker_program: Option<WorkerProgram>,
}

/// What an agent did.
#[derive(Debug, Default)]
pub struct AgentSummary {
    /// Jobs whose result it published.
    pub solved: usize,
    /// Jobs it handed back (nak) for another try.
    pub handed_back: usize,
}

/// One job taken from the stream.
struct Taken {
    msg: Message,
    key: String,
    delivered: u32,
    received: Instant,
}

/// What the fetching task, the result tasks and the pool's feed share.
struct Shared {
    host: String,
    pid: u32,
    workers: usize,
    max_deliver: i64,
    target: NatsTarget,
    js: jetstream::Context,
    /// Jobs fetched and not yet settled, by tag.
    held: Mutex<HashMap<u64, Taken>>,
    /// Settles in progress or not started (held jobs plus publishing ones).
    unsettled: AtomicUsize,
    /// Woken when a job is settled (room to fetch another).
    room: tokio::sync::Notify,
    waker: Mutex<Option<Waker>>,
    stop: AtomicBool,
    solved: AtomicUsize,
    handed_back: AtomicUsize,
    /// Sum of the solved jobs' overheads (µs) and worker seconds (µs), for the reports.
    overhead_us: AtomicU64,
    worker_us: AtomicU64,
}

/// Runs the agent until SIGTERM / SIGINT.
pub fn run_agent(opts: AgentOptions) -> Result<AgentSummary, NatsError> {
    // Install the signal handler the worker pool also reads, before anything can be killed.
    let _ = SignalHandler::termination_requested();
    let rt = runtime()?;
    let host = host_name();
    let pid = std::process::id();
    let client = rt.block_on(connect(
        &opts.target,
        &format!("smallgain agent {host}:{pid}"),
        Duration::from_secs(30),
    ))?;
    let js = {
        let _in = rt.enter();
        jetstream::new(client)
    };
    let consumer = rt.block_on(async {
        let (jobs, _) = ensure_streams(&js, &opts.target).await?;
        agent_consumer(&jobs, opts.ack_wait, opts.max_deliver).await
    })?;
    let mut pool = WorkerPool::new(PoolOptions {
        workers: opts.workers,
        in_flight: HELD_PER_WORKER,
        max_attempts: 1,
        job_time_limit: opts.job_time_limit,
        worker_program: opts.worker_program.clone(),
        ..PoolOptions::default()
    })
    .map_err(|e| js_err("start the worker pool")(&e))?;
    eprintln!(
        "agent {host} (pid {pid}): {} worker(s), namespace {}, server {}, ack wait {:.1} s, max deliver {}",
        opts.workers,
        opts.target.namespace,
        opts.target.shown_url(),
        opts.ack_wait.as_secs_f64(),
        opts.max_deliver
    );
    let shared = Arc::new(Shared {
        host,
        pid,
        workers: opts.workers,
        max_deliver: opts.max_deliver,
        target: opts.target.clone(),
        js,
        held: Mutex::new(HashMap::new()),
        unsettled: AtomicUsize::new(0),
        room: tokio::sync::Notify::new(),
        waker: Mutex::new(None),
        stop: AtomicBool::new(false),
        solved: AtomicUsize::new(0),
        handed_back: AtomicUsize::new(0),
        overhead_us: AtomicU64::new(0),
        worker_us: AtomicU64::new(0),
    });
    let t0 = Instant::now();
    let (tx, rx) = mpsc::channel();
    let limit = opts.workers.max(1) * HELD_PER_WORKER;
    let fetcher = rt.spawn(fetch_loop(consumer, shared.clone(), tx, limit));
    let beat = rt.spawn(heartbeat(shared.clone(), opts.ack_wait / 3, t0));
    let mut feed = AgentFeed {
        rx,
        shared: shared.clone(),
        rt: rt.handle().clone(),
    };
    let served = pool.serve(&mut feed);
    // Stop fetching; hand back what the pool never got; let the publishes finish.
    shared.stop.store(true, Ordering::Relaxed);
    shared.room.notify_one();
    let _ = rt.block_on(async { tokio::time::timeout(Duration::from_secs(3), fetcher).await });
    for (tag, _) in feed.rx.try_iter() {
        let tk = shared.held.lock().ok().and_then(|mut h| h.remove(&tag));
        if let Some(tk) = tk {
            let _ = rt.block_on(tk.msg.ack_with(AckKind::Nak(None)));
            shared.handed_back.fetch_add(1, Ordering::Relaxed);
            shared.unsettled.fetch_sub(1, Ordering::Relaxed);
        }
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while shared.unsettled.load(Ordering::Relaxed) > 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    beat.abort();
    if let Err(e) = served {
        eprintln!("agent: worker pool: {e}");
    }
    report(&shared, t0, "stopping", pool.worker_stats().as_deref());
    drop(pool);
    Ok(AgentSummary {
        solved: shared.solved.load(Ordering::Relaxed),
        handed_back: shared.handed_back.load(Ordering::Relaxed),
    })
}

/// The pool's side: jobs from the fetching task, results out to publishing tasks.
struct AgentFeed {
    rx: mpsc::Receiver<(u64, SubsystemJob)>,
    shared: Arc<Shared>,
    rt: tokio::runtime::Handle,
}

impl Feed for AgentFeed {
    fn attach(&mut self, waker: Waker) {
        if let Ok(mut w) = self.shared.waker.lock() {
            *w = Some(waker);
        }
    }

    fn arrived(&mut self) -> Vec<(u64, SubsystemJob)> {
        self.rx.try_iter().collect()
    }

    fn finished(&mut self, tag: u64, done: Resolved) {
        let tk = self
            .shared
            .held
            .lock()
            .ok()
            .and_then(|mut h| h.remove(&tag));
        let Some(tk) = tk else { return };
        let shared = self.shared.clone();
        self.rt.spawn(async move {
            settle(&shared, tk, &done.job, &done.result, done.worker_seconds).await;
            shared.unsettled.fetch_sub(1, Ordering::Relaxed);
            shared.room.notify_one();
        });
    }

    fn closed(&self) -> bool {
        false
    }
}

/// Keeps up to `limit` jobs held: fetches (waiting up to a second for the first), checks each
/// job, hands it to the pool and wakes it.
async fn fetch_loop(
    consumer: PullConsumer,
    shared: Arc<Shared>,
    tx: mpsc::Sender<(u64, SubsystemJob)>,
    limit: usize,
) {
    let mut tag = 0u64;
    while !shared.stop.load(Ordering::Relaxed) {
        let room = limit.saturating_sub(shared.unsettled.load(Ordering::Relaxed));
        if room == 0 {
            let _ = tokio::time::timeout(Duration::from_millis(500), shared.room.notified()).await;
            continue;
        }
        let mut sent = false;
        for tk in fetch(&consumer, room).await {
            let job = match check_job(&tk) {
                Ok(job) => job,
                Err(e) => {
                    eprintln!("agent: job {} refused: {e}", tk.key);
                    shared.unsettled.fetch_add(1, Ordering::Relaxed);
                    finish(&shared, tk, NatsOutcome::Input(e), AckKind::Ack, 0.0).await;
                    shared.unsettled.fetch_sub(1, Ordering::Relaxed);
                    continue;
                }
            };
            tag += 1;
            shared.unsettled.fetch_add(1, Ordering::Relaxed);
            if let Ok(mut h) = shared.held.lock() {
                h.insert(tag, tk);
            }
            if tx.send((tag, job)).is_err() {
                return;
            }
            sent = true;
        }
        if sent {
            if let Some(w) = shared.waker.lock().ok().and_then(|w| w.clone()) {
                w.wake();
            }
        }
    }
}

/// The job in `tk`, if it decodes and is the job its subject names.
fn check_job(tk: &Taken) -> Result<SubsystemJob, String> {
    let j =
        decode::<NatsJob>(&tk.msg.payload, MAX_REQUEST_BYTES + 4096).map_err(|e| e.to_string())?;
    let job = decode_job(&j.payload).map_err(|e| e.to_string())?;
    if j.key != tk.key || job.content_key() != tk.key {
        return Err(format!("job on {} is not job {}", tk.msg.subject, tk.key));
    }
    Ok(job)
}

/// Up to `batch` jobs: waits up to a second for the first, then takes what is there.
async fn fetch(consumer: &PullConsumer, batch: usize) -> Vec<Taken> {
    let mut out = Vec::new();
    let take = |out: &mut Vec<Taken>, m: Message| {
        let delivered = m.info().map_or(1, |i| i.delivered.max(1) as u32);
        out.push(Taken {
            key: key_of_subject(m.subject.as_str()).to_string(),
            msg: m,
            delivered,
            received: Instant::now(),
        });
    };
    let first = consumer
        .batch()
        .max_messages(1)
        .expires(Duration::from_secs(1))
        .messages()
        .await;
    match first {
        Ok(s) => {
            let mut s = Box::pin(s);
            while let Some(Ok(m)) = s.next().await {
                take(&mut out, m);
            }
        }
        Err(_) => {
            // The server is away: wait a little before trying again.
            tokio::time::sleep(Duration::from_millis(200)).await;
            return out;
        }
    }
    if batch > 1 && !out.is_empty() {
        if let Ok(s) = consumer.fetch().max_messages(batch - 1).messages().await {
            let mut s = Box::pin(s);
            while let Some(Ok(m)) = s.next().await {
                take(&mut out, m);
            }
        }
    }
    out
}

/// Publishes job `tk`'s result (or hands the job back) and acks it.
async fn settle(shared: &Shared, tk: Taken, job: &SubsystemJob, r: &JobResult, worker: f64) {
    let last = i64::from(tk.delivered) >= shared.max_deliver;
    let (outcome, ack) = match r {
        Ok(report) => match encode_report(report) {
            Ok(bytes) => {
                let (key, delivered, held) = (tk.key.clone(), tk.delivered, tk.received);
                finish(shared, tk, NatsOutcome::Report(bytes), AckKind::Ack, worker).await;
                let total = held.elapsed().as_secs_f64();
                let overhead = (total - worker).max(0.0);
                shared.solved.fetch_add(1, Ordering::Relaxed);
                shared
                    .overhead_us
                    .fetch_add((overhead * 1e6) as u64, Ordering::Relaxed);
                shared
                    .worker_us
                    .fetch_add((worker * 1e6) as u64, Ordering::Relaxed);
                eprintln!(
                    "agent: solved job {key} (subsystem {}) delivery {delivered}: held {:.3} ms, worker {:.3} ms, overhead {:.3} ms",
                    job.subsystem,
                    total * 1e3,
                    worker * 1e3,
                    overhead * 1e3
                );
                return;
            }
            Err(e) => (NatsOutcome::Input(e.to_string()), AckKind::Ack),
        },
        Err(JobFailure::Input(e)) => (NatsOutcome::Input(e.clone()), AckKind::Ack),
        Err(JobFailure::Failed { reason, .. }) if last => {
            eprintln!(
                "agent: job {} failed on its last delivery ({}): {reason}; reporting it failed",
                tk.key, tk.delivered
            );
            (
                NatsOutcome::Failed {
                    attempts: tk.delivered,
                    reason: reason.clone(),
                },
                AckKind::Term,
            )
        }
        Err(f) => {
            eprintln!(
                "agent: job {} failed on delivery {}: {f}; handing it back",
                tk.key, tk.delivered
            );
            let _ = tk.msg.ack_with(AckKind::Nak(None)).await;
            shared.handed_back.fetch_add(1, Ordering::Relaxed);
            return;
        }
    };
    finish(shared, tk, outcome, ack, worker).await;
}

/// Publishes `outcome` as job `tk`'s result, waits for the stream's ack (retrying while
/// the server is away), then acks the job with `ack`.
async fn finish(shared: &Shared, tk: Taken, outcome: NatsOutcome, ack: AckKind, worker: f64) {
    let msg = NatsResult {
        key: tk.key.clone(),
        host: shared.host.clone(),
        agent_pid: shared.pid,
        workers: shared.workers as u32,
        agent_seconds: tk.received.elapsed().as_secs_f64(),
        worker_seconds: worker,
        delivered: tk.delivered,
        outcome,
    };
    let Ok(body) = encode_to_vec(&msg) else {
        let _ = tk.msg.ack_with(AckKind::Nak(None)).await;
        return;
    };
    let subject = result_subject(&shared.target, &tk.key);
    let mut noted = false;
    loop {
        let sent = match shared
            .js
            .publish(subject.clone(), body.clone().into())
            .await
        {
            Ok(f) => f.await.map(|_| ()).map_err(|e| e.to_string()),
            Err(e) => Err(e.to_string()),
        };
        match sent {
            Ok(()) => break,
            Err(e) => {
                if !noted {
                    eprintln!("agent: publishing the result of {}: {e}; retrying", tk.key);
                    noted = true;
                }
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
        }
    }
    // The result is safe; a lost ack only means the job is solved again after the ack
    // wait (the coordinator ignores a second result).
    for _ in 0..20 {
        if tk.msg.double_ack_with(ack).await.is_ok() {
            return;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Tells the server every `every` that the held jobs are still being worked on; prints the
/// throughput every [`REPORT_EVERY`] while jobs are being solved.
async fn heartbeat(shared: Arc<Shared>, every: Duration, t0: Instant) {
    let mut last_report = Instant::now();
    let mut reported = 0;
    loop {
        tokio::time::sleep(every.min(REPORT_EVERY)).await;
        let msgs: Vec<Message> = shared
            .held
            .lock()
            .map(|h| h.values().map(|t| t.msg.clone()).collect())
            .unwrap_or_default();
        for m in msgs {
            let _ = m.ack_with(AckKind::Progress).await;
        }
        let solved = shared.solved.load(Ordering::Relaxed);
        if last_report.elapsed() >= REPORT_EVERY && solved != reported {
            last_report = Instant::now();
            reported = solved;
            report(&shared, t0, "running", None);
        }
    }
}

/// One stderr line: host, workers, throughput, mean overhead per job (and per worker slot when
/// the pool's statistics are given).
fn report(shared: &Shared, t0: Instant, state: &str, slots: Option<&[WorkerStats]>) {
    let wall = t0.elapsed().as_secs_f64();
    let solved = shared.solved.load(Ordering::Relaxed);
    let per_job = |us: &AtomicU64| us.load(Ordering::Relaxed) as f64 * 1e-3 / solved.max(1) as f64;
    let slots: Vec<String> = slots
        .unwrap_or_default()
        .iter()
        .map(|w| {
            format!(
                "worker {} (core {}): {} job(s), {:.2} jobs/s busy, {} restart(s)",
                w.index,
                w.core.map_or("-".into(), |c| c.to_string()),
                w.jobs_done,
                w.jobs_per_second,
                w.restarts
            )
        })
        .collect();
    eprintln!(
        "agent {} (pid {}) {state}: {} worker(s), {solved} job(s) solved, {} handed back, {:.2} jobs/s over {:.1} s, mean per job {:.3} ms worker + {:.3} ms overhead{}{}",
        shared.host,
        shared.pid,
        shared.workers,
        shared.handed_back.load(Ordering::Relaxed),
        solved as f64 / wall.max(1e-9),
        wall,
        per_job(&shared.worker_us),
        per_job(&shared.overhead_us),
        if slots.is_empty() { "" } else { "; " },
        slots.join("; ")
    );
}
