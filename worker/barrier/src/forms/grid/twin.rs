//! The brute-force twin: the same dynamic programme on a tiny grid with uniform noise (whose
//! CDF is rational), computed straightforwardly in exact rationals, against the production DP.

use super::tests::Spec;
use super::*;
use num_rational::BigRational;
use num_traits::{One, Zero};
use smallgain_poly::Distribution;

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

fn min(a: Q, b: Q) -> Q {
    if a < b {
        a
    } else {
        b
    }
}

fn max(a: Q, b: Q) -> Q {
    if a > b {
        a
    } else {
        b
    }
}

/// `x⁺ = 0.5·x + w + s`, `w ∈ [−0.05, 0.05]`, `s ~ U(−0.5, 0.5)`, on the cuts given; `Xu =
/// [0.8, 1]`, decrease domain `[−1, 0.8]`, `X0 = [−0.2, 0.2]`. Returns `B_0` per cell and `ϰ`.
fn exact_dp(cuts: &[f64], horizon: u32) -> (Vec<Q>, Q) {
    let c: Vec<Q> = cuts.iter().map(|&x| q(x)).collect();
    let n = c.len() - 1;
    let (lo, hi) = (c[0].clone(), c[n].clone());
    let (a, w, h) = (q(0.5), q(0.05), q(0.5));
    let width = &h + &h;
    let fixed: Vec<bool> = (0..n)
        .map(|i| {
            let meets_xu = c[i] < q(1.0) && q(0.8) < c[i + 1];
            let inside = q(-1.0) <= c[i] && c[i + 1] <= q(0.8);
            meets_xu || !inside
        })
        .collect();
    // Upper masses per source cell: per target, and outside [lo, hi].
    let masses: Vec<(Vec<Q>, Q)> = (0..n)
        .map(|i| {
            let (m_lo, m_hi) = (&a * &c[i] - &w, &a * &c[i + 1] + &w);
            let targets = (0..n)
                .map(|t| {
                    let centre = (&c[t] + &c[t + 1]) / Q::from_integer(2.into());
                    let m = min(max(centre, m_lo.clone()), m_hi.clone());
                    let top = min(c[t + 1].clone(), &m + &h);
                    let bottom = max(c[t].clone(), &m - &h);
                    min(max(top - bottom, Q::zero()) / &width, Q::one())
                })
                .collect();
            let out = [m_lo.clone(), m_hi.clone()]
                .into_iter()
                .map(|e| {
                    let below = max(min(lo.clone(), &e + &h) - (&e - &h), Q::zero());
                    let above = max((&e + &h) - max(hi.clone(), &e - &h), Q::zero());
                    min((below + above) / &width, Q::one())
                })
                .fold(Q::zero(), max);
            (targets, out)
        })
        .collect();
    let mut b: Vec<Q> = fixed
        .iter()
        .map(|&f| if f { Q::one() } else { Q::zero() })
        .collect();
    for _ in 0..horizon {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&x, &y| b[y].cmp(&b[x]));
        b = (0..n)
            .map(|i| {
                if fixed[i] {
                    return Q::one();
                }
                let (targets, out) = &masses[i];
                let mut rem = Q::one();
                let take = min(out.clone(), rem.clone());
                rem -= &take;
                let mut e = take;
                for &t in &order {
                    let p = min(targets[t].clone(), rem.clone());
                    rem -= &p;
                    e += p * &b[t];
                }
                min(e, Q::one())
            })
            .collect();
    }
    let kappa = (0..n)
        .filter(|&i| c[i] < q(0.2) && q(-0.2) < c[i + 1])
        .map(|i| b[i].clone())
        .fold(Q::zero(), max);
    (b, kappa)
}

fn to_f64(x: &Q) -> f64 {
    use num_traits::ToPrimitive;
    x.to_f64().expect("in range")
}

#[test]
fn the_production_dp_agrees_with_an_exact_rational_twin() {
    let p = Spec {
        states: &["x"],
        inputs: &[],
        internal: &[("w", -0.05, 0.05)],
        dynamics: &["0.5*x + w + s"],
        noise: vec![("s", Distribution::Uniform { a: -0.5, b: 0.5 })],
        x: vec![(-1.0, 1.0)],
        x0: vec![(-0.2, 0.2)],
        xu: vec![vec![(0.8, 1.0)]],
        domain: vec![vec![(-1.0, 0.8)]],
        horizon: 4,
    }
    .build();
    // Refined (the default): the twin reads whatever cuts the certificate has.
    let st = GridSettings {
        cells: vec![10],
        ..GridSettings::default()
    };
    let c = synthesize(&p, &[], &st).expect("certificate");
    assert!(c.cuts[0].len() > 13, "refined: {:?}", c.cuts[0]);
    let (b0, kappa) = exact_dp(&c.cuts[0], 4);
    let k = to_f64(&kappa);
    assert!(
        k > 1e-3 && k < 1.0,
        "a case where the DP has work to do: {k}"
    );
    assert!(
        Q::from_float(c.bound).expect("finite") >= kappa,
        "{} < {k}",
        c.bound
    );
    assert!(c.bound <= k * (1.0 + 1e-9), "{} vs {k}", c.bound);
    for (i, exact) in b0.iter().enumerate() {
        let stored = 10f64.powf(c.log10_b[0][i]);
        let e = to_f64(exact);
        assert!(
            stored >= e * (1.0 - 1e-12) && stored <= e * (1.0 + 1e-9) + 1e-300,
            "cell {i}: {stored} vs {e}"
        );
    }
}
