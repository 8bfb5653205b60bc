//! The pool fed job by job: [`WorkerPool::serve`] keeps the workers busy with jobs as a
//! [`Feed`] hands them over (the NATS agent's stream) and gives each result back as soon as
//! it is in, with the same supervision as a batch (a killed or hung worker is replaced and its
//! job retried, up to the attempts allowed).
//!
//! The pool's thread blocks on the iceoryx2 wait set, which only worker answers wake; a job
//! that arrives from another thread wakes it through a [`Waker`]: a small thread with its own
//! iceoryx2 node that notifies the run's done event, so a new job is on a worker within
//! microseconds rather than at the next tick.

use super::dispatcher::{Dispatcher, Resolved};
use super::link::Link;
use super::{PoolError, WorkerPool};
use crate::executor::JobResult;
use iceoryx2::prelude::*;
use smallgain_barrier::SubsystemJob;
use smallgain_protocol::names;
use smallgain_worker::ipc::{self, Svc};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;

/// What feeds a serving pool and takes its results.
pub trait Feed {
    /// Called once the workers are up, with what wakes the pool when a job arrives.
    fn attach(&mut self, waker: Waker);
    /// The jobs that arrived since the last call (never blocks), each with the caller's tag.
    fn arrived(&mut self) -> Vec<(u64, SubsystemJob)>;
    /// The result of the job tagged `tag` (also for a job interrupted by Ctrl-C / SIGTERM).
    fn finished(&mut self, tag: u64, done: Resolved);
    /// Whether no more jobs will come: the pool returns once the fed ones are resolved.
    fn closed(&self) -> bool;
}

/// Wakes a serving pool (cheap to clone, usable from any thread).
#[derive(Clone)]
pub struct Waker {
    tx: mpsc::Sender<()>,
}

impl Waker {
    /// Wakes the pool to look at its feed.
    pub fn wake(&self) {
        let _ = self.tx.send(());
    }
}

/// The thread behind the [`Waker`]s of one link.
pub(super) struct WakerThread {
    tx: mpsc::Sender<()>,
    stop: Arc<AtomicBool>,
    join: std::thread::JoinHandle<()>,
}

impl WakerThread {
    /// Starts the thread: its own node on `link`'s configuration, a notifier on the run's done
    /// event.
    pub(super) fn start(link: &Link, run_id: &str) -> Result<WakerThread, PoolError> {
        let config = link.config().clone();
        let service = names::done_service(run_id);
        let node_name = format!("smallgain-{run_id}-waker");
        let (tx, rx) = mpsc::channel::<()>();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), PoolError>>();
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = stop.clone();
        let join = std::thread::spawn(move || {
            let setup = |action| {
                move |e: &dyn std::fmt::Debug| PoolError::Setup {
                    action,
                    reason: format!("{e:?}"),
                }
            };
            let ports = (|| {
                let node = NodeBuilder::new()
                    .name(&ipc::node_name(&node_name)?)
                    .config(&config)
                    .create::<Svc>()
                    .map_err(|e| setup("create the waker's node")(&e))?;
                let done = node
                    .service_builder(&ipc::service_name(&service)?)
                    .event()
                    .open()
                    .map_err(|e| setup("open the done service")(&e))?;
                let notifier = done
                    .notifier_builder()
                    .create()
                    .map_err(|e| setup("create the waker's notifier")(&e))?;
                Ok::<_, PoolError>((notifier, done, node))
            })();
            let (notifier, _done, _node) = match ports {
                Ok(p) => {
                    let _ = ready_tx.send(Ok(()));
                    p
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            while rx.recv().is_ok() && !stopping.load(Ordering::Relaxed) {
                while rx.try_recv().is_ok() {}
                let _ = notifier.notify();
            }
        });
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(WakerThread { tx, stop, join }),
            Ok(Err(e)) => {
                let _ = join.join();
                Err(e)
            }
            Err(_) => Err(PoolError::Setup {
                action: "start the waker thread",
                reason: "it ended at start".into(),
            }),
        }
    }

    /// A waker for this thread.
    pub(super) fn waker(&self) -> Waker {
        Waker {
            tx: self.tx.clone(),
        }
    }

    /// Ends the thread (its node is gone when this returns).
    pub(super) fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.tx.send(());
        let _ = self.join.join();
    }
}

/// Gives the results resolved since the last call to `feed`.
fn hand_out(session: &mut super::Session, tags: &mut HashMap<usize, u64>, feed: &mut dyn Feed) {
    for r in session.dispatcher.take_resolved() {
        if let Some(tag) = tags.remove(&r.index) {
            feed.finished(tag, r);
        }
    }
}

impl WorkerPool {
    /// Serves `feed` until it is closed and its jobs are resolved, or Ctrl-C / SIGTERM (then the
    /// jobs not finished are handed back as interrupted); whether it was interrupted. The
    /// workers stay up for the next call unless it was.
    pub fn serve(&mut self, feed: &mut dyn Feed) -> Result<bool, PoolError> {
        let mut quiet = |_: usize, _: usize, _: usize, _: &JobResult| {};
        let mut reporter = super::events::Reporter::new(&mut quiet);
        let dispatcher = Dispatcher::streaming(&self.opts);
        self.ensure_live(dispatcher.workers(), &mut reporter)?;
        let live = self.live.as_mut().expect("ensured");
        if live.waker.is_none() {
            live.waker = Some(WakerThread::start(&live.link, &self.spawner.run_id)?);
        }
        let mut tags: HashMap<usize, u64> = HashMap::new();
        self.with_session(dispatcher, &mut reporter, |session, waitset| {
            if let Some(w) = session.waker.clone() {
                feed.attach(w);
            }
            let interrupted = loop {
                for (tag, job) in feed.arrived() {
                    tags.insert(session.dispatcher.push(job), tag);
                }
                session.fill();
                hand_out(session, &mut tags, feed);
                if feed.closed() && session.dispatcher.done() {
                    break false;
                }
                if !session.dispatcher.done() && session.all_retired() {
                    hand_out(session, &mut tags, feed);
                    return Err(PoolError::NotStarted);
                }
                if session.step(waitset)? {
                    break true;
                }
                hand_out(session, &mut tags, feed);
            };
            if interrupted {
                session.dispatcher.interrupt();
                hand_out(session, &mut tags, feed);
            }
            Ok((interrupted, interrupted))
        })
    }
}
