//! From per-subsystem certificates to a statement about the whole network.
//!
//! - [`classes`]: identical subsystems (same parameters, same number of in-neighbours) form a
//!   class solved once, keyed by a content hash.
//! - [`network_bound`]: the probability bound for the network. The *proved* bound is a union
//!   bound over subsystems (`any` unsafe sets) or the best single subsystem (`all`), each
//!   subsystem certified with its neighbours confined to their safe (state) sets. The paper's
//!   Theorem 4.2 composition is computed too and reported as **not proved**: its proof bounds
//!   `E[max_i B_i(x_i⁺)]` by `max_i E[B_i(x_i⁺)]`, which is false for independent noise
//!   (`max` is convex), see README.
//! - [`spec_bound`]: a `[spec]` decomposed into partition sets (one CSBC task each), every
//!   element's network-level bound at its horizon, Theorem 5.6 / Corollary 5.8 per initial label.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod classes;
pub mod horizon_curve;
pub mod network_bound;
pub mod spec_bound;

pub use classes::{classes, Class};
pub use horizon_curve::{bound_by_horizon, lower_bound_by_horizon};
pub use network_bound::{
    gain_graph, network_bound, unsafe_when_any, CompositionFailure, NetworkBound, PaperComposition,
    VARRHO_LISTED,
};
