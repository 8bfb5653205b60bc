//! The polynomial driver as it was before the unification (test-only reference copy).
use crate::bnb::{BnbOptions, Verdict};
use crate::enclosure::Evaluator;
use crate::powers::{hull, upper};
use crate::{BoxDomain, CompiledPoly, VerifyError};
use inari::Interval;
use smallgain_poly::Poly;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

pub(super) fn prove_at_least(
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
