//! # smallgain-worker
//!
//! Per-subsystem barrier-certificate math over the SOS engine, and the worker process.

pub mod barrier;
pub mod compose;
pub mod model;
pub mod network;
pub mod simulate;
