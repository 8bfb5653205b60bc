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
    /// verification, the network bound; writes DIR/report.json (in-process for now).
    Run {
        /// The case file; default: the embedded room network (examples/room.toml).
        case: Option<PathBuf>,
        /// Output directory for report.json.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override the controller method: search (alias sos) | fixed | relaxation | cegis.
        #[arg(long)]
        method: Option<String>,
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

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Verify { report } => crate::verify_cmd::verify_report(&report),
        Command::Run { case, out, method } => {
            crate::run_cmd::run(case.as_deref(), &out, method.as_deref())
        }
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
