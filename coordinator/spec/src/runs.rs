//! Accepting state runs of `A^c` without self-loops (Section 5):
//! `R_M = {(q0, …, qm) | m ≤ M, qm ∈ F̄, q_i ≠ q_{i+1}}` and
//! `R^p_M = {q ∈ R_M | σ(q0, q1) = p}`.
//!
//! Runs are walks in the graph of `A^c` without self-loop edges (states may repeat, consecutive
//! states differ). Intermediate states may lie in `F̄`: the specification is judged on the whole
//! word, so a run may leave `F̄` and come back.

use crate::dfa::{Dfa, Letter};
use serde::{Deserialize, Serialize};

/// An accepting state run `(q0, …, qm)` of `A^c`, `|q| = m + 1`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Run {
    /// The states.
    pub states: Vec<usize>,
}

impl Run {
    /// `|q|`, the number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether the run has no states (never for a run of `R_M`).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The finite word `σ(q)`: per transition, the letters that take it.
    pub fn word(&self, dfa: &Dfa) -> Vec<Vec<Letter>> {
        self.states
            .windows(2)
            .map(|w| dfa.labels(w[0], w[1]))
            .collect()
    }
}

/// Too many runs to enumerate (the dynamic programme of [`crate::bound`] still works).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("more than {limit} accepting runs of length ≤ {max_len}: too many to enumerate")]
pub struct TooManyRuns {
    /// The enumeration limit.
    pub limit: usize,
    /// `M + 1`.
    pub max_len: usize,
}

/// `R_M` of the complement DFA `dfa_c` (its accepting states are `F̄`), in depth-first order;
/// at most `limit` runs.
pub fn accepting_runs(dfa_c: &Dfa, m: usize, limit: usize) -> Result<Vec<Run>, TooManyRuns> {
    let mut out = Vec::new();
    let mut path = vec![dfa_c.initial];
    let succ: Vec<Vec<usize>> = (0..dfa_c.len()).map(|q| dfa_c.successors(q)).collect();
    fn dfs(
        dfa_c: &Dfa,
        succ: &[Vec<usize>],
        m: usize,
        limit: usize,
        path: &mut Vec<usize>,
        out: &mut Vec<Run>,
    ) -> Result<(), TooManyRuns> {
        let q = *path.last().unwrap_or(&dfa_c.initial);
        if dfa_c.accepting[q] {
            if out.len() >= limit {
                return Err(TooManyRuns {
                    limit,
                    max_len: m + 1,
                });
            }
            out.push(Run {
                states: path.clone(),
            });
        }
        if path.len() > m {
            return Ok(());
        }
        for &r in &succ[q] {
            path.push(r);
            dfs(dfa_c, succ, m, limit, path, out)?;
            path.pop();
        }
        Ok(())
    }
    dfs(dfa_c, &succ, m, limit, &mut path, &mut out)?;
    Ok(out)
}

/// Whether the first letter `p` keeps `A^c` in its initial state (`δ(q0, p) = q0`). The paper
/// never meets this case (its initial states have no self-loops); we then let every run of
/// `R_M` count for `p`, including `(q0)` itself if `q0 ∈ F̄` — the time spent in `q0` is
/// bounded by nothing, which is sound.
pub fn initial_self_loop(dfa_c: &Dfa, p: Letter) -> bool {
    dfa_c.step(dfa_c.initial, p) == dfa_c.initial
}

/// `R^p_M`: the runs whose first transition reads `p` (all runs if `p` is a self-loop of `q0`,
/// see [`initial_self_loop`]).
pub fn runs_from_label(dfa_c: &Dfa, runs: &[Run], p: Letter) -> Vec<Run> {
    if initial_self_loop(dfa_c, p) {
        return runs.to_vec();
    }
    runs.iter()
        .filter(|r| r.len() >= 2 && dfa_c.step(r.states[0], p) == r.states[1])
        .cloned()
        .collect()
}
