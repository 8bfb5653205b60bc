//! Branch and bound over [`Tape`]s: prove `f(x) ≥ margin` on a box for an expression with
//! `sin`, `cos`, `exp` (not only polynomials), or return counterexample points — the verifier
//! of counter-example guided synthesis.
//!
//! Where a partial derivative has one sign on a box, the box is first reduced to the face where
//! the minimum lies (monotonicity test). Each box gets the intersection of two rigorous
//! enclosures: the natural interval extension
//! and the mean-value form `f(m) + Σ ∂f/∂x_k(X)·(X_k − m_k)` (`m` the centre, evaluated with
//! point intervals). A box whose lower bound reaches the margin is proved. Otherwise, when it
//! leaves the queue (worst lower bound first), its centre is checked: if the outward-rounded
//! enclosure of `f` there lies below the margin, the centre is a *rigorous* counterexample, the
//! box is dropped and the search goes on until `max_counterexamples` are found or the queue is
//! empty. Otherwise the box is bisected along the axis of largest
//! `width × |∂f/∂x_k|` — unless every side is already below `δ` times the domain's side: then
//! it is a **δ-undecided** box (the δ of dReal's δ-completeness: the verifier never splits below
//! δ, so an inequality that holds only with a margin below the enclosure error on δ-boxes is
//! reported as undecided at that box, never as proved).

use super::driver::{self, BoxEvaluator, DriverOptions, Enclosure, Outcome, Probe};
use crate::tape::Tape;
use inari::Interval;
use serde::{Deserialize, Serialize};
use std::time::Duration;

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

fn point(v: f64) -> Interval {
    Interval::try_from((v, v)).unwrap_or(Interval::ENTIRE)
}

fn centre(x: &[Interval]) -> Vec<f64> {
    x.iter().map(|i| centre_of(*i)).collect()
}

fn centre_of(i: Interval) -> f64 {
    (0.5 * (i.inf() + i.sup())).clamp(i.inf(), i.sup())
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
    // An empty enclosure (the expression is undefined on the box, e.g. a division by an exact
    // zero) has inf = +∞: it must never count as a proof.
    if nat.is_empty() || mv.is_empty() {
        return (f64::NEG_INFINITY, axis);
    }
    let lb = nat.inf().max(mv.inf());
    (if lb.is_nan() { f64::NEG_INFINITY } else { lb }, axis)
}

/// The tape back-end of the driver: monotonicity faces, natural and mean-value forms, centre
/// probes when a box leaves the queue, δ-boxes.
struct TapeEvaluator<'a> {
    t: &'a Tape,
    /// `delta × (domain side)` per axis: boxes with every side at most this are δ-boxes.
    resolution: Vec<f64>,
}

impl BoxEvaluator for TapeEvaluator<'_> {
    type Counterexample = Counterexample;

    fn enclose(&mut self, x: &mut [Interval], _margin: f64) -> Enclosure {
        let (lower, axis) = assess(self.t, x);
        Enclosure {
            lower,
            axis: Some(axis),
        }
    }

    fn probe_centre(&mut self, x: &[Interval], margin: f64) -> Option<Counterexample> {
        let m = centre(x);
        let mp: Vec<Interval> = m.iter().map(|&v| point(v)).collect();
        let at = self.t.eval(&mp);
        (at.sup() < margin).then(|| Counterexample {
            point: m,
            upper_bound: at.sup(),
        })
    }

    /// Splits at the centre along `axis`, or along the widest axis when `axis` is degenerate
    /// (a degenerate axis is never chosen when another has width).
    fn bisect(&self, x: &[Interval], axis: usize) -> Option<[Vec<Interval>; 2]> {
        let k = if x[axis].wid() > 0.0 {
            axis
        } else {
            (0..x.len())
                .max_by(|&a, &b| x[a].wid().total_cmp(&x[b].wid()))
                .unwrap_or(0)
        };
        let (lo, hi) = (x[k].inf(), x[k].sup());
        let mid = centre_of(x[k]);
        if !(lo < mid && mid < hi) {
            return None;
        }
        let mut a = x.to_vec();
        a[k] = Interval::try_from((lo, mid)).unwrap_or(Interval::ENTIRE);
        let mut b = x.to_vec();
        b[k] = Interval::try_from((mid, hi)).unwrap_or(Interval::ENTIRE);
        Some([a, b])
    }

    fn below_resolution(&self, x: &[Interval]) -> bool {
        x.iter().zip(&self.resolution).all(|(i, &r)| i.wid() <= r)
    }
}

/// Proves `t(x) ≥ margin` on the box `domain` (`(lo, hi)` per variable, finite, `lo ≤ hi`),
/// or refutes it with rigorous counterexamples, or reports where it stopped.
///
/// A box is split only while fewer than `max_boxes` boxes have been evaluated, so the count
/// may end one above `max_boxes`.
pub fn prove_tape_at_least(
    t: &Tape,
    domain: &[(f64, f64)],
    margin: f64,
    opts: &TapeBnbOptions,
) -> TapeVerdict {
    let mut ev = TapeEvaluator {
        t,
        resolution: domain
            .iter()
            .map(|&(lo, hi)| opts.delta * (hi - lo))
            .collect(),
    };
    let root: Vec<Interval> = domain
        .iter()
        .map(|&(lo, hi)| Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE))
        .collect();
    let driver = DriverOptions {
        margin,
        max_boxes: opts.max_boxes,
        reserve: 1,
        time_limit: opts.time_limit,
        clock_every: 1,
        probe: Probe::OnPop,
        max_counterexamples: opts.max_counterexamples,
        stop_at_stuck: true,
    };
    match driver::run(&mut ev, root, &driver) {
        Outcome::Proved {
            boxes,
            min_lower_bound,
        } => TapeVerdict::Proved {
            boxes,
            min_lower_bound,
        },
        Outcome::Refuted {
            counterexamples,
            boxes,
        } => TapeVerdict::Refuted {
            counterexamples,
            boxes,
        },
        Outcome::Undecided {
            boxes,
            lower_bound,
            x,
            stuck,
        } => TapeVerdict::Undecided {
            boxes,
            worst_point: centre(&x),
            worst_lower_bound: lower_bound,
            delta_box: stuck,
        },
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
    fn an_expression_undefined_on_the_domain_is_never_proved() {
        // 1/x on the degenerate domain x = 0: the enclosure is empty, which is no proof.
        let t = tape("1 + 1/x", &["x"]);
        let v = prove_tape_at_least(&t, &[(0.0, 0.0)], 0.0, &TapeBnbOptions::default());
        assert!(!matches!(v, TapeVerdict::Proved { .. }), "{v:?}");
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
