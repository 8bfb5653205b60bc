//! Exact-answer test of the tube form on scalar linear-Gaussian systems `x⁺ = a·x + σ·s`:
//! the certified bound is at least the true probability of leaving the safe band within the
//! horizon (computed here by a fine dynamic programme over the band), and within a stated
//! factor of it.

use smallgain_barrier::forms::tube::{
    gaussian_two_sided_tail, prove_tube, synthesize_tube, TubeSettings,
};
use smallgain_barrier::CsbcProblem;
use smallgain_model::case_file;

fn case(a: f64, sigma: f64, horizon: u32) -> CsbcProblem {
    let text = format!(
        r#"
name = "scalar linear Gaussian"
[network]
count = 1
topology = "ring"
[subsystem]
states = ["x"]
noise = {{ s = "normal" }}
[subsystem.dynamics]
x = "{a}*x + {sigma}*s"
[subsystem.sets]
state = {{ x = [-3, 3] }}
[regions]
start = {{ box = {{ x = [-0.1, 0.1] }}, quantifier = "all" }}
low = {{ box = {{ x = [-3, -1] }}, quantifier = "any" }}
high = {{ box = {{ x = [1, 3] }}, quantifier = "any" }}
[safety]
initial = "start"
unsafe = ["low", "high"]
horizon = {horizon}
"#
    );
    let c = case_file::parse(&text, "scalar.toml").expect("parses");
    CsbcProblem::from_case(&c, 0).expect("problem")
}

fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// `max_{|x0| ≤ 0.1} P(some |x(k)| ≥ 1, 1 ≤ k ≤ T)`: `V_{t+1}(x) = P(|x⁺| ≥ 1) + ∫_{−1}^{1}
/// V_t(y) p(y | x) dy` on a grid of the band, the integral by cell masses (exact Gaussian
/// CDF differences) with the value at the cell centre.
fn exit_probability(a: f64, sigma: f64, horizon: u32) -> f64 {
    let k = 1000;
    let h = 2.0 / k as f64;
    let centre = |i: usize| -1.0 + (i as f64 + 0.5) * h;
    let mut v = vec![0.0f64; k];
    for _ in 0..horizon {
        let next: Vec<f64> = (0..k)
            .map(|i| {
                let m = a * centre(i);
                let out = normal_cdf((-1.0 - m) / sigma) + 1.0 - normal_cdf((1.0 - m) / sigma);
                let inside: f64 = (0..k)
                    .map(|j| {
                        let lo = -1.0 + j as f64 * h;
                        v[j] * (normal_cdf((lo + h - m) / sigma) - normal_cdf((lo - m) / sigma))
                    })
                    .sum();
                out + inside
            })
            .collect();
        v = next;
    }
    (0..k)
        .filter(|&i| centre(i).abs() <= 0.1)
        .map(|i| v[i])
        .fold(0.0, f64::max)
}

#[test]
fn the_gaussian_tail_is_rounded_upwards() {
    // Mills-ratio bounds φ(r)/r·(1 − 1/r²) ≤ P(s > r) ≤ φ(r)/r.
    for r in [2.0f64, 5.0, 10.0, 20.0, 30.0] {
        let phi = (-0.5 * r * r).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let t = gaussian_two_sided_tail(r);
        assert!(t >= 2.0 * phi / r * (1.0 - 1.0 / (r * r)), "r = {r}: {t}");
        assert!(t <= 2.0 * phi / r * (1.0 + 1e-9), "r = {r}: {t}");
    }
    assert_eq!(gaussian_two_sided_tail(0.0), 1.0);
    assert!(gaussian_two_sided_tail(60.0) > 0.0, "no underflow to 0");
}

#[test]
fn tube_bounds_the_exit_probability_within_a_stated_factor() {
    let st = TubeSettings::default();
    // (a, σ, T, factor): for a = 0 the tube is nearly tight (each step exits independently
    // with P(|σ s| ≥ 1), the tube counts T such draws and its box edge sits just inside the
    // band), for a = 0.3 the box's worst case |a|·ρ + σ r ≤ ρ costs a factor.
    for (a, sigma, horizon, factor) in [(0.0, 0.3, 10, 1.05), (0.3, 0.25, 10, 60.0)] {
        let p = case(a, sigma, horizon);
        let cert = synthesize_tube(&p, &[], &st).expect("a tube");
        assert!(cert.verification.verified);
        let truth = exit_probability(a, sigma, horizon);
        println!("a = {a}: certified {:.4e}, true {truth:.4e}", cert.bound);
        assert!(
            cert.bound >= truth,
            "a = {a}: certified {} < true {truth}",
            cert.bound
        );
        assert!(
            cert.bound <= factor * truth,
            "a = {a}: certified {} > {factor} × true {truth}",
            cert.bound
        );
        // Re-proved from its printed numbers; a larger radius is refuted.
        let again = prove_tube(&p, &[], &cert.tube, cert.radius, st.max_boxes).expect("runs");
        assert!(again.verified);
        let wider =
            prove_tube(&p, &[], &cert.tube, cert.radius * 1.01 + 0.01, st.max_boxes).expect("runs");
        assert!(!wider.verified);
    }
}

#[test]
fn room_with_the_papers_controller() {
    // examples/room.toml, one room, neighbours anywhere in W = [17, 23]², u = −0.012 T + 0.8.
    let text = include_str!("../../../examples/room.toml");
    let c = case_file::parse(text, "room.toml").expect("parses");
    let p = CsbcProblem::from_case(&c, 0).expect("problem");
    let t = smallgain_poly::Var::new("T");
    let u = smallgain_poly::Poly::var(t).scale(-0.012) + smallgain_poly::Poly::constant(0.8);
    let t0 = std::time::Instant::now();
    let cert = synthesize_tube(&p, &[u], &TubeSettings::default()).expect("a tube");
    println!(
        "room: tube {:?}, r = {:.4}, {} draws, bound {:.3e} per room ({:.2} s)",
        cert.tube,
        cert.radius,
        cert.draws,
        cert.bound,
        t0.elapsed().as_secs_f64()
    );
    assert!(cert.verification.verified);
    assert_eq!(cert.draws, 10);
    // The nominal closed loop keeps [17, 23] with margin ≥ 0.44 °C against 0.1·s: r ≥ 4.
    assert!(cert.radius >= 4.0 && cert.bound < 1e-3, "{cert:?}");
}

#[test]
fn room_with_a_steeper_controller() {
    // A steeper linear controller u = 0.56 − 0.16·(T − 20) still maps [17, 23] into U = [0, 1]
    // and contracts the closed loop harder: the tube's radius grows to about 16.6σ (neighbours still
    // anywhere in W = [17, 23]²).
    let text = include_str!("../../../examples/room.toml");
    let c = case_file::parse(text, "room.toml").expect("parses");
    let p = CsbcProblem::from_case(&c, 0).expect("problem");
    let t = smallgain_poly::Var::new("T");
    let u = smallgain_poly::Poly::var(t).scale(-0.16) + smallgain_poly::Poly::constant(0.56 + 3.2);
    let cert = synthesize_tube(&p, &[u], &TubeSettings::default()).expect("a tube");
    println!(
        "room, steep controller: tube {:?}, r = {:.4}, bound {:.3e} per room, {:.3e} for 10^6 rooms",
        cert.tube,
        cert.radius,
        cert.bound,
        1e6 * cert.bound
    );
    assert!(cert.verification.verified);
    assert!(cert.radius > 15.0 && 1e6 * cert.bound < 1e-50, "{cert:?}");
}
