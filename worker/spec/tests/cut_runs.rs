//! Theorem 5.6 on runs cut at their first final state, checked against a brute-force
//! enumeration written here from the definitions (walks of the self-loop-free graph of `A^c`):
//! the cut sum equals the brute-force cut sum, is at most the paper's uncut sum (runs that go
//! on past a final state), and equals it when every final state is absorbing.

use proptest::prelude::*;
use smallgain_spec::{
    accepting_runs, complement, reachable_elements, runs_from_label, satisfaction_lower_bound,
    sum_product, sum_product_enumerated, Dfa, Element,
};

/// Every walk `(q0, …, qm)`, `m ≤ M`, consecutive states distinct, whose first transition
/// reads `p` (any first transition if `p` is a self-loop of `q0`, plus `(q0)` itself if `q0`
/// is final), ending in a final state; `cut`: no final state strictly inside.
fn brute_force(d: &Dfa, m: usize, p: usize, cut: bool, kappa: &dyn Fn(&Element) -> f64) -> f64 {
    fn walk(d: &Dfa, m: usize, cut: bool, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        let q = *path.last().expect("non-empty");
        if path.len() >= 2 && d.accepting[q] {
            out.push(path.clone());
            if cut {
                return;
            }
        }
        if path.len() > m {
            return;
        }
        for r in 0..d.len() {
            if r != q && (0..d.alphabet.len()).any(|a| d.step(q, a) == r) {
                path.push(r);
                walk(d, m, cut, path, out);
                path.pop();
            }
        }
    }
    let q0 = d.initial;
    let mut runs = Vec::new();
    let self_loop = d.step(q0, p) == q0;
    if self_loop && d.accepting[q0] {
        runs.push(vec![q0]);
    }
    let mut all = Vec::new();
    walk(d, m, cut, &mut vec![q0], &mut all);
    runs.extend(
        all.into_iter()
            .filter(|r| self_loop || d.step(q0, p) == r[1]),
    );
    runs.iter()
        .map(|r| {
            let n = r.len();
            r.windows(3)
                .map(|w| {
                    let horizon = if d.has_self_loop(w[1]) {
                        (m + 2 - n) as u32
                    } else {
                        1
                    };
                    kappa(&Element {
                        q: w[0],
                        q1: w[1],
                        q2: w[2],
                        horizon,
                    })
                })
                .product::<f64>()
        })
        .sum()
}

/// `A^c` over {a, b, else}: q1 ("a was just read") is final and not absorbing; q2 after b,
/// q0 after else.
fn last_letter_a() -> Dfa {
    let mut t = Vec::new();
    for q in 0..3 {
        t.extend([(q, 0, 1), (q, 1, 2), (q, 2, 0)]);
    }
    Dfa::from_transitions(
        vec!["q0".into(), "q1".into(), "q2".into()],
        vec!["a".into(), "b".into(), "else".into()],
        0,
        vec![false, true, false],
        &t,
    )
    .expect("complete")
}

#[test]
fn a_final_state_that_is_not_absorbing() {
    let d = last_letter_a();
    let m = 4;
    let kappa = |e: &Element| 0.2 + 0.05 * e.q2 as f64 + 0.02 * e.horizon as f64;
    let b = 1;
    let runs = accepting_runs(&d, m, 1000).expect("few");
    let rb = runs_from_label(&d, &runs, b);
    // (q0 q2 q1), (q0 q2 q0 q1), (q0 q2 q0 q2 q1): nothing goes on past q1.
    let states: Vec<Vec<usize>> = rb.iter().map(|r| r.states.clone()).collect();
    assert_eq!(
        states,
        vec![vec![0, 2, 0, 1], vec![0, 2, 0, 2, 1], vec![0, 2, 1]]
    );
    let cut = sum_product(&d, m, b, &kappa);
    assert!(cut.exact);
    let en = sum_product_enumerated(&d, &rb, m, &kappa);
    let brute_cut = brute_force(&d, m, b, true, &kappa);
    let brute_uncut = brute_force(&d, m, b, false, &kappa);
    assert!(
        (cut.value - brute_cut).abs() < 1e-12,
        "{cut:?} vs {brute_cut}"
    );
    assert!((en - brute_cut).abs() < 1e-12);
    // By hand: cut 0.31 + 0.24·0.29 + 0.22·0.32·0.27 = 0.398608; the uncut sum adds
    // (q0 q2 q1 q2 q1) and (q0 q2 q1 q0 q1): 0.27·0.32·0.27 + 0.27·0.22·0.27 = 0.039366.
    let (lo_cut, lo_uncut) = (
        satisfaction_lower_bound(cut.value),
        satisfaction_lower_bound(brute_uncut),
    );
    assert!((lo_cut - 0.601392).abs() < 1e-9, "cut lower bound {lo_cut}");
    assert!(
        (lo_uncut - 0.562026).abs() < 1e-9,
        "uncut lower bound {lo_uncut}"
    );
    assert!(lo_cut > lo_uncut);
}

fn random_dfa(n: usize, k: usize, seed: &[usize], acc: &[bool], absorbing: bool) -> Dfa {
    let mut t = Vec::new();
    for q in 0..n {
        let fin = acc[q % acc.len()];
        for a in 0..k {
            let to = if absorbing && fin {
                q
            } else {
                seed[(q * k + a) % seed.len()] % n
            };
            t.push((q, a, to));
        }
    }
    Dfa::from_transitions(
        (0..n).map(|i| format!("q{i}")).collect(),
        (0..k).map(|i| format!("p{i}")).collect(),
        0,
        (0..n).map(|q| acc[q % acc.len()]).collect(),
        &t,
    )
    .expect("complete and deterministic")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    #[test]
    fn cut_sum_is_the_brute_force_cut_sum_and_at_most_the_uncut_one(
        n in 2usize..6,
        k in 1usize..4,
        seed in prop::collection::vec(0usize..100, 30),
        acc in prop::collection::vec(any::<bool>(), 1..6),
        absorbing in any::<bool>(),
        weights in prop::collection::vec(0.0f64..1.0, 8),
        m in 0usize..7,
    ) {
        let c = complement(&random_dfa(n, k, &seed, &acc, absorbing));
        let kappa = |e: &Element| {
            let w = weights[(e.q * 7 + e.q1 * 3 + e.q2) % weights.len()];
            w * (1.0 - 0.5f64.powi(e.horizon as i32 + 1))
        };
        for p in 0..k {
            let sp = sum_product(&c, m, p, &kappa);
            prop_assert!(sp.exact);
            let cut = brute_force(&c, m, p, true, &kappa);
            let uncut = brute_force(&c, m, p, false, &kappa);
            prop_assert!((sp.value - cut).abs() <= 1e-9 * cut.max(1.0), "p {}: {:?} vs {}", p, sp, cut);
            prop_assert!(cut <= uncut + 1e-12);
            let all_absorbing = (0..c.len()).all(|q| !c.accepting[q] || c.successors(q).is_empty());
            if all_absorbing {
                prop_assert!((cut - uncut).abs() <= 1e-12 * uncut.max(1.0));
            }
            // Every element of a cut run is found without enumeration.
            let found = reachable_elements(&c, m, &[p]);
            let runs = accepting_runs(&c, m, 100_000).expect("small");
            for r in runs_from_label(&c, &runs, p) {
                for e in smallgain_spec::elements_of_run(&c, &r, m) {
                    prop_assert!(found.binary_search(&e).is_ok(), "{:?} missing", e);
                }
            }
        }
    }
}
