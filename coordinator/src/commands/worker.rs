//! The hidden `smallgain worker` subcommand: a worker process of `run`'s pool
//! (`smallgain_worker::worker_main`; docs/runtime.md).

use crate::runtime::worker_main::{self, WorkerArgs};
use std::process::ExitCode;

/// Runs the worker until it is told to stop (or its parent is gone). Its exit code is the
/// worker process's own (0, or "refused" for a mismatched coordinator), not an `Outcome`.
pub fn worker(args: WorkerArgs) -> anyhow::Result<ExitCode> {
    Ok(worker_main::main(args)?)
}
