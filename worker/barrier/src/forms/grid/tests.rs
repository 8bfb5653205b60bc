//! The grid form's tests: exact answers, the far tail, the re-proof's rejections, two states.

use super::round::{ln_q_up, q_down};
use super::*;
use crate::problem::Piece;
use smallgain_model::Quantifier;
use smallgain_poly::{parse_poly, Distribution, Var};
use std::collections::BTreeMap;

/// A hand-built problem: boxes per state in state order.
pub(super) struct Spec<'a> {
    pub states: &'a [&'a str],
    pub inputs: &'a [(&'a str, f64, f64)],
    pub internal: &'a [(&'a str, f64, f64)],
    pub dynamics: &'a [&'a str],
    pub noise: Vec<(&'a str, Distribution)>,
    pub x: Vec<(f64, f64)>,
    pub x0: Vec<(f64, f64)>,
    pub xu: Vec<Vec<(f64, f64)>>,
    /// The decrease domain (`X`, or `X \ Xu` for `any`).
    pub domain: Vec<Vec<(f64, f64)>>,
    pub horizon: u32,
}

pub(super) fn poly(text: &str) -> Poly {
    parse_poly(text, &|n| Some(Var::new(n)), &|_| None).expect("polynomial")
}

impl Spec<'_> {
    pub fn build(&self) -> CsbcProblem {
        let piece = |b: &[(f64, f64)]| Piece {
            bounds: self
                .states
                .iter()
                .zip(b)
                .map(|(n, (lo, hi))| (n.to_string(), *lo, *hi))
                .collect(),
        };
        let named = |v: &[(&str, f64, f64)]| Piece {
            bounds: v.iter().map(|(n, l, h)| (n.to_string(), *l, *h)).collect(),
        };
        CsbcProblem {
            index: 0,
            states: self.states.iter().map(|s| Var::new(s)).collect(),
            inputs: self.inputs.iter().map(|s| Var::new(s.0)).collect(),
            internal: self.internal.iter().map(|s| Var::new(s.0)).collect(),
            uncertain: vec![],
            noise: self
                .noise
                .iter()
                .map(|(n, d)| (Var::new(n), d.clone()))
                .collect(),
            dynamics: self.dynamics.iter().map(|d| poly(d)).collect(),
            dynamics_expr: vec![],
            outputs: vec![],
            x_box: piece(&self.x),
            u_box: named(self.inputs),
            w_box: named(self.internal),
            d_box: Piece { bounds: vec![] },
            state_ineqs: vec![],
            initial: vec![piece(&self.x0)],
            unsafe_pieces: self.xu.iter().map(|b| piece(b)).collect(),
            decrease_domain: self.domain.iter().map(|b| piece(b)).collect(),
            unsafe_quantifier: if self.xu.is_empty() {
                Quantifier::All
            } else {
                Quantifier::Any
            },
            horizon: self.horizon,
            parameters: BTreeMap::new(),
        }
    }
}

/// `x⁺ = a·x + σ·s` on `X = [−1, 1]`, `X0 = [−0.05, 0.05]`, no `Xu`.
fn linear(dynamics: &str, horizon: u32) -> CsbcProblem {
    Spec {
        states: &["x"],
        inputs: &[],
        internal: &[],
        dynamics: &[dynamics],
        noise: vec![("s", Distribution::StandardNormal)],
        x: vec![(-1.0, 1.0)],
        x0: vec![(-0.05, 0.05)],
        xu: vec![],
        domain: vec![vec![(-1.0, 1.0)]],
        horizon,
    }
    .build()
}

/// `n` cells, not refined (the cell counts the tests name stay as given).
fn cells(n: usize) -> GridSettings {
    GridSettings {
        cells: vec![n],
        refine_rounds: 0,
        ..GridSettings::default()
    }
}

#[test]
fn one_step_of_a_random_walk_is_the_exact_exit_probability() {
    // From the worst start x0 = ±0.05: P(x0 + 0.4·s ∉ [−1, 1]) = Q(0.95/0.4) + Q(1.05/0.4).
    let truth = 0.013_106_923_458_750_92;
    let p = linear("x + 0.4*s", 1);
    let c = synthesize(&p, &[], &cells(400)).expect("certificate");
    assert!(c.bound >= truth, "{} < {truth}", c.bound);
    assert!(c.bound / truth - 1.0 < 1e-9, "{} vs {truth}", c.bound);
}

/// `P(x_k ∉ [−1, 1] for some k ≤ T | x_0)` for `x⁺ = a·x + σ·s` by the trapezoid rule on
/// `n` points (the survival density propagated step by step).
fn exit_by_quadrature(a: f64, sigma: f64, x0: f64, horizon: u32, n: usize) -> f64 {
    let h = 2.0 / (n - 1) as f64;
    let xs: Vec<f64> = (0..n).map(|i| -1.0 + h * i as f64).collect();
    let phi = |z: f64| (-0.5 * z * z).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    let w = |i: usize| if i == 0 || i == n - 1 { 0.5 * h } else { h };
    let mut dens: Vec<f64> = xs.iter().map(|&y| phi((y - a * x0) / sigma)).collect();
    for _ in 1..horizon {
        dens = xs
            .iter()
            .map(|&y| {
                (0..n)
                    .map(|i| w(i) * dens[i] * phi((y - a * xs[i]) / sigma))
                    .sum()
            })
            .collect();
    }
    1.0 - (0..n).map(|i| w(i) * dens[i]).sum::<f64>()
}

#[test]
fn five_steps_of_a_stable_loop_are_within_a_stated_factor_of_quadrature() {
    let p = linear("0.8*x + 0.3*s", 5);
    let c = synthesize(&p, &[], &cells(400)).expect("certificate");
    let truth = exit_by_quadrature(0.8, 0.3, 0.05, 5, 1601);
    assert!(truth > 1e-3 && truth < 0.1, "{truth}");
    // Above the truth (quadrature to ~1e-6), and within 10 %.
    assert!(c.bound >= truth * (1.0 - 1e-5), "{} < {truth}", c.bound);
    assert!(c.bound <= 1.10 * truth, "{} vs {truth}", c.bound);
}

#[test]
fn a_far_tail_bound_is_neither_zero_nor_below_the_truth() {
    let p = Spec {
        dynamics: &["0.5*x + 0.034*s"],
        x0: vec![(-0.1, 0.1)],
        ..base()
    }
    .build();
    let c = synthesize(&p, &[], &cells(400)).expect("certificate");
    // The exit is at least {x_3 ∉ X} of the unstopped loop from x0 = 0.1, and x_3 is
    // N(0.5³·0.1, 0.034²(1 + 0.5² + 0.5⁴)): at least Q(z) ≥ its Mills lower bound φ(z)z/(1+z²).
    let z: f64 = (1.0 - 0.0125) / (0.034 * 1.3125f64.sqrt());
    let ln_truth = -0.5 * z * z - 0.918_938_533_204_672_8 + (z / (1.0 + z * z)).ln();
    let ln_bound = c.log10_bound * std::f64::consts::LN_10;
    assert!(c.bound > 0.0 && c.bound < 1e-135, "{}", c.bound);
    assert!(ln_bound >= ln_truth, "{ln_bound} < {ln_truth}");
    // Measured: within a factor 10 (cells of width 0.005 shift the tail's mean).
    assert!(
        ln_bound - ln_truth < 100f64.ln(),
        "{ln_bound} vs {ln_truth}"
    );
    assert!(ln_q_up(z) >= ln_truth);
}

#[test]
fn far_below_f64_range_the_log_bound_carries_on() {
    let p = Spec {
        dynamics: &["0.5*x + 0.02*s"],
        x0: vec![(-0.1, 0.1)],
        horizon: 2,
        ..base()
    }
    .build();
    let c = synthesize(&p, &[], &cells(200)).expect("certificate");
    // Q(47.5) ≈ 10^-492: the f64 bound is the smallest subnormal or so, never 0.
    assert!(c.bound > 0.0 && c.bound < 1e-300);
    assert!(
        c.log10_bound < -400.0 && c.log10_bound > -600.0,
        "{}",
        c.log10_bound
    );
}

/// `x⁺ = 0.5·x + 0.035·s` on `X = [−1, 1]`, `X0 = [−0.05, 0.05]`, `T_d = 3` (to vary).
fn base() -> Spec<'static> {
    Spec {
        states: &["x"],
        inputs: &[],
        internal: &[],
        dynamics: &["0.5*x + 0.035*s"],
        noise: vec![("s", Distribution::StandardNormal)],
        x: vec![(-1.0, 1.0)],
        x0: vec![(-0.05, 0.05)],
        xu: vec![],
        domain: vec![vec![(-1.0, 1.0)]],
        horizon: 3,
    }
}

#[test]
fn check_rejects_a_lowered_cell_a_wrong_shape_and_a_low_bound() {
    let p = linear("0.8*x + 0.3*s", 4);
    let c = synthesize(&p, &[], &cells(40)).expect("certificate");
    let proof = check(&p, &[], &c).expect("its own certificate");
    assert_eq!(proof.cells, 40);
    assert_eq!(proof.inequalities, 40 * 4);
    assert!(proof.bound <= c.bound);
    // Cell 20 is [0, 0.05] at step 1: lowered by a factor 10, its inequality fails.
    let mut bad = c.clone();
    bad.log10_b[1][20] -= 1.0;
    match check(&p, &[], &bad) {
        Err(GridError::Inequality {
            step, flat, cell, ..
        }) => assert_eq!((step, flat, cell), (1, 20, vec![20])),
        other => panic!("{other:?}"),
    }
    let mut short = c.clone();
    short.log10_b[2].pop();
    assert_eq!(
        check(&p, &[], &short),
        Err(GridError::Shape {
            at: "[2]".into(),
            expected: 40,
            found: 39
        })
    );
    let mut steps = c.clone();
    steps.log10_b.pop();
    assert!(matches!(
        check(&p, &[], &steps),
        Err(GridError::Shape {
            expected: 5,
            found: 4,
            ..
        })
    ));
    let mut low = c.clone();
    low.bound /= 2.0;
    assert!(matches!(check(&p, &[], &low), Err(GridError::Bound { .. })));
    let mut cuts = c.clone();
    cuts.cuts[0].swap(3, 4);
    assert!(matches!(
        check(&p, &[], &cuts),
        Err(GridError::Malformed(_))
    ));
    // A raised value is still a proof (values only need to be at or above the DP's).
    let mut high = c.clone();
    high.log10_b[0][0] += 0.5;
    assert!(check(&p, &[], &high).is_ok());
}

#[test]
fn the_certificate_round_trips_and_refuses_unknown_fields() {
    let p = linear("0.8*x + 0.3*s", 2);
    let c = synthesize(&p, &[], &cells(20)).expect("certificate");
    let text = serde_json::to_string(&c).expect("json");
    let back: GridCertificate = serde_json::from_str(&text).expect("parses");
    assert_eq!(back, c);
    assert!(check(&p, &[], &back).is_ok());
    let extra = text.replacen('{', "{\"slack\":0,", 1);
    assert!(serde_json::from_str::<GridCertificate>(&extra).is_err());
}

#[test]
fn a_controller_is_composed_and_proved_inside_u() {
    let with_u = Spec {
        inputs: &[("u", -1.0, 1.0)],
        dynamics: &["x + u + 0.3*s"],
        horizon: 4,
        ..base()
    }
    .build();
    let closed = linear("0.8*x + 0.3*s", 4);
    let u = poly("-0.2*x");
    let a = synthesize(&with_u, std::slice::from_ref(&u), &cells(100)).expect("with u");
    let b = synthesize(&closed, &[], &cells(100)).expect("closed");
    assert!(
        (a.bound / b.bound - 1.0).abs() < 1e-9,
        "{} vs {}",
        a.bound,
        b.bound
    );
    // A controller outside U on |x| > 0.5 makes those cells violations: a larger bound.
    let big = synthesize(&with_u, &[poly("-2*x")], &cells(100)).expect("inadmissible cells");
    assert!(big.bound > a.bound, "{} vs {}", big.bound, a.bound);
    // The certificate names its controller: another one is refused.
    assert!(matches!(
        check(&with_u, &[poly("-0.3*x")], &a),
        Err(GridError::Malformed(_))
    ));
}

#[test]
fn multiplicative_or_shared_noise_is_declined() {
    let mult = linear("0.8*x + 0.3*x*s", 2);
    assert!(matches!(
        synthesize(&mult, &[], &cells(10)),
        Err(GridError::NotApplicable(m)) if m.contains("multiplicatively")
    ));
    let shared = Spec {
        states: &["x", "y"],
        dynamics: &["0.5*x + 0.1*s", "0.5*y + 0.1*s"],
        x: vec![(-1.0, 1.0), (-1.0, 1.0)],
        x0: vec![(-0.1, 0.1), (-0.1, 0.1)],
        domain: vec![vec![(-1.0, 1.0), (-1.0, 1.0)]],
        ..base()
    }
    .build();
    assert!(matches!(
        synthesize(&shared, &[], &GridSettings::default()),
        Err(GridError::NotApplicable(m)) if m.contains("independent")
    ));
}

/// Two tanks in cascade: the second fed by the first.
fn cascade(horizon: u32) -> CsbcProblem {
    Spec {
        states: &["x1", "x2"],
        inputs: &[],
        internal: &[],
        dynamics: &["0.5*x1 + 0.15*s1", "0.5*x2 + 0.3*x1 + 0.15*s2"],
        noise: vec![
            ("s1", Distribution::StandardNormal),
            ("s2", Distribution::StandardNormal),
        ],
        x: vec![(-1.0, 1.0), (-1.0, 1.0)],
        x0: vec![(-0.1, 0.1), (-0.1, 0.1)],
        xu: vec![],
        domain: vec![vec![(-1.0, 1.0), (-1.0, 1.0)]],
        horizon,
    }
    .build()
}

#[test]
fn two_tanks_in_cascade() {
    let p = cascade(3);
    let st = GridSettings {
        cells: vec![30, 30],
        ..GridSettings::default()
    };
    let c = synthesize(&p, &[], &st).expect("certificate");
    // At least P(x_j(k) ∉ [−1, 1]) of the unstopped linear loop from the corner (0.1, 0.1),
    // for each k ≤ 3 and state j: x(k) is Gaussian, mean A^k x0, covariance by recursion.
    let (mut m, mut cov) = ([0.1f64, 0.1], [[0.0f64; 2]; 2]);
    let a = [[0.5, 0.0], [0.3, 0.5]];
    let mut lower = 0.0f64;
    for _ in 0..3 {
        m = [a[0][0] * m[0], a[1][0] * m[0] + a[1][1] * m[1]];
        let mut next = [[0.0; 2]; 2];
        for (i, row) in next.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = (0..2)
                    .flat_map(|k| (0..2).map(move |l| (k, l)))
                    .map(|(k, l)| a[i][k] * cov[k][l] * a[j][l])
                    .sum::<f64>()
                    + if i == j { 0.15 * 0.15 } else { 0.0 };
            }
        }
        cov = next;
        for j in 0..2 {
            let sd = cov[j][j].sqrt();
            lower = lower.max(q_down((1.0 - m[j]) / sd) + q_down((1.0 + m[j]) / sd));
        }
    }
    assert!(c.bound >= lower, "{} < {lower}", c.bound);
    // Measured: within a factor 10 on 30 × 30 cells.
    assert!(c.bound < 20.0 * lower, "{} vs {lower}", c.bound);
    let proof = check(&p, &[], &c).expect("re-proved");
    // 30 per axis plus the cuts at X0's edges ±0.1 (snapped in; no uniform cut is that close).
    assert_eq!(c.cuts[0].len() - 1, 32);
    assert_eq!(proof.free_cells, 32 * 32);
}

#[test]
fn refinement_cuts_where_the_table_jumps_and_the_refined_table_is_re_proved() {
    // X0 = [0.03, 0.07] is not on the uniform cuts of 40 cells: snapped in.
    let p = Spec {
        dynamics: &["0.5*x + 0.06*s"],
        x0: vec![(0.03, 0.07)],
        horizon: 4,
        ..base()
    }
    .build();
    let plain = synthesize(&p, &[], &cells(40)).expect("plain");
    assert!(plain.cuts[0].contains(&0.03) && plain.cuts[0].contains(&0.07));
    assert_eq!(plain.cuts[0].len(), 43);
    let st = GridSettings {
        cells: vec![40],
        refine_growth: Some(4.0),
        ..GridSettings::default()
    };
    let refined = synthesize(&p, &[], &st).expect("refined");
    let n = refined.cuts[0].len() - 1;
    assert!(n > 42 && n <= 4 * 42, "{n} cells");
    // Not uniform: the narrowest cell is well below the widest.
    let widths: Vec<f64> = refined.cuts[0].windows(2).map(|w| w[1] - w[0]).collect();
    let (lo, hi) = widths
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    assert!(hi > 2.0 * lo, "{lo} .. {hi}");
    assert!(
        refined.log10_bound < plain.log10_bound - 0.3,
        "{} vs {}",
        refined.log10_bound,
        plain.log10_bound
    );
    let proof = check(&p, &[], &refined).expect("re-proved");
    assert_eq!(proof.cells, n);
    // A lowered free cell of the refined table is refused.
    let row = &refined.log10_b[1];
    let i = (0..n).find(|&i| row[i] < -1.0).expect("a small value");
    let mut bad = refined.clone();
    bad.log10_b[1][i] -= 0.01;
    assert!(matches!(
        check(&p, &[], &bad),
        Err(GridError::Inequality { step: 1, flat, .. }) if flat == i
    ));
}

#[test]
#[ignore = "a benchmark: prints cells × steps per second"]
fn bench_cells_steps_per_second() {
    for (n, horizon) in [(vec![48, 48], 10u32), (vec![400], 50)] {
        let p = if n.len() == 2 {
            cascade(horizon)
        } else {
            linear("0.8*x + 0.3*s", horizon)
        };
        let st = GridSettings {
            cells: n.clone(),
            ..GridSettings::default()
        };
        let t0 = std::time::Instant::now();
        let c = synthesize(&p, &[], &st).expect("certificate");
        let secs = t0.elapsed().as_secs_f64();
        let work = n.iter().product::<usize>() as f64 * f64::from(horizon);
        println!(
            "grid {n:?}, T_d = {horizon}: {:.3e} cells·steps/s (synthesis + check, {secs:.2} s), ϰ = {:.3e}",
            work / secs,
            c.bound
        );
    }
}
