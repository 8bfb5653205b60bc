//! `run --nats URL`: the NATS executor. For one `solve_all` it
//!
//! 1. creates or opens the run's streams ([`super::streams`]) and reads the results already in
//!    the results stream (a resumed run: the jobs a killed coordinator left behind were solved
//!    meanwhile, or are still queued);
//! 2. publishes one message per job that has no result yet, with the job's content key as the
//!    message id, so a job still queued from an earlier run is not queued twice (a job whose
//!    earlier result was a failure is re-queued under a fresh id);
//! 3. collects results until every job has one, or Ctrl-C / SIGTERM (the jobs stay in the
//!    stream: a later run picks their results up).
//!
//! It logs the median per-job overhead of the transport: publish → result received, minus the
//! worker's time on the job as the agent reports it. With all jobs published at once this
//! includes the wait in the queue; `SMALLGAIN_NATS_WINDOW=N` keeps at most N jobs outstanding
//! (N = 1: one job at a time, the overhead in isolation — the benchmark's setting).
//!
//! It is not [`Executor::trusted`]: the pipeline re-proves every result before use, so an agent
//! can waste time but not forge a bound. Statistics are per agent (host and pid).

use super::streams::{ensure_streams, job_subject, key_of_subject, result_subject};
use super::{connect, js_err, runtime, NatsError, NatsTarget};
use crate::executor::{Executor, JobFailure, JobResult, Progress, WorkerStats};
use crate::runtime::pool::new_run_id;
use async_nats::jetstream::{self, consumer, message::PublishMessage};
use futures_util::StreamExt;
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::limits::MAX_RESPONSE_BYTES;
use smallgain_protocol::{decode, encode_to_vec, NatsJob, NatsOutcome, NatsResult};
use smallgain_worker::payload::{decode_report, encode_job};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Garbage answers tolerated per job before it is reported failed.
const MAX_GARBAGE: u32 = 3;
/// How often a note on the jobs still outstanding is printed.
const WAITING_NOTE: Duration = Duration::from_secs(30);
/// Caps the jobs outstanding at a time (benchmarks; default: all at once).
pub const WINDOW_ENV: &str = "SMALLGAIN_NATS_WINDOW";

/// The NATS executor.
pub struct NatsExecutor {
    target: NatsTarget,
    rt: tokio::runtime::Runtime,
    js: jetstream::Context,
    stats: Vec<WorkerStats>,
    /// Jobs of the last `solve_all` whose result was already in the results stream.
    pub from_stream: usize,
    /// Jobs of the last `solve_all` this run published.
    pub published: usize,
}

impl NatsExecutor {
    /// Connects to the server (retrying for a few seconds).
    pub fn connect(target: NatsTarget) -> Result<NatsExecutor, NatsError> {
        let rt = runtime()?;
        let client = rt.block_on(connect(&target, "smallgain run", Duration::from_secs(10)))?;
        // The context spawns its ack task on the runtime.
        let js = {
            let _in = rt.enter();
            jetstream::new(client)
        };
        Ok(NatsExecutor {
            target,
            rt,
            js,
            stats: Vec::new(),
            from_stream: 0,
            published: 0,
        })
    }
}

/// One `solve_all` in progress.
struct Collect<'j, 'p, 'q> {
    jobs: &'j [SubsystemJob],
    by_key: HashMap<String, Vec<usize>>,
    results: Vec<Option<JobResult>>,
    resolved: usize,
    garbage: HashMap<String, u32>,
    agents: HashMap<(String, u32), usize>,
    stats: Vec<WorkerStats>,
    progress: &'p mut Progress<'q>,
    t0: Instant,
    /// When each key of this run was published (until its result came).
    open: HashMap<String, Instant>,
    /// Publish → result minus worker seconds, per job of this run.
    overheads: Vec<f64>,
}

/// What a result message did.
enum Taken {
    /// It resolved (or was a duplicate of) its jobs.
    Used,
    /// A failure from an earlier run: the job is re-queued.
    OldFailure(String),
    /// Garbage for this key: re-queue the job (or it failed for good).
    Garbage(String),
    /// Not one of this run's jobs.
    Foreign,
}

impl Collect<'_, '_, '_> {
    fn resolve(&mut self, k: usize, r: JobResult) {
        if self.results[k].is_some() {
            return;
        }
        self.resolved += 1;
        (self.progress)(self.resolved, self.jobs.len(), k, &r);
        self.results[k] = Some(r);
    }

    fn done(&self) -> bool {
        self.resolved == self.jobs.len()
    }

    /// Takes one result message (`old`: it was in the stream before this run published).
    fn take(&mut self, subject: &str, payload: &[u8], old: bool) -> Taken {
        let key = key_of_subject(subject).to_string();
        let Some(ks) = self.by_key.get(&key).cloned() else {
            return Taken::Foreign;
        };
        if ks.iter().all(|&k| self.results[k].is_some()) {
            return Taken::Used;
        }
        let msg = match decode::<NatsResult>(payload, MAX_RESPONSE_BYTES) {
            Ok(m) if m.key == key => m,
            Ok(m) => {
                eprintln!("warning: nats: result on {subject} names job {}", m.key);
                return Taken::Garbage(key);
            }
            Err(e) => {
                eprintln!("warning: nats: result on {subject} does not decode: {e}");
                return Taken::Garbage(key);
            }
        };
        let r = match &msg.outcome {
            NatsOutcome::Report(bytes) => match decode_report(bytes, &self.jobs[ks[0]]) {
                Ok(report) => Ok(report),
                Err(e) => {
                    eprintln!(
                        "warning: nats: result of job {key} from {}:{} does not decode: {e}",
                        msg.host, msg.agent_pid
                    );
                    return Taken::Garbage(key);
                }
            },
            _ if old => return Taken::OldFailure(key),
            NatsOutcome::Failed { attempts, reason } => Err(JobFailure::Failed {
                attempts: *attempts,
                reason: format!("on {}: {reason}", msg.host),
            }),
            NatsOutcome::Input(reason) => Err(JobFailure::Failed {
                attempts: msg.delivered,
                reason: format!("refused on {}: {reason}", msg.host),
            }),
        };
        if r.is_ok() && !old {
            self.record(&msg);
        }
        if let Some(t) = self.open.remove(&key) {
            if !old && r.is_ok() {
                self.overheads
                    .push((t.elapsed().as_secs_f64() - msg.worker_seconds).max(0.0));
            }
        }
        for &k in &ks {
            self.resolve(k, r.clone());
        }
        Taken::Used
    }

    /// Counts a result of this run for its agent.
    fn record(&mut self, msg: &NatsResult) {
        let next = self.stats.len();
        let slot = *self
            .agents
            .entry((msg.host.clone(), msg.agent_pid))
            .or_insert(next);
        if slot == next {
            self.stats.push(WorkerStats {
                index: slot,
                pids: vec![msg.agent_pid],
                host: Some(msg.host.clone()),
                agent_workers: Some(msg.workers),
                ..WorkerStats::default()
            });
        }
        let at = self.t0.elapsed().as_secs_f64();
        self.stats[slot].record(msg.agent_seconds, 0.0, at);
    }
}

/// The jobs of a `solve_all` not yet published.
struct Pending {
    /// Key and message id, in publishing order.
    todo: std::collections::VecDeque<(String, String)>,
    /// Jobs outstanding at most.
    window: usize,
    /// Publishes that were duplicates (the job was still queued from an earlier run).
    queued: usize,
}

/// Logs the median per-job overhead of this run's results.
fn overhead_note(namespace: &str, o: &mut [f64]) {
    if o.is_empty() {
        return;
    }
    o.sort_by(f64::total_cmp);
    let median = if o.len() % 2 == 1 {
        o[o.len() / 2]
    } else {
        (o[o.len() / 2 - 1] + o[o.len() / 2]) / 2.0
    };
    eprintln!(
        "nats {namespace}: per-job overhead (publish to result, minus the worker's time): median {:.3} ms over {} job(s)",
        median * 1e3,
        o.len()
    );
}

/// Waits for the first of SIGINT / SIGTERM.
async fn interrupted() {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = async {
            match term.as_mut() {
                Some(t) => { t.recv().await; }
                None => std::future::pending::<()>().await,
            }
        } => {}
    }
}

impl NatsExecutor {
    /// Publishes job `key` (retrying while the server is away); whether it was a duplicate.
    async fn publish(&self, key: &str, payload: &[u8], id: &str) -> Result<bool, NatsError> {
        let body = encode_to_vec(&NatsJob {
            key: key.to_string(),
            payload: payload.to_vec(),
        })
        .map_err(|e| js_err("encode a job")(&e))?;
        let mut tries = 0u32;
        loop {
            let sent = self
                .js
                .send_publish(
                    job_subject(&self.target, key),
                    PublishMessage::build()
                        .payload(body.clone().into())
                        .message_id(id),
                )
                .await;
            let acked = match sent {
                Ok(ack) => ack.await.map_err(|e| e.to_string()),
                Err(e) => Err(e.to_string()),
            };
            match acked {
                Ok(a) => return Ok(a.duplicate),
                Err(e) if tries < 150 => {
                    if tries == 0 {
                        eprintln!("note: nats: publishing job {key}: {e}; retrying");
                    }
                    tries += 1;
                    tokio::time::sleep(Duration::from_millis(200)).await;
                }
                Err(e) => return Err(js_err("publish a job")(&e)),
            }
        }
    }

    /// Takes results until every job has one (a garbage answer re-queues its job) or the
    /// process is told to stop.
    async fn wait<S>(
        &mut self,
        c: &mut Collect<'_, '_, '_>,
        messages: &mut std::pin::Pin<Box<S>>,
        payloads: &HashMap<String, Vec<u8>>,
        pending: &mut Pending,
    ) -> Result<(), NatsError>
    where
        S: futures_util::Stream<Item = Result<jetstream::Message, consumer::pull::OrderedError>>,
    {
        let jobs = c.jobs;
        let stop = interrupted();
        tokio::pin!(stop);
        let mut last_note = Instant::now();
        self.top_up(c, payloads, pending).await?;
        while !c.done() {
            tokio::select! {
                _ = &mut stop => {
                    eprintln!("nats: interrupted: {} job(s) stay in the stream for a later run", jobs.len() - c.resolved);
                    break;
                }
                m = messages.next() => match m {
                    Some(Ok(m)) => {
                        if let Taken::Garbage(key) = c.take(m.subject.as_str(), &m.payload, false) {
                            let n = c.garbage.entry(key.clone()).or_insert(0);
                            *n += 1;
                            if *n >= MAX_GARBAGE {
                                for k in c.by_key[&key].clone() {
                                    c.resolve(k, Err(JobFailure::Failed { attempts: MAX_GARBAGE, reason: "agents answered garbage".into() }));
                                }
                            } else {
                                let id = format!("{key}-{}", new_run_id());
                                self.publish(&key, &payloads[&key], &id).await?;
                            }
                        }
                    }
                    Some(Err(e)) => {
                        eprintln!("note: nats: results: {e}; resubscribing");
                        tokio::time::sleep(Duration::from_millis(200)).await;
                    }
                    None => return Err(js_err("read the results")(&"the subscription ended")),
                },
                _ = tokio::time::sleep(WAITING_NOTE) => {}
            }
            self.top_up(c, payloads, pending).await?;
            if last_note.elapsed() >= WAITING_NOTE {
                last_note = Instant::now();
                eprintln!(
                    "nats {}: waiting for agents: {} of {} job(s) have results",
                    self.target.namespace,
                    c.resolved,
                    jobs.len()
                );
            }
        }
        Ok(())
    }

    /// Publishes queued jobs while fewer than the window are outstanding.
    async fn top_up(
        &mut self,
        c: &mut Collect<'_, '_, '_>,
        payloads: &HashMap<String, Vec<u8>>,
        pending: &mut Pending,
    ) -> Result<(), NatsError> {
        while c.open.len() < pending.window {
            let Some((key, id)) = pending.todo.pop_front() else {
                break;
            };
            c.open.insert(key.clone(), Instant::now());
            if self.publish(&key, &payloads[&key], &id).await? {
                pending.queued += 1;
            } else {
                self.published += 1;
            }
        }
        Ok(())
    }

    async fn solve(
        &mut self,
        jobs: &[SubsystemJob],
        progress: &mut Progress<'_>,
    ) -> Result<Vec<JobResult>, NatsError> {
        let (_, results_stream) = ensure_streams(&self.js, &self.target).await?;
        let mut c = Collect {
            jobs,
            by_key: HashMap::new(),
            results: vec![None; jobs.len()],
            resolved: 0,
            garbage: HashMap::new(),
            agents: HashMap::new(),
            stats: Vec::new(),
            progress,
            t0: Instant::now(),
            open: HashMap::new(),
            overheads: Vec::new(),
        };
        let mut payloads: HashMap<String, Vec<u8>> = HashMap::new();
        for (k, job) in jobs.iter().enumerate() {
            let key = job.content_key();
            match encode_job(job) {
                Ok(p) => {
                    payloads.entry(key.clone()).or_insert(p);
                    c.by_key.entry(key).or_default().push(k);
                }
                Err(e) => c.resolve(k, Err(JobFailure::Input(e.to_string()))),
            }
        }
        let filter = result_subject(&self.target, "*");
        let consumer = results_stream
            .create_consumer(consumer::pull::OrderedConfig {
                filter_subject: filter,
                deliver_policy: consumer::DeliverPolicy::All,
                ..Default::default()
            })
            .await
            .map_err(|e| js_err("create the results consumer")(&e))?;
        let mut messages = Box::pin(
            consumer
                .messages()
                .await
                .map_err(|e| js_err("read the results")(&e))?,
        );
        let last = results_stream
            .get_info()
            .await
            .map_err(|e| js_err("read the results stream's state")(&e))?
            .state
            .last_sequence;
        // Results already there (a resumed run).
        let mut requeue: Vec<(String, String)> = Vec::new();
        let mut seen = 0u64;
        while seen < last && !c.done() {
            let next = tokio::time::timeout(Duration::from_secs(10), messages.next()).await;
            let Ok(Some(Ok(m))) = next else { break };
            seen = m.info().map_or(last, |i| i.stream_sequence);
            if let Taken::OldFailure(key) = c.take(m.subject.as_str(), &m.payload, true) {
                requeue.push((key.clone(), format!("{key}-{}", new_run_id())));
            }
        }
        self.from_stream = c.resolved;
        let requeued: Vec<&String> = requeue.iter().map(|(k, _)| k).collect();
        let mut todo: Vec<(String, String)> = c
            .by_key
            .iter()
            .filter(|(key, ks)| {
                !requeued.contains(key) && ks.iter().any(|&k| c.results[k].is_none())
            })
            .map(|(key, _)| (key.clone(), key.clone()))
            .collect();
        todo.extend(requeue);
        todo.sort();
        let window = std::env::var(WINDOW_ENV)
            .ok()
            .and_then(|w| w.parse::<usize>().ok())
            .filter(|&w| w > 0)
            .unwrap_or(usize::MAX);
        let mut pending = Pending {
            todo: todo.into(),
            window,
            queued: 0,
        };
        self.published = 0;
        let total = pending.todo.len();
        self.top_up(&mut c, &payloads, &mut pending).await?;
        eprintln!(
            "nats {}: {} job(s): {} result(s) already in the stream, {} to publish{}",
            self.target.namespace,
            jobs.len(),
            self.from_stream,
            total,
            if window < usize::MAX {
                format!(" ({window} at a time)")
            } else {
                String::new()
            }
        );
        self.wait(&mut c, &mut messages, &payloads, &mut pending)
            .await?;
        eprintln!(
            "nats {}: {} published, {} still queued from an earlier run",
            self.target.namespace, self.published, pending.queued
        );
        overhead_note(&self.target.namespace, &mut c.overheads);
        self.stats = std::mem::take(&mut c.stats);
        Ok(c.results
            .into_iter()
            .map(|r| r.unwrap_or(Err(JobFailure::Interrupted)))
            .collect())
    }
}

impl Executor for NatsExecutor {
    fn solve_all(&mut self, jobs: &[SubsystemJob], progress: &mut Progress) -> Vec<JobResult> {
        self.stats.clear();
        let rt = self.rt.handle().clone();
        match rt.block_on(self.solve(jobs, progress)) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: nats runtime: {e}");
                jobs.iter()
                    .map(|_| {
                        Err(JobFailure::Failed {
                            attempts: 0,
                            reason: format!("nats runtime: {e}"),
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
