//! The scalings `ϱ_i` of (4.2) for linear gains: `ϱ_i(s) = r_i·s` with
//! `max_{i,j} ϱ_i^{-1}∘κ_ij∘ϱ_j = max_{i,j} κ_ij·r_j/r_i < 1`.
//!
//! # Construction
//! In log coordinates `x_i = ln r_i` the requirement `κ_ij r_j / r_i ≤ μ` is
//! `x_i ≥ ln κ_ij − ln μ + x_j` on every arc `i → j`. Per strongly connected component `C`
//! (from [`max_cycle_mean`](mod@super::max_cycle_mean)) the max-plus eigenvector of Howard's
//! policy iteration satisfies this with `μ = λ_C`, the component's maximum cycle mean — the
//! least possible value, since any scaling leaves cycle products unchanged. Components are then
//! placed in reverse topological order (sinks first), each shifted by the smallest constant
//! that makes every arc leaving it satisfy the inequality with `μ = target`, and at least so
//! far that its largest `x_i` is 0 (so nothing is scaled down without need). Finally `r` is
//! normalised to `max_i r_i = 1`. All in `O(n + m)` after the cycle-mean analysis.
//!
//! With the default target `μ = λ` (the maximum cycle mean) the achieved
//! `scaled_max = max κ_ij r_j / r_i` equals `λ` up to rounding: the scaling is optimal, and the
//! interconnection's `κ(s) = scaled_max·s` in Theorem 4.2 is as small as it can be. A larger
//! target (see [`scaling_with_target`]) gives more slack on the arcs between components and
//! narrows the spread of the `r_i`.

use super::max_cycle_mean::{Analysis, MaxCycleMean, Solver};
use super::{GainGraph, NetworkError};
use serde::{Deserialize, Serialize};

/// Linear scalings `ϱ_i(s) = r_i·s` and what they achieve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// `r_i > 0` (normal `f64`), normalised so that `max_i r_i = 1`.
    pub r: Vec<f64>,
    /// `max_{i,j} κ_ij·r_j/r_i` over all edges and self gains, computed from `r` as returned
    /// (`0` for a graph without nonzero gains). Always `< 1`.
    pub scaled_max: f64,
}

/// The small-gain analysis of a gain graph: the cycle condition and the scalings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SmallGain {
    /// The maximum cycle mean (`None`: no cycle of positive gain), `< 1`.
    pub max_cycle_mean: Option<MaxCycleMean>,
    /// The optimal scaling, as from [`scaling`].
    pub scaling: Scaling,
}

/// Scalings with `max κ_ij r_j / r_i = λ` (the maximum cycle mean, up to rounding), or with
/// `≤ 1/2` if the graph has no cycle of positive gain.
///
/// # Errors
/// Those of [`GainGraph::validate`]; [`NetworkError::CycleConditionFails`] if `λ ≥ 1`, naming a
/// critical cycle; [`NetworkError::UnboundedGain`] for an infinite gain on no cycle;
/// [`NetworkError::ScalingOutOfRange`] if the `r_i` would span more than `f64` represents;
/// [`NetworkError::ScalingNotAchieved`] if rounding defeats a condition that holds by less than
/// about `1e-12`.
pub fn scaling(graph: &GainGraph) -> Result<Scaling, NetworkError> {
    scale(graph, &Analysis::new(graph, Solver::Auto)?, None)
}

/// Scalings with `max κ_ij r_j / r_i ≤ target` (up to rounding, relative `~1e-12`), for any
/// `target` in `[λ, 1)`, `target > 0`, where `λ` is the maximum cycle mean.
///
/// # Errors
/// As [`scaling`], and [`NetworkError::InvalidTarget`] for a target outside that range.
pub fn scaling_with_target(graph: &GainGraph, target: f64) -> Result<Scaling, NetworkError> {
    scale(graph, &Analysis::new(graph, Solver::Auto)?, Some(target))
}

/// The cycle condition (4.1) and the optimal scalings (4.2) of `graph` in one pass.
///
/// # Errors
/// As [`scaling`].
pub fn small_gain(graph: &GainGraph) -> Result<SmallGain, NetworkError> {
    let an = Analysis::new(graph, Solver::Auto)?;
    let scaling = scale(graph, &an, None)?;
    Ok(SmallGain {
        max_cycle_mean: an.max_cycle_mean(),
        scaling,
    })
}

fn scale(g: &GainGraph, an: &Analysis, target: Option<f64>) -> Result<Scaling, NetworkError> {
    let mcm = an.max_cycle_mean();
    if let Some(m) = &mcm {
        if m.value.is_nan() || m.value >= 1.0 {
            return Err(NetworkError::CycleConditionFails {
                geometric_mean: m.value,
                critical_cycle: m.critical_cycle.clone(),
            });
        }
    }
    let arcs = &an.arcs;
    for t in 0..g.n {
        for a in arcs.out(t) {
            if arcs.logw[a] == f64::INFINITY {
                return Err(NetworkError::UnboundedGain {
                    receiver: t,
                    sender: arcs.head[a],
                });
            }
        }
    }
    let lambda = mcm.as_ref().map(|m| m.value);
    let target = match target {
        None => lambda.unwrap_or(0.5),
        Some(t) => {
            if !(t > 0.0 && t < 1.0 && lambda.is_none_or(|l| t >= l)) {
                return Err(NetworkError::InvalidTarget {
                    target: t,
                    max_cycle_mean: lambda.unwrap_or(0.0),
                });
            }
            t
        }
    };
    let log_target = target.ln();
    let mut x = vec![0.0f64; g.n];
    for (c, nodes) in an.comps.iter().enumerate() {
        let top = nodes
            .iter()
            .map(|&i| an.potential[i])
            .fold(f64::NEG_INFINITY, f64::max);
        let mut shift = -top;
        for &i in nodes {
            for a in arcs.out(i) {
                let j = arcs.head[a];
                if an.comp_of[j] != c {
                    // `j`'s component comes earlier, so `x[j]` is final.
                    shift = shift.max(arcs.logw[a] - log_target + x[j] - an.potential[i]);
                }
            }
        }
        for &i in nodes {
            x[i] = an.potential[i] + shift;
        }
    }
    let top = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let floor = f64::MIN_POSITIVE.ln();
    let mut r = Vec::with_capacity(g.n);
    for (node, &xi) in x.iter().enumerate() {
        let log_ratio = xi - top;
        if log_ratio.is_nan() || log_ratio < floor {
            return Err(NetworkError::ScalingOutOfRange { node, log_ratio });
        }
        r.push(log_ratio.exp());
    }
    let mut scaled_max = g.self_gain.iter().copied().fold(0.0f64, f64::max);
    for &(i, j, k) in &g.edges {
        if k > 0.0 {
            scaled_max = scaled_max.max(k * r[j] / r[i]);
        }
    }
    if scaled_max.is_nan() || scaled_max >= 1.0 {
        return Err(NetworkError::ScalingNotAchieved { scaled_max });
    }
    Ok(Scaling { r, scaled_max })
}

#[cfg(test)]
mod tests {
    use super::super::brute::{close, graph};
    use super::*;

    fn achieved(g: &GainGraph, r: &[f64]) -> f64 {
        let s = g.self_gain.iter().copied().fold(0.0, f64::max);
        g.edges.iter().fold(s, |m, e| m.max(e.2 * r[e.1] / r[e.0]))
    }

    #[test]
    fn identical_ring_needs_no_scaling() {
        let n = 6;
        let mut edges = Vec::new();
        for i in 0..n {
            edges.push((i, (i + n - 1) % n, 0.998));
            edges.push((i, (i + 1) % n, 0.998));
        }
        let g = graph(n, vec![0.99; n], edges);
        let s = scaling(&g).unwrap();
        assert!(s.r.iter().all(|&r| close(r, 1.0, 1e-12)));
        assert!(close(s.scaled_max, 0.998, 1e-12));
    }

    #[test]
    fn asymmetric_pair_is_balanced() {
        // κ_01 = 4, κ_10 = 1/8: product 1/2, mean 1/√2; without scaling max is 4.
        let g = graph(2, vec![0.1, 0.2], vec![(0, 1, 4.0), (1, 0, 0.125)]);
        let s = scaling(&g).unwrap();
        let l = 0.5f64.sqrt();
        assert!(close(s.scaled_max, l, 1e-12), "{}", s.scaled_max);
        assert!(close(achieved(&g, &s.r), l, 1e-12));
        assert_eq!(s.r.iter().copied().fold(0.0, f64::max), 1.0);
    }

    #[test]
    fn failing_cycle_is_named() {
        let g = graph(
            3,
            vec![0.5; 3],
            vec![(0, 1, 2.0), (1, 0, 0.6), (1, 2, 0.1), (2, 1, 0.1)],
        );
        match scaling(&g) {
            Err(NetworkError::CycleConditionFails {
                geometric_mean,
                critical_cycle,
            }) => {
                assert!(close(geometric_mean, 1.2f64.sqrt(), 1e-12));
                let mut c = critical_cycle;
                c.sort_unstable();
                assert_eq!(c, vec![0, 1]);
            }
            r => panic!("{r:?}"),
        }
        // A self gain of exactly 1 fails too (strict inequality).
        assert!(matches!(
            scaling(&graph(1, vec![1.0], vec![])),
            Err(NetworkError::CycleConditionFails { .. })
        ));
    }

    #[test]
    fn acyclic_chain_passes_with_any_gains() {
        let g = graph(3, vec![0.0; 3], vec![(0, 1, 5.0), (1, 2, 7.0)]);
        let sg = small_gain(&g).unwrap();
        assert!(sg.max_cycle_mean.is_none());
        let s = sg.scaling;
        assert!(close(s.scaled_max, 0.5, 1e-12));
        assert!(close(s.r[0], 1.0, 0.0) && close(s.r[1], 0.1, 1e-12));
        assert!(close(s.r[2], 1.0 / 140.0, 1e-12));
        let s = scaling_with_target(&g, 1e-3).unwrap();
        assert!(close(s.scaled_max, 1e-3, 1e-12));
    }

    #[test]
    fn components_joined_by_large_gains() {
        // Two 2-cycles of mean 0.8 and 0.6, joined 0 → 2 with gain 50.
        let g = graph(
            4,
            vec![0.3; 4],
            vec![
                (0, 1, 0.8),
                (1, 0, 0.8),
                (2, 3, 0.9),
                (3, 2, 0.4),
                (0, 2, 50.0),
            ],
        );
        let s = scaling(&g).unwrap();
        assert!(close(s.scaled_max, 0.8, 1e-12));
        assert!(close(achieved(&g, &s.r), 0.8, 1e-12));
        let s = scaling_with_target(&g, 0.95).unwrap();
        assert!(s.scaled_max <= 0.95 * (1.0 + 1e-12));
        assert!(matches!(
            scaling_with_target(&g, 0.7),
            Err(NetworkError::InvalidTarget { .. })
        ));
        assert!(scaling_with_target(&g, 1.0).is_err());
        assert!(scaling_with_target(&g, f64::NAN).is_err());
    }

    #[test]
    fn infinite_gain_off_cycles_has_no_scaling() {
        let g = graph(2, vec![0.5, 0.5], vec![(0, 1, f64::INFINITY)]);
        assert_eq!(
            scaling(&g),
            Err(NetworkError::UnboundedGain {
                receiver: 0,
                sender: 1
            })
        );
        let g = graph(2, vec![0.5, 0.5], vec![(0, 1, f64::INFINITY), (1, 0, 1e-9)]);
        assert!(matches!(
            scaling(&g),
            Err(NetworkError::CycleConditionFails { geometric_mean, .. }) if geometric_mean == f64::INFINITY
        ));
    }

    #[test]
    fn range_overflow_is_an_error() {
        let n = 200;
        let edges = (0..n - 1).map(|i| (i, i + 1, 1e3)).collect();
        let g = graph(n, vec![0.5; n], edges);
        assert!(matches!(
            scaling(&g),
            Err(NetworkError::ScalingOutOfRange { .. })
        ));
    }

    #[test]
    fn empty_graph() {
        let s = scaling(&graph(0, vec![], vec![])).unwrap();
        assert!(s.r.is_empty());
        assert_eq!(s.scaled_max, 0.0);
    }
}
