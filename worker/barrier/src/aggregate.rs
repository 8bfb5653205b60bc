//! Internal inputs that enter the dynamics only through one linear combination (the room's
//! `ε(w1 + w2)`): sos4 can then be imposed over `(x, v)` with one aggregate `v` instead of
//! `(x, w_1, …, w_p)`, a much smaller SOS program.
//!
//! Soundness (unit coordinates `w_k ∈ [−1, 1]`, user value `z_k = o_k + h_k w_k`): if every next
//! state is `f_s(x, w) = g_s(x) + m_s·ℓ(w)` with `ℓ(w) = Σ_k c_k w_k`, put `S = Σ_k |c_k|` and
//! `v = ℓ(w)/S ∈ [−1, 1]`. For fixed `v`, the least `‖z‖²` under `Σ_k (c_k/h_k)(z_k − o_k) = S v`
//! is `L(v) = (S v + b·o)²/‖b‖²` with `b_k = c_k/h_k` (a projection; dropping the box only
//! lowers it). So `ρ̄‖z‖²/p ≥ ρ̄ L(v)/p`, and the reduced condition
//! `κ̄B + ρ̄ L(v)/p + c̄ − E[B(g + m·S·v)] ≥ 0` for all `v ∈ [−1, 1]` implies sos4 for every
//! `w ∈ W`. (The certificate is verified afterwards over the original `w` anyway.)

use smallgain_poly::{Monomial, Poly, Var};
use std::collections::HashMap;

/// The aggregate variable's name (not a valid case-file identifier, so it cannot clash).
pub const AGGREGATE: &str = "v#internal";

/// A detected aggregation.
#[derive(Clone, Debug)]
pub struct Aggregation {
    /// The aggregate indeterminate `v` (unit range `[−1, 1]`).
    pub v: Var,
    /// Next states with `ℓ(w)` replaced by `S·v`.
    pub next: HashMap<Var, Poly>,
    /// `L(v)/p`: the least `‖z‖²/p` (user units) with aggregate `v`, as a polynomial in `v`.
    pub ww: Poly,
}

/// Detects `f_s = g_s(x, …) + m_s·Σ_k c_k w_k` (constant `c_k`, `m_s`; one common direction
/// `c`) in unit coordinates and rewrites the next states over the aggregate. `scale[k] =
/// (o_k, h_k)` maps `w_k` to user units (`h_k > 0`). `None` when the internal inputs enter
/// otherwise, or there are fewer than two of them.
pub fn aggregate(
    next: &HashMap<Var, Poly>,
    internal: &[Var],
    scale: &[(f64, f64)],
) -> Option<Aggregation> {
    if internal.len() < 2
        || scale.len() != internal.len()
        || scale.iter().any(|s| s.1.is_nan() || s.1 <= 0.0)
    {
        return None;
    }
    // a[s][k]: the constant coefficient of w_k in f_s.
    let mut rows: Vec<(Var, Vec<f64>, Poly)> = Vec::new();
    for (&x, f) in next {
        let mut a = vec![0.0; internal.len()];
        let mut rest = Poly::zero();
        for (m, &c) in f.terms() {
            match internal.iter().position(|w| m.exponent(*w) > 0) {
                None => rest.add_term(m.clone(), &c, 1.0),
                Some(k) if *m == Monomial::var(internal[k]) => a[k] += c,
                Some(_) => return None, // w times something, or a power of w
            }
        }
        rows.push((x, a, rest));
    }
    // One common direction c (the first non-zero row, normalised by its largest entry).
    let c: Vec<f64> = rows
        .iter()
        .find(|r| r.1.iter().any(|&x| x != 0.0))?
        .1
        .clone();
    let cmax = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let c: Vec<f64> = c.iter().map(|x| x / cmax).collect();
    let s: f64 = c.iter().map(|x| x.abs()).sum();
    let c2: f64 = c.iter().map(|x| x * x).sum();
    let b: Vec<f64> = c.iter().zip(scale).map(|(ck, (_, h))| ck / h).collect();
    let b2: f64 = b.iter().map(|x| x * x).sum();
    let bo: f64 = b.iter().zip(scale).map(|(bk, (o, _))| bk * o).sum();
    let v = Var::new(AGGREGATE);
    let mut out = HashMap::new();
    for (x, a, rest) in rows {
        // a = m·c for a scalar m (checked to a relative 1e-12).
        let k = a.iter().zip(&c).map(|(ai, ci)| ai * ci).sum::<f64>() / c2;
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        if a.iter()
            .zip(&c)
            .any(|(ai, ci)| (ai - k * ci).abs() > 1e-12 * scale)
        {
            return None;
        }
        let mut f = rest;
        f.add_term(Monomial::var(v), &(k * s), 1.0);
        out.insert(x, f);
    }
    let lin = &Poly::var(v).scale(s) + &Poly::constant(bo);
    let ww = lin.pow(2).scale(1.0 / (b2 * internal.len() as f64));
    Some(Aggregation { v, next: out, ww })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rooms_sum_of_neighbours_is_one_aggregate() {
        let (x, w1, w2) = (Var::new("agg_x"), Var::new("agg_w1"), Var::new("agg_w2"));
        // f = 0.9x + 0.3w1 + 0.3w2 + 0.1 ⇒ v = (w1 + w2)/2, S = 2, f = 0.9x + 0.6v + 0.1.
        let f = &(&Poly::var(x).scale(0.9) + &(&Poly::var(w1) + &Poly::var(w2)).scale(0.3))
            + &Poly::constant(0.1);
        let next: HashMap<Var, Poly> = [(x, f)].into_iter().collect();
        // Both w in [17, 23]: o = 20, h = 3.
        let a = aggregate(&next, &[w1, w2], &[(20.0, 3.0), (20.0, 3.0)]).expect("aggregates");
        let g = &a.next[&x];
        assert!((g.coeff(&Monomial::var(a.v)) - 0.6).abs() < 1e-15);
        assert!((g.coeff(&Monomial::var(x)) - 0.9).abs() < 1e-15);
        // L(v)/p at w1 = w2 = 20 + 3v is exactly ‖z‖²/2 = (20 + 3v)²; elsewhere it is below.
        for vv in [-1.0, -0.2, 0.0, 0.5, 1.0] {
            let l = a.ww.eval_with(|u| (u == a.v).then_some(vv)).unwrap();
            assert!((l - (20.0 + 3.0 * vv).powi(2)).abs() < 1e-9, "{l}");
        }
        // On the box, the reduced next state covers exactly the original range.
        for (p, q) in [(-1.0, 1.0), (1.0, 1.0), (-1.0, -1.0), (0.3, -0.7)] {
            let orig = next[&x]
                .eval_with(|u| {
                    [(x, 0.5), (w1, p), (w2, q)]
                        .iter()
                        .find(|e| e.0 == u)
                        .map(|e| e.1)
                })
                .unwrap();
            let vv: f64 = (p + q) / 2.0;
            let red = g
                .eval_with(|u| [(x, 0.5), (a.v, vv)].iter().find(|e| e.0 == u).map(|e| e.1))
                .unwrap();
            assert!((orig - red).abs() < 1e-12);
        }
    }

    #[test]
    fn other_couplings_are_left_alone() {
        let (x, w1, w2) = (Var::new("agg_y"), Var::new("agg_v1"), Var::new("agg_v2"));
        let cross = &Poly::var(x).mul_poly(&Poly::var(w1)) + &Poly::var(w2);
        let next: HashMap<Var, Poly> = [(x, cross)].into_iter().collect();
        let sc = [(0.0, 1.0), (0.0, 1.0)];
        assert!(aggregate(&next, &[w1, w2], &sc).is_none());
        let square = &Poly::var(w1).pow(2) + &Poly::var(w2);
        let next: HashMap<Var, Poly> = [(x, square)].into_iter().collect();
        assert!(aggregate(&next, &[w1, w2], &sc).is_none());
        let unequal_dirs: HashMap<Var, Poly> = [
            (x, &Poly::var(w1) + &Poly::var(w2)),
            (w1, &Poly::var(w1) - &Poly::var(w2)),
        ]
        .into_iter()
        .collect();
        assert!(aggregate(&unequal_dirs, &[w1, w2], &sc).is_none());
    }
}
