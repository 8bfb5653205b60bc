//! `smallgain`: compositional control barrier certificates for networks of stochastic systems.
//! The command line over the library (`lib.rs`): parse, dispatch, decide the exit code once.
// The library (lib.rs) uses the package's dependencies; this file only dispatches.
#![allow(unused_crate_dependencies)]

use clap::Parser;
use smallgain::case_input::BadInput;
use smallgain::cli::{BenchCommand, Cli, Command};
use smallgain::exit::Outcome;
use smallgain::{commands, runtime};
use std::process::ExitCode;

/// mimalloc for the coordinator and the worker processes (the same binary): a synthesis makes
/// many small, short-lived allocations (polynomials, solver workspaces), and glibc's malloc and
/// free were some 8 % of a fixed room's instructions.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// How a command finished: an [`Outcome`], or the exit code the worker process chose itself
/// (its codes are the worker protocol's, not a command's outcome).
enum Finished {
    Outcome(Outcome),
    Code(ExitCode),
}

fn dispatch(cli: Cli) -> anyhow::Result<Finished> {
    let outcome = match cli.command {
        Command::Run(a) => commands::run::run(&a)?,
        Command::Agent(a) => commands::agent::agent(&a)?,
        Command::Export { report, to, output } => {
            commands::export::export(&report, to, output.as_deref())?
        }
        Command::Check { case } => commands::check::check(case.as_deref())?,
        Command::Csbc {
            case,
            subsystem,
            all,
            method,
            json,
            forms,
        } => commands::csbc::csbc(
            case.as_deref(),
            commands::csbc::Which { subsystem, all },
            method,
            forms.as_deref(),
            json,
        )?,
        Command::Bench {
            what:
                BenchCommand::Workers {
                    case,
                    method,
                    max_workers,
                    in_process,
                },
        } => commands::bench::workers(case.as_deref(), method, max_workers, in_process)?,
        Command::Verify {
            report,
            case,
            embedded_case,
        } => commands::verify::verify_report(&report, case.as_deref(), embedded_case)?,
        Command::Simulate {
            report,
            runs,
            seed,
            threads,
            latex,
            adversarial,
        } => commands::simulate::simulate(&report, runs, seed, threads, latex, adversarial)?,
        Command::Worker {
            run_id,
            index,
            generation,
            core,
            parent,
            ipc_prefix,
        } => {
            let args = runtime::worker_main::WorkerArgs {
                run_id,
                index,
                generation,
                core,
                parent,
                ipc_prefix,
            };
            return commands::worker::worker(args).map(Finished::Code);
        }
    };
    Ok(Finished::Outcome(outcome))
}

/// Turns transparent huge pages off for this process and the workers it starts (the flag
/// survives fork and exec). Where the kernel's THP mode is `always`, mimalloc's segments are
/// backed by 2 MB pages that the kernel zeroes on first touch (slowly in a VM): a fixed
/// 1000-room run measured 2.95 → 2.83 s and 78 → 61 MB peak RSS without them; a failure (an
/// old kernel) is harmless. Run from `.init_array`, before the Rust runtime's first allocation
/// reaches mimalloc (from `main`, the coordinator had already faulted in 4 MB of huge pages).
extern "C" fn no_transparent_huge_pages() {
    // SAFETY: prctl(2) with PR_SET_THP_DISABLE takes integer arguments only.
    let _ = unsafe { libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0) };
}

#[used]
#[link_section = ".init_array"]
static NO_THP: extern "C" fn() = no_transparent_huge_pages;

fn main() -> ExitCode {
    // Before any thread: this process never needs OpenBLAS's threads (workers solve one SDP
    // each, the coordinator none), whose start-up spin would take CPU from the workers.
    smallgain_sos::solver::clarabel::single_threaded_blas();
    let code = match dispatch(Cli::parse()) {
        Ok(Finished::Outcome(o)) => o.code(),
        Ok(Finished::Code(c)) => return c,
        // Rejected input was located by whoever rejected it; anything else is internal.
        Err(e) if e.is::<BadInput>() => {
            eprintln!("error: {e}");
            Outcome::BadInput.code()
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            Outcome::INTERNAL
        }
    };
    ExitCode::from(code)
}
