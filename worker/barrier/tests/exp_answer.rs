//! Exact-answer test of the exponential barrier form (`B = exp(q)`, closed-form Gaussian MGF):
//! the scalar linear-Gaussian system `x⁺ = a·x + σ·s` of the SOS form's exact-answer test,
//! whose band-exit probability is computed by a fine dynamic program over the stopped chain.
//! The certified bound must be at least the true probability, and within a stated factor of it.

use crate::common;

use crate::common::digits::bump_last_digit;
use crate::common::{case_text, exit_probability, CASE_CHAIN};

use smallgain_barrier::forms::exp::search::{synthesize_exp, ExpSettings};
use smallgain_barrier::forms::exp::{exp_bound, prove_exp};
use smallgain_barrier::{CertificateMethod, CsbcProblem};
use smallgain_model::case_file;
use smallgain_poly::{parse_poly, Poly, Var};

fn problem() -> CsbcProblem {
    let case = case_file::parse(&case_text(2), "scalar.toml").expect("parses");
    CsbcProblem::from_case(&case, 0).expect("problem")
}

#[test]
fn certified_exp_bound_is_above_the_true_exit_probability_and_close_to_it() {
    let p = problem();
    let cert = synthesize_exp(&p, &[Poly::zero()], &ExpSettings::default()).expect("proved");
    assert_eq!(cert.method, CertificateMethod::Exp);
    assert!(cert.verification.verified);
    let bound = cert.bound.value;
    let truth = exit_probability(&CASE_CHAIN, 5, 2001);
    eprintln!(
        "exp form: certified {bound:e}, true {truth:e}, ratio {:.2}",
        bound / truth
    );
    assert!(truth > 1e-3 && truth < 3e-3, "truth {truth:e}");
    // Stated factor: the exponential barrier is within 20× of the truth here (measured 14.6×:
    // 2.86e-2 against 1.96e-3; the SOS form's degree 6 gives 2.66e-2). A convex quadratic
    // exponent needs 2aσ² < 1 − 0.5² for the decrease far out, which caps β/η near e^5.9.
    common::assert_sound_within(bound, truth, 20.0);
}

#[test]
fn a_perturbed_printed_exponent_is_reproved_with_its_own_bound_or_rejected() {
    let p = problem();
    let cert = synthesize_exp(&p, &[Poly::zero()], &ExpSettings::default()).expect("proved");
    let x = Var::new("x");
    let parse = |t: &str| parse_poly(t, &|n| (n == "x").then_some(x), &|_| None).expect("parses");
    // The printed text re-parses to the proved exponent exactly, and re-proves the same η.
    let q = parse(&cert.barrier_text);
    assert_eq!(q, cert.barrier);
    let (kb, cb) = (cert.sum_form.kappa_bar, cert.sum_form.c_bar);
    let (v, eta) = prove_exp(&p, &q, &[Poly::zero()], kb, cb).expect("applies");
    assert!(v.verified);
    assert_eq!(eta, cert.eta);
    // A last-digit change: re-proved, with η and the bound recomputed from the changed text.
    let bumped = parse(&bump_last_digit(&cert.barrier_text));
    assert_ne!(bumped, q);
    let (v, eta) = prove_exp(&p, &bumped, &[Poly::zero()], kb, cb).expect("applies");
    if v.verified {
        let b = exp_bound(&p, eta, &cert.sum_form);
        assert!(b.value < 1.0);
    }
    // A shifted exponent (q + 1: B scaled by e, so η exceeds the stored one) is re-proved
    // only with its own, larger η: the old bound is not reproduced.
    let (v, eta) =
        prove_exp(&p, &(&q + &Poly::constant(1.0)), &[Poly::zero()], kb, cb).expect("applies");
    assert!(eta > cert.eta);
    if v.verified {
        assert!(exp_bound(&p, eta, &cert.sum_form).value > cert.bound.value);
    }
    // q − 1 misses B ≥ β = 1 on Xu: rejected.
    let (v, _) =
        prove_exp(&p, &(&q - &Poly::constant(1.0)), &[Poly::zero()], kb, cb).expect("applies");
    assert!(!v.verified);
    assert!(v
        .conditions
        .iter()
        .any(|c| c.name.starts_with("unsafe") && !c.proved));
}

#[test]
fn uniform_noise_is_refused_with_a_note() {
    let text = case_text(2).replace(
        r#"noise = { s = "normal" }"#,
        r#"noise = { s = { uniform = [-1, 1] } }"#,
    );
    let case = case_file::parse(&text, "scalar.toml").expect("parses");
    let p = CsbcProblem::from_case(&case, 0).expect("problem");
    let e = synthesize_exp(&p, &[Poly::zero()], &ExpSettings::default()).unwrap_err();
    assert!(e.to_string().contains("Gaussian"), "{e}");
}
