//! Old drivers against the unified one on random inputs: the verdicts, as text, must agree
//! byte for byte (temporary, with the reference copies in `legacy_poly` and `legacy_tape`).

use super::{legacy_poly, legacy_tape};
use crate::bnb::{prove_at_least, prove_tape_at_least, BnbOptions, TapeBnbOptions};
use crate::tape::{Tape, TapeBuilder};
use crate::{sample_min, BoxDomain};
use proptest::prelude::*;
use smallgain_poly::{Func, Monomial, Poly, Var};
use std::time::Duration;

fn vars(n: usize) -> Vec<Var> {
    (0..n).map(|i| Var::new(&format!("eq{i}"))).collect()
}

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

fn random_box(n: usize, scale: f64) -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec(
        (-scale..scale, -scale..scale, prop::bool::weighted(0.1)).prop_map(|(a, b, point)| {
            if point {
                (a, a)
            } else {
                (a.min(b), a.max(b))
            }
        }),
        n,
    )
}

/// One random instruction: `(kind, operand a, operand b, constant)`.
type Instr = (u8, usize, usize, f64);

fn tape_from(n: usize, prog: &[Instr]) -> Tape {
    let mut b = TapeBuilder::new(n);
    let mut nodes: Vec<_> = (0..n).map(|i| b.var(i)).collect();
    nodes.push(b.constant(0.5));
    for &(kind, a, c, k) in prog {
        let (a, c) = (nodes[a % nodes.len()], nodes[c % nodes.len()]);
        let node = match kind % 11 {
            0 => b.add(a, c),
            1 => b.sub(a, c),
            2 => b.mul(a, c),
            3 => {
                let k = b.constant(k);
                b.mul(k, a)
            }
            4 => {
                let k = b.interval(k, k + 0.01);
                b.add(k, a)
            }
            5 => b.pow(a, 2 + (k > 0.0) as u32),
            6 => b.call(Func::Sin, a),
            7 => b.call(Func::Cos, a),
            8 => b.call(Func::Exp, a),
            9 => b.neg(a),
            _ => {
                let one = b.constant(1.0);
                let sq = b.pow(c, 2);
                let d = b.add(one, sq);
                b.div(a, d)
            }
        };
        nodes.push(node);
    }
    let root = *nodes.last().expect("at least the constant");
    b.finish(root)
}

/// The smallest float value of `t` on a 5-point grid of the box.
fn grid_min(t: &Tape, d: &[(f64, f64)]) -> f64 {
    let mut best = f64::INFINITY;
    let total = 5usize.pow(d.len() as u32);
    for i in 0..total {
        let mut j = i;
        let x: Vec<f64> = d
            .iter()
            .map(|&(lo, hi)| {
                let s = (j % 5) as f64 / 4.0;
                j /= 5;
                lo + s * (hi - lo)
            })
            .collect();
        let v = t.eval_f64(&x);
        if v < best {
            best = v;
        }
    }
    if best.is_finite() {
        best
    } else {
        0.0
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("EQ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(1500)
    ))]

    #[test]
    fn polynomial_driver_is_unchanged(
        (n, b) in (1usize..=3).prop_flat_map(|n| (Just(n), random_box(n, 1.5))),
        coeffs in prop::collection::vec(prop::option::weighted(0.5, -5.0f64..5.0), 35),
        offset in prop::sample::select(vec![-0.1, -0.01, -1e-6, 0.0, 1e-6, 0.01, 0.3]),
        max_boxes in prop::sample::select(vec![0usize, 1, 2, 3, 5, 40, 400, 5000]),
        second_order in any::<bool>(),
        zero_time in prop::bool::weighted(0.1),
    ) {
        let p = poly_from(n, &coeffs);
        let d = BoxDomain::new(vars(n).into_iter().zip(&b).map(|(v, &(lo, hi))| (v, lo, hi)).collect())
            .expect("valid box");
        let margin = sample_min(&p, &d, 5, false).expect("samples").min_value + offset;
        let opts = BnbOptions {
            max_boxes,
            time_limit: zero_time.then_some(Duration::ZERO),
            second_order,
        };
        let new = prove_at_least(&p, &d, margin, &opts);
        let old = legacy_poly::prove_at_least(&p, &d, margin, &opts);
        prop_assert_eq!(format!("{new:?}"), format!("{old:?}"));
    }

    #[test]
    fn tape_driver_is_unchanged(
        (n, b) in (0usize..=3).prop_flat_map(|n| (Just(n), random_box(n, 3.0))),
        prog in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), -3.0f64..3.0), 1..9),
        offset in prop::sample::select(vec![-0.1, -0.01, -1e-6, 0.0, 1e-6, 0.01, 0.3]),
        max_boxes in prop::sample::select(vec![0usize, 1, 2, 3, 5, 40, 400, 3000]),
        delta in prop::sample::select(vec![0.0, 1e-6, 1e-3, 0.1, 0.5]),
        max_counterexamples in 0usize..4,
        zero_time in prop::bool::weighted(0.1),
    ) {
        let t = tape_from(n, &prog);
        let margin = grid_min(&t, &b) + offset;
        let opts = TapeBnbOptions {
            max_boxes,
            time_limit: zero_time.then_some(Duration::ZERO),
            delta,
            max_counterexamples,
        };
        let new = prove_tape_at_least(&t, &b, margin, &opts);
        let old = legacy_tape::prove_tape_at_least(&t, &b, margin, &opts);
        prop_assert_eq!(format!("{new:?}"), format!("{old:?}"));
    }

    #[test]
    fn tape_driver_is_unchanged_on_hard_inputs(
        (n, b) in (1usize..=3).prop_flat_map(|n| (Just(n), random_box(n, 2.0))),
        coeffs in prop::collection::vec(prop::option::weighted(0.5, -5.0f64..5.0), 35),
        trig in any::<bool>(),
        offset in prop::sample::select(vec![-0.01, -1e-4, -1e-6, 0.0, 1e-6, 1e-3]),
        max_boxes in prop::sample::select(vec![3usize, 40, 400, 3000]),
        delta in prop::sample::select(vec![1e-6, 1e-4, 1e-2]),
        max_counterexamples in 1usize..4,
    ) {
        let p = poly_from(n, &coeffs);
        let mut tb = TapeBuilder::new(n);
        let xs: Vec<_> = (0..n).map(|i| tb.var(i)).collect();
        let vs = vars(n);
        let mut root = tb
            .poly(&p, &|v| vs.iter().position(|&w| w == v).map(|i| xs[i]))
            .expect("builds");
        if trig {
            // p(x) · sin(x₀) + cos(x_{n−1}): no monotone axis on wide boxes.
            let s = tb.call(Func::Sin, xs[0]);
            let c = tb.call(Func::Cos, xs[n - 1]);
            let ps = tb.mul(root, s);
            root = tb.add(ps, c);
        }
        let t = tb.finish(root);
        let margin = grid_min(&t, &b) + offset;
        let opts = TapeBnbOptions {
            max_boxes,
            time_limit: None,
            delta,
            max_counterexamples,
        };
        let new = prove_tape_at_least(&t, &b, margin, &opts);
        let old = legacy_tape::prove_tape_at_least(&t, &b, margin, &opts);
        prop_assert_eq!(format!("{new:?}"), format!("{old:?}"));
    }
}
