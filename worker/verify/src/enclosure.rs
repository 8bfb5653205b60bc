//! Rigorous range enclosures of a compiled polynomial over a box.
//!
//! Three forms, each containing the exact range `{p(x) : x ∈ X}` (all arithmetic is inari's
//! outward-rounded interval arithmetic; `f64` coefficients are exact points):
//!
//! - **natural**: every term `c · Π X_k^{e_k}` with tight powers (even powers of intervals
//!   containing 0 start at 0);
//! - **mean value** (centred): `p(c) + Σ_k ∂p/∂x_k(X) · (X_k − c_k)` with `c` the midpoint,
//!   `p(c)` evaluated over the point box and the gradient over `X`;
//! - **second order** (for lower and upper bounds only, see [`crate::quadratic`]): `p(c) +
//!   ∇p(c)·δ + ½ δᵀ H(X) δ` minimised with a certified convex underestimator.
//!
//! [`enclose`] intersects the first two; [`enclose_second_order`] intersects all three.
//! Natural evaluation wins on wide boxes, the centred forms on narrow ones (their
//! overestimation shrinks like `h²` and `h³` against the natural form's `h`).

use crate::arith::mul;
use crate::compiled::tri_index;
use crate::domain::midpoint;
use crate::powers::{hull, lower, point, upper, PowTable};
use crate::quadratic::second_order_lower_bound;
use crate::{BoxDomain, CompiledPoly};
use inari::Interval;

/// Rigorous enclosure of `{p(x) : x ∈ b}`: natural interval evaluation intersected with the
/// mean-value form.
///
/// `b` may list its axes in any order and may have axes `p` does not use; when it lacks one
/// of `p`'s axes the result is the whole line (sound, if useless).
pub fn enclose(p: &CompiledPoly, b: &BoxDomain) -> Interval {
    let Some(x) = box_intervals(p, b) else {
        return Interval::ENTIRE;
    };
    let mut ev = Evaluator::new(p);
    let f = ev.first_order(&x);
    f.enclosure()
}

/// Like [`enclose`], additionally intersected with the second-order bounds from below and
/// from above: tighter on narrow boxes, about twice the cost.
pub fn enclose_second_order(p: &CompiledPoly, b: &BoxDomain) -> Interval {
    let Some(x) = box_intervals(p, b) else {
        return Interval::ENTIRE;
    };
    let mut ev = Evaluator::new(p);
    let f = ev.first_order(&x);
    let enc = f.enclosure();
    let lo = ev.second_order_lower(f.at_center, false);
    let hi = -ev.second_order_lower(f.at_center, true);
    let lo = lo.max(lower(enc));
    let hi = hi.min(upper(enc));
    if lo <= hi {
        hull(lo, hi)
    } else {
        enc
    }
}

/// The intervals of `b` in `p`'s axis order, or `None` when `b` lacks one of `p`'s axes.
fn box_intervals(p: &CompiledPoly, b: &BoxDomain) -> Option<Vec<Interval>> {
    p.axes()
        .iter()
        .map(|&v| {
            let k = b.index_of(v)?;
            let (lo, hi) = b.bounds(k)?;
            Some(hull(lo, hi))
        })
        .collect()
}

/// First-order results for one box.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FirstOrder {
    /// Natural interval evaluation over the box.
    pub natural: Interval,
    /// Mean-value form over the box.
    pub mean_value: Interval,
    /// Rigorous enclosure of `p` at the box's centre.
    pub at_center: Interval,
}

impl FirstOrder {
    /// Rigorous lower bound: the better of the two forms.
    pub(crate) fn lower_bound(&self) -> f64 {
        lower(self.natural).max(lower(self.mean_value))
    }

    /// The intersection of the two forms (the natural form should the intersection be empty,
    /// which exact arithmetic rules out).
    pub(crate) fn enclosure(&self) -> Interval {
        let i = self.natural.intersection(self.mean_value);
        if i.is_empty() {
            self.natural
        } else {
            i
        }
    }
}

/// Scratch space to evaluate one compiled polynomial over many boxes without allocating.
#[derive(Debug, Clone)]
pub(crate) struct Evaluator<'a> {
    p: &'a CompiledPoly,
    tx: PowTable,
    tc: PowTable,
    /// Monomial enclosures over the box and at its centre.
    mx: Vec<Interval>,
    mc: Vec<Interval>,
    /// Whether `mx` holds the Hessian-only monomials of the current box too.
    mx_complete: bool,
    center: Vec<f64>,
    center_iv: Vec<Interval>,
    delta: Vec<Interval>,
    grad_box: Vec<Interval>,
    grad_center: Vec<Interval>,
    hess_box: Vec<Interval>,
}

impl<'a> Evaluator<'a> {
    /// Scratch space for `p`.
    pub(crate) fn new(p: &'a CompiledPoly) -> Evaluator<'a> {
        let n = p.dim();
        Evaluator {
            p,
            tx: p.pow_table(),
            tc: p.pow_table(),
            mx: vec![point(0.0); p.dag().len()],
            mc: vec![point(0.0); p.dag().len()],
            mx_complete: false,
            center: vec![0.0; n],
            center_iv: vec![point(0.0); n],
            delta: vec![point(0.0); n],
            grad_box: vec![point(0.0); n],
            grad_center: vec![point(0.0); n],
            hess_box: vec![point(0.0); n * (n + 1) / 2],
        }
    }

    /// Natural and mean-value enclosures over the box `x` (one finite interval per axis, in
    /// the compiled axis order), and the centre value. Afterwards [`Evaluator::center`] and
    /// [`Evaluator::grad_box`] describe this box.
    pub(crate) fn first_order(&mut self, x: &[Interval]) -> FirstOrder {
        let p = self.p;
        if x.len() != p.dim() {
            return FirstOrder {
                natural: Interval::ENTIRE,
                mean_value: Interval::ENTIRE,
                at_center: Interval::ENTIRE,
            };
        }
        for (k, &xk) in x.iter().enumerate() {
            let c = if xk.is_empty() {
                f64::NAN
            } else {
                midpoint(xk.inf(), xk.sup())
            };
            self.center[k] = c;
            self.center_iv[k] = point(c);
            self.delta[k] = xk - point(c);
        }
        self.tx.fill(x);
        self.tc.fill(&self.center_iv);
        let dag = p.dag();
        dag.fill(&self.tx, &mut self.mx, 0, dag.first_tier());
        dag.fill(&self.tc, &mut self.mc, 0, dag.first_tier());
        self.mx_complete = false;
        let natural = p.terms().eval_interval(&self.mx);
        let at_center = p.terms().eval_interval(&self.mc);
        let mut mean_value = at_center;
        for k in 0..p.dim() {
            let g = p.grad(k);
            self.grad_box[k] = if g.is_empty() {
                point(0.0)
            } else {
                g.eval_interval(&self.mx)
            };
            if !g.is_empty() {
                mean_value += mul(self.grad_box[k], self.delta[k]);
            }
        }
        FirstOrder {
            natural,
            mean_value,
            at_center,
        }
    }

    /// Rigorous lower bound of `p` (of `−p` when `negate`) over the box of the last
    /// [`Evaluator::first_order`] call, by the second-order form; `at_center` is that call's
    /// centre value. `−∞` when it finds none.
    pub(crate) fn second_order_lower(&mut self, at_center: Interval, negate: bool) -> f64 {
        let p = self.p;
        let n = p.dim();
        if !self.mx_complete {
            let dag = p.dag();
            dag.fill(&self.tx, &mut self.mx, dag.first_tier(), dag.len());
            self.mx_complete = true;
        }
        for k in 0..n {
            let g = p.grad(k);
            self.grad_center[k] = if g.is_empty() {
                point(0.0)
            } else {
                g.eval_interval(&self.mc)
            };
            for j in k..n {
                let h = p.hess(k, j);
                self.hess_box[tri_index(n, k, j)] = if h.is_empty() {
                    point(0.0)
                } else {
                    h.eval_interval(&self.mx)
                };
            }
        }
        second_order_lower_bound(
            at_center,
            &self.grad_center,
            &self.hess_box,
            &self.delta,
            negate,
        )
    }

    /// The centre of the last box.
    pub(crate) fn center(&self) -> &[f64] {
        &self.center
    }

    /// The gradient enclosure over the last box.
    pub(crate) fn grad_box(&self) -> &[Interval] {
        &self.grad_box
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::{Poly, Var};

    fn x() -> Var {
        Var::new("ex")
    }
    fn y() -> Var {
        Var::new("ey")
    }

    #[test]
    fn square_is_tight() {
        // x² − 2x + 1 = (x − 1)² on [0, 2]: natural gives [-3, 5], mean value [-2, 2].
        let p = Poly::var(x()).pow(2) - Poly::var(x()).scale(2.0) + Poly::constant(1.0);
        let c = CompiledPoly::new(&p, &[x()]).unwrap();
        let b = BoxDomain::new(vec![(x(), 0.0, 2.0)]).unwrap();
        let e = enclose(&c, &b);
        assert_eq!(e, hull(-2.0, 2.0));
        // The second-order form finds the exact minimum 0.
        let e2 = enclose_second_order(&c, &b);
        assert!(
            e2.inf() >= -1e-12 && e2.inf() <= 0.0 && e2.sup() >= 1.0,
            "{e2:?}"
        );
        let bn = BoxDomain::new(vec![(x(), 0.9, 1.2)]).unwrap();
        let e = enclose(&c, &bn);
        assert!(e.contains(0.0) && e.contains(0.04) && e.contains(0.01) && e.wid() < 0.2);
    }

    #[test]
    fn axis_order_and_missing_axes() {
        let p = Poly::var(x()) - Poly::var(y()).scale(3.0);
        let c = CompiledPoly::new(&p, &[x(), y()]).unwrap();
        let b = BoxDomain::new(vec![
            (Var::new("eother"), 0.0, 9.0),
            (y(), 1.0, 2.0),
            (x(), 0.0, 1.0),
        ])
        .unwrap();
        assert_eq!(enclose(&c, &b), hull(-6.0, -2.0));
        let missing = BoxDomain::new(vec![(x(), 0.0, 1.0)]).unwrap();
        assert_eq!(enclose(&c, &missing), Interval::ENTIRE);
        assert_eq!(enclose_second_order(&c, &missing), Interval::ENTIRE);
    }

    #[test]
    fn degenerate_boxes_give_points() {
        let p = (Poly::var(x()) * Poly::var(y())).scale(0.1) + Poly::constant(1.0 / 3.0);
        let c = CompiledPoly::new(&p, &[x(), y()]).unwrap();
        let b = BoxDomain::new(vec![(x(), 0.3, 0.3), (y(), -7.0, -7.0)]).unwrap();
        let e = enclose(&c, &b);
        assert!(e.contains(c.eval(&[0.3, -7.0])) && e.wid() < 1e-14);
        let e2 = enclose_second_order(&c, &b);
        assert!(e2.contains(c.eval(&[0.3, -7.0])));
    }
}
