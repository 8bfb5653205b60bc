//! The pointwise check: the smallest value of `p` found on a grid of the box, optionally
//! polished by local descent. A quick way to find counterexamples; **not** a proof (a grid
//! cannot see between its points).

use crate::domain::midpoint;
use crate::{BoxDomain, CompiledPoly, VerifyError};
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;

/// Largest grid [`sample_min`] agrees to evaluate.
pub const MAX_GRID_POINTS: usize = 50_000_000;

/// How many of the lowest grid points [`sample_min`] refines.
const REFINE_STARTS: usize = 5;

/// Evaluations allowed to each local refinement.
const REFINE_EVALS: usize = 4000;

/// The result of [`sample_min`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    /// The smallest value of `p` seen (float arithmetic; NaN if an evaluation overflowed to
    /// NaN, which counts as the worst possible value).
    pub min_value: f64,
    /// Where it was seen, one `(variable, value)` per axis of the domain.
    pub argmin: Vec<(String, f64)>,
    /// Evaluations of `p` made (gradient evaluations not counted).
    pub evaluations: usize,
}

/// Orders values with NaN below everything (a NaN is the worst thing to find).
fn key(v: f64) -> f64 {
    if v.is_nan() {
        f64::NEG_INFINITY
    } else {
        v
    }
}

/// The minimum of `p` over a grid of `domain` with `n_grid_per_axis` equally spaced points
/// per axis, both ends included (so corners and edges are sampled; fewer than 2 counts as 2,
/// a degenerate axis has its single value, and an axis `p` does not depend on only its
/// midpoint). With `refine`, the 5 lowest grid points are
/// polished by projected gradient descent and a coordinate pattern search, both staying
/// inside the box.
///
/// Errors: a variable of `p` missing from `domain`, a non-finite coefficient, or a grid of
/// more than [`MAX_GRID_POINTS`] points.
pub fn sample_min(
    p: &Poly,
    domain: &BoxDomain,
    n_grid_per_axis: usize,
    refine: bool,
) -> Result<SampleResult, VerifyError> {
    let c = CompiledPoly::for_domain(p, domain)?;
    let n = domain.dim();
    let per_axis = n_grid_per_axis.max(2);
    // Axes `p` does not depend on get their midpoint only.
    let coords: Vec<Vec<f64>> = domain
        .axes()
        .iter()
        .enumerate()
        .map(|(k, &(_, lo, hi))| {
            if c.uses_axis(k) {
                axis_points(lo, hi, per_axis)
            } else {
                vec![midpoint(lo, hi)]
            }
        })
        .collect();
    let total = coords
        .iter()
        .try_fold(1usize, |acc, c| acc.checked_mul(c.len()))
        .unwrap_or(usize::MAX);
    if total > MAX_GRID_POINTS {
        return Err(VerifyError::GridTooLarge {
            points: total,
            max: MAX_GRID_POINTS,
        });
    }
    let mut evaluations = 0usize;
    let mut worst: Vec<(f64, Vec<f64>)> = Vec::with_capacity(REFINE_STARTS + 1);
    let mut idx = vec![0usize; n];
    let mut x: Vec<f64> = coords.iter().map(|c| c[0]).collect();
    loop {
        let v = c.eval(&x);
        evaluations += 1;
        if worst.len() < REFINE_STARTS || key(v) < key(worst[worst.len() - 1].0) {
            let pos = worst.partition_point(|w| key(w.0) <= key(v));
            worst.insert(pos, (v, x.clone()));
            worst.truncate(REFINE_STARTS);
        }
        if !odometer_step(&mut idx, &mut x, &coords) {
            break;
        }
    }
    let mut best = worst
        .first()
        .cloned()
        .unwrap_or_else(|| (c.eval(&x), x.clone()));
    if refine {
        let spacing: Vec<f64> = domain
            .axes()
            .iter()
            .enumerate()
            .map(|(k, &(_, lo, hi))| {
                if c.uses_axis(k) {
                    (hi - lo) / (per_axis - 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        for (v0, x0) in &worst {
            if v0.is_nan() {
                continue;
            }
            let (v, xr) = local_descent(&c, domain, &spacing, x0.clone(), *v0, &mut evaluations);
            if key(v) < key(best.0) {
                best = (v, xr);
            }
        }
    }
    Ok(SampleResult {
        min_value: best.0,
        argmin: domain
            .axes()
            .iter()
            .zip(&best.1)
            .map(|(a, &v)| (a.0.name(), v))
            .collect(),
        evaluations,
    })
}

/// One step of a tensor grid's odometer, the first axis fastest: advances the grid index
/// `idx` and its point `x` (`x[k] = coords[k][idx[k]]`) to the next grid point and returns
/// `true`, or, after the last point, resets both to the first point and returns `false`.
pub fn odometer_step(idx: &mut [usize], x: &mut [f64], coords: &[Vec<f64>]) -> bool {
    for k in 0..idx.len() {
        idx[k] += 1;
        if idx[k] < coords[k].len() {
            x[k] = coords[k][idx[k]];
            return true;
        }
        idx[k] = 0;
        x[k] = coords[k][0];
    }
    false
}

/// The values of `p` (float arithmetic) on the full grid of `domain` with `n_grid_per_axis`
/// equally spaced points on every axis (both ends included; fewer than 2 counts as 2), the
/// first axis fastest. Two polynomials sampled on the same domain with the same count are
/// sampled at the same points in the same order, so their values can be combined pointwise
/// (as for `κ̄·B + R` over many `κ̄`, without re-evaluating either). Not a proof.
///
/// Errors as for [`sample_min`].
pub fn grid_values(
    p: &Poly,
    domain: &BoxDomain,
    n_grid_per_axis: usize,
) -> Result<Vec<f64>, VerifyError> {
    let c = CompiledPoly::for_domain(p, domain)?;
    let per_axis = n_grid_per_axis.max(2);
    let coords: Vec<Vec<f64>> = domain
        .axes()
        .iter()
        .map(|&(_, lo, hi)| axis_points(lo, hi, per_axis))
        .collect();
    let total = coords
        .iter()
        .try_fold(1usize, |acc, c| acc.checked_mul(c.len()))
        .unwrap_or(usize::MAX);
    if total > MAX_GRID_POINTS {
        return Err(VerifyError::GridTooLarge {
            points: total,
            max: MAX_GRID_POINTS,
        });
    }
    let n = coords.len();
    let mut out = Vec::with_capacity(total);
    let mut idx = vec![0usize; n];
    let mut x: Vec<f64> = coords.iter().map(|c| c[0]).collect();
    loop {
        out.push(c.eval(&x));
        if !odometer_step(&mut idx, &mut x, &coords) {
            return Ok(out);
        }
    }
}

/// `count` equally spaced points of `[lo, hi]` with both ends exact (one point if `lo == hi`).
fn axis_points(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    if lo >= hi {
        return vec![lo];
    }
    let last = count - 1;
    (0..count)
        .map(|i| match i {
            0 => lo,
            i if i == last => hi,
            i => {
                let t = i as f64 / last as f64;
                let v = lo * (1.0 - t) + hi * t;
                if v.is_finite() {
                    v.clamp(lo, hi)
                } else {
                    midpoint(lo, hi)
                }
            }
        })
        .collect()
}

/// Projects `x` onto the box.
fn clamp_into(domain: &BoxDomain, x: &mut [f64]) {
    for (xk, &(_, lo, hi)) in x.iter_mut().zip(domain.axes()) {
        *xk = if xk.is_nan() {
            midpoint(lo, hi)
        } else {
            xk.clamp(lo, hi)
        };
    }
}

/// Local minimisation from `(x, v)` inside the box: projected gradient descent with
/// backtracking, then a coordinate pattern search with halving steps.
fn local_descent(
    c: &CompiledPoly,
    domain: &BoxDomain,
    spacing: &[f64],
    mut x: Vec<f64>,
    mut v: f64,
    evaluations: &mut usize,
) -> (f64, Vec<f64>) {
    let n = x.len();
    let budget_end = evaluations.saturating_add(REFINE_EVALS);
    let max_spacing = spacing.iter().copied().fold(0.0, f64::max);
    if n == 0 || max_spacing == 0.0 || !max_spacing.is_finite() {
        return (v, x);
    }
    let mut g = Vec::with_capacity(n);
    let mut trial = x.clone();
    // Projected gradient descent (step in the ∞-norm-normalised direction).
    let mut t = 0.5 * max_spacing;
    let t_min = 1e-15 * (1.0 + max_spacing);
    'descent: for _ in 0..200 {
        c.gradient(&x, &mut g);
        let gi = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if gi == 0.0 || !gi.is_finite() {
            break;
        }
        loop {
            if *evaluations >= budget_end || t < t_min {
                break 'descent;
            }
            for k in 0..n {
                trial[k] = x[k] - t * g[k] / gi;
            }
            clamp_into(domain, &mut trial);
            if trial == x {
                break 'descent; // the gradient points out of the box here
            }
            let vt = c.eval(&trial);
            *evaluations += 1;
            if vt < v {
                x.copy_from_slice(&trial);
                v = vt;
                t *= 2.0;
                break;
            }
            t *= 0.5;
        }
    }
    // Pattern search: catches kinks of the projection and flat gradients.
    let mut steps: Vec<f64> = spacing.iter().map(|s| 0.5 * s).collect();
    let tol = 1e-13 * (1.0 + max_spacing);
    while steps.iter().any(|&s| s > tol) && *evaluations < budget_end {
        let mut improved = false;
        for k in 0..n {
            if steps[k] <= tol {
                continue;
            }
            for dir in [-1.0, 1.0] {
                trial.copy_from_slice(&x);
                trial[k] += dir * steps[k];
                clamp_into(domain, &mut trial);
                if trial[k] == x[k] {
                    continue;
                }
                let vt = c.eval(&trial);
                *evaluations += 1;
                if vt < v {
                    x.copy_from_slice(&trial);
                    v = vt;
                    improved = true;
                    break;
                }
            }
        }
        if !improved {
            for s in steps.iter_mut() {
                *s *= 0.5;
            }
        }
    }
    (v, x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::Var;

    #[test]
    fn grid_includes_corners_and_refines() {
        let (x, y) = (Var::new("sx"), Var::new("sy"));
        let d = BoxDomain::new(vec![(x, -1.0, 1.0), (y, -1.0, 1.0)]).unwrap();
        // x·y: minimum −1 at the corners (1, −1) and (−1, 1), on the grid.
        let r = sample_min(&(Poly::var(x) * Poly::var(y)), &d, 3, false).unwrap();
        assert_eq!(r.min_value, -1.0);
        assert_eq!(r.evaluations, 9);
        assert_eq!(r.argmin.len(), 2);
        assert_eq!(r.argmin[0].1 * r.argmin[1].1, -1.0);
        // (x − 0.3)² + (y + 0.123)²: minimum 0 off the grid, found by refinement.
        let p = (Poly::var(x) - Poly::constant(0.3)).pow(2)
            + (Poly::var(y) + Poly::constant(0.123)).pow(2);
        let coarse = sample_min(&p, &d, 4, false).unwrap();
        let fine = sample_min(&p, &d, 4, true).unwrap();
        assert!(coarse.min_value > 1e-3);
        assert!(fine.min_value < 1e-12, "{fine:?}");
        assert!((fine.argmin[0].1 - 0.3).abs() < 1e-6 && (fine.argmin[1].1 + 0.123).abs() < 1e-6);
        assert!(fine.evaluations > coarse.evaluations);
    }

    #[test]
    fn boundary_minimum_stays_inside() {
        let x = Var::new("sx");
        let d = BoxDomain::new(vec![(x, 0.1, 2.0)]).unwrap();
        // Decreasing on the box: minimum at the right end, which refinement must not leave.
        let p = Poly::constant(5.0) - Poly::var(x).pow(3);
        let r = sample_min(&p, &d, 7, true).unwrap();
        assert_eq!(r.argmin[0].1, 2.0);
        assert_eq!(r.min_value, -3.0);
    }

    #[test]
    fn degenerate_axes_and_errors() {
        let (x, y) = (Var::new("sx"), Var::new("sy"));
        let d = BoxDomain::new(vec![(x, 0.5, 0.5), (y, -1.0, 1.0)]).unwrap();
        let r = sample_min(&(Poly::var(x) + Poly::var(y)), &d, 0, true).unwrap();
        assert_eq!(r.min_value, -0.5);
        assert_eq!(r.argmin[0].1, 0.5);
        assert!(matches!(
            sample_min(&Poly::var(Var::new("sz")), &d, 3, false),
            Err(VerifyError::UnknownVar(_))
        ));
        let big = BoxDomain::cube(&[x, y, Var::new("sz"), Var::new("sw")], 0.0, 1.0).unwrap();
        let all =
            Poly::var(x) * Poly::var(y) * Poly::var(Var::new("sz")) * Poly::var(Var::new("sw"));
        assert!(matches!(
            sample_min(&all, &big, 1000, false),
            Err(VerifyError::GridTooLarge { .. })
        ));
        // Unused axes are not gridded.
        let r = sample_min(&Poly::var(x), &big, 1000, false).unwrap();
        assert_eq!(r.evaluations, 1000);
        assert_eq!(r.argmin[0].1, 0.0);
        assert_eq!(r.argmin[3].1, 0.5);
        let none = BoxDomain::new(vec![]).unwrap();
        let r = sample_min(&Poly::constant(3.0), &none, 5, true).unwrap();
        assert_eq!((r.min_value, r.evaluations), (3.0, 1));
    }
}
