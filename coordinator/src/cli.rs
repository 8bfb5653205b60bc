//! Command-line interface. Exit codes (documented in README):
//! 0 success / certificate verified, 2 bad input, 3 no certificate (trivial bound 1),
//! 4 a certificate was found but failed verification, 1 internal error.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Success, or a verified certificate.
pub const EXIT_OK: u8 = 0;
/// Internal error.
pub const EXIT_INTERNAL: u8 = 1;
/// Bad input (case file, arguments).
pub const EXIT_INPUT: u8 = 2;
/// No certificate: the bound is the trivial 1.
pub const EXIT_NO_CERTIFICATE: u8 = 3;
/// The solver's certificate failed independent verification.
pub const EXIT_UNVERIFIED: u8 = 4;

/// smallgain — prove that a large network of noisy control systems satisfies a temporal
/// specification, and hand back the controller that does it.
#[derive(Parser, Debug)]
#[command(name = "smallgain", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Certify the whole network: classes of identical subsystems, per-class synthesis and
    /// verification on worker processes, the network bound; writes DIR/report.json.
    Run {
        /// The case file; default: the embedded room network (examples/room.toml).
        case: Option<PathBuf>,
        /// Output directory for report.json.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override the controller method: search (alias sos) | fixed | relaxation | cegis.
        #[arg(long)]
        method: Option<String>,
        /// Rounds of the small-gain loop: when the cycle condition fails, re-solve the classes
        /// on the critical cycle with a tighter gain budget (0: never).
        #[arg(long, default_value_t = crate::gain_loop::DEFAULT_ROUNDS)]
        gain_rounds: usize,
        #[command(flatten)]
        runtime: RuntimeArgs,
        /// Also write plots next to the report (trajectories of 10 closed-loop runs, bound
        /// versus horizon, per-worker throughput).
        #[arg(long)]
        plots: bool,
        /// Also write DIR/tables.tex (the paper's Tables 1-2 layout, full precision).
        #[arg(long)]
        latex: bool,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// A worker process (spawned by `run`; not for direct use).
    #[command(hide = true)]
    Worker {
        #[arg(long)]
        run_id: String,
        #[arg(long)]
        index: usize,
        #[arg(long, default_value_t = 0)]
        generation: u32,
        #[arg(long)]
        core: Option<usize>,
        #[arg(long)]
        parent: u32,
        #[arg(long)]
        ipc_prefix: String,
    },
    /// Simulate the whole network under the report's controllers with the model's noise;
    /// compare the empirical probability (95% Clopper-Pearson) with the certified bound.
    /// Writes DIR/simulation.json, plots and DIR/report.md next to the report.
    Simulate {
        /// The report (DIR/report.json).
        report: PathBuf,
        /// Number of runs.
        #[arg(long, default_value_t = 10_000)]
        runs: u64,
        /// Seed (results depend on it only, not on the thread count).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Also write DIR/tables.tex (the paper's Tables 1-2 layout, full precision).
        #[arg(long)]
        latex: bool,
    },
    /// Re-check a report written by `run`: classes, every certificate (re-parsed and re-proved),
    /// every bound, the network arithmetic. Trusts no stored verdict; exit 0 only if all holds.
    Verify {
        /// The report (DIR/report.json).
        report: PathBuf,
    },
    /// Validate a case file and print what it describes (nothing is solved).
    Check {
        /// The case file (TOML, see docs/case-format.md); default: the embedded room example.
        case: Option<PathBuf>,
    },
    /// Synthesise and verify a control sub-barrier certificate for one subsystem (or all).
    Csbc {
        /// The case file; default: the embedded room example (examples/room.toml).
        case: Option<PathBuf>,
        /// Subsystem index (0-based).
        #[arg(long, default_value_t = 0)]
        subsystem: usize,
        /// Every subsystem of the network, one after another.
        #[arg(long, conflicts_with = "subsystem")]
        all: bool,
        /// Override the controller method: search (alias sos) | fixed | relaxation | cegis.
        #[arg(long)]
        method: Option<String>,
        /// Print JSON (schema: docs/csbc-schema.md) instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// How `run` executes its jobs.
#[derive(clap::Args, Debug, Clone)]
pub struct RuntimeArgs {
    /// Worker processes (default: available cores), worker k pinned to core k.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Solve on this thread instead of worker processes (debugging).
    #[arg(long, conflicts_with = "workers")]
    pub in_process: bool,
    /// Result cache directory: results keyed by content hash survive runs.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Wall-clock limit of one job on a worker, seconds (a worker past it is replaced).
    #[arg(long, default_value_t = 600.0)]
    pub job_timeout: f64,
    /// Tries per job before it is reported failed.
    #[arg(long, default_value_t = 3)]
    pub max_attempts: u32,
}

/// Benchmarks.
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Throughput of 1..N worker processes on the same job set: the scaling table.
    Workers {
        /// The case file; default: the embedded room network.
        case: Option<PathBuf>,
        /// Override the controller method: search | fixed | relaxation.
        #[arg(long)]
        method: Option<String>,
        /// Largest worker count (default: available cores).
        #[arg(long)]
        max_workers: Option<usize>,
        /// Also time the in-process executor (the overhead baseline).
        #[arg(long)]
        in_process: bool,
    },
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Verify { report } => {
            crate::verify_cmd::verify_report(&report).map(|o| ExitCode::from(o.code()))
        }
        Command::Run {
            case,
            out,
            method,
            gain_rounds,
            runtime,
            plots,
            latex,
        } => crate::run_cmd::run(
            case.as_deref(),
            &out,
            method.as_deref(),
            gain_rounds,
            &runtime,
            plots,
            latex,
        ),
        Command::Bench {
            what:
                BenchCommand::Workers {
                    case,
                    method,
                    max_workers,
                    in_process,
                },
        } => crate::bench_cmd::workers(case.as_deref(), method.as_deref(), max_workers, in_process),
        Command::Worker {
            run_id,
            index,
            generation,
            core,
            parent,
            ipc_prefix,
        } => crate::runtime::worker_main::main(crate::runtime::worker_main::WorkerArgs {
            run_id,
            index,
            generation,
            core,
            parent,
            ipc_prefix,
        })
        .map_err(anyhow::Error::from),
        Command::Simulate {
            report,
            runs,
            seed,
            threads,
            latex,
        } => crate::simulate_cmd::simulate(&report, runs, seed, threads, latex)
            .map(|o| ExitCode::from(o.code())),
        Command::Check { case } => crate::csbc_cmd::check(case.as_deref()),
        Command::Csbc {
            case,
            subsystem,
            all,
            method,
            json,
        } => crate::csbc_cmd::csbc(case.as_deref(), subsystem, all, method.as_deref(), json),
    }
}
