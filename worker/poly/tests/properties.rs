//! Property tests of the whole algebra: products, composition, expectation (closed forms and
//! Monte Carlo), parser round trips and the soundness of interval enclosures.
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies

use inari::Interval;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::Distribution as _;
use smallgain_poly::{
    expectation, parse_expr, parse_poly, Distribution, Expr, Func, Monomial, Poly, Var,
};
use std::collections::HashMap;

fn vars() -> [Var; 3] {
    [Var::new("pt_x"), Var::new("pt_y"), Var::new("pt_z")]
}

/// A polynomial in the first `n` of [`vars`] with coefficients in {−6, −5.5, …, 6}.
fn small_poly(n: usize, max_exp: u32, max_terms: usize) -> impl Strategy<Value = Poly> {
    let term = (prop::collection::vec(0..=max_exp, n), -12i32..=12);
    prop::collection::vec(term, 1..=max_terms).prop_map(|terms| {
        let mut p = Poly::zero();
        for (exps, c) in terms {
            let m = Monomial::from_pairs(vars().into_iter().zip(exps));
            p.add_term(m, &(0.5 * c as f64), 1.0);
        }
        p
    })
}

fn point3() -> impl Strategy<Value = HashMap<Var, f64>> {
    prop::array::uniform3(-2.0f64..2.0).prop_map(|xs| vars().into_iter().zip(xs).collect())
}

/// `Σ |c|·|m(x)|`: bounds the size of rounding errors in evaluating `p` at `x`.
fn abs_eval(p: &Poly, x: &HashMap<Var, f64>) -> f64 {
    p.terms()
        .map(|(m, c)| c.abs() * m.eval_with(|v| x.get(&v).map(|t| t.abs())).unwrap_or(0.0))
        .sum()
}

fn abs_poly(p: &Poly) -> Poly {
    let mut out = Poly::zero();
    for (m, c) in p.terms() {
        out.add_term(m.clone(), &c.abs(), 1.0);
    }
    out
}

proptest! {
    // (a) Multiplication is multiplication of values.
    #[test]
    fn product_evaluates_to_product_of_values(
        (p, q) in (2usize..=3).prop_flat_map(|n| (small_poly(n, 3, 6), small_poly(n, 3, 6))),
        x in point3(),
    ) {
        let lhs = (&p * &q).eval(&x).unwrap();
        let rhs = p.eval(&x).unwrap() * q.eval(&x).unwrap();
        let scale = abs_eval(&p, &x) * abs_eval(&q, &x);
        prop_assert!((lhs - rhs).abs() <= 1e-12 * (1.0 + scale), "{lhs} vs {rhs}");
    }

    // (b) (p ∘ f)(x) = p(f(x)) with f coupling the variables cyclically.
    #[test]
    fn compose_then_evaluate_is_evaluate_then_compose(
        p in small_poly(3, 2, 6),
        fs in prop::array::uniform3((small_poly(3, 1, 3), prop::sample::select(vec![-2.0, -1.0, 1.0, 2.0]))),
        x in point3(),
    ) {
        let vs = vars();
        // f_i = random + k_i·v_{i+1}: every component depends on another variable.
        let f: HashMap<Var, Poly> = (0..3)
            .map(|i| (vs[i], &fs[i].0 + &Poly::var(vs[(i + 1) % 3]).scale(fs[i].1)))
            .collect();
        let lhs = p.compose(&f).eval(&x).unwrap();
        let fx: HashMap<Var, f64> = f.iter().map(|(v, fi)| (*v, fi.eval(&x).unwrap())).collect();
        let rhs = p.eval(&fx).unwrap();
        let abs_fx: HashMap<Var, f64> = f.iter().map(|(v, fi)| (*v, abs_eval(fi, &x))).collect();
        let scale = abs_poly(&p).eval(&abs_fx).unwrap();
        prop_assert!((lhs - rhs).abs() <= 1e-11 * (1.0 + scale), "{lhs} vs {rhs}");
    }

    // (c) E[(a + b·s)^k] for s ~ N(0, 1): the moments of N(a, b²), by Stein's recursion
    // m_j = a·m_{j−1} + (j−1)·b²·m_{j−2} (independent of the implementation's formula).
    #[test]
    fn normal_expectation_matches_closed_form(a in -2.0f64..2.0, b in -2.0f64..2.0, k in 0u32..=8) {
        let s = Var::new("pt_s");
        let p = (&Poly::constant(a) + &Poly::var(s).scale(b)).pow(k);
        let e = expectation(&p, &[(s, Distribution::StandardNormal)]).unwrap();
        prop_assert!(e.vars().is_empty());
        let moments = |a: f64| {
            let mut m = vec![1.0, a];
            for j in 2..=k as usize {
                m.push(a * m[j - 1] + (j - 1) as f64 * b * b * m[j - 2]);
            }
            m[k as usize]
        };
        let (got, want) = (e.coeff(&Monomial::one()), moments(a));
        prop_assert!((got - want).abs() <= 1e-12 * (1.0 + moments(a.abs())), "{got} vs {want}");
    }

    // (c) E[(a + b·s)^k] for s ~ U[lo, hi] = ((a+b·hi)^{k+1} − (a+b·lo)^{k+1}) / ((k+1)·b·(hi−lo)).
    #[test]
    fn uniform_expectation_matches_closed_form(
        a in -2.0f64..2.0,
        b in prop_oneof![-2.0f64..-0.25, 0.25f64..2.0],
        lo in -3.0f64..2.0,
        w in 0.5f64..3.0,
        k in 0u32..=8,
    ) {
        let s = Var::new("pt_s");
        let hi = lo + w;
        let p = (&Poly::constant(a) + &Poly::var(s).scale(b)).pow(k);
        let e = expectation(&p, &[(s, Distribution::Uniform { a: lo, b: hi })]).unwrap();
        let kk = k as i32 + 1;
        let want = ((a + b * hi).powi(kk) - (a + b * lo).powi(kk)) / (kk as f64 * b * (hi - lo));
        let got = e.coeff(&Monomial::one());
        let m = a.abs() + b.abs() * lo.abs().max(hi.abs());
        let scale = m.powi(k as i32) * (1.0 + m / (kk as f64 * b.abs() * w));
        prop_assert!((got - want).abs() <= 1e-12 * (1.0 + scale), "{got} vs {want}");
    }
}

/// Monte Carlo check of `expectation` for `p(x, s) = Σ c_ij x^i s^j` (random coefficients,
/// `i ≤ 2`, `j ≤ 4`) at a fixed `x`: the exact value lies in the 99% CLT interval of the
/// sample mean of 200 000 draws. Seeds are fixed, so the test is deterministic.
#[test]
fn expectation_agrees_with_monte_carlo() {
    let (x, s) = (Var::new("mc_x"), Var::new("mc_s"));
    let x0 = 0.7;
    let cases: [(Distribution, u64); 2] = [
        (Distribution::StandardNormal, 11),
        (Distribution::Uniform { a: -1.5, b: 2.5 }, 12),
    ];
    for (dist, seed) in cases {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut p = Poly::zero();
        for i in 0..=2 {
            for j in 0..=4 {
                let c: f64 = rng.gen_range(-1.0..1.0);
                p.add_term(Monomial::from_pairs([(x, i), (s, j)]), &c, 1.0);
            }
        }
        let exact = expectation(&p, &[(s, dist.clone())])
            .unwrap()
            .eval(&HashMap::from([(x, x0)]))
            .unwrap();
        let n = 200_000;
        let draw: Box<dyn Fn(&mut StdRng) -> f64> = match dist {
            Distribution::Uniform { a, b } => {
                let u = rand_distr::Uniform::new(a, b);
                Box::new(move |r| u.sample(r))
            }
            _ => Box::new(|r| rand_distr::StandardNormal.sample(r)),
        };
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let sv = draw(&mut rng);
            let v = p
                .eval_with(|v| if v == x { Some(x0) } else { Some(sv) })
                .unwrap();
            sum += v;
            sum2 += v * v;
        }
        let mean = sum / n as f64;
        let sd = ((sum2 / n as f64 - mean * mean) * n as f64 / (n - 1) as f64).sqrt();
        let half = 2.576 * sd / (n as f64).sqrt();
        assert!(
            (exact - mean).abs() <= half,
            "{dist:?}: exact {exact}, sample mean {mean} ± {half}"
        );
    }
}

/// The composition property above is not vacuous: sequential substitution differs.
#[test]
fn sequential_substitution_would_differ() {
    let [x, y, _] = vars();
    let p = &Poly::var(x) * &Poly::var(y);
    let fx = Poly::var(y);
    let fy = &Poly::var(x) + &Poly::constant(1.0);
    let simultaneous = p.compose(&HashMap::from([(x, fx.clone()), (y, fy.clone())]));
    let sequential = p
        .compose(&HashMap::from([(x, fx)]))
        .compose(&HashMap::from([(y, fy.clone())]));
    assert_eq!(simultaneous, &Poly::var(y) * &fy);
    assert_ne!(simultaneous, sequential);
}

fn name_to_var(name: &str) -> Option<Var> {
    vars().into_iter().find(|v| v.name() == name)
}

/// A polynomial with full-precision coefficients of very different magnitudes.
fn precise_poly() -> impl Strategy<Value = Poly> {
    let coeff = (-1.0f64..1.0, -9i32..9).prop_map(|(m, e)| m * 10f64.powi(e));
    let term = (prop::collection::vec(0u32..=4, 3), coeff);
    prop::collection::vec(term, 0..8).prop_map(|terms| {
        let mut p = Poly::zero();
        for (exps, c) in terms {
            p.add_term(Monomial::from_pairs(vars().into_iter().zip(exps)), &c, 1.0);
        }
        p
    })
}

fn symbol() -> impl Strategy<Value = Expr> {
    prop::sample::select(vec!["a", "b", "c"]).prop_map(Expr::sym)
}

/// Random expression trees over `a`, `b`, `c` with every kind of node.
fn expr_tree() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        (-4.0f64..4.0).prop_map(Expr::num),
        (0u32..6).prop_map(|n| Expr::num(n as f64)),
        symbol(),
        symbol(),
    ];
    leaf.prop_recursive(5, 48, 3, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| -a),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a + b),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a - b),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a * b),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| a / b),
            (inner.clone(), 0u32..5).prop_map(|(a, n)| Expr::pow(a, n)),
            (
                prop::sample::select(Func::ALL.to_vec()),
                inner.clone(),
                inner.clone(),
                inner
            )
                .prop_map(|(f, a, b, c)| if f.arity() == 3 {
                    Expr::call_n(f, vec![a, b, c])
                } else {
                    Expr::call(f, a)
                }),
        ]
    })
}

fn lookup(vals: [f64; 3]) -> impl Fn(&str) -> Option<f64> {
    move |n: &str| {
        ["a", "b", "c"]
            .iter()
            .position(|&s| s == n)
            .map(|i| vals[i])
    }
}

proptest! {
    // (d) Printing a polynomial and parsing it back gives the same polynomial.
    #[test]
    fn polynomial_text_round_trips(p in precise_poly()) {
        let text = p.to_string();
        let q = parse_poly(&text, &name_to_var, &|_| None).unwrap();
        prop_assert_eq!(p.len(), q.len(), "{}", text);
        for (m, c) in p.terms() {
            let d = q.coeff(m);
            prop_assert!((c - d).abs() <= 1e-12 * c.abs(), "{}: {} vs {}", text, c, d);
        }
    }

    // (d) Printing an expression and parsing it back gives the same values.
    #[test]
    fn expression_text_round_trips(e in expr_tree(), pts in prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), 4)) {
        let text = e.to_string();
        let back = parse_expr(&text);
        prop_assert!(back.is_ok(), "{} does not parse: {:?}", text, back);
        let back = back.unwrap();
        for pt in pts {
            match (e.eval(&lookup(pt)), back.eval(&lookup(pt))) {
                (Ok(u), Ok(v)) => prop_assert!(u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()),
                    "{}: {} vs {}", text, u, v),
                (Err(_), Err(_)) => {}
                (u, v) => prop_assert!(false, "{}: {:?} vs {:?}", text, u, v),
            }
        }
    }

    // (e) Interval evaluation over a box contains the value at every point of the box.
    #[test]
    fn interval_evaluation_encloses_point_values(
        e in expr_tree(),
        lo in prop::array::uniform3(-3.0f64..3.0),
        w in prop::array::uniform3(prop_oneof![Just(0.0), 0.0f64..2.0]),
        ts in prop::collection::vec(prop::array::uniform3(0.0f64..=1.0), 6),
    ) {
        let hi: [f64; 3] = std::array::from_fn(|i| lo[i] + w[i]);
        let boxed = |n: &str| {
            ["a", "b", "c"].iter().position(|&s| s == n).map(|i| Interval::try_from((lo[i], hi[i])).unwrap())
        };
        let enclosure = e.eval_interval(&boxed).unwrap();
        for t in ts.into_iter().chain([[0.0; 3], [1.0; 3]]) {
            let pt: [f64; 3] = std::array::from_fn(|i| (lo[i] + t[i] * w[i]).min(hi[i]));
            if let Ok(v) = e.eval(&lookup(pt)) {
                if v.is_finite() {
                    prop_assert!(enclosure.contains(v), "{}: {} at {:?} not in {:?}", e, v, pt, enclosure);
                }
            }
        }
    }
}
