//! The worker runtime: the coordinator's worker-process executor (`supervisor`), the worker
//! process itself (`worker_main`, the hidden `smallgain worker` subcommand), and what they
//! share: iceoryx2 plumbing (`ipc`), payload codecs (`payload`), scheduling, statistics,
//! progress display and fault injection for the tests.

pub mod progress;
pub mod schedule;
pub mod stats;
pub mod supervisor;

pub use smallgain_worker::{ipc, payload, worker_main};
pub use supervisor::{default_workers, PoolOptions, WorkerPool};
