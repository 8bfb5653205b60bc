//! `smallgain` as a library: the coordinator's pipeline, commands and report code, used by the
//! `smallgain` binary (`main.rs`: parse, dispatch, decide the exit code) and by the Python
//! extension (`python/`), which calls the same functions instead of running the binary.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

// The binary's global allocator (`main.rs`); the library itself allocates through whatever
// allocator its host (the binary, or Python) has.
use mimalloc as _;
use smallgain_sos as _;

/// `--cache DIR`: job results keyed by content hash.
pub mod cache;
/// The case a command works on, its text and settings; [`case_input::BadInput`].
pub mod case_input;
/// The clap types of the command line. Its doc comments are `--help` text, so some fields and
/// variants are documented by their `#[arg]` attributes only.
#[allow(missing_docs)]
pub mod cli;
/// One function per subcommand.
pub mod commands;
/// `run --diagnose`: which condition binds, and a small sweep of changes with their bounds.
pub mod diagnose;
/// Monte Carlo, controllers and plots from a safety report.
pub mod evidence;
/// The `Executor` interface and the in-process executor.
pub mod executor;
/// How a command ended, and its exit code.
pub mod exit;
/// The warning when the nominal closed loop leaves the state set.
pub mod exit_warning;
/// Certificates and controllers as files for other tools (`smallgain export`).
pub mod export;
/// The data behind the plots of a safety report (`run --plots`, `simulate`).
pub mod figures;
/// The small-gain re-solve loop.
pub mod gain_loop;
/// Name lists as a user reads them (`p1, p2`).
pub mod names;
/// Output directories checked up front; result files written atomically.
pub mod output;
/// Case → classes → jobs → cache → executor → results.
pub mod pipeline;
/// Re-proving a stored report (`verify`).
pub mod recheck;
/// `report.json`'s schema and the files made from it.
pub mod report;
/// Robust classes: heterogeneous subsystems clustered into parameter boxes.
pub mod robust;
/// The worker-pool executor.
pub mod runtime;
/// Simulation of a spec report.
pub mod spec_simulate;
/// Warm starts of the controller search from leader classes.
pub mod warm;
