//! Partition sets `γ(q, q', Δ(q')) = {(q, q', q'', T) ∈ P_M(A^c) | q'' ∈ Δ(q')}` and the
//! switching automaton `A^c_s` (Section 6.1). One certificate and controller serve a whole
//! partition set: its initial set is `L⁻¹(σ(q, q'))` and its target set the union of
//! `L⁻¹(σ(q', q''))` over **all** `q'' ∈ Δ(q') \ {q'}` (a superset of every element's target,
//! so every element's bound stays sound).

use crate::decompose::Element;
use crate::dfa::{Dfa, Letter};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// A partition set `γ(q, q', Δ(q'))`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartitionSet {
    /// `q`.
    pub q: usize,
    /// `q'`.
    pub q1: usize,
    /// `Δ(q') \ {q'}`.
    pub exits: Vec<usize>,
    /// Indices (into the element list) of its elements.
    pub elements: Vec<usize>,
    /// The initial letters `σ(q, q')`.
    pub initial_letters: Vec<Letter>,
    /// The target letters: `σ(q', q'')` over all exits.
    pub target_letters: Vec<Letter>,
    /// The largest horizon among its elements.
    pub max_horizon: u32,
}

/// Groups elements by `(q, q')` (first appearance order of the sorted element list).
pub fn partition_sets(dfa_c: &Dfa, elements: &[Element]) -> Vec<PartitionSet> {
    let mut by: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut out: Vec<PartitionSet> = Vec::new();
    for (k, e) in elements.iter().enumerate() {
        let idx = *by.entry((e.q, e.q1)).or_insert_with(|| {
            let exits = dfa_c.successors(e.q1);
            let mut target_letters: Vec<Letter> =
                exits.iter().flat_map(|&r| dfa_c.labels(e.q1, r)).collect();
            target_letters.sort_unstable();
            out.push(PartitionSet {
                q: e.q,
                q1: e.q1,
                exits,
                elements: Vec::new(),
                initial_letters: dfa_c.labels(e.q, e.q1),
                target_letters,
                max_horizon: 0,
            });
            out.len() - 1
        });
        out[idx].elements.push(k);
        out[idx].max_horizon = out[idx].max_horizon.max(e.horizon);
    }
    out
}

/// A state of `A^c_s`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SwitchState {
    /// `q_0s = (q0, Δ(q0))`: nothing read yet (or only self-loops of `q0`).
    Start,
    /// `(q, q', Δ(q'))`: the run last moved from `q` to `q'`, `q' ∉ F̄`; the controller of
    /// `γ(q, q', Δ(q'))` is in charge.
    Mode {
        /// `q`.
        q: usize,
        /// `q'`.
        q1: usize,
    },
    /// `q'' ∈ F̄`: the word read so far violates the specification.
    Final {
        /// The state of `A^c`.
        q: usize,
    },
}

/// The switching automaton `A^c_s = (Q_s, q_0s, AP, δ_s, F_s = F̄)`, restricted to the states
/// reachable from `q_0s`. Self-loops of `A^c` keep the switching state; a final state reads on
/// like a mode (`A^c` may leave `F̄` again).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SwitchingAutomaton {
    /// The states; `states[0]` is `Start`.
    pub states: Vec<SwitchState>,
    /// `δ_s(s, σ) = delta[s][σ]`.
    pub delta: Vec<Vec<usize>>,
    /// Letter names.
    pub alphabet: Vec<String>,
}

impl SwitchingAutomaton {
    /// Builds `A^c_s` from `A^c`.
    pub fn new(dfa_c: &Dfa) -> SwitchingAutomaton {
        let k = dfa_c.alphabet.len();
        let current = |s: SwitchState| match s {
            SwitchState::Start => dfa_c.initial,
            SwitchState::Mode { q1, .. } => q1,
            SwitchState::Final { q } => q,
        };
        let mut index: BTreeMap<SwitchState, usize> = BTreeMap::new();
        let mut states = vec![SwitchState::Start];
        index.insert(SwitchState::Start, 0);
        let mut delta: Vec<Vec<usize>> = Vec::new();
        let mut queue = VecDeque::from([0usize]);
        while let Some(i) = queue.pop_front() {
            let s = states[i];
            let cur = current(s);
            let mut row = Vec::with_capacity(k);
            for a in 0..k {
                let nxt = dfa_c.step(cur, a);
                let t = if nxt == cur {
                    s
                } else if dfa_c.accepting[nxt] {
                    SwitchState::Final { q: nxt }
                } else {
                    SwitchState::Mode { q: cur, q1: nxt }
                };
                let j = *index.entry(t).or_insert_with(|| {
                    states.push(t);
                    queue.push_back(states.len() - 1);
                    states.len() - 1
                });
                row.push(j);
            }
            if delta.len() <= i {
                delta.resize(i + 1, Vec::new());
            }
            delta[i] = row;
        }
        SwitchingAutomaton {
            states,
            delta,
            alphabet: dfa_c.alphabet.clone(),
        }
    }

    /// `q_0s` (index 0).
    pub fn initial(&self) -> usize {
        0
    }

    /// `δ_s(s, σ)`.
    pub fn step(&self, s: usize, a: Letter) -> usize {
        self.delta[s][a]
    }

    /// Whether `s ∈ F_s`.
    pub fn is_final(&self, s: usize) -> bool {
        matches!(self.states[s], SwitchState::Final { .. })
    }

    /// A readable name of state `s` over the names of `A^c`'s states.
    pub fn name(&self, s: usize, dfa_c: &Dfa) -> String {
        let delta_of = |q: usize| {
            let v: Vec<&str> = dfa_c
                .successors(q)
                .iter()
                .map(|&r| dfa_c.states[r].as_str())
                .collect();
            format!("{{{}}}", v.join(","))
        };
        match self.states[s] {
            SwitchState::Start => format!(
                "({}, {})",
                dfa_c.states[dfa_c.initial],
                delta_of(dfa_c.initial)
            ),
            SwitchState::Mode { q, q1 } => format!(
                "({}, {}, {})",
                dfa_c.states[q],
                dfa_c.states[q1],
                delta_of(q1)
            ),
            SwitchState::Final { q } => dfa_c.states[q].clone(),
        }
    }
}
