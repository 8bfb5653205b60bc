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

/// `P_M(A^c)` restricted to the runs of `R^p_M` for `p ∈ labels`, without enumerating runs:
/// an element `(a, b, c)` sits at transitions `l, l+1` of a run of `n` states iff `(a, b)` can
/// be transition `l` of a run starting with one of `labels` and `c` reaches `F̄` in exactly
/// `n − 3 − l` more transitions. `O(M² · Σ_b indeg(b)·outdeg(b))`.
pub fn reachable_elements(dfa_c: &Dfa, m: usize, labels: &[crate::dfa::Letter]) -> Vec<Element> {
    let n_states = dfa_c.len();
    let succ: Vec<Vec<usize>> = (0..n_states).map(|q| dfa_c.successors(q)).collect();
    let q0 = dfa_c.initial;
    // fwd[l][a][b]: (a, b) can be transition l.
    let mut first = vec![vec![false; n_states]; n_states];
    for &p in labels {
        if crate::runs::initial_self_loop(dfa_c, p) {
            for &b in &succ[q0] {
                first[q0][b] = true;
            }
        } else {
            first[q0][dfa_c.step(q0, p)] = true;
        }
    }
    let mut fwd = vec![first];
    for l in 1..m.max(1) {
        let prev = &fwd[l - 1];
        let mut next = vec![vec![false; n_states]; n_states];
        for a in 0..n_states {
            for b in 0..n_states {
                if prev[a][b] {
                    for &c in &succ[b] {
                        next[b][c] = true;
                    }
                }
            }
        }
        fwd.push(next);
    }
    // bwd[j][c]: c reaches F̄ in exactly j transitions.
    let mut bwd = vec![dfa_c.accepting.clone()];
    for j in 1..m.max(1) {
        let prev = &bwd[j - 1];
        bwd.push(
            (0..n_states)
                .map(|c| succ[c].iter().any(|&d| prev[d]))
                .collect(),
        );
    }
    let mut out = Vec::new();
    for n in 3..=m + 1 {
        for l in 0..=n - 3 {
            let j = n - 3 - l;
            for a in 0..n_states {
                for b in 0..n_states {
                    if !fwd[l][a][b] {
                        continue;
                    }
                    for &c in &succ[b] {
                        if bwd[j][c] {
                            out.push(Element {
                                q: a,
                                q1: b,
                                q2: c,
                                horizon: horizon(dfa_c, n, b, m),
                            });
                        }
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
