//! The Bernstein back-end of the driver: a polynomial on a box in its tensor Bernstein basis,
//! the range enclosed by the smallest and largest coefficient, boxes split by de Casteljau's
//! algorithm.
//!
//! On the unit box `[0, 1]^n`, a polynomial of degree `d_k` in `t_k` is
//! `Σ_I b_I Π_k C(d_k, i_k) t_k^{i_k} (1 − t_k)^{d_k − i_k}`, a convex combination of its
//! coefficients `b_I`: so `min_I b_I ≤ p ≤ max_I b_I` on the box, with equality at the vertices
//! (`b_I` at a vertex index is `p` there). The enclosure converges quadratically in the width,
//! and — unlike interval evaluation of the monomial form — its overestimation does not grow with
//! the size of high-degree coefficients: it is what makes degree 8–24 conditions on narrow
//! boxes provable in tens of boxes.
//!
//! The search runs in the unit coordinates `t`, with `x_k = lo_k + (hi_k − lo_k) t_k`. The
//! root's coefficients come from the monomial coefficients by an interval Taylor shift,
//! scaling and the conversion `b_i = Σ_{j ≤ i} C(i, j)/C(d, j) a_j`; a child's from its
//! parent's by de Casteljau at `t = ½` (exact halvings, outward-rounded sums), so every
//! coefficient is a rigorous enclosure of the exact one for the polynomial as given (its `f64`
//! coefficients taken as exact numbers). Unit boxes are dyadic, so their halves are exact.
//!
//! Counterexamples are checked at real points: the centre of the box and its lowest vertex,
//! mapped to `x` in floats and evaluated rigorously by [`CompiledPoly::eval_rigorous`].

use super::driver::{self, BoxEvaluator, DriverOptions, Enclosure, Outcome, Probe};
use crate::powers::{hull, lower, point, upper};
use crate::{BoxDomain, CompiledPoly};
use inari::Interval;
use smallgain_poly::Poly;
use std::cell::RefCell;
use std::collections::HashMap;
use std::time::Duration;

/// Largest tensor (number of Bernstein coefficients) the back-end takes on.
pub(crate) const MAX_COEFFS: usize = 60_000;

/// Unit boxes narrower than this along the axis to split are stuck.
const MIN_WIDTH: f64 = 1.0 / (1u64 << 46) as f64;

/// Bernstein coefficients of one box, as a dense tensor (last axis fastest).
#[derive(Clone, Debug)]
struct Tensor {
    c: Vec<Interval>,
}

/// The shape shared by every tensor of one polynomial.
#[derive(Clone, Debug)]
struct Shape {
    deg: Vec<usize>,
    stride: Vec<usize>,
    len: usize,
}

impl Shape {
    fn new(deg: Vec<usize>) -> Shape {
        let n = deg.len();
        let mut stride = vec![1; n];
        for k in (0..n.saturating_sub(1)).rev() {
            stride[k] = stride[k + 1] * (deg[k + 1] + 1);
        }
        let len = deg.iter().map(|d| d + 1).product();
        Shape { deg, stride, len }
    }

    /// The first index of every fiber along `axis`.
    fn fibers(&self, axis: usize) -> impl Iterator<Item = usize> + '_ {
        let (s, l) = (self.stride[axis], self.deg[axis] + 1);
        (0..self.len).filter(move |i| (i / s) % l == 0)
    }
}

/// `C(i, j)/C(d, j)` for `j ≤ i ≤ d`, as enclosures.
fn conversion(d: usize) -> Vec<Vec<Interval>> {
    let mut binom = vec![vec![1.0f64]];
    for i in 1..=d {
        let prev = &binom[i - 1];
        let mut row = vec![1.0];
        for j in 1..i {
            row.push(prev[j - 1] + prev[j]);
        }
        row.push(1.0);
        binom.push(row);
    }
    (0..=d)
        .map(|i| {
            (0..=i)
                .map(|j| point(binom[i][j]) / point(binom[d][j]))
                .collect()
        })
        .collect()
}

/// The polynomial's Bernstein coefficients on the whole domain.
fn root_tensor(p: &Poly, domain: &BoxDomain, shape: &Shape) -> Option<Tensor> {
    let vars = domain.vars();
    let mut c = vec![point(0.0); shape.len];
    for (m, &coef) in p.terms() {
        let mut idx = 0;
        for &(v, e) in m.pairs() {
            let k = vars.iter().position(|a| *a == v)?;
            idx += e as usize * shape.stride[k];
        }
        c[idx] += point(coef);
    }
    for (k, &(_, lo, hi)) in domain.axes().iter().enumerate() {
        let d = shape.deg[k];
        if d == 0 {
            continue;
        }
        let (a, w) = (point(lo), point(hi) - point(lo));
        let conv = conversion(d);
        let s = shape.stride[k];
        let starts: Vec<usize> = shape.fibers(k).collect();
        let mut f = vec![point(0.0); d + 1];
        for base in starts {
            for (i, fi) in f.iter_mut().enumerate() {
                *fi = c[base + i * s];
            }
            // Taylor shift q(x + a), then scale t^j by w^j, then the basis change.
            for i in 0..d {
                for j in (i..d).rev() {
                    f[j] = f[j] + a * f[j + 1];
                }
            }
            let mut wp = point(1.0);
            for fj in f.iter_mut() {
                *fj *= wp;
                wp *= w;
            }
            for (i, row) in conv.iter().enumerate() {
                c[base + i * s] = row
                    .iter()
                    .zip(&f)
                    .fold(point(0.0), |acc, (r, fj)| acc + *r * *fj);
            }
        }
    }
    Some(Tensor { c })
}

/// The two halves of `t` at `t_axis = ½` (de Casteljau).
fn halves(t: &Tensor, shape: &Shape, axis: usize) -> [Tensor; 2] {
    let (d, s) = (shape.deg[axis], shape.stride[axis]);
    let mut left = t.clone();
    let mut right = t.clone();
    let half = point(0.5);
    let mut f = vec![point(0.0); d + 1];
    for base in shape.fibers(axis) {
        for (i, fi) in f.iter_mut().enumerate() {
            *fi = t.c[base + i * s];
        }
        left.c[base] = f[0];
        right.c[base + d * s] = f[d];
        for r in 1..=d {
            for i in 0..=d - r {
                f[i] = (f[i] + f[i + 1]) * half;
            }
            left.c[base + r * s] = f[0];
            right.c[base + (d - r) * s] = f[d - r];
        }
    }
    [left, right]
}

fn key(x: &[Interval]) -> Vec<u64> {
    x.iter()
        .flat_map(|i| [i.inf().to_bits(), i.sup().to_bits()])
        .collect()
}

/// The back-end: the shape, the compiled polynomial for point checks, and the coefficients of
/// the boxes in the search (keyed by their unit box).
struct BernsteinEvaluator<'a> {
    shape: Shape,
    compiled: &'a CompiledPoly,
    axes: Vec<(f64, f64)>,
    live: RefCell<HashMap<Vec<u64>, Tensor>>,
    root: Option<Tensor>,
}

/// A refuting point in user coordinates, with `p`'s float value there.
#[derive(Debug)]
pub(crate) struct BernsteinCounterexample {
    pub point: Vec<f64>,
    pub value: f64,
}

impl BernsteinEvaluator<'_> {
    fn to_user(&self, t: &[f64]) -> Vec<f64> {
        self.axes
            .iter()
            .zip(t)
            .map(|(&(lo, hi), &tk)| (lo + (hi - lo) * tk).clamp(lo, hi))
            .collect()
    }

    fn check_point(&self, t: &[f64], margin: f64) -> Option<BernsteinCounterexample> {
        let x = self.to_user(t);
        let v = self.compiled.eval_rigorous(&x);
        if upper(v) >= margin {
            return None;
        }
        let f = self.compiled.eval(&x);
        let value = if v.contains(f) { f } else { v.mid() };
        Some(BernsteinCounterexample { point: x, value })
    }

    /// The axis of largest coefficient variation that can still be split.
    fn split_axis(&self, t: &Tensor, x: &[Interval]) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (k, xk) in x.iter().enumerate() {
            let (d, s) = (self.shape.deg[k], self.shape.stride[k]);
            if d == 0 || xk.wid() < MIN_WIDTH {
                continue;
            }
            let mut var = 0.0f64;
            for base in self.shape.fibers(k) {
                for i in 0..d {
                    let diff = (t.c[base + (i + 1) * s].mid() - t.c[base + i * s].mid()).abs();
                    var = var.max(diff);
                }
            }
            let var = if var.is_nan() { f64::INFINITY } else { var };
            if best.is_none_or(|(_, b)| var > b) {
                best = Some((k, var));
            }
        }
        best.filter(|b| b.1 > 0.0).map(|b| b.0)
    }
}

impl BoxEvaluator for BernsteinEvaluator<'_> {
    type Counterexample = BernsteinCounterexample;

    fn enclose(&mut self, x: &mut [Interval], _margin: f64) -> Enclosure {
        let k = key(x);
        let t = match self.root.take() {
            Some(t) => t,
            None => match self.live.get_mut().remove(&k) {
                Some(t) => t,
                None => {
                    return Enclosure {
                        lower: f64::NEG_INFINITY,
                        axis: None,
                    }
                }
            },
        };
        let lb = t.c.iter().map(|&c| lower(c)).fold(f64::INFINITY, f64::min);
        let axis = self.split_axis(&t, x);
        if lb < _margin {
            self.live.get_mut().insert(k, t);
        }
        Enclosure { lower: lb, axis }
    }

    fn probe_centre(&mut self, x: &[Interval], margin: f64) -> Option<BernsteinCounterexample> {
        let centre: Vec<f64> = x.iter().map(|i| i.mid()).collect();
        if let Some(c) = self.check_point(&centre, margin) {
            return Some(c);
        }
        // The vertex with the lowest coefficient (its coefficient is the value there).
        let live = self.live.borrow();
        let t = live.get(&key(x))?;
        let (imin, _) =
            t.c.iter()
                .enumerate()
                .min_by(|a, b| lower(*a.1).total_cmp(&lower(*b.1)))?;
        let mut vertex = Vec::with_capacity(x.len());
        for (k, xk) in x.iter().enumerate() {
            let i = (imin / self.shape.stride[k]) % (self.shape.deg[k] + 1);
            if i == 0 {
                vertex.push(xk.inf());
            } else if i == self.shape.deg[k] {
                vertex.push(xk.sup());
            } else {
                return None;
            }
        }
        self.check_point(&vertex, margin)
    }

    fn bisect(&self, x: &[Interval], axis: usize) -> Option<[Vec<Interval>; 2]> {
        let (lo, hi) = (x.get(axis)?.inf(), x[axis].sup());
        let m = 0.5 * (lo + hi);
        if !(lo < m && m < hi) {
            return None;
        }
        let mut live = self.live.borrow_mut();
        let t = live.remove(&key(x))?;
        let [tl, tr] = halves(&t, &self.shape, axis);
        let mut left = x.to_vec();
        let mut right = x.to_vec();
        left[axis] = hull(lo, m);
        right[axis] = hull(m, hi);
        live.insert(key(&left), tl);
        live.insert(key(&right), tr);
        Some([left, right])
    }
}

/// Budgets of one Bernstein search.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BernsteinBudget {
    pub max_boxes: usize,
    pub time_limit: Option<Duration>,
}

/// Branch and bound in the Bernstein basis for `p ≥ margin` on `domain`; `None` when the
/// tensor would exceed [`MAX_COEFFS`] (or a variable is not an axis: the caller has compiled
/// `p` against `domain` already, which rules that out). Undecided boxes are reported in user
/// coordinates.
pub(crate) fn run(
    p: &Poly,
    compiled: &CompiledPoly,
    domain: &BoxDomain,
    margin: f64,
    budget: BernsteinBudget,
) -> Option<Outcome<BernsteinCounterexample>> {
    let vars = domain.vars();
    let deg: Vec<usize> = vars.iter().map(|&v| p.degree_in(v) as usize).collect();
    let size = deg
        .iter()
        .try_fold(1usize, |s, d| s.checked_mul(d + 1))
        .filter(|&s| s <= MAX_COEFFS);
    size?;
    let shape = Shape::new(deg);
    let root = root_tensor(p, domain, &shape)?;
    let mut ev = BernsteinEvaluator {
        shape,
        compiled,
        axes: domain.axes().iter().map(|a| (a.1, a.2)).collect(),
        live: RefCell::new(HashMap::new()),
        root: Some(root),
    };
    let unit: Vec<Interval> = vars.iter().map(|_| hull(0.0, 1.0)).collect();
    let opts = DriverOptions {
        margin,
        max_boxes: budget.max_boxes,
        reserve: 2,
        time_limit: budget.time_limit,
        clock_every: 8,
        probe: Probe::OnEnclose,
        max_counterexamples: 1,
        stop_at_stuck: false,
    };
    let outcome = driver::run(&mut ev, unit, &opts);
    Some(match outcome {
        Outcome::Undecided {
            boxes,
            lower_bound,
            x,
            stuck,
        } => {
            let lo: Vec<f64> = ev.to_user(&x.iter().map(|i| i.inf()).collect::<Vec<_>>());
            let hi: Vec<f64> = ev.to_user(&x.iter().map(|i| i.sup()).collect::<Vec<_>>());
            Outcome::Undecided {
                boxes,
                lower_bound,
                x: lo.iter().zip(&hi).map(|(&a, &b)| hull(a, b)).collect(),
                stuck,
            }
        }
        o => o,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use smallgain_poly::Var;

    fn vars() -> [Poly; 3] {
        ["ba", "bb", "bc"].map(|n| Poly::var(Var::new(n)))
    }

    fn budget() -> BernsteinBudget {
        BernsteinBudget {
            max_boxes: 20_000,
            time_limit: None,
        }
    }

    #[test]
    fn coefficients_enclose_values_and_halves_agree_with_the_root() {
        let [a, b, _] = vars();
        let p = &(&a.pow(3) - &(&a * &b).scale(2.0)) + &b.pow(2).scale(0.5);
        let dom = BoxDomain::from_names(&[("ba", -1.0, 0.5), ("bb", 0.25, 2.0)]).unwrap();
        let shape = Shape::new(vec![3, 2]);
        let t = root_tensor(&p, &dom, &shape).unwrap();
        // Vertex coefficients are the values at the vertices.
        let c = CompiledPoly::for_domain(&p, &dom).unwrap();
        for (idx, x) in [
            (0, [-1.0, 0.25]),
            (2, [-1.0, 2.0]),
            (9, [0.5, 0.25]),
            (11, [0.5, 2.0]),
        ] {
            let v = c.eval(&x);
            assert!(
                t.c[idx].contains(v) || (t.c[idx].mid() - v).abs() < 1e-14,
                "{idx}"
            );
        }
        // The halves along axis 0 equal the root tensors of the half domains.
        let [l, _] = halves(&t, &shape, 0);
        let dl = BoxDomain::from_names(&[("ba", -1.0, -0.25), ("bb", 0.25, 2.0)]).unwrap();
        let tl = root_tensor(&p, &dl, &shape).unwrap();
        for (x, y) in l.c.iter().zip(&tl.c) {
            assert!((x.mid() - y.mid()).abs() < 1e-13);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(120))]

        /// Against a dense grid and the interval back-end: a proof is never contradicted by a
        /// grid point, a counterexample really violates, a clear violation is never proved,
        /// and the verdict never contradicts the interval back-end's.
        #[test]
        fn agrees_with_a_grid_and_the_interval_back_end(
            c in prop::collection::vec(-1.0f64..1.0, 10),
            lo in prop::collection::vec(-1.0f64..0.0, 2),
            side in 0.1f64..1.5,
            offset in -0.05f64..0.05,
        ) {
            let [a, b, _] = vars();
            let mut p = Poly::zero();
            let mut k = 0;
            for i in 0..4u32 {
                for j in 0..4u32 - i {
                    p = &p + &(&a.pow(i) * &b.pow(j)).scale(c[k]);
                    k += 1;
                }
            }
            let d = [(lo[0], lo[0] + side), (lo[1], lo[1] + side)];
            let dom = BoxDomain::from_names(&[("ba", d[0].0, d[0].1), ("bb", d[1].0, d[1].1)]).unwrap();
            let compiled = CompiledPoly::for_domain(&p, &dom).unwrap();
            let mut gmin = f64::INFINITY;
            for i in 0..=60 {
                for j in 0..=60 {
                    let x = [d[0].0 + side * i as f64 / 60.0, d[1].0 + side * j as f64 / 60.0];
                    gmin = gmin.min(compiled.eval(&x));
                }
            }
            let margin = gmin + offset;
            let interval = super::super::poly::interval_verdict(&p, &dom, margin);
            match run(&p, &compiled, &dom, margin, budget()).unwrap() {
                Outcome::Proved { min_lower_bound, .. } => {
                    prop_assert!(gmin >= margin - 1e-12 && min_lower_bound >= margin);
                    prop_assert!(!interval.is_refuted());
                }
                Outcome::Refuted { counterexamples, .. } => {
                    let x = &counterexamples[0].point;
                    prop_assert!(dom.contains(x));
                    prop_assert!(compiled.eval(x) < margin);
                    prop_assert!(!interval.is_proved());
                }
                Outcome::Undecided { .. } => prop_assert!((gmin - margin).abs() < 1e-3),
            }
        }
    }

    #[test]
    fn degree_twelve_in_three_variables_on_a_narrow_box() {
        // A centred sos4-like polynomial: a degree-12 bowl in a + b/100 + c/100 plus an
        // isolated quadratic minimum 1 at 0, proved to 1e-9 of it.
        let [a, b, c] = vars();
        let s = &(&a + &b.scale(0.01)) + &c.scale(0.01);
        let q = &(&a.pow(2) + &b.pow(2)) + &c.pow(2);
        let p = &(&s.pow(12) + &q.scale(0.5)) + &Poly::constant(1.0);
        let dom =
            BoxDomain::from_names(&[("ba", -0.75, 0.75), ("bb", -1.0, 1.0), ("bc", -1.0, 1.0)])
                .unwrap();
        let compiled = CompiledPoly::for_domain(&p, &dom).unwrap();
        let t = std::time::Instant::now();
        match run(&p, &compiled, &dom, 1.0 - 1e-9, budget()).unwrap() {
            Outcome::Proved { boxes, .. } => assert!(boxes < 2000, "{boxes}"),
            o => panic!("{o:?}"),
        }
        assert!(t.elapsed() < Duration::from_secs(3));
        assert!(matches!(
            run(&p, &compiled, &dom, 1.0 + 1e-9, budget()).unwrap(),
            Outcome::Refuted { .. }
        ));
    }
}
