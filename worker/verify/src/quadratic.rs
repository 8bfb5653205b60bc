//! A rigorous second-order lower bound: the Taylor form `p(c) + ∇p(c)·δ + ½ δᵀ H(X) δ`
//! minimised over the box with a certified convex underestimator.
//!
//! First-order forms (natural, mean value) overestimate the range by `O(h²)` on boxes of width
//! `h`. Near a minimum where the inequality is tight — a barrier certificate touching its
//! level, `(x² + y² − 1)² ≥ 0` along a whole circle — the slack can be `1e-9` while the
//! minimum is attained on a curve, and `O(h²)` would need millions of boxes. Coupling the
//! gradient and the Hessian brings the excess down to `O(h³)`.
//!
//! For every `δ = x − c` in the box, Taylor's theorem with Lagrange remainder gives
//! `p(c + δ) = p(c) + g·δ + ½ δᵀ M δ` with `g = ∇p(c)` and `M = H(ξ)`, `ξ` on the segment, hence
//! `M ∈ H(X)` (interval Hessian over the box). Scale `δ = r ∘ u` with `u ∈ [-1, 1]ⁿ`. For any
//! float matrix `S` **proved** positive definite and any float vector `z`,
//! `½ uᵀ S u = ½ (u − z)ᵀ S (u − z) + zᵀ S u − ½ zᵀ S z ≥ zᵀ S u − ½ zᵀ S z`, so
//!
//! `p ≥ p(c) − ½ zᵀ S z + (g + S z)·u + ½ uᵀ (M − S) u`,
//!
//! and the right side is bounded below by interval arithmetic over `u ∈ [-1, 1]ⁿ`, `M ∈ H(X)`.
//! Nothing rigorous depends on how `S` and `z` were chosen: `S = mid H + λ I` with `λ` from
//! the dual of the ball-constrained problem (the trust-region secular equation) and
//! `z ≈ −S⁻¹ g`, computed in floats, make the bound tight; the interval Cholesky
//! certificate and the interval evaluation make it sound.

use crate::arith::mul;
use crate::compiled::tri_index;
use crate::linalg::{cholesky_solve, proves_positive_definite, sym_eigen};
use crate::powers::{hull, lower, point};
use inari::Interval;

/// Rigorous lower bound of `s·(a0 + g·δ + ½ δᵀ M δ)` over `δ ∈ delta` (one interval per
/// axis), where `s = −1` when `negate` and `+1` otherwise, valid whenever, for each `δ`, the
/// exact value is attained with some real `a0 ∈ a0`, `g ∈ g`, and symmetric `M` with upper
/// triangle in `hess` (row-major upper triangle, see [`tri_index`]). `−∞` when no bound is
/// found.
pub(crate) fn second_order_lower_bound(
    a0: Interval,
    g: &[Interval],
    hess: &[Interval],
    delta: &[Interval],
    negate: bool,
) -> f64 {
    let n = delta.len();
    if g.len() != n || hess.len() != n * (n + 1) / 2 {
        return f64::NEG_INFINITY;
    }
    let sign = point(if negate { -1.0 } else { 1.0 });
    let a0 = mul(sign, a0);
    let mut active = Vec::with_capacity(n);
    let mut r = Vec::with_capacity(n);
    for (k, d) in delta.iter().enumerate() {
        if d.is_empty() {
            return f64::NEG_INFINITY;
        }
        let rk = d.mag();
        if !rk.is_finite() {
            return f64::NEG_INFINITY;
        }
        if rk > 0.0 {
            active.push(k);
            r.push(rk);
        }
    }
    let m = active.len();
    if m == 0 {
        return lower(a0);
    }
    let unit = hull(-1.0, 1.0);
    let u: Vec<Interval> = active
        .iter()
        .zip(&r)
        .map(|(&k, &rk)| (delta[k] / point(rk)).intersection(unit))
        .collect();
    let gs: Vec<Interval> = active
        .iter()
        .zip(&r)
        .map(|(&k, &rk)| mul(mul(sign, g[k]), point(rk)))
        .collect();
    let mut a_iv = vec![point(0.0); m * m];
    for i in 0..m {
        for j in i..m {
            let (ki, kj) = (active[i], active[j]);
            let h = hess[tri_index(n, ki.min(kj), ki.max(kj))];
            let v = mul(mul(mul(sign, h), point(r[i])), point(r[j]));
            a_iv[i * m + j] = v;
            a_iv[j * m + i] = v;
        }
    }
    // Float heuristics: S = mid(A) + λ I, z = −S⁻¹ mid(g).
    let a_mid: Vec<f64> = a_iv.iter().map(|v| v.mid()).collect();
    let g_mid: Vec<f64> = gs.iter().map(|v| v.mid()).collect();
    if a_mid.iter().chain(&g_mid).any(|v| !v.is_finite()) || lower(a0) == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    let (mu, vecs) = sym_eigen(&a_mid, m);
    let w: Vec<f64> = (0..m)
        .map(|i| (0..m).map(|k| vecs[k * m + i] * g_mid[k]).sum())
        .collect();
    let lam = secular_lambda(&mu, &w, m as f64);
    let scale = mu.iter().fold(0.0f64, |a, v| a.max(v.abs()))
        + w.iter().map(|v| v * v).sum::<f64>().sqrt()
        + 1e-300;
    let neg_g: Vec<f64> = g_mid.iter().map(|v| -v).collect();
    let mut best = f64::NEG_INFINITY;
    for eps in [0.0, 1e-12, 1e-8, 1e-4] {
        let l = lam + eps * scale;
        let mut s = a_mid.clone();
        for i in 0..m {
            s[i * m + i] += l;
        }
        // Symmetrise exactly: the certificate reads the lower triangle, the bound uses both.
        for i in 0..m {
            for j in 0..i {
                s[j * m + i] = s[i * m + j];
            }
        }
        if !proves_positive_definite(&s, m) {
            continue;
        }
        let Some(z) = cholesky_solve(&s, m, &neg_g) else {
            continue;
        };
        best = best.max(certified_bound(a0, &gs, &a_iv, &s, &z, &u, m));
    }
    best
}

/// Lower end of `a0 − ½ zᵀSz + (g + Sz)·u + ½ uᵀ(A − S)u` over `u ∈ U`, in interval
/// arithmetic (`S` must be positive definite for this to bound the quadratic).
fn certified_bound(
    a0: Interval,
    g: &[Interval],
    a: &[Interval],
    s: &[f64],
    z: &[f64],
    u: &[Interval],
    m: usize,
) -> f64 {
    let half = point(0.5);
    let zi: Vec<Interval> = z.iter().map(|&v| point(v)).collect();
    let mut zsz = point(0.0);
    let mut lin = point(0.0);
    let mut quad = point(0.0);
    for i in 0..m {
        let mut sz = point(0.0);
        for j in 0..m {
            sz += mul(point(s[i * m + j]), zi[j]);
        }
        zsz += mul(zi[i], sz);
        lin += mul(g[i] + sz, u[i]);
        quad += mul(mul(half, a[i * m + i] - point(s[i * m + i])), u[i].sqr());
        for j in i + 1..m {
            quad += mul(a[i * m + j] - point(s[i * m + j]), mul(u[i], u[j]));
        }
    }
    lower(a0 - mul(half, zsz) + lin + quad)
}

/// The multiplier `λ ≥ max(0, −μ_min)` maximising the dual
/// `−½ Σ w_i²/(μ_i + λ) − ½ λ ρ²` of `min g·u + ½ uᵀAu` over the ball `|u|² ≤ ρ²` (the unit box
/// of dimension `ρ²` lies in it), given `A`'s eigenvalues `μ` and `w = Vᵀg`. Float heuristic.
fn secular_lambda(mu: &[f64], w: &[f64], rho2: f64) -> f64 {
    let mu_min = mu.iter().copied().fold(f64::INFINITY, f64::min);
    let lo0 = (-mu_min).max(0.0);
    let wn = w.iter().map(|v| v * v).sum::<f64>().sqrt();
    // Derivative of the dual, up to the factor ½: positive ⇔ λ too small.
    let slope = |lam: f64| -> f64 {
        let mut s = -rho2;
        for (&m, &wi) in mu.iter().zip(w) {
            let d = m + lam;
            if wi == 0.0 {
                continue;
            }
            if d <= 0.0 {
                return f64::INFINITY;
            }
            s += wi * wi / (d * d);
        }
        s
    };
    if wn == 0.0 || slope(lo0) <= 0.0 {
        return lo0;
    }
    let mut lo = lo0;
    let mut hi = lo0.max(-mu_min + wn / rho2.sqrt());
    hi += hi.abs() * 1e-12 + 1e-300;
    while slope(hi) > 0.0 {
        // Rounding only; widen until the bracket holds.
        hi = 2.0 * hi + 1e-300;
        if !hi.is_finite() {
            return lo0;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if !(lo < mid && mid < hi) {
            break;
        }
        if slope(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force minimum of the exact quadratic over a grid of the box.
    fn grid_min(a0: f64, g: &[f64], h: &[f64], r: &[f64]) -> f64 {
        let n = g.len();
        let steps = 40;
        let mut best = f64::INFINITY;
        let total = (steps + 1usize).pow(n as u32);
        for idx in 0..total {
            let mut rem = idx;
            let mut d = vec![0.0; n];
            for k in 0..n {
                let t = (rem % (steps + 1)) as f64 / steps as f64;
                rem /= steps + 1;
                d[k] = -r[k] + 2.0 * r[k] * t;
            }
            let mut v = a0;
            for k in 0..n {
                v += g[k] * d[k];
                for j in k..n {
                    let c = h[tri_index(n, k, j)];
                    v += if j == k {
                        0.5 * c * d[k] * d[k]
                    } else {
                        c * d[k] * d[j]
                    };
                }
            }
            best = best.min(v);
        }
        best
    }

    fn check(a0: f64, g: &[f64], h: &[f64], r: &[f64], tight: Option<f64>) {
        let gi: Vec<Interval> = g.iter().map(|&v| point(v)).collect();
        let hi: Vec<Interval> = h.iter().map(|&v| point(v)).collect();
        let di: Vec<Interval> = r.iter().map(|&v| hull(-v, v)).collect();
        let lb = second_order_lower_bound(point(a0), &gi, &hi, &di, false);
        let gm = grid_min(a0, g, h, r);
        assert!(lb <= gm + 1e-12, "lower bound {lb} above grid minimum {gm}");
        if let Some(tol) = tight {
            assert!(lb >= gm - tol, "lower bound {lb} too far below {gm}");
        }
        // The negated problem: lower bound of −q is at most −max q.
        let ub = -second_order_lower_bound(point(a0), &gi, &hi, &di, true);
        let neg_h: Vec<f64> = h.iter().map(|v| -v).collect();
        let neg_g: Vec<f64> = g.iter().map(|v| -v).collect();
        let gmax = -grid_min(-a0, &neg_g, &neg_h, r);
        assert!(
            ub >= gmax - 1e-12,
            "upper bound {ub} below grid maximum {gmax}"
        );
    }

    #[test]
    fn convex_interior_minimum_is_exact() {
        // 1 + (u − 0.1)² + 2 (v + 0.2)² expanded around 0: minimum 1 inside the box.
        check(
            1.0 + 0.01 + 0.08,
            &[-0.2, 0.8],
            &[2.0, 0.0, 4.0],
            &[1.0, 1.0],
            Some(1e-9),
        );
    }

    #[test]
    fn degenerate_square_is_nearly_exact() {
        // (d + 2u)² with a rank-one Hessian and a negative tangential curvature, as at the
        // circle of (x² + y² − 1)²: the bound must stay within O(r³) of the true minimum 0.
        let d = 1e-3;
        let r = 1e-3;
        check(
            d * d,
            &[4.0 * d, 0.0],
            &[8.0, 0.0, -4.0 * d],
            &[r, r],
            Some(1e-8),
        );
    }

    #[test]
    fn indefinite_and_degenerate_boxes_are_sound() {
        check(
            0.5,
            &[1.0, -2.0, 0.3],
            &[-1.0, 0.5, 0.0, 2.0, 1.0, -3.0],
            &[0.5, 0.2, 1.0],
            None,
        );
        check(0.0, &[0.0, 0.0], &[0.0, 0.0, 0.0], &[1.0, 1.0], Some(1e-9));
        // A degenerate axis takes no part.
        check(2.0, &[1.0, 5.0], &[1.0, 7.0, -9.0], &[0.5, 0.0], Some(0.3));
        // Empty delta, non-finite data: no bound, never a false one.
        let e = [Interval::EMPTY];
        assert_eq!(
            second_order_lower_bound(point(1.0), &[point(1.0)], &[point(1.0)], &e, false),
            f64::NEG_INFINITY
        );
        assert_eq!(
            second_order_lower_bound(
                point(1.0),
                &[Interval::ENTIRE],
                &[point(1.0)],
                &[hull(-1.0, 1.0)],
                false
            ),
            f64::NEG_INFINITY
        );
    }
}
