//! `smallgain`: compositional control barrier certificates for networks of stochastic systems.

mod cli;
mod csbc_cmd;
mod evidence;
mod executor;
mod latex;
mod plots;
mod report_md;
mod run_cmd;
mod simulate_cmd;
mod verify_cmd;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(cli::EXIT_INTERNAL)
        }
    }
}
