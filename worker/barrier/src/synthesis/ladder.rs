//! The degree ladder of the polynomial SOS form (Lemma 6.1 at rising barrier degrees).
//!
//! The controller search runs at a low barrier degree, where each SDP is cheap. With the
//! winning controller fixed, the program is then solved at the configured degree and, while
//! the bound is above the class's target (the per-subsystem share of the network's failure
//! budget, [`super::SynthesisSettings::ladder_target`]), at the next even degrees up to
//! [`LADDER_MAX_DEGREE`]: a rung is kept while its sampled score (the barrier's own constants,
//! [`super::kappa`]) improves by [`LADDER_GAIN`] and its program's largest Gram block stays at
//! most [`LADDER_MAX_GRAM`] (the lifted sos4 of `crate::lemma61` keeps the room's at 28 at
//! degree 12). Every rung's best candidate is returned, lowest degree first, so that the caller
//! can certify the highest and fall back to a lower one if its verification fails. Where the
//! target is still missed (one state), a last rung solves Lemma 6.1 over the centred power
//! family of [`PowerSeed`] (the centre chosen on sampled scores, kept only if tightening proves
//! it better): free SOS barriers stall near 10⁻⁸ of `β` on `X0`, which the family goes below.

use super::{Candidate, Search, SynthesisSettings};
use crate::lemma61::{self, centred_scaling, ControllerForm, PowerSeed};
use crate::problem::Piece;

/// Highest barrier degree the ladder climbs to.
pub const LADDER_MAX_DEGREE: u32 = 12;
/// Largest Gram block side a rung above the configured degree may have.
pub const LADDER_MAX_GRAM: usize = 32;
/// A rung above the configured degree is kept only if its score is below this fraction of
/// the previous rung's.
pub const LADDER_GAIN: f64 = 0.9;
/// The ladder climbs while the score is above this fraction of the target: the sampled score
/// is about what tightening proves, not a bound.
pub const LADDER_SLACK: f64 = 0.5;
/// Solver tolerance of the programs of the rungs: `η` and `c̄` are far below `β = 1`, and the
/// program's own accuracy is their floor.
pub(super) const FINE_TOLERANCE: f64 = 1e-10;

/// The rungs above `found` (whose barrier has the search's degree): the configured degree
/// `configured` (if above), at `found`'s `κ̄`, `1 − 10⁻⁴` and `1 − 10⁻⁶` (where the
/// martingale case of Theorem 3.3 is flat in `κ̄`; tightening re-optimises `κ̄` after the
/// solve), then, while the score is above [`LADDER_SLACK`] times `target`, the next even
/// degrees at the same three `κ̄` (the first: the previous rung's). Returns the best candidate of every rung that solved, `found`
/// first.
pub(super) fn climb(
    search: &mut Search,
    found: Candidate,
    configured: u32,
    target: Option<f64>,
) -> Vec<Candidate> {
    let form = ControllerForm::Fixed(found.controller.clone());
    let start = found.barrier.degree();
    let mut rungs = vec![found];
    let mut degree = start;
    // The cost policy (`super::effort`): whether the job may climb above the configured degree.
    let climbs = search
        .st
        .effort
        .climbs_ladder(search.p.verification_variables());
    loop {
        let top = rungs.last().expect("the first rung");
        let (next, mandatory) = if degree < configured {
            (configured, true)
        } else {
            match target {
                Some(t)
                    if top.score > LADDER_SLACK * t
                        && degree + 2 <= LADDER_MAX_DEGREE
                        && climbs =>
                {
                    (degree + 2, false)
                }
                _ => break,
            }
        };
        degree = next;
        let kappas = [top.kappa_bar, 1.0 - 1e-4, 1.0 - 1e-6];
        let mut settings = search.st.clone();
        settings.barrier_degree = degree;
        settings.solver.tolerance = settings.solver.tolerance.min(FINE_TOLERANCE);
        let best = solve_rung(search, &settings, &form, &kappas, mandatory, None);
        let previous = rungs.last().map_or(f64::INFINITY, |c| c.score);
        match best {
            Some(c) if mandatory || c.score < LADDER_GAIN * previous => rungs.push(c),
            _ => break,
        }
    }
    if let Some(t) = target {
        let top = rungs.last().expect("the first rung");
        if top.score > LADDER_SLACK * t && climbs {
            if let Some(c) = power_rung(search, top, &form) {
                if c.score < top.score {
                    rungs.push(c);
                }
            }
        }
    }
    rungs
}

/// Highest exponent of the power rung: the decrease condition's proof (tightening's `c̄`)
/// of a degree-12 power on the room (`(z, w₁, w₂)`) ran out of its budget; degree 10 is proved
/// in seconds and already reaches 10⁻⁹.
const POWER_MAX_DEGREE: u32 = 10;

/// Sampled scores the power rung's search over the centre spends (no SDP).
const POWER_CENTRE_EVALS: usize = 12;

/// The power family's rung ([`PowerSeed`]) at the top rung's degree: the centre searched over
/// `X0`'s hull by golden section on the sampled score of `((z − c)/s)^d` (`s` the distance
/// from `c` to the nearer end of the decrease domain, so that the power is 1 there), then one
/// program at that centre. One state only (`None` otherwise, or when nothing solved).
fn power_rung(search: &mut Search, top: &Candidate, form: &ControllerForm) -> Option<Candidate> {
    let p = search.p;
    let [x] = p.states[..] else { return None };
    let s = centred_scaling(p);
    let hull = |pieces: &[Piece]| -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for b in pieces.iter().flat_map(|q| q.bounds.iter()) {
            if b.0 == x.name() {
                lo = lo.min(s.to_unit_value(x, b.1));
                hi = hi.max(s.to_unit_value(x, b.2));
            }
        }
        (lo.is_finite() && hi.is_finite() && lo <= hi).then_some((lo, hi))
    };
    let (dlo, dhi) = hull(&p.decrease_domain)?;
    let (ilo, ihi) = hull(&p.initial)?;
    let (ilo, ihi) = (ilo.max(dlo), ihi.min(dhi));
    let degree = top.barrier.degree().clamp(2, POWER_MAX_DEGREE) & !1;
    let seed_at = |c: f64| PowerSeed {
        centre: c,
        scale: (c - dlo).min(dhi - c),
        degree,
    };
    let sampled = |c: f64| -> f64 {
        let seed = seed_at(c);
        if seed.scale.is_nan() || seed.scale <= 0.0 {
            return f64::INFINITY;
        }
        let mut cand = top.clone();
        cand.barrier = seed.poly(x);
        cand.sum.rho_bar = 0.0;
        super::kappa::sampled_score(p, &cand)
            .map(|s| s.score)
            .filter(|v| v.is_finite())
            .unwrap_or(f64::INFINITY)
    };
    let centre = golden_min(&sampled, ilo, ihi, POWER_CENTRE_EVALS);
    let mut settings = search.st.clone();
    settings.barrier_degree = degree;
    settings.solver.tolerance = settings.solver.tolerance.min(FINE_TOLERANCE);
    let seed = seed_at(centre);
    let mut c = solve_rung(search, &settings, form, &[1.0 - 1e-4], true, Some(&seed))?;
    // Kept only if its tightened constants give a better bound (else the certificate would
    // fall back to the program's constants, whose margin floors them far above the free
    // barrier's bound). Sampled constants suffice to compare; `certify` proves the kept one's.
    let found = crate::tighten::Found {
        barrier: &c.barrier,
        controller: &c.controller,
        alpha: c.alpha,
        sdp: c.sum,
        curve: (!c.curve.is_empty()).then_some(&c.curve[..]),
        // Only to compare the rungs: the certificate's constants are verified by `certify`.
        constants: crate::tighten::Constants::Sampled,
    };
    let t = crate::tighten::tighten(p, &crate::centring::centring_of(p), &found).ok()?;
    c.score = super::subsystem_bound(p, t.eta, &t.sum).value;
    (c.score < top.score).then_some(c)
}

/// The point of `[lo, hi]` where `f` is least, by golden section (`evals` evaluations; `f`
/// unimodal there or not, the best point seen is returned).
fn golden_min(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, evals: usize) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    let mut best = if f1 <= f2 { (f1, x1) } else { (f2, x2) };
    for _ in 2..evals {
        if f1 <= f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - r * (b - a);
            f1 = f(x1);
            if f1 < best.0 {
                best = (f1, x1);
            }
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + r * (b - a);
            f2 = f(x2);
            if f2 < best.0 {
                best = (f2, x2);
            }
        }
    }
    best.1
}

/// Variables of the decrease condition's proof.
/// The best candidate of one rung over `kappas` (`None`: none solved, or the program's Gram
/// blocks are above [`LADDER_MAX_GRAM`] on a rung that is not `mandatory`).
fn solve_rung(
    search: &mut Search,
    settings: &SynthesisSettings,
    form: &ControllerForm,
    kappas: &[f64],
    mandatory: bool,
    seed: Option<&PowerSeed>,
) -> Option<Candidate> {
    let mut rung = Search {
        p: search.p,
        st: settings,
        margin: search.margin,
        solves: 0,
        last_failure: String::new(),
        seed: seed.cloned(),
    };
    if !mandatory {
        let lp = lemma61::build(rung.p, form, &rung.params(kappas[0]));
        let gram = lp.prog.grams().iter().map(|g| g.size()).max().unwrap_or(0);
        if gram > LADDER_MAX_GRAM {
            return None;
        }
    }
    let mut best: Option<Candidate> = None;
    for &k in kappas {
        if let Some(c) = rung.evaluate(form, k) {
            if best.as_ref().is_none_or(|b| c.score < b.score) {
                best = Some(c);
            }
        }
    }
    search.solves += rung.solves;
    if best.is_none() {
        search.last_failure = rung.last_failure;
    }
    best
}
