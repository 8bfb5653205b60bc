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

pub mod conditions;
pub mod learner;
pub mod noise;
pub mod verifier;

use super::certificate::{
    CegisEvidence, Certificate, CertificateMethod, SolverEvidence, Verification,
};
use super::problem::CsbcProblem;
use super::synthesis::{
    gain_of, max_form_for, subsystem_bound, w_term_max, SynthesisOutcome, SynthesisReport,
    SynthesisSettings,
};
use conditions::{Candidate, Kind, Spec};
use learner::{Learned, Learner, LearnerParams};
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;
use std::time::{Duration, Instant};
use verifier::{grid, grid_size, VerifierOptions};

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
    /// Boxes per condition and verification.
    pub max_boxes: usize,
    /// Counterexamples fed back per failed condition and round.
    pub counterexamples: usize,
    /// Time the verifier may spend on one condition, in seconds.
    pub condition_seconds: f64,
}

impl Default for CegisSettings {
    fn default() -> Self {
        CegisSettings {
            max_iterations: 40,
            time_limit_seconds: 600.0,
            delta: 1e-6,
            learner_margin: 1e-4,
            max_boxes: 400_000,
            counterexamples: 8,
            condition_seconds: 20.0,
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
    let fail = |why: String| Verification {
        conditions: vec![super::certificate::ConditionCheck {
            name: why,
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
) -> Result<SynthesisReport, String> {
    let t0 = Instant::now();
    let cs = &st.cegis;
    let controller = match controller {
        Some(k) => k,
        None if p.inputs.is_empty() => Vec::new(),
        None => return Err("method `cegis` needs a controller (it is kept fixed)".into()),
    };
    let dynamics = noise::split_additive(&p.dynamics_expr, &p.states, &p.noise)?;
    let specs = conditions::specs(p)?;
    let learner = Learner::new(p, &dynamics, &controller, st.barrier_degree)?;
    let no_cert = |reason: String, solves: usize, t0: Instant| SynthesisReport {
        subsystem: p.index,
        outcome: SynthesisOutcome::NoCertificate { reason },
        solves,
        synthesis_seconds: t0.elapsed().as_secs_f64(),
        verification_seconds: 0.0,
    };
    let vopts = cs.verifier();
    // The controller is fixed: its range is checked once, before any learning.
    let input_specs: Vec<Spec> = specs
        .iter()
        .filter(|s| matches!(s.kind, Kind::InputLow(_) | Kind::InputHigh(_)))
        .cloned()
        .collect();
    if !input_specs.is_empty() {
        let probe = Candidate {
            barrier: Poly::zero(),
            controller: controller.clone(),
            eta: 0.0,
            beta: 1.0,
            alpha: 0.0,
            sum: super::sum_to_max::SumForm {
                kappa_bar: 0.5,
                rho_bar: 0.0,
                c_bar: 0.0,
            },
        };
        let (v, _) = verifier::verify(p, &dynamics, &input_specs, &probe, &vopts);
        if let Some(c) = v.conditions.iter().find(|c| !c.proved) {
            return Ok(no_cert(
                format!(
                    "the controller is not proved to stay in U: {} fails",
                    c.name
                ),
                0,
                t0,
            ));
        }
    }
    let mut samples: Vec<Vec<Vec<f64>>> = specs
        .iter()
        .map(|s| match s.kind {
            Kind::InputLow(_) | Kind::InputHigh(_) => Vec::new(),
            _ => grid(&s.domain, grid_size(s.domain.len())),
        })
        .collect();
    let params = |kappa_bar: f64| LearnerParams {
        kappa_bar,
        gamma_sum: st.gain_budget * (1.0 - kappa_bar) / 4.0,
        c_weight: p.horizon as f64,
        rho_weight: p.horizon as f64 * w_term_max(p),
        margin: cs.learner_margin,
    };
    let mut solves = 0usize;
    // κ̄ by golden section on log(1 − κ̄) ∈ [−ln 0.5, −ln 1e-4], scored by Theorem 3.3.
    let learn_at = |kb: f64, margin: f64, samples: &[Vec<Vec<f64>>], solves: &mut usize| {
        *solves += 1;
        let mut prm = params(kb);
        prm.margin = margin;
        learner.solve(&specs, samples, &prm, &st.solver)
    };
    let learn = |kb: f64, samples: &[Vec<Vec<f64>>], solves: &mut usize| {
        learn_at(kb, cs.learner_margin, samples, solves)
    };
    let score = |l: &Learned| match l {
        Learned::Candidate(c) => subsystem_bound(p, c.eta, &c.sum).value,
        Learned::Infeasible(_) => f64::INFINITY,
    };
    let to_k = |l: f64| 1.0 - (-l).exp();
    let (mut a, mut b) = (-(0.5f64.ln()), -(1e-4f64.ln()));
    let g = 0.618_033_988_749_895;
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = score(&learn(to_k(x1), &samples, &mut solves)?);
    let mut f2 = score(&learn(to_k(x2), &samples, &mut solves)?);
    let mut best = if f1 <= f2 { (f1, x1) } else { (f2, x2) };
    for _ in 0..8 {
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = score(&learn(to_k(x1), &samples, &mut solves)?);
            if f1 < best.0 {
                best = (f1, x1);
            }
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = score(&learn(to_k(x2), &samples, &mut solves)?);
            if f2 < best.0 {
                best = (f2, x2);
            }
        }
    }
    let kappa_bar = to_k(best.1);
    let mut verification_seconds = 0.0;
    let mut last_failure = String::from("no round ran");
    let mut margin = cs.learner_margin;
    let trace = std::env::var_os("SMALLGAIN_CEGIS_TRACE").is_some();
    for iteration in 1..=cs.max_iterations {
        if t0.elapsed().as_secs_f64() > cs.time_limit_seconds {
            last_failure = format!(
                "time limit of {} s reached; last: {last_failure}",
                cs.time_limit_seconds
            );
            break;
        }
        let cand = match learn_at(kappa_bar, margin, &samples, &mut solves)? {
            Learned::Candidate(c) => c,
            Learned::Infeasible(why) => {
                let mut r = no_cert(
                    format!("{why} (round {iteration}; last: {last_failure})"),
                    solves,
                    t0,
                );
                r.verification_seconds = verification_seconds;
                return Ok(r);
            }
        };
        if cand.eta >= cand.beta - 1e-9 {
            let mut r = no_cert(
                format!(
                    "the learned barrier has η = {:.6} ≥ β = 1 on the initial set: it does not \
                     separate the initial and unsafe sets",
                    cand.eta
                ),
                solves,
                t0,
            );
            r.verification_seconds = verification_seconds;
            return Ok(r);
        }
        let t1 = Instant::now();
        let (ver, points) = verifier::verify(p, &dynamics, &specs, &cand, &vopts);
        verification_seconds += t1.elapsed().as_secs_f64();
        if ver.verified {
            let n_samples = samples.iter().map(Vec::len).sum();
            let boxes = ver.conditions.iter().map(|c| c.boxes).sum();
            let cert = certificate(p, st, &cand, ver, iteration, n_samples, boxes);
            return Ok(SynthesisReport {
                subsystem: p.index,
                outcome: SynthesisOutcome::Verified {
                    certificate: Box::new(cert),
                },
                solves,
                synthesis_seconds: t0.elapsed().as_secs_f64() - verification_seconds,
                verification_seconds,
            });
        }
        let mut added = 0;
        let mut refuted = false;
        for (k, pts) in points.into_iter().enumerate() {
            refuted |= ver.conditions[k].witness.is_some();
            for pt in pts {
                if !samples[k].contains(&pt) {
                    samples[k].push(pt);
                    added += 1;
                }
            }
        }
        if trace {
            let failed: Vec<String> = ver
                .conditions
                .iter()
                .filter(|c| !c.proved)
                .map(|c| format!("{} (min {:.2e}, {} boxes)", c.name, c.sampled_min, c.boxes))
                .collect();
            eprintln!(
                "cegis round {iteration}: margin {margin:.1e}, η {:.4}, c̄ {:.3e}, {added} new point(s), {:.1} s verifying; not proved: {}",
                cand.eta,
                cand.sum.c_bar,
                t1.elapsed().as_secs_f64(),
                failed.join(", ")
            );
        }
        // Undecided without any violation: the candidate is too tight for the verifier's
        // enclosures on δ-boxes, so the learner is asked for more slack.
        if !refuted {
            margin *= 4.0;
        }
        last_failure = ver
            .conditions
            .iter()
            .find(|c| !c.proved)
            .map(|c| {
                format!(
                    "{} not proved (sampled minimum {:.3e}{})",
                    c.name,
                    c.sampled_min,
                    c.witness
                        .as_ref()
                        .map(|w| format!(", counterexample {w:?}"))
                        .unwrap_or_default()
                )
            })
            .unwrap_or_default();
        if added == 0 {
            last_failure = format!("no new counterexample to learn from; {last_failure}");
            break;
        }
    }
    let mut r = no_cert(
        format!(
            "CEGIS stopped after {} round(s) limit or time without a verified certificate: {last_failure}",
            cs.max_iterations
        ),
        solves,
        t0,
    );
    r.synthesis_seconds -= verification_seconds;
    r.verification_seconds = verification_seconds;
    Ok(r)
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
        super::sum_to_max::MaxForm {
            kappa: 1.0,
            rho: f64::MAX,
            c: f64::MAX,
            pi: 0.5,
            pi_bar: None,
            delta_bar: 1.0,
            conversion: super::sum_to_max::Conversion::Direct,
        },
    );
    Certificate {
        subsystem: p.index,
        barrier_text: c.barrier.to_string(),
        barrier: c.barrier.clone(),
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
    }
}
