//! Per-worker statistics, as written to the `workers` section of report.json. The type belongs
//! to the executor interface ([`crate::executor`]); it is re-exported here for the runtime's
//! users.

pub use crate::executor::WorkerStats;
