//! Small dense symmetric linear algebra for the second-order bound: a Jacobi eigensolver and
//! Cholesky in floats (heuristics only), and a Cholesky in interval arithmetic that
//! *proves* positive definiteness.

use crate::arith::mul;
use crate::powers::{lower, point};

/// Eigenvalues and eigenvectors of the symmetric `m × m` row-major matrix `a` by cyclic
/// Jacobi rotations. Returns `(values, vectors)` with eigenvector `i` in column `i` of
/// `vectors` (row-major). Accuracy is a float heuristic; nothing rigorous depends on it.
pub(crate) fn sym_eigen(a: &[f64], m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut a = a.to_vec();
    let mut v = vec![0.0; m * m];
    for i in 0..m {
        v[i * m + i] = 1.0;
    }
    for _sweep in 0..60 {
        let off: f64 = (0..m)
            .flat_map(|i| (0..m).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * m + j] * a[i * m + j])
            .sum();
        let diag: f64 = (0..m).map(|i| a[i * m + i] * a[i * m + i]).sum();
        if off <= 1e-30 * diag || off == 0.0 || !off.is_finite() {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = a[p * m + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * m + q] - a[p * m + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let akp = a[k * m + p];
                    let akq = a[k * m + q];
                    a[k * m + p] = c * akp - s * akq;
                    a[k * m + q] = s * akp + c * akq;
                }
                for k in 0..m {
                    let apk = a[p * m + k];
                    let aqk = a[q * m + k];
                    a[p * m + k] = c * apk - s * aqk;
                    a[q * m + k] = s * apk + c * aqk;
                }
                for k in 0..m {
                    let vkp = v[k * m + p];
                    let vkq = v[k * m + q];
                    v[k * m + p] = c * vkp - s * vkq;
                    v[k * m + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..m).map(|i| a[i * m + i]).collect(), v)
}

/// Solves `S z = b` for symmetric positive definite `S` by a float Cholesky factorisation;
/// `None` when a pivot is not positive.
pub(crate) fn cholesky_solve(s: &[f64], m: usize, b: &[f64]) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for j in 0..m {
        let mut d = s[j * m + j];
        for k in 0..j {
            d -= l[j * m + k] * l[j * m + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        let ljj = d.sqrt();
        l[j * m + j] = ljj;
        for i in j + 1..m {
            let mut x = s[i * m + j];
            for k in 0..j {
                x -= l[i * m + k] * l[j * m + k];
            }
            l[i * m + j] = x / ljj;
        }
    }
    let mut y = vec![0.0; m];
    for i in 0..m {
        let mut x = b[i];
        for k in 0..i {
            x -= l[i * m + k] * y[k];
        }
        y[i] = x / l[i * m + i];
    }
    let mut z = vec![0.0; m];
    for i in (0..m).rev() {
        let mut x = y[i];
        for k in i + 1..m {
            x -= l[k * m + i] * z[k];
        }
        z[i] = x / l[i * m + i];
    }
    z.iter().all(|v| v.is_finite()).then_some(z)
}

/// Whether the symmetric float matrix `s` (row-major, `m × m`, only the lower triangle is
/// read) is **proved** positive definite: a Cholesky factorisation in outward-rounded
/// interval arithmetic whose every pivot has a positive lower bound. By inclusion, the exact
/// factorisation's pivots lie in those intervals, so they are all positive.
pub(crate) fn proves_positive_definite(s: &[f64], m: usize) -> bool {
    let mut l = vec![point(0.0); m * m];
    for j in 0..m {
        let mut d = point(s[j * m + j]);
        for k in 0..j {
            d -= l[j * m + k].sqr();
        }
        if d.is_empty() || lower(d) <= 0.0 || !d.sup().is_finite() {
            return false;
        }
        let ljj = d.sqrt();
        l[j * m + j] = ljj;
        for i in j + 1..m {
            let mut x = point(s[i * m + j]);
            for k in 0..j {
                x -= mul(l[i * m + k], l[j * m + k]);
            }
            l[i * m + j] = x / ljj;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_small_matrices() {
        let a = [2.0, 1.0, 1.0, 2.0];
        let (mut vals, v) = sym_eigen(&a, 2);
        vals.sort_by(f64::total_cmp);
        assert!((vals[0] - 1.0).abs() < 1e-12 && (vals[1] - 3.0).abs() < 1e-12);
        // Columns are orthonormal.
        let dot = v[0] * v[1] + v[2] * v[3];
        assert!(dot.abs() < 1e-12);
        let a3 = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, -1.0];
        let (vals, v) = sym_eigen(&a3, 3);
        for i in 0..3 {
            // A v_i = λ_i v_i.
            for r in 0..3 {
                let av: f64 = (0..3).map(|c| a3[r * 3 + c] * v[c * 3 + i]).sum();
                assert!((av - vals[i] * v[r * 3 + i]).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn cholesky_and_certificate() {
        let s = [4.0, 2.0, 2.0, 3.0];
        let z = cholesky_solve(&s, 2, &[2.0, 1.0]).unwrap();
        assert!((4.0 * z[0] + 2.0 * z[1] - 2.0).abs() < 1e-12);
        assert!((2.0 * z[0] + 3.0 * z[1] - 1.0).abs() < 1e-12);
        assert!(proves_positive_definite(&s, 2));
        assert!(!proves_positive_definite(&[1.0, 1.0, 1.0, 1.0], 2));
        assert!(!proves_positive_definite(&[1.0, 2.0, 2.0, 1.0], 2));
        assert!(cholesky_solve(&[1.0, 2.0, 2.0, 1.0], 2, &[1.0, 1.0]).is_none());
        assert!(proves_positive_definite(&[], 0));
    }
}
