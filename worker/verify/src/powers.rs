//! Rigorous, tight interval powers `X^e`, tabulated per axis for one box.
//!
//! inari is built without its `gmp` feature here, so it has no `pown`; powers come from
//! outward-rounded products of point intervals. For even `e` the enclosure is
//! `[mig(X)^e, mag(X)^e]` (so `[-1, 1]^2 = [0, 1]`, not `[-1, 1]`), for odd `e` the images of
//! the endpoints: the exact range, up to the outward rounding of the endpoint powers.

use crate::arith::mul;
use inari::Interval;

/// `[lo, hi]`, or the whole line when the bounds do not form an interval (never narrower
/// than the truth, so always sound).
pub(crate) fn hull(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// `[v, v]`, or the whole line when `v` is not finite.
pub(crate) fn point(v: f64) -> Interval {
    hull(v, v)
}

/// The lower end of `x` as a lower bound of its members: `−∞` for the empty interval (whose
/// `inf()` is `+∞`, which must never be mistaken for a proof).
pub(crate) fn lower(x: Interval) -> f64 {
    if x.is_empty() {
        f64::NEG_INFINITY
    } else {
        x.inf()
    }
}

/// The upper end of `x` as an upper bound of its members: `+∞` for the empty interval.
pub(crate) fn upper(x: Interval) -> f64 {
    if x.is_empty() {
        f64::INFINITY
    } else {
        x.sup()
    }
}

/// Powers `X_k^e` for `0 ≤ e ≤ max_exp[k]` of every axis of one box, stored flat.
#[derive(Debug, Clone, Default)]
pub(crate) struct PowTable {
    offsets: Vec<usize>,
    data: Vec<Interval>,
}

impl PowTable {
    /// An empty table laid out for the given maximal exponents.
    pub(crate) fn new(max_exp: &[u32]) -> PowTable {
        let mut offsets = Vec::with_capacity(max_exp.len());
        let mut total = 0;
        for &e in max_exp {
            offsets.push(total);
            total += e as usize + 1;
        }
        PowTable {
            offsets,
            data: vec![Interval::ENTIRE; total],
        }
    }

    /// Rigorous enclosure of `X_k^e` (after [`PowTable::fill`]).
    #[inline]
    pub(crate) fn get(&self, k: usize, e: u32) -> Interval {
        self.data[self.offsets[k] + e as usize]
    }

    /// Fills the table for the box `x` (one interval per axis; `x.len()` must equal the number
    /// of axes the table was laid out for).
    pub(crate) fn fill(&mut self, x: &[Interval]) {
        for (k, &xk) in x.iter().enumerate() {
            let start = self.offsets[k];
            let end = self.offsets.get(k + 1).copied().unwrap_or(self.data.len());
            fill_axis(xk, &mut self.data[start..end]);
        }
    }
}

/// `out[e]` = enclosure of `{t^e : t ∈ x}` for `e < out.len()`.
fn fill_axis(x: Interval, out: &mut [Interval]) {
    if out.is_empty() {
        return;
    }
    out[0] = point(1.0);
    if out.len() == 1 {
        return;
    }
    if x.is_empty() || !x.inf().is_finite() || !x.sup().is_finite() {
        for o in out.iter_mut().skip(1) {
            *o = if x.is_empty() { x } else { Interval::ENTIRE };
        }
        return;
    }
    let (a, b) = (x.inf(), x.sup());
    let (pa, pb) = (point(a), point(b));
    // Rigorous enclosures of a^e and b^e by repeated outward-rounded products.
    let (mut ae, mut be) = (point(1.0), point(1.0));
    for (e, o) in out.iter_mut().enumerate().skip(1) {
        ae = mul(ae, pa);
        be = mul(be, pb);
        *o = if e % 2 == 1 {
            // Odd powers are increasing.
            hull(lower(ae), upper(be))
        } else if a >= 0.0 {
            hull(lower(ae).max(0.0), upper(be))
        } else if b <= 0.0 {
            hull(lower(be).max(0.0), upper(ae))
        } else {
            hull(0.0, upper(ae).max(upper(be)))
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(x: Interval, n: u32) -> PowTable {
        let mut t = PowTable::new(&[n]);
        t.fill(&[x]);
        t
    }

    #[test]
    fn even_powers_are_tight() {
        let t = table(hull(-1.0, 1.0), 4);
        assert_eq!(t.get(0, 0), hull(1.0, 1.0));
        assert_eq!(t.get(0, 1), hull(-1.0, 1.0));
        assert_eq!(t.get(0, 2), hull(0.0, 1.0));
        assert_eq!(t.get(0, 3), hull(-1.0, 1.0));
        assert_eq!(t.get(0, 4), hull(0.0, 1.0));
        let t = table(hull(-3.0, -2.0), 3);
        assert_eq!(t.get(0, 2), hull(4.0, 9.0));
        assert_eq!(t.get(0, 3), hull(-27.0, -8.0));
        let t = table(hull(-2.0, 1.0), 3);
        assert_eq!(t.get(0, 2), hull(0.0, 4.0));
        assert_eq!(t.get(0, 3), hull(-8.0, 1.0));
    }

    #[test]
    fn powers_enclose_points() {
        let mut x = -3.0;
        while x <= 3.0 {
            let t = table(point(x), 9);
            for e in 0..=9 {
                assert!(t.get(0, e).contains(x.powi(e as i32)), "{x}^{e}");
            }
            x += 0.173;
        }
        let t = table(hull(1e200, 1e201), 2);
        assert_eq!(t.get(0, 2).sup(), f64::INFINITY);
        assert!(t.get(0, 2).inf() > 0.0);
    }

    #[test]
    fn empty_is_never_a_bound() {
        assert_eq!(lower(Interval::EMPTY), f64::NEG_INFINITY);
        assert_eq!(upper(Interval::EMPTY), f64::INFINITY);
        assert_eq!(point(f64::NAN), Interval::ENTIRE);
    }
}
