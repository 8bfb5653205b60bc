//! The branch-and-bound driver, generic over a [`BoxEvaluator`].
//!
//! Boxes wait in a priority queue ordered by their lower bound, worst (lowest) first, so the
//! search digs where a counterexample is most likely. Each box entering the search is
//! enclosed once ([`BoxEvaluator::enclose`]): if its lower bound reaches the margin it is
//! proved and dropped. Otherwise its centre is checked as a counterexample — when the box is
//! enclosed ([`Probe::OnEnclose`]) or when it leaves the queue ([`Probe::OnPop`]) — and,
//! if the centre is not one, the box is bisected and both halves enter the search.
//!
//! What the driver guarantees, given an evaluator that keeps the contract of
//! [`BoxEvaluator`]:
//!
//! - **Exact cover.** The two children of a box cover it exactly (they share the splitting
//!   face), and a box is only ever replaced by its children or by a face on which its minimum
//!   is attained (the evaluator's monotonicity reduction), or dropped: as proved, as stuck
//!   (which rules out a proof), or because its centre is a counterexample (which makes the
//!   verdict a refutation). So when the queue empties with no counterexample and no stuck box,
//!   every point of the domain lies in a proved box: [`Outcome::Proved`] is a proof for the
//!   whole domain.
//! - **Rigorous checks.** A box is proved only by a rigorous (outward-rounded) lower bound
//!   `≥ margin`; a counterexample is reported only when the rigorous enclosure of the function
//!   at the point lies entirely below the margin. Both are the evaluator's to compute; the
//!   driver compares only its rigorous lower bounds with the margin. A NaN bound counts as
//!   `−∞`.
//! - **No guesses.** A box that cannot be split (or is below the evaluator's resolution) is
//!   *stuck*: it is never counted as proved. Running out of boxes or time, or stopping at a
//!   stuck box, gives [`Outcome::Undecided`] with the worst unresolved box.

use inari::Interval;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// What enclosing one box found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Enclosure {
    /// A rigorous lower bound of the function over the box (NaN is read as `−∞`).
    pub lower: f64,
    /// The axis to split the box along, if it is not proved; `None` when the box cannot be
    /// split (it is then stuck). Ignored for proved boxes.
    pub axis: Option<usize>,
}

/// One rigorous evaluator of a function over boxes: what the driver needs of a back-end.
pub(crate) trait BoxEvaluator {
    /// A point where the function is rigorously below the margin, as the back-end reports it.
    type Counterexample;

    /// Encloses the function over the box `x`. It may first replace `x` by a face of it on
    /// which the minimum over `x` is attained (monotonicity); the driver then continues with
    /// that face. `margin` is the bound to prove: an evaluator may stop tightening its bound
    /// once it reaches it.
    fn enclose(&mut self, x: &mut [Interval], margin: f64) -> Enclosure;

    /// Checks the centre of `x` rigorously: `Some` only when the outward-rounded enclosure of
    /// the function at the centre lies entirely below `margin`.
    fn probe_centre(&mut self, x: &[Interval], margin: f64) -> Option<Self::Counterexample>;

    /// The two halves of `x` along `axis` (or along another axis of the evaluator's choice),
    /// which together cover `x` exactly; `None` when `x` cannot be split.
    fn bisect(&self, x: &[Interval], axis: usize) -> Option<[Vec<Interval>; 2]>;

    /// Whether `x` is too small to be split further (it is then stuck). Default: never.
    fn below_resolution(&self, _x: &[Interval]) -> bool {
        false
    }
}

/// When the centre of an unproved box is checked as a counterexample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Probe {
    /// Right after the box is enclosed, before it is queued.
    OnEnclose,
    /// When the box leaves the queue (so counterexamples come worst box first).
    OnPop,
}

/// Budgets and policies of one run of the driver.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DriverOptions {
    /// The bound to prove: `f(x) ≥ margin` on the whole domain.
    pub margin: f64,
    /// Box budget: a box is split only while `boxes + reserve ≤ max_boxes` (boxes evaluated
    /// so far). With `reserve = 2` both children fit in the budget; with `reserve = 1` the
    /// count may end one above `max_boxes`.
    pub max_boxes: usize,
    /// See `max_boxes`.
    pub reserve: usize,
    /// Wall-clock limit.
    pub time_limit: Option<Duration>,
    /// The clock is read on the first pop and then every `clock_every` pops (at least 1).
    pub clock_every: usize,
    /// When centres are checked.
    pub probe: Probe,
    /// Stop once this many counterexamples are found (at least one is always kept).
    pub max_counterexamples: usize,
    /// Whether the first stuck box ends the search as undecided (unless a counterexample was
    /// found before); otherwise stuck boxes are set aside and the search goes on.
    pub stop_at_stuck: bool,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Outcome<C> {
    /// Every leaf box has a rigorous lower bound `≥ margin`.
    Proved {
        /// Boxes evaluated.
        boxes: usize,
        /// The smallest lower bound over the proved boxes (`+∞` if there were none).
        min_lower_bound: f64,
    },
    /// Rigorous counterexamples, in the order found.
    Refuted {
        /// The points, as the evaluator reported them.
        counterexamples: Vec<C>,
        /// Boxes evaluated.
        boxes: usize,
    },
    /// Neither: the budget ran out, or the search stopped at (or ended with) a stuck box.
    Undecided {
        /// Boxes evaluated.
        boxes: usize,
        /// The lower bound of the reported box.
        lower_bound: f64,
        /// The reported box: the worse of the box the budget stopped at and the worst stuck
        /// box, or the stuck box the search stopped at.
        x: Vec<Interval>,
        /// Whether the reported box is a stuck one.
        stuck: bool,
    },
}

/// Runs branch and bound on the box `root` with the evaluator `ev`.
pub(crate) fn run<E: BoxEvaluator>(
    ev: &mut E,
    root: Vec<Interval>,
    opts: &DriverOptions,
) -> Outcome<E::Counterexample> {
    let mut search = Search {
        ev,
        opts,
        start: Instant::now(),
        heap: BinaryHeap::new(),
        boxes: 0,
        pops: 0,
        min_proved: f64::INFINITY,
        found: Vec::new(),
        stuck: None,
    };
    if let ControlFlow::Break(outcome) = search.enter(root) {
        return outcome;
    }
    while let Some(node) = search.heap.pop() {
        search.pops += 1;
        if let ControlFlow::Break(outcome) = search.visit(node) {
            return outcome;
        }
    }
    search.finish()
}

/// A queued box.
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

/// The state of one run.
struct Search<'a, E: BoxEvaluator> {
    ev: &'a mut E,
    opts: &'a DriverOptions,
    start: Instant,
    heap: BinaryHeap<Node>,
    boxes: usize,
    pops: usize,
    min_proved: f64,
    found: Vec<E::Counterexample>,
    /// The worst stuck box so far (the first among equals).
    stuck: Option<(f64, Vec<Interval>)>,
}

type Flow<C> = ControlFlow<Outcome<C>>;

impl<E: BoxEvaluator> Search<'_, E> {
    /// Evaluates a box entering the search: proves it, refutes its centre (with
    /// [`Probe::OnEnclose`]), queues it or sets it aside as stuck.
    fn enter(&mut self, mut x: Vec<Interval>) -> Flow<E::Counterexample> {
        let margin = self.opts.margin;
        self.boxes += 1;
        let enc = self.ev.enclose(&mut x, margin);
        let lb = if enc.lower.is_nan() {
            f64::NEG_INFINITY
        } else {
            enc.lower
        };
        if lb >= margin {
            self.min_proved = self.min_proved.min(lb);
            return ControlFlow::Continue(());
        }
        if self.opts.probe == Probe::OnEnclose {
            if let Some(c) = self.ev.probe_centre(&x, margin) {
                return self.record(c);
            }
        }
        match enc.axis {
            Some(axis) => {
                self.heap.push(Node { lb, x, axis });
                ControlFlow::Continue(())
            }
            None => self.set_stuck(lb, x),
        }
    }

    /// Handles a box leaving the queue: probes its centre (with [`Probe::OnPop`]), checks the
    /// budget and splits it.
    fn visit(&mut self, node: Node) -> Flow<E::Counterexample> {
        if self.opts.probe == Probe::OnPop {
            if let Some(c) = self.ev.probe_centre(&node.x, self.opts.margin) {
                return self.record(c);
            }
        }
        if self.ev.below_resolution(&node.x) {
            return self.set_stuck(node.lb, node.x);
        }
        if self.over_budget() {
            return ControlFlow::Break(self.budget_exhausted(node));
        }
        match self.ev.bisect(&node.x, node.axis) {
            Some([left, right]) => {
                self.enter(left)?;
                self.enter(right)
            }
            None => self.set_stuck(node.lb, node.x),
        }
    }

    fn over_budget(&self) -> bool {
        let o = self.opts;
        let clock_due = (self.pops - 1).is_multiple_of(o.clock_every.max(1));
        let out_of_time = clock_due && o.time_limit.is_some_and(|t| self.start.elapsed() >= t);
        out_of_time || self.boxes.saturating_add(o.reserve) > o.max_boxes
    }

    /// Keeps a counterexample; stops once there are enough.
    fn record(&mut self, c: E::Counterexample) -> Flow<E::Counterexample> {
        self.found.push(c);
        if self.found.len() >= self.opts.max_counterexamples {
            ControlFlow::Break(self.refuted())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// Sets a stuck box aside, or stops there when the options say so.
    fn set_stuck(&mut self, lb: f64, x: Vec<Interval>) -> Flow<E::Counterexample> {
        if self.opts.stop_at_stuck && self.found.is_empty() {
            return ControlFlow::Break(Outcome::Undecided {
                boxes: self.boxes,
                lower_bound: lb,
                x,
                stuck: true,
            });
        }
        if self.stuck.as_ref().is_none_or(|s| lb < s.0) {
            self.stuck = Some((lb, x));
        }
        ControlFlow::Continue(())
    }

    /// The verdict when the budget stops the search at `node`.
    fn budget_exhausted(&mut self, node: Node) -> Outcome<E::Counterexample> {
        if !self.found.is_empty() {
            return self.refuted();
        }
        let (lower_bound, x, stuck) = match self.stuck.take() {
            Some((lb, x)) if lb < node.lb => (lb, x, true),
            _ => (node.lb, node.x, false),
        };
        Outcome::Undecided {
            boxes: self.boxes,
            lower_bound,
            x,
            stuck,
        }
    }

    /// The verdict once the queue is empty.
    fn finish(mut self) -> Outcome<E::Counterexample> {
        if !self.found.is_empty() {
            return self.refuted();
        }
        match self.stuck.take() {
            Some((lower_bound, x)) => Outcome::Undecided {
                boxes: self.boxes,
                lower_bound,
                x,
                stuck: true,
            },
            None => Outcome::Proved {
                boxes: self.boxes,
                min_lower_bound: self.min_proved,
            },
        }
    }

    fn refuted(&mut self) -> Outcome<E::Counterexample> {
        Outcome::Refuted {
            counterexamples: std::mem::take(&mut self.found),
            boxes: self.boxes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `f(x) = Σ (x_k − c_k)² − depth`, enclosed exactly (up to rounding) by tight squares;
    /// records every box it encloses with its lower bound.
    struct Bowl {
        c: Vec<f64>,
        depth: f64,
        /// Boxes with a side at most this are below resolution.
        resolution: f64,
        seen: Vec<(Vec<Interval>, f64)>,
    }

    fn iv(lo: f64, hi: f64) -> Interval {
        Interval::try_from((lo, hi)).expect("an interval")
    }

    impl Bowl {
        fn new(c: Vec<f64>, depth: f64) -> Bowl {
            Bowl {
                c,
                depth,
                resolution: 0.0,
                seen: Vec::new(),
            }
        }
        fn range(&self, x: &[Interval]) -> Interval {
            x.iter()
                .zip(&self.c)
                .fold(-iv(self.depth, self.depth), |s, (&xk, &ck)| {
                    s + (xk - iv(ck, ck)).sqr()
                })
        }
        fn value(&self, x: &[f64]) -> f64 {
            x.iter()
                .zip(&self.c)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                - self.depth
        }
        fn widest(x: &[Interval]) -> Option<usize> {
            let k = (0..x.len()).max_by(|&a, &b| x[a].wid().total_cmp(&x[b].wid()))?;
            let (lo, hi) = (x[k].inf(), x[k].sup());
            let m = 0.5 * (lo + hi);
            (lo < m && m < hi).then_some(k)
        }
    }

    impl BoxEvaluator for Bowl {
        type Counterexample = Vec<f64>;
        fn enclose(&mut self, x: &mut [Interval], _margin: f64) -> Enclosure {
            let lower = self.range(x).inf();
            self.seen.push((x.to_vec(), lower));
            Enclosure {
                lower,
                axis: Bowl::widest(x),
            }
        }
        fn probe_centre(&mut self, x: &[Interval], margin: f64) -> Option<Vec<f64>> {
            let m: Vec<f64> = x.iter().map(|i| i.mid()).collect();
            let at: Vec<Interval> = m.iter().map(|&v| iv(v, v)).collect();
            (self.range(&at).sup() < margin).then_some(m)
        }
        fn bisect(&self, x: &[Interval], axis: usize) -> Option<[Vec<Interval>; 2]> {
            let (lo, hi) = (x[axis].inf(), x[axis].sup());
            let m = 0.5 * (lo + hi);
            let (mut a, mut b) = (x.to_vec(), x.to_vec());
            a[axis] = iv(lo, m);
            b[axis] = iv(m, hi);
            Some([a, b])
        }
        fn below_resolution(&self, x: &[Interval]) -> bool {
            x.iter().all(|i| i.wid() <= self.resolution)
        }
    }

    fn options(margin: f64, probe: Probe) -> DriverOptions {
        DriverOptions {
            margin,
            max_boxes: 20_000,
            reserve: 2,
            time_limit: None,
            clock_every: 1,
            probe,
            max_counterexamples: 1,
            stop_at_stuck: false,
        }
    }

    fn volume(x: &[Interval]) -> f64 {
        x.iter().map(|i| i.wid()).product()
    }

    /// The smallest value of `bowl` on a 41 × 41 grid of the box.
    fn grid_min(bowl: &Bowl, d: &[(f64, f64)]) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..=40 {
            for j in 0..=40 {
                let t = |(lo, hi): (f64, f64), k: i32| lo + (hi - lo) * f64::from(k) / 40.0;
                best = best.min(bowl.value(&[t(d[0], i), t(d[1], j)]));
            }
        }
        best
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Against a dense grid: a proof is never contradicted by a grid point, its proved
        /// boxes fill the domain exactly, a counterexample really violates, and a clear grid
        /// violation is never proved.
        #[test]
        fn verdicts_agree_with_a_grid(
            c in prop::collection::vec(-1.0f64..1.0, 2),
            depth in 0.0f64..0.5,
            lo in prop::collection::vec(-1.0f64..0.0, 2),
            side in 0.25f64..1.0,
            offset in -0.05f64..0.05,
            on_pop in any::<bool>(),
        ) {
            let d = [(lo[0], lo[0] + side), (lo[1], lo[1] + side)];
            let root = vec![iv(d[0].0, d[0].1), iv(d[1].0, d[1].1)];
            let mut bowl = Bowl::new(c, depth);
            let grid = grid_min(&bowl, &d);
            let margin = grid + offset;
            let probe = if on_pop { Probe::OnPop } else { Probe::OnEnclose };
            match run(&mut bowl, root.clone(), &options(margin, probe)) {
                Outcome::Proved { boxes, min_lower_bound } => {
                    prop_assert!(grid >= margin - 1e-12 && min_lower_bound >= margin);
                    prop_assert_eq!(boxes, bowl.seen.len());
                    let proved: f64 = bowl
                        .seen
                        .iter()
                        .filter(|(_, lb)| *lb >= margin)
                        .map(|(x, _)| volume(x))
                        .sum();
                    prop_assert!((proved - volume(&root)).abs() <= 1e-12 * volume(&root));
                }
                Outcome::Refuted { counterexamples, .. } => {
                    prop_assert_eq!(counterexamples.len(), 1);
                    let p = &counterexamples[0];
                    prop_assert!(root.iter().zip(p).all(|(i, &v)| i.contains(v)));
                    prop_assert!(bowl.value(p) < margin);
                }
                Outcome::Undecided { .. } => prop_assert!((grid - margin).abs() < 1e-3),
            }
        }
    }

    #[test]
    fn counterexamples_come_from_distinct_boxes_up_to_the_limit() {
        let root = || vec![iv(-1.0, 1.0), iv(-1.0, 1.0)];
        // The disc of violation straddles the first split, so its halves are refuted in two
        // different boxes (each dropped once its centre is refuted).
        let bowl = || Bowl::new(vec![0.3, 0.0], 0.04);
        for (limit, expected) in [(0, 1), (1, 1), (2, 2), (5, 2)] {
            let opts = DriverOptions {
                max_counterexamples: limit,
                ..options(0.0, Probe::OnPop)
            };
            let mut bowl = bowl();
            let Outcome::Refuted {
                counterexamples, ..
            } = run(&mut bowl, root(), &opts)
            else {
                panic!("not refuted")
            };
            assert_eq!(counterexamples.len(), expected);
            for (i, p) in counterexamples.iter().enumerate() {
                assert!(bowl.value(p) < 0.0);
                assert!(counterexamples[..i].iter().all(|q| q != p));
            }
        }
    }

    #[test]
    fn budgets_and_stuck_boxes_give_undecided() {
        let root = || vec![iv(-1.0, 1.0), iv(-1.0, 1.0)];
        // The minimum 0 at a point no box centre hits: a margin of 1e-300 is never reached by a
        // box around it, nor refuted.
        let c = [0.1, -0.3];
        let tight = || Bowl::new(c.to_vec(), 0.0);
        let around = |x: &[Interval]| x.iter().zip(c).all(|(i, ck)| i.contains(ck));
        let small = DriverOptions {
            max_boxes: 10,
            ..options(1e-300, Probe::OnEnclose)
        };
        let mut bowl = tight();
        match run(&mut bowl, root(), &small) {
            Outcome::Undecided {
                boxes, stuck, x, ..
            } => {
                assert!(boxes == 9 && !stuck && around(&x));
            }
            o => panic!("{o:?}"),
        }
        // Boxes come in pairs after the root; with reserve 1 the count may end one above the
        // budget.
        let loose = DriverOptions {
            reserve: 1,
            ..small.clone()
        };
        let mut bowl = tight();
        assert!(matches!(
            run(&mut bowl, root(), &loose),
            Outcome::Undecided { boxes: 11, .. }
        ));
        // Below resolution: set aside (the search ends undecided at that box) or stop there.
        for stop_at_stuck in [false, true] {
            let mut bowl = tight();
            bowl.resolution = 1e-3;
            let opts = DriverOptions {
                stop_at_stuck,
                ..options(1e-300, Probe::OnPop)
            };
            match run(&mut bowl, root(), &opts) {
                Outcome::Undecided { stuck, x, .. } => {
                    assert!(stuck && around(&x) && x.iter().all(|i| i.wid() <= 1e-3));
                }
                o => panic!("{o:?}"),
            }
        }
        let timed = DriverOptions {
            time_limit: Some(Duration::ZERO),
            ..options(1e-300, Probe::OnEnclose)
        };
        let mut bowl = tight();
        assert!(matches!(
            run(&mut bowl, root(), &timed),
            Outcome::Undecided { boxes: 1, .. }
        ));
    }
}
