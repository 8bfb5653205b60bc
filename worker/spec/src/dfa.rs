//! Deterministic finite automata over the mutually exclusive alphabet of region labels
//! (Definition 4.1 with the paper's Remark 4.3: `Σ = AP`, since labels never hold together).
//!
//! The alphabet is the list of region names in file order plus the implicit letter
//! [`ELSE`] (a state that lies in no region). The transition function is total: a DFA built
//! from a partial transition list gets a rejecting sink `⊥` for the missing transitions (a
//! missing transition rejects, as in every partial-DFA convention).

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// A letter: an index into [`Dfa::alphabet`].
pub type Letter = usize;

/// The implicit letter of a state in no declared region.
pub const ELSE: &str = "else";
/// The most states an automaton read from a file (HOA, MONA) or an inline DFA may have.
pub const MAX_STATES: usize = 100_000;
/// The most entries of an automaton's transition table (states × letters, the sink included),
/// and the most transitions a file or an inline DFA may list (duplicates included): the table
/// is `O(MAX_TRANSITIONS)` words whatever the input.
pub const MAX_TRANSITIONS: usize = 10_000_000;
/// The name of the rejecting sink that completes a partial transition function (reserved:
/// user state names may not use it).
pub const SINK: &str = "⊥";

/// Why a DFA could not be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DfaError {
    /// Two transitions leave one state on one letter towards different states.
    #[error("non-deterministic transition: state `{state}` on `{letter}` goes to both `{first}` and `{second}`")]
    Nondeterministic {
        /// The state.
        state: String,
        /// The letter.
        letter: String,
        /// One target.
        first: String,
        /// The other target.
        second: String,
    },
    /// No accepting state is reachable from the initial state: the specification is
    /// unsatisfiable.
    #[error("no accepting state is reachable from the initial state `{initial}`: the specification accepts no word")]
    AcceptingUnreachable {
        /// The initial state.
        initial: String,
    },
    /// The transition table would exceed [`MAX_TRANSITIONS`] entries.
    #[error("{states} states × {letters} letters exceed the limit of {MAX_TRANSITIONS} transitions of an automaton")]
    TooLarge {
        /// The states.
        states: usize,
        /// The letters.
        letters: usize,
    },
    /// An index is out of range (a bug of the caller, reported rather than panicking).
    #[error("{0}")]
    Malformed(String),
}

/// A complete DFA `(Q, q0, Σ, δ, F)`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dfa {
    /// State names (`Q`), index = state.
    pub states: Vec<String>,
    /// Letters (`Σ`): region names in file order, then [`ELSE`].
    pub alphabet: Vec<String>,
    /// `q0`.
    pub initial: usize,
    /// `F` as a flag per state.
    pub accepting: Vec<bool>,
    /// `δ(q, σ) = delta[q][σ]`.
    pub delta: Vec<Vec<usize>>,
}

impl Dfa {
    /// Builds a DFA from a partial transition list `(from, letter, to)`. Duplicates are fine;
    /// conflicting ones are [`DfaError::Nondeterministic`]. Missing transitions go to a
    /// rejecting sink `⊥`, added only if needed.
    pub fn from_transitions(
        states: Vec<String>,
        alphabet: Vec<String>,
        initial: usize,
        accepting: Vec<bool>,
        transitions: &[(usize, Letter, usize)],
    ) -> Result<Dfa, DfaError> {
        let n = states.len();
        if (n + 1).saturating_mul(alphabet.len()) > MAX_TRANSITIONS {
            return Err(DfaError::TooLarge {
                states: n,
                letters: alphabet.len(),
            });
        }
        if initial >= n || accepting.len() != n {
            return Err(DfaError::Malformed(format!(
                "initial state {initial} or {} acceptance flags for {n} states",
                accepting.len()
            )));
        }
        let mut delta: Vec<Vec<Option<usize>>> = vec![vec![None; alphabet.len()]; n];
        for &(q, a, r) in transitions {
            if q >= n || r >= n || a >= alphabet.len() {
                return Err(DfaError::Malformed(format!(
                    "transition ({q}, {a}, {r}) out of range"
                )));
            }
            match delta[q][a] {
                Some(old) if old != r => {
                    return Err(DfaError::Nondeterministic {
                        state: states[q].clone(),
                        letter: alphabet[a].clone(),
                        first: states[old].clone(),
                        second: states[r].clone(),
                    })
                }
                _ => delta[q][a] = Some(r),
            }
        }
        let mut seen = std::collections::HashSet::with_capacity(n);
        for name in &states {
            if !seen.insert(name.as_str()) {
                return Err(DfaError::Malformed(format!(
                    "two states are named `{name}`; state names must be distinct"
                )));
            }
        }
        let need_sink = delta.iter().any(|row| row.iter().any(Option::is_none));
        let sink = n;
        // The sink's name is reserved; should a state already carry it (input paths reject
        // it), the sink is renamed apart so that a report names every state once.
        let mut sink_name = SINK.to_string();
        while need_sink && seen.contains(sink_name.as_str()) {
            sink_name.push('\'');
        }
        drop(seen);
        let mut states = states;
        let mut accepting = accepting;
        if need_sink {
            let name = sink_name;
            states.push(name);
            accepting.push(false);
            delta.push(vec![Some(sink); alphabet.len()]);
        }
        let delta = delta
            .into_iter()
            .map(|row| row.into_iter().map(|t| t.unwrap_or(sink)).collect())
            .collect();
        Ok(Dfa {
            states,
            alphabet,
            initial,
            accepting,
            delta,
        })
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// `true` if the DFA has no states (never for a built DFA).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The letter named `name`.
    pub fn letter(&self, name: &str) -> Option<Letter> {
        self.alphabet.iter().position(|a| a == name)
    }

    /// `δ(q, σ)`.
    pub fn step(&self, q: usize, a: Letter) -> usize {
        self.delta[q][a]
    }

    /// The state run `(q0, …, qn)` of a word.
    pub fn run(&self, word: &[Letter]) -> Vec<usize> {
        let mut q = self.initial;
        let mut out = vec![q];
        for &a in word {
            q = self.step(q, a);
            out.push(q);
        }
        out
    }

    /// Whether the DFA accepts `word`.
    pub fn accepts(&self, word: &[Letter]) -> bool {
        let q = word.iter().fold(self.initial, |q, &a| self.step(q, a));
        self.accepting[q]
    }

    /// The letters `σ(q, q')` with `δ(q, σ) = q'`, ascending.
    pub fn labels(&self, q: usize, q2: usize) -> Vec<Letter> {
        (0..self.alphabet.len())
            .filter(|&a| self.delta[q][a] == q2)
            .collect()
    }

    /// Whether `q` has a self-loop (`q ∈ Q_z`).
    pub fn has_self_loop(&self, q: usize) -> bool {
        self.delta[q].contains(&q)
    }

    /// `Δ(q) \ {q}`: the other states reachable from `q` in one transition, ascending.
    pub fn successors(&self, q: usize) -> Vec<usize> {
        let mut s: Vec<usize> = self.delta[q].iter().copied().filter(|&r| r != q).collect();
        s.sort_unstable();
        s.dedup();
        s
    }

    /// States reachable from the initial state.
    pub fn reachable(&self) -> Vec<bool> {
        let mut seen = vec![false; self.len()];
        let mut queue = VecDeque::from([self.initial]);
        seen[self.initial] = true;
        while let Some(q) = queue.pop_front() {
            for &r in &self.delta[q] {
                if !seen[r] {
                    seen[r] = true;
                    queue.push_back(r);
                }
            }
        }
        seen
    }

    /// Errors if no accepting state is reachable (the language is empty).
    pub fn check_nonempty(&self) -> Result<(), DfaError> {
        let reach = self.reachable();
        if (0..self.len()).any(|q| reach[q] && self.accepting[q]) {
            Ok(())
        } else {
            Err(DfaError::AcceptingUnreachable {
                initial: self.states[self.initial].clone(),
            })
        }
    }

    /// The minimal equivalent DFA (unreachable states removed, Hopcroft's partition refinement,
    /// `O(|Σ| n log n)`).
    /// States keep the name of their first member in breadth-first order from `q0`.
    pub fn minimize(&self) -> Dfa {
        // Breadth-first order of the reachable states.
        let mut order = Vec::new();
        let mut index = vec![usize::MAX; self.len()];
        let mut queue = VecDeque::from([self.initial]);
        index[self.initial] = 0;
        order.push(self.initial);
        while let Some(q) = queue.pop_front() {
            for &r in &self.delta[q] {
                if index[r] == usize::MAX {
                    index[r] = order.len();
                    order.push(r);
                    queue.push_back(r);
                }
            }
        }
        let class = self.hopcroft(&order, &index);
        // Renumber classes in BFS order of their first member.
        let mut renum = vec![usize::MAX; order.len()];
        let mut reps = Vec::new();
        for &c in &class {
            if renum[c] == usize::MAX {
                renum[c] = reps.len();
                reps.push(c);
            }
        }
        let mut first_member = vec![usize::MAX; reps.len()];
        for (i, &c) in class.iter().enumerate() {
            let r = renum[c];
            if first_member[r] == usize::MAX {
                first_member[r] = i;
            }
        }
        let states = first_member
            .iter()
            .map(|&i| self.states[order[i]].clone())
            .collect();
        let accepting = first_member
            .iter()
            .map(|&i| self.accepting[order[i]])
            .collect();
        let delta = first_member
            .iter()
            .map(|&i| {
                self.delta[order[i]]
                    .iter()
                    .map(|&r| renum[class[index[r]]])
                    .collect()
            })
            .collect();
        Dfa {
            states,
            alphabet: self.alphabet.clone(),
            initial: 0,
            accepting,
            delta,
        }
    }

    /// Hopcroft's refinement of the reachable states `order` (`index[q]`: the position of `q`
    /// in `order`) into Myhill–Nerode classes: `class[i]` of `order[i]`.
    fn hopcroft(&self, order: &[usize], index: &[usize]) -> Vec<usize> {
        let (n, k) = (order.len(), self.alphabet.len());
        // Predecessors per letter, in CSR form: inv[a][off[a][t]..off[a][t + 1]].
        let mut off = vec![vec![0usize; n + 1]; k];
        for &q in order {
            for a in 0..k {
                off[a][index[self.delta[q][a]] + 1] += 1;
            }
        }
        for o in off.iter_mut() {
            for t in 0..n {
                o[t + 1] += o[t];
            }
        }
        let mut fill: Vec<Vec<usize>> = off.iter().map(|o| o[..n].to_vec()).collect();
        let mut inv = vec![vec![0usize; n]; k];
        for (i, &q) in order.iter().enumerate() {
            for a in 0..k {
                let t = index[self.delta[q][a]];
                inv[a][fill[a][t]] = i;
                fill[a][t] += 1;
            }
        }
        drop(fill);
        // Blocks are ranges of `elems`; `pos` inverts it.
        let mut elems: Vec<usize> = (0..n).filter(|&i| self.accepting[order[i]]).collect();
        let n_acc = elems.len();
        elems.extend((0..n).filter(|&i| !self.accepting[order[i]]));
        let mut pos = vec![0usize; n];
        for (p, &i) in elems.iter().enumerate() {
            pos[i] = p;
        }
        let mut start: Vec<usize> = Vec::new();
        let mut end: Vec<usize> = Vec::new();
        let mut block = vec![0usize; n];
        for (lo, hi) in [(0, n_acc), (n_acc, n)] {
            if lo < hi {
                for &i in &elems[lo..hi] {
                    block[i] = start.len();
                }
                start.push(lo);
                end.push(hi);
            }
        }
        let mut work: Vec<(usize, usize)> = (0..start.len())
            .flat_map(|b| (0..k).map(move |a| (b, a)))
            .collect();
        let mut marked = vec![0usize; n];
        let mut is_marked = vec![false; n];
        let mut touched: Vec<usize> = Vec::new();
        let mut preds: Vec<usize> = Vec::new();
        while let Some((b, a)) = work.pop() {
            preds.clear();
            for &t in &elems[start[b]..end[b]] {
                for &p in &inv[a][off[a][t]..off[a][t + 1]] {
                    if !is_marked[p] {
                        is_marked[p] = true;
                        preds.push(p);
                    }
                }
            }
            for &p in &preds {
                let c = block[p];
                if marked[c] == 0 {
                    touched.push(c);
                }
                // Move p to the marked front of its block.
                let (to, from) = (start[c] + marked[c], pos[p]);
                let other = elems[to];
                elems.swap(to, from);
                pos[other] = from;
                pos[p] = to;
                marked[c] += 1;
            }
            for &c in &touched {
                let (lo, hi, m) = (start[c], end[c], marked[c]);
                marked[c] = 0;
                if m == hi - lo {
                    continue;
                }
                // The smaller part becomes the new block, and is refined by every letter.
                let nb = start.len();
                let (nlo, nhi) = if m <= hi - lo - m {
                    start[c] = lo + m;
                    (lo, lo + m)
                } else {
                    end[c] = lo + m;
                    (lo + m, hi)
                };
                start.push(nlo);
                end.push(nhi);
                for &i in &elems[nlo..nhi] {
                    block[i] = nb;
                }
                work.extend((0..k).map(|a2| (nb, a2)));
            }
            touched.clear();
            for &p in &preds {
                is_marked[p] = false;
            }
        }
        block
    }

    /// Renames the states `q0, q1, …` in their current order.
    pub fn with_numbered_states(mut self) -> Dfa {
        self.states = (0..self.len()).map(|i| format!("q{i}")).collect();
        self
    }

    /// Whether `self` and `other` (same alphabet) agree on every word of length `≤ max_len`,
    /// checked over the product automaton breadth first (exactly the words up to that length).
    /// Returns a distinguishing word if not.
    pub fn agree_up_to(&self, other: &Dfa, max_len: usize) -> Result<(), Vec<Letter>> {
        let k = self.alphabet.len();
        let mut level: BTreeMap<(usize, usize), Vec<Letter>> = BTreeMap::new();
        level.insert((self.initial, other.initial), Vec::new());
        let mut seen = std::collections::BTreeSet::new();
        for depth in 0..=max_len {
            let mut next = BTreeMap::new();
            for ((a, b), w) in level {
                if self.accepting[a] != other.accepting[b] {
                    return Err(w);
                }
                if depth == max_len || !seen.insert((a, b)) {
                    continue;
                }
                for l in 0..k {
                    let key = (self.step(a, l), other.step(b, l));
                    next.entry(key).or_insert_with(|| {
                        let mut w2 = w.clone();
                        w2.push(l);
                        w2
                    });
                }
            }
            level = next;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn partial_transitions_get_a_rejecting_sink() {
        let d = Dfa::from_transitions(
            names(&["a", "b"]),
            names(&["p", ELSE]),
            0,
            vec![false, true],
            &[(0, 0, 1), (1, 0, 1)],
        )
        .expect("builds");
        assert_eq!(d.len(), 3);
        assert_eq!(d.states[2], "⊥");
        assert!(d.accepts(&[0, 0]));
        assert!(!d.accepts(&[0, 1]));
        assert!(!d.accepts(&[]));
        assert_eq!(d.run(&[0, 1]), vec![0, 1, 2]);
    }

    #[test]
    fn nondeterminism_and_emptiness_are_errors() {
        let e = Dfa::from_transitions(
            names(&["a", "b"]),
            names(&["p", ELSE]),
            0,
            vec![false, true],
            &[(0, 0, 1), (0, 0, 0)],
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-deterministic"), "{e}");
        let d = Dfa::from_transitions(
            names(&["a", "b"]),
            names(&["p"]),
            0,
            vec![false, true],
            &[(0, 0, 0), (1, 0, 1)],
        )
        .expect("builds");
        assert!(matches!(
            d.check_nonempty(),
            Err(DfaError::AcceptingUnreachable { .. })
        ));
    }

    #[test]
    fn minimize_merges_equivalent_states_and_keeps_the_language() {
        // a -p-> b, a -q-> c, b and c both accept everything.
        let d = Dfa::from_transitions(
            names(&["a", "b", "c", "dead"]),
            names(&["p", "q"]),
            0,
            vec![false, true, true, false],
            &[
                (0, 0, 1),
                (0, 1, 2),
                (1, 0, 1),
                (1, 1, 1),
                (2, 0, 2),
                (2, 1, 2),
                (3, 0, 3),
                (3, 1, 3),
            ],
        )
        .expect("builds");
        let m = d.minimize();
        assert_eq!(m.len(), 2);
        assert!(d.agree_up_to(&m, 6).is_ok());
    }

    #[test]
    fn the_sink_is_renamed_apart_and_state_names_are_distinct() {
        let al = vec!["a".to_string(), ELSE.to_string()];
        let d = Dfa::from_transitions(
            vec![SINK.into(), "q".into()],
            al.clone(),
            0,
            vec![false, true],
            &[(0, 0, 1)],
        )
        .expect("builds");
        assert_eq!(
            d.states,
            vec![SINK.to_string(), "q".into(), format!("{SINK}'")]
        );
        let e = Dfa::from_transitions(vec!["q".into(), "q".into()], al, 0, vec![false, true], &[])
            .unwrap_err();
        assert!(e.to_string().contains("two states are named `q`"), "{e}");
    }
}
