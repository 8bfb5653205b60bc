//! `cargo bench -p smallgain-network --bench network`: the small-gain cycle condition and
//! scalings (Howard policy iteration per SCC) on large gain graphs.
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use smallgain_model::{Network, Topology};
use smallgain_network::{small_gain, GainGraph, SubsystemGains};

/// Heterogeneous gains that satisfy the cycle condition on a ring.
fn gains(n: usize) -> Vec<SubsystemGains> {
    (0..n)
        .map(|i| SubsystemGains {
            kappa: 0.9 + 0.09 * ((i * 7919) % 101) as f64 / 101.0,
            rho: 0.3 + 0.3 * ((i * 104_729) % 97) as f64 / 97.0,
            alpha: 0.7 + 0.3 * ((i * 31) % 89) as f64 / 89.0,
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("small_gain");
    g.sample_size(10);
    for (name, net) in [
        (
            "ring_1e6",
            Network {
                count: 1_000_000,
                topology: Topology::Ring,
            },
        ),
        (
            "complete_100",
            Network {
                count: 100,
                topology: Topology::Complete,
            },
        ),
    ] {
        let graph = GainGraph::from_network(&net, &gains(net.count)).expect("graph");
        g.bench_function(name, |b| {
            b.iter(|| small_gain(&graph).expect("condition holds"))
        });
    }
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
