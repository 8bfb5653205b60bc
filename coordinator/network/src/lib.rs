//! The network level of the paper's Section 4: who feeds whom ([`topology`]), the gains
//! `κ_ij` between subsystems ([`gain_graph`]), the small-gain cycle condition (4.1) for linear
//! gains ([`max_cycle_mean`](mod@max_cycle_mean)) and the scalings `ϱ_i` of (4.2)
//! ([`scaling`](mod@scaling)).
//!
//! Everything here is for *linear* gains `κ_ij(s) = g_ij·s`. Then the cycle condition
//! `κ_{i1 i2}∘…∘κ_{ir i1} < I_d` reads `g_{i1 i2}·…·g_{ir i1} < 1` for every cycle, which
//! holds iff the maximum cycle *geometric* mean `λ` of the gain graph is below 1, and then
//! linear scalings `ϱ_i(s) = r_i·s` with `max_{i,j} g_ij·r_j/r_i < 1` exist (in fact with
//! the maximum equal to `λ`).
//!
//! No function here panics on any input; everything that can go wrong is a [`NetworkError`].

#![warn(missing_docs)]
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod gain_graph;
pub mod max_cycle_mean;
pub mod scaling;

pub use gain_graph::{GainGraph, SubsystemGains};
pub use max_cycle_mean::{max_cycle_mean, MaxCycleMean};
pub use scaling::{scaling, scaling_with_target, small_gain, Scaling, SmallGain};
pub use smallgain_model::topology::{self, edges, in_degree, in_neighbours, TopologyError};

/// Everything that can go wrong at the network level.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// An edge or in-neighbour names a subsystem that does not exist, a subsystem is connected
    /// to itself, or a grid does not have the subsystem count.
    #[error(transparent)]
    Topology(#[from] TopologyError),
    /// Two per-subsystem lists of different lengths.
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        /// Which list.
        what: &'static str,
        /// Expected length (the number of subsystems).
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A gain parameter (`κ_i`, `ρ_i`, `α_i`) that is negative, NaN or infinite.
    #[error("subsystem {node}: {name} = {value} is not a finite non-negative number")]
    InvalidParameter {
        /// The subsystem.
        node: usize,
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A gain-graph weight that is negative or NaN (`+∞` is allowed).
    #[error("gain κ_{receiver},{sender} = {value} is negative or NaN")]
    InvalidGain {
        /// Receiving subsystem `i`.
        receiver: usize,
        /// Sending subsystem `j`.
        sender: usize,
        /// The weight.
        value: f64,
    },
    /// The small-gain cycle condition (4.1) fails: some cycle's gain product is `≥ 1`.
    #[error(
        "small-gain condition fails: cycle {critical_cycle:?} has geometric-mean gain \
         {geometric_mean} ≥ 1"
    )]
    CycleConditionFails {
        /// Geometric mean of the gains along the critical cycle (the maximum over all cycles;
        /// `+∞` if an infinite gain lies on a cycle).
        geometric_mean: f64,
        /// The critical cycle `[i1, …, ir]`: the product `κ_{i1 i2}·…·κ_{ir i1}` is the worst.
        critical_cycle: Vec<usize>,
    },
    /// An infinite gain `κ_ij` that lies on no cycle: the cycle condition may hold, but no
    /// finite scaling can absorb it.
    #[error("gain κ_{receiver},{sender} is infinite (α_{sender} = 0?): no scaling exists")]
    UnboundedGain {
        /// Receiving subsystem `i`.
        receiver: usize,
        /// Sending subsystem `j`.
        sender: usize,
    },
    /// A requested scaling target outside `(0, 1)` or below the maximum cycle mean.
    #[error("scaling target {target} must lie in [max cycle mean {max_cycle_mean}, 1) and be > 0")]
    InvalidTarget {
        /// The requested target.
        target: f64,
        /// The maximum cycle mean (0 if the graph has no cycle of positive gain).
        max_cycle_mean: f64,
    },
    /// The scalings would span more than `f64` can represent (`r_i` would underflow).
    #[error(
        "scaling of subsystem {node} would be e^{log_ratio} times the largest: out of f64 \
         range (try a target closer to 1)"
    )]
    ScalingOutOfRange {
        /// The subsystem whose scaling underflows.
        node: usize,
        /// `ln(r_node / max_i r_i)`.
        log_ratio: f64,
    },
    /// Rounding: the cycle condition holds, but so narrowly that the computed scaling does not
    /// achieve `max κ_ij r_j / r_i < 1` in floating point.
    #[error(
        "scaling achieves max κ_ij r_j / r_i = {scaled_max}, not < 1 (cycle condition too \
         tight for f64)"
    )]
    ScalingNotAchieved {
        /// The achieved maximum.
        scaled_max: f64,
    },
}

#[cfg(test)]
pub(crate) mod brute {
    //! Brute-force reference: all simple cycles of a small gain graph.

    use super::GainGraph;

    /// Dense weight matrix `w[i][j] = κ_ij` (max over duplicates, self gains on the diagonal).
    pub fn dense(g: &GainGraph) -> Vec<Vec<f64>> {
        let mut w = vec![vec![0.0f64; g.n]; g.n];
        for (i, &k) in g.self_gain.iter().enumerate() {
            w[i][i] = w[i][i].max(k);
        }
        for &(i, j, k) in &g.edges {
            w[i][j] = w[i][j].max(k);
        }
        w
    }

    /// Every simple cycle with positive gains (each once, starting at its smallest node), with
    /// its geometric mean.
    pub fn cycles(g: &GainGraph) -> Vec<(Vec<usize>, f64)> {
        let w = dense(g);
        let n = g.n;
        let mut out = Vec::new();
        for s in 0..n {
            // DFS over nodes > s.
            let mut path = vec![s];
            let mut used = vec![false; n];
            used[s] = true;
            fn rec(
                w: &[Vec<f64>],
                s: usize,
                path: &mut Vec<usize>,
                used: &mut Vec<bool>,
                out: &mut Vec<(Vec<usize>, f64)>,
            ) {
                let v = *path.last().unwrap();
                for u in 0..w.len() {
                    if w[v][u] <= 0.0 {
                        continue;
                    }
                    if u == s {
                        let prod: f64 = path
                            .iter()
                            .enumerate()
                            .map(|(k, &a)| w[a][path[(k + 1) % path.len()]].ln())
                            .sum();
                        out.push((path.clone(), (prod / path.len() as f64).exp()));
                    } else if u > s && !used[u] {
                        used[u] = true;
                        path.push(u);
                        rec(w, s, path, used, out);
                        path.pop();
                        used[u] = false;
                    }
                }
            }
            rec(&w, s, &mut path, &mut used, &mut out);
        }
        out
    }

    /// `a ≈ b` to relative tolerance `rel`.
    pub fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    /// A gain graph from its parts.
    pub fn graph(n: usize, self_gain: Vec<f64>, edges: Vec<(usize, usize, f64)>) -> GainGraph {
        GainGraph {
            n,
            self_gain,
            edges,
        }
    }

    /// The maximum geometric cycle mean, `None` without cycles.
    pub fn max_mean(g: &GainGraph) -> Option<f64> {
        cycles(g).into_iter().map(|c| c.1).reduce(f64::max)
    }

    /// Geometric mean of the gains along `cycle` (as `κ_{c0 c1}·…·κ_{c_{r-1} c0}`), or `None`
    /// if some step is not a positive-gain edge.
    pub fn cycle_mean(g: &GainGraph, cycle: &[usize]) -> Option<f64> {
        let w = dense(g);
        if cycle.is_empty() {
            return None;
        }
        let mut s = 0.0;
        for (k, &a) in cycle.iter().enumerate() {
            let b = cycle[(k + 1) % cycle.len()];
            if a >= g.n || b >= g.n || w[a][b] <= 0.0 {
                return None;
            }
            s += w[a][b].ln();
        }
        Some((s / cycle.len() as f64).exp())
    }
}

#[cfg(test)]
mod tests {
    use super::brute::close;
    use super::*;
    use proptest::prelude::*;
    use smallgain_model::{Network, Topology};

    /// Random gain graphs with `n ≤ 6`: each ordered pair present with some probability, weights
    /// log-uniform in `[0.05, 5]`, some zero; self gains likewise.
    fn graph() -> impl Strategy<Value = GainGraph> {
        (1usize..=6).prop_flat_map(|n| {
            let w = prop_oneof![
                3 => Just(None),
                1 => Just(Some(0.0)),
                6 => (-3.0f64..1.6).prop_map(|l| Some(l.exp())),
            ];
            (
                proptest::collection::vec(w.clone(), n),
                proptest::collection::vec(w, n * n),
            )
                .prop_map(move |(s, e)| {
                    let self_gain = s.into_iter().map(|x| x.unwrap_or(0.0)).collect();
                    let mut edges = Vec::new();
                    for (k, x) in e.into_iter().enumerate() {
                        let (i, j) = (k / n, k % n);
                        if let (Some(x), true) = (x, i != j) {
                            edges.push((i, j, x));
                        }
                    }
                    GainGraph {
                        n,
                        self_gain,
                        edges,
                    }
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        #[test]
        fn max_cycle_mean_matches_brute_force(g in graph()) {
            let got = max_cycle_mean(&g).unwrap();
            match (brute::max_mean(&g), got) {
                (None, None) => {}
                (Some(b), Some(m)) => {
                    prop_assert!(close(b, m.value, 1e-9), "brute {b}, got {}", m.value);
                    let c = brute::cycle_mean(&g, &m.critical_cycle);
                    prop_assert!(c.is_some(), "{:?} is not a cycle", m.critical_cycle);
                    prop_assert!(close(c.unwrap(), m.value, 1e-9));
                    let mut s = m.critical_cycle.clone();
                    s.sort_unstable();
                    s.dedup();
                    prop_assert_eq!(s.len(), m.critical_cycle.len(), "not simple");
                }
                (b, m) => prop_assert!(false, "brute {b:?}, got {m:?}"),
            }
        }

        #[test]
        fn scaling_achieves_the_cycle_mean(g in graph()) {
            let lambda = brute::max_mean(&g);
            match (lambda, small_gain(&g)) {
                (Some(l), Ok(sg)) => {
                    prop_assert!(l < 1.0);
                    let s = &sg.scaling;
                    prop_assert!(s.r.iter().all(|&r| r > 0.0 && r <= 1.0));
                    prop_assert!(s.r.contains(&1.0));
                    let w = brute::dense(&g);
                    let mut m = 0.0f64;
                    for (row, ri) in w.iter().zip(&s.r) {
                        for (wij, rj) in row.iter().zip(&s.r) {
                            m = m.max(wij * rj / ri);
                        }
                    }
                    prop_assert!(m < 1.0);
                    prop_assert!(close(m, s.scaled_max, 1e-12));
                    // No scaling can beat λ, and ours achieves it.
                    prop_assert!(close(m, l, 1e-9), "scaled {m}, λ {l}");
                }
                (Some(l), Err(NetworkError::CycleConditionFails { geometric_mean, critical_cycle })) => {
                    prop_assert!(l >= 1.0 - 1e-12, "λ = {l} but failed");
                    prop_assert!(close(geometric_mean, l, 1e-9));
                    prop_assert!(close(brute::cycle_mean(&g, &critical_cycle).unwrap(), l, 1e-9));
                }
                (None, Ok(sg)) => {
                    prop_assert!(sg.max_cycle_mean.is_none());
                    prop_assert!(sg.scaling.scaled_max <= 0.5 * (1.0 + 1e-12));
                }
                (l, r) => prop_assert!(false, "λ {l:?}, got {r:?}"),
            }
        }

        #[test]
        fn scaling_meets_any_target_above_the_cycle_mean(g in graph(), t in 0.0f64..1.0) {
            let l = brute::max_mean(&g).unwrap_or(0.0);
            prop_assume!(l < 0.999);
            let target = l + t * (0.999 - l);
            prop_assume!(target > 0.0);
            let s = scaling_with_target(&g, target).unwrap();
            prop_assert!(s.scaled_max <= target * (1.0 + 1e-9), "{} > {target}", s.scaled_max);
            prop_assert!(s.scaled_max < 1.0);
        }
    }

    #[test]
    fn ring_of_identical_rooms() {
        let net = Network {
            count: 10,
            topology: Topology::Ring,
        };
        let gains = vec![
            SubsystemGains {
                kappa: 0.99,
                rho: 0.998,
                alpha: 1.0
            };
            10
        ];
        let g = GainGraph::from_network(&net, &gains).unwrap();
        let sg = small_gain(&g).unwrap();
        let m = sg.max_cycle_mean.unwrap();
        assert!(close(m.value, 0.998, 1e-12), "{}", m.value);
        assert!(close(sg.scaling.scaled_max, 0.998, 1e-12));
        assert!(sg.scaling.r.iter().all(|&r| close(r, 1.0, 1e-12)));
    }

    #[test]
    fn failing_ring_names_its_cycle() {
        let net = Network {
            count: 5,
            topology: Topology::Ring,
        };
        let mut gains = vec![
            SubsystemGains {
                kappa: 0.5,
                rho: 0.5,
                alpha: 1.0
            };
            5
        ];
        // 2 ↔ 3 has product (1.2/1)·(1.0/1) = 1.2.
        gains[2].rho = 1.2;
        gains[3].rho = 1.0;
        let g = GainGraph::from_network(&net, &gains).unwrap();
        match small_gain(&g) {
            Err(NetworkError::CycleConditionFails {
                geometric_mean,
                critical_cycle,
            }) => {
                assert!(close(geometric_mean, 1.2f64.sqrt(), 1e-12));
                let mut c = critical_cycle.clone();
                c.sort_unstable();
                assert_eq!(c, vec![2, 3]);
            }
            r => panic!("{r:?}"),
        }
    }

    #[test]
    fn performance_sanity() {
        let ring = Network {
            count: 10_000,
            topology: Topology::Ring,
        };
        let gains: Vec<SubsystemGains> = (0..10_000)
            .map(|i| SubsystemGains {
                kappa: 0.9 + 0.09 * ((i * 7919) % 101) as f64 / 101.0,
                rho: 0.3 + 0.3 * ((i * 104_729) % 97) as f64 / 97.0,
                alpha: 0.7 + 0.3 * ((i * 31) % 89) as f64 / 89.0,
            })
            .collect();
        let g = GainGraph::from_network(&ring, &gains).unwrap();
        assert!(small_gain(&g).unwrap().scaling.scaled_max < 1.0);
        // Heavier couplings: some cycles fail.
        let heavy: Vec<SubsystemGains> = gains
            .iter()
            .enumerate()
            .map(|(i, g)| SubsystemGains {
                rho: g.rho * (1.0 + ((i * 13) % 7) as f64 / 4.0),
                ..*g
            })
            .collect();
        let g = GainGraph::from_network(&ring, &heavy).unwrap();
        let _ = small_gain(&g);

        let uniform = vec![
            SubsystemGains {
                kappa: 0.99,
                rho: 0.998,
                alpha: 1.0
            };
            10_000
        ];
        let g = GainGraph::from_network(&ring, &uniform).unwrap();
        assert!(small_gain(&g).is_ok());

        let grid = Network {
            count: 10_000,
            topology: Topology::Grid2d {
                rows: 100,
                cols: 100,
            },
        };
        let g = GainGraph::from_network(&grid, &gains).unwrap();
        let _ = small_gain(&g);

        let complete = Network {
            count: 100,
            topology: Topology::Complete,
        };
        let g = GainGraph::from_network(&complete, &gains[..100]).unwrap();
        let _ = small_gain(&g);
    }
}
