//! Axis-aligned boxes `Π [lo_k, hi_k]` over named variables.

use crate::VerifyError;
use smallgain_poly::Var;

/// An axis-aligned box: one closed interval `[lo, hi]` per variable, in a fixed axis order.
///
/// Bounds are finite with `lo ≤ hi`; a degenerate axis (`lo == hi`) fixes that variable.
/// The box with no axes is the single point of `ℝ⁰` (fine for constant polynomials).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxDomain {
    axes: Vec<(Var, f64, f64)>,
}

/// The midpoint of `[lo, hi]` as a float inside `[lo, hi]` (no overflow for huge ranges).
pub(crate) fn midpoint(lo: f64, hi: f64) -> f64 {
    let m = 0.5 * (lo + hi);
    let m = if m.is_finite() {
        m
    } else {
        0.5 * lo + 0.5 * hi
    };
    m.clamp(lo, hi)
}

impl BoxDomain {
    /// The box with the given `(variable, lo, hi)` axes, validated: every bound finite,
    /// `lo ≤ hi`, and no variable twice.
    pub fn new(axes: Vec<(Var, f64, f64)>) -> Result<BoxDomain, VerifyError> {
        for (i, &(v, lo, hi)) in axes.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() {
                return Err(VerifyError::NonFiniteBound {
                    var: v.name(),
                    lo,
                    hi,
                });
            }
            if lo > hi {
                return Err(VerifyError::EmptyRange {
                    var: v.name(),
                    lo,
                    hi,
                });
            }
            if axes[..i].iter().any(|a| a.0 == v) {
                return Err(VerifyError::DuplicateVar(v.name()));
            }
        }
        Ok(BoxDomain { axes })
    }

    /// The box with axes given by variable name.
    pub fn from_names(axes: &[(&str, f64, f64)]) -> Result<BoxDomain, VerifyError> {
        BoxDomain::new(
            axes.iter()
                .map(|&(n, lo, hi)| (Var::new(n), lo, hi))
                .collect(),
        )
    }

    /// The cube `[lo, hi]^n` over `vars`.
    pub fn cube(vars: &[Var], lo: f64, hi: f64) -> Result<BoxDomain, VerifyError> {
        BoxDomain::new(vars.iter().map(|&v| (v, lo, hi)).collect())
    }

    /// The `(variable, lo, hi)` axes, in order.
    pub fn axes(&self) -> &[(Var, f64, f64)] {
        &self.axes
    }

    /// Number of axes.
    pub fn dim(&self) -> usize {
        self.axes.len()
    }

    /// The variables, in axis order.
    pub fn vars(&self) -> Vec<Var> {
        self.axes.iter().map(|a| a.0).collect()
    }

    /// The axis index of `v`, if the box bounds it.
    pub fn index_of(&self, v: Var) -> Option<usize> {
        self.axes.iter().position(|a| a.0 == v)
    }

    /// `(lo, hi)` of axis `k`, or `None` when there is no such axis.
    pub fn bounds(&self, k: usize) -> Option<(f64, f64)> {
        self.axes.get(k).map(|a| (a.1, a.2))
    }

    /// Width `hi − lo` of axis `k` (0 when there is no such axis; `+∞` if it overflows).
    pub fn width(&self, k: usize) -> f64 {
        self.axes.get(k).map(|a| a.2 - a.1).unwrap_or(0.0)
    }

    /// The widest axis (the first among equals), or `None` for the box with no axes.
    pub fn widest_axis(&self) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for k in 0..self.dim() {
            let w = self.width(k);
            if best.is_none_or(|b| w > b.1) {
                best = Some((k, w));
            }
        }
        best.map(|b| b.0)
    }

    /// Largest width over the axes (0 for the box with no axes).
    pub fn max_width(&self) -> f64 {
        (0..self.dim()).map(|k| self.width(k)).fold(0.0, f64::max)
    }

    /// The midpoint, one coordinate per axis (each inside its interval).
    pub fn midpoint(&self) -> Vec<f64> {
        self.axes.iter().map(|a| midpoint(a.1, a.2)).collect()
    }

    /// Whether `point` (one coordinate per axis) lies in the box.
    pub fn contains(&self, point: &[f64]) -> bool {
        point.len() == self.dim()
            && self
                .axes
                .iter()
                .zip(point)
                .all(|(a, &x)| a.1 <= x && x <= a.2)
    }

    /// The two halves `[lo, m]` and `[m, hi]` of axis `k` at its midpoint `m`, other axes
    /// unchanged. `None` when there is no axis `k` or it cannot be split (no float strictly
    /// between its bounds).
    pub fn bisect(&self, k: usize) -> Option<(BoxDomain, BoxDomain)> {
        let &(v, lo, hi) = self.axes.get(k)?;
        let m = midpoint(lo, hi);
        if !(lo < m && m < hi) {
            return None;
        }
        let mut left = self.clone();
        let mut right = self.clone();
        left.axes[k] = (v, lo, m);
        right.axes[k] = (v, m, hi);
        Some((left, right))
    }

    /// The halves along the widest axis (see [`BoxDomain::bisect`]).
    pub fn bisect_widest(&self) -> Option<(BoxDomain, BoxDomain)> {
        self.bisect(self.widest_axis()?)
    }

    /// The axes as `(name, lo, hi)`.
    pub fn named_bounds(&self) -> Vec<(String, f64, f64)> {
        self.axes.iter().map(|a| (a.0.name(), a.1, a.2)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        assert!(BoxDomain::from_names(&[("dx", 0.0, 1.0), ("dy", -1.0, -1.0)]).is_ok());
        assert!(matches!(
            BoxDomain::from_names(&[("dx", 1.0, 0.0)]),
            Err(VerifyError::EmptyRange { .. })
        ));
        assert!(matches!(
            BoxDomain::from_names(&[("dx", f64::NAN, 0.0)]),
            Err(VerifyError::NonFiniteBound { .. })
        ));
        assert!(matches!(
            BoxDomain::from_names(&[("dx", 0.0, f64::INFINITY)]),
            Err(VerifyError::NonFiniteBound { .. })
        ));
        assert!(matches!(
            BoxDomain::from_names(&[("dx", 0.0, 1.0), ("dx", 0.0, 2.0)]),
            Err(VerifyError::DuplicateVar(_))
        ));
        assert_eq!(BoxDomain::new(vec![]).map(|b| b.dim()), Ok(0));
    }

    #[test]
    fn bisection_and_geometry() {
        let b = BoxDomain::from_names(&[("dx", 0.0, 1.0), ("dy", -2.0, 2.0)]).unwrap();
        assert_eq!(b.widest_axis(), Some(1));
        assert_eq!(b.max_width(), 4.0);
        assert_eq!(b.midpoint(), vec![0.5, 0.0]);
        let (l, r) = b.bisect_widest().unwrap();
        assert_eq!(l.bounds(1), Some((-2.0, 0.0)));
        assert_eq!(r.bounds(1), Some((0.0, 2.0)));
        assert_eq!(l.bounds(0), Some((0.0, 1.0)));
        assert!(b.contains(&[1.0, -2.0]) && !b.contains(&[1.1, 0.0]) && !b.contains(&[0.0]));
        // Degenerate and ulp-wide axes cannot be split.
        let d =
            BoxDomain::from_names(&[("dx", 1.0, 1.0), ("dy", 1.0, 1.0 + f64::EPSILON)]).unwrap();
        assert!(d.bisect(0).is_none() && d.bisect(1).is_none() && d.bisect(7).is_none());
        // Huge ranges do not overflow.
        let h = BoxDomain::from_names(&[("dx", -f64::MAX, f64::MAX)]).unwrap();
        assert_eq!(h.midpoint(), vec![0.0]);
        assert_eq!(h.width(0), f64::INFINITY);
        assert!(h.bisect(0).is_some());
    }
}
