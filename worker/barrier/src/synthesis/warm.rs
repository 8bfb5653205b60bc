//! The controller search warm-started from a solved neighbour: the controller and `κ̄` of a
//! subsystem whose parameters are close (chosen by the coordinator, carried in the job's
//! settings, so the job stays a pure function of its content) are the start, `κ̄` is refined
//! on the sampled curve ([`super::kappa`]) and a short pattern search with steps a quarter of
//! the cold search's runs within [`WARM_SOLVES`] SDPs in total.

use super::{input_violation, Candidate, Search};
use crate::lemma61::ControllerForm;
use crate::problem::poly_range;
use serde::{Deserialize, Serialize};
use smallgain_poly::{Monomial, Poly};

/// A start for the controller search taken from a solved neighbour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmStart {
    /// `coefficients[j][m]`: the coefficient of the `m`-th monomial of the states up to the
    /// controller degree (graded order of `Monomial::all_up_to`) in input `j`'s controller.
    pub coefficients: Vec<Vec<f64>>,
    /// The neighbour's `κ̄` (the SDP's, before tightening).
    pub kappa_bar: f64,
}

impl WarmStart {
    /// The warm start of a solved controller (`None` if it has a monomial outside the basis of
    /// `states` up to `degree`).
    pub fn of(
        controller: &[Poly],
        states: &[smallgain_poly::Var],
        degree: u32,
        kappa_bar: f64,
    ) -> Option<WarmStart> {
        let basis = Monomial::all_up_to(states, 0, degree);
        let coefficients: Vec<Vec<f64>> = controller
            .iter()
            .map(|k| basis.iter().map(|m| k.coeff(m)).collect())
            .collect();
        let back: Vec<Poly> = coefficients.iter().map(|r| to_poly(&basis, r)).collect();
        let exact = back.iter().zip(controller).all(|(a, b)| a == b);
        (exact && kappa_bar.is_finite()).then_some(WarmStart {
            coefficients,
            kappa_bar,
        })
    }
}

/// SDPs the warm-started search spends at most (the starts, a `κ̄` refinement, probes).
pub const WARM_SOLVES: usize = 5;
/// Starts the warm-started search compares at most.
pub const WARM_STARTS: usize = 2;

fn to_poly(basis: &[Monomial], row: &[f64]) -> Poly {
    let mut k = Poly::zero();
    for (m, c) in basis.iter().zip(row) {
        k.add_term(m.clone(), c, 1.0);
    }
    k
}

/// The controllers of coefficients `theta[j][m]` (input `j`, `basis[m]`).
pub(super) fn to_polys(basis: &[Monomial], theta: &[Vec<f64>]) -> Vec<Poly> {
    theta.iter().map(|r| to_poly(basis, r)).collect()
}

/// The coordinate probes of the controller searches around `theta`.
pub(super) struct Probe<'a> {
    /// The controller's monomials.
    pub basis: &'a [Monomial],
    /// The step of each coefficient.
    pub steps: &'a [Vec<f64>],
    /// `κ̄` of the probes' SDPs.
    pub kappa: f64,
    /// The search's total SDP budget (`s.solves` never passes it).
    pub budget: usize,
}

impl Probe<'_> {
    /// One sweep of coordinate probes: for each coefficient, `+step` then `−step`, keeping the
    /// first that improves the score by more than `10⁻⁹` (it moves `theta` and `best`).
    /// Stops when the budget is spent. Returns whether some probe improved.
    pub(super) fn sweep(
        &self,
        s: &mut Search,
        theta: &mut Vec<Vec<f64>>,
        best: &mut Candidate,
    ) -> bool {
        let mut improved = false;
        for j in 0..theta.len() {
            for m in 0..self.basis.len() {
                for dir in [1.0, -1.0] {
                    if s.solves >= self.budget {
                        return improved;
                    }
                    let mut th = theta.clone();
                    th[j][m] += dir * self.steps[j][m];
                    let form = ControllerForm::Fixed(to_polys(self.basis, &th));
                    if let Some(c) = s.evaluate(&form, self.kappa) {
                        if c.score < best.score - 1e-9 {
                            *best = c;
                            *theta = th;
                            improved = true;
                            break;
                        }
                    }
                }
            }
        }
        improved
    }
}

/// The warm-started search (`None`: no start is usable here, e.g. each leaves `U` or its SDP
/// fails; the caller falls back to the cold search): the best of the first [`WARM_STARTS`]
/// starts at their own `κ̄` (neighbouring rooms can sit in different basins of the
/// controller's landscape), one `κ̄` refinement, then coordinate probes.
pub(super) fn warm_search(s: &mut Search, warm: &[WarmStart]) -> Option<Candidate> {
    let p = s.p;
    let basis = Monomial::all_up_to(&p.states, 0, s.st.controller_degree);
    let polys = |th: &Vec<Vec<f64>>| -> Vec<Poly> { to_polys(&basis, th) };
    let budget = s.solves + WARM_SOLVES;
    let mut found: Option<(Candidate, Vec<Vec<f64>>)> = None;
    for w in warm.iter().take(WARM_STARTS) {
        let fits = w.coefficients.len() == p.inputs.len()
            && w.coefficients.iter().all(|r| r.len() == basis.len());
        if !fits || input_violation(p, &polys(&w.coefficients)).is_some() {
            continue;
        }
        let form = ControllerForm::Fixed(polys(&w.coefficients));
        if let Some(c) = s.evaluate(&form, w.kappa_bar) {
            if found.as_ref().is_none_or(|f| c.score < f.0.score) {
                found = Some((c, w.coefficients.clone()));
            }
        }
    }
    let (first, mut theta) = found?;
    let mut best = if s.solves < budget {
        s.refine_kappa(&ControllerForm::Fixed(polys(&theta)), first, 1)
    } else {
        first
    };
    let kappa = best.kappa_bar;
    let steps: Vec<Vec<f64>> = p
        .u_box
        .bounds
        .iter()
        .map(|(_, lo, hi)| {
            basis
                .iter()
                .map(|m| {
                    let (a, b) = poly_range(&Poly::term(m.clone(), 1.0), &p.x_box);
                    0.025 * (hi - lo) / a.abs().max(b.abs()).max(1e-9)
                })
                .collect()
        })
        .collect();
    // One sweep of coordinate probes, keeping the first improvement per coordinate.
    let probe = Probe {
        basis: &basis,
        steps: &steps,
        kappa,
        budget,
    };
    probe.sweep(s, &mut theta, &mut best);
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::{WarmStart, WARM_SOLVES};
    use crate::{synthesize, SubsystemJob, SynthesisSettings};
    use smallgain_model::{case_file, ControllerMethod};

    /// Room 0 of the heterogeneous example under `fixed` (the κ̄ curve: at most three SDPs),
    /// then room 1 searched from room 0's controller (at most [`WARM_SOLVES`] SDPs). Two more
    /// are allowed for the margin retries of verification.
    #[test]
    fn fixed_and_warm_started_searches_stay_within_their_sdp_budgets() {
        let text = include_str!("../../../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let fixed = SynthesisSettings {
            method: ControllerMethod::Fixed,
            ..Default::default()
        };
        let job = SubsystemJob::from_case(&case, 0, &fixed);
        let p = job.problem().expect("problem");
        let k = job.start_controller().expect("controller");
        let r = synthesize(&p, &fixed, k);
        let cert = r.outcome.certificate().expect("room 0 verified");
        assert!(r.solves <= 3 + 2, "fixed spent {} SDPs", r.solves);
        let kappa = cert.sdp.as_ref().expect("SOS constants").sum_form.kappa_bar;
        let warm = WarmStart::of(&cert.controller, &p.states, 1, kappa).expect("in the basis");
        let st = SynthesisSettings {
            warm_starts: vec![warm],
            ..Default::default()
        };
        let job1 = SubsystemJob::from_case(&case, 1, &st);
        let r1 = synthesize(&job1.problem().expect("problem"), &st, None);
        assert!(r1.outcome.certificate().is_some(), "{:?}", r1.outcome);
        assert!(
            r1.solves <= WARM_SOLVES + 2,
            "warm search spent {} SDPs",
            r1.solves
        );
        assert!(r1.outcome.bound() < 0.5, "bound {}", r1.outcome.bound());
    }
}
