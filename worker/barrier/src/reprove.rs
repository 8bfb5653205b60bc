//! Re-proving a synthesis result that was computed somewhere else (a worker process, the result
//! cache, another host) against the receiver's own copy of the job, before it is used for a
//! bound.
//!
//! A verified certificate is re-parsed from its printed text, every condition of
//! Definition 3.2 ([`crate::definition32`]) is re-proved for the job's own problem with the
//! claimed constants (`η`, `β`, `α`, the sum form `κ̄, ρ̄, c̄`) by the independent verifier
//! ([`crate::verify`], or the CEGIS verifier for a CEGIS certificate), and every derived number
//! is recomputed from those constants: the max form (Lemma 6.1's conversion with the claimed
//! `π, π̄, δ̄`), the gain `ρ/α` and the Theorem 3.3 bound. A claimed number that differs from
//! its recomputation rejects the result; an accepted one carries the recomputed values and this
//! re-proof's verification (conditions and margins; the sender's time is kept). Outcomes without a verified certificate support only the trivial
//! bound 1 and are accepted as they are.

use super::cegis::{self, CegisSettings};
use super::centring::recompute_centring;
use super::certificate::{Certificate, CertificateMethod, RestoreError, Verification};
use super::forms::certificate_bound;
use super::forms::tube::{adopt_placeholders, canonical_tube, prove_tube};
use super::job::SubsystemJob;
use super::problem::ProblemError;
use super::sum_to_max::sum_to_max;
use super::synthesis::{gain_of, subsystem_bound, SynthesisOutcome, SynthesisReport};
use super::verify;

/// Why a result was not accepted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// The result (or its certificate) names another subsystem than the job.
    #[error("the result is for subsystem {found}, the job is subsystem {expected}")]
    WrongSubsystem {
        /// What the result names.
        found: usize,
        /// The job's subsystem.
        expected: usize,
    },
    /// The certificate's printed polynomials do not parse over the job's states.
    #[error(transparent)]
    Unparsable(#[from] RestoreError),
    /// The job's own problem could not be formed (so nothing can be proved for it).
    #[error("the job's problem: {0}")]
    Problem(#[from] ProblemError),
    /// The controller has another number of components than the problem has inputs.
    #[error(
        "the certificate has {found} controller component(s), the problem has {expected} input(s)"
    )]
    Controller {
        /// Components in the certificate.
        found: usize,
        /// Inputs of the problem.
        expected: usize,
    },
    /// A constant outside the range the proof needs (`β ≥ 1`, finite non-negative `η`, `α`,
    /// `ρ̄`, `c̄`, `0 ≤ κ̄ < 1`, conversion parameters in range).
    #[error("constant {what} = {value} is out of range")]
    OutOfRange {
        /// Which constant.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A certificate field that names variables does not name exactly the subsystem's (order,
    /// duplicates, missing, extra): the JSON path of the first wrong entry.
    #[error("{0}")]
    Names(String),
    /// An SOS certificate for dynamics that are not polynomial.
    #[error("an SOS certificate for dynamics that are not polynomial")]
    NotPolynomial,
    /// A condition of Definition 3.2 is not proved for the job's problem.
    #[error("not proved for the job's problem: {0}")]
    NotProved(String),
    /// A derived number differs from its recomputation.
    #[error("claimed {what} = {claimed:e}, recomputed {recomputed:e}")]
    Mismatch {
        /// Which number.
        what: &'static str,
        /// What the result claimed.
        claimed: f64,
        /// What the constants give.
        recomputed: f64,
    },
}

/// Equal up to floating-point noise (an honest result is recomputed by the same arithmetic and
/// matches exactly; the tolerance only allows for another host's libm).
fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn check_same(what: &'static str, claimed: f64, recomputed: f64) -> Result<(), Rejection> {
    if same(claimed, recomputed) {
        Ok(())
    } else {
        Err(Rejection::Mismatch {
            what,
            claimed,
            recomputed,
        })
    }
}

fn in_range(what: &'static str, value: f64, ok: bool) -> Result<(), Rejection> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(Rejection::OutOfRange { what, value })
    }
}

/// Re-proves `report` for `job` (the receiver's own copy, never the sender's echo). `Ok`: the
/// report may be used; a verified certificate now carries the recomputed max form, gain, bound
/// and this re-proof's verification. `Err`: the result must be discarded.
pub fn reprove(job: &SubsystemJob, report: &mut SynthesisReport) -> Result<(), Rejection> {
    if report.subsystem != job.subsystem {
        return Err(Rejection::WrongSubsystem {
            found: report.subsystem,
            expected: job.subsystem,
        });
    }
    let SynthesisOutcome::Verified { certificate } = &mut report.outcome else {
        return Ok(());
    };
    let c: &mut Certificate = certificate;
    if c.subsystem != job.subsystem {
        return Err(Rejection::WrongSubsystem {
            found: c.subsystem,
            expected: job.subsystem,
        });
    }
    c.restore(&job.case.subsystem.states)?;
    let problem = job.problem()?;
    super::forms::check_names(&problem, c).map_err(Rejection::Names)?;
    if !recompute_centring(&problem, c) {
        return Err(Rejection::NotProved(
            "the certificate's centring is not the problem's".into(),
        ));
    }
    if c.controller.len() != problem.inputs.len() {
        return Err(Rejection::Controller {
            found: c.controller.len(),
            expected: problem.inputs.len(),
        });
    }
    if c.method == CertificateMethod::Tube {
        return reprove_tube(&problem, c);
    }
    if c.method == CertificateMethod::Exp {
        return super::forms::exp::reprove_exp(&problem, c).map_err(Rejection::NotProved);
    }
    if c.method == CertificateMethod::Grid {
        return super::forms::grid::certificate::reprove_grid(&problem, c)
            .map_err(Rejection::NotProved);
    }
    check_constants(c)?;
    let verification = match c.method {
        CertificateMethod::Tube | CertificateMethod::Exp | CertificateMethod::Grid => {
            unreachable!("handled above")
        }
        CertificateMethod::Sos if !problem.is_polynomial() => return Err(Rejection::NotPolynomial),
        CertificateMethod::Sos => verify::verify(&problem, c),
        CertificateMethod::Cegis => {
            // The synthesis' box budget (so the verdict does not depend on the machine) with a
            // generous time net (so a busy machine does not reject an honest certificate).
            let budget = CegisSettings {
                condition_seconds: job.settings.cegis.condition_seconds.max(600.0),
                ..job.settings.cegis.clone()
            };
            cegis::verify_certificate(&problem, c, &budget)
        }
    };
    if !verification.verified {
        let why = verification
            .first_failure("violated at")
            .unwrap_or_else(|| "no condition was checked".into());
        return Err(Rejection::NotProved(why));
    }
    recompute(&problem, c, verification)
}

/// Re-proves a tube certificate: the box invariance re-run by interval branch and bound, the
/// bound recomputed from the radius, and the barrier fields checked to be the canonical
/// placeholders (nothing else may be stored there).
fn reprove_tube(
    problem: &super::problem::CsbcProblem,
    c: &mut Certificate,
) -> Result<(), Rejection> {
    let Some(t) = c.tube.clone() else {
        return Err(Rejection::NotProved(
            "a tube certificate without its tube".into(),
        ));
    };
    let verification = prove_tube(problem, &c.controller, &t.tube, t.radius, 2_000_000)
        .map_err(|e| Rejection::NotProved(format!("tube: {e}")))?;
    if !verification.verified {
        let why = verification
            .first_failure("violated at")
            .unwrap_or_else(|| "no condition was checked".into());
        return Err(Rejection::NotProved(why));
    }
    let canon = canonical_tube(problem, c, t, &verification);
    let bound = certificate_bound(problem, &canon);
    check_same("bound", c.bound.value, bound.value)?;
    check_same("eta", c.eta, canon.eta)?;
    check_same("beta", c.beta, canon.beta)?;
    check_same("alpha", c.alpha, canon.alpha)?;
    check_same("gain", c.gain, canon.gain)?;
    check_same("kappa_bar", c.sum_form.kappa_bar, canon.sum_form.kappa_bar)?;
    check_same("rho_bar", c.sum_form.rho_bar, canon.sum_form.rho_bar)?;
    check_same("c_bar", c.sum_form.c_bar, canon.sum_form.c_bar)?;
    adopt_placeholders(c, canon);
    c.bound = bound;
    c.verification = Verification {
        seconds: c.verification.seconds,
        ..verification
    };
    check_event(problem, c)
}

/// The certified event recomputed from the re-proof's verification: a claim that differs
/// rejects the result.
fn check_event(
    problem: &super::problem::CsbcProblem,
    c: &mut Certificate,
) -> Result<(), Rejection> {
    let event = crate::exit::event_of(problem, c);
    if event != c.certified_event {
        return Err(Rejection::NotProved(format!(
            "the certificate claims the event `{}`, but its proof gives `{}`",
            c.certified_event.describe(),
            event.describe()
        )));
    }
    Ok(())
}

/// The constants the conditions are proved with, in the range Theorem 3.3 and Lemma 6.1 need.
fn check_constants(c: &Certificate) -> Result<(), Rejection> {
    // The bound is computed with β = 1, sound when sos3 proves B ≥ β ≥ 1 on the unsafe set.
    in_range("beta", c.beta, c.beta >= 1.0)?;
    in_range("eta", c.eta, c.eta >= 0.0)?;
    in_range("alpha", c.alpha, c.alpha >= 0.0)?;
    let s = &c.sum_form;
    in_range("kappa_bar", s.kappa_bar, (0.0..1.0).contains(&s.kappa_bar))?;
    in_range("rho_bar", s.rho_bar, s.rho_bar >= 0.0)?;
    in_range("c_bar", s.c_bar, s.c_bar >= 0.0)
}

/// Recomputes the max form, the gain and the bound from the proved constants; a claim that
/// differs rejects the result, else the certificate gets the recomputed values.
fn recompute(
    problem: &super::problem::CsbcProblem,
    c: &mut Certificate,
    verification: Verification,
) -> Result<(), Rejection> {
    let m = c.max_form;
    let Some(max) = sum_to_max(
        c.sum_form,
        m.conversion,
        m.pi,
        m.pi_bar.unwrap_or(0.0),
        m.delta_bar,
    ) else {
        return Err(Rejection::OutOfRange {
            what: "max_form conversion parameter (pi, pi_bar or delta_bar)",
            value: m.pi,
        });
    };
    check_same("max_form.kappa", m.kappa, max.kappa)?;
    check_same("max_form.rho", m.rho, max.rho)?;
    check_same("max_form.c", m.c, max.c)?;
    if m.pi_bar.is_some() != max.pi_bar.is_some() {
        return Err(Rejection::OutOfRange {
            what: "max_form.pi_bar",
            value: m.pi_bar.unwrap_or(f64::NAN),
        });
    }
    let gain = gain_of(max.rho, c.alpha);
    check_same("gain", c.gain, gain)?;
    let bound = subsystem_bound(problem, c.eta, &c.sum_form);
    check_same("bound", c.bound.value, bound.value)?;
    if c.bound.case != bound.case {
        return Err(Rejection::Mismatch {
            what: "bound (Theorem 3.3 case)",
            claimed: c.bound.value,
            recomputed: bound.value,
        });
    }
    c.max_form = max;
    c.gain = gain;
    c.bound = bound;
    // The re-proof's conditions replace the claimed ones; the time stays the one the sender
    // reported (like the synthesis times, informational), so an honest result reads the same.
    c.verification = Verification {
        seconds: c.verification.seconds,
        ..verification
    };
    check_event(problem, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SynthesisSettings;
    use smallgain_model::{case_file, ControllerMethod};

    fn job(i: usize) -> SubsystemJob {
        let text = include_str!("../../../examples/room-heterogeneous.toml");
        let mut case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        // The paper's SOS form (these tests forge a barrier's constants).
        case.synthesis.forms = vec!["sos".into()];
        let st = SynthesisSettings {
            method: ControllerMethod::Fixed,
            ..SynthesisSettings::default()
        };
        SubsystemJob::from_case(&case, i, &st)
    }

    fn cert(r: &mut SynthesisReport) -> &mut Certificate {
        match &mut r.outcome {
            SynthesisOutcome::Verified { certificate } => certificate,
            _ => panic!("verified"),
        }
    }

    #[test]
    fn an_honest_result_is_accepted_unchanged_and_forgeries_are_rejected() {
        let j = job(2);
        let honest = j.solve().expect("solves");
        let mut r = honest.clone();
        reprove(&j, &mut r).expect("honest result re-proves");
        let (a, b) = (cert(&mut r).clone(), cert(&mut honest.clone()).clone());
        assert_eq!(a.bound, b.bound);
        assert_eq!(a.max_form, b.max_form);
        assert_eq!(a.gain, b.gain);
        assert_eq!(
            a.verification, b.verification,
            "re-proved to the same margins"
        );

        // A lowered bound, max form or gain is recomputed and rejected.
        let forge = |f: &dyn Fn(&mut Certificate)| {
            let mut r = honest.clone();
            f(cert(&mut r));
            reprove(&j, &mut r)
        };
        assert!(matches!(
            forge(&|c| c.bound.value = 1e-30),
            Err(Rejection::Mismatch { what: "bound", .. })
        ));
        assert!(matches!(
            forge(&|c| c.max_form.c *= 0.5),
            Err(Rejection::Mismatch { .. })
        ));
        // (Tightened constants can give ρ̄ = 0, so gain 0: any other claimed value is forged.)
        let g = forge(&|c| c.gain = if c.gain > 0.0 { c.gain * 0.5 } else { 0.5 });
        assert!(
            matches!(g, Err(Rejection::Mismatch { what: "gain", .. })),
            "{g:?} (gain {})",
            cert(&mut honest.clone()).gain
        );
        // Lowered proved constants no longer satisfy the conditions.
        assert!(matches!(
            forge(&|c| c.eta *= 0.5),
            Err(Rejection::NotProved(_))
        ));
        assert!(matches!(
            forge(&|c| c.beta = 0.5),
            Err(Rejection::OutOfRange { what: "beta", .. })
        ));
        // The printed barrier is what is proved, not the parsed polynomial it came with.
        // (The certificate is the centred text; the user-unit text is recomputed from it.)
        assert!(matches!(
            forge(&|c| c.barrier_centred_text = format!("({}) + 10", c.barrier_centred_text)),
            Err(Rejection::NotProved(_))
        ));
        assert!(matches!(
            forge(&|c| c.barrier_centred_text = "T +".into()),
            Err(Rejection::Unparsable(_))
        ));
        let mut shown = honest.clone();
        cert(&mut shown).barrier_text = "T^2".into();
        reprove(&j, &mut shown).expect("the user-unit text is only display");
        assert_eq!(
            cert(&mut shown).barrier_text,
            cert(&mut honest.clone()).barrier_text,
            "recomputed from the centred text"
        );
    }

    #[test]
    fn a_forged_tube_is_rejected_and_an_honest_one_accepted() {
        let mut j = job(0);
        j.case.synthesis.forms = vec!["tube".into()];
        let honest = j.solve().expect("solves");
        let mut r = honest.clone();
        reprove(&j, &mut r).expect("honest tube re-proves");
        assert_eq!(cert(&mut r).method, CertificateMethod::Tube);
        let forge = |f: &dyn Fn(&mut Certificate)| {
            let mut r = honest.clone();
            f(cert(&mut r));
            reprove(&j, &mut r)
        };
        assert!(forge(&|c| c.bound.value *= 1e-3).is_err(), "lowered bound");
        assert!(
            forge(&|c| {
                if let Some(t) = c.tube.as_mut() {
                    t.radius *= 2.0;
                }
            })
            .is_err(),
            "widened radius"
        );
        // Display fields are recomputed, not trusted.
        let mut r = honest.clone();
        if let Some(t) = cert(&mut r).tube.as_mut() {
            t.tail = 0.0;
        }
        reprove(&j, &mut r).expect("the tail is recomputed");
        assert_eq!(cert(&mut r).tube, cert(&mut honest.clone()).tube);
    }

    /// Two states contracting each to its own point (`x → 0.5`, `y → 5.5`, the unsafe region
    /// `x ≥ 3`), or (`swapped`) each driven by the other's value: `x` jumps to about 5.5, into
    /// the unsafe region, at the first step.
    fn two_states(swapped: bool) -> SubsystemJob {
        let (fx, fy) = if swapped {
            ("0.5*y + 2.75 + 0.001*s1", "0.5*x + 0.25 + 0.001*s2")
        } else {
            ("0.5*x + 0.25 + 0.001*s1", "0.5*y + 2.75 + 0.001*s2")
        };
        let text = format!(
            "name = \"two states\"\n[subsystem]\nstates = [\"x\", \"y\"]\n\
             noise = {{ s1 = \"normal\", s2 = \"normal\" }}\n[subsystem.dynamics]\n\
             x = \"{fx}\"\ny = \"{fy}\"\n[subsystem.sets]\n\
             state = {{ x = [0, 10], y = [0, 10] }}\n[regions]\n\
             start = {{ box = {{ x = [0.4, 0.6], y = [5.4, 5.6] }}, quantifier = \"all\" }}\n\
             far = {{ box = {{ x = [3, 10], y = [0, 10] }}, quantifier = \"any\" }}\n\
             [safety]\ninitial = \"start\"\nunsafe = [\"far\"]\nhorizon = 5\n\
             [synthesis]\nbarrier_degree = 2\nforms = [\"tube\"]\n"
        );
        let case = case_file::parse(&text, "two-states.toml").expect("parses");
        SubsystemJob::from_case(&case, 0, &SynthesisSettings::default())
    }

    #[test]
    fn a_tube_whose_entries_are_not_the_states_in_order_is_rejected_with_its_path() {
        // The honest tube of the uncoupled system, its entries listed y first: against the
        // swapped system, paired by position, it would "prove" the unsafe system safe.
        let honest = two_states(false).solve().expect("solves");
        let mut r = honest.clone();
        let t = cert(&mut r).tube.clone().expect("a tube");
        assert_eq!(
            t.tube.iter().map(|e| e.0.as_str()).collect::<Vec<_>>(),
            ["x", "y"]
        );
        assert!(t.bound < 1e-100, "{}", t.bound);
        let swapped = two_states(true);
        type Entries = Vec<(String, f64, f64)>;
        let reordered = |f: &dyn Fn(&mut Entries)| {
            let mut r = honest.clone();
            if let Some(t) = cert(&mut r).tube.as_mut() {
                f(&mut t.tube);
            }
            r
        };
        let mut forged = reordered(&|t| t.reverse());
        let verdict = reprove(&swapped, &mut forged);
        assert!(
            matches!(&verdict, Err(Rejection::Names(why)) if why.contains("certificate.proof.tube[0][0]")),
            "{verdict:?}"
        );
        // Duplicated, missing and extra entries, against the job they were proved for.
        let own = two_states(false);
        type Edit = fn(&mut Entries);
        let edits: [(Edit, &str); 4] = [
            (|t| t[1].0 = "x".into(), "[1][0]: `x` is listed twice"),
            (|t| drop(t.pop()), "`y` missing"),
            (
                |t| t.push(("z".into(), 0.0, 1.0)),
                "[2][0]: `z` is not one of",
            ),
            (|t| t.reverse(), "[0][0]: `y` where"),
        ];
        for (edit, says) in edits {
            let mut r = reordered(&|t| edit(t));
            let verdict = reprove(&own, &mut r);
            assert!(
                matches!(&verdict, Err(Rejection::Names(why)) if why.contains(says)),
                "{says}: {verdict:?}"
            );
        }
        let mut r = honest.clone();
        reprove(&own, &mut r).expect("the honest tube re-proves");
    }

    #[test]
    fn a_certificate_crosses_a_boundary_with_its_own_forms_fields_only() {
        use crate::forms::certified::{Certified, WireCertified};
        let sos_job = job(0);
        let sos = sos_job.solve().expect("solves");
        let mut tube_job = job(0);
        tube_job.case.synthesis.forms = vec!["tube".into()];
        let tube = tube_job.solve().expect("solves");
        let (mut s, mut t) = (sos.clone(), tube.clone());
        assert_eq!(cert(&mut s).method, CertificateMethod::Sos);
        assert_eq!(cert(&mut t).method, CertificateMethod::Tube);
        let tube_object = cert(&mut t).tube.clone();
        let sdp = cert(&mut s).sdp;
        // Another form's fields set in memory do not survive the boundary (JSON or bincode's
        // mirror): the form's type has no place for them; the result still re-proves.
        let across = |honest: &SynthesisReport, j: &SubsystemJob, f: &dyn Fn(&mut Certificate)| {
            let mut r = honest.clone();
            f(cert(&mut r));
            let c = Certified::of(cert(&mut r)).expect("complete");
            let json = serde_json::to_string(&c).expect("writes");
            let back: Certified = serde_json::from_str(&json).expect("reads");
            let wire: Certified = WireCertified::from(back).into();
            *cert(&mut r) = wire.into_certificate();
            reprove(j, &mut r).expect("re-proves");
            cert(&mut r).clone()
        };
        let c = across(&sos, &sos_job, &|c| c.tube = tube_object.clone());
        assert!(c.tube.is_none());
        let c = across(&tube, &tube_job, &|c| {
            c.sdp = sdp;
            c.barrier_text = "T^2".into();
            c.solver.status = "optimal".into();
        });
        assert!(c.sdp.is_none());
        assert_eq!(c.barrier_text, "0");
        assert_eq!(
            c.solver.status,
            crate::forms::tube::certificate::TUBE_SOLVER
        );
        // In JSON another form's field, or a missing one, is an error.
        let json = serde_json::to_value(cert(&mut t).clone()).expect("writes");
        let mut extra = json.clone();
        extra["proof"]["eta"] = serde_json::json!(0.5);
        let e = serde_json::from_value::<Certificate>(extra).expect_err("refused");
        assert!(e.to_string().contains("unknown field `eta`"), "{e}");
        let mut missing = json;
        missing["proof"].as_object_mut().unwrap().remove("radius");
        let e = serde_json::from_value::<Certificate>(missing).expect_err("refused");
        assert!(e.to_string().contains("missing field `radius`"), "{e}");
    }

    #[test]
    fn a_certificate_for_noise_free_dynamics_is_rejected() {
        let j = job(1);
        let mut quiet = j.clone();
        let noise: Vec<String> = quiet
            .case
            .subsystem
            .noise
            .drain(..)
            .map(|(n, _)| n)
            .collect();
        for n in noise {
            quiet.case.subsystem.parameters.insert(n, 0.0);
        }
        let mut r = quiet.solve().expect("solves");
        assert!(
            r.outcome.certificate().is_some(),
            "noise-free room verifies"
        );
        let verdict = reprove(&j, &mut r);
        assert!(
            matches!(verdict, Err(Rejection::NotProved(_))),
            "{verdict:?}"
        );
    }
}
