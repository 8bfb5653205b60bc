//! Theorem 5.6 (eq. 6.2): `P{L(x_M) ⊨ A^c} ≤ Σ_{q ∈ R^p_M} Π_{ϑ ∈ P^p(q)} ϰ_{ϑ T_h}`,
//! Corollary 5.8: `P{L(x_M) ⊨ A} ≥ 1 − that sum`, Remark 5.7: an element without certificate
//! contributes the factor 1.
//!
//! The sum has one term per run, exponentially many in `M`. [`sum_product_enumerated`] sums
//! them one by one; [`sum_product_dp`] computes the same number by dynamic programming over
//! (last transition of the run, run length): for each run length `n` (which fixes every
//! element's horizon `T_h`), a forward pass over the transitions `(q, q')` of the
//! self-loop-free graph accumulates the sum of products of all run prefixes ending with that
//! transition. Cost `O(M² · Σ_q indeg(q)·outdeg(q))`.

use crate::decompose::{elements_of_run, horizon, Element};
use crate::dfa::{Dfa, Letter};
use crate::runs::{initial_self_loop, Run};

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
    1.0 - upper.clamp(0.0, 1.0)
}

/// Theorem 5.6 by enumeration over `R^p_M` (`runs_p`).
pub fn sum_product_enumerated(
    dfa_c: &Dfa,
    runs_p: &[Run],
    m: usize,
    kappa: &dyn Fn(&Element) -> f64,
) -> f64 {
    runs_p
        .iter()
        .map(|r| {
            elements_of_run(dfa_c, r, m)
                .iter()
                .map(kappa)
                .product::<f64>()
        })
        .sum()
}

/// Theorem 5.6 by dynamic programming over (last transition, run length), for the initial
/// letter `p`. Equal to [`sum_product_enumerated`] over [`crate::runs_from_label`] (up to
/// rounding of the summation order).
pub fn sum_product_dp(dfa_c: &Dfa, m: usize, p: Letter, kappa: &dyn Fn(&Element) -> f64) -> f64 {
    let n_states = dfa_c.len();
    // The transitions of the self-loop-free graph, and the transitions leaving each state.
    let mut edges: Vec<(usize, usize)> = Vec::new();
    let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); n_states];
    for a in 0..n_states {
        for b in dfa_c.successors(a) {
            out_of[a].push(edges.len());
            edges.push((a, b));
        }
    }
    let q0 = dfa_c.initial;
    let mut start = vec![0.0f64; edges.len()];
    let mut total = 0.0;
    if initial_self_loop(dfa_c, p) {
        for &e in &out_of[q0] {
            start[e] = 1.0;
        }
        if dfa_c.accepting[q0] {
            total += 1.0; // the run (q0) itself
        }
    } else {
        let q1 = dfa_c.step(q0, p);
        if let Some(&e) = out_of[q0].iter().find(|&&e| edges[e].1 == q1) {
            start[e] = 1.0;
        }
    }
    if m == 0 {
        return total;
    }
    // Runs of length 2 (Remark 5.3): empty product 1.
    total += edges
        .iter()
        .zip(&start)
        .filter(|((_, b), _)| dfa_c.accepting[*b])
        .map(|(_, w)| w)
        .sum::<f64>();
    // Successor pairs with their κ, per run length (κ depends on n through T_h only).
    let mut factor: Vec<Vec<f64>> = edges
        .iter()
        .map(|&(_, b)| vec![0.0; out_of[b].len()])
        .collect();
    for n in 3..=m + 1 {
        for (e, &(a, b)) in edges.iter().enumerate() {
            let t = horizon(dfa_c, n, b, m);
            for (k, &e2) in out_of[b].iter().enumerate() {
                factor[e][k] = kappa(&Element {
                    q: a,
                    q1: b,
                    q2: edges[e2].1,
                    horizon: t,
                });
            }
        }
        let mut v = start.clone();
        for _ in 0..n - 2 {
            let mut w = vec![0.0f64; edges.len()];
            for (e, &(_, b)) in edges.iter().enumerate() {
                let x = v[e];
                if x == 0.0 {
                    continue;
                }
                for (k, &e2) in out_of[b].iter().enumerate() {
                    w[e2] += x * factor[e][k];
                }
            }
            v = w;
        }
        total += edges
            .iter()
            .zip(&v)
            .filter(|((_, b), _)| dfa_c.accepting[*b])
            .map(|(_, w)| w)
            .sum::<f64>();
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::complement::complement;
    use crate::dfa::ELSE;
    use crate::runs::{accepting_runs, runs_from_label};

    #[test]
    fn corollary_and_remark() {
        assert_eq!(satisfaction_lower_bound(0.06), 0.94);
        assert_eq!(satisfaction_lower_bound(3.0), 0.0);
        assert_eq!(satisfaction_lower_bound(f64::NAN), 0.0);
        assert_eq!(trivial_if_none(None), 1.0);
        assert_eq!(trivial_if_none(Some(0.2)), 0.2);
    }

    #[test]
    fn dp_equals_enumeration_with_a_cycle() {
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
            }
        }
    }
}
