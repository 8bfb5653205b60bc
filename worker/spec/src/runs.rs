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

/// The most states all enumerated runs may hold together (`Σ |q|`): the enumeration, its
/// memory and the report's list of runs stay `O(MAX_RUN_STATES)` whatever `M` is (a 2-cycle at
/// `M = 3000` has ~1500 runs of up to 3000 states: summarised, not listed).
pub const MAX_RUN_STATES: usize = 200_000;

/// Too many runs to enumerate (the dynamic programme of [`crate::bound`] still works).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "more than {limit} accepting runs of length ≤ {max_len}, or more than {MAX_RUN_STATES} \
     states in all: too many to enumerate"
)]
pub struct TooManyRuns {
    /// The enumeration limit.
    pub limit: usize,
    /// `M + 1`.
    pub max_len: usize,
}

/// Fewest transitions from each state of `dfa_c` to `F̄` (`usize::MAX`: never), `O(|edges|)`.
fn distance_to_final(dfa_c: &Dfa, succ: &[Vec<usize>]) -> Vec<usize> {
    let n = dfa_c.len();
    let mut pred: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (q, rs) in succ.iter().enumerate() {
        for &r in rs {
            pred[r].push(q);
        }
    }
    let mut dist = vec![usize::MAX; n];
    let mut queue = std::collections::VecDeque::new();
    for q in 0..n {
        if dfa_c.accepting[q] {
            dist[q] = 0;
            queue.push_back(q);
        }
    }
    while let Some(r) = queue.pop_front() {
        for &q in &pred[r] {
            if dist[q] == usize::MAX {
                dist[q] = dist[r] + 1;
                queue.push_back(q);
            }
        }
    }
    dist
}

/// `R_M` of the complement DFA `dfa_c` (its accepting states are `F̄`), cut at the first final
/// state after `q0`, in depth-first order; at most `limit` runs and [`MAX_RUN_STATES`] states
/// in all. Branches that cannot reach `F̄` within the remaining length are cut, so every
/// prefix visited extends to a run and the work is `O(|edges| + MAX_RUN_STATES + M)`. The
/// search keeps its own stack (no recursion on `M`).
pub fn accepting_runs(dfa_c: &Dfa, m: usize, limit: usize) -> Result<Vec<Run>, TooManyRuns> {
    let succ: Vec<Vec<usize>> = (0..dfa_c.len()).map(|q| dfa_c.successors(q)).collect();
    let dist = distance_to_final(dfa_c, &succ);
    let too_many = TooManyRuns {
        limit,
        max_len: m.saturating_add(1),
    };
    let mut out: Vec<Run> = Vec::new();
    let mut stored = 0usize;
    // The current prefix, and per position the index of the next successor to try.
    let mut path = vec![dfa_c.initial];
    let mut next = vec![0usize];
    let mut visited = 0usize;
    loop {
        let depth = path.len();
        let q = path[depth - 1];
        if next[depth - 1] == 0 {
            // First visit of this prefix.
            visited += 1;
            if visited > MAX_RUN_STATES.saturating_add(m).saturating_add(limit) {
                return Err(too_many);
            }
            let mut ends = false;
            if dfa_c.accepting[q] {
                stored += depth;
                if out.len() >= limit || stored > MAX_RUN_STATES {
                    return Err(too_many);
                }
                out.push(Run {
                    states: path.clone(),
                });
                ends = depth > 1; // the first final state after q0 ends the run
            }
            if ends || depth > m {
                path.pop();
                next.pop();
                if path.is_empty() {
                    break;
                }
                continue;
            }
        }
        // The next successor that can still reach F̄ in time: `depth` transitions after this
        // step, and r needs dist[r] more.
        let k = next[depth - 1];
        let Some(off) = succ[q][k..]
            .iter()
            .position(|&r| dist[r] != usize::MAX && depth + dist[r] <= m)
        else {
            path.pop();
            next.pop();
            if path.is_empty() {
                break;
            }
            continue;
        };
        next[depth - 1] = k + off + 1;
        path.push(succ[q][k + off]);
        next.push(0);
    }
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
