//! The starting controller of the controller search: a least-squares one-step controller
//! towards the initial set, kept inside `U`.

use super::input_violation_one;
use crate::problem::CsbcProblem;
use smallgain_poly::{Monomial, Poly, Var};
use std::collections::HashMap;

/// A starting controller: for dynamics affine in `u`, the least-squares fit (degree
/// `controller_degree`) of the one-step controller that sends the nominal next state to the
/// centre of the initial set, clipped to `U`; otherwise the centre of `U`.
pub fn heuristic_controller(p: &CsbcProblem, degree: u32) -> Vec<Poly> {
    let centre = |piece: &crate::problem::Piece, v: Var| {
        piece
            .vars()
            .into_iter()
            .find(|b| b.0 == v)
            .map(|b| 0.5 * (b.1 + b.2))
            .unwrap_or(0.0)
    };
    let u_mid: Vec<f64> = p.inputs.iter().map(|&u| centre(&p.u_box, u)).collect();
    let fallback = || u_mid.iter().map(|&c| Poly::constant(c)).collect::<Vec<_>>();
    if p.inputs.is_empty() {
        return Vec::new();
    }
    let affine = p
        .dynamics
        .iter()
        .all(|f| p.inputs.iter().all(|&u| f.degree_in(u) <= 1));
    let target: Vec<f64> = p.states.iter().map(|&x| centre(&p.initial[0], x)).collect();
    if !affine || p.states.len() != target.len() {
        return fallback();
    }
    // Nominal values of everything but states and inputs.
    let mut fixed: HashMap<Var, f64> = HashMap::new();
    for &w in &p.internal {
        fixed.insert(w, centre(&p.w_box, w));
    }
    for &d in &p.uncertain {
        fixed.insert(d, centre(&p.d_box, d));
    }
    for (s, _) in &p.noise {
        fixed.insert(*s, 0.0);
    }
    let basis = Monomial::all_up_to(&p.states, 0, degree);
    let samples = 41usize;
    let dom = &p.decrease_domain[0];
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut rhs: Vec<Vec<f64>> = vec![Vec::new(); p.inputs.len()];
    for k in 0..samples.pow(p.states.len().min(2) as u32) {
        let mut pt = fixed.clone();
        let mut kk = k;
        for (i, &x) in p.states.iter().enumerate() {
            let b = dom.vars().into_iter().find(|b| b.0 == x);
            let (lo, hi) = b.map(|b| (b.1, b.2)).unwrap_or((0.0, 1.0));
            let j = if i < 2 { kk % samples } else { samples / 2 };
            kk /= samples;
            pt.insert(x, lo + (hi - lo) * j as f64 / (samples - 1) as f64);
        }
        // f(x, u) = a(x) + G(x) u: a at u = 0, G columns by unit steps.
        let at = |u: &[f64]| -> Vec<f64> {
            let mut q = pt.clone();
            for (&uv, &val) in p.inputs.iter().zip(u) {
                q.insert(uv, val);
            }
            p.dynamics
                .iter()
                .map(|f| f.eval(&q).unwrap_or(0.0))
                .collect()
        };
        let zero = vec![0.0; p.inputs.len()];
        let a = at(&zero);
        let g: Vec<Vec<f64>> = (0..p.inputs.len())
            .map(|j| {
                let mut e = zero.clone();
                e[j] = 1.0;
                at(&e).iter().zip(&a).map(|(x, y)| x - y).collect()
            })
            .collect();
        let gm = nalgebra::DMatrix::from_fn(p.states.len(), p.inputs.len(), |r, c| g[c][r]);
        let r = nalgebra::DVector::from_iterator(
            p.states.len(),
            target.iter().zip(&a).map(|(t, a)| t - a),
        );
        let Ok(u) = gm.svd(true, true).solve(&r, 1e-12) else {
            return fallback();
        };
        for (j, (_, lo, hi)) in p.u_box.bounds.iter().enumerate() {
            rhs[j].push(u[j].clamp(*lo, *hi));
        }
        rows.push(basis.iter().map(|m| m.eval(&pt).unwrap_or(0.0)).collect());
    }
    fit_controller(p, &basis, &rows, &rhs, &u_mid).unwrap_or_else(fallback)
}

/// Least-squares fit of each input's samples `rhs[j]` on the basis values `rows`, shrunk
/// towards the centre of `U` until the fit stays inside `U`; `None` if a fit fails.
fn fit_controller(
    p: &CsbcProblem,
    basis: &[Monomial],
    rows: &[Vec<f64>],
    rhs: &[Vec<f64>],
    u_mid: &[f64],
) -> Option<Vec<Poly>> {
    let am = nalgebra::DMatrix::from_fn(rows.len(), basis.len(), |r, c| rows[r][c]);
    let svd = am.svd(true, true);
    let mut out = Vec::new();
    for (j, r) in rhs.iter().enumerate() {
        let bv = nalgebra::DVector::from_vec(r.clone());
        match svd.solve(&bv, 1e-12) {
            Ok(theta) => {
                let mut k = Poly::zero();
                for (m, c) in basis.iter().zip(theta.iter()) {
                    k.add_term(m.clone(), c, 1.0);
                }
                // Shrink towards the centre of U until the fit stays inside U.
                let mut shrink = 1.0;
                let mid = Poly::constant(u_mid[j]);
                let mut cand = k.clone();
                while input_violation_one(p, j, &cand, 0.0).is_some() && shrink > 1e-3 {
                    shrink *= 0.8;
                    cand = &mid + &(&k - &mid).scale(shrink);
                }
                out.push(cand);
            }
            Err(_) => return None,
        }
    }
    Some(out)
}
