//! The counterexample to the paper's Theorem 4.2 step (docs/soundness.md, "Why not Theorem
//! 4.2"): N decoupled scalar systems `x_i⁺ = 0.5·s_i`, `s_i ~ N(0, 1)` independent, with the
//! sub-barriers `B_i = x_i²`, `X0 = {|x_i| ≤ 0.5}` (η = 0.25), `Xu = {some |x_i| ≥ 1}` (β = 1),
//! `E[B_i(x⁺)] = 0.25 ≤ κ̂·B_i + c` with `κ̂ = 0.5`, `c = 0.25`, horizon `T_d = 1` (one
//! transition, states `x(0)`, `x(1)`). The gains are 0, so every small-gain condition holds and
//! Theorem 4.2 would give the network the CBC `max_i B_i` with the same constants; Theorem 3.3
//! then claims `P(violation) ≤ 1 − (1 − η/β)(1 − c/β) = 0.4375` for every N. The truth is
//! `1 − (1 − P(|s| ≥ 2))^N`: 0.372 at N = 10, 0.9906 at N = 100. The union bound we certify,
//! `Σ_i ϰ_i`, stays above it.

use crate::common::*;
use smallgain_barrier::{kushner_bound, KushnerCase};

/// `P(|s| ≥ r)` for a standard normal `s`, by composite Simpson on `[0, r]` (error ≪ 1e-12).
fn two_sided_tail(r: f64) -> f64 {
    let n = 20_000;
    let h = r / n as f64;
    let phi = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut s = phi(0.0) + phi(r);
    for k in 1..n {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * phi(k as f64 * h);
    }
    1.0 - 2.0 * s * h / 3.0
}

/// `E[max_i 0.25·s_i²]` over N independent standard normals: `∫_0^∞ 1 − F(t)^N dt` with
/// `F(t) = P(0.25·s² ≤ t) = 1 − P(|s| ≥ 2√t)`.
fn expected_max_barrier(n: i32) -> f64 {
    let (steps, top) = (4000, 10.0);
    let h = top / steps as f64;
    (0..steps)
        .map(|k| {
            let t = (k as f64 + 0.5) * h;
            1.0 - (1.0 - two_sided_tail(2.0 * t.sqrt())).powi(n)
        })
        .sum::<f64>()
        * h
}

#[test]
fn theorem_4_2_with_theorem_3_3_is_not_sound() {
    let (eta, beta, c, kappa_hat) = (0.25, 1.0, 0.25, 0.5);
    // Each subsystem's certificate is valid: E[B_i(x⁺)] = 0.25·E[s²] = 0.25 ≤ κ̂·B_i + c.
    let per = kushner_bound(eta, beta, c, kappa_hat, Some(1));
    assert_eq!(per.case, KushnerCase::Martingale);
    assert!((per.value - 0.4375).abs() < 1e-15, "{per:?}");
    // Per subsystem the bound is sound: P(|x_i(1)| ≥ 1) = P(|s| ≥ 2).
    let q = two_sided_tail(2.0);
    assert!((q - 0.045500263896).abs() < 1e-9, "{q}");
    assert!(q <= per.value);
    for (n, truth_want, max_want) in [(10, 0.372, 0.9499), (100, 0.9906, 1.9265)] {
        let truth = 1.0 - (1.0 - q).powi(n);
        assert!((truth - truth_want).abs() < 5e-4, "N = {n}: {truth}");
        // Theorem 4.2 + 3.3: the same 0.4375 for every N, below the truth at N = 100.
        let composed = kushner_bound(eta, beta, c, kappa_hat, Some(1)).value;
        if n == 100 {
            assert!(composed < truth, "N = {n}: {composed} vs {truth}");
        }
        // The union bound over subsystems is sound (trivial here, and never below the truth).
        let union = (n as f64 * per.value).min(1.0);
        assert!(union >= truth);
        // The step that fails: E[max_i B_i(x⁺)] ≤ κ̂·max_i B_i(x) + c at x = 0.
        let lhs = expected_max_barrier(n);
        assert!(
            (lhs - max_want).abs() < 1e-3,
            "N = {n}: E[max B_i⁺] = {lhs}"
        );
        assert!(lhs > kappa_hat * 0.0 + c);
    }
}

#[test]
fn monte_carlo_agrees_with_the_exact_value_at_ten_subsystems() {
    // xorshift64* and Box–Muller: 20 000 runs of 10 systems, one step each.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        ((state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let runs = 20_000;
    let mut violated = 0;
    for _ in 0..runs {
        let mut any = false;
        for _ in 0..10 {
            let (u1, u2) = (uniform(), uniform());
            let s = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            any |= (0.5 * s).abs() >= 1.0;
        }
        violated += any as usize;
    }
    let p = violated as f64 / runs as f64;
    // 0.372 ± 5 standard deviations (0.0034 each).
    assert!((p - 0.372).abs() < 0.018, "{p}");
}

/// The tube form on the embedded room: it wins, `verify` re-proves it, and a tube whose printed
/// radius or box was widened is rejected (never accepted with the old bound).
#[test]
fn a_tube_certificate_is_re_proved_and_tampering_is_caught() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().to_string_lossy().into_owned();
    let o = smallgain(&["run", "--forms", "tube", "--in-process", "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = dir.path().join("report.json");
    let text = std::fs::read_to_string(&file).expect("report");
    let r: serde_json::Value = serde_json::from_str(&text).expect("json");
    let cert = &r["classes"][0]["report"]["outcome"]["certificate"];
    assert_eq!(cert["proof"]["form"], "tube", "{cert}");
    assert_eq!(cert["bound"]["case"], "tube");
    let tube = &cert["proof"];
    let bound = cert["bound"]["value"].as_f64().expect("bound");
    assert!(bound > 0.0 && bound < 1e-4, "{bound}");
    assert!(std::fs::read_to_string(dir.path().join("report.md"))
        .expect("report.md")
        .contains("form: **tube**"));
    let ok = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(ok.status.code(), Some(0), "{}", stdout(&ok));
    let tamper = |what: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut t = r.clone();
        edit(&mut t["classes"][0]["report"]["outcome"]["certificate"]);
        let path = dir.path().join(format!("tampered-{what}.json"));
        std::fs::write(&path, t.to_string()).expect("write");
        let v = smallgain(&["verify", &path.to_string_lossy()]);
        assert_eq!(v.status.code(), Some(4), "{what}: {}", stdout(&v));
    };
    let radius = tube["radius"].as_f64().expect("radius");
    // A larger radius (a smaller tail): the box is no longer invariant.
    tamper("radius", &|c| c["proof"]["radius"] = (radius * 1.05).into());
    // A box reaching into the unsafe set.
    tamper("box", &|c| c["proof"]["tube"][0][1] = 16.5.into());
    // A smaller stored bound than the tube supports.
    tamper("bound", &|c| c["bound"]["value"] = (bound / 10.0).into());
}
