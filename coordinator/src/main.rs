//! `smallgain`: compositional control barrier certificates for networks of stochastic systems.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

mod bench_cmd;
mod cache;
mod cli;
mod csbc_cmd;
mod evidence;
mod executor;
mod exit;
mod gain_loop;
mod report;
mod run_cmd;
mod runtime;
mod simulate_cmd;
mod spec_cmd;
mod spec_simulate;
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
