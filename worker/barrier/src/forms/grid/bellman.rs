//! One cell's Bellman step: upper bounds of the successor's mass per target interval of every
//! axis and of leaving the grid, from the successor mean's enclosure over the cell × `W` × `D`;
//! then the interval-MDP upper value of `E[min(B_{k+1}, 1)]` (targets by value, descending,
//! each given at most its upper mass, until a total mass of 1 is spent), all in log space and
//! rounded up.

use super::cells::Grid;
use super::model::{enclose, iv, AxisNoise, ClosedLoop};
use super::round::{add_up, exp_down, ln_normal_mass_up, ln_q_up, ln_sum_exp_up, ln_up, sub_up};
use inari::Interval;
use smallgain_poly::{point, Var};
use std::collections::HashMap;

/// A free cell's upper masses (natural logs, rounded up).
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Per axis, per target interval `[cuts[i], cuts[i+1]]` of that axis.
    pub axis: Vec<Vec<f64>>,
    /// Leaving the grid's box (a union bound over the axes).
    pub out: f64,
}

/// The cell's transition: `at` holds the ranges of the cell, `W` and `D`.
pub fn transition(grid: &Grid, cl: &ClosedLoop, at: &HashMap<Var, Interval>) -> Transition {
    let mut axis = Vec::with_capacity(cl.mean.len());
    let mut outs = Vec::with_capacity(cl.mean.len());
    for ((g, noise), cuts) in cl.mean.iter().zip(&cl.noise).zip(&grid.cuts) {
        let m = enclose(g, at);
        let (masses, out) = axis_masses(m, noise, cuts);
        axis.push(masses);
        outs.push(out);
    }
    Transition {
        axis,
        out: ln_sum_exp_up(&outs).min(0.0),
    }
}

/// `clamp(c, m)` for an enclosure `c` of a point: an enclosure of the clamped point.
fn clamp_into(c: Interval, m: Interval) -> Interval {
    let (lo, hi) = (m.inf(), m.sup());
    iv(c.inf().clamp(lo, hi), c.sup().clamp(lo, hi))
}

/// Per target interval the upper mass, and the upper mass outside `[cuts[0], cuts[n]]`.
fn axis_masses(mean: Interval, noise: &AxisNoise, cuts: &[f64]) -> (Vec<f64>, f64) {
    let n = cuts.len() - 1;
    let (lo, hi) = (cuts[0], cuts[n]);
    let m = match noise {
        AxisNoise::Normal { mean: mu, .. } => mean + *mu,
        _ => mean,
    };
    if !(m.inf().is_finite() && m.sup().is_finite()) {
        return (vec![0.0; n], 0.0);
    }
    let centre = |a: f64, b: f64| (point(a) + point(b)) * point(0.5);
    match noise {
        AxisNoise::None => {
            let masses = (0..n)
                .map(|i| {
                    if m.sup() < cuts[i] || m.inf() > cuts[i + 1] {
                        f64::NEG_INFINITY
                    } else {
                        0.0
                    }
                })
                .collect();
            let out = if m.inf() < lo || m.sup() > hi {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            (masses, out)
        }
        AxisNoise::Normal { std, .. } => {
            let masses = (0..n)
                .map(|i| {
                    // The mass of [a, b] under N(m, σ²) is largest at m = clamp((a+b)/2).
                    let (a, b) = (point(cuts[i]), point(cuts[i + 1]));
                    let ms = clamp_into(centre(cuts[i], cuts[i + 1]), m);
                    ln_normal_mass_up(((a - ms) / *std).inf(), ((b - ms) / *std).sup())
                })
                .collect();
            // Outside [lo, hi] is largest at an end of the mean's range.
            let out = [m.inf(), m.sup()]
                .iter()
                .map(|&e| {
                    let below = ln_q_up(((point(e) - point(lo)) / *std).inf());
                    let above = ln_q_up(((point(hi) - point(e)) / *std).inf());
                    ln_sum_exp_up(&[below, above])
                })
                .fold(f64::NEG_INFINITY, f64::max);
            (masses, out.min(0.0))
        }
        AxisNoise::Uniform { lo: nl, hi: nh } => uniform_masses(m, *nl, *nh, cuts),
    }
}

/// [`axis_masses`] for uniform noise on `[nl, nh]` added to the mean.
fn uniform_masses(m: Interval, nl: Interval, nh: Interval, cuts: &[f64]) -> (Vec<f64>, f64) {
    let n = cuts.len() - 1;
    let width = (nh - nl).inf();
    if width.is_nan() || width <= 0.0 {
        return (vec![0.0; n], 0.0);
    }
    let share = |len: f64| {
        if len <= 0.0 {
            f64::NEG_INFINITY
        } else {
            ln_up(((point(len) / point(width)).sup()).min(1.0))
        }
    };
    let half = (nl + nh) * point(0.5);
    let masses = (0..n)
        .map(|i| {
            let (a, b) = (cuts[i], cuts[i + 1]);
            // The overlap of [a, b] with [m + nl, m + nh] is largest when the centres meet.
            let c = (point(a) + point(b)) * point(0.5) - half;
            let ms = clamp_into(c, m);
            let top = b.min((ms + nh).sup());
            let bottom = a.max((ms + nl).inf());
            share(sub_up(top, bottom))
        })
        .collect();
    let (lo, hi) = (cuts[0], cuts[n]);
    let out = [m.inf(), m.sup()]
        .iter()
        .map(|&e| {
            let (s_lo, s_hi) = ((point(e) + nl).inf(), (point(e) + nh).sup());
            let below = sub_up(lo.min(s_hi), s_lo).max(0.0);
            let above = sub_up(s_hi, hi.max(s_lo)).max(0.0);
            share(add_up(below, above))
        })
        .fold(f64::NEG_INFINITY, f64::max);
    (masses, out.min(0.0))
}

/// The targets of a step: every cell's flat index, multi-index and value `ln min(B_{k+1}, 1)`
/// (rounded up), in the greedy's order (value descending; ties by index).
pub struct Targets {
    order: Vec<(usize, Vec<usize>)>,
    values: Vec<f64>,
}

impl Targets {
    /// The targets of a step with next values `values` (one per cell).
    pub fn new(grid: &Grid, values: Vec<f64>) -> Targets {
        let mut idx: Vec<usize> = (0..values.len()).collect();
        idx.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        Targets {
            order: idx.into_iter().map(|t| (t, grid.index(t))).collect(),
            values,
        }
    }
}

/// Bellman's right-hand side for one cell: an upper bound of `ln E[min(B_{k+1}(x⁺), 1)]` for
/// every state of the cell, internal input and parameter (`buf`: scratch).
pub fn expected_up(tr: &Transition, targets: &Targets, buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    let mut rem = 1.0f64;
    let mut ln_rem = 0.0f64;
    let mut take = |lp: f64, v: f64, buf: &mut Vec<f64>| -> bool {
        buf.push(add_up(lp.min(ln_rem), v));
        // A mass below rem·e⁻⁴⁰ leaves rem as it is (rem only ever overstates what is left).
        if lp >= ln_rem - 40.0 {
            rem = sub_up(rem, exp_down(lp)).max(0.0);
            ln_rem = ln_up(rem);
        }
        rem > 0.0
    };
    if take(tr.out, 0.0, buf) {
        for (t, ix) in &targets.order {
            let mut lp = 0.0;
            for (j, &i) in ix.iter().enumerate() {
                let a = tr.axis[j][i];
                if a == f64::NEG_INFINITY {
                    lp = a;
                    break;
                }
                lp = add_up(lp, a);
            }
            if lp == f64::NEG_INFINITY {
                continue;
            }
            if !take(lp.min(0.0), targets.values[*t], buf) {
                break;
            }
        }
    }
    ln_sum_exp_up(buf).min(0.0)
}
