//! Property tests of the rigorous checks against brute force, and the budget scenarios.
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies

use proptest::prelude::*;
use smallgain_poly::{Monomial, Poly, Var};
use smallgain_verify::{
    enclose, enclose_second_order, prove_at_least, sample_min, BnbOptions, BoxDomain, CompiledPoly,
    Verdict,
};
use std::collections::HashMap;

fn vars(n: usize) -> Vec<Var> {
    (0..n).map(|i| Var::new(&format!("pv{i}"))).collect()
}

/// A polynomial in `n` variables of degree ≤ 4 from up to 35 optional coefficients.
fn poly_from(n: usize, coeffs: &[Option<f64>]) -> Poly {
    let basis = Monomial::all_up_to(&vars(n), 0, 4);
    let mut p = Poly::zero();
    for (m, c) in basis.into_iter().zip(coeffs) {
        if let Some(c) = c {
            p = p + Poly::term(m, *c);
        }
    }
    p
}

/// `(n, coefficients)`: 2 or 3 variables, coefficients in [-5, 5], about half of them zero.
fn random_poly() -> impl Strategy<Value = (usize, Vec<Option<f64>>)> {
    (
        2usize..=3,
        prop::collection::vec(prop::option::weighted(0.5, -5.0f64..5.0), 35),
    )
}

/// Three random axes inside [-1, 1], each degenerate one time in ten.
fn random_box() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec(
        (-1.0f64..1.0, -1.0f64..1.0, prop::bool::weighted(0.1)).prop_map(|(a, b, point)| {
            if point {
                (a, a)
            } else {
                (a.min(b), a.max(b))
            }
        }),
        3,
    )
}

fn domain(n: usize, b: &[(f64, f64)]) -> BoxDomain {
    BoxDomain::new(
        vars(n)
            .into_iter()
            .zip(b)
            .map(|(v, &(lo, hi))| (v, lo, hi))
            .collect(),
    )
    .expect("valid box")
}

fn eval_at(p: &Poly, n: usize, x: &[f64]) -> f64 {
    let map: HashMap<Var, f64> = vars(n).into_iter().zip(x.iter().copied()).collect();
    p.eval(&map).expect("all variables bound")
}

/// A bound on the float error of evaluating `p` at points of `[-1, 1]^n`.
fn float_slack(p: &Poly) -> f64 {
    let s: f64 = p.terms().map(|(_, c)| c.abs()).sum();
    1e-14 * (1.0 + s)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Values at random points of a random box lie in the enclosures over the box.
    #[test]
    fn enclosures_contain_point_values(
        (n, coeffs) in random_poly(),
        b in random_box(),
        ts in prop::collection::vec(prop::collection::vec(0.0f64..=1.0, 3), 20),
    ) {
        let p = poly_from(n, &coeffs);
        let d = domain(n, &b[..n]);
        let c = CompiledPoly::for_domain(&p, &d).expect("compiles");
        let e1 = enclose(&c, &d);
        let e2 = enclose_second_order(&c, &d);
        prop_assert!(e2.subset(e1) || e2 == e1, "{e2:?} not within {e1:?}");
        let tol = float_slack(&p);
        for t in &ts {
            let x: Vec<f64> = b[..n]
                .iter()
                .zip(t)
                .map(|(&(lo, hi), &t)| (lo + t * (hi - lo)).clamp(lo, hi))
                .collect();
            // The exact value lies in the rigorous point enclosure, so that must meet the box
            // enclosures; the float value may only miss them by rounding.
            let pv = c.eval_rigorous(&x);
            let v = eval_at(&p, n, &x);
            prop_assert!((c.eval(&x) - v).abs() <= tol);
            for e in [e1, e2] {
                prop_assert!(!pv.disjoint(e), "point {x:?}: {pv:?} outside {e:?}");
                prop_assert!(e.inf() - tol <= v && v <= e.sup() + tol, "{v} outside {e:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A proof agrees with dense sampling, and a refutation's point really violates.
    #[test]
    fn verdicts_agree_with_brute_force(
        (n, coeffs) in random_poly(),
        b in random_box(),
        offset in prop::sample::select(vec![-0.1, -0.01, -1e-4, 0.0, 1e-4, 0.01]),
    ) {
        let p = poly_from(n, &coeffs);
        let d = domain(n, &b[..n]);
        let coarse = sample_min(&p, &d, 5, false).expect("samples");
        let margin = coarse.min_value + offset;
        let opts = BnbOptions { max_boxes: 20_000, ..BnbOptions::default() };
        match prove_at_least(&p, &d, margin, &opts).expect("runs") {
            Verdict::Proved { min_lower_bound, .. } => {
                prop_assert!(min_lower_bound >= margin);
                let fine = sample_min(&p, &d, 15, true).expect("samples");
                prop_assert!(
                    fine.min_value >= margin - 1e-12,
                    "proved ≥ {margin} but sampled {} at {:?}", fine.min_value, fine.argmin
                );
            }
            Verdict::Refuted { point, value } => {
                let x: Vec<f64> = point.iter().map(|p| p.1).collect();
                prop_assert!(d.contains(&x));
                prop_assert!(value < margin);
                prop_assert!(eval_at(&p, n, &x) < margin);
                let c = CompiledPoly::for_domain(&p, &d).expect("compiles");
                prop_assert!(c.eval_rigorous(&x).sup() < margin);
            }
            Verdict::Undecided { boxes, worst_box, .. } => {
                prop_assert!(boxes <= 20_000);
                prop_assert_eq!(worst_box.len(), n);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// An inequality violated at a known point, by as little as one rounding, is never proved.
    #[test]
    fn false_inequalities_are_never_proved(
        (n, coeffs) in random_poly(),
        b in random_box(),
        t in prop::collection::vec(0.0f64..=1.0, 3),
        corner in prop::bool::ANY,
    ) {
        let p = poly_from(n, &coeffs);
        let d = domain(n, &b[..n]);
        let c = CompiledPoly::for_domain(&p, &d).expect("compiles");
        let x: Vec<f64> = b[..n]
            .iter()
            .zip(&t)
            .map(|(&(lo, hi), &t)| match (corner, t < 0.5) {
                (true, true) => lo,
                (true, false) => hi,
                _ => (lo + t * (hi - lo)).clamp(lo, hi),
            })
            .collect();
        // The exact value at x is at most the upper end of its enclosure, hence below this.
        let above = c.eval_rigorous(&x).sup();
        let margin = above + above.abs() * 1e-15 + 1e-300;
        let opts = BnbOptions { max_boxes: 5_000, ..BnbOptions::default() };
        let v = prove_at_least(&p, &d, margin, &opts).expect("runs");
        prop_assert!(!v.is_proved(), "proved {margin} though p({x:?}) ≤ {above}: {v:?}");
    }
}

/// Chebyshev's `T₈`, which touches −1 at four interior points of [-1, 1].
fn chebyshev8(x: Var) -> Poly {
    let t = Poly::var(x);
    t.pow(8).scale(128.0) - t.pow(6).scale(256.0) + t.pow(4).scale(160.0) - t.pow(2).scale(32.0)
        + Poly::constant(1.0)
}

#[test]
fn degree_eight_univariate_within_default_budget() {
    let x = Var::new("pt");
    let p = chebyshev8(x);
    let d = BoxDomain::new(vec![(x, -1.0, 1.0)]).expect("valid box");
    let opts = BnbOptions::default();
    let v = prove_at_least(&p, &d, -1.0 - 1e-9, &opts).expect("runs");
    assert!(v.is_proved(), "{v:?}");
    // Its maximum 1 is attained at 0 and ±1 (and ±cos(π/4)).
    assert!(smallgain_verify::prove_at_most(&p, &d, 1.0 + 1e-9, &opts)
        .expect("runs")
        .is_proved());
    // Just above the minimum it fails, near one of the touching points cos(kπ/8), k odd.
    match prove_at_least(&p, &d, -1.0 + 1e-6, &opts).expect("runs") {
        Verdict::Refuted { point, value } => {
            let t = point[0].1;
            let near = [1.0f64, 3.0, 5.0, 7.0]
                .iter()
                .any(|k| (t - (k * std::f64::consts::PI / 8.0).cos()).abs() < 1e-2);
            assert!(near && value < -1.0 + 1e-6, "{t} {value}");
        }
        v => panic!("{v:?}"),
    }
}

#[test]
fn degree_four_in_three_variables_within_default_budget() {
    // x⁴ + y⁴ + z⁴ + 1 ≥ 4|xyz| (AM–GM), with equality at (±1, ±1, ±1), xyz = 1.
    let vs = vars(3);
    let [x, y, z] = [0, 1, 2].map(|i| Poly::var(vs[i]));
    let p = x.pow(4) + y.pow(4) + z.pow(4) - (&(&x * &y) * &z).scale(4.0) + Poly::constant(1.0);
    let d = BoxDomain::cube(&vs, -2.0, 2.0).expect("valid box");
    let v = prove_at_least(&p, &d, -1e-9, &BnbOptions::default()).expect("runs");
    assert!(v.is_proved(), "{v:?}");
    let w = prove_at_least(&p, &d, 1e-6, &BnbOptions::default()).expect("runs");
    match w {
        Verdict::Refuted { point, value } => {
            assert!(
                point.iter().all(|(_, v)| (v.abs() - 1.0).abs() < 0.05),
                "{point:?}"
            );
            assert!(value < 1e-6);
        }
        w => panic!("{w:?}"),
    }
}

#[test]
fn circle_valley_and_planted_error() {
    let vs = vars(2);
    let [x, y] = [0, 1].map(|i| Poly::var(vs[i]));
    let r = x.pow(2) + y.pow(2) - Poly::constant(1.0);
    let p = r.pow(2) + Poly::constant(0.5);
    let d = BoxDomain::cube(&vs, -2.0, 2.0).expect("valid box");
    let v = prove_at_least(&p, &d, 0.5 - 1e-9, &BnbOptions::default()).expect("runs");
    assert!(v.is_proved(), "{v:?}");
    // Without the second-order form the same proof does not fit the budget.
    let first_order_only = BnbOptions {
        second_order: false,
        max_boxes: 50_000,
        ..BnbOptions::default()
    };
    let u = prove_at_least(&p, &d, 0.5 - 1e-9, &first_order_only).expect("runs");
    assert!(matches!(u, Verdict::Undecided { .. }), "{u:?}");
    // Planted: x·y ≥ −0.9 fails near the corners (1, −1) and (−1, 1).
    let unit = BoxDomain::cube(&vs, -1.0, 1.0).expect("valid box");
    match prove_at_least(&(&x * &y), &unit, -0.9, &BnbOptions::default()).expect("runs") {
        Verdict::Refuted { point, value } => {
            let (a, b) = (point[0].1, point[1].1);
            assert!(unit.contains(&[a, b]) && a * b < -0.9 && value < -0.9);
        }
        v => panic!("{v:?}"),
    }
}

#[test]
fn sampling_is_not_a_proof_but_finds_narrow_dips() {
    // A dip of width ~1e-3 between grid points: the coarse grid misses it, refinement from
    // the lowest grid points and the branch and bound both find it.
    let x = Var::new("pdip");
    let t = Poly::var(x) - Poly::constant(0.3001);
    let p = t.pow(2).scale(1e4) - Poly::constant(0.001);
    let d = BoxDomain::new(vec![(x, -1.0, 1.0)]).expect("valid box");
    let grid = sample_min(&p, &d, 11, false).expect("samples");
    assert!(grid.min_value > 0.0);
    let refined = sample_min(&p, &d, 11, true).expect("samples");
    assert!(refined.min_value < 0.0, "{refined:?}");
    assert!(prove_at_least(&p, &d, 0.0, &BnbOptions::default())
        .expect("runs")
        .is_refuted());
}
