//! `smallgain`: compositional control barrier certificates for networks of stochastic systems.

mod bench_cmd;
mod cache;
mod cli;
mod csbc_cmd;
mod executor;
mod gain_loop;
mod run_cmd;
mod runtime;
mod spec_cmd;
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
