//! What the exact-answer tests share: the scalar linear-Gaussian case `x⁺ = a·x + σ·s` and
//! its band-exit probability by a dynamic program over the stopped chain.

#![allow(dead_code)]

pub mod digits;

/// The scalar linear-Gaussian case (`a = 0.5`, `σ = 0.1`, `X0 = [−0.05, 0.05]`, unsafe
/// `|x| ≥ 0.4`, horizon 5, controller 0) with the given barrier degree.
pub fn case_text(barrier_degree: u32) -> String {
    format!(
        r#"
name = "scalar linear-Gaussian"
[network]
count = 1
topology = "ring"
[subsystem]
states = ["x"]
inputs = ["u"]
internal_inputs = []
outputs = []
noise = {{ s = "normal" }}
[subsystem.dynamics]
x = "0.5*x + 0*u + 0.1*s"
[subsystem.sets]
state = {{ x = [-1, 1] }}
input = {{ u = [-1, 1] }}
[regions]
p0 = {{ box = {{ x = [-0.05, 0.05] }}, quantifier = "any" }}
p1 = {{ box = {{ x = [-1, -0.4] }}, quantifier = "any" }}
p2 = {{ box = {{ x = [0.4, 1] }}, quantifier = "any" }}
[safety]
initial = "p0"
unsafe = ["p1", "p2"]
horizon = 5
[synthesis]
barrier_degree = {barrier_degree}
method = "fixed"
controller = {{ u = "0" }}
"#
    )
}

/// The chain `x⁺ = a·x + σ·s` started at `x0`, and the band `|x| < edge` it must stay in.
pub struct Chain {
    /// The coefficient `a`.
    pub a: f64,
    /// The noise scale `σ`.
    pub sigma: f64,
    /// The band's half-width.
    pub edge: f64,
    /// The initial state.
    pub x0: f64,
}

/// The case's chain: `a = 0.5`, `σ = 0.1`, band `|x| < 0.4`, started at the end of `X0`
/// (the exit probability grows with `|x0|`, so that is the worst initial state).
pub const CASE_CHAIN: Chain = Chain {
    a: 0.5,
    sigma: 0.1,
    edge: 0.4,
    x0: 0.05,
};

/// P(the chain reaches `|x| ≥ edge` within `t` transitions), by the dynamic program
/// `V_k(x) = 1 − ∫_{|y|<edge} (1 − V_{k−1}(y)) φ_σ(y − a x) dy` on a grid of `n` points
/// (trapezoid rule; the integrand is smooth and tiny at the ends).
pub fn exit_probability(c: &Chain, t: u32, n: usize) -> f64 {
    let (a, sigma, edge) = (c.a, c.sigma, c.edge);
    let h = 2.0 * edge / (n - 1) as f64;
    let ys: Vec<f64> = (0..n).map(|i| -edge + i as f64 * h).collect();
    let phi =
        |z: f64| (-0.5 * (z / sigma).powi(2)).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    let step = |v: &[f64], x: f64| -> f64 {
        let mut inside = 0.0;
        for (i, &y) in ys.iter().enumerate() {
            let w = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
            inside += w * (1.0 - v[i]) * phi(y - a * x);
        }
        1.0 - inside * h
    };
    let mut v = vec![0.0; n];
    for _ in 1..t {
        v = ys.iter().map(|&x| step(&v, x)).collect();
    }
    step(&v, c.x0)
}

/// Asserts that a certified `bound` is sound (≥ the true probability) and within `factor`
/// of it.
pub fn assert_sound_within(bound: f64, truth: f64, factor: f64) {
    assert!(
        bound >= truth,
        "certified {bound:e} below the true {truth:e}"
    );
    assert!(
        bound <= factor * truth,
        "certified {bound:e} vs true {truth:e} (more than {factor}×)"
    );
}
