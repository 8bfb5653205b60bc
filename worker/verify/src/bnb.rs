//! Branch and bound: prove `p(x) ≥ margin` on a box, or find a point where it fails.
//!
//! Boxes wait in a priority queue ordered by their rigorous lower bound, worst first, so the
//! search digs where a counterexample is most likely. A box whose lower bound reaches the
//! margin is proved and dropped; every other box has its centre checked as a counterexample
//! (rigorously: the point enclosure must lie entirely below the margin) and is bisected along
//! the axis of largest `width × |∂p/∂x_k|` ("smear"). The children of a box cover it exactly,
//! so when the queue empties every point of the domain lies in a proved box.

use crate::enclosure::Evaluator;
use crate::powers::{hull, upper};
use crate::{BoxDomain, CompiledPoly, VerifyError};
use inari::Interval;
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::{Duration, Instant};

/// Budgets and switches of [`prove_at_least`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BnbOptions {
    /// Most boxes to evaluate (the root always is); `Undecided` beyond. Default 200 000.
    pub max_boxes: usize,
    /// Wall-clock limit; `Undecided` beyond. Default none.
    pub time_limit: Option<Duration>,
    /// Whether to try the second-order form on boxes the first-order forms do not prove
    /// (default `true`; it is what makes tight minima along curves provable).
    pub second_order: bool,
}

impl Default for BnbOptions {
    fn default() -> Self {
        BnbOptions {
            max_boxes: 200_000,
            time_limit: None,
            second_order: true,
        }
    }
}

/// The outcome of [`prove_at_least`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Verdict {
    /// Every leaf box has a rigorous lower bound `≥ margin`: the inequality holds on the whole
    /// domain (exactly, in real arithmetic).
    Proved {
        /// Boxes evaluated.
        boxes: usize,
        /// The smallest lower bound over the leaf boxes (`≥ margin`).
        min_lower_bound: f64,
    },
    /// A point of the domain where `p < margin`, proved by outward-rounded evaluation there.
    Refuted {
        /// The counterexample, one `(variable, value)` per axis of the domain.
        point: Vec<(String, f64)>,
        /// `p` at the point in float arithmetic (`< margin`).
        value: f64,
    },
    /// The budget ran out (or some box could not be split further) before either.
    Undecided {
        /// Boxes evaluated.
        boxes: usize,
        /// The lowest lower bound among the unresolved boxes.
        worst_lower_bound: f64,
        /// The unresolved box with that bound, `(variable, lo, hi)` per axis.
        worst_box: Vec<(String, f64, f64)>,
    },
}

impl Verdict {
    /// Whether the inequality was proved.
    pub fn is_proved(&self) -> bool {
        matches!(self, Verdict::Proved { .. })
    }

    /// Whether a counterexample was found.
    pub fn is_refuted(&self) -> bool {
        matches!(self, Verdict::Refuted { .. })
    }

    /// Boxes evaluated (`None` for a refutation, which reports the point instead).
    pub fn boxes(&self) -> Option<usize> {
        match self {
            Verdict::Proved { boxes, .. } | Verdict::Undecided { boxes, .. } => Some(*boxes),
            Verdict::Refuted { .. } => None,
        }
    }
}

/// Proves `p(x) ≥ margin` for every `x` in `domain`, or refutes it with a point, or gives up
/// within `opts`' budget.
///
/// Every variable of `p` must be an axis of `domain` (axes `p` does not use are fine).
/// Touching the margin is allowed: `1 − x² ≥ 0` on `[-1, 1]` is proved because the bound at
/// the ends, `1 − 1² = 0`, is computed exactly. In general, though, an exact-zero proof of an
/// inequality that is tight somewhere needs the enclosure to be exact there, which outward
/// rounding rarely allows; prove `p ≥ −ε` instead.
pub fn prove_at_least(
    p: &Poly,
    domain: &BoxDomain,
    margin: f64,
    opts: &BnbOptions,
) -> Result<Verdict, VerifyError> {
    if !margin.is_finite() {
        return Err(VerifyError::NonFiniteMargin(margin));
    }
    let compiled = CompiledPoly::for_domain(p, domain)?;
    Ok(Search::new(&compiled, domain, margin, opts).run())
}

/// Proves `p(x) ≤ bound` on `domain`: [`prove_at_least`] for `−p ≥ −bound`. The verdict is
/// that problem's: bounds and values are those of `−p` (a refutation's `value` is `−p` at the
/// point, below `−bound`).
pub fn prove_at_most(
    p: &Poly,
    domain: &BoxDomain,
    bound: f64,
    opts: &BnbOptions,
) -> Result<Verdict, VerifyError> {
    if !bound.is_finite() {
        return Err(VerifyError::NonFiniteMargin(bound));
    }
    prove_at_least(&p.scale(-1.0), domain, -bound, opts)
}

/// A box waiting to be split.
struct Node {
    lb: f64,
    x: Vec<Interval>,
    axis: usize,
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    /// Reversed: the max-heap pops the smallest lower bound first.
    fn cmp(&self, other: &Self) -> Ordering {
        other.lb.total_cmp(&self.lb)
    }
}

/// What evaluating one box found.
enum Assessed {
    /// Lower bound at least the margin.
    Proved,
    /// Its centre is a rigorous counterexample.
    Refuted(Verdict),
    /// To be split along `axis`.
    Open(Node),
    /// Undecided and cannot be split further.
    Stuck(f64, Vec<Interval>),
}

struct Search<'a> {
    p: &'a CompiledPoly,
    domain: &'a BoxDomain,
    margin: f64,
    opts: &'a BnbOptions,
    ev: Evaluator<'a>,
    boxes: usize,
    min_proved: f64,
    stuck: Option<(f64, Vec<Interval>)>,
}

impl<'a> Search<'a> {
    fn new(
        p: &'a CompiledPoly,
        domain: &'a BoxDomain,
        margin: f64,
        opts: &'a BnbOptions,
    ) -> Search<'a> {
        Search {
            p,
            domain,
            margin,
            opts,
            ev: Evaluator::new(p),
            boxes: 0,
            min_proved: f64::INFINITY,
            stuck: None,
        }
    }

    fn run(mut self) -> Verdict {
        let start = Instant::now();
        let root: Vec<Interval> = self
            .domain
            .axes()
            .iter()
            .map(|&(_, lo, hi)| hull(lo, hi))
            .collect();
        let mut heap = BinaryHeap::new();
        match self.assess(root) {
            Assessed::Proved => {}
            Assessed::Refuted(v) => return v,
            Assessed::Open(n) => heap.push(n),
            Assessed::Stuck(lb, x) => self.note_stuck(lb, x),
        }
        let mut pops = 0usize;
        while let Some(node) = heap.pop() {
            pops += 1;
            let out_of_time =
                pops % 32 == 1 && self.opts.time_limit.is_some_and(|t| start.elapsed() >= t);
            if out_of_time || self.boxes.saturating_add(2) > self.opts.max_boxes {
                return self.undecided(Some((node.lb, node.x)));
            }
            let (left, right) = split(&node.x, node.axis);
            for child in [left, right] {
                match self.assess(child) {
                    Assessed::Proved => {}
                    Assessed::Refuted(v) => return v,
                    Assessed::Open(n) => heap.push(n),
                    Assessed::Stuck(lb, x) => self.note_stuck(lb, x),
                }
            }
        }
        if self.stuck.is_some() {
            return self.undecided(None);
        }
        Verdict::Proved {
            boxes: self.boxes,
            min_lower_bound: self.min_proved,
        }
    }

    fn note_stuck(&mut self, lb: f64, x: Vec<Interval>) {
        if self.stuck.as_ref().is_none_or(|s| lb < s.0) {
            self.stuck = Some((lb, x));
        }
    }

    /// `Undecided`, reporting the worse of `open` and the worst stuck box.
    fn undecided(&mut self, open: Option<(f64, Vec<Interval>)>) -> Verdict {
        let worst = match (open, self.stuck.take()) {
            (Some(o), Some(s)) => {
                if s.0 < o.0 {
                    s
                } else {
                    o
                }
            }
            (Some(o), None) => o,
            (None, Some(s)) => s,
            (None, None) => (f64::NEG_INFINITY, Vec::new()),
        };
        Verdict::Undecided {
            boxes: self.boxes,
            worst_lower_bound: worst.0,
            worst_box: self
                .domain
                .axes()
                .iter()
                .zip(&worst.1)
                .map(|(a, x)| (a.0.name(), x.inf(), x.sup()))
                .collect(),
        }
    }

    fn assess(&mut self, x: Vec<Interval>) -> Assessed {
        self.boxes += 1;
        let f = self.ev.first_order(&x);
        let mut lb = f.lower_bound();
        if lb < self.margin && self.opts.second_order && self.p.degree() >= 2 {
            lb = lb.max(self.ev.second_order_lower(f.at_center, false));
        }
        if lb.is_nan() {
            lb = f64::NEG_INFINITY;
        }
        if lb >= self.margin {
            self.min_proved = self.min_proved.min(lb);
            return Assessed::Proved;
        }
        // Counterexample probe at the centre, decided rigorously.
        if upper(f.at_center) < self.margin {
            let c = self.ev.center();
            let v = self.p.eval(c);
            let value = if f.at_center.contains(v) {
                v
            } else {
                f.at_center.mid()
            };
            return Assessed::Refuted(Verdict::Refuted {
                point: self
                    .domain
                    .axes()
                    .iter()
                    .zip(c)
                    .map(|(a, &ck)| (a.0.name(), ck))
                    .collect(),
                value,
            });
        }
        match self.split_axis(&x) {
            Some(axis) => Assessed::Open(Node { lb, x, axis }),
            None => Assessed::Stuck(lb, x),
        }
    }

    /// The splittable axis of largest smear `width × |∂p/∂x_k(X)|` (widest among equals);
    /// `None` when no axis with a non-zero smear can be split.
    fn split_axis(&self, x: &[Interval]) -> Option<usize> {
        let grad = self.ev.grad_box();
        let mut best: Option<(usize, f64, f64)> = None;
        for (k, xk) in x.iter().enumerate() {
            let (lo, hi) = (xk.inf(), xk.sup());
            let m = crate::domain::midpoint(lo, hi);
            if !(lo < m && m < hi) {
                continue;
            }
            let w = hi - lo;
            let g = grad[k].mag();
            let smear = if g == 0.0 { 0.0 } else { w * g };
            if smear.is_nan() || smear <= 0.0 {
                continue;
            }
            let better = best.is_none_or(|(_, bs, bw)| smear > bs || (smear == bs && w > bw));
            if better {
                best = Some((k, smear, w));
            }
        }
        best.map(|b| b.0)
    }
}

/// The halves of `x` at the midpoint of axis `k`.
fn split(x: &[Interval], k: usize) -> (Vec<Interval>, Vec<Interval>) {
    let (lo, hi) = (x[k].inf(), x[k].sup());
    let m = crate::domain::midpoint(lo, hi);
    let mut left = x.to_vec();
    let mut right = x.to_vec();
    left[k] = hull(lo, m);
    right[k] = hull(m, hi);
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::Var;

    fn x() -> Poly {
        Poly::var(Var::new("bx"))
    }
    fn y() -> Poly {
        Poly::var(Var::new("by"))
    }
    fn dom1(lo: f64, hi: f64) -> BoxDomain {
        BoxDomain::from_names(&[("bx", lo, hi)]).unwrap()
    }
    fn dom2(lo: f64, hi: f64) -> BoxDomain {
        BoxDomain::from_names(&[("bx", lo, hi), ("by", lo, hi)]).unwrap()
    }
    fn opts() -> BnbOptions {
        BnbOptions::default()
    }

    #[test]
    fn tangent_parabola_is_proved_with_margin_zero() {
        // 1 − x² touches 0 at ±1; the natural bound there is exactly 1 − 1·1 = 0.
        let p = Poly::constant(1.0) - x().pow(2);
        let v = prove_at_least(&p, &dom1(-1.0, 1.0), 0.0, &opts()).unwrap();
        assert!(v.is_proved(), "{v:?}");
        if let Verdict::Proved {
            min_lower_bound, ..
        } = v
        {
            assert!(min_lower_bound >= 0.0);
        }
    }

    #[test]
    fn shallow_dip_is_refuted_near_zero() {
        let p = x().pow(2) - Poly::constant(0.01);
        match prove_at_least(&p, &dom1(-1.0, 1.0), 0.0, &opts()).unwrap() {
            Verdict::Refuted { point, value } => {
                assert_eq!(point[0].0, "bx");
                assert!(point[0].1.abs() < 0.1 && value < 0.0);
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn circle_valley_is_proved() {
        // (x² + y² − 1)² + 0.5 has its minimum 0.5 on the whole unit circle.
        let r = x().pow(2) + y().pow(2) - Poly::constant(1.0);
        let p = r.pow(2) + Poly::constant(0.5);
        let v = prove_at_least(&p, &dom2(-2.0, 2.0), 0.5 - 1e-9, &opts()).unwrap();
        assert!(v.is_proved(), "{v:?}");
    }

    #[test]
    fn planted_wrong_inequality_is_refuted_at_a_real_violation() {
        let p = x() * y();
        let d = dom2(-1.0, 1.0);
        match prove_at_least(&p, &d, -0.9, &opts()).unwrap() {
            Verdict::Refuted { point, value } => {
                let (px, py) = (point[0].1, point[1].1);
                assert!(d.contains(&[px, py]));
                assert!(px * py < -0.9 && value < -0.9, "{point:?} {value}");
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn at_most_and_errors() {
        let p = Poly::constant(1.0) - x().pow(2);
        assert!(prove_at_most(&p, &dom1(-1.0, 1.0), 1.0, &opts())
            .unwrap()
            .is_proved());
        assert!(prove_at_most(&p, &dom1(-1.0, 1.0), 0.9, &opts())
            .unwrap()
            .is_refuted());
        assert_eq!(
            prove_at_least(&(x() + y()), &dom1(0.0, 1.0), 0.0, &opts()).err(),
            Some(VerifyError::UnknownVar("by".into()))
        );
        assert!(matches!(
            prove_at_least(&x(), &dom1(0.0, 1.0), f64::NAN, &opts()),
            Err(VerifyError::NonFiniteMargin(_))
        ));
        assert!(matches!(
            prove_at_most(&x(), &dom1(0.0, 1.0), f64::INFINITY, &opts()),
            Err(VerifyError::NonFiniteMargin(_))
        ));
        // A domain axis the polynomial does not use is fine.
        assert!(prove_at_least(&x(), &dom2(0.0, 1.0), 0.0, &opts())
            .unwrap()
            .is_proved());
    }

    #[test]
    fn budgets_and_stuck_boxes_give_undecided() {
        // x² ≥ −1e-12 is quickly proved.
        let p = x().pow(2);
        assert!(prove_at_least(&p, &dom1(-1.0, 1.0), -1e-12, &opts())
            .unwrap()
            .is_proved());
        let small = BnbOptions {
            max_boxes: 10,
            ..opts()
        };
        let hard = (x().pow(2) - Poly::constant(0.25)).pow(2);
        match prove_at_least(&hard, &dom1(-1.0, 1.0), -1e-300, &small).unwrap() {
            Verdict::Undecided {
                boxes,
                worst_lower_bound,
                worst_box,
            } => {
                assert!(boxes <= 10);
                assert!(worst_lower_bound < -1e-300);
                assert_eq!(worst_box.len(), 1);
                assert_eq!(worst_box[0].0, "bx");
            }
            v => panic!("{v:?}"),
        }
        let timed = BnbOptions {
            time_limit: Some(Duration::ZERO),
            ..opts()
        };
        let v = prove_at_least(&hard, &dom1(-1.0, 1.0), -1e-300, &timed).unwrap();
        assert!(!v.is_refuted());
        // On a point box whose value the rounding of a product cannot place on either side of
        // the margin (0.1·0.1 is just below the float 0.1 * 0.1), the search cannot decide and
        // must stop at once rather than split a point forever.
        let pt = BoxDomain::from_names(&[("bx", 0.1, 0.1)]).unwrap();
        let v = prove_at_least(&(x() * x()), &pt, 0.1 * 0.1, &opts()).unwrap();
        assert!(!v.is_refuted() && v.boxes().unwrap_or(0) <= 1, "{v:?}");
        let none = BoxDomain::new(vec![]).unwrap();
        assert!(prove_at_least(&Poly::constant(2.0), &none, 1.0, &opts())
            .unwrap()
            .is_proved());
        assert!(prove_at_least(&Poly::constant(0.0), &none, 1.0, &opts())
            .unwrap()
            .is_refuted());
    }
}
