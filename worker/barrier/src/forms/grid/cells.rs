//! The grid: per state a strictly increasing list of cut points, cells the products of
//! consecutive cuts (closed boxes, flattened row-major with the last state fastest), and each
//! cell's kind — free (its value is the dynamic programme's) or fixed at 1.

use super::model::{enclose, exogenous_ranges, iv, ClosedLoop};
use super::GridError;
use crate::problem::{CsbcProblem, Piece};
use inari::Interval;
use smallgain_poly::{IntervalPoly, Var};
use std::collections::HashMap;

/// The cut points of every state's axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Per state, `cuts[j][0] < cuts[j][1] < …` (at least two).
    pub cuts: Vec<Vec<f64>>,
}

/// Why a cell's value is fixed at 1, or that it is free.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// Inside the decrease domain, away from `Xu`, `u(x) ∈ U` proved: the DP's value.
    Free,
    /// Meets `Xu` (in a set of positive volume when every state has a density; else at all).
    Unsafe,
    /// Not proved inside one piece of the decrease domain (or of `X`'s inequalities).
    OutsideX,
    /// `u(x) ∈ U` not proved on the cell.
    Inadmissible,
}

impl Grid {
    /// Checks the cuts: one axis per state, each at least two finite, strictly increasing points.
    pub fn new(cuts: Vec<Vec<f64>>, states: usize) -> Result<Grid, GridError> {
        if cuts.len() != states {
            return Err(GridError::Malformed(format!(
                "certificate.cuts: {} axes, the subsystem has {states} states",
                cuts.len()
            )));
        }
        for (j, c) in cuts.iter().enumerate() {
            if c.len() < 2 {
                return Err(GridError::Malformed(format!(
                    "certificate.cuts[{j}]: {} cut point(s), at least 2 needed",
                    c.len()
                )));
            }
            if let Some(i) = (0..c.len()).find(|&i| !c[i].is_finite()) {
                return Err(GridError::Malformed(format!(
                    "certificate.cuts[{j}][{i}]: not a finite number"
                )));
            }
            if let Some(i) = (1..c.len()).find(|&i| c[i] <= c[i - 1]) {
                return Err(GridError::Malformed(format!(
                    "certificate.cuts[{j}][{i}]: {} is not above the previous cut {}",
                    c[i],
                    c[i - 1]
                )));
            }
        }
        Ok(Grid { cuts })
    }

    /// `n` equal cells per axis over the box `b` (ends exact).
    pub fn uniform(b: &[(f64, f64)], per_axis: &[usize]) -> Grid {
        let cuts = b
            .iter()
            .zip(per_axis)
            .map(|((lo, hi), &n)| {
                let n = n.max(1);
                (0..=n)
                    .map(|i| match i {
                        0 => *lo,
                        i if i == n => *hi,
                        i => lo + (hi - lo) * (i as f64 / n as f64),
                    })
                    .collect()
            })
            .collect();
        Grid { cuts }
    }

    /// Cells per axis.
    pub fn dims(&self) -> Vec<usize> {
        self.cuts.iter().map(|c| c.len() - 1).collect()
    }

    /// The number of cells (saturating).
    pub fn len(&self) -> usize {
        self.dims().iter().fold(1usize, |a, &n| a.saturating_mul(n))
    }

    /// Whether the grid has no cells (never, for a checked grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The multi-index of flat cell `c`.
    pub fn index(&self, mut c: usize) -> Vec<usize> {
        let dims = self.dims();
        let mut out = vec![0; dims.len()];
        for j in (0..dims.len()).rev() {
            out[j] = c % dims[j];
            c /= dims[j];
        }
        out
    }

    /// Cell `c`'s box, per axis `(lo, hi)`.
    pub fn cell(&self, c: usize) -> Vec<(f64, f64)> {
        self.index(c)
            .iter()
            .zip(&self.cuts)
            .map(|(&i, cuts)| (cuts[i], cuts[i + 1]))
            .collect()
    }

    /// The flat cells meeting the closed box `b` (per axis `(lo, hi)`, named by state order).
    pub fn cells_meeting(&self, b: &[(f64, f64)]) -> Vec<usize> {
        self.cells_where(b, false)
    }

    /// The flat cells whose interior meets `b`'s along every axis where `b` has width (and
    /// which meet `b` along the others): every point of `b` lies in one of these closed cells.
    pub fn cells_meeting_interior(&self, b: &[(f64, f64)]) -> Vec<usize> {
        self.cells_where(b, true)
    }

    fn cells_where(&self, b: &[(f64, f64)], open: bool) -> Vec<usize> {
        let ranges: Vec<Vec<usize>> = self
            .cuts
            .iter()
            .zip(b)
            .map(|(cuts, &(lo, hi))| {
                (0..cuts.len() - 1)
                    .filter(|&i| {
                        if open && lo < hi {
                            cuts[i] < hi && cuts[i + 1] > lo
                        } else {
                            cuts[i] <= hi && cuts[i + 1] >= lo
                        }
                    })
                    .collect()
            })
            .collect();
        let dims = self.dims();
        let mut out = vec![0usize];
        for (j, r) in ranges.iter().enumerate() {
            let n = dims[j];
            out = out
                .iter()
                .flat_map(|&base| r.iter().map(move |&i| base * n + i))
                .collect();
        }
        out
    }

    /// Whether the grid's box contains the closed box `b`.
    pub fn covers(&self, b: &[(f64, f64)]) -> bool {
        self.cuts
            .iter()
            .zip(b)
            .all(|(c, &(lo, hi))| c[0] <= lo && hi <= c[c.len() - 1])
    }
}

/// A piece's bounds in the order of `states` (`None` if it misses one).
pub fn ordered(piece: &Piece, states: &[Var]) -> Option<Vec<(f64, f64)>> {
    states
        .iter()
        .map(|s| {
            piece
                .bounds
                .iter()
                .find(|b| b.0 == s.name())
                .map(|b| (b.1, b.2))
        })
        .collect()
}

fn inside(cell: &[(f64, f64)], piece: &[(f64, f64)]) -> bool {
    cell.iter()
        .zip(piece)
        .all(|(c, p)| p.0 <= c.0 && c.1 <= p.1)
}

fn meets(cell: &[(f64, f64)], piece: &[(f64, f64)], open: bool) -> bool {
    cell.iter().zip(piece).all(|(c, p)| {
        if open {
            c.0 < p.1 && p.0 < c.1
        } else {
            c.0 <= p.1 && p.0 <= c.1
        }
    })
}

/// What every cell's classification reads: the problem's sets in state order.
pub struct Sets {
    domain: Vec<Vec<(f64, f64)>>,
    unsafe_: Vec<Vec<(f64, f64)>>,
    ineqs: Vec<IntervalPoly>,
    u_box: Vec<(f64, f64)>,
    exo: HashMap<Var, Interval>,
    /// Every state has a density: a face is hit with probability 0.
    continuous: bool,
}

impl Sets {
    /// The sets of `p` (a piece that misses a state is an error of the problem).
    pub fn new(p: &CsbcProblem, cl: &ClosedLoop) -> Result<Sets, GridError> {
        let order = |what: &str, ps: &[Piece]| {
            ps.iter()
                .map(|q| {
                    ordered(q, &p.states).ok_or_else(|| {
                        GridError::NotApplicable(format!("a piece of {what} misses a state"))
                    })
                })
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(Sets {
            domain: order("the decrease domain", &p.decrease_domain)?,
            unsafe_: order("Xu", &p.unsafe_pieces)?,
            ineqs: p.state_ineqs.iter().map(IntervalPoly::from_poly).collect(),
            u_box: p.u_box.bounds.iter().map(|b| (b.1, b.2)).collect(),
            exo: exogenous_ranges(p)?,
            continuous: cl.noise.iter().all(|n| n.is_continuous()),
        })
    }

    /// The ranges a cell's closed loop is enclosed over: the cell, `W` and `D`.
    pub fn ranges(&self, states: &[Var], cell: &[(f64, f64)]) -> HashMap<Var, Interval> {
        let mut at = self.exo.clone();
        for (v, &(lo, hi)) in states.iter().zip(cell) {
            at.insert(*v, iv(lo, hi));
        }
        at
    }

    /// The kind of a cell.
    pub fn kind(&self, cl: &ClosedLoop, cell: &[(f64, f64)]) -> CellKind {
        if self.unsafe_.iter().any(|u| meets(cell, u, self.continuous)) {
            return CellKind::Unsafe;
        }
        if !self.domain.iter().any(|d| inside(cell, d)) {
            return CellKind::OutsideX;
        }
        let at = self.ranges(&cl.states, cell);
        if self.ineqs.iter().any(|g| {
            let lo = enclose(g, &at).inf();
            lo.is_nan() || lo < 0.0
        }) {
            return CellKind::OutsideX;
        }
        let admissible = cl.controller.iter().zip(&self.u_box).all(|(u, &(lo, hi))| {
            let r = enclose(u, &at);
            lo <= r.inf() && r.sup() <= hi
        });
        if !admissible {
            return CellKind::Inadmissible;
        }
        CellKind::Free
    }
}
