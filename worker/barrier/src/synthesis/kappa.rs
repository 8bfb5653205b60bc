//! `κ̄` for one controller with one to three SDPs instead of a golden section of seven.
//!
//! For the barrier `B` an SDP found at some `κ̄₀`, the smallest `c̄` for which sos4 of
//! Lemma 6.1 holds at another `κ̄` is `c̄(κ̄) = max (E[B(x⁺)] − κ̄B − ρ̄‖w‖²/p)` over the
//! decrease domain × `W` × `D`: a maximum of functions affine in `κ̄`, so one sampling of
//! `B` and `E[B⁺] − ρ̄‖w‖²/p` on a grid gives the whole curve, and Theorem 3.3 on it gives
//! the `κ̄` this `B` prefers (no SDP). The SDP is then solved once more at that `κ̄` (its `B`
//! adapts to it), and a third time if the second moved the preferred `κ̄` again by more than
//! [`MOVE`]; the best SDP score wins. The bound is only a search score here: what is printed
//! is re-tightened and proved after the search (`crate::tighten`).

use super::{subsystem_bound, Candidate};
use crate::centring::{centred_poly, centred_problem, centring_of};
use crate::definition32::Kind;
use crate::problem::CsbcProblem;
use crate::sum_to_max::SumForm;
use crate::tighten::{best_kappa, domains, norms};
use crate::verify::expected_next;
use smallgain_poly::Poly;
use smallgain_verify::{BoxDomain, CompiledPoly};

/// A move of `−log₁₀(1 − κ̄)` below which another SDP is not worth its cost.
pub(super) const MOVE: f64 = 0.15;

/// Grid points per axis of the sampled curve (by the domain's dimension).
fn grid(dim: usize) -> usize {
    match dim {
        0 | 1 => 101,
        2 => 31,
        3 => 13,
        _ => 7,
    }
}

/// `(B, E[B⁺] − ρ̄‖w‖²/p)` at the grid points of one sos4 domain.
fn samples(b: &CompiledPoly, r: &CompiledPoly, dom: &BoxDomain, out: &mut Vec<(f64, f64)>) {
    let axes = dom.axes();
    let n = grid(axes.len());
    let total = n.checked_pow(axes.len() as u32).unwrap_or(usize::MAX);
    if total > 200_000 {
        return;
    }
    let mut x = vec![0.0; axes.len()];
    for k in 0..total {
        let mut kk = k;
        for (a, &(_, lo, hi)) in axes.iter().enumerate() {
            let j = kk % n;
            kk /= n;
            x[a] = lo + (hi - lo) * j as f64 / (n - 1) as f64;
        }
        out.push((b.eval(&x), r.eval(&x)));
    }
}

/// The `κ̄` that `cand`'s barrier prefers by Theorem 3.3 on its sampled `c̄(κ̄)` curve
/// (`None`: the curve could not be sampled).
pub(super) fn preferred_kappa(p: &CsbcProblem, cand: &Candidate) -> Option<f64> {
    let centring = centring_of(p);
    let q = centred_problem(p, &centring);
    let k: Vec<Poly> = cand
        .controller
        .iter()
        .map(|k| centred_poly(k, &centring))
        .collect();
    let (_, ww) = norms(&q);
    // −(ρ̄‖w‖²/p − E[B⁺]) = E[B⁺] − ρ̄‖w‖²/p.
    let r = &expected_next(&q, &cand.barrier, &k) - &ww.scale(cand.sum.rho_bar);
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for d in domains(&q, Kind::Sos4) {
        let dom = BoxDomain::new(d).ok()?;
        let vars = dom.vars();
        let cb = CompiledPoly::new(&cand.barrier, &vars).ok()?;
        let cr = CompiledPoly::new(&r, &vars).ok()?;
        samples(&cb, &cr, &dom, &mut pts);
    }
    if pts.is_empty() || pts.iter().any(|(b, r)| !b.is_finite() || !r.is_finite()) {
        return None;
    }
    let score = |kb: f64| {
        let c_bar = pts.iter().map(|&(b, r)| r - kb * b).fold(0.0, f64::max);
        let s = SumForm {
            kappa_bar: kb,
            rho_bar: cand.sum.rho_bar,
            c_bar,
        };
        subsystem_bound(p, cand.eta, &s).value
    };
    Some(best_kappa(&score, cand.kappa_bar))
}

/// `−log₁₀(1 − κ̄)`, the scale on which `κ̄` moves are measured.
pub(super) fn level(kappa_bar: f64) -> f64 {
    -(1.0 - kappa_bar).max(1e-300).log10()
}
