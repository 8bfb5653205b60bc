//! Where the cells go: the set boundaries snapped into the cuts (so that no cell straddles
//! the edge of `X0`, `Xu` or the decrease domain, where the value jumps), and adaptive
//! refinement — each interval of an axis cut into as many pieces as a solved table jumps across
//! it (within a cell budget), and the programme solved again. Any cuts are sound (`check`
//! re-proves the table on whatever grid it names); this only decides how tight it is.

use super::cells::{ordered, CellKind, Grid};
use crate::problem::CsbcProblem;

/// Per axis, the bounds of `X0`'s, `Xu`'s and the decrease domain's boxes that lie strictly
/// inside `(lo, hi)` of the grid's box `bx`.
pub fn set_breaks(p: &CsbcProblem, bx: &[(f64, f64)]) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new(); bx.len()];
    let pieces = p
        .initial
        .iter()
        .chain(&p.unsafe_pieces)
        .chain(&p.decrease_domain);
    for piece in pieces {
        let Some(b) = ordered(piece, &p.states) else {
            continue;
        };
        for (j, &(lo, hi)) in b.iter().enumerate() {
            for e in [lo, hi] {
                if e.is_finite() && bx[j].0 < e && e < bx[j].1 {
                    out[j].push(e);
                }
            }
        }
    }
    out
}

/// `per_axis` equal cells over `bx`, with the breakpoints `breaks` added as cuts (a uniform
/// cut within a quarter cell of a breakpoint is dropped for it).
pub fn snapped(bx: &[(f64, f64)], per_axis: &[usize], breaks: &[Vec<f64>]) -> Grid {
    let uniform = Grid::uniform(bx, per_axis);
    let cuts = uniform
        .cuts
        .iter()
        .zip(breaks)
        .map(|(u, br)| {
            let n = u.len() - 1;
            let w = (u[n] - u[0]) / n as f64;
            let mut c: Vec<f64> = u
                .iter()
                .enumerate()
                .filter(|&(i, x)| i == 0 || i == n || br.iter().all(|b| (b - x).abs() >= 0.25 * w))
                .map(|(_, &x)| x)
                .chain(br.iter().copied())
                .collect();
            c.sort_by(f64::total_cmp);
            c.dedup();
            c
        })
        .collect();
    Grid { cuts }
}

/// Per axis, per interval, the largest jump of `log10 B_k` (any step, values floored at
/// `10^-400`) between a free cell in that interval and its free neighbour along the axis.
fn jumps(grid: &Grid, kinds: &[CellKind], table: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let dims = grid.dims();
    let mut out: Vec<Vec<f64>> = dims.iter().map(|&n| vec![0.0; n]).collect();
    let mut stride = vec![1usize; dims.len()];
    for j in (0..dims.len().saturating_sub(1)).rev() {
        stride[j] = stride[j + 1] * dims[j + 1];
    }
    for c in 0..grid.len() {
        if kinds[c] != CellKind::Free {
            continue;
        }
        let ix = grid.index(c);
        for j in 0..dims.len() {
            if ix[j] + 1 >= dims[j] {
                continue;
            }
            let d = c + stride[j];
            if kinds[d] != CellKind::Free {
                continue;
            }
            // Values below 10^-400 (a 0 is stored as 10^-1e300) count as 10^-400: a jump
            // from an exact 0 is large, not infinite.
            let jump = table
                .iter()
                .map(|row| (row[c].max(-400.0) - row[d].max(-400.0)).abs())
                .fold(0.0f64, f64::max);
            for i in [ix[j], ix[j] + 1] {
                out[j][i] = out[j][i].max(jump);
            }
        }
    }
    out
}

/// The grid with every interval of an axis cut into equal pieces, as many as its jump of
/// `log10 B_k` over `threshold` (at least 1): the jump per cell evened out. When that would
/// exceed `budget` cells, the threshold is raised until it fits. `None` when nothing is split.
pub fn refine(
    grid: &Grid,
    kinds: &[CellKind],
    table: &[Vec<f64>],
    threshold: f64,
    budget: usize,
) -> Option<Grid> {
    let jumps = jumps(grid, kinds, table);
    let pieces_at = |tau: f64| -> Vec<Vec<usize>> {
        jumps
            .iter()
            .map(|js| {
                js.iter()
                    .map(|&v| ((v / tau).ceil() as usize).clamp(1, 64))
                    .collect()
            })
            .collect()
    };
    let total = |ps: &[Vec<usize>]| {
        ps.iter()
            .map(|p| p.iter().sum::<usize>())
            .fold(1usize, |a, n| a.saturating_mul(n))
    };
    let mut tau = threshold.max(1e-6);
    let mut pieces = pieces_at(tau);
    while total(&pieces) > budget && tau < 1e6 {
        tau *= 1.05;
        pieces = pieces_at(tau);
    }
    if total(&pieces) > budget || pieces.iter().all(|p| p.iter().all(|&n| n == 1)) {
        return None;
    }
    let cuts = grid
        .cuts
        .iter()
        .zip(&pieces)
        .map(|(c, ps)| {
            let mut out = Vec::with_capacity(c.len() * 2);
            for i in 0..c.len() - 1 {
                let (a, b) = (c[i], c[i + 1]);
                out.push(a);
                for k in 1..ps[i] {
                    let x = a + (b - a) * (k as f64 / ps[i] as f64);
                    if a < x && x < b {
                        out.push(x);
                    }
                }
            }
            out.push(c[c.len() - 1]);
            out.dedup();
            out
        })
        .collect();
    Some(Grid { cuts })
}
