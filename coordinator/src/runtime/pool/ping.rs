//! The IPC round-trip benchmark (`smallgain bench workers`): one worker, pings without solving.

use super::events::{Event, Reporter};
use super::handle::{self, summary, WorkerHandle};
use super::link::{Link, Purpose};
use super::{unix, PoolError, WorkerPool, TICK};
use crate::executor::{JobResult, WorkerStats};
use smallgain_protocol::codec::decode;
use smallgain_protocol::limits::MAX_RESPONSE_BYTES;
use smallgain_protocol::{Request, Response};
use smallgain_worker::ipc;
use std::time::Instant;

impl WorkerPool {
    /// IPC round trips without solving: one worker, `count` pings one after another, each with
    /// a request of `payload.len()` bytes of ballast and an answer of `reply_bytes` bytes (the
    /// sizes of a real job and its result). Returns the round-trip seconds of each.
    pub fn ping_round_trips(
        &mut self,
        payload: &[u8],
        reply_bytes: usize,
        count: usize,
    ) -> Result<Vec<f64>, PoolError> {
        let link = Link::open(&self.spawner.prefix, &self.spawner.run_id, Purpose::Ping)?;
        self.stats = vec![WorkerStats::default()];
        let mut w = self.spawner.spawn(&link, 0, 0)?;
        self.await_ready(&link, &mut w)?;
        let mut out = Vec::with_capacity(count);
        for c in 0..count as u64 {
            let req = Request::Ping {
                correlation_id: c,
                payload: payload.to_vec(),
                reply_bytes: reply_bytes as u32,
            };
            let t = Instant::now();
            let pending = ipc::send_request(w.client(), &req)?;
            w.wake();
            loop {
                let got = pending
                    .receive()
                    .map_err(|e| PoolError::Receive {
                        reason: format!("{e:?}"),
                    })?
                    .map(|r| decode::<Response>(r.payload(), MAX_RESPONSE_BYTES));
                match got {
                    Some(Ok(Response::Heartbeat { correlation_id, .. })) if correlation_id == c => {
                        break
                    }
                    Some(Ok(other)) => {
                        return Err(PoolError::UnexpectedAnswer {
                            summary: summary(&other),
                        })
                    }
                    Some(Err(e)) => return Err(PoolError::BadAnswer(e)),
                    None => {
                        let _ = link.done.timed_wait(|_| {}, TICK);
                    }
                }
            }
            out.push(t.elapsed().as_secs_f64());
        }
        handle::shutdown(std::slice::from_mut(&mut w));
        drop(w);
        unix::cleanup_dead_nodes(&link.node);
        Ok(out)
    }

    /// Waits for the benchmark worker's hello.
    fn await_ready(&mut self, link: &Link, w: &mut WorkerHandle) -> Result<(), PoolError> {
        let mut quiet = |_: usize, _: usize, _: usize, _: &JobResult| {};
        let mut reporter = Reporter::new(&mut quiet);
        let limits = self.limits();
        let start = Instant::now();
        while !w.is_ready() {
            let _ = link.done.timed_wait(|_| {}, TICK);
            let polled = w.poll(0, &self.spawner.run_id, &limits, &[]);
            if let Some(h) = polled.hello {
                self.stats[0].core = h.core;
                reporter.event(Event::Ready {
                    slot: 0,
                    pid: h.pid,
                    core: h.core,
                    generation: w.generation,
                });
            }
            if let Some(f) = polled.fault {
                w.kill();
                return Err(PoolError::Worker(f));
            }
            if start.elapsed() > self.opts.startup_limit {
                return Err(PoolError::NotStarted);
            }
        }
        Ok(())
    }
}
