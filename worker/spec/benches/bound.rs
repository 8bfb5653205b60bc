//! Theorem 5.6 by dynamic programming on a 50-state DFA with M = 100 (target ≤ 100 ms).
//! `cargo bench -p smallgain-spec --bench bound`
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use smallgain_spec::{complement, sum_product_dp, Dfa, Element};

/// A random complete DFA: 50 states, 8 letters (7 regions and `else`), each letter a
/// self-loop with probability 1/2 (so most states are in Q_z), 10 % accepting states of
/// `A^c`.
fn dfa(seed: u64) -> Dfa {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let (n, k) = (50, 8);
    let mut t = Vec::new();
    for q in 0..n {
        for a in 0..k {
            let to = if rng.gen_bool(0.5) {
                q
            } else {
                rng.gen_range(0..n)
            };
            t.push((q, a, to));
        }
    }
    Dfa::from_transitions(
        (0..n).map(|i| format!("q{i}")).collect(),
        (0..k).map(|i| format!("p{i}")).collect(),
        0,
        (0..n).map(|q| q % 10 != 3).collect(),
        &t,
    )
    .expect("complete")
}

fn bench(c: &mut Criterion) {
    let a = dfa(7);
    let ac = complement(&a);
    let kappa =
        |e: &Element| 0.05 + 0.001 * ((e.q + e.q1 + e.q2) % 7) as f64 + 1e-4 * e.horizon as f64;
    let p = (0..8)
        .find(|&p| ac.step(ac.initial, p) != ac.initial)
        .unwrap_or(0);
    c.bench_function("sum_product_dp 50 states, 8 letters, M = 100", |b| {
        b.iter(|| sum_product_dp(&ac, 100, p, &kappa))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
