use super::super::brute::{self, close, graph};
use super::*;
use proptest::prelude::*;

#[test]
fn ring_of_identical_subsystems() {
    let n = 8;
    let mut edges = Vec::new();
    for i in 0..n {
        edges.push((i, (i + n - 1) % n, 0.998));
        edges.push((i, (i + 1) % n, 0.998));
    }
    let g = graph(n, vec![0.99; n], edges);
    let m = max_cycle_mean(&g).unwrap().unwrap();
    assert!(close(m.value, 0.998, 1e-12), "{}", m.value);
    assert!(close(
        brute::cycle_mean(&g, &m.critical_cycle).unwrap(),
        0.998,
        1e-12
    ));
}

#[test]
fn self_loop_dominates() {
    let g = graph(2, vec![0.5, 0.97], vec![(0, 1, 0.9), (1, 0, 0.9)]);
    let m = max_cycle_mean(&g).unwrap().unwrap();
    assert_eq!(m.critical_cycle, vec![1]);
    assert!(close(m.value, 0.97, 1e-15));
}

#[test]
fn cycle_direction_follows_the_paper() {
    // κ_01 κ_12 κ_20 on 0 → 1 → 2 → 0 (receiver → sender).
    let g = graph(3, vec![0.0; 3], vec![(0, 1, 2.0), (1, 2, 0.5), (2, 0, 8.0)]);
    let m = max_cycle_mean(&g).unwrap().unwrap();
    assert!(close(m.value, 2.0, 1e-14));
    let c = &m.critical_cycle;
    let start = c.iter().position(|&v| v == 0).unwrap();
    let rotated: Vec<usize> = (0..3).map(|k| c[(start + k) % 3]).collect();
    assert_eq!(rotated, vec![0, 1, 2]);
}

#[test]
fn acyclic_and_zero_gains() {
    let chain = graph(4, vec![0.0; 4], vec![(0, 1, 5.0), (1, 2, 7.0), (2, 3, 1e9)]);
    assert_eq!(max_cycle_mean(&chain).unwrap(), None);
    let zero = graph(2, vec![0.0; 2], vec![(0, 1, 5.0), (1, 0, 0.0)]);
    assert_eq!(max_cycle_mean(&zero).unwrap(), None);
    assert_eq!(max_cycle_mean(&graph(0, vec![], vec![])).unwrap(), None);
}

#[test]
fn infinite_gain_on_a_cycle() {
    let g = graph(
        4,
        vec![0.1; 4],
        vec![(0, 1, f64::INFINITY), (1, 2, 0.1), (2, 0, 0.1), (3, 0, 0.1)],
    );
    let m = max_cycle_mean(&g).unwrap().unwrap();
    assert_eq!(m.value, f64::INFINITY);
    assert_eq!(m.critical_cycle, vec![0, 1, 2]);
    let g = graph(2, vec![f64::INFINITY, 0.0], vec![]);
    assert_eq!(max_cycle_mean(&g).unwrap().unwrap().critical_cycle, vec![0]);
    // Off every cycle, an infinite gain does not matter here.
    let g = graph(2, vec![0.5, 0.25], vec![(0, 1, f64::INFINITY)]);
    assert_eq!(max_cycle_mean(&g).unwrap().unwrap().value, 0.5);
}

#[test]
fn malformed_graphs_are_errors() {
    assert!(max_cycle_mean(&graph(2, vec![0.5], vec![])).is_err());
    assert!(max_cycle_mean(&graph(2, vec![0.5; 2], vec![(5, 0, 1.0)])).is_err());
    assert!(max_cycle_mean(&graph(2, vec![-0.5, 0.5], vec![])).is_err());
    assert!(max_cycle_mean(&graph(2, vec![0.5; 2], vec![(0, 1, f64::NAN)])).is_err());
}

#[test]
fn tarjan_order_is_reverse_topological() {
    // 0 ⇄ 1 → 2 ⇄ 3, 4 → 0.
    let g = graph(
        5,
        vec![0.0; 5],
        vec![
            (0, 1, 1.0),
            (1, 0, 1.0),
            (1, 2, 1.0),
            (2, 3, 1.0),
            (3, 2, 1.0),
            (4, 0, 1.0),
        ],
    );
    let an = Analysis::new(&g, Solver::Auto).unwrap();
    assert_eq!(an.comps.len(), 3);
    for t in 0..5 {
        for a in an.arcs.out(t) {
            assert!(an.comp_of[an.arcs.head[a]] <= an.comp_of[t]);
        }
    }
}

#[test]
fn large_instances_use_howard() {
    // Heterogeneous ring, n = 10 000, no fallback to Karp.
    let n = 10_000;
    let mut edges = Vec::new();
    for i in 0..n {
        let f = |s: usize| 0.5 + 0.5 * ((s * 7919) % 1009) as f64 / 1009.0;
        edges.push((i, (i + n - 1) % n, f(i)));
        edges.push((i, (i + 1) % n, f(i + n)));
    }
    let g = graph(n, vec![0.9; n], edges);
    let an = Analysis::new(&g, Solver::Auto).unwrap();
    assert_eq!(an.fallbacks, 0);
    let m = an.max_cycle_mean().unwrap();
    let c = &m.critical_cycle;
    let mut w: std::collections::HashMap<(usize, usize), f64> =
        g.edges.iter().map(|e| ((e.0, e.1), e.2)).collect();
    for (i, &k) in g.self_gain.iter().enumerate() {
        w.insert((i, i), k);
    }
    let mut log = 0.0;
    for (k, &a) in c.iter().enumerate() {
        let b = c[(k + 1) % c.len()];
        log += w[&(a, b)].ln();
    }
    assert!(close((log / c.len() as f64).exp(), m.value, 1e-12));
    // The certificate bounds every other cycle, e.g. all self loops.
    assert!(m.value >= 0.9);
}

#[test]
fn ties_do_not_defeat_howard() {
    // Complete graph, identical gains: cycles of every length share the mean exactly.
    let n = 100;
    let mut edges = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if i != j {
                edges.push((i, j, 0.3));
            }
        }
    }
    let g = graph(n, vec![0.3; n], edges);
    let an = Analysis::new(&g, Solver::Auto).unwrap();
    assert_eq!(an.fallbacks, 0);
    assert!(close(an.max_cycle_mean().unwrap().value, 0.3, 1e-14));
    // Grid 100×100 of identical gains, and one with a single heavier 2-cycle far away.
    let (rows, cols) = (100, 100);
    let mut edges = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let i = r * cols + c;
            if c + 1 < cols {
                edges.push((i, i + 1, 0.7));
                edges.push((i + 1, i, 0.7));
            }
            if r + 1 < rows {
                edges.push((i, i + cols, 0.7));
                edges.push((i + cols, i, 0.7));
            }
        }
    }
    let mut g = graph(rows * cols, vec![0.7; rows * cols], edges);
    let an = Analysis::new(&g, Solver::Auto).unwrap();
    assert_eq!(an.fallbacks, 0);
    assert!(close(an.max_cycle_mean().unwrap().value, 0.7, 1e-14));
    let last = rows * cols - 1;
    for e in g.edges.iter_mut() {
        if (e.0 == last && e.1 == last - 1) || (e.0 == last - 1 && e.1 == last) {
            e.2 = 0.8;
        }
    }
    let an = Analysis::new(&g, Solver::Auto).unwrap();
    assert_eq!(an.fallbacks, 0);
    let m = an.max_cycle_mean().unwrap();
    assert!(close(m.value, 0.8, 1e-14));
    let mut c = m.critical_cycle;
    c.sort_unstable();
    assert_eq!(c, vec![last - 1, last]);
}

#[test]
fn karp_on_a_large_ring_agrees_with_howard() {
    let n = 400;
    let mut edges = Vec::new();
    for i in 0..n {
        let f = |s: usize| 0.3 + ((s * 7919) % 1009) as f64 / 1009.0;
        edges.push((i, (i + n - 1) % n, f(i)));
        edges.push((i, (i + 1) % n, f(i + n)));
    }
    let g = graph(n, vec![0.9; n], edges);
    let h = Analysis::new(&g, Solver::Auto).unwrap();
    let k = Analysis::new(&g, Solver::Karp).unwrap();
    let (hb, kb) = (h.best.unwrap(), k.best.unwrap());
    assert!((hb.0 - kb.0).abs() <= 1e-12, "{} vs {}", hb.0, kb.0);
}

fn random_graph() -> impl Strategy<Value = GainGraph> {
    (1usize..=6).prop_flat_map(|n| {
        let w = prop_oneof![
            3 => Just(0.0),
            6 => (-3.0f64..1.6).prop_map(f64::exp),
        ];
        (
            proptest::collection::vec(w.clone(), n),
            proptest::collection::vec(w, n * n),
        )
            .prop_map(move |(self_gain, e)| {
                let edges = e
                    .into_iter()
                    .enumerate()
                    .filter(|(k, _)| k / n != k % n)
                    .map(|(k, x)| (k / n, k % n, x))
                    .collect();
                GainGraph {
                    n,
                    self_gain,
                    edges,
                }
            })
    })
}

/// Sparse random graphs with up to 80 nodes (several components, long cycles).
fn medium_graph() -> impl Strategy<Value = GainGraph> {
    (2usize..=80).prop_flat_map(|n| {
        let edge = (0..n, 0..n, -2.0f64..1.0).prop_map(|(i, j, l)| (i, j, l.exp()));
        (
            proptest::collection::vec(prop_oneof![Just(0.0), (-3.0f64..0.0).prop_map(f64::exp)], n),
            proptest::collection::vec(edge, n..3 * n),
        )
            .prop_map(move |(self_gain, edges)| GainGraph {
                n,
                self_gain,
                edges: edges.into_iter().filter(|e| e.0 != e.1).collect(),
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Howard (no fallback) against Karp where brute force is out of reach.
    #[test]
    fn howard_matches_karp(g in medium_graph()) {
        let h = Analysis::new(&g, Solver::Auto).unwrap();
        let k = Analysis::new(&g, Solver::Karp).unwrap();
        prop_assert_eq!(h.fallbacks, 0);
        match (h.max_cycle_mean(), k.max_cycle_mean()) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                prop_assert!(close(a.value, b.value, 1e-12), "{} vs {}", a.value, b.value);
                for m in [&a, &b] {
                    let c = &m.critical_cycle;
                    let mut log = 0.0;
                    for (t, &u) in c.iter().enumerate() {
                        log += g.gain(u, c[(t + 1) % c.len()]).ln();
                    }
                    prop_assert!(close((log / c.len() as f64).exp(), m.value, 1e-12));
                    let mut s = c.clone();
                    s.sort_unstable();
                    s.dedup();
                    prop_assert_eq!(s.len(), c.len());
                }
            }
            (a, b) => prop_assert!(false, "{a:?} vs {b:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Both solvers against brute force, value and cycle; potentials are certificates.
    #[test]
    fn solvers_match_brute_force(g in random_graph()) {
        let b = brute::max_mean(&g);
        for solver in [Solver::Auto, Solver::Karp] {
            let an = Analysis::new(&g, solver).unwrap();
            prop_assert_eq!(an.fallbacks, 0);
            match (b, an.max_cycle_mean()) {
                (None, None) => {}
                (Some(b), Some(m)) => {
                    prop_assert!(close(b, m.value, 1e-12), "{solver:?}: brute {b}, got {}", m.value);
                    let c = brute::cycle_mean(&g, &m.critical_cycle);
                    prop_assert!(close(c.unwrap_or(0.0), b, 1e-12), "{:?}", m.critical_cycle);
                }
                (b, m) => prop_assert!(false, "{solver:?}: brute {b:?}, got {m:?}"),
            }
            // λ_C + x_i ≥ w_ij + x_j inside components.
            for t in 0..g.n {
                for a in an.arcs.out(t) {
                    let h = an.arcs.head[a];
                    if an.comp_of[h] == an.comp_of[t] {
                        let lam = an.best.as_ref().unwrap().0;
                        prop_assert!(an.arcs.logw[a] + an.potential[h] - an.potential[t] <= lam + 1e-12);
                    }
                }
            }
        }
    }
}
