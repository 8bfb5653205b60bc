//! Counter-example guided inductive synthesis of a control sub-barrier certificate (the
//! paper's Section 6.2) for dynamics that need not be polynomial: a learner LP over sample
//! points ([`learner`]) and a rigorous interval branch-and-bound verifier on the expression
//! trees ([`verifier`]) alternate until the verifier proves every condition (a certificate of
//! the same shape as the SOS one: same constants, sum and max forms, Theorem 3.3 bound), or the
//! iteration or time limit is reached ("no certificate", with the last counterexample).
//!
//! The controller is fixed (the case's): with it free, `E[B(f(x, K(x)))]` is bilinear in the
//! coefficients of `B` and `K`. κ̄ is chosen by golden section on the learner's LP over the
//! initial samples, then held for the CEGIS rounds.

pub mod certificate;
pub mod conditions;
pub mod error;
pub mod learner;
pub mod noise;
pub mod verifier;

use crate::certificate::{
    CegisEvidence, Certificate, CertificateMethod, SolverEvidence, Verification,
};
use crate::kappa_search::golden_section;
use crate::problem::CsbcProblem;
use crate::synthesis::{
    gain_of, max_form_for, subsystem_bound, w_term_max, SynthesisOutcome, SynthesisReport,
    SynthesisSettings,
};
use conditions::{Candidate, Kind, Spec};
pub use error::CegisError;
use learner::{Learned, Learner, LearnerParams};
use noise::AdditiveDynamics;
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;
use std::time::{Duration, Instant};
use verifier::{grid, grid_size, VerifierOptions};

/// Learner LPs spent on κ̄ before the rounds.
const KAPPA_EVALS: usize = 10;

/// Limits and tolerances of CEGIS.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CegisSettings {
    /// Most learner/verifier rounds.
    pub max_iterations: usize,
    /// Wall-clock limit of the whole synthesis, in seconds.
    pub time_limit_seconds: f64,
    /// δ of the verifier (relative box side below which boxes are not split).
    pub delta: f64,
    /// Margin the learner imposes at every sample.
    pub learner_margin: f64,
    /// Boxes per condition and verification (the budget that decides "undecided"; a box
    /// budget rather than a time limit keeps results independent of the machine's load).
    pub max_boxes: usize,
    /// Counterexamples fed back per failed condition and round.
    pub counterexamples: usize,
    /// Time the verifier may spend on one condition, in seconds (a safety net).
    pub condition_seconds: f64,
}

impl Default for CegisSettings {
    fn default() -> Self {
        CegisSettings {
            max_iterations: 40,
            time_limit_seconds: 600.0,
            delta: 1e-6,
            learner_margin: 1e-5,
            max_boxes: 150_000,
            counterexamples: 8,
            condition_seconds: 120.0,
        }
    }
}

impl CegisSettings {
    fn verifier(&self) -> VerifierOptions {
        VerifierOptions {
            delta: self.delta,
            max_boxes: self.max_boxes,
            time_limit: Duration::from_secs_f64(self.condition_seconds),
            counterexamples: self.counterexamples,
        }
    }
}

/// Solver evidence of a CEGIS certificate: the learner is an LP (no Gram matrices).
fn lp_evidence(iterations: usize) -> SolverEvidence {
    SolverEvidence {
        status: format!("cegis: learner LP solved, {iterations} round(s)"),
        min_gram_eigenvalue: 0.0,
        max_projected_residual: 0.0,
    }
}

/// The rigorous re-check of a CEGIS certificate against the case's expression dynamics (what
/// `smallgain verify` runs).
pub fn verify_certificate(p: &CsbcProblem, cert: &Certificate, st: &CegisSettings) -> Verification {
    let t0 = Instant::now();
    let fail = |why: CegisError| Verification {
        conditions: vec![crate::certificate::ConditionCheck {
            name: why.to_string(),
            sampled_min: f64::NEG_INFINITY,
            proved_lower_bound: None,
            proved: false,
            witness: None,
            boxes: 0,
        }],
        verified: false,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let dynamics = match noise::split_additive(&p.dynamics_expr, &p.states, &p.noise) {
        Ok(d) => d,
        Err(e) => return fail(e),
    };
    let specs = match conditions::specs(p) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let cand = Candidate {
        barrier: cert.barrier.clone(),
        controller: cert.controller.clone(),
        eta: cert.eta,
        beta: cert.beta,
        alpha: cert.alpha,
        sum: cert.sum_form,
    };
    let (mut v, _) = verifier::verify(p, &dynamics, &specs, &cand, &st.verifier());
    v.conditions.extend(crate::exit::exit_checks(
        p,
        &cert.barrier,
        cert.beta,
        st.condition_seconds.min(60.0),
    ));
    v.verified = v.verified && v.conditions.iter().all(|c| c.proved);
    v.seconds = t0.elapsed().as_secs_f64();
    v
}

/// Synthesises (and verifies) a CSBC for one subsystem by CEGIS with the controller fixed.
/// `Err` is an input the method cannot take (multiplicative noise, unbounded sets, no
/// controller); "no certificate" is an answer in the report.
pub fn synthesize(
    p: &CsbcProblem,
    st: &SynthesisSettings,
    controller: Option<Vec<Poly>>,
) -> Result<SynthesisReport, CegisError> {
    let t0 = Instant::now();
    let controller = match controller {
        Some(k) => k,
        None if p.inputs.is_empty() => Vec::new(),
        None => return Err(CegisError::NoController),
    };
    let dynamics = noise::split_additive(&p.dynamics_expr, &p.states, &p.noise)?;
    let specs = conditions::specs(p)?;
    let learner = Learner::new(p, &dynamics, &controller, st.barrier_degree)?;
    let mut run = Run {
        p,
        st,
        dynamics: &dynamics,
        specs: &specs,
        learner,
        vopts: st.cegis.verifier(),
        t0,
        solves: 0,
        verification_seconds: 0.0,
        samples: initial_samples(&specs),
        margins: initial_margins(st, &specs),
    };
    if let Some(why) = run.controller_leaves_u(&controller) {
        return Ok(run.no_cert(why));
    }
    let kappa_bar = run.choose_kappa()?;
    run.rounds(kappa_bar)
}

/// The learner's samples before the first round: a grid per condition (none for the input
/// conditions, which are checked, not learned).
fn initial_samples(specs: &[Spec]) -> Vec<Vec<Vec<f64>>> {
    specs
        .iter()
        .map(|s| match s.kind {
            Kind::InputLow(_) | Kind::InputHigh(_) => Vec::new(),
            _ => grid(&s.domain, grid_size(s.domain.len())),
        })
        .collect()
}

/// Margins per condition: sos4 (the one with the expression dynamics) starts at the learner
/// margin, the polynomial conditions at the case's SOS margin; a condition the verifier leaves
/// undecided without a violation gets 4× more (see [`Run::learn_from`]).
fn initial_margins(st: &SynthesisSettings, specs: &[Spec]) -> Vec<f64> {
    specs
        .iter()
        .map(|s| match s.kind {
            Kind::Sos4 => st.cegis.learner_margin,
            _ => st.margin.max(1e-9).min(st.cegis.learner_margin),
        })
        .collect()
}

/// One CEGIS synthesis in progress.
struct Run<'a> {
    p: &'a CsbcProblem,
    st: &'a SynthesisSettings,
    dynamics: &'a AdditiveDynamics,
    specs: &'a [Spec],
    learner: Learner<'a>,
    vopts: VerifierOptions,
    t0: Instant,
    /// Learner LPs solved.
    solves: usize,
    verification_seconds: f64,
    /// Sample points per condition.
    samples: Vec<Vec<Vec<f64>>>,
    /// Learner margin per condition.
    margins: Vec<f64>,
}

impl Run<'_> {
    /// A "no certificate" report with the time spent so far.
    fn no_cert(&self, reason: String) -> SynthesisReport {
        SynthesisReport {
            subsystem: self.p.index,
            outcome: SynthesisOutcome::NoCertificate { reason },
            solves: self.solves,
            synthesis_seconds: self.t0.elapsed().as_secs_f64(),
            verification_seconds: self.verification_seconds,
        }
    }

    /// The controller is fixed: its range is checked once, before any learning.
    fn controller_leaves_u(&self, controller: &[Poly]) -> Option<String> {
        let input_specs: Vec<Spec> = self
            .specs
            .iter()
            .filter(|s| matches!(s.kind, Kind::InputLow(_) | Kind::InputHigh(_)))
            .cloned()
            .collect();
        if input_specs.is_empty() {
            return None;
        }
        let probe = Candidate {
            barrier: Poly::zero(),
            controller: controller.to_vec(),
            eta: 0.0,
            beta: 1.0,
            alpha: 0.0,
            sum: crate::sum_to_max::SumForm {
                kappa_bar: 0.5,
                rho_bar: 0.0,
                c_bar: 0.0,
            },
        };
        let (v, _) = verifier::verify(self.p, self.dynamics, &input_specs, &probe, &self.vopts);
        let failed = v.conditions.iter().find(|c| !c.proved)?;
        Some(format!(
            "the controller is not proved to stay in U: {} fails",
            failed.name
        ))
    }

    /// One learner LP at `kappa_bar` with `margins`.
    fn learn(&mut self, kappa_bar: f64, margins: &[f64]) -> Result<Learned, CegisError> {
        self.solves += 1;
        let (p, st) = (self.p, self.st);
        let params = LearnerParams {
            kappa_bar,
            gamma_sum: st.gain_budget * (1.0 - kappa_bar) / 4.0,
            c_weight: p.horizon as f64,
            rho_weight: p.horizon as f64 * w_term_max(p),
            margins: margins.to_vec(),
        };
        self.learner
            .solve(self.specs, &self.samples, &params, &st.solver)
    }

    /// κ̄ by golden section (scored by Theorem 3.3) on the initial samples and margins.
    fn choose_kappa(&mut self) -> Result<f64, CegisError> {
        let p = self.p;
        let score = |l: &Learned| match l {
            Learned::Candidate(c) => subsystem_bound(p, c.eta, &c.sum).value,
            Learned::Infeasible(_) => f64::INFINITY,
        };
        let margins = self.margins.clone();
        let points = golden_section(KAPPA_EVALS, |kb| self.learn(kb, &margins), score)?;
        // The better of the first two points (the first on a tie), then any strictly better.
        let mut best = if points[0].score <= points[1].score {
            0
        } else {
            1
        };
        for (i, point) in points.iter().enumerate().skip(2) {
            if point.score < points[best].score {
                best = i;
            }
        }
        Ok(points[best].kappa_bar)
    }

    /// Learner and verifier rounds at `kappa_bar` until a certificate is verified or a limit
    /// is reached.
    fn rounds(&mut self, kappa_bar: f64) -> Result<SynthesisReport, CegisError> {
        let cs = &self.st.cegis;
        let mut last_failure = String::from("no round ran");
        let trace = std::env::var_os("SMALLGAIN_CEGIS_TRACE").is_some();
        for iteration in 1..=cs.max_iterations {
            if self.t0.elapsed().as_secs_f64() > cs.time_limit_seconds {
                last_failure = format!(
                    "time limit of {} s reached; last: {last_failure}",
                    cs.time_limit_seconds
                );
                break;
            }
            let margins = self.margins.clone();
            let cand = match self.learn(kappa_bar, &margins)? {
                Learned::Candidate(c) => c,
                Learned::Infeasible(why) => {
                    return Ok(
                        self.no_cert(format!("{why} (round {iteration}; last: {last_failure})"))
                    );
                }
            };
            if cand.eta >= cand.beta - 1e-9 {
                return Ok(self.no_cert(format!(
                    "the learned barrier has η = {:.6} ≥ β = 1 on the initial set: it does not \
                     separate the initial and unsafe sets",
                    cand.eta
                )));
            }
            let t1 = Instant::now();
            let (mut ver, points) =
                verifier::verify(self.p, self.dynamics, self.specs, &cand, &self.vopts);
            if ver.verified {
                // The exit obligation (B outside X) does not depend on the samples: a barrier
                // that fails it ends the search with its verification.
                let seconds = cs.condition_seconds.min(60.0);
                ver.conditions.extend(crate::exit::exit_checks(
                    self.p,
                    &cand.barrier,
                    cand.beta,
                    seconds,
                ));
                ver.verified = ver.conditions.iter().all(|c| c.proved);
                self.verification_seconds += t1.elapsed().as_secs_f64();
                if ver.verified {
                    return Ok(self.verified(&cand, ver, iteration));
                }
                let why = ver.first_failure("violated at").unwrap_or_default();
                return Ok(self.no_cert(format!("round {iteration}: {why}")));
            }
            self.verification_seconds += t1.elapsed().as_secs_f64();
            let added = self.learn_from(&ver, points);
            crate::progress::report(crate::progress::Event::CegisRound {
                round: iteration,
                solves: self.solves,
                boxes: ver.conditions.iter().map(|c| c.boxes).sum(),
            });
            if trace {
                trace_round(iteration, &cand, added, t1, &ver);
            }
            last_failure = ver.first_failure("counterexample").unwrap_or_default();
            if added == 0 {
                last_failure = format!("no new counterexample to learn from; {last_failure}");
                break;
            }
        }
        let mut r = self.no_cert(format!(
            "CEGIS stopped after {} round(s) limit or time without a verified certificate: {last_failure}",
            cs.max_iterations
        ));
        r.synthesis_seconds -= self.verification_seconds;
        Ok(r)
    }

    /// The report of a verified candidate.
    fn verified(&self, cand: &Candidate, ver: Verification, iteration: usize) -> SynthesisReport {
        let n_samples = self.samples.iter().map(Vec::len).sum();
        let boxes = ver.conditions.iter().map(|c| c.boxes).sum();
        let mut cert = certificate(self.p, self.st, cand, ver, iteration, n_samples, boxes);
        cert.certified_event = crate::exit::event_of(self.p, &cert);
        SynthesisReport {
            subsystem: self.p.index,
            outcome: SynthesisOutcome::Verified {
                certificate: Box::new(cert),
            },
            solves: self.solves,
            synthesis_seconds: self.t0.elapsed().as_secs_f64() - self.verification_seconds,
            verification_seconds: self.verification_seconds,
        }
    }

    /// Feeds a failed verification back: new points to the samples, more margin where the
    /// verifier was undecided. Returns how much is new.
    fn learn_from(&mut self, ver: &Verification, points: Vec<Vec<Vec<f64>>>) -> usize {
        let mut added = 0;
        for (k, pts) in points.into_iter().enumerate() {
            let c = &ver.conditions[k];
            // Undecided without any violation: the candidate is too tight for the verifier's
            // enclosures on δ-boxes, so the learner is asked for more slack there (new
            // information for the learner even when the point is already a sample).
            if !c.proved && c.witness.is_none() {
                self.margins[k] *= 4.0;
                added += 1;
            }
            for pt in pts {
                if !self.samples[k].contains(&pt) {
                    self.samples[k].push(pt);
                    added += 1;
                }
            }
        }
        added
    }
}

/// One line per round on stderr (`SMALLGAIN_CEGIS_TRACE`).
fn trace_round(iteration: usize, cand: &Candidate, added: usize, t1: Instant, ver: &Verification) {
    let failed: Vec<String> = ver
        .conditions
        .iter()
        .filter(|c| !c.proved)
        .map(|c| {
            format!(
                "{} (min {:.2e}, {} boxes, {})",
                c.name,
                c.sampled_min,
                c.boxes,
                if c.witness.is_some() {
                    "refuted"
                } else {
                    "undecided"
                }
            )
        })
        .collect();
    eprintln!(
        "cegis round {iteration}: η {:.4}, c̄ {:.3e}, {added} new point(s), {:.1} s verifying; not proved: {}",
        cand.eta,
        cand.sum.c_bar,
        t1.elapsed().as_secs_f64(),
        failed.join(", ")
    );
}

/// The certificate of a verified candidate: the same constants as an SOS certificate.
fn certificate(
    p: &CsbcProblem,
    st: &SynthesisSettings,
    c: &Candidate,
    verification: Verification,
    iterations: usize,
    samples: usize,
    boxes: usize,
) -> Certificate {
    let max = max_form_for(p, st.gain_budget, c.eta, c.alpha, c.sum).unwrap_or(
        crate::sum_to_max::MaxForm {
            kappa: 1.0,
            rho: f64::MAX,
            c: f64::MAX,
            pi: 0.5,
            pi_bar: None,
            delta_bar: 1.0,
            conversion: crate::sum_to_max::Conversion::Direct,
        },
    );
    Certificate {
        subsystem: p.index,
        barrier_text: c.barrier.to_string(),
        barrier: c.barrier.clone(),
        centring: Vec::new(),
        barrier_centred_text: String::new(),
        barrier_centred: smallgain_poly::Poly::zero(),
        sdp: None,
        controller_text: c.controller.iter().map(|k| k.to_string()).collect(),
        controller: c.controller.clone(),
        eta: c.eta,
        beta: c.beta,
        alpha: c.alpha,
        sum_form: c.sum,
        max_form: max,
        gain: gain_of(max.rho, c.alpha),
        bound: subsystem_bound(p, c.eta, &c.sum),
        solver: lp_evidence(iterations),
        verification,
        method: CertificateMethod::Cegis,
        cegis: Some(CegisEvidence {
            iterations,
            samples,
            delta: st.cegis.delta,
            learner_margin: st.cegis.learner_margin,
            rounding_allowance: noise::ROUNDING,
            boxes,
        }),
        tube: None,
        grid: None,
        certified_event: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::conditions::Conditions;
    use super::*;
    use crate::sum_to_max::SumForm;
    use smallgain_model::case_file;
    use smallgain_poly::{parse_poly, Var};

    fn problem() -> CsbcProblem {
        let text = include_str!("../../../../../examples/kuramoto-sin.toml");
        let case = case_file::parse(text, "kuramoto-sin.toml").expect("parses");
        CsbcProblem::from_case_expr(&case, 0).expect("problem")
    }

    fn poly(text: &str) -> Poly {
        let th = Var::new("theta");
        parse_poly(text, &|n| (n == "theta").then_some(th), &|_| None).expect("poly")
    }

    /// A barrier shaped like the certificates of this case, with chosen constants.
    fn candidate(kappa_bar: f64, c_bar: f64) -> Candidate {
        Candidate {
            barrier: poly("0.2956*theta^4 - 1.857*theta^3 + 4.368*theta^2 - 4.556*theta + 1.7793"),
            controller: vec![poly("-0.532*theta^2 + 1.69")],
            eta: 0.01,
            beta: 1.0,
            alpha: 0.0,
            sum: SumForm {
                kappa_bar,
                rho_bar: 0.0,
                c_bar,
            },
        }
    }

    /// E[B(x⁺)] by 3-point Gauss–Hermite quadrature (exact for degree ≤ 5 in the standard
    /// normal noise) on the case's dynamics text, evaluated directly: a third route, sharing
    /// nothing with the tape or the moment expansion.
    fn sos4_by_quadrature(p: &CsbcProblem, c: &Candidate, theta: f64, w1: f64, w2: f64) -> f64 {
        let th = Var::new("theta");
        let u = c.controller[0]
            .eval(&[(th, theta)].into_iter().collect())
            .expect("u");
        let f = &p.dynamics_expr[0];
        let b = |x: f64| c.barrier.eval(&[(th, x)].into_iter().collect()).expect("B");
        let nodes = [
            (0.0, 2.0 / 3.0),
            (3f64.sqrt(), 1.0 / 6.0),
            (-(3f64.sqrt()), 1.0 / 6.0),
        ];
        let e: f64 = nodes
            .iter()
            .map(|&(s, wt)| {
                let next = f
                    .eval(&|n| match n {
                        "theta" => Some(theta),
                        "u" => Some(u),
                        "w1" => Some(w1),
                        "w2" => Some(w2),
                        "s" => Some(s),
                        _ => None,
                    })
                    .expect("dynamics");
                wt * b(next)
            })
            .sum();
        c.sum.kappa_bar * b(theta) + c.sum.c_bar - e
    }

    #[test]
    fn planted_wrong_candidate_is_refuted_by_points_that_really_violate_sos4() {
        let p = problem();
        let dynamics = noise::split_additive(&p.dynamics_expr, &p.states, &p.noise).expect("split");
        let specs: Vec<Spec> = conditions::specs(&p)
            .expect("specs")
            .into_iter()
            .filter(|s| s.kind == Kind::Sos4)
            .collect();
        // κ̄ = 0.5 with c̄ = 0 cannot hold where B is large and barely moves.
        let wrong = candidate(0.5, 0.0);
        let (v, points) = verifier::verify(
            &p,
            &dynamics,
            &specs,
            &wrong,
            &CegisSettings::default().verifier(),
        );
        assert!(!v.verified);
        let conds = Conditions::new(&p, &dynamics, &wrong).expect("conditions");
        let mut checked = 0;
        for ((s, pts), c) in specs.iter().zip(&points).zip(&v.conditions) {
            if c.proved {
                continue;
            }
            assert!(
                c.witness.is_some(),
                "{}: a refutation names its point",
                c.name
            );
            for pt in pts {
                let value = conds.value_at(s, pt).expect("value");
                let quad = sos4_by_quadrature(&p, &wrong, pt[0], pt[1], pt[2]);
                assert!(value < 0.0 && quad < 0.0, "{pt:?}: {value}, {quad}");
                assert!(
                    (value - quad).abs() <= 1e-9 * (1.0 + value.abs()),
                    "{value} vs {quad}"
                );
                // The point lies in the condition's box.
                assert!(pt
                    .iter()
                    .zip(&s.domain)
                    .all(|(x, (lo, hi))| lo <= x && x <= hi));
                checked += 1;
            }
        }
        assert!(checked > 0, "no counterexample came back");
    }

    #[test]
    fn a_true_decrease_condition_is_proved_with_its_margin() {
        // c̄ = 50 dominates E[B(x⁺)] ≤ B(4.35) + … ≈ 18 on this case: sos4 holds everywhere.
        let p = problem();
        let dynamics = noise::split_additive(&p.dynamics_expr, &p.states, &p.noise).expect("split");
        let specs: Vec<Spec> = conditions::specs(&p)
            .expect("specs")
            .into_iter()
            .filter(|s| s.kind == Kind::Sos4)
            .collect();
        let ok = candidate(0.5, 50.0);
        let (v, _) = verifier::verify(
            &p,
            &dynamics,
            &specs,
            &ok,
            &CegisSettings::default().verifier(),
        );
        assert!(v.verified, "{:?}", v.conditions);
        for c in &v.conditions {
            let lb = c.proved_lower_bound.expect("proved");
            assert!(
                lb > 0.0 && lb <= c.sampled_min,
                "{}: {lb} vs {}",
                c.name,
                c.sampled_min
            );
        }
    }

    #[test]
    fn multiplicative_noise_and_missing_controller_are_input_errors() {
        let text = include_str!("../../../../../examples/kuramoto-sin.toml")
            .replace("+ 0.01*s\"", "+ 0.01*theta*s\"");
        let case = case_file::parse(&text, "kuramoto-sin.toml").expect("parses");
        let p = CsbcProblem::from_case_expr(&case, 0).expect("problem");
        let st = SynthesisSettings::default();
        let e = synthesize(&p, &st, Some(vec![poly("1")])).unwrap_err();
        assert!(e.to_string().contains("additive noise"), "{e}");
        let e = synthesize(&problem(), &st, None).unwrap_err();
        assert!(e.to_string().contains("needs a controller"), "{e}");
    }
}
