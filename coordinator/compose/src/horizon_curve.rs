//! The proved network bound as a function of the horizon: Theorem 3.3 (eq. 3.7) recomputed
//! for every `T = 1, …, T_d` from each class's certificate constants, combined exactly as
//! [`network_bound`] combines them.

use super::{network_bound, Class, NetworkBound};
use smallgain_barrier::forms::certificate_bound;
use smallgain_barrier::{CsbcProblem, SynthesisOutcome, SynthesisReport};
use smallgain_model::Case;

/// `(T, proved lower bound on P(satisfy over [0, T)))` for `T = 1, …, case.safety.horizon`.
/// A class whose problem cannot be rebuilt contributes the trivial bound.
pub fn lower_bound_by_horizon(
    case: &Case,
    classes: &[Class],
    reports: &[SynthesisReport],
) -> Vec<(u32, f64)> {
    bound_by_horizon(case, classes, reports)
        .into_iter()
        .map(|(t, b)| (t, b.lower_bound))
        .collect()
}

/// `(T, the proved network bound over [0, T))` for `T = 1, …, case.safety.horizon`: its
/// `upper_bound` keeps the precision of `P(violation)` that `1 − lower_bound` loses.
pub fn bound_by_horizon(
    case: &Case,
    classes: &[Class],
    reports: &[SynthesisReport],
) -> Vec<(u32, NetworkBound)> {
    let problems: Vec<Option<CsbcProblem>> = classes
        .iter()
        .map(|c| CsbcProblem::from_case(case, c.representative).ok())
        .collect();
    (1..=case.safety.horizon)
        .map(|t| {
            let mut case_t = case.clone();
            case_t.safety.horizon = t;
            let reports_t: Vec<SynthesisReport> = reports
                .iter()
                .zip(&problems)
                .map(|(r, p)| {
                    let mut r = r.clone();
                    match (&mut r.outcome, p) {
                        (SynthesisOutcome::Verified { certificate }, Some(p)) => {
                            let mut p = p.clone();
                            p.horizon = t;
                            certificate.bound = certificate_bound(&p, certificate);
                        }
                        (SynthesisOutcome::Verified { .. }, None) => {
                            r.outcome = SynthesisOutcome::NoCertificate {
                                reason: "problem cannot be rebuilt".into(),
                            };
                        }
                        _ => {}
                    }
                    r
                })
                .collect();
            (t, network_bound(&case_t, classes, &reports_t))
        })
        .collect()
}
