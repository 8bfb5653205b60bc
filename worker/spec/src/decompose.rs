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

/// `P_M(A^c)` restricted to the runs of `R^p_M` for `p ∈ labels` (cut at their first final
/// state, see [`crate::runs`]), without enumerating runs: an element `(a, b, c)` sits at
/// transitions `l, l+1` of a run of `n` states iff `(a, b)` can be transition `l` of a cut
/// prefix starting with one of `labels`, `b ∉ F̄`, and `c` reaches `F̄` in exactly `n − 3 − l`
/// more transitions without meeting `F̄` before. The sets of such `l` and of such remainders are
/// bit sets over `[0, M]`; an element's horizons come from their sum set. `O(M · |edges|)` plus
/// one sum set (`O(M²/64)` at worst, usually far less) per element with a self-loop middle state.
pub fn reachable_elements(dfa_c: &Dfa, m: usize, labels: &[crate::dfa::Letter]) -> Vec<Element> {
    let n_states = dfa_c.len();
    let fin = &dfa_c.accepting;
    let succ: Vec<Vec<usize>> = (0..n_states).map(|q| dfa_c.successors(q)).collect();
    if m < 2 {
        return Vec::new();
    }
    let q0 = dfa_c.initial;
    // The edges of the self-loop-free graph, and for each the transitions l ∈ [0, M − 2] it
    // can be (as transition l of a cut prefix).
    let mut edges: Vec<(usize, usize)> = Vec::new();
    let mut base = vec![0usize; n_states];
    for a in 0..n_states {
        base[a] = edges.len();
        for &b in &succ[a] {
            edges.push((a, b));
        }
    }
    // The index of edge (a, b): `succ[a]` is sorted.
    let id = |a: usize, b: usize| base[a] + succ[a].binary_search(&b).unwrap_or(0);
    let mut at = vec![BitSet::new(m - 1); edges.len()];
    let mut now = vec![false; edges.len()];
    for &p in labels {
        if crate::runs::initial_self_loop(dfa_c, p) {
            for &b in &succ[q0] {
                now[id(q0, b)] = true;
            }
        } else {
            let b = dfa_c.step(q0, p);
            if b != q0 {
                now[id(q0, b)] = true;
            }
        }
    }
    for l in 0..m - 1 {
        let mut next = vec![false; edges.len()];
        for (e, &(_, b)) in edges.iter().enumerate() {
            if now[e] {
                at[e].set(l);
                if !fin[b] {
                    for &c in &succ[b] {
                        next[id(b, c)] = true;
                    }
                }
            }
        }
        now = next;
    }
    // rest[c]: the j ∈ [0, M − 2] such that c reaches F̄ in exactly j transitions, F̄ met last.
    let mut rest = vec![BitSet::new(m - 1); n_states];
    let mut reach: Vec<bool> = fin.clone();
    for j in 0..m - 1 {
        for c in 0..n_states {
            if reach[c] {
                rest[c].set(j);
            }
        }
        reach = (0..n_states)
            .map(|c| !fin[c] && succ[c].iter().any(|&d| reach[d]))
            .collect();
    }
    let mut out = Vec::new();
    for (e, &(a, b)) in edges.iter().enumerate() {
        if fin[b] {
            continue;
        }
        let Some(l_min) = at[e].first() else {
            continue;
        };
        for &c in &succ[b] {
            let Some(j_min) = rest[c].first() else {
                continue;
            };
            if l_min + j_min > m - 2 {
                continue;
            }
            if !dfa_c.has_self_loop(b) {
                out.push(Element {
                    q: a,
                    q1: b,
                    q2: c,
                    horizon: 1,
                });
                continue;
            }
            // s = l + j ∈ [0, M − 2] ↔ a run of n = s + 3 states.
            for s in at[e].sum_set(&rest[c]).iter() {
                out.push(Element {
                    q: a,
                    q1: b,
                    q2: c,
                    horizon: horizon(dfa_c, s + 3, b, m),
                });
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The size of the work [`reachable_elements`], the run enumeration and Theorem 5.6's dynamic
/// programme do for `A^c` and `M`, estimated in `O(|edges|)` before any of it starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Workload {
    /// States of `A^c`.
    pub states: usize,
    /// Transitions of the self-loop-free graph (`(q, q')`, `q ≠ q'`).
    pub edges: usize,
    /// Pairs of consecutive transitions `(q, q'), (q', q'')` with `q' ∉ F̄`.
    pub pairs: usize,
    /// Those with a self-loop at `q'` (their elements carry one horizon per run length).
    pub looping_pairs: usize,
    /// Steps: `M · (states + edges + pairs)` (the forward passes over `[0, M]`) plus
    /// `looping_pairs · M · ⌈M/64⌉` (the sum sets of their horizons, at worst).
    pub steps: u64,
    /// Bits of the sets over `[0, M]` (`(edges + states) · M`).
    pub bits: u64,
    /// At most this many reachability elements: `looping_pairs · (M − 1) + pairs`.
    pub elements: u64,
}

/// [`Workload`] of `A^c` (`dfa_c`) at horizon `m`.
pub fn workload(dfa_c: &Dfa, m: usize) -> Workload {
    let n = dfa_c.len();
    let succ: Vec<Vec<usize>> = (0..n).map(|q| dfa_c.successors(q)).collect();
    let edges: usize = succ.iter().map(Vec::len).sum();
    let (mut pairs, mut looping_pairs) = (0usize, 0usize);
    for rs in &succ {
        for &b in rs {
            if !dfa_c.accepting[b] {
                pairs += succ[b].len();
                if dfa_c.has_self_loop(b) {
                    looping_pairs += succ[b].len();
                }
            }
        }
    }
    let m64 = m as u64;
    let steps = m64
        .saturating_mul((n + edges + pairs) as u64)
        .saturating_add(
            (looping_pairs as u64)
                .saturating_mul(m64)
                .saturating_mul(m64.div_ceil(64)),
        );
    Workload {
        states: n,
        edges,
        pairs,
        looping_pairs,
        steps,
        bits: ((edges + n) as u64).saturating_mul(m64),
        elements: (looping_pairs as u64)
            .saturating_mul(m64.saturating_sub(1))
            .saturating_add(pairs as u64),
    }
}

/// A fixed-size set of small integers.
#[derive(Clone, Debug)]
struct BitSet {
    words: Vec<u64>,
    bits: usize,
}

impl BitSet {
    fn new(bits: usize) -> BitSet {
        BitSet {
            words: vec![0; bits.div_ceil(64)],
            bits,
        }
    }

    fn set(&mut self, i: usize) {
        self.words[i / 64] |= 1 << (i % 64);
    }

    fn first(&self) -> Option<usize> {
        self.words
            .iter()
            .enumerate()
            .find(|(_, w)| **w != 0)
            .map(|(k, w)| 64 * k + w.trailing_zeros() as usize)
    }

    fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(k, &w)| {
            (0..64)
                .filter(move |b| w >> b & 1 == 1)
                .map(move |b| 64 * k + b)
        })
    }

    /// `self |= other << k`, truncated to the set's size.
    fn or_shifted(&mut self, other: &BitSet, k: usize) {
        let (wk, bk) = (k / 64, k % 64);
        for i in (wk..self.words.len()).rev() {
            let lo = other.words.get(i - wk).copied().unwrap_or(0);
            let hi = if bk > 0 && i > wk {
                other.words.get(i - wk - 1).copied().unwrap_or(0) >> (64 - bk)
            } else {
                0
            };
            self.words[i] |= (lo << bk) | hi;
        }
        let extra = self.words.len() * 64 - self.bits;
        if extra > 0 {
            if let Some(last) = self.words.last_mut() {
                *last &= u64::MAX >> extra;
            }
        }
    }

    /// `{x + y | x ∈ self, y ∈ other}` within the set's size. Shifts the larger set by each
    /// element of the smaller one, and stops once every sum from the smallest on is present.
    fn sum_set(&self, other: &BitSet) -> BitSet {
        let (small, large) = if self.count() <= other.count() {
            (self, other)
        } else {
            (other, self)
        };
        let mut out = BitSet::new(self.bits);
        let (Some(a), Some(b)) = (small.first(), large.first()) else {
            return out;
        };
        let full = self.bits.saturating_sub(a + b);
        for (k, x) in small.iter().enumerate() {
            if x >= self.bits {
                break;
            }
            out.or_shifted(large, x);
            if k % 64 == 63 && out.count() == full {
                break;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::BitSet;

    #[test]
    fn sum_sets_by_shifting() {
        let mut a = BitSet::new(200);
        let mut b = BitSet::new(200);
        for x in [0, 3, 70, 130] {
            a.set(x);
        }
        for y in [1, 64, 65, 190] {
            b.set(y);
        }
        let mut want: Vec<usize> = Vec::new();
        for x in [0, 3, 70, 130] {
            for y in [1, 64, 65, 190] {
                if x + y < 200 {
                    want.push(x + y);
                }
            }
        }
        want.sort();
        want.dedup();
        assert_eq!(a.sum_set(&b).iter().collect::<Vec<_>>(), want);
        assert_eq!(b.sum_set(&a).iter().collect::<Vec<_>>(), want);
    }
}
