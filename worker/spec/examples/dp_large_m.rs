//! Times Theorem 5.6's dynamic programme at a large horizon `M` on a 3-state `A^c` whose two
//! non-final states form a cycle (runs of every length up to `M + 1`), with a κ that depends
//! on the horizon; then the reachability elements with their horizons. `cargo run --release -p smallgain-spec --example dp_large_m -- 100000`
#![allow(unused_crate_dependencies)] // an example uses only some of the package's dependencies

use smallgain_spec::{reachable_elements, sum_product_dp, Dfa, Element};
use std::time::Instant;

fn main() {
    let m: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    // A^c: q0 -a-> q1 -a-> q0 (a cycle of non-final states), q0/q1 -b-> q2 (final),
    // q2 -a-> q0 (final, not absorbing), every other letter a self-loop.
    let d = Dfa::from_transitions(
        vec!["q0".into(), "q1".into(), "q2".into()],
        vec!["a".into(), "b".into(), "else".into()],
        0,
        vec![false, false, true],
        &[
            (0, 0, 1),
            (0, 1, 2),
            (0, 2, 0),
            (1, 0, 0),
            (1, 1, 2),
            (1, 2, 1),
            (2, 0, 0),
            (2, 1, 2),
            (2, 2, 2),
        ],
    )
    .expect("complete");
    let kappa = |e: &Element| {
        0.3 + 0.01 * (e.q + e.q2) as f64 + 0.5 * (e.horizon as f64 / (e.horizon as f64 + 10.0))
    };
    let t0 = Instant::now();
    let v = sum_product_dp(&d, m, 0, &kappa);
    println!(
        "M = {m}: sum = {v:.6e}, {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    let t0 = Instant::now();
    let els = reachable_elements(&d, m, &[0]);
    println!(
        "M = {m}: {} reachability elements, {:.3} s",
        els.len(),
        t0.elapsed().as_secs_f64()
    );
}
