//! `smallgain` as a library: the coordinator's pipeline, commands and report code, used by the
//! `smallgain` binary (`coordinator/cli`: parse the flags, turn them into [`options`], dispatch,
//! decide the exit code) and by the Python extension (`python/`), which builds the same
//! options and calls the same functions instead of running the binary. Nothing here knows the
//! command line's syntax.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

/// `--cache DIR`: job results keyed by content hash.
pub mod cache;
/// The case a command works on, its text and settings; [`case_input::BadInput`].
pub mod case_input;
/// One function per subcommand, each taking its typed options.
pub mod commands;
/// `run --diagnose`: which condition binds, and a small sweep of changes with their bounds.
pub mod diagnose;
/// Effort follows the bound: a first pass for every class, further passes for the classes
/// that dominate the union bound, within the run's time budget.
pub mod effort;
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
/// The commands' typed, validated options.
pub mod options;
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
