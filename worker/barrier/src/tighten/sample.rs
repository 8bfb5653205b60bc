//! Fast float sampling for tightening: where a polynomial is lowest on a box, so that branch and
//! bound has a good candidate to prove (`p ≥ m − δ`). **Not a proof**: a candidate that is too
//! high is refuted by the prover, which then hands back a lower point.
//!
//! The polynomial is expanded once into dense terms over the box's axes; a tensor grid is
//! evaluated from per-axis power tables (a few multiplications per term and point, against a
//! general evaluator's `powi` per factor), and the lowest grid point is polished by projected
//! Newton steps with backtracking, then a coordinate pattern search, both inside the box.

use smallgain_poly::{Poly, Var};
use smallgain_verify::odometer_step;

/// A polynomial as dense terms over fixed axes: `Σ_t c_t Π_a x_a^{e_{t,a}}`.
pub(crate) struct Terms {
    /// Coefficients, one per term.
    coeffs: Vec<f64>,
    /// Exponents, `dim` per term.
    exps: Vec<u32>,
    /// Axes.
    dim: usize,
    /// The largest exponent of each axis.
    deg: Vec<u32>,
}

impl Terms {
    /// `poly` over `axes`; `None` if it uses a variable that is not an axis or has a
    /// non-finite coefficient.
    pub(crate) fn new(poly: &Poly, axes: &[Var]) -> Option<Terms> {
        let dim = axes.len();
        let mut coeffs = Vec::with_capacity(poly.len());
        let mut exps = Vec::with_capacity(poly.len() * dim);
        let mut deg = vec![0u32; dim];
        for (m, &c) in poly.terms() {
            if !c.is_finite() {
                return None;
            }
            let start = exps.len();
            exps.resize(start + dim, 0);
            for &(v, e) in m.pairs() {
                let a = axes.iter().position(|&x| x == v)?;
                exps[start + a] = e;
                deg[a] = deg[a].max(e);
            }
            coeffs.push(c);
        }
        Some(Terms {
            coeffs,
            exps,
            dim,
            deg,
        })
    }

    /// Whether axis `a` appears in some term.
    pub(crate) fn uses(&self, a: usize) -> bool {
        self.deg[a] > 0
    }

    /// `x^0 ..= x^deg[a]` for every axis, concatenated; `offsets[a]` is axis `a`'s start.
    fn powers(&self, x: &[f64], table: &mut Vec<f64>, offsets: &mut Vec<usize>) {
        table.clear();
        offsets.clear();
        for (a, &xa) in x.iter().enumerate().take(self.dim) {
            offsets.push(table.len());
            let mut p = 1.0;
            table.push(p);
            for _ in 0..self.deg[a] {
                p *= xa;
                table.push(p);
            }
        }
    }

    /// The value at `x` (float arithmetic).
    pub(crate) fn eval(&self, x: &[f64]) -> f64 {
        let need: usize = self.deg.iter().map(|&d| d as usize + 1).sum();
        if need <= 64 && self.dim <= 16 {
            // Small: the power tables on the stack.
            let (mut table, mut offsets) = ([0.0f64; 64], [0usize; 16]);
            let mut at = 0;
            for (a, &xa) in x.iter().enumerate().take(self.dim) {
                offsets[a] = at;
                let mut p = 1.0;
                table[at] = p;
                for k in 0..self.deg[a] as usize {
                    p *= xa;
                    table[at + k + 1] = p;
                }
                at += self.deg[a] as usize + 1;
            }
            return self.eval_table(&table, &offsets);
        }
        let (mut table, mut offsets) = (Vec::new(), Vec::new());
        self.powers(x, &mut table, &mut offsets);
        self.eval_table(&table, &offsets)
    }

    fn eval_table(&self, table: &[f64], offsets: &[usize]) -> f64 {
        let mut s = 0.0;
        for (t, &c) in self.coeffs.iter().enumerate() {
            let e = &self.exps[t * self.dim..(t + 1) * self.dim];
            let mut v = c;
            for (a, &ea) in e.iter().enumerate() {
                if ea > 0 {
                    v *= table[offsets[a] + ea as usize];
                }
            }
            s += v;
        }
        s
    }

    /// The values on the tensor grid `coords` (one list of coordinates per axis), the first
    /// axis fastest: for each point of the other axes, the polynomial's coefficients in the
    /// first axis, then Horner's rule along it.
    pub(crate) fn eval_grid(&self, coords: &[Vec<f64>]) -> Vec<f64> {
        let dim = self.dim;
        let total: usize = coords.iter().map(Vec::len).product();
        if dim == 0 {
            return vec![self.coeffs.iter().sum(); total];
        }
        // Per-axis power tables: pw[a][i * (deg_a + 1) + e] = coords[a][i]^e.
        let pw: Vec<Vec<f64>> = coords
            .iter()
            .zip(&self.deg)
            .map(|(c, &d)| {
                let mut t = Vec::with_capacity(c.len() * (d as usize + 1));
                for &x in c {
                    let mut p = 1.0;
                    t.push(p);
                    for _ in 0..d {
                        p *= x;
                        t.push(p);
                    }
                }
                t
            })
            .collect();
        let d0 = self.deg[0] as usize;
        let mut out = Vec::with_capacity(total);
        let mut idx = vec![0usize; dim];
        // The point of the axes after the first (only the index is read here).
        let mut rest: Vec<f64> = coords.iter().map(|c| c[0]).collect();
        let mut uni = vec![0.0; d0 + 1];
        for _ in 0..total / coords[0].len() {
            uni.iter_mut().for_each(|v| *v = 0.0);
            for (t, &c) in self.coeffs.iter().enumerate() {
                let e = &self.exps[t * dim..(t + 1) * dim];
                let mut v = c;
                for a in 1..dim {
                    if e[a] > 0 {
                        v *= pw[a][idx[a] * (self.deg[a] as usize + 1) + e[a] as usize];
                    }
                }
                uni[e[0] as usize] += v;
            }
            for &x in &coords[0] {
                out.push(uni.iter().rev().fold(0.0, |s, &c| s * x + c));
            }
            odometer_step(&mut idx[1..], &mut rest[1..], &coords[1..]);
        }
        out
    }

    /// The gradient and Hessian (row-major) at `x`.
    fn derivatives(&self, x: &[f64], g: &mut [f64], h: &mut [f64]) {
        let n = self.dim;
        g.iter_mut().for_each(|v| *v = 0.0);
        h.iter_mut().for_each(|v| *v = 0.0);
        // x^k for k up to deg (negative powers never needed: a factor e·x^(e−1) with e ≥ 1).
        let pw = |a: usize, k: i64| -> f64 {
            if k <= 0 {
                1.0
            } else {
                x[a].powi(k as i32)
            }
        };
        for (t, &c) in self.coeffs.iter().enumerate() {
            let e = &self.exps[t * n..(t + 1) * n];
            for a in 0..n {
                if e[a] == 0 {
                    continue;
                }
                // Π over b ≠ a of x_b^{e_b}.
                let rest: f64 = (0..n)
                    .filter(|&b| b != a)
                    .map(|b| pw(b, e[b] as i64))
                    .product();
                let ea = e[a] as f64;
                g[a] += c * ea * pw(a, e[a] as i64 - 1) * rest;
                if e[a] >= 2 {
                    h[a * n + a] += c * ea * (ea - 1.0) * pw(a, e[a] as i64 - 2) * rest;
                }
                for b in (a + 1)..n {
                    if e[b] == 0 {
                        continue;
                    }
                    let rest2: f64 = (0..n)
                        .filter(|&k| k != a && k != b)
                        .map(|k| pw(k, e[k] as i64))
                        .product();
                    let v = c
                        * ea
                        * e[b] as f64
                        * pw(a, e[a] as i64 - 1)
                        * pw(b, e[b] as i64 - 1)
                        * rest2;
                    h[a * n + b] += v;
                    h[b * n + a] += v;
                }
            }
        }
    }
}

/// The lowest point found for a polynomial on a box ([`lowest_point`]). Not a proof.
pub(crate) struct Lowest {
    /// The lowest value found (float arithmetic).
    pub(crate) value: f64,
    /// Where it was found, one coordinate per axis of the box.
    pub(crate) point: Vec<f64>,
    /// The largest magnitude seen on the grid (at least `|value|`).
    pub(crate) scale: f64,
}

/// The lowest value found for `poly` on the box `axes` and the largest magnitude seen on its
/// grid (for the proof's slack floor): [`lowest_point`] without the point.
pub(crate) fn lowest(
    poly: &Poly,
    axes: &[(Var, f64, f64)],
    per_axis: fn(usize) -> usize,
) -> Option<(f64, f64)> {
    lowest_point(poly, axes, per_axis, 1).map(|l| (l.value, l.scale))
}

/// The lowest point found for `poly` on the box `axes`: the tensor grid's `starts` lowest local
/// minima (grid points no higher than their neighbours along every axis; the grid's lowest
/// point first) each polished by projected Newton steps and a pattern search. `None` if `poly` cannot be
/// expanded over the axes, the grid would be too large, or a value is not finite.
/// `per_axis(d)`: grid points per axis for `d` axes that `poly` uses (the others stay at their
/// midpoint).
pub(crate) fn lowest_point(
    poly: &Poly,
    axes: &[(Var, f64, f64)],
    per_axis: fn(usize) -> usize,
    starts: usize,
) -> Option<Lowest> {
    let vars: Vec<Var> = axes.iter().map(|a| a.0).collect();
    let terms = Terms::new(poly, &vars)?;
    let used = (0..axes.len()).filter(|&a| terms.uses(a)).count();
    let n = per_axis(used).max(2);
    let coords: Vec<Vec<f64>> = axes
        .iter()
        .enumerate()
        .map(|(a, &(_, lo, hi))| {
            if terms.uses(a) && lo < hi {
                (0..n)
                    .map(|i| match i {
                        0 => lo,
                        i if i == n - 1 => hi,
                        i => (lo + (hi - lo) * i as f64 / (n - 1) as f64).clamp(lo, hi),
                    })
                    .collect()
            } else {
                vec![0.5 * lo + 0.5 * hi]
            }
        })
        .collect();
    let total = coords
        .iter()
        .try_fold(1usize, |acc, c| acc.checked_mul(c.len()))?;
    if total > 2_000_000 {
        return None;
    }
    let values = terms.eval_grid(&coords);
    if values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let bounds: Vec<(f64, f64)> = axes.iter().map(|&(_, lo, hi)| (lo, hi)).collect();
    let spacing: Vec<f64> = bounds
        .iter()
        .enumerate()
        .map(|(a, &(lo, hi))| {
            if terms.uses(a) {
                (hi - lo) / (n - 1) as f64
            } else {
                0.0
            }
        })
        .collect();
    let mut found: Option<(Vec<f64>, f64)> = None;
    for start in grid_minima(&values, &coords, starts.max(1)) {
        // The grid point of index `start` (first axis fastest).
        let mut k = start;
        let x0: Vec<f64> = coords
            .iter()
            .map(|c| {
                let v = c[k % c.len()];
                k /= c.len();
                v
            })
            .collect();
        let (x, v) = newton(&terms, &bounds, x0, values[start]);
        // Both polishers only ever accept a lower value, so `v` is at most the start's value.
        let (x, v) = pattern(&terms, &bounds, &spacing, x, v);
        if found.as_ref().is_none_or(|f| v < f.1) {
            found = Some((x, v));
        }
    }
    let (point, value) = found?;
    Some(Lowest {
        value,
        point,
        scale: scale.max(value.abs()),
    })
}

/// Indices of the grid's local minima (no higher than the neighbours along every axis), the
/// lowest first, at most `k` of them; the grid's lowest point is always the first. `values`
/// on the tensor grid `coords`, the first axis fastest.
fn grid_minima(values: &[f64], coords: &[Vec<f64>], k: usize) -> Vec<usize> {
    let best = values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i);
    let Some(best) = best else {
        return Vec::new();
    };
    if k <= 1 {
        return vec![best];
    }
    let lens: Vec<usize> = coords.iter().map(Vec::len).collect();
    let mut minima: Vec<usize> = Vec::new();
    let mut idx = vec![0usize; lens.len()];
    for (i, &v) in values.iter().enumerate() {
        let mut stride = 1;
        let mut local = true;
        for (&at, &len) in idx.iter().zip(&lens) {
            if (at > 0 && values[i - stride] < v) || (at + 1 < len && values[i + stride] < v) {
                local = false;
                break;
            }
            stride *= len;
        }
        if local && i != best {
            minima.push(i);
        }
        // The next grid index, the first axis fastest.
        for (at, &len) in idx.iter_mut().zip(&lens) {
            *at += 1;
            if *at < len {
                break;
            }
            *at = 0;
        }
    }
    minima.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    minima.truncate(k - 1);
    minima.insert(0, best);
    minima
}

/// Projected Newton steps with backtracking from `(x, v)` inside `bounds`.
fn newton(terms: &Terms, bounds: &[(f64, f64)], mut x: Vec<f64>, mut v: f64) -> (Vec<f64>, f64) {
    let n = x.len();
    let (mut g, mut h) = (vec![0.0; n], vec![0.0; n * n]);
    let mut trial = vec![0.0; n];
    for _ in 0..40 {
        terms.derivatives(&x, &mut g, &mut h);
        // Free axes: not held at a bound by the gradient, and used.
        let free: Vec<usize> = (0..n)
            .filter(|&a| {
                let (lo, hi) = bounds[a];
                terms.uses(a)
                    && lo < hi
                    && !(x[a] <= lo && g[a] > 0.0)
                    && !(x[a] >= hi && g[a] < 0.0)
            })
            .collect();
        if free.is_empty() {
            break;
        }
        let gf: Vec<f64> = free.iter().map(|&a| g[a]).collect();
        let hf: Vec<f64> = free
            .iter()
            .flat_map(|&a| free.iter().map(move |&b| (a, b)))
            .map(|(a, b)| h[a * n + b])
            .collect();
        let mut d = solve(&hf, &gf).map(|s| s.iter().map(|v| -v).collect::<Vec<f64>>());
        // Not a descent direction (or singular): steepest descent, scaled to the box.
        if d.as_ref()
            .is_none_or(|d| d.iter().zip(&gf).map(|(a, b)| a * b).sum::<f64>() >= 0.0)
        {
            let gi = gf.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if gi == 0.0 || !gi.is_finite() {
                break;
            }
            let w = free
                .iter()
                .map(|&a| bounds[a].1 - bounds[a].0)
                .fold(0.0f64, f64::max);
            d = Some(gf.iter().map(|v| -v / gi * 0.1 * w).collect());
        }
        let d = d.unwrap_or_default();
        let mut t = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            trial.copy_from_slice(&x);
            for (k, &a) in free.iter().enumerate() {
                trial[a] = (x[a] + t * d[k]).clamp(bounds[a].0, bounds[a].1);
            }
            let vt = terms.eval(&trial);
            if vt.is_finite() && vt < v {
                let gain = v - vt;
                x.copy_from_slice(&trial);
                v = vt;
                moved = gain > 1e-15 * v.abs().max(1e-300);
                break;
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    (x, v)
}

/// A coordinate pattern search with halving steps from `(x, v)` inside `bounds`.
fn pattern(
    terms: &Terms,
    bounds: &[(f64, f64)],
    spacing: &[f64],
    mut x: Vec<f64>,
    mut v: f64,
) -> (Vec<f64>, f64) {
    let mut step: Vec<f64> = spacing.iter().map(|s| 0.25 * s).collect();
    let mut trial = x.clone();
    for _ in 0..200 {
        let mut improved = false;
        for a in 0..x.len() {
            if step[a] == 0.0 {
                continue;
            }
            for dir in [-1.0, 1.0] {
                trial.copy_from_slice(&x);
                trial[a] = (x[a] + dir * step[a]).clamp(bounds[a].0, bounds[a].1);
                let vt = terms.eval(&trial);
                if vt.is_finite() && vt < v {
                    x.copy_from_slice(&trial);
                    v = vt;
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            let mut any = false;
            for (s, sp) in step.iter_mut().zip(spacing) {
                *s *= 0.5;
                if *s > 1e-13 * sp {
                    any = true;
                }
            }
            if !any {
                break;
            }
        }
    }
    (x, v)
}

/// The solution of the symmetric system `a x = b` (row-major `a`), by Gaussian elimination with
/// partial pivoting; `None` if a pivot is negligible.
fn solve(a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut m = a.to_vec();
    let mut r = b.to_vec();
    let norm = m.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if norm == 0.0 || !norm.is_finite() {
        return None;
    }
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i * n + c].abs().total_cmp(&m[j * n + c].abs()))?;
        if m[p * n + c].abs() <= 1e-12 * norm {
            return None;
        }
        if p != c {
            for k in 0..n {
                m.swap(c * n + k, p * n + k);
            }
            r.swap(c, p);
        }
        for i in (c + 1)..n {
            let f = m[i * n + c] / m[c * n + c];
            for k in c..n {
                m[i * n + k] -= f * m[c * n + k];
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = vec![0.0; n];
    for c in (0..n).rev() {
        let s: f64 = ((c + 1)..n).map(|k| m[c * n + k] * x[k]).sum();
        x[c] = (r[c] - s) / m[c * n + c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_an_interior_minimum_and_a_corner_minimum() {
        let (x, y) = (Var::new("x"), Var::new("y"));
        let px = Poly::var(x);
        let py = Poly::var(y);
        // (x − 0.3)² + 2(y + 0.2)² + xy − 1 on [−1, 1]²: interior minimum.
        let p = &(&(&(&px - &Poly::constant(0.3)).pow(2)
            + &(&py + &Poly::constant(0.2)).pow(2).scale(2.0))
            + &px.mul_poly(&py))
            - &Poly::constant(1.0);
        let axes = [(x, -1.0, 1.0), (y, -1.0, 1.0)];
        let (m, scale) = lowest(&p, &axes, |_| 41).unwrap();
        // Exact: ∇ = 0 at 2(x−0.3)+y = 0, 4(y+0.2)+x = 0 → x = 0.4571…, y = −0.3143…
        let (xs, ys) = (3.2 / 7.0, -2.2 / 7.0);
        let exact = (xs - 0.3f64).powi(2) + 2.0 * (ys + 0.2f64).powi(2) + xs * ys - 1.0;
        assert!((m - exact).abs() < 1e-12, "{m} vs {exact}");
        assert!(scale >= m.abs());
        // x⁴ − x on [2, 3]: the minimum is the left end.
        let q = &px.pow(4) - &px;
        let (m, _) = lowest(&q, &[(x, 2.0, 3.0)], |_| 201).unwrap();
        assert_eq!(m, 14.0);
        // Agrees with the evaluation of the polynomial itself.
        let t = Terms::new(&p, &[x, y]).unwrap();
        let at = [0.25, -0.75];
        let direct = p
            .eval_with(|v| Some(if v == x { at[0] } else { at[1] }))
            .unwrap();
        assert!((t.eval(&at) - direct).abs() < 1e-14);
        // The grid agrees with pointwise evaluation, first axis fastest.
        let coords = vec![vec![-1.0, 0.5, 1.0], vec![-0.5, 0.25]];
        let g = t.eval_grid(&coords);
        assert_eq!(g.len(), 6);
        for (k, v) in g.iter().enumerate() {
            let pt = [coords[0][k % 3], coords[1][k / 3]];
            assert!((v - t.eval(&pt)).abs() < 1e-13, "{k}");
        }
    }

    #[test]
    fn more_starts_find_a_deeper_basin_the_grid_misses() {
        let x = Var::new("x");
        let px = Poly::var(x);
        // 5(x + 0.5)²(x − 0.7)² − 0.1x on [−1, 1] with 5 grid points: the lowest grid point is
        // −0.5 (0.05), in the shallow basin; the deeper one (≈ −0.07 near 0.7) is seen on the
        // grid only as the local minimum 0.15 at 0.5.
        let p = &(&px + &Poly::constant(0.5))
            .pow(2)
            .mul_poly(&(&px - &Poly::constant(0.7)).pow(2))
            .scale(5.0)
            - &px.scale(0.1);
        let axes = [(x, -1.0, 1.0)];
        let one = lowest_point(&p, &axes, |_| 5, 1).unwrap();
        let five = lowest_point(&p, &axes, |_| 5, 5).unwrap();
        assert!(one.value > 0.04, "{}", one.value);
        assert!(five.value < -0.069, "{}", five.value);
        assert!((five.point[0] - 0.7).abs() < 0.02, "{:?}", five.point);
        // The point is where the value is.
        let at = p.eval_with(|_| Some(five.point[0])).unwrap();
        assert!((at - five.value).abs() < 1e-15);
    }

    #[test]
    fn a_variable_outside_the_axes_is_refused() {
        let (x, y) = (Var::new("x"), Var::new("y"));
        let p = &Poly::var(x) + &Poly::var(y);
        assert!(lowest(&p, &[(x, 0.0, 1.0)], |_| 11).is_none());
    }
}
