//! `κ̄` for one controller with one SDP instead of a golden section of seven, and the
//! sampled score that decides between SDP answers.
//!
//! For the barrier `B` an SDP found at some `κ̄₀`, the smallest `c̄` for which sos4 of
//! Lemma 6.1 holds at another `κ̄` is `c̄(κ̄) = max (E[B(x⁺)] − κ̄B − ρ̄‖w‖²/p)` over the
//! decrease domain × `W` × `D`: a maximum of functions affine in `κ̄`, so one sampling of
//! `B` and `E[B⁺] − ρ̄‖w‖²/p` on a grid gives the whole curve, and Theorem 3.3 on it gives
//! the `κ̄` this `B` prefers (no SDP); tightening proves `B` there (`crate::tighten`, on the
//! same samples: [`Scored::curve`]). Only the warm-started search solves the SDP once more at
//! that `κ̄` (when it moved by more than [`MOVE`]).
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
    /// The sampled `β` (what `points` are divided by).
    beta: f64,
}

/// A candidate's sampled score, the `κ̄` it is at, and the samples it came from.
pub(crate) struct Scored {
    /// Theorem 3.3 on the sampled constants at `kappa_bar`.
    pub(crate) score: f64,
    /// The `κ̄` the barrier prefers on its sampled curve.
    pub(crate) kappa_bar: f64,
    /// The samples `(B, E[B⁺] − ρ̄‖w‖²/p)` of the decrease domain that make the curve (its
    /// upper envelope; not divided by `β`), for tightening to reuse.
    pub(crate) curve: Vec<(f64, f64)>,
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
                beta,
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
            points: upper_envelope(
                points
                    .into_iter()
                    .map(|(b, s)| (b / beta, s / beta))
                    .collect(),
            ),
            beta,
        })
    }
}

/// `cand`'s sampled score at the `κ̄` its barrier prefers by Theorem 3.3 on its sampled
/// `c̄(κ̄)` curve (about what tightening will prove), that `κ̄` and the curve's samples;
/// `None` when it cannot be sampled, a score of `+∞` when it does not separate.
pub(super) fn sampled_score(p: &CsbcProblem, cand: &Candidate) -> Option<Scored> {
    let s = Sampled::of(p, cand)?;
    let k = best_kappa(&|kb| score(p, &s, kb), cand.kappa_bar);
    Some(Scored {
        score: score(p, &s, k),
        kappa_bar: k,
        curve: s
            .points
            .iter()
            .map(|&(b, v)| (b * s.beta, v * s.beta))
            .collect(),
    })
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

/// `−log₁₀(1 − κ̄)` of the reference `κ̄` of [`upper_envelope`] (with `κ̄ = 0` and `1`):
/// spread over the range [`best_kappa`] searches.
const REFERENCE_LEVELS: [f64; 12] = [0.3, 0.6, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0];

/// Samples `(B_i, S_i)` with the same curve `c̄(κ̄) = max(0, max_i S_i − κ̄ B_i)` on
/// `κ̄ ∈ [0, 1]` as all of them, and few: the lines `κ̄ ↦ S_i − κ̄ B_i` that are highest at
/// some reference `κ̄` ([`REFERENCE_LEVELS`]), whose maximum `R` is below the curve, and the
/// samples whose line rises above `R` somewhere (`R − line` is piecewise linear, so at one of
/// `R`'s corners or ends). Each of the some seventy `κ̄` that [`best_kappa`] tries then
/// costs a few lines instead of thousands of samples; two passes over the samples, no sort
/// of them.
fn upper_envelope(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let value = |(b, s): (f64, f64), k: f64| s - k * b;
    let Some(&first) = points.first() else {
        return points;
    };
    let mut ks = [0.0; REFERENCE_LEVELS.len() + 2];
    for (k, l) in ks[1..].iter_mut().zip(REFERENCE_LEVELS) {
        *k = 1.0 - 10f64.powf(-l);
    }
    ks[REFERENCE_LEVELS.len() + 1] = 1.0;
    // One pass: the highest line at each reference κ̄.
    let mut refs = [first; REFERENCE_LEVELS.len() + 2];
    let mut tops = ks.map(|k| value(first, k));
    for &q in &points {
        for ((top, line), &k) in tops.iter_mut().zip(refs.iter_mut()).zip(&ks) {
            let v = value(q, k);
            if v > *top {
                *top = v;
                *line = q;
            }
        }
    }
    let hull = lines_hull(&mut refs);
    // R's corners in [0, 1] and the ends, with R there.
    let mut corners = vec![0.0, 1.0];
    corners.extend(
        hull.windows(2)
            .map(|w| crossing(w[0], w[1]))
            .filter(|x| (0.0..=1.0).contains(x)),
    );
    let top = |k: f64| {
        hull.iter()
            .map(|&q| value(q, k))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let corners: Vec<(f64, f64)> = corners.into_iter().map(|k| (k, top(k))).collect();
    let above = |q: (f64, f64)| corners.iter().any(|&(k, r)| value(q, k) > r);
    let mut out = hull.clone();
    out.extend(points.into_iter().filter(|&q| above(q)));
    out
}

/// The upper envelope on `κ̄ ∈ [0, 1]` of the lines `S − κ̄B` of `lines` (sorted in place), by
/// increasing slope `−B` (the monotone chain).
fn lines_hull(lines: &mut [(f64, f64)]) -> Vec<(f64, f64)> {
    let value = |(b, s): (f64, f64), k: f64| s - k * b;
    // Slope −B ascending (B descending); of equal B only the highest S is kept.
    lines.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for &q in lines.iter() {
        if hull.last().is_some_and(|l: &(f64, f64)| l.0 == q.0) {
            continue;
        }
        // The last line is dropped while the new one beats it from where it starts to win
        // over its predecessor (the new line's slope is larger: it wins from there on).
        while let Some(&last) = hull.last() {
            let start = match hull.len().checked_sub(2).map(|i| hull[i]) {
                Some(prev) => crossing(prev, last).max(0.0),
                None => 0.0,
            };
            if start <= 1.0 && value(q, start) >= value(last, start) {
                hull.pop();
            } else {
                break;
            }
        }
        // The newest line has the largest slope: it is on the envelope somewhere in [0, 1]
        // exactly when it is at κ̄ = 1, where the last kept line is.
        if hull
            .last()
            .is_none_or(|&last| value(q, 1.0) >= value(last, 1.0))
        {
            hull.push(q);
        }
    }
    hull
}

/// The `κ̄` where two lines `S − κ̄B` of different `B` meet.
fn crossing(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.1 - b.1) / (a.0 - b.0)
}

/// `−log₁₀(1 − κ̄)`, the scale on which `κ̄` moves are measured.
pub(super) fn level(kappa_bar: f64) -> f64 {
    -(1.0 - kappa_bar).max(1e-300).log10()
}

#[cfg(test)]
mod tests {
    use super::{lines_hull, upper_envelope};
    use crate::tighten::c_bar_at;

    /// The envelope gives the same `c̄(κ̄)` as all samples, on random clouds (with repeated
    /// `B`) at κ̄ across `[0, 1]`, and keeps few of them.
    #[test]
    fn the_envelope_keeps_the_curve() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for round in 0..50 {
            let n = 1 + round * 40;
            let points: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let b = if i % 7 == 0 { 0.5 } else { 2.0 * next() };
                    (b, b * (0.5 + 0.5 * next()) + 0.1 * next() - 0.05)
                })
                .collect();
            let few = upper_envelope(points.clone());
            let hull = lines_hull(&mut points.clone());
            assert!(!few.is_empty() && !hull.is_empty());
            for j in 0..=200 {
                let k = j as f64 / 200.0;
                let all = c_bar_at(&points, k);
                for (what, kept) in [("envelope", &few), ("hull", &hull)] {
                    let v = c_bar_at(kept, k);
                    assert!(
                        (all - v).abs() <= 1e-12,
                        "{what}, round {round}, κ̄ = {k}: {all} vs {v}"
                    );
                }
            }
        }
    }
}
