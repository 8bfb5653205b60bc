//! The worker runtime on the coordinator's side: the worker-process executor ([`pool`]), the
//! NATS JetStream executor and agent for many hosts ([`nats`]), the
//! order jobs are handed out in ([`schedule`]), per-worker statistics ([`stats`]) and the
//! progress display ([`progress`]). The worker process itself is the `smallgain-worker` crate
//! (worker/src), re-exported here as [`worker_main`], with the payload codecs both sides share
//! ([`payload`]).

pub mod nats;
pub mod pool;
pub mod progress;
pub mod schedule;
pub mod stats;

pub use pool::{default_workers, PoolOptions, WorkerPool, WorkerProgram};
pub use smallgain_worker::{payload, worker_main};
