//! The tape driver as it was before the unification (test-only reference copy).
use crate::bnb::{Counterexample, TapeBnbOptions, TapeVerdict};
use crate::tape::Tape;
use inari::Interval;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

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
    fn cmp(&self, other: &Self) -> Ordering {
        other.lb.total_cmp(&self.lb)
    }
}

fn point(v: f64) -> Interval {
    Interval::try_from((v, v)).unwrap_or(Interval::ENTIRE)
}

fn centre(x: &[Interval]) -> Vec<f64> {
    x.iter()
        .map(|i| (0.5 * (i.inf() + i.sup())).clamp(i.inf(), i.sup()))
        .collect()
}

/// Monotonicity test: where `∂f/∂x_k` has one sign on the box, the minimum over the box is on
/// the face `x_k = lo` (increasing) or `x_k = hi` (decreasing), so the box is replaced by that
/// face (a sound reduction for proving lower bounds: the face's minimum is the box's).
/// Returns whether an axis was reduced.
fn reduce_monotone(x: &mut [Interval], grad: &[Interval]) -> bool {
    let mut reduced = false;
    for (xi, g) in x.iter_mut().zip(grad) {
        if xi.wid() > 0.0 {
            if g.inf() > 0.0 {
                *xi = point(xi.inf());
                reduced = true;
            } else if g.sup() < 0.0 {
                *xi = point(xi.sup());
                reduced = true;
            }
        }
    }
    reduced
}

/// Lower bound of `f` over `x` (after monotonicity reductions, which shrink `x` to a face) and
/// the axis to split (largest `width × |∂f/∂x_k|`).
fn assess(t: &Tape, x: &mut [Interval]) -> (f64, usize) {
    let (mut nat, mut grad) = t.eval_with_gradient(x);
    for _ in 0..x.len() {
        if !reduce_monotone(x, &grad) {
            break;
        }
        (nat, grad) = t.eval_with_gradient(x);
    }
    let m = centre(x);
    let mp: Vec<Interval> = m.iter().map(|&v| point(v)).collect();
    let mut mv = t.eval(&mp);
    let mut axis = 0;
    let mut best = f64::NEG_INFINITY;
    for k in 0..x.len() {
        let dx = x[k] - point(m[k]);
        mv += grad[k] * dx;
        let smear = grad[k].mag() * x[k].wid();
        let smear = if smear.is_finite() { smear } else { f64::MAX };
        if smear > best {
            best = smear;
            axis = k;
        }
    }
    let lb = nat.inf().max(mv.inf());
    (if lb.is_nan() { f64::NEG_INFINITY } else { lb }, axis)
}

/// Proves `t(x) ≥ margin` on the box `domain` (`(lo, hi)` per variable, finite, `lo ≤ hi`),
/// or refutes it with rigorous counterexamples, or reports where it stopped.
pub(super) fn prove_tape_at_least(
    t: &Tape,
    domain: &[(f64, f64)],
    margin: f64,
    opts: &TapeBnbOptions,
) -> TapeVerdict {
    let start = Instant::now();
    let sides: Vec<f64> = domain.iter().map(|&(lo, hi)| hi - lo).collect();
    let root: Vec<Interval> = domain
        .iter()
        .map(|&(lo, hi)| Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE))
        .collect();
    let mut heap = BinaryHeap::new();
    let mut boxes = 0usize;
    let mut min_proved = f64::INFINITY;
    let mut found: Vec<Counterexample> = Vec::new();
    let mut stuck: Option<(f64, Vec<f64>)> = None;
    let push = |mut x: Vec<Interval>,
                heap: &mut BinaryHeap<Node>,
                boxes: &mut usize,
                min_proved: &mut f64| {
        *boxes += 1;
        let (lb, axis) = assess(t, &mut x);
        if lb >= margin {
            *min_proved = min_proved.min(lb);
        } else {
            heap.push(Node { lb, x, axis });
        }
    };
    push(root, &mut heap, &mut boxes, &mut min_proved);
    while let Some(node) = heap.pop() {
        let m = centre(&node.x);
        let mp: Vec<Interval> = m.iter().map(|&v| point(v)).collect();
        let at = t.eval(&mp);
        if at.sup() < margin {
            found.push(Counterexample {
                point: m,
                upper_bound: at.sup(),
            });
            if found.len() >= opts.max_counterexamples {
                break;
            }
            continue;
        }
        let small = node
            .x
            .iter()
            .zip(&sides)
            .all(|(i, s)| i.wid() <= opts.delta * s);
        if small {
            if stuck.as_ref().is_none_or(|s| node.lb < s.0) {
                stuck = Some((node.lb, m));
            }
            if found.is_empty() {
                return TapeVerdict::Undecided {
                    boxes,
                    worst_point: stuck.map(|s| s.1).unwrap_or_default(),
                    worst_lower_bound: node.lb,
                    delta_box: true,
                };
            }
            continue;
        }
        let over_budget = boxes >= opts.max_boxes
            || opts
                .time_limit
                .is_some_and(|limit| start.elapsed() >= limit);
        if over_budget {
            if !found.is_empty() {
                break;
            }
            return TapeVerdict::Undecided {
                boxes,
                worst_point: m,
                worst_lower_bound: node.lb,
                delta_box: false,
            };
        }
        // Split at the centre along the chosen axis (a degenerate axis is never chosen when
        // another has width; if all are degenerate the centre test above decided the box).
        let k = if node.x[node.axis].wid() > 0.0 {
            node.axis
        } else {
            (0..node.x.len())
                .max_by(|&a, &b| node.x[a].wid().total_cmp(&node.x[b].wid()))
                .unwrap_or(0)
        };
        let (lo, hi) = (node.x[k].inf(), node.x[k].sup());
        let mid = m[k];
        if !(lo < mid && mid < hi) {
            if stuck.as_ref().is_none_or(|s| node.lb < s.0) {
                stuck = Some((node.lb, m));
            }
            if found.is_empty() {
                return TapeVerdict::Undecided {
                    boxes,
                    worst_point: stuck.map(|s| s.1).unwrap_or_default(),
                    worst_lower_bound: node.lb,
                    delta_box: true,
                };
            }
            continue;
        }
        let mut a = node.x.clone();
        a[k] = Interval::try_from((lo, mid)).unwrap_or(Interval::ENTIRE);
        let mut b = node.x;
        b[k] = Interval::try_from((mid, hi)).unwrap_or(Interval::ENTIRE);
        push(a, &mut heap, &mut boxes, &mut min_proved);
        push(b, &mut heap, &mut boxes, &mut min_proved);
    }
    if !found.is_empty() {
        return TapeVerdict::Refuted {
            counterexamples: found,
            boxes,
        };
    }
    TapeVerdict::Proved {
        boxes,
        min_lower_bound: min_proved,
    }
}
