//! Branch and bound over [`Tape`]s: prove `f(x) ≥ margin` on a box for an expression with
//! `sin`, `cos`, `exp` (not only polynomials), or return counterexample points — the verifier
//! of counter-example guided synthesis.
//!
//! Where a partial derivative has one sign on a box, the box is first reduced to the face where
//! the minimum lies (monotonicity test). Each box gets the intersection of two rigorous
//! enclosures: the natural interval extension
//! and the mean-value form `f(m) + Σ ∂f/∂x_k(X)·(X_k − m_k)` (`m` the centre, evaluated with
//! point intervals). A box whose lower bound reaches the margin is proved. Otherwise its centre
//! is checked: if the outward-rounded enclosure of `f` there lies below the margin, the centre
//! is a *rigorous* counterexample. Otherwise the box is bisected along the axis of largest
//! `width × |∂f/∂x_k|` — unless every side is already below `δ` times the domain's side: then
//! it is a **δ-undecided** box (the δ of dReal's δ-completeness: the verifier never splits below
//! δ, so an inequality that holds only with a margin below the enclosure error on δ-boxes is
//! reported as undecided at that box, never as proved).

use crate::tape::Tape;
use inari::Interval;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::{Duration, Instant};

/// Budgets of [`prove_tape_at_least`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TapeBnbOptions {
    /// Most boxes to evaluate.
    pub max_boxes: usize,
    /// Wall-clock limit.
    pub time_limit: Option<Duration>,
    /// δ: boxes whose every side is below `delta × (domain side)` are not split.
    pub delta: f64,
    /// Stop after this many counterexamples (each from a different box).
    pub max_counterexamples: usize,
}

impl Default for TapeBnbOptions {
    fn default() -> Self {
        TapeBnbOptions {
            max_boxes: 400_000,
            time_limit: None,
            delta: 1e-6,
            max_counterexamples: 1,
        }
    }
}

/// A point where `f < margin`, proved by outward-rounded evaluation there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Counterexample {
    /// The point, one value per variable.
    pub point: Vec<f64>,
    /// A rigorous upper bound of `f` at the point (`< margin`).
    pub upper_bound: f64,
}

/// The outcome of [`prove_tape_at_least`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TapeVerdict {
    /// Every leaf box has a rigorous lower bound `≥ margin`.
    Proved {
        /// Boxes evaluated.
        boxes: usize,
        /// The smallest lower bound over the leaf boxes.
        min_lower_bound: f64,
    },
    /// Rigorous counterexamples, worst (lowest enclosure) box first.
    Refuted {
        /// The points.
        counterexamples: Vec<Counterexample>,
        /// Boxes evaluated.
        boxes: usize,
    },
    /// Neither within the budget, or a δ-box could not be decided.
    Undecided {
        /// Boxes evaluated.
        boxes: usize,
        /// Centre of the unresolved box with the lowest lower bound.
        worst_point: Vec<f64>,
        /// Its lower bound.
        worst_lower_bound: f64,
        /// Whether it stopped at a δ-box (otherwise: the box or time budget).
        delta_box: bool,
    },
}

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
pub fn prove_tape_at_least(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tape::TapeBuilder;
    use smallgain_poly::parse_expr;

    fn tape(text: &str, vars: &[&str]) -> Tape {
        let e = parse_expr(text).expect("parses");
        let mut b = TapeBuilder::new(vars.len());
        let names: Vec<String> = vars.iter().map(|s| s.to_string()).collect();
        let root = b
            .expr(&e, &mut |b, n| {
                names.iter().position(|v| v == n).map(|i| b.var(i))
            })
            .expect("builds");
        b.finish(root)
    }

    #[test]
    fn proves_a_trigonometric_inequality() {
        // 1.01 + sin(x)cos(y) ≥ 0 on [0, 7]²: minimum 0.01.
        let t = tape("1.01 + sin(x)*cos(y)", &["x", "y"]);
        let v = prove_tape_at_least(
            &t,
            &[(0.0, 7.0), (0.0, 7.0)],
            0.0,
            &TapeBnbOptions::default(),
        );
        match v {
            TapeVerdict::Proved {
                min_lower_bound, ..
            } => assert!((0.0..=0.011).contains(&min_lower_bound)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn refutes_with_a_point_that_really_violates() {
        // 0.99 + sin(x)cos(y) < 0 near sin x = 1, cos y = −1.
        let t = tape("0.99 + sin(x)*cos(y)", &["x", "y"]);
        let opts = TapeBnbOptions {
            max_counterexamples: 3,
            ..Default::default()
        };
        let TapeVerdict::Refuted {
            counterexamples, ..
        } = prove_tape_at_least(&t, &[(0.0, 7.0), (0.0, 7.0)], 0.0, &opts)
        else {
            panic!("not refuted")
        };
        assert_eq!(counterexamples.len(), 3);
        for c in counterexamples {
            let (x, y) = (c.point[0], c.point[1]);
            assert!(0.99 + x.sin() * y.cos() < 0.0, "{x}, {y}");
            assert!(c.upper_bound < 0.0);
        }
    }

    #[test]
    fn a_tight_minimum_is_delta_undecided_not_proved() {
        // sin(x)² ≥ 0 with a zero at π: no box around π has a positive lower bound for margin
        // 1e-20 > 0, and the centre values are positive — undecided at a δ-box.
        let t = tape("sin(x)^2", &["x"]);
        let opts = TapeBnbOptions {
            delta: 1e-3,
            ..Default::default()
        };
        match prove_tape_at_least(&t, &[(3.0, 3.3)], 1e-20, &opts) {
            TapeVerdict::Undecided {
                delta_box,
                worst_point,
                ..
            } => {
                assert!(delta_box);
                assert!((worst_point[0] - std::f64::consts::PI).abs() < 1e-3);
            }
            TapeVerdict::Refuted {
                counterexamples, ..
            } => {
                // The centre may hit sin(x)² < 1e-20 only if really below: check.
                let x = counterexamples[0].point[0];
                assert!(x.sin().powi(2) < 1e-20);
            }
            other => panic!("{other:?}"),
        }
    }
}
