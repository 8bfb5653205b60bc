//! Tightening after the solve: for the barrier `B` and controller the SOS program found, the
//! tightest constants of Definition 3.2 that the independent verifier proves, in centred
//! coordinates ([`crate::centring`]), and Theorem 3.3's bound from them alone (so neither the
//! program's margins nor its solver tolerance enter the bound).
//!
//! 1. sos1: the proved minimum `m₁` of `B − α‖h‖²` on the decrease domain; if it is below a
//!    small slack, `B` is shifted up by a constant (which keeps sos4's form: `c̄` absorbs
//!    `(1 − κ̄)·shift`).
//! 2. sos3: the proved minimum `β₀` of `B` on `Xu`; `B` is divided by it (times `1 + 10⁻⁸`),
//!    so that `β = 1` again and the printed, rounded `B` still satisfies `B ≥ 1` on `Xu`.
//! 3. sos2: `η` = the proved maximum of `B` on `X0` (plus the slack of its proof).
//! 4. sos4: for each `κ̄`, `c̄(κ̄)` = the maximum of `E[B(x⁺)] − κ̄B − ρ̄‖w‖²/p` over the decrease
//!    domain × `W` × `D`; `κ̄` is chosen on sampled values of `c̄(κ̄)` to minimise Theorem 3.3,
//!    then `c̄` at that `κ̄` is proved.
//!
//! With [`Constants::Proved`] every constant is a rigorous bound from interval branch and bound
//! plus a slack `δ` (the room that re-proving the condition with margin 0 needs): `smallgain
//! verify` re-proves each condition with exactly these constants. `δ` is `10⁻⁴` of the value,
//! or `10⁻¹³` of the polynomial's magnitude on its domain if larger, and grows fourfold when a
//! proof does not close. With [`Constants::Sampled`] each minimum is the sampled one with the
//! first attempt's slack `δ`, unproved: the caller's verification is then the one proof of
//! each condition (the same branch and bound that the first attempt would have run), and the
//! caller tightens again with proved constants where that verification fails.

use super::centring::{centred_poly, centred_problem, CentredAxis};
use super::definition32::{self, Kind};
use super::problem::CsbcProblem;
use super::sum_to_max::SumForm;
use super::synthesis::subsystem_bound;
use super::verify::expected_next;
use smallgain_poly::{Poly, Var};
use smallgain_verify::{prove_at_least, sample_min, BnbOptions, BoxDomain, Verdict};
use std::time::Duration;

pub(crate) mod sample;

/// The proved constants of a barrier (centred coordinates, `β = 1`).
#[derive(Clone, Debug)]
pub struct Tightened {
    /// `B(z)` after the shift and normalisation (exact `f64` coefficients).
    pub barrier: Poly,
    /// Proved `η`.
    pub eta: f64,
    /// `α` (the program's, scaled with `B`).
    pub alpha: f64,
    /// The sum form with the chosen `κ̄` and the proved `c̄` (`ρ̄` scaled with `B`).
    pub sum: SumForm,
}

/// Why tightening failed (the caller falls back to the program's constants).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TightenError {
    /// A minimum could not be proved within the budget.
    #[error("tightening: no proved bound for {0}")]
    NotProved(String),
    /// `B` is not positive on the unsafe set.
    #[error("tightening: B is not positive on the unsafe set (proved minimum {0:.3e})")]
    NotSeparating(f64),
}

/// How [`tighten`] makes its constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constants {
    /// Each minimum proved by branch and bound as it is taken.
    Proved,
    /// Each minimum sampled (grid, Newton polish) with the slack of a first proof attempt, not
    /// proved: only for a caller that verifies the certificate and falls back to
    /// [`Constants::Proved`] when the verification fails.
    Sampled,
}

/// A proved lower bound of a polynomial on a box, with the slack its proof had.
#[derive(Clone, Copy, Debug)]
struct Min {
    lower: f64,
    delta: f64,
}

/// Grid points per axis for sampling a condition on a box of `dim` used axes.
pub(crate) fn grid_for(dim: usize) -> usize {
    match dim {
        0 | 1 => 201,
        2 => 41,
        3 => 17,
        _ => 9,
    }
}

/// The sampled minimum of `poly` on `domain` (`None` if it cannot be sampled), the grid's
/// lowest points polished with `refine`.
fn sampled_min_with(poly: &Poly, domain: &[(Var, f64, f64)], refine: bool) -> Option<f64> {
    let dom = BoxDomain::new(domain.to_vec()).ok()?;
    let s = sample_min(poly, &dom, grid_for(dom.dim()), refine).ok()?;
    s.min_value.is_finite().then_some(s.min_value)
}

/// The sampled (and polished) minimum of `poly` on `domain`.
fn sampled_min(poly: &Poly, domain: &[(Var, f64, f64)]) -> Option<f64> {
    sampled_min_with(poly, domain, true)
}

/// A proved lower bound of `poly` on `domain`: `poly ≥ m − δ` proved by branch and bound, `m`
/// the sampled minimum (see the module documentation for `δ`). The candidate `m` comes from
/// the fast sampler ([`sample::lowest`]: a grid over the axes `poly` uses, polished by Newton
/// steps); if no proof closes from it, from the verifier's refined sampling, as before. Either
/// way only the branch-and-bound proof makes the constant.
fn proved_min(poly: &Poly, domain: &[(Var, f64, f64)], seconds: f64) -> Option<Min> {
    let dom = BoxDomain::new(domain.to_vec()).ok()?;
    if let Some((m, scale)) = sample::lowest(poly, domain, grid_for) {
        if let Some(out) = prove_from(poly, &dom, m, scale, seconds) {
            return Some(out);
        }
    }
    let m = sampled_min(poly, domain)?;
    // Only a magnitude for the slack's floor: the grid's maximum, unpolished.
    let top = -sampled_min_with(&poly.scale(-1.0), domain, false)?;
    prove_from(poly, &dom, m, m.abs().max(top.abs()), seconds)
}

/// The relative slack of a first proof; it grows fourfold per proof that does not close.
const FIRST_REL_SLACK: f64 = 1e-4;

/// The slack `δ` of a proof of `poly ≥ m − δ` at relative slack `rel` (`scale`: a magnitude of
/// `poly` on the box, whose `10⁻¹³` is the floor).
fn slack(m: f64, scale: f64, rel: f64) -> f64 {
    (rel * m.abs()).max((1e-13 * scale).max(1e-300))
}

/// The slack `δ` of a first proof of `poly ≥ m − δ` (`scale`: a magnitude of `poly` on the box).
fn first_slack(m: f64, scale: f64) -> f64 {
    slack(m, scale, FIRST_REL_SLACK)
}

/// [`proved_min`] from the candidate minimum `m` (`scale`: a magnitude of `poly` on the box).
fn prove_from(poly: &Poly, dom: &BoxDomain, mut m: f64, scale: f64, seconds: f64) -> Option<Min> {
    let mut rel = FIRST_REL_SLACK;
    // A slack too tight to prove costs its whole time limit: the first attempts get a short
    // one (doubling up to `seconds`), so a proof that needs a wider slack is reached fast.
    let mut limit = seconds.min(0.125);
    for _ in 0..8 {
        let opts = BnbOptions {
            time_limit: Some(Duration::from_secs_f64(limit)),
            ..Default::default()
        };
        limit = (2.0 * limit).min(seconds);
        let delta = slack(m, scale, rel);
        match prove_at_least(poly, dom, m - delta, &opts) {
            Ok(Verdict::Proved {
                min_lower_bound, ..
            }) => {
                return Some(Min {
                    lower: min_lower_bound.min(m),
                    delta,
                })
            }
            // The sampled minimum was too high: start again from the counterexample.
            Ok(Verdict::Refuted { value, .. }) if value.is_finite() && value < m => m = value,
            _ => rel *= 4.0,
        }
    }
    None
}

/// Whether `poly ≥ 0` is proved on `domain` (branch and bound, 5 s).
fn proved_nonneg(poly: &Poly, domain: &[(Var, f64, f64)]) -> bool {
    let opts = BnbOptions {
        time_limit: Some(Duration::from_secs(5)),
        ..Default::default()
    };
    BoxDomain::new(domain.to_vec()).is_ok_and(|dom| {
        matches!(
            prove_at_least(poly, &dom, 0.0, &opts),
            Ok(Verdict::Proved { .. })
        )
    })
}

/// The conditions of one kind with their product domains.
pub(crate) fn domains(q: &CsbcProblem, kind: Kind) -> Vec<Vec<(Var, f64, f64)>> {
    definition32::conditions(q)
        .into_iter()
        .filter(|d| d.kind == kind)
        .map(|d| d.boxes(q).iter().flat_map(|b| b.vars()).collect())
        .collect()
}

/// The smallest minimum over several domains, proved or sampled as `how` says (`Err` if one
/// is not proved; a domain the sampler cannot grid is proved).
fn min_over(
    poly: &Poly,
    doms: &[Vec<(Var, f64, f64)>],
    what: &str,
    how: Constants,
) -> Result<Min, TightenError> {
    let mut out: Option<Min> = None;
    for d in doms {
        let sampled = match how {
            Constants::Sampled => sample::lowest(poly, d, grid_for),
            Constants::Proved => None,
        };
        let m = match sampled {
            // The bound the verification will have to prove, `m − δ`, with `δ` more room.
            Some((m, scale)) => {
                let delta = first_slack(m, scale);
                #[cfg(test)]
                let m = if tests::SPOIL_SAMPLED.get() {
                    m + 0.5 * m.abs() + 1e-3
                } else {
                    m
                };
                Min {
                    lower: m - delta,
                    delta,
                }
            }
            None => proved_min(poly, d, 5.0).ok_or_else(|| TightenError::NotProved(what.into()))?,
        };
        if out.is_none_or(|o| m.lower < o.lower) {
            out = Some(m);
        }
    }
    out.ok_or_else(|| TightenError::NotProved(format!("{what} (no set)")))
}

/// `‖h‖²` and `‖w‖²/p` of a problem (centred: `h` is already composed).
pub(crate) fn norms(q: &CsbcProblem) -> (Poly, Poly) {
    let hh = q.outputs.iter().fold(Poly::zero(), |a, h| &a + &h.pow(2));
    let pdim = q.internal.len().max(1) as f64;
    let ww = q
        .internal
        .iter()
        .fold(Poly::zero(), |a, &w| &a + &Poly::var(w).pow(2))
        .scale(1.0 / pdim);
    (hh, ww)
}

/// A barrier an SOS program found, for [`tighten`].
pub struct Found<'a> {
    /// `B` in centred coordinates.
    pub barrier: &'a Poly,
    /// The controller in user units.
    pub controller: &'a [Poly],
    /// The program's `α`.
    pub alpha: f64,
    /// The program's sum form.
    pub sdp: SumForm,
    /// Samples `(B, E[B⁺] − ρ̄‖w‖²/p)` of `B` on the sos4 domain already taken (with the
    /// program's `ρ̄`; any subset with the same upper envelope over `κ̄ ∈ [0, 1]`), or `None`
    /// to sample here. They only choose `κ̄`.
    pub curve: Option<&'a [(f64, f64)]>,
    /// Proved or sampled constants.
    pub constants: Constants,
}

/// The proved constants for `found`'s barrier and controller: see the module documentation.
pub fn tighten(
    p: &CsbcProblem,
    centring: &[CentredAxis],
    found: &Found,
) -> Result<Tightened, TightenError> {
    let Found {
        barrier,
        controller,
        alpha,
        sdp,
        curve: sampled,
        constants: how,
    } = *found;
    let q = centred_problem(p, centring);
    let k: Vec<Poly> = controller
        .iter()
        .map(|k| centred_poly(k, centring))
        .collect();
    let (hh, ww) = norms(&q);
    let decrease = domains(&q, Kind::Sos1);
    // sos1: shift B up where B − α‖h‖² is not comfortably positive.
    let m1 = min_over(&(barrier - &hh.scale(alpha)), &decrease, "sos1", how)?;
    let mut shift = (m1.delta - m1.lower).max(0.0);
    // Outside X (the exit obligation, crate::exit): B ≥ 0 with the same room. B is SOS by
    // construction, so this shift is of the order of the solver's rounding.
    if let Some(doms) = crate::exit::outside_boxes(&q, barrier) {
        // Proved non-negative as it is: no shift (the slack δ below is relative to B's size on
        // the far slabs, which at degree 12 is astronomically larger than B near X).
        if !doms.iter().all(|d| proved_nonneg(barrier, d)) {
            if let Ok(m0) = min_over(barrier, &doms, "B outside X", Constants::Proved) {
                shift = shift.max(m0.delta - m0.lower);
            }
        }
    }
    let shifted = barrier + &Poly::constant(shift);
    // sos3: normalise to β = 1.
    let m3 = min_over(&shifted, &domains(&q, Kind::Sos3), "sos3", how)?;
    if m3.lower <= 0.0 {
        return Err(TightenError::NotSeparating(m3.lower));
    }
    let scale = (1.0 + 1e-8) / m3.lower;
    let b = shifted.scale(scale);
    let alpha = alpha * scale * (1.0 - 1e-12);
    let rho_bar = sdp.rho_bar * scale;
    // sos2: η = max B on X0.
    let m2 = min_over(&b.scale(-1.0), &domains(&q, Kind::Sos2), "sos2", how)?;
    let eta = (-m2.lower + m2.delta).max(0.0);
    // sos4: R = ρ̄‖w‖²/p − E[B⁺]; c̄(κ̄) = −min(κ̄B + R).
    let r = &ww.scale(rho_bar) - &expected_next(&q, &b, &k);
    let sos4 = domains(&q, Kind::Sos4);
    // c̄(κ̄) = max (−R − κ̄B) over one grid sampling of (B, −R): a maximum of functions
    // affine in κ̄, so the κ̄ search costs no further polynomial evaluation. Samples of the
    // found barrier map to the shifted, scaled one as `(s·(B + shift), s·(S + shift))`
    // (E[B⁺ + shift] = E[B⁺] + shift, and ρ̄ scales with B), which keeps their envelope.
    let curve = match sampled {
        Some(pts) => Some(
            pts.iter()
                .map(|&(bv, sv)| (scale * (bv + shift), scale * (sv + shift)))
                .collect(),
        ),
        None => curve_points(&b, &r.scale(-1.0), &sos4, false),
    };
    let sampled_c = |kb: f64| -> f64 {
        curve
            .as_ref()
            .map_or(f64::INFINITY, |pts| c_bar_at(pts, kb))
    };
    let score = |kb: f64| {
        let c = sampled_c(kb);
        if !c.is_finite() {
            return f64::INFINITY;
        }
        let s = SumForm {
            kappa_bar: kb,
            rho_bar,
            c_bar: c,
        };
        subsystem_bound(p, eta, &s).value
    };
    // The sampled best κ̄ and the program's, each proved; the better proved bound wins. The
    // grid's c̄ is a lower bound of the proved one (grid points lie in the domain), so the
    // program's κ̄ is not proved when its sampled bound already does not beat the proved one.
    let mut best: Option<(f64, SumForm)> = None;
    let chosen = best_kappa(&score, sdp.kappa_bar);
    for kappa_bar in [chosen, sdp.kappa_bar] {
        if best.is_some_and(|(v, s)| kappa_bar == s.kappa_bar || score(kappa_bar) >= v) {
            continue;
        }
        let poly = &b.scale(kappa_bar) + &r;
        let Ok(m4) = min_over(&poly, &sos4, "sos4", how) else {
            continue;
        };
        let s = SumForm {
            kappa_bar,
            rho_bar,
            c_bar: (-m4.lower + m4.delta).max(0.0),
        };
        let v = subsystem_bound(p, eta, &s).value;
        if best.is_none_or(|b| v < b.0) {
            best = Some((v, s));
        }
    }
    let (_, sum) = best.ok_or_else(|| TightenError::NotProved("sos4".into()))?;
    Ok(Tightened {
        barrier: b,
        eta,
        alpha,
        sum,
    })
}

/// `(B, S)` at the grid points ([`grid_for`] per axis, about half as many with `coarse`) of
/// every domain: the samples of a
/// curve `c̄(κ̄) = max (S − κ̄B)` ([`c_bar_at`]). `None`: a domain cannot be sampled (too
/// many points, a variable missing) or a value is not finite.
pub(crate) fn curve_points(
    b: &Poly,
    s: &Poly,
    doms: &[Vec<(Var, f64, f64)>],
    coarse: bool,
) -> Option<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for d in doms {
        let dom = BoxDomain::new(d.clone()).ok()?;
        let vars = dom.vars();
        let (tb, ts) = (sample::Terms::new(b, &vars)?, sample::Terms::new(s, &vars)?);
        let axes = dom.axes();
        let n = if coarse {
            grid_for(axes.len()).div_ceil(2)
        } else {
            grid_for(axes.len())
        };
        let total = n.checked_pow(axes.len() as u32)?;
        if total > 1_000_000 {
            return None;
        }
        let coords: Vec<Vec<f64>> = axes
            .iter()
            .map(|&(_, lo, hi)| {
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect()
            })
            .collect();
        let (vb, vs) = (tb.eval_grid(&coords), ts.eval_grid(&coords));
        out.extend(vb.into_iter().zip(vs));
    }
    out.iter()
        .all(|(b, s)| b.is_finite() && s.is_finite())
        .then_some(out)
}

/// `max(0, max_i (S_i − κ̄ B_i))` over the samples of [`curve_points`].
pub(crate) fn c_bar_at(points: &[(f64, f64)], kappa_bar: f64) -> f64 {
    points
        .iter()
        .map(|&(b, s)| s - kappa_bar * b)
        .fold(0.0, f64::max)
}

/// `κ̄` minimising `score`: a grid in `l = −log₁₀(1 − κ̄)` over `[0.3, 12]` and the program's
/// `κ̄`, then golden-section refinement between the best point's neighbours.
pub(crate) fn best_kappa(score: &dyn Fn(f64) -> f64, sdp_kappa: f64) -> f64 {
    let to_k = |l: f64| 1.0 - 10f64.powf(-l);
    let ls: Vec<f64> = (0..=47).map(|i| 0.3 + 0.25 * i as f64).collect();
    let mut best = (score(sdp_kappa), sdp_kappa);
    let mut best_i = None;
    for (i, &l) in ls.iter().enumerate() {
        let v = score(to_k(l));
        if v < best.0 {
            best = (v, to_k(l));
            best_i = Some(i);
        }
    }
    let Some(i) = best_i else {
        return best.1;
    };
    let (mut a, mut b) = (ls[i.saturating_sub(1)], ls[(i + 1).min(ls.len() - 1)]);
    let g = 0.618_033_988_749_895;
    for _ in 0..12 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        let (f1, f2) = (score(to_k(x1)), score(to_k(x2)));
        for (f, x) in [(f1, x1), (f2, x2)] {
            if f < best.0 {
                best = (f, to_k(x));
            }
        }
        if f1 <= f2 {
            b = x2;
        } else {
            a = x1;
        }
    }
    best.1
}

#[cfg(test)]
pub(crate) mod tests {
    use std::cell::Cell;

    thread_local! {
        /// Makes [`super::Constants::Sampled`] constants too tight (each sampled minimum raised
        /// by half its size and 10⁻³), so that the verification refutes them: the fallback's test.
        pub(crate) static SPOIL_SAMPLED: Cell<bool> = const { Cell::new(false) };
    }
}
