//! Sequential reachability decomposition (Section 5, eq. 5.1):
//! `P^p(q) = {((q_l, q_{l+1}, q_{l+2}), T_h(q, q_{l+1})) | 0 ≤ l ≤ m − 2}` with
//! `T_h = M + 2 − |q|` if `q_{l+1}` has a self-loop, else `1`.
//! Remark 5.3: runs of length 2 give no element (their empty product is the trivial bound 1).

use crate::dfa::Dfa;
use crate::runs::Run;
use serde::{Deserialize, Serialize};

/// A reachability element `ϑ = (q, q', q'', T_h)`: from `L⁻¹(σ(q, q'))` reach
/// `L⁻¹(σ(q', q''))` within `T_h` steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Element {
    /// `q`.
    pub q: usize,
    /// `q'`.
    pub q1: usize,
    /// `q''`.
    pub q2: usize,
    /// `T_h`.
    pub horizon: u32,
}

/// `T_h(q, q_{l+1})` for a run of `run_len` states (eq. 5.1).
pub fn horizon(dfa_c: &Dfa, run_len: usize, q1: usize, m: usize) -> u32 {
    if dfa_c.has_self_loop(q1) {
        (m + 2).saturating_sub(run_len) as u32
    } else {
        1
    }
}

/// `P^p(q)` of one run (eq. 5.1); empty for runs of length ≤ 2 (Remark 5.3).
pub fn elements_of_run(dfa_c: &Dfa, run: &Run, m: usize) -> Vec<Element> {
    run.states
        .windows(3)
        .map(|w| Element {
            q: w[0],
            q1: w[1],
            q2: w[2],
            horizon: horizon(dfa_c, run.len(), w[1], m),
        })
        .collect()
}

/// `P_M(A^c)`: every element of every run, deduplicated, sorted.
pub fn reachability_elements(dfa_c: &Dfa, runs: &[Run], m: usize) -> Vec<Element> {
    let mut all: Vec<Element> = runs
        .iter()
        .flat_map(|r| elements_of_run(dfa_c, r, m))
        .collect();
    all.sort_unstable();
    all.dedup();
    all
}
