//! A check of the solver's answer that does not trust the solver: rebuild every Gram matrix,
//! compute its smallest eigenvalue at f64 (nalgebra), and the residual of every coefficient
//! identity `p ≡ bᵀQb`; plus the violation of every scalar constraint.

use crate::bridge::gram_polynomial;
use crate::program::{Sense, SosProgram, VarKind};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;

/// The post-check of one SOS constraint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SosCheck {
    /// Constraint name.
    pub name: String,
    /// Side of its Gram matrix (0 when the basis was empty).
    pub gram_size: usize,
    /// Smallest eigenvalue of the rebuilt Gram matrix (`+∞` for an empty basis).
    pub min_eigenvalue: f64,
    /// Largest |coefficient| of `p − bᵀQb` at the returned point.
    pub residual: f64,
    /// Largest |coefficient| of `p − bᵀQ₊b`, where `Q₊` is `Q` with its negative eigenvalues
    /// clipped to zero (an exactly PSD matrix up to f64 rounding of the eigendecomposition):
    /// `p − r` is SOS for a remainder `r` this small.
    pub projected_residual: f64,
    /// Largest |coefficient| of `p` (the scale the residuals are judged against).
    pub scale: f64,
}

/// Tolerances for the post-check. Interior-point optima of SOS programs sit on the boundary of
/// the PSD cone, so Gram matrices come back with eigenvalues of order −1e-9…−1e-8; what decides
/// is whether clipping them leaves a small remainder. Residuals are relative to
/// `max(1, max |coefficient of p|)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Smallest eigenvalue allowed, relative to `max(1, max |Q_ij|)` (≥ −eig·scale).
    pub eig: f64,
    /// Largest relative coefficient residual (raw and after PSD projection) and largest
    /// scalar-constraint violation allowed.
    pub residual: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            eig: 1e-6,
            residual: 1e-7,
        }
    }
}

/// The post-check of a whole solution.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PostCheck {
    /// One entry per SOS constraint.
    pub sos: Vec<SosCheck>,
    /// Smallest eigenvalue over the Gram blocks of SOS *decision* polynomials (multipliers,
    /// variables created with `new_sos`) that belong to no constraint (`+∞` if none).
    pub multiplier_min_eigenvalue: f64,
    /// Largest violation of a scalar equality, inequality or sign constraint.
    pub linear_violation: f64,
}

impl PostCheck {
    /// Runs the check for decision values `x`.
    pub fn run(prog: &SosProgram, x: &[f64]) -> PostCheck {
        let grams = &prog.grams;
        // Per block: (min eigenvalue relative to max(1, max|Q_ij|), clipped-PSD polynomial).
        let eig: Vec<(f64, Poly)> = grams
            .iter()
            .map(|g| {
                let k = g.size();
                let q = DMatrix::from_fn(k, k, |i, j| x[g.entry(i, j).0]);
                let qscale = q.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
                let (min_eig, q_plus) = psd_projection(q);
                let mut s = Poly::zero();
                for j in 0..k {
                    for i in 0..k {
                        let m = g.basis[i].mul(&g.basis[j]);
                        s.add_term(m, &q_plus[(i, j)], 1.0);
                    }
                }
                (min_eig / qscale, s)
            })
            .collect();
        let mut owned = vec![false; grams.len()];
        let sos = prog
            .sos
            .iter()
            .map(|c| {
                let pv = c.poly.value(x);
                let scale = pv.max_abs_coeff().max(1.0);
                let (gram_size, min_eig, residual, projected_residual) = match c.gram {
                    Some(b) => {
                        owned[b] = true;
                        let s = gram_polynomial(&grams[b]).value(x);
                        (
                            grams[b].size(),
                            eig[b].0,
                            (&pv - &s).max_abs_coeff() / scale,
                            (&pv - &eig[b].1).max_abs_coeff() / scale,
                        )
                    }
                    None => {
                        let r = pv.max_abs_coeff() / scale;
                        (0, f64::INFINITY, r, r)
                    }
                };
                SosCheck {
                    name: c.name.clone(),
                    gram_size,
                    min_eigenvalue: min_eig,
                    residual,
                    projected_residual,
                    scale,
                }
            })
            .collect();
        let multiplier_min_eigenvalue = eig
            .iter()
            .zip(&owned)
            .filter(|(_, o)| !**o)
            .map(|(e, _)| e.0)
            .fold(f64::INFINITY, f64::min);
        let mut viol: f64 = 0.0;
        for lc in &prog.linear {
            let v = lc.expr.value(x);
            viol = viol.max(match lc.sense {
                Sense::Eq => v.abs(),
                Sense::Ge => (-v).max(0.0),
            });
        }
        for (j, k) in prog.kinds.iter().enumerate() {
            if *k == VarKind::NonNeg {
                viol = viol.max((-x[j]).max(0.0));
            }
        }
        PostCheck {
            sos,
            multiplier_min_eigenvalue,
            linear_violation: viol,
        }
    }

    /// The first reason the check fails, if any.
    pub fn failure(&self, tol: &Tolerances) -> Option<String> {
        for c in &self.sos {
            if c.min_eigenvalue < -tol.eig {
                return Some(format!(
                    "{}: Gram matrix has relative eigenvalue {:.3e} < −{:.0e}",
                    c.name, c.min_eigenvalue, tol.eig
                ));
            }
            if c.residual > tol.residual || c.projected_residual > tol.residual {
                return Some(format!(
                    "{}: relative coefficient residual {:.3e} (after PSD projection {:.3e}) > {:.0e}",
                    c.name, c.residual, c.projected_residual, tol.residual
                ));
            }
        }
        if self.multiplier_min_eigenvalue < -tol.eig {
            return Some(format!(
                "a multiplier's Gram matrix has eigenvalue {:.3e}",
                self.multiplier_min_eigenvalue
            ));
        }
        if self.linear_violation > tol.residual {
            return Some(format!(
                "a scalar constraint is violated by {:.3e}",
                self.linear_violation
            ));
        }
        None
    }

    /// Whether every quantity is within tolerance.
    pub fn passes(&self, tol: &Tolerances) -> bool {
        self.failure(tol).is_none()
    }
}

/// Smallest eigenvalue of a symmetric matrix (`+∞` for an empty one) and the matrix with its
/// negative eigenvalues clipped to zero.
pub fn psd_projection(q: DMatrix<f64>) -> (f64, DMatrix<f64>) {
    if q.nrows() == 0 {
        return (f64::INFINITY, q);
    }
    let e = q.symmetric_eigen();
    let min = e.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let clipped = e.eigenvalues.map(|l| l.max(0.0));
    let q_plus = &e.eigenvectors * DMatrix::from_diagonal(&clipped) * e.eigenvectors.transpose();
    (min, q_plus)
}
