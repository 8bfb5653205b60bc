//! `smallgain`: compositional control barrier certificates for networks of stochastic systems.
//! The command line over the library (crate `smallgain`): parse the flags (`cli`), turn them
//! into the library's typed options (`commands`), dispatch, decide the exit code once.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve the e2e tests

mod cli;
mod commands;

use clap::Parser;
use cli::{BenchCommand, Cli, Command};
use smallgain::case_input::BadInput;
use smallgain::exit::Outcome;
use smallgain::options::{RunOptions, SimulateOptions};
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
    use smallgain::commands as run_command;
    let outcome = match cli.command {
        Command::Run(a) => run_command::run::run(&RunOptions::try_from(&a)?)?,
        Command::Agent(a) => run_command::agent::agent((&a).try_into()?)?,
        Command::Export(a) => {
            run_command::export::export(&a.report, a.to.into(), a.output.as_deref())?
        }
        Command::Check { case } => run_command::check::check(case.as_deref())?,
        Command::Csbc(a) => run_command::csbc::csbc(&(&a).try_into()?)?,
        Command::Bench {
            what:
                BenchCommand::Workers {
                    case,
                    method,
                    max_workers,
                    in_process,
                },
        } => run_command::bench::workers(
            case.as_deref(),
            commands::method(method),
            max_workers,
            in_process,
        )?,
        Command::Verify(a) => run_command::verify::verify_report(&a.report, &(&a).into())?,
        Command::Simulate(a) => run_command::simulate::simulate(&SimulateOptions::try_from(&a)?)?,
        Command::Worker(a) => {
            return run_command::worker::worker(a.into()).map(Finished::Code);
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
    closed_stdout::install();
    let cli = Cli::parse();
    // A closed stdout unwinds the command from the `println!` that found it (destructors run:
    // workers stopped, shared memory removed) to here, where it ends the process quietly.
    let finished = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dispatch(cli)));
    let finished = match finished {
        Ok(f) => f,
        Err(p) => match closed_stdout::code() {
            Some(code) => return ExitCode::from(code),
            None => std::panic::resume_unwind(p),
        },
    };
    let code = match finished {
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
    // What a closed stdout cut short (also on another thread, or in the last buffered line)
    // is not the command's outcome.
    ExitCode::from(closed_stdout::flush().unwrap_or(code))
}

/// Standard output that fails: `println!` panics when a write fails (`smallgain verify R |
/// head -2`: EPIPE once `head` has exited). Rust ignores SIGPIPE, and restoring its default
/// would let a worker's closed socket kill the coordinator, so the failure is handled here,
/// once, for every command: the panic hook recognises std's "failed printing to stdout"
/// panic, prints no panic message (EPIPE: nothing; another error: one `error:` line), and
/// `main` exits with [`Outcome::STDOUT_CLOSED`] (EPIPE) or [`Outcome::INTERNAL`].
mod closed_stdout {
    use smallgain::exit::Outcome;
    use std::io::Write;
    use std::sync::atomic::{AtomicU8, Ordering};

    /// The exit code a failed stdout decided (0: none failed).
    static CODE: AtomicU8 = AtomicU8::new(0);

    /// Installs the panic hook (the default hook for every other panic).
    pub fn install() {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let p = info.payload();
            let msg = p
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied());
            match msg.and_then(|m| m.strip_prefix("failed printing to stdout: ")) {
                Some(reason) => record(reason),
                None => default(info),
            }
        }));
    }

    /// Records a failed write to stdout (`reason` is the `io::Error`'s text).
    fn record(reason: &str) {
        let epipe = std::io::Error::from_raw_os_error(libc::EPIPE).to_string();
        let code = if reason == epipe {
            Outcome::STDOUT_CLOSED
        } else {
            Outcome::INTERNAL
        };
        if CODE.swap(code, Ordering::SeqCst) == 0 && code != Outcome::STDOUT_CLOSED {
            eprintln!("error: cannot write to standard output: {reason}");
        }
    }

    /// The exit code if stdout failed.
    pub fn code() -> Option<u8> {
        Some(CODE.load(Ordering::SeqCst)).filter(|&c| c != 0)
    }

    /// Flushes what `print!` left buffered; the exit code if stdout failed, now or before.
    pub fn flush() -> Option<u8> {
        if let Err(e) = std::io::stdout().flush() {
            record(&e.to_string());
        }
        code()
    }
}
