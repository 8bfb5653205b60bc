//! Exact-answer test of the polynomial SOS form: a scalar linear-Gaussian system
//! `x⁺ = a·x + σ·s` whose band-exit probability is computed by a fine dynamic program over the
//! stopped chain. The certified bound must be at least the true probability, and within a
//! stated factor of it.

use crate::common;

use crate::common::digits::bump_last_digit;
use crate::common::{case_text, exit_probability, CASE_CHAIN};

use smallgain_barrier::{synthesize, CsbcProblem, SynthesisSettings};
use smallgain_model::{case_file, ControllerMethod};
use smallgain_poly::Poly;

#[test]
fn certified_bound_is_above_the_true_exit_probability_and_close_to_it() {
    let case = case_file::parse(&case_text(6), "scalar.toml").expect("parses");
    let p = CsbcProblem::from_case(&case, 0).expect("problem");
    let st = SynthesisSettings {
        method: ControllerMethod::Fixed,
        barrier_degree: 6,
        ..SynthesisSettings::default()
    };
    let report = synthesize(&p, &st, Some(vec![Poly::zero()]));
    let cert = report.outcome.certificate().expect("verified certificate");
    assert!(cert.sdp.is_some() && !cert.centring.is_empty());
    let bound = cert.bound.value;
    // The worst initial state is an end of X0 (the exit probability grows with |x0|).
    let truth = exit_probability(&CASE_CHAIN, 5, 4001);
    assert!(truth > 1e-3 && truth < 3e-3, "truth {truth:e}");
    // Stated factor: a degree-6 polynomial barrier is within 20× of the truth here (measured
    // 2.66e-2 against 1.96e-3).
    common::assert_sound_within(bound, truth, 20.0);
}

/// The certified bound of the SOS form at `degree` (method `fixed`, controller 0).
fn certified_at(degree: u32) -> f64 {
    let case = case_file::parse(&case_text(6), "scalar.toml").expect("parses");
    let p = CsbcProblem::from_case(&case, 0).expect("problem");
    let st = SynthesisSettings {
        method: ControllerMethod::Fixed,
        barrier_degree: degree,
        ..SynthesisSettings::default()
    };
    let report = synthesize(&p, &st, Some(vec![Poly::zero()]));
    let Some(cert) = report.outcome.certificate() else {
        panic!(
            "degree {degree}: no verified certificate: {:?}",
            report.outcome
        );
    };
    assert_eq!(cert.barrier_centred.degree(), degree);
    cert.bound.value
}

#[test]
fn higher_degrees_are_proved_above_the_truth_and_closer_to_it() {
    let truth = exit_probability(&CASE_CHAIN, 5, 4001);
    // Stated factor: degree 10 and 12 barriers (whose conditions are all univariate here, so
    // the exact univariate proof settles them) are within 10× of the truth (measured 6.9×:
    // 1.356e-2 against 1.963e-3, both degrees).
    const CASES: &[(u32, f64)] = &[(10, 10.0), (12, 10.0)];
    for &(degree, factor) in CASES {
        let bound = certified_at(degree);
        eprintln!(
            "degree {degree}: certified {bound:e}, true {truth:e}, ratio {:.2}",
            bound / truth
        );
        assert!(
            bound >= truth,
            "degree {degree}: {bound:e} below the true {truth:e}"
        );
        assert!(
            bound <= factor * truth,
            "degree {degree}: certified {bound:e} vs true {truth:e}"
        );
    }
}

#[test]
fn a_perturbed_printed_coefficient_is_reproved_with_its_constants_or_rejected() {
    use smallgain_barrier::{synthesis::subsystem_bound, verify};
    let case = case_file::parse(&case_text(6), "scalar.toml").expect("parses");
    let p = CsbcProblem::from_case(&case, 0).expect("problem");
    let st = SynthesisSettings {
        method: ControllerMethod::Fixed,
        barrier_degree: 6,
        ..SynthesisSettings::default()
    };
    let report = synthesize(&p, &st, Some(vec![Poly::zero()]));
    let cert = report.outcome.certificate().expect("verified certificate");
    let states = vec!["x".to_string()];
    // The printed text re-parses to the proved polynomial exactly.
    let mut back = cert.clone();
    back.restore(&states).expect("re-parses");
    assert_eq!(back.barrier_centred, cert.barrier_centred);
    assert!(verify::verify(&p, &back).verified);
    // One coefficient changed in its last printed digit: re-proved with the stored constants
    // (so the bound recomputed from them holds for the changed B) or rejected.
    let mut bumped = cert.clone();
    bumped.barrier_centred_text = bump_last_digit(&cert.barrier_centred_text);
    assert_ne!(bumped.barrier_centred_text, cert.barrier_centred_text);
    bumped.restore(&states).expect("re-parses");
    let v = verify::verify(&p, &bumped);
    if v.verified {
        let b = subsystem_bound(&p, bumped.eta, &bumped.sum_form);
        assert_eq!(b.value, cert.bound.value);
    }
    // A change that breaks a condition (B scaled by 0.9 misses B ≥ β = 1 on Xu) is rejected.
    let mut broken = cert.clone();
    broken.barrier_centred_text = cert.barrier_centred.scale(0.9).to_string();
    broken.restore(&states).expect("re-parses");
    let v = verify::verify(&p, &broken);
    assert!(!v.verified);
    assert!(v
        .conditions
        .iter()
        .any(|c| c.name.starts_with("sos3") && !c.proved));
}

/// The room of `examples/room.toml` (T_d = 10) under the controller its searched degree-12
/// certificate uses: the centred power family of Lemma 6.1's program
/// (`lemma61::PowerSeed`, the degree ladder's last rung) at degree 10 proves a per-room bound
/// below 10⁻⁸ (measured 9.3e-10; the free SOS barrier stalls at 1.6e-8–2.8e-8 at degree 12),
/// the gain that lets 10⁶ rooms prove P ≥ 0.999.
#[test]
fn the_power_family_proves_the_room_below_1e_minus_8() {
    use smallgain_barrier::centring::centring_of;
    use smallgain_barrier::lemma61::{self, ControllerForm, Lemma61Params, PowerSeed};
    use smallgain_barrier::sum_to_max::SumForm;
    use smallgain_barrier::synthesis::subsystem_bound;
    use smallgain_barrier::tighten::{tighten, Constants, Found};
    use smallgain_poly::{parse_poly, Var};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let case = case_file::load(&root.join("examples/room.toml")).expect("example parses");
    let p = CsbcProblem::from_case(&case, 0).expect("problem");
    let k = parse_poly(
        "-0.16369241259510042*T + 3.7827707334682126",
        &|n| (n == "T").then(|| Var::new("T")),
        &|_| None,
    )
    .expect("controller");
    // Centre T = 19.7 (z = −0.075 in the centring T = 20 + 4z), scale: to T = 17.
    let seed = PowerSeed {
        centre: -0.075,
        scale: 0.675,
        degree: 10,
    };
    let prm = Lemma61Params {
        kappa_bar: 1.0 - 1e-4,
        gamma_sum: 0.99 * 1e-4 / 4.0,
        c_weight: p.horizon as f64,
        rho_weight: 0.0,
        barrier_degree: 10,
        multiplier_degree: None,
        margin: 1e-6,
        seed: Some(seed),
    };
    let lp = lemma61::build(&p, &ControllerForm::Fixed(vec![k.clone()]), &prm);
    let sol = lp
        .prog
        .solve(&smallgain_sos::SolverOptions {
            tolerance: 1e-10,
            ..Default::default()
        })
        .expect("solves");
    assert!(sol.is_verified(), "{:?}", sol.status);
    let sdp = SumForm {
        kappa_bar: prm.kappa_bar,
        rho_bar: 0.0,
        c_bar: sol.value(&lp.c_bar),
    };
    let b = sol.poly(&lp.b);
    let found = |constants| Found {
        barrier: &b,
        controller: std::slice::from_ref(&k),
        alpha: sol.value(&lp.alpha),
        sdp,
        curve: None,
        constants,
    };
    let t = tighten(&p, &centring_of(&p), &found(Constants::Proved))
        .expect("the power barrier's constants are proved");
    // The sampled constants (which `certify` verifies, falling back to these where that fails)
    // are the proved ones up to the slack of a first proof: 10⁻⁴ relative, twice, for η; c̄
    // (6·10⁻¹¹ here) sits at the slack's floor, where the proved one needed a wider slack.
    let s = tighten(&p, &centring_of(&p), &found(Constants::Sampled)).expect("sampled");
    let close = |a: f64, b: f64, rel: f64| (a - b).abs() <= rel * b.abs().max(1e-300);
    assert!(close(s.eta, t.eta, 3e-4), "η {:e} vs {:e}", s.eta, t.eta);
    assert!(
        close(s.sum.c_bar, t.sum.c_bar, 0.05),
        "c̄ {:e} vs {:e}",
        s.sum.c_bar,
        t.sum.c_bar
    );
    assert!(close(s.alpha, t.alpha, 3e-4) && s.sum.kappa_bar == t.sum.kappa_bar);
    let bound = subsystem_bound(&p, t.eta, &t.sum).value;
    eprintln!(
        "power family, degree 10: proved {bound:e} (η {:e}, c̄ {:e})",
        t.eta, t.sum.c_bar
    );
    assert!(bound < 1e-8, "proved {bound:e}");
    // Not below what the barrier's own sampled minimum on X0 allows: η is B's maximum there.
    assert!(t.eta > 0.0 && bound > t.eta);
}
