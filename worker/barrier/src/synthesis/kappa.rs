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
use crate::tighten::{best_kappa, c_bar_at, curve_points, domains, norms};
use crate::verify::expected_next;
use smallgain_poly::Poly;

/// A move of `−log₁₀(1 − κ̄)` below which another SDP is not worth its cost.
pub(super) const MOVE: f64 = 0.15;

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
    // A coarse grid: this only picks the κ̄ of the next SDP.
    let pts = curve_points(&cand.barrier, &r, &domains(&q, Kind::Sos4), true)?;
    if pts.is_empty() {
        return None;
    }
    let score = |kb: f64| {
        let c_bar = c_bar_at(&pts, kb);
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
