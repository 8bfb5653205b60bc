//! From the best candidate to the certificate: the constants tightened after the solve
//! ([`crate::tighten`]), the independent verification ([`crate::verify`]), the input bounds
//! proved by SOS, and the re-solves with a larger margin when the verification fails.

use super::*;

/// SOS proof that the controller keeps `u ∈ U` on the decrease domain (part of the
/// certificate, beside the interval check in verification).
fn prove_inputs_by_sos(
    p: &CsbcProblem,
    k: &[Poly],
    solver: &SolverOptions,
) -> Result<(), InputProofError> {
    let s = lemma61::problem_scaling(p);
    let mut prog = SosProgram::new();
    for ((u, ku), (_, lo, hi)) in p.inputs.iter().zip(k).zip(&p.u_box.bounds) {
        let ku_unit = s.to_unit(ku).to_aff();
        for (i, piece) in p.decrease_domain.iter().enumerate() {
            let set = piece_set(piece, &s);
            let lo_c = &ku_unit - &Poly::constant(*lo).to_aff();
            let hi_c = &Poly::constant(*hi).to_aff() - &ku_unit;
            prog.add_nonneg_on(
                &format!("{u} >= {lo} on piece {i}"),
                &lo_c,
                &set,
                Multipliers::Auto,
                0.0,
            );
            prog.add_nonneg_on(
                &format!("{u} <= {hi} on piece {i}"),
                &hi_c,
                &set,
                Multipliers::Auto,
                0.0,
            );
        }
    }
    if prog.sos_constraints().is_empty() {
        return Ok(());
    }
    let sol = prog
        .solve(solver)
        .map_err(|e| InputProofError::Solver(e.to_string()))?;
    match sol.outcome(&Tolerances::default()) {
        Outcome::Verified => Ok(()),
        o => Err(InputProofError::NotProved(format!("{o:?}"))),
    }
}

/// Why the SOS proof that a controller stays in `U` failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum InputProofError {
    /// The solver failed (its message).
    #[error("{0}")]
    Solver(String),
    /// The program was solved but not proved (the solver's outcome).
    #[error("no SOS proof that the controller stays in U: {0}")]
    NotProved(String),
}

/// Verifies the best candidate; a certificate that misses verification by about the solver's
/// accuracy is re-solved with a 10× margin (same controller and κ̄), at most twice.
pub(super) fn certify_with_retries(
    search: &mut Search,
    mut best: Candidate,
    t0: Instant,
) -> SynthesisReport {
    let (p, st) = (search.p, search.st);
    let mut verification_seconds = 0.0;
    for attempt in 0..3 {
        if best.eta >= 1.0 - 1e-9 {
            return SynthesisReport {
                subsystem: p.index,
                outcome: SynthesisOutcome::NoCertificate {
                    reason: format!(
                        "the best barrier has η = {:.6} ≥ β = 1 on the initial set: it is no lower on the initial set than on the unsafe set, so it does not separate the initial and unsafe sets (the noise, the input set or the neighbours' range W let the unsafe set be reached from the initial set within the horizon; `run --diagnose` names the sets and what to change)",
                        best.eta
                    ),
                },
                solves: search.solves,
                synthesis_seconds: t0.elapsed().as_secs_f64() - verification_seconds,
                verification_seconds,
            };
        }
        let t1 = Instant::now();
        let (cert, failure) = certify(p, st, &best);
        verification_seconds += t1.elapsed().as_secs_f64();
        let Some(reason) = failure else {
            return SynthesisReport {
                subsystem: p.index,
                outcome: SynthesisOutcome::Verified {
                    certificate: Box::new(cert),
                },
                solves: search.solves,
                synthesis_seconds: t0.elapsed().as_secs_f64() - verification_seconds,
                verification_seconds,
            };
        };
        let retry = attempt < 2 && st.verify && {
            search.margin *= 10.0;
            let form = ControllerForm::Fixed(best.controller.clone());
            // At the candidate's own degree (a rung of the ladder may be above the settings').
            let mut at = st.clone();
            if best.barrier.degree() > st.barrier_degree {
                at.barrier_degree = best.barrier.degree();
                at.solver.tolerance = at.solver.tolerance.min(ladder::FINE_TOLERANCE);
            }
            let mut again = Search {
                p,
                st: &at,
                margin: search.margin,
                solves: 0,
                last_failure: String::new(),
                seed: None,
            };
            let c = again.evaluate(&form, best.kappa_bar);
            search.solves += again.solves;
            search.last_failure = again.last_failure;
            match c {
                Some(c) => {
                    best = c;
                    true
                }
                None => false,
            }
        };
        if !retry {
            let reason = if attempt < 2 && st.verify {
                format!(
                    "{reason}; re-solving with margin {:.0e} failed: {}",
                    search.margin, search.last_failure
                )
            } else {
                reason
            };
            return SynthesisReport {
                subsystem: p.index,
                outcome: SynthesisOutcome::Unverified {
                    certificate: Box::new(cert),
                    reason,
                },
                solves: search.solves,
                synthesis_seconds: t0.elapsed().as_secs_f64() - verification_seconds,
                verification_seconds,
            };
        }
    }
    unreachable!("the loop returns on its last attempt")
}

/// The certificate of a candidate (constants tightened after the solve where that succeeds,
/// [`crate::tighten`]; else the program's), its independent verification, and the first
/// failure. The constants are first the sampled ones ([`Constants::Sampled`]), whose one proof
/// is this verification; where it fails they are proved one by one and verified again.
fn certify(
    p: &CsbcProblem,
    st: &SynthesisSettings,
    best: &Candidate,
) -> (Certificate, Option<String>) {
    let centring = centring_of(p);
    if !st.verify {
        let cert = certificate_of(p, st, best, &centring, None);
        return (cert, Some("verification was switched off".into()));
    }
    let input_proof = prove_inputs_by_sos(p, &best.controller, &st.solver);
    let tightened = |constants| {
        let found = Found {
            barrier: &best.barrier,
            controller: &best.controller,
            alpha: best.alpha,
            sdp: best.sum,
            curve: (!best.curve.is_empty()).then_some(&best.curve[..]),
            constants,
        };
        tighten(p, &centring, &found).ok()
    };
    let verified = |tight| {
        let mut cert = certificate_of(p, st, best, &centring, tight);
        cert.verification = verify::verify(p, &cert);
        cert.certified_event = crate::exit::event_of(p, &cert);
        cert
    };
    let cert = match tightened(Constants::Sampled).map(|t| verified(Some(t))) {
        Some(cert) if cert.verification.verified => cert,
        _ => {
            #[cfg(test)]
            tests::FALLBACKS.set(tests::FALLBACKS.get() + 1);
            verified(tightened(Constants::Proved))
        }
    };
    let failed = cert.verification.first_failure("violated at");
    let failure = failed.or(input_proof.err().map(|e| e.to_string()));
    (cert, failure)
}

/// The certificate of a candidate with the tightened constants `tight` (the program's where
/// `None`), not yet verified.
fn certificate_of(
    p: &CsbcProblem,
    st: &SynthesisSettings,
    best: &Candidate,
    centring: &[CentredAxis],
    tight: Option<Tightened>,
) -> Certificate {
    let sdp = SdpConstants {
        eta: best.eta,
        beta: 1.0,
        alpha: best.alpha,
        sum_form: best.sum,
        bound: best.bound,
    };
    let (barrier, eta, alpha, sum) = match tight {
        Some(t) => (t.barrier, t.eta, t.alpha, t.sum),
        None => (best.barrier.clone(), best.eta, best.alpha, best.sum),
    };
    let max = max_form_for(p, st.gain_budget, eta, alpha, sum).unwrap_or(best.max);
    let user = user_poly(&barrier, centring);
    Certificate {
        subsystem: p.index,
        barrier_text: user.to_string(),
        barrier: user,
        centring: centring.to_vec(),
        barrier_centred_text: barrier.to_string(),
        barrier_centred: barrier,
        controller_text: best.controller.iter().map(|k| k.to_string()).collect(),
        controller: best.controller.clone(),
        eta,
        beta: 1.0,
        alpha,
        sum_form: sum,
        max_form: max,
        gain: gain_of(max.rho, alpha),
        bound: subsystem_bound(p, eta, &sum),
        solver: best.evidence.clone(),
        verification: Verification::default(),
        method: crate::certificate::CertificateMethod::Sos,
        sdp: Some(sdp),
        cegis: None,
        tube: None,
        grid: None,
        certified_event: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        /// How often [`certify`] fell back to proved constants on this thread.
        pub(super) static FALLBACKS: Cell<u32> = const { Cell::new(0) };
    }

    /// The room of `examples/room.toml` under its fixed controller, synthesised with
    /// `spoil`ed sampled constants or not: the certificate and how often `certify` fell back.
    fn room(spoil: bool) -> (Certificate, u32) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let case = smallgain_model::case_file::load(&root.join("examples/room.toml"))
            .expect("example parses");
        let p = CsbcProblem::from_case(&case, 0).expect("problem");
        let st = SynthesisSettings {
            method: ControllerMethod::Fixed,
            barrier_degree: 2,
            ..SynthesisSettings::default()
        };
        // The example's controller.
        let k = smallgain_poly::parse_poly(
            "-0.012*T + 0.8",
            &|n| (n == "T").then(|| smallgain_poly::Var::new("T")),
            &|_| None,
        )
        .expect("controller");
        FALLBACKS.set(0);
        crate::tighten::tests::SPOIL_SAMPLED.set(spoil);
        let report = synthesize(&p, &st, Some(vec![k]));
        crate::tighten::tests::SPOIL_SAMPLED.set(false);
        let cert = report
            .outcome
            .certificate()
            .expect("a verified certificate")
            .clone();
        (cert, FALLBACKS.get())
    }

    /// Sampled constants the verification refutes are replaced by proved ones, verified again:
    /// the certificate is still verified, with the proved path's constants.
    #[test]
    fn refuted_sampled_constants_fall_back_to_proved_ones() {
        let (plain, plain_fallbacks) = room(false);
        assert_eq!(
            plain_fallbacks, 0,
            "the room's sampled constants verify as they are"
        );
        let (spoiled, fallbacks) = room(true);
        assert!(fallbacks >= 1, "the spoiled constants were not refuted");
        assert!(spoiled.verification.verified);
        assert!(spoiled.bound.value < 1.0 && spoiled.eta > 0.0);
        // The proved constants differ from the sampled ones only by the proofs' slack.
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
        assert!(rel(spoiled.bound.value, plain.bound.value) < 1e-2);
    }
}
