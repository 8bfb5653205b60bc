//! Property tests: the dynamic programme of Theorem 5.6 equals the enumeration on random
//! DFAs; complementing twice is the identity; minimisation keeps the language.

use proptest::prelude::*;
use smallgain_spec::{
    accepting_runs, complement, reachability_elements, reachable_elements, runs_from_label,
    sum_product_dp, sum_product_enumerated, Dfa, Element,
};

fn random_dfa(n: usize, k: usize, seed: &[usize], acc: &[bool]) -> Dfa {
    let mut t = Vec::new();
    for q in 0..n {
        for a in 0..k {
            t.push((q, a, seed[(q * k + a) % seed.len()] % n));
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
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn dp_bound_equals_enumeration(
        n in 2usize..7,
        k in 1usize..4,
        seed in prop::collection::vec(0usize..100, 30),
        acc in prop::collection::vec(any::<bool>(), 1..7),
        weights in prop::collection::vec(0.0f64..1.0, 8),
        m in 0usize..7,
    ) {
        let d = random_dfa(n, k, &seed, &acc);
        let c = complement(&d);
        let kappa = |e: &Element| {
            let w = weights[(e.q * 7 + e.q1 * 3 + e.q2) % weights.len()];
            w * (1.0 - 0.5f64.powi(e.horizon as i32 + 1))
        };
        let runs = accepting_runs(&c, m, 200_000).expect("small");
        for p in 0..k {
            let rp = runs_from_label(&c, &runs, p);
            let en = sum_product_enumerated(&c, &rp, m, &kappa);
            let dp = sum_product_dp(&c, m, p, &kappa);
            prop_assert!((en - dp).abs() <= 1e-9 * en.abs().max(1.0), "p {}: {} vs {}", p, en, dp);
            // The elements found without enumeration are those of the enumerated runs.
            prop_assert_eq!(reachable_elements(&c, m, &[p]), reachability_elements(&c, &rp, m));
        }
    }

    #[test]
    fn complement_twice_is_identity(
        n in 1usize..8,
        k in 1usize..4,
        seed in prop::collection::vec(0usize..100, 30),
        acc in prop::collection::vec(any::<bool>(), 1..8),
    ) {
        let d = random_dfa(n, k, &seed, &acc);
        prop_assert_eq!(complement(&complement(&d)), d.clone());
        let c = complement(&d);
        let m = d.minimize();
        prop_assert!(d.agree_up_to(&m, 7).is_ok());
        for w in [vec![], vec![0], vec![0, 0], vec![k - 1, 0]] {
            prop_assert_ne!(d.accepts(&w), c.accepts(&w));
        }
    }
}
