//! `κ̄` for one controller with one to three SDPs instead of a golden section of seven, and the
//! sampled score that decides between SDP answers.
//!
//! For the barrier `B` an SDP found at some `κ̄₀`, the smallest `c̄` for which sos4 of
//! Lemma 6.1 holds at another `κ̄` is `c̄(κ̄) = max (E[B(x⁺)] − κ̄B − ρ̄‖w‖²/p)` over the
//! decrease domain × `W` × `D`: a maximum of functions affine in `κ̄`, so one sampling of
//! `B` and `E[B⁺] − ρ̄‖w‖²/p` on a grid gives the whole curve, and Theorem 3.3 on it gives
//! the `κ̄` this `B` prefers (no SDP). The SDP is then solved once more at that `κ̄` (its `B`
//! adapts to it), and a third time if the second moved the preferred `κ̄` again by more than
//! [`MOVE`]; the best sampled score wins.
//!
//! The SDP's own `η` and `c̄` are not trusted to compare answers: at high barrier degree an
//! inaccurate solve can claim a small `η` for a barrier that is about constant (`B ≈ β`). The
//! [`Sampled`] score re-reads `η`, `β` and `c̄(κ̄)` from the barrier itself on grids (no proof:
//! what is printed is re-tightened and proved after the search, `crate::tighten`).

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

/// A candidate's constants read off its barrier on grids (normalised to `β = 1`).
pub(super) struct Sampled {
    /// Sampled `max B` on `X0` over sampled `min B` on `Xu`.
    eta: f64,
    /// `ρ̄` over the sampled `β`.
    rho_bar: f64,
    /// `(B, E[B⁺] − ρ̄‖w‖²/p)` over the decrease domain, both divided by the sampled `β`.
    points: Vec<(f64, f64)>,
}

impl Sampled {
    /// Samples `cand`'s barrier (`None`: it cannot be sampled; `η = +∞` when it does not
    /// separate: the sampled minimum on `Xu` is not positive).
    pub(super) fn of(p: &CsbcProblem, cand: &Candidate) -> Option<Sampled> {
        let centring = centring_of(p);
        let q = centred_problem(p, &centring);
        let k: Vec<Poly> = cand
            .controller
            .iter()
            .map(|k| centred_poly(k, &centring))
            .collect();
        let b = &cand.barrier;
        let values = |kind: Kind| -> Option<Vec<f64>> {
            let pts = curve_points(b, b, &domains(&q, kind), true)?;
            Some(pts.into_iter().map(|(v, _)| v).collect())
        };
        let beta = values(Kind::Sos3)?
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let eta = values(Kind::Sos2)?
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max);
        if !(beta > 0.0 && beta.is_finite() && eta.is_finite()) {
            // Not separating on the samples: an infinite score.
            return Some(Sampled {
                eta: f64::INFINITY,
                rho_bar: 0.0,
                points: Vec::new(),
            });
        }
        let (_, ww) = norms(&q);
        // −(ρ̄‖w‖²/p − E[B⁺]) = E[B⁺] − ρ̄‖w‖²/p.
        let r = &expected_next(&q, b, &k) - &ww.scale(cand.sum.rho_bar);
        // The full grid: the score decides between rungs of the degree ladder.
        let points = curve_points(b, &r, &domains(&q, Kind::Sos4), false)?;
        if points.is_empty() {
            return None;
        }
        Some(Sampled {
            eta: eta.max(0.0) / beta,
            rho_bar: cand.sum.rho_bar / beta,
            points: points
                .into_iter()
                .map(|(b, s)| (b / beta, s / beta))
                .collect(),
        })
    }
}

/// `cand`'s sampled score at the `κ̄` its barrier prefers (about what tightening will prove;
/// `None` when it cannot be sampled, `+∞` when it does not separate).
pub(super) fn sampled_score(p: &CsbcProblem, cand: &Candidate) -> Option<f64> {
    let s = Sampled::of(p, cand)?;
    let k = best_kappa(&|kb| score(p, &s, kb), cand.kappa_bar);
    Some(score(p, &s, k))
}

/// Theorem 3.3 on sampled constants at `κ̄`.
fn score(p: &CsbcProblem, s: &Sampled, kappa_bar: f64) -> f64 {
    let sum = SumForm {
        kappa_bar,
        rho_bar: s.rho_bar,
        c_bar: c_bar_at(&s.points, kappa_bar),
    };
    subsystem_bound(p, s.eta, &sum).value
}

/// The `κ̄` that `cand`'s barrier prefers by Theorem 3.3 on its sampled `c̄(κ̄)` curve
/// (`None`: the curve could not be sampled).
pub(super) fn preferred_kappa(p: &CsbcProblem, cand: &Candidate) -> Option<f64> {
    let s = Sampled::of(p, cand)?;
    Some(best_kappa(&|kb| score(p, &s, kb), cand.kappa_bar))
}

/// `−log₁₀(1 − κ̄)`, the scale on which `κ̄` moves are measured.
pub(super) fn level(kappa_bar: f64) -> f64 {
    -(1.0 - kappa_bar).max(1e-300).log10()
}
