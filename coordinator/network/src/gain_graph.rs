//! The gain graph of Assumption 1 for linear gains: node `i` carries its self gain `κ_ii = κ_i`,
//! and each interconnection `j → i` (i's internal input is j's output) carries
//! `κ_ij = ρ_i ∘ α_j^{-1}`, which for linear `ρ_i(s) = ρ_i·s`, `α_j(s) = α_j·s` is the factor
//! `ρ_i / α_j`.

use super::{topology, NetworkError, TopologyError};
use serde::{Deserialize, Serialize};
use smallgain_model::Network;
use std::collections::BTreeMap;

/// The linear gains of one subsystem's CSBC (Definition 3.1 in max form, all as factors of `s`):
/// `κ_i(s) = kappa·s`, `ρ_i(s) = rho·s`, `α_i(s) = alpha·s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SubsystemGains {
    /// `κ_i`: the decay of `B_i` along the dynamics (the paper requires `< 1`; larger values are
    /// accepted here and make the cycle condition fail).
    pub kappa: f64,
    /// `ρ_i`: the gain of the internal input `‖w_i‖²`.
    pub rho: f64,
    /// `α_i`: the lower bound `α_i(‖h_i(x_i)‖²) ≤ B_i(x_i)` relating output to certificate.
    pub alpha: f64,
}

impl From<(f64, f64, f64)> for SubsystemGains {
    /// `(κ_i, ρ_i, α_i)`.
    fn from((kappa, rho, alpha): (f64, f64, f64)) -> Self {
        SubsystemGains { kappa, rho, alpha }
    }
}

/// A weighted directed graph of linear gains `κ_ij(s) = g·s`.
///
/// The fields are public so that graphs can be written down directly; every algorithm
/// re-validates them ([`GainGraph::validate`]) and never panics on malformed ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GainGraph {
    /// Number of subsystems (nodes `0..n`).
    pub n: usize,
    /// `κ_i = κ_ii`, the self loop of node `i` (`0`: none).
    pub self_gain: Vec<f64>,
    /// `(i, j, κ_ij)`: subsystem `i` (receiver) depends on subsystem `j` (sender) with gain
    /// `κ_ij ≥ 0`; `+∞` is allowed (an unbounded gain), `0` means no dependence. An entry with
    /// `i = j` acts as an extra self loop. A path `i1 → i2 → … → ir → i1` along these pairs is
    /// the paper's composition `κ_{i1 i2} ∘ … ∘ κ_{ir i1}`.
    pub edges: Vec<(usize, usize, f64)>,
}

impl GainGraph {
    /// The gain graph of subsystems with linear gains `gains[i]`, connected by
    /// `in_neighbours[i]` (as from [`topology::in_neighbours`]): self gains `κ_i`, and for each
    /// `j` in `in_neighbours[i]` the edge `(i, j, ρ_i / α_j)`.
    ///
    /// Conventions: `ρ_i = 0` gives gain `0` (whatever `α_j`); `α_j = 0` with `ρ_i > 0` gives
    /// gain `+∞` (an output not bounded by the certificate: the cycle condition fails on any
    /// cycle through it, and no scaling exists). A quotient that overflows is `+∞` too.
    /// Repeated `(i, j)` pairs (a 2-node ring) become one edge with the largest weight.
    /// Edges are sorted by `(i, j)`.
    ///
    /// # Errors
    /// [`NetworkError::LengthMismatch`] if the two lists differ in length;
    /// [`NetworkError::InvalidParameter`] for a negative, NaN or infinite `κ_i`, `ρ_i`, `α_i`;
    /// [`NetworkError::Topology`] for a bad neighbour.
    pub fn from_subsystems(
        gains: &[SubsystemGains],
        in_neighbours: &[Vec<usize>],
    ) -> Result<GainGraph, NetworkError> {
        let n = gains.len();
        if in_neighbours.len() != n {
            return Err(NetworkError::LengthMismatch {
                what: "in-neighbour lists",
                expected: n,
                got: in_neighbours.len(),
            });
        }
        for (node, g) in gains.iter().enumerate() {
            for (name, value) in [("κ", g.kappa), ("ρ", g.rho), ("α", g.alpha)] {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(NetworkError::InvalidParameter { node, name, value });
                }
            }
        }
        let mut map: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        for (i, list) in in_neighbours.iter().enumerate() {
            for &j in list {
                if j >= n {
                    return Err(TopologyError::NodeOutOfRange {
                        from: j,
                        to: i,
                        count: n,
                    }
                    .into());
                }
                if j == i {
                    return Err(TopologyError::SelfLoop { node: i }.into());
                }
                let (rho, alpha) = (gains[i].rho, gains[j].alpha);
                let k = if rho == 0.0 {
                    0.0
                } else if alpha == 0.0 {
                    f64::INFINITY
                } else {
                    rho / alpha
                };
                let e = map.entry((i, j)).or_insert(k);
                *e = e.max(k);
            }
        }
        Ok(GainGraph {
            n,
            self_gain: gains.iter().map(|g| g.kappa).collect(),
            edges: map.into_iter().map(|((i, j), k)| (i, j, k)).collect(),
        })
    }

    /// [`GainGraph::from_subsystems`] with the in-neighbours of `net`.
    ///
    /// # Errors
    /// Those of [`topology::in_neighbours`] and [`GainGraph::from_subsystems`];
    /// [`NetworkError::LengthMismatch`] if `gains.len() ≠ net.count`.
    pub fn from_network(
        net: &Network,
        gains: &[SubsystemGains],
    ) -> Result<GainGraph, NetworkError> {
        if gains.len() != net.count {
            return Err(NetworkError::LengthMismatch {
                what: "subsystem gains",
                expected: net.count,
                got: gains.len(),
            });
        }
        GainGraph::from_subsystems(gains, &topology::in_neighbours(net)?)
    }

    /// Checks the invariants the algorithms rely on: `self_gain.len() = n`, every edge's
    /// endpoints `< n`, every weight `≥ 0` and not NaN (`+∞` allowed).
    ///
    /// # Errors
    /// [`NetworkError::LengthMismatch`], [`NetworkError::Topology`] (with
    /// `from` = sender `j`, `to` = receiver `i`) or [`NetworkError::InvalidGain`].
    pub fn validate(&self) -> Result<(), NetworkError> {
        if self.self_gain.len() != self.n {
            return Err(NetworkError::LengthMismatch {
                what: "self gains",
                expected: self.n,
                got: self.self_gain.len(),
            });
        }
        for (i, &k) in self.self_gain.iter().enumerate() {
            if k.is_nan() || k < 0.0 {
                return Err(NetworkError::InvalidGain {
                    receiver: i,
                    sender: i,
                    value: k,
                });
            }
        }
        for &(i, j, k) in &self.edges {
            if i >= self.n || j >= self.n {
                return Err(TopologyError::NodeOutOfRange {
                    from: j,
                    to: i,
                    count: self.n,
                }
                .into());
            }
            if k.is_nan() || k < 0.0 {
                return Err(NetworkError::InvalidGain {
                    receiver: i,
                    sender: j,
                    value: k,
                });
            }
        }
        Ok(())
    }

    /// `max_ij ϱ_i⁻¹∘κ_ij∘ϱ_j = max_ij κ_ij r_j / r_i` for scalings `ϱ_i(s) = r_i s` (eq. 4.2):
    /// checks a stored scaling directly, independently of how it was found. `+∞` (fails) if
    /// `r` has the wrong length or an entry that is not positive and finite.
    pub fn scaled_max(&self, r: &[f64]) -> f64 {
        if r.len() != self.n || r.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return f64::INFINITY;
        }
        let own = self.self_gain.iter().copied().fold(0.0f64, f64::max);
        self.edges.iter().fold(own, |m, &(i, j, k)| {
            if i < self.n && j < self.n && k > 0.0 {
                m.max(k * r[j] / r[i])
            } else {
                m
            }
        })
    }

    /// The gain `κ_ij` (`i = j`: the self gain, combined with any `(i, i)` edge), the largest
    /// over repeated edges; `0` if absent or out of range.
    pub fn gain(&self, i: usize, j: usize) -> f64 {
        let own = if i == j {
            self.self_gain.get(i).copied().unwrap_or(0.0)
        } else {
            0.0
        };
        self.edges
            .iter()
            .filter(|e| e.0 == i && e.1 == j)
            .fold(own, |m, e| m.max(e.2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_model::Topology;

    #[test]
    fn scaled_max_checks_a_scaling() {
        let g = GainGraph {
            n: 2,
            self_gain: vec![0.5, 0.5],
            edges: vec![(0, 1, 2.0), (1, 0, 0.25)],
        };
        // Cycle gain sqrt(2 * 0.25) ≈ 0.707; r = (1, 0.3535…) balances the two arcs.
        let r = [1.0, 0.5f64.sqrt() / 2.0];
        assert!((g.scaled_max(&r) - 0.5f64.sqrt()).abs() < 1e-12);
        assert!(g.scaled_max(&[1.0, 1.0]) >= 2.0);
        assert_eq!(g.scaled_max(&[1.0]), f64::INFINITY);
        assert_eq!(g.scaled_max(&[1.0, 0.0]), f64::INFINITY);
    }

    #[test]
    fn ring_gains() {
        let net = Network {
            count: 3,
            topology: Topology::Ring,
        };
        let gains: Vec<SubsystemGains> = vec![
            (0.9, 1.0, 2.0).into(),
            (0.8, 0.5, 4.0).into(),
            (0.7, 0.0, 1.0).into(),
        ];
        let g = GainGraph::from_network(&net, &gains).unwrap();
        assert_eq!(g.self_gain, vec![0.9, 0.8, 0.7]);
        assert_eq!(
            g.edges,
            vec![
                (0, 1, 0.25),
                (0, 2, 1.0),
                (1, 0, 0.25),
                (1, 2, 0.5),
                (2, 0, 0.0),
                (2, 1, 0.0)
            ]
        );
        assert_eq!(g.gain(0, 2), 1.0);
        assert_eq!(g.gain(1, 1), 0.8);
        assert_eq!(g.gain(7, 7), 0.0);
        assert!(g.validate().is_ok());
    }

    #[test]
    fn two_node_ring_deduplicates_and_zero_alpha_is_infinite() {
        let net = Network {
            count: 2,
            topology: Topology::Ring,
        };
        let gains: Vec<SubsystemGains> = vec![(0.5, 1.0, 0.0).into(), (0.5, 1.0, 2.0).into()];
        let g = GainGraph::from_network(&net, &gains).unwrap();
        assert_eq!(g.edges, vec![(0, 1, 0.5), (1, 0, f64::INFINITY)]);
    }

    #[test]
    fn errors() {
        let net = Network {
            count: 2,
            topology: Topology::Ring,
        };
        let ok: SubsystemGains = (0.5, 1.0, 1.0).into();
        assert!(matches!(
            GainGraph::from_network(&net, &[ok]),
            Err(NetworkError::LengthMismatch { .. })
        ));
        assert!(matches!(
            GainGraph::from_network(&net, &[ok, (f64::NAN, 1.0, 1.0).into()]),
            Err(NetworkError::InvalidParameter { node: 1, .. })
        ));
        assert!(matches!(
            GainGraph::from_network(&net, &[ok, (0.5, -1.0, 1.0).into()]),
            Err(NetworkError::InvalidParameter { node: 1, .. })
        ));
        assert!(matches!(
            GainGraph::from_subsystems(&[ok, ok], &[vec![2], vec![]]),
            Err(NetworkError::Topology(TopologyError::NodeOutOfRange { .. }))
        ));
        assert!(matches!(
            GainGraph::from_subsystems(&[ok, ok], &[vec![0], vec![]]),
            Err(NetworkError::Topology(TopologyError::SelfLoop { node: 0 }))
        ));
        let bad = GainGraph {
            n: 2,
            self_gain: vec![0.5],
            edges: vec![],
        };
        assert!(bad.validate().is_err());
        let bad = GainGraph {
            n: 2,
            self_gain: vec![0.5, 0.5],
            edges: vec![(0, 2, 1.0)],
        };
        assert!(bad.validate().is_err());
        let bad = GainGraph {
            n: 2,
            self_gain: vec![0.5, 0.5],
            edges: vec![(0, 1, f64::NAN)],
        };
        assert!(bad.validate().is_err());
    }
}
