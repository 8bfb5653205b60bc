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
//! can certify the highest and fall back to a lower one if its verification fails.

use super::{Candidate, Search, SynthesisSettings};
use crate::lemma61::{self, ControllerForm};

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
        .climbs_ladder(verification_variables(search));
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
        let best = solve_rung(search, &settings, &form, &kappas, mandatory);
        let previous = rungs.last().map_or(f64::INFINITY, |c| c.score);
        match best {
            Some(c) if mandatory || c.score < LADDER_GAIN * previous => rungs.push(c),
            _ => break,
        }
    }
    rungs
}

/// Variables of the decrease condition's proof.
fn verification_variables(search: &Search) -> usize {
    let p = search.p;
    p.states.len() + p.internal.len() + p.uncertain.len()
}

/// The best candidate of one rung over `kappas` (`None`: none solved, or the program's Gram
/// blocks are above [`LADDER_MAX_GRAM`] on a rung that is not `mandatory`).
fn solve_rung(
    search: &mut Search,
    settings: &SynthesisSettings,
    form: &ControllerForm,
    kappas: &[f64],
    mandatory: bool,
) -> Option<Candidate> {
    let mut rung = Search {
        p: search.p,
        st: settings,
        margin: search.margin,
        solves: 0,
        last_failure: String::new(),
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
