//! The search of the exponential barrier form ([`super`]): no SDP, a small grid.
//!
//! Candidates are `q(x) = Σ_k a_k (x_k − c_k)² − L` with the centre `c` one of the noise-free
//! closed loop's fixed point (internal inputs and parameters at the centres of their boxes),
//! `X0`'s centre and the centre of the decrease piece holding `X0`; `a_k = t / h_k²` (`h_k` the
//! half-width of that piece) for a geometric grid of `t` below the noise limit `2 a_k V_k < 1`;
//! and `L` the minimum of `Σ a_k (x_k − c_k)²` on `Xu` (rounded down), so `β = 1`. For each
//! candidate and each `κ̄` of a grid, `c̄(κ̄) = sup (E[B⁺] − κ̄ B)` is sampled on a grid of the
//! decrease domain × `W` × `D` in floats (closed-form MGF) and Theorem 3.3 evaluated; the best
//! candidates are then proved ([`super::prove_exp`]) with `c̄` inflated until the proof
//! goes through. Only proved constants enter the bound.

use super::{exp_certificate, gaussian_loop, prove_exp_within, ExpError, GaussianLoop};
use crate::certificate::Certificate;
use crate::kushner::kushner_bound;
use crate::problem::{CsbcProblem, Piece};
use smallgain_poly::{Poly, Var};
use std::collections::HashMap;

/// Search settings of the exponential form.
#[derive(Clone, Debug, PartialEq)]
pub struct ExpSettings {
    /// Values of `t` on the geometric grid.
    pub rates: usize,
    /// `κ̄` values tried.
    pub kappas: Vec<f64>,
    /// Largest `L` (so `η`, `c̄` stay normal `f64` numbers).
    pub max_exponent: f64,
    /// Grid points per state axis (other axes: 5).
    pub grid: usize,
    /// Candidates proved at most.
    pub proofs: usize,
    /// Branch-and-bound boxes of one decrease proof in the search (at most
    /// [`super::EXP_MAX_BOXES`], the re-proof's budget, so what the search proves the
    /// re-proof proves). A box count, not seconds: the result does not depend on the load.
    pub proof_boxes: usize,
    /// Boxes of the whole search (checked between proofs).
    pub total_boxes: usize,
}

impl Default for ExpSettings {
    fn default() -> Self {
        let mut kappas = vec![0.1, 0.3, 0.5, 0.7];
        kappas.extend((2..=40).map(|j| 1.0 - 10f64.powf(-j as f64 / 10.0)));
        ExpSettings {
            rates: 64,
            kappas,
            max_exponent: 600.0,
            grid: 401,
            proofs: 4,
            proof_boxes: 50_000,
            total_boxes: 400_000,
        }
    }
}

fn side(p: &Piece, name: &str) -> Option<(f64, f64)> {
    p.bounds.iter().find(|b| b.0 == name).map(|b| (b.1, b.2))
}

/// A candidate before the proof.
struct Candidate {
    q: Poly,
    kappa_bar: f64,
    c_bar: f64,
    bound: f64,
}

/// The grid points of `piece × W × D` as maps (up to `per_state` points per state, 5 on the
/// other axes).
fn grid_points(p: &CsbcProblem, piece: &Piece, per_state: usize) -> Vec<HashMap<Var, f64>> {
    let mut axes: Vec<(Var, Vec<f64>)> = Vec::new();
    let lin = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64)
            .collect()
    };
    for v in &p.states {
        if let Some((lo, hi)) = side(piece, &v.name()) {
            axes.push((*v, lin(lo, hi, per_state)));
        }
    }
    for v in p.internal.iter().chain(&p.uncertain) {
        let n = v.name();
        if let Some((lo, hi)) = side(&p.w_box, &n).or_else(|| side(&p.d_box, &n)) {
            axes.push((*v, lin(lo, hi, 5)));
        }
    }
    let mut out = vec![HashMap::new()];
    for (v, vals) in axes {
        out = out
            .into_iter()
            .flat_map(|m| {
                vals.iter().map(move |x| {
                    let mut m = m.clone();
                    m.insert(v, *x);
                    m
                })
            })
            .collect();
    }
    out
}

/// `Σ a_k (x_k − c_k)²`'s minimum on a box (per coordinate: 0 inside, the nearer side's
/// distance squared outside).
fn box_min(a: &[f64], c: &[f64], names: &[String], piece: &Piece) -> f64 {
    names
        .iter()
        .enumerate()
        .map(|(k, n)| match side(piece, n) {
            Some((lo, _)) if c[k] < lo => a[k] * (lo - c[k]).powi(2),
            Some((_, hi)) if c[k] > hi => a[k] * (c[k] - hi).powi(2),
            _ => 0.0,
        })
        .sum()
}

/// Its maximum on a box (the farther side per coordinate).
fn box_max(a: &[f64], c: &[f64], names: &[String], piece: &Piece) -> f64 {
    names
        .iter()
        .enumerate()
        .map(|(k, n)| match side(piece, n) {
            Some((lo, hi)) => a[k] * (lo - c[k]).powi(2).max((hi - c[k]).powi(2)),
            None => f64::INFINITY,
        })
        .sum()
}

/// The centres tried: the noise-free fixed point, `X0`'s centre, the safe piece's centre.
fn centres(p: &CsbcProblem, lp: &GaussianLoop, hull: &Piece, piece: &Piece) -> Vec<Vec<f64>> {
    let names: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    let mid = |b: &Piece| -> Option<Vec<f64>> {
        names
            .iter()
            .map(|n| side(b, n).map(|(lo, hi)| 0.5 * (lo + hi)))
            .collect()
    };
    let mut out = Vec::new();
    if let Some(x0) = mid(hull) {
        let mut pt: HashMap<Var, f64> = HashMap::new();
        for v in p.internal.iter().chain(&p.uncertain) {
            let n = v.name();
            if let Some((lo, hi)) = side(&p.w_box, &n).or_else(|| side(&p.d_box, &n)) {
                pt.insert(*v, 0.5 * (lo + hi));
            }
        }
        let mut x = x0.clone();
        for _ in 0..500 {
            for (k, v) in p.states.iter().enumerate() {
                pt.insert(*v, x[k]);
            }
            x = (0..x.len()).map(|k| lp.mean_at(k, &pt)).collect();
        }
        let inside = names.iter().zip(&x).all(|(n, xv)| {
            side(piece, n).is_some_and(|(lo, hi)| xv.is_finite() && lo < *xv && *xv < hi)
        });
        if inside {
            out.push(x);
        }
        out.push(x0);
    }
    out.extend(mid(piece));
    out.dedup();
    out
}

/// `q = Σ a_k (x_k − c_k)² − L` as a polynomial (floating-point expansion: the proof reads the
/// printed coefficients back, whatever the rounding did).
fn exponent(p: &CsbcProblem, a: &[f64], c: &[f64], l: f64) -> Poly {
    let mut q = Poly::constant(-l);
    for (k, v) in p.states.iter().enumerate() {
        let d = &Poly::var(*v) - &Poly::constant(c[k]);
        q = &q + &d.pow(2).scale(a[k]);
    }
    q
}

/// Scores every candidate (centre, rate, κ̄) in floats.
fn candidates(
    p: &CsbcProblem,
    lp: &GaussianLoop,
    st: &ExpSettings,
) -> Result<Vec<Candidate>, ExpError> {
    let names: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    let hull = hull_of(&p.initial, &names)
        .ok_or_else(|| ExpError::NotApplicable("no bounded initial set".into()))?;
    let piece = p
        .decrease_domain
        .iter()
        .find(|d| {
            names.iter().all(|n| {
            matches!((side(&hull, n), side(d, n)), (Some((a, b)), Some((c, e))) if c <= a && b <= e)
        })
        })
        .ok_or_else(|| ExpError::NotApplicable("X0 is not inside one decrease piece".into()))?;
    let h: Vec<f64> = names
        .iter()
        .map(|n| {
            side(piece, n)
                .map_or(1.0, |(lo, hi)| 0.5 * (hi - lo))
                .max(1e-9)
        })
        .collect();
    let n_states = p.states.len().max(1) as u32;
    let per_state = ((20_000f64).powf(1.0 / n_states as f64) as usize).clamp(5, st.grid);
    let mut grid = Vec::new();
    for pc in &p.decrease_domain {
        grid.extend(grid_points(p, pc, per_state));
    }
    // The noise limit on t: 2 (t/h_k²) V_k < 1.
    let t_noise = (0..names.len())
        .filter(|&k| lp.variance(k) > 0.0)
        .map(|k| h[k] * h[k] / (2.0 * lp.variance(k)))
        .fold(f64::INFINITY, f64::min);
    let mut out = Vec::new();
    for c in centres(p, lp, &hull, piece) {
        let unit: Vec<f64> = h.iter().map(|hk| 1.0 / (hk * hk)).collect();
        let l_unit = p
            .unsafe_pieces
            .iter()
            .map(|u| box_min(&unit, &c, &names, u))
            .fold(f64::INFINITY, f64::min);
        if !(l_unit > 0.0 && l_unit.is_finite()) {
            continue;
        }
        let t_max = (0.98 * t_noise).min(st.max_exponent / l_unit);
        for i in 0..st.rates {
            let t = t_max * (1e-2f64).powf(i as f64 / (st.rates - 1).max(1) as f64);
            let a: Vec<f64> = unit.iter().map(|u| t * u).collect();
            let l = t * l_unit * (1.0 - 1e-9);
            let x0_max = p
                .initial
                .iter()
                .map(|x0| box_max(&a, &c, &names, x0))
                .fold(0.0, f64::max);
            let eta = (x0_max - l).exp() * (1.0 + 1e-9);
            if eta.is_nan() || eta >= 1.0 {
                continue;
            }
            let sup = sampled_excess(p, lp, &a, &c, l, &grid, &st.kappas);
            for (kb, cb) in st.kappas.iter().zip(sup) {
                let cb = cb.max(0.0);
                let b = kushner_bound(eta, 1.0, cb, *kb, Some(p.horizon));
                if b.value < 1.0 && cb.is_finite() {
                    out.push(Candidate {
                        q: exponent(p, &a, &c, l),
                        kappa_bar: *kb,
                        c_bar: cb,
                        bound: b.value,
                    });
                }
            }
        }
    }
    out.sort_by(|x, y| x.bound.total_cmp(&y.bound));
    Ok(out)
}

/// `sup (E[B⁺] − κ̄ B)` per `κ̄`, sampled: `B·(ratio − κ̄)` with `ratio = E[B⁺]/B` in closed form
/// (computed as exponent differences, so nothing overflows where `ratio ≤ κ̄`).
fn sampled_excess(
    p: &CsbcProblem,
    lp: &GaussianLoop,
    a: &[f64],
    c: &[f64],
    l: f64,
    grid: &[HashMap<Var, f64>],
    kappas: &[f64],
) -> Vec<f64> {
    let mut sup = vec![f64::NEG_INFINITY; kappas.len()];
    for pt in grid {
        let (mut s, mut e) = (0.0, 0.0);
        for (k, v) in p.states.iter().enumerate() {
            let x = pt.get(v).copied().unwrap_or(f64::NAN);
            let var = lp.variance(k);
            let d = 1.0 - 2.0 * a[k] * var;
            if d <= 0.0 {
                return vec![f64::INFINITY; kappas.len()];
            }
            let m = lp.mean_at(k, pt);
            s += a[k] * (x - c[k]).powi(2);
            e += a[k] * (m - c[k]).powi(2) / d - 0.5 * d.ln();
        }
        let ratio = (e - s).exp();
        for (j, kb) in kappas.iter().enumerate() {
            let v = if ratio <= *kb {
                0.0
            } else {
                (s - l).exp() * (ratio - kb)
            };
            sup[j] = sup[j].max(v);
        }
    }
    sup
}

fn hull_of(pieces: &[Piece], names: &[String]) -> Option<Piece> {
    let mut out = Vec::new();
    for n in names {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for pc in pieces {
            let (a, b) = side(pc, n)?;
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        out.push((n.clone(), lo, hi));
    }
    Some(Piece { bounds: out })
}

/// Finds and proves the exponential certificate with the smallest bound for `controller`.
pub fn synthesize_exp(
    p: &CsbcProblem,
    controller: &[Poly],
    st: &ExpSettings,
) -> Result<Certificate, ExpError> {
    let lp = gaussian_loop(p, controller)?;
    let cands = candidates(p, &lp, st)?;
    if cands.is_empty() {
        return Err(ExpError::NotFound(
            "no candidate has a bound below 1 on the sampled grid".into(),
        ));
    }
    let proof_boxes = st.proof_boxes.min(super::EXP_MAX_BOXES);
    let mut spent = 0usize;
    let mut last = String::from("no candidate proved");
    let mut tried: Vec<String> = Vec::new();
    for cand in cands.iter() {
        let text = cand.q.to_string();
        if tried.contains(&text) {
            continue;
        }
        if tried.len() >= st.proofs || spent >= st.total_boxes {
            break;
        }
        tried.push(text);
        // c̄ inflated: the grid may miss the supremum between its points.
        for factor in [1.02, 1.2, 2.0, 8.0] {
            if spent >= st.total_boxes {
                break;
            }
            let c_bar = cand.c_bar * factor + f64::MIN_POSITIVE;
            let (ver, eta) =
                prove_exp_within(p, &cand.q, controller, (cand.kappa_bar, c_bar), proof_boxes)?;
            spent += ver.conditions.iter().map(|c| c.boxes).sum::<usize>();
            if ver.verified {
                return Ok(exp_certificate(
                    p,
                    cand.q.clone(),
                    controller.to_vec(),
                    (cand.kappa_bar, c_bar),
                    ver,
                    eta,
                ));
            }
            last = ver
                .first_failure("violated at")
                .unwrap_or_else(|| "not proved".into());
        }
    }
    Err(ExpError::NotFound(last))
}
