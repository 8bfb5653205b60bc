//! `smallgain agent --nats URL`: one per host. Pulls jobs from the run's work-queue stream
//! (the shared durable consumer, [`super::streams::AGENT_CONSUMER`]), up to 8 per worker at a
//! time, and feeds them to N local
//! worker processes over the iceoryx2 pool ([`crate::runtime::WorkerPool`]), so NATS is between
//! hosts and shared memory inside one.
//!
//! - A job is acked only after its result is published (and the publish acknowledged); while
//!   it runs the agent sends "in progress" every third of the ack wait, so a live agent keeps
//!   its jobs and a killed one loses them to the others after the ack wait.
//! - A job that fails on a worker is nak'ed (redelivered at once, maybe to another host); on
//!   its last allowed delivery the failure is published as its result and the job terminated.
//! - SIGTERM / SIGINT: the jobs in flight finish (the pool stops its workers and keeps what has
//!   finished), the rest are nak'ed, and the agent exits 0.
//! - It reports its host, its workers and their throughput on stderr after every batch.

use super::streams::{agent_consumer, ensure_streams, result_subject};
use super::{connect, host_name, js_err, runtime, NatsError, NatsTarget};
use crate::executor::{Executor, JobFailure, JobResult, WorkerStats};
use crate::runtime::{PoolOptions, WorkerPool, WorkerProgram};
use async_nats::jetstream::{self, consumer::PullConsumer, AckKind, Message};
use futures_util::StreamExt;
use iceoryx2_bb_posix::signal::SignalHandler;
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::limits::MAX_REQUEST_BYTES;
use smallgain_protocol::{decode, encode_to_vec, NatsJob, NatsOutcome, NatsResult};
use smallgain_worker::payload::{decode_job, encode_report};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Jobs fetched per local worker at a time. Each batch is one `solve_all` of the local pool,
/// which starts its workers afresh, so a batch must be long against a worker's start; the
/// price is coarser sharing between agents at the end of a run.
const BATCH_PER_WORKER: usize = 8;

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

/// What became of a job of a batch.
enum Settled {
    /// Its result was published and the job acked.
    Solved,
    /// It was nak'ed for another delivery.
    HandedBack,
    /// Its failure was published and the job acked or terminated.
    Finished,
}

/// One job taken from the stream.
struct Taken {
    msg: Message,
    key: String,
    delivered: u32,
    received: Instant,
}

struct Agent {
    opts: AgentOptions,
    rt: tokio::runtime::Runtime,
    js: jetstream::Context,
    host: String,
    pid: u32,
    summary: AgentSummary,
    totals: Vec<WorkerStats>,
    t0: Instant,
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
    let mut agent = Agent {
        opts,
        rt,
        js,
        host,
        pid,
        summary: AgentSummary::default(),
        totals: Vec::new(),
        t0: Instant::now(),
    };
    let batch = agent.opts.workers.max(1) * BATCH_PER_WORKER;
    loop {
        if SignalHandler::termination_requested() {
            break;
        }
        let taken = agent.rt.block_on(fetch(&consumer, batch));
        if taken.is_empty() {
            continue;
        }
        if agent.run_batch(&mut pool, taken) {
            break;
        }
    }
    agent.report("stopping");
    Ok(agent.summary)
}

/// Up to `batch` jobs: waits up to a second for the first, then takes what is there.
async fn fetch(consumer: &PullConsumer, batch: usize) -> Vec<Taken> {
    let mut out = Vec::new();
    let take = |out: &mut Vec<Taken>, m: Message| {
        let delivered = m.info().map_or(1, |i| i.delivered.max(1) as u32);
        out.push(Taken {
            key: super::streams::key_of_subject(m.subject.as_str()).to_string(),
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

impl Agent {
    /// Solves one batch on the local pool; whether the agent was told to stop.
    fn run_batch(&mut self, pool: &mut WorkerPool, taken: Vec<Taken>) -> bool {
        let t = Instant::now();
        let mut jobs: Vec<SubsystemJob> = Vec::new();
        let mut held: Vec<Option<Taken>> = Vec::new();
        for tk in taken {
            match decode::<NatsJob>(&tk.msg.payload, MAX_REQUEST_BYTES + 4096)
                .map_err(|e| e.to_string())
                .and_then(|j| {
                    let job = decode_job(&j.payload).map_err(|e| e.to_string())?;
                    if j.key != tk.key || job.content_key() != tk.key {
                        return Err(format!("job on {} is not job {}", tk.msg.subject, tk.key));
                    }
                    Ok(job)
                }) {
                Ok(job) => {
                    jobs.push(job);
                    held.push(Some(tk));
                }
                Err(e) => {
                    eprintln!("agent: job {} refused: {e}", tk.key);
                    let out = NatsOutcome::Input(e);
                    self.rt.block_on(self.finish(tk, out, AckKind::Ack));
                }
            }
        }
        if jobs.is_empty() {
            return false;
        }
        let held = Arc::new(Mutex::new(held));
        let heartbeat = self
            .rt
            .spawn(heartbeat(held.clone(), self.opts.ack_wait / 3));
        let n = jobs.len();
        let _ = pool.solve_all(&jobs, &mut |_, _, k, r: &JobResult| {
            let tk = held.lock().ok().and_then(|mut h| h[k].take());
            if let Some(tk) = tk {
                match self.rt.block_on(self.settle(tk, &jobs[k], r)) {
                    Settled::Solved => self.summary.solved += 1,
                    Settled::HandedBack => self.summary.handed_back += 1,
                    Settled::Finished => {}
                }
            }
        });
        heartbeat.abort();
        let left: Vec<Taken> = held
            .lock()
            .map(|mut h| h.iter_mut().filter_map(Option::take).collect())
            .unwrap_or_default();
        for tk in left {
            self.summary.handed_back += 1;
            let _ = self.rt.block_on(tk.msg.ack_with(AckKind::Nak(None)));
        }
        if let Some(stats) = pool.worker_stats() {
            self.add_stats(&stats);
        }
        eprintln!(
            "agent {}: batch of {n} job(s) in {:.3} s",
            self.host,
            t.elapsed().as_secs_f64()
        );
        self.report("running");
        pool.interrupted
    }

    /// Publishes job `tk`'s result (or hands the job back) and acks it.
    async fn settle(&self, tk: Taken, job: &SubsystemJob, r: &JobResult) -> Settled {
        let last = i64::from(tk.delivered) >= self.opts.max_deliver;
        let (outcome, ack) = match r {
            Ok(report) => match encode_report(report) {
                Ok(bytes) => {
                    eprintln!(
                        "agent: solved job {} (subsystem {}) delivery {}",
                        tk.key, job.subsystem, tk.delivered
                    );
                    self.finish(tk, NatsOutcome::Report(bytes), AckKind::Ack)
                        .await;
                    return Settled::Solved;
                }
                Err(e) => (NatsOutcome::Input(e.to_string()), AckKind::Ack),
            },
            Err(JobFailure::Input(e)) => (NatsOutcome::Input(e.clone()), AckKind::Ack),
            Err(JobFailure::Failed { reason, .. }) if last => (
                NatsOutcome::Failed {
                    attempts: tk.delivered,
                    reason: reason.clone(),
                },
                AckKind::Term,
            ),
            Err(f) => {
                eprintln!(
                    "agent: job {} failed on delivery {}: {f}; handing it back",
                    tk.key, tk.delivered
                );
                let _ = tk.msg.ack_with(AckKind::Nak(None)).await;
                return Settled::HandedBack;
            }
        };
        self.finish(tk, outcome, ack).await;
        Settled::Finished
    }

    /// Publishes `outcome` as job `tk`'s result, waits for the stream's ack (retrying while
    /// the server is away), then acks the job with `ack`.
    async fn finish(&self, tk: Taken, outcome: NatsOutcome, ack: AckKind) {
        let msg = NatsResult {
            key: tk.key.clone(),
            host: self.host.clone(),
            agent_pid: self.pid,
            workers: self.opts.workers as u32,
            agent_seconds: tk.received.elapsed().as_secs_f64(),
            delivered: tk.delivered,
            outcome,
        };
        let Ok(body) = encode_to_vec(&msg) else {
            let _ = tk.msg.ack_with(AckKind::Nak(None)).await;
            return;
        };
        let subject = result_subject(&self.opts.target, &tk.key);
        let mut noted = false;
        loop {
            let sent = match self.js.publish(subject.clone(), body.clone().into()).await {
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

    /// Adds a batch's per-slot statistics to the agent's totals.
    fn add_stats(&mut self, batch: &[WorkerStats]) {
        for w in batch {
            if self.totals.len() <= w.index {
                self.totals.resize_with(w.index + 1, WorkerStats::default);
            }
            let t = &mut self.totals[w.index];
            t.index = w.index;
            t.core = w.core.or(t.core);
            t.jobs_done += w.jobs_done;
            t.busy_seconds += w.busy_seconds;
            t.restarts += w.restarts;
            t.jobs_per_second = if t.busy_seconds > 0.0 {
                t.jobs_done as f64 / t.busy_seconds
            } else {
                0.0
            };
        }
    }

    /// One stderr line: host, workers, throughput.
    fn report(&self, state: &str) {
        let wall = self.t0.elapsed().as_secs_f64();
        let slots: Vec<String> = self
            .totals
            .iter()
            .map(|w| {
                format!(
                    "worker {} (core {}): {} job(s), {:.2} jobs/s busy",
                    w.index,
                    w.core.map_or("-".into(), |c| c.to_string()),
                    w.jobs_done,
                    w.jobs_per_second
                )
            })
            .collect();
        eprintln!(
            "agent {} (pid {}) {state}: {} job(s) solved, {} handed back, {:.2} jobs/s over {:.1} s; {}",
            self.host,
            self.pid,
            self.summary.solved,
            self.summary.handed_back,
            self.summary.solved as f64 / wall.max(1e-9),
            wall,
            slots.join("; ")
        );
    }
}

/// Tells the server every `every` that the held jobs are still being worked on.
async fn heartbeat(held: Arc<Mutex<Vec<Option<Taken>>>>, every: Duration) {
    loop {
        tokio::time::sleep(every).await;
        let msgs: Vec<Message> = held
            .lock()
            .map(|h| h.iter().flatten().map(|t| t.msg.clone()).collect())
            .unwrap_or_default();
        for m in msgs {
            let _ = m.ack_with(AckKind::Progress).await;
        }
    }
}
