//! Specifications as deterministic finite automata, and the paper's Sections 5–6.1 on top of
//! them. Pure automata and arithmetic: nothing here knows about barrier certificates.
//!
//! - [`dfa`]: the DFA over the mutually exclusive alphabet of region labels (the paper's
//!   Remark in Section 4: `Σ = AP`), with an implicit `else` letter; minimisation.
//! - [`hoa`], [`mona`], [`ltlf`]: the three text inputs (HOA as Spot writes it, `mona -w`
//!   output, LTLf formulas translated by progression and minimised).
//! - [`complement()`] builds `A^c`.
//! - [`runs`]: `R_M` and `R^p_M` (accepting state runs without self-loops, cut at the first
//!   final state).
//! - [`decompose`]: reachability elements `P^p(q)` with horizons `T_h` (eq. 5.1), Remark 5.3.
//! - [`partition`]: partition sets `γ(q, q', Δ(q'))` and the switching automaton `A^c_s`.
//! - [`bound`]: Theorem 5.6 (sum-product, by enumeration and by dynamic programming),
//!   Corollary 5.8, Remark 5.7.
//! - [`hybrid`]: the switching controller as an executable object.
//! - [`upward`]: sums and products rounded upward, for the bounds.
#![cfg_attr(test, allow(unused_crate_dependencies))]
// dev-dependencies serve only some tests

// Automata algorithms index states and letters by number throughout.
#![allow(clippy::needless_range_loop)]

pub mod bound;
pub mod complement;
pub mod decompose;
pub mod dfa;
pub mod error;
pub mod hoa;
pub mod hybrid;
pub mod ltlf;
pub mod mona;
pub mod partition;
pub mod runs;
pub mod upward;

pub use bound::{
    satisfaction_lower_bound, sum_product, sum_product_dp, sum_product_enumerated, trivial_if_none,
    ElementKappa, SumProduct,
};
pub use complement::complement;
pub use decompose::{elements_of_run, reachability_elements, reachable_elements, Element};
pub use dfa::{Dfa, DfaError, Letter, ELSE, SINK};
pub use error::{token, ParseError};
pub use hybrid::{Decision, HybridController};
pub use partition::{partition_sets, PartitionSet, SwitchState, SwitchingAutomaton};
pub use runs::{accepting_runs, runs_from_label, Run};
