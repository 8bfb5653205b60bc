//! Closed-loop simulation of the whole network under the synthesised controllers, with the
//! model's noise: the evidence beside the certificate.
//!
//! - [`ClosedLoop`]: the network compiled once (every subsystem's dynamics, parameters,
//!   in-neighbours' outputs as internal inputs, noise).
//! - [`Controller`]: what drives it ([`ClassFeedback`]: one polynomial law per class; a
//!   [`SwitchingFeedback`]: the hybrid controller of a DFA specification).
//! - [`Monitor`]: what decides a run ([`SafetyMonitor`]: the single reachability element;
//!   [`DfaMonitor`]: a DFA specification over its horizon, on the labels of [`NetworkLabeller`]).
//! - [`monte_carlo`]: many runs in parallel, deterministic given the seed.
//! - [`clopper_pearson`]: the exact binomial confidence interval for the empirical probability.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod adversary;
pub mod clopper_pearson;
pub mod closed_loop;
pub mod compiled;
pub mod controller;
pub mod dfa_monitor;
pub mod initial;
pub mod labels;
pub mod monitor;
pub mod monte_carlo;
pub mod noise;
pub mod nominal;
pub mod switching;
pub mod uniform;

pub use adversary::{Adversary, Score};
pub use clopper_pearson::clopper_pearson;
pub use closed_loop::{ClosedLoop, Scratch};
pub use controller::{ClassFeedback, Controller};
pub use dfa_monitor::DfaMonitor;
pub use initial::InitialSampler;
pub use labels::NetworkLabeller;
pub use monitor::{Monitor, SafetyMonitor, Verdict, Violation};
pub use monte_carlo::{monte_carlo, Outcome, Settings};
pub use nominal::{nominal_exit, NominalExit};
pub use switching::SwitchingFeedback;
pub use uniform::{midpoint, uniform_in};

/// Why a simulation cannot be set up or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// The model cannot be simulated as given (with what is wrong).
    #[error("{0}")]
    Model(String),
}

#[cfg(test)]
mod tests;
