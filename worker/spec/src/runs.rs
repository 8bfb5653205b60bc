//! Accepting state runs of `A^c` without self-loops (Section 5), cut at the first final state:
//! `R_M = {(q0, …, qm) | m ≤ M, qm ∈ F̄, q_i ∉ F̄ for 0 < i < m, q_i ≠ q_{i+1}}` and
//! `R^p_M = {q ∈ R_M | σ(q0, q1) = p}`.
//!
//! Runs are walks in the graph of `A^c` without self-loop edges (states may repeat, consecutive
//! states differ). A run ends at its first final state after `q0`: the specification is
//! violated as soon as `A^c` accepts a non-empty prefix of the word (the event `simulate`
//! judges), and every such word has exactly one first accepted prefix, whose self-loop-free
//! state run is in `R_M`. This event contains the paper's "the whole word `L(x_M)` is accepted
//! by `A^c`", so Theorem 5.6 summed over the cut runs bounds both; the paper's `R_M` also
//! counts runs that continue past a final state, which only adds terms.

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

/// `R_M` of the complement DFA `dfa_c` (its accepting states are `F̄`), cut at the first final
/// state after `q0`, in depth-first order; at most `limit` runs. Branches that cannot reach `F̄` within the remaining length are cut,
/// so the work is `O(M · |R_M|)`.
pub fn accepting_runs(dfa_c: &Dfa, m: usize, limit: usize) -> Result<Vec<Run>, TooManyRuns> {
    let succ: Vec<Vec<usize>> = (0..dfa_c.len()).map(|q| dfa_c.successors(q)).collect();
    // Fewest transitions from each state to F̄ (usize::MAX: never).
    let mut dist = vec![usize::MAX; dfa_c.len()];
    let mut frontier: Vec<usize> = (0..dfa_c.len()).filter(|&q| dfa_c.accepting[q]).collect();
    for &q in &frontier {
        dist[q] = 0;
    }
    let mut d = 0;
    while !frontier.is_empty() {
        d += 1;
        let mut next = Vec::new();
        for q in 0..dfa_c.len() {
            if dist[q] == usize::MAX && succ[q].iter().any(|r| frontier.contains(r)) {
                dist[q] = d;
                next.push(q);
            }
        }
        frontier = next;
    }
    struct Search<'a> {
        dfa_c: &'a Dfa,
        succ: Vec<Vec<usize>>,
        dist: Vec<usize>,
        m: usize,
        limit: usize,
        out: Vec<Run>,
    }
    fn dfs(s: &mut Search, path: &mut Vec<usize>) -> Result<(), TooManyRuns> {
        let q = *path.last().unwrap_or(&s.dfa_c.initial);
        if s.dfa_c.accepting[q] {
            if s.out.len() >= s.limit {
                return Err(TooManyRuns {
                    limit: s.limit,
                    max_len: s.m + 1,
                });
            }
            s.out.push(Run {
                states: path.clone(),
            });
            if path.len() > 1 {
                return Ok(()); // the first final state after q0 ends the run
            }
        }
        if path.len() > s.m {
            return Ok(());
        }
        for k in 0..s.succ[q].len() {
            let r = s.succ[q][k];
            // path.len() transitions after this step; r needs dist[r] more.
            if s.dist[r] == usize::MAX || path.len() + s.dist[r] > s.m {
                continue;
            }
            path.push(r);
            dfs(s, path)?;
            path.pop();
        }
        Ok(())
    }
    let mut s = Search {
        dfa_c,
        succ,
        dist,
        m,
        limit,
        out: Vec::new(),
    };
    dfs(&mut s, &mut vec![dfa_c.initial])?;
    Ok(s.out)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_that_cannot_reach_the_final_states_are_cut() {
        // Three states cycling among themselves on three letters (3^60 walks of length 61),
        // and a final state reachable only from q0 on the fourth letter.
        let mut t = Vec::new();
        for q in 0..3 {
            for a in 0..3 {
                t.push((q, a, (q + a + 1) % 3));
            }
            t.push((q, 3, if q == 0 { 3 } else { q }));
        }
        t.extend((0..4).map(|a| (3, a, 3)));
        let d = Dfa::from_transitions(
            (0..4).map(|i| format!("q{i}")).collect(),
            (0..4).map(|i| format!("p{i}")).collect(),
            0,
            vec![false, false, false, true],
            &t,
        )
        .expect("complete");
        let runs = accepting_runs(&d, 8, 1_000_000).expect("few");
        // Walks q0 … q0 of k ≤ 7 transitions among the 3 states, then → q3.
        assert!(runs
            .iter()
            .all(|r| r.states[r.len() - 2] == 0 && r.states[r.len() - 1] == 3));
        let big = accepting_runs(&d, 60, 1000);
        assert!(
            matches!(big, Err(TooManyRuns { limit: 1000, .. })),
            "{big:?}"
        );
    }
}
