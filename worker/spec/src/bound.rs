//! Theorem 5.6 (eq. 6.2): `P{L(x_M) ⊨ A^c} ≤ Σ_{q ∈ R^p_M} Π_{ϑ ∈ P^p(q)} ϰ_{ϑ T_h}`,
//! Corollary 5.8: `P{L(x_M) ⊨ A} ≥ 1 − that sum`, Remark 5.7: an element without certificate
//! contributes the factor 1.
//!
//! The runs are cut at their first final state ([`crate::runs`]). The sum has one term per
//! run, exponentially many in `M`. [`sum_product_enumerated`] sums them one by one;
//! [`sum_product`] computes the same number by dynamic programming over (last transition of
//! the run, run length): for each run length `n` (which fixes every element's horizon `T_h`),
//! a forward pass over the transitions `(q, q')` of the self-loop-free graph accumulates the
//! sum of products of all run prefixes ending with that transition. Exact up to a work budget
//! (or up to the longest run), then an upper bound for the longer runs in one more pass:
//! `O(M · Σ_q indeg(q)·outdeg(q))` in all. Every sum and product is rounded upward
//! ([`crate::upward`]), so the printed sum is at or above the exact one.

use crate::decompose::{elements_of_run, horizon, Element};
use crate::dfa::{Dfa, Letter};
use crate::runs::{initial_self_loop, Run};
use crate::upward::{add_up, mul_up, product_up, sum_up};

/// Remark 5.7: no certificate → the trivial factor 1.
pub fn trivial_if_none(bound: Option<f64>) -> f64 {
    bound.unwrap_or(1.0)
}

/// Corollary 5.8: the lower bound on the probability of satisfying the specification,
/// `1 − min(1, upper)`.
pub fn satisfaction_lower_bound(upper: f64) -> f64 {
    if upper.is_nan() {
        return 0.0;
    }
    // Stored so that its printed decimal is itself a lower bound.
    crate::upward::decimal_below(crate::upward::sub_down(1.0, upper.clamp(0.0, 1.0)))
}

/// Theorem 5.6 by enumeration over `R^p_M` (`runs_p`).
pub fn sum_product_enumerated(
    dfa_c: &Dfa,
    runs_p: &[Run],
    m: usize,
    kappa: &dyn ElementKappa,
) -> f64 {
    sum_up(
        runs_p
            .iter()
            .map(|r| product_up(elements_of_run(dfa_c, r, m).iter().map(|e| kappa.at(e)))),
    )
}

/// The `ϰ` of Theorem 5.6 per element, and an upper bound over a range of horizons (the
/// dynamic programme's tail, see [`sum_product`]). Every `Fn(&Element) -> f64` is one.
pub trait ElementKappa {
    /// `ϰ_ϑ` of element `e` at its horizon.
    fn at(&self, e: &Element) -> f64;
    /// An upper bound of `ϰ` of `(q, q1, q2)` over the horizons `lo..=hi` *at which the element
    /// occurs on a run*. The default is the maximum over every horizon of the range; a table
    /// of the occurring elements may take the maximum over its entries.
    fn max_over(&self, q: usize, q1: usize, q2: usize, lo: u32, hi: u32) -> f64 {
        (lo..=hi)
            .map(|horizon| self.at(&Element { q, q1, q2, horizon }))
            .fold(0.0, f64::max)
    }
}

impl<F: Fn(&Element) -> f64> ElementKappa for F {
    fn at(&self, e: &Element) -> f64 {
        self(e)
    }
}

/// Theorem 5.6's sum by dynamic programming, and how much of it is exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SumProduct {
    /// The sum (an upper bound of the exact sum-product when `exact` is false).
    pub value: f64,
    /// Whether every run length was summed exactly. Otherwise runs longer than
    /// `exact_up_to` states were summed with each element's largest `ϰ` over their horizons.
    pub exact: bool,
    /// Runs of up to this many states were summed exactly.
    pub exact_up_to: usize,
}

/// Work budget of the exact part (multiply-adds): run lengths are summed exactly while
/// `n² · Σ_e outdeg / 2` stays below it.
const EXACT_WORK: f64 = 2e7;

/// Theorem 5.6 by dynamic programming over (last transition, run length), for the initial
/// letter `p`, on the runs cut at their first final state ([`crate::runs`]). Equal to
/// [`sum_product_enumerated`] over [`crate::runs_from_label`] (up to rounding) when
/// [`SumProduct::exact`].
///
/// A run of `n` states fixes every element's horizon `T_h` (eq. 5.1), so each run length `n`
/// needs its own forward pass: `O(n · W)` with `W = Σ_{(q,q')} outdeg(q')`. Lengths are summed
/// exactly up to the longest run (when the self-loop-free graph, cut at `F̄`, has no cycle on
/// the way to `F̄`) or as far as a work budget allows; the remaining lengths `n ≤ M + 1` are
/// bounded in one more forward pass in which each element carries its largest `ϰ` over the
/// horizons of those lengths. Each run's product only grows, so the value stays an upper
/// bound: sound, and `O(M · W)` in all.
pub fn sum_product(dfa_c: &Dfa, m: usize, p: Letter, kappa: &dyn ElementKappa) -> SumProduct {
    sum_product_exact_up_to(dfa_c, m, p, kappa, None)
}

/// [`sum_product`] with the exact part limited to runs of at most `exact_up_to` states
/// (`None`: by the work budget).
fn sum_product_exact_up_to(
    dfa_c: &Dfa,
    m: usize,
    p: Letter,
    kappa: &dyn ElementKappa,
    exact_up_to: Option<usize>,
) -> SumProduct {
    let g = CutGraph::new(dfa_c, p);
    let mut total = g.empty_run;
    let n_hi = g.longest_run(m + 1);
    let work: f64 = g.pairs.iter().map(|v| v.len() as f64).sum::<f64>().max(1.0);
    let budget = exact_up_to.unwrap_or(((2.0 * EXACT_WORK / work).sqrt() as usize).max(64));
    let n_x = n_hi.min(budget.max(2));
    if n_hi >= 2 {
        total = add_up(total, g.completed(&g.start));
    }
    for n in 3..=n_x {
        let f = g.factors(|a, b, c| {
            kappa.at(&Element {
                q: a,
                q1: b,
                q2: c,
                horizon: horizon(dfa_c, n, b, m),
            })
        });
        let mut v = g.start.clone();
        for _ in 0..n - 2 {
            v = g.step(&v, &f);
        }
        total = add_up(total, g.completed(&v));
    }
    if n_x < n_hi {
        // Lengths n_x < n ≤ n_hi: horizons M + 2 − n ∈ [M + 2 − n_hi, M + 1 − n_x].
        let (lo, hi) = ((m + 2 - n_hi) as u32, (m + 1 - n_x) as u32);
        let f = g.factors(|a, b, c| {
            if dfa_c.has_self_loop(b) {
                kappa.max_over(a, b, c, lo, hi)
            } else {
                kappa.at(&Element {
                    q: a,
                    q1: b,
                    q2: c,
                    horizon: 1,
                })
            }
        });
        let mut v = g.start.clone();
        for n in 3..=n_hi {
            v = g.step(&v, &f);
            if n > n_x {
                total = add_up(total, g.completed(&v));
            }
        }
    }
    SumProduct {
        value: total,
        exact: n_x >= n_hi,
        exact_up_to: n_x,
    }
}

/// [`sum_product`]'s value.
pub fn sum_product_dp(dfa_c: &Dfa, m: usize, p: Letter, kappa: &dyn ElementKappa) -> f64 {
    sum_product(dfa_c, m, p, kappa).value
}

/// The self-loop-free graph of `A^c` as the dynamic programme walks it: edges, the pairs of
/// consecutive edges (none out of a final state: runs are cut there), the start weights.
struct CutGraph<'a> {
    dfa_c: &'a Dfa,
    edges: Vec<(usize, usize)>,
    /// Per edge `(a, b)`: the edges `(b, c)` that may follow it (empty if `b ∈ F̄`, or if `c`
    /// cannot reach `F̄`).
    pairs: Vec<Vec<usize>>,
    /// Weight 1 on the first transitions a run from `p` may take.
    start: Vec<f64>,
    /// 1 for the run `(q0)` itself (`p` a self-loop of an accepting `q0`), else 0.
    empty_run: f64,
}

impl CutGraph<'_> {
    fn new(dfa_c: &Dfa, p: Letter) -> CutGraph<'_> {
        let n_states = dfa_c.len();
        let fin = &dfa_c.accepting;
        // States that reach F̄ (on a path whose inner states avoid it).
        let mut useful = fin.clone();
        loop {
            let mut changed = false;
            for q in 0..n_states {
                if !useful[q] && dfa_c.successors(q).iter().any(|&r| useful[r]) {
                    useful[q] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let mut edges = Vec::new();
        let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); n_states];
        for a in 0..n_states {
            for b in dfa_c.successors(a) {
                if useful[b] {
                    out_of[a].push(edges.len());
                    edges.push((a, b));
                }
            }
        }
        let pairs = edges
            .iter()
            .map(|&(_, b)| {
                if fin[b] {
                    Vec::new()
                } else {
                    out_of[b].clone()
                }
            })
            .collect();
        let q0 = dfa_c.initial;
        let mut start = vec![0.0f64; edges.len()];
        let mut empty_run = 0.0;
        if initial_self_loop(dfa_c, p) {
            for &e in &out_of[q0] {
                start[e] = 1.0;
            }
            if fin[q0] {
                empty_run = 1.0;
            }
        } else {
            let q1 = dfa_c.step(q0, p);
            if let Some(&e) = out_of[q0].iter().find(|&&e| edges[e].1 == q1) {
                start[e] = 1.0;
            }
        }
        CutGraph {
            dfa_c,
            edges,
            pairs,
            start,
            empty_run,
        }
    }

    /// The largest number of states of a run, at most `cap` (a boolean forward pass that stops
    /// when no prefix is left).
    fn longest_run(&self, cap: usize) -> usize {
        let mut alive: Vec<bool> = self.start.iter().map(|&w| w > 0.0).collect();
        let mut longest = 1;
        for n in 2..=cap {
            if !alive.iter().any(|&x| x) {
                break;
            }
            if alive
                .iter()
                .zip(&self.edges)
                .any(|(&x, &(_, b))| x && self.dfa_c.accepting[b])
            {
                longest = n;
            }
            let mut next = vec![false; self.edges.len()];
            for (e, ps) in self.pairs.iter().enumerate() {
                if alive[e] {
                    for &e2 in ps {
                        next[e2] = true;
                    }
                }
            }
            alive = next;
        }
        longest
    }

    /// Per pair of consecutive edges `(a, b), (b, c)`: `f(a, b, c)`.
    fn factors(&self, f: impl Fn(usize, usize, usize) -> f64) -> Vec<Vec<f64>> {
        self.edges
            .iter()
            .zip(&self.pairs)
            .map(|(&(a, b), ps)| ps.iter().map(|&e2| f(a, b, self.edges[e2].1)).collect())
            .collect()
    }

    /// One more transition: prefix weights times the pair factors.
    fn step(&self, v: &[f64], f: &[Vec<f64>]) -> Vec<f64> {
        let mut w = vec![0.0f64; v.len()];
        for (e, ps) in self.pairs.iter().enumerate() {
            let x = v[e];
            if x == 0.0 {
                continue;
            }
            for (k, &e2) in ps.iter().enumerate() {
                w[e2] = add_up(w[e2], mul_up(x, f[e][k]));
            }
        }
        w
    }

    /// The weight of the prefixes that end in `F̄` (completed runs).
    fn completed(&self, v: &[f64]) -> f64 {
        self.edges
            .iter()
            .zip(v)
            .filter(|((_, b), _)| self.dfa_c.accepting[*b])
            .map(|(_, w)| *w)
            .fold(0.0, add_up)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::complement::complement;
    use crate::dfa::ELSE;
    use crate::runs::{accepting_runs, runs_from_label};

    #[test]
    fn corollary_and_remark() {
        // 1 − 0.06, rounded down, stored so that its printed decimal is at most it.
        let b = satisfaction_lower_bound(0.06);
        assert!(
            b <= 1.0 - 0.06 && b >= (1.0f64 - 0.06).next_down().next_down(),
            "{b}"
        );
        assert!(format!("{b}").parse::<f64>().unwrap() <= 1.0 - 0.06, "{b}");
        assert_eq!(satisfaction_lower_bound(3.0), 0.0);
        assert_eq!(satisfaction_lower_bound(f64::NAN), 0.0);
        assert_eq!(trivial_if_none(None), 1.0);
        assert_eq!(trivial_if_none(Some(0.2)), 0.2);
    }

    #[test]
    fn dp_equals_enumeration_with_a_cycle_and_the_tail_bounds_it() {
        // q0 -a-> q1 -b-> q2 -a-> q1 (a cycle without self-loops), q1 -c-> bad, q2 self-loop.
        let a = vec!["a".to_string(), "b".into(), "c".into(), ELSE.into()];
        let d = Dfa::from_transitions(
            vec!["q0".into(), "q1".into(), "q2".into(), "bad".into()],
            a,
            0,
            vec![true, true, true, false],
            &[
                (0, 0, 1),
                (1, 1, 2),
                (1, 0, 1),
                (2, 0, 1),
                (2, 1, 2),
                (1, 2, 3),
                (2, 2, 3),
            ],
        )
        .expect("builds");
        let c = complement(&d);
        let kappa = |e: &Element| {
            0.1 + 0.01 * (e.q + 2 * e.q1 + 3 * e.q2) as f64 + 0.001 * e.horizon as f64
        };
        for m in 1..9 {
            let runs = accepting_runs(&c, m, 1_000_000).expect("few");
            for p in 0..c.alphabet.len() {
                let rp = runs_from_label(&c, &runs, p);
                let en = sum_product_enumerated(&c, &rp, m, &kappa);
                let dp = sum_product_dp(&c, m, p, &kappa);
                assert!(
                    (en - dp).abs() <= 1e-12 * en.max(1.0),
                    "m {m} p {p}: {en} vs {dp}"
                );
                // The tail bound for runs longer than 3 states: at least the exact sum, and
                // equal to it when ϰ does not depend on the horizon.
                let tail = sum_product_exact_up_to(&c, m, p, &kappa, Some(3));
                assert!(
                    tail.value >= en * (1.0 - 1e-12),
                    "m {m} p {p}: {tail:?} < {en}"
                );
                let flat = |e: &Element| 0.1 + 0.01 * (e.q + 2 * e.q1 + 3 * e.q2) as f64;
                let exact = sum_product_exact_up_to(&c, m, p, &flat, None);
                let tail = sum_product_exact_up_to(&c, m, p, &flat, Some(3));
                assert!(exact.exact);
                assert!((exact.value - tail.value).abs() <= 1e-12 * exact.value.max(1.0));
            }
        }
    }
}
