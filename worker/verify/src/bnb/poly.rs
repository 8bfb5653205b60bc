//! The polynomial back-end: prove `p(x) ≥ margin` on a box, or find a point where it fails.
//!
//! [`prove_at_least`] first hands a condition in one variable to the exact univariate proof
//! ([`crate::exact1d`]) and one in 2–4 variables to the Bernstein back-end
//! ([`super::bernstein`]); only what they leave open reaches the interval search below.
//!
//! Each box is bounded by the natural and mean-value forms and, when those fall short of the
//! margin, the second-order form. A box that is not proved has its centre checked at once
//! (rigorously: the enclosure of `p` at the centre must lie entirely below the margin; the
//! first such point ends the search) and is bisected along the axis of largest
//! `width × |∂p/∂x_k|` ("smear"). A box with no axis of non-zero smear that can still be split
//! is stuck: set aside, and reported as undecided if nothing else decides the search.

use super::bernstein::{self, BernsteinBudget};
use super::driver::{self, BoxEvaluator, DriverOptions, Enclosure, Outcome, Probe};
use crate::domain::midpoint;
use crate::enclosure::Evaluator;
use crate::exact1d::{prove_interval, Exact1d, Exact1dBudget};
use crate::powers::{hull, upper};
use crate::{BoxDomain, CompiledPoly, VerifyError};
use inari::Interval;
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;
use std::time::Duration;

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
    /// Whether to try the degree-robust provers first (default `true`): the exact univariate
    /// proof for conditions in one variable, Bernstein branch and bound for 2–4 variables.
    /// Where they leave the question open, the interval search runs with its own budget.
    pub bernstein: bool,
}

impl Default for BnbOptions {
    fn default() -> Self {
        BnbOptions {
            max_boxes: 200_000,
            time_limit: None,
            second_order: true,
            bernstein: true,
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
    /// A point of the domain where `p < margin`, proved by outward-rounded evaluation there
    /// (or exactly, for one variable).
    Refuted {
        /// The counterexample, one `(variable, value)` per axis of the domain.
        point: Vec<(String, f64)>,
        /// `p` at the point in float arithmetic, or a float below its exact value (`< margin`).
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
    if opts.bernstein {
        if let Some(v) = degree_robust(p, &compiled, domain, margin, opts) {
            return Ok(v);
        }
    }
    Ok(interval_search(&compiled, domain, margin, opts))
}

/// Conditions in one variable are taken (and decided) by the exact univariate proof, those in
/// 2–4 variables by Bernstein branch and bound; `None` when the question is still open.
fn degree_robust(
    p: &Poly,
    compiled: &CompiledPoly,
    domain: &BoxDomain,
    margin: f64,
    opts: &BnbOptions,
) -> Option<Verdict> {
    let used: Vec<usize> = (0..compiled.dim())
        .filter(|&k| compiled.uses_axis(k))
        .collect();
    let names = || domain.axes().iter().map(|a| a.0.name());
    match used.len() {
        1 => {
            let k = used[0];
            let (var, lo, hi) = domain.axes()[k];
            let mut coeffs = vec![0.0; p.degree_in(var) as usize + 1];
            for (m, &c) in p.terms() {
                coeffs[m.exponent(var) as usize] = c;
            }
            let budget = Exact1dBudget {
                max_boxes: opts.max_boxes.min(EXACT_BOXES),
                time_limit: opts.time_limit,
            };
            match prove_interval(&coeffs, lo, hi, margin, budget) {
                Exact1d::Proved { boxes, lower } => Some(Verdict::Proved {
                    boxes,
                    min_lower_bound: lower,
                }),
                Exact1d::Refuted { x, value } => {
                    let mut point = domain.midpoint();
                    point[k] = x;
                    Some(Verdict::Refuted {
                        point: names().zip(point).collect(),
                        value,
                    })
                }
                Exact1d::Undecided { .. } => None,
            }
        }
        2..=4 => {
            let budget = BernsteinBudget {
                max_boxes: opts.max_boxes.min(BERNSTEIN_BOXES),
                time_limit: opts.time_limit,
            };
            match bernstein::run(p, compiled, domain, margin, budget)? {
                Outcome::Proved {
                    boxes,
                    min_lower_bound,
                } => Some(Verdict::Proved {
                    boxes,
                    min_lower_bound,
                }),
                Outcome::Refuted {
                    counterexamples, ..
                } => {
                    let c = counterexamples.into_iter().next()?;
                    Some(Verdict::Refuted {
                        point: names().zip(c.point).collect(),
                        value: c.value,
                    })
                }
                Outcome::Undecided { .. } => None,
            }
        }
        _ => None,
    }
}

/// Most sub-intervals of the exact univariate proof before the interval search takes over.
const EXACT_BOXES: usize = 4_000;
/// Most boxes of the Bernstein search before the interval search takes over.
const BERNSTEIN_BOXES: usize = 20_000;

/// The interval verdict alone (no degree-robust pre-pass), for comparisons in tests.
#[cfg(test)]
pub(super) fn interval_verdict(p: &Poly, domain: &BoxDomain, margin: f64) -> Verdict {
    let compiled = CompiledPoly::for_domain(p, domain).expect("compiles");
    interval_search(&compiled, domain, margin, &BnbOptions::default())
}

/// The interval branch and bound of [`prove_at_least`].
fn interval_search(
    compiled: &CompiledPoly,
    domain: &BoxDomain,
    margin: f64,
    opts: &BnbOptions,
) -> Verdict {
    let mut ev = PolyEvaluator {
        p: compiled,
        second_order: opts.second_order,
        ev: Evaluator::new(compiled),
        at_center: Interval::ENTIRE,
    };
    let root = domain
        .axes()
        .iter()
        .map(|&(_, lo, hi)| hull(lo, hi))
        .collect();
    let driver = DriverOptions {
        margin,
        max_boxes: opts.max_boxes,
        reserve: 2,
        time_limit: opts.time_limit,
        clock_every: 32,
        probe: Probe::OnEnclose,
        max_counterexamples: 1,
        stop_at_stuck: false,
    };
    verdict(domain, driver::run(&mut ev, root, &driver))
}

/// The public verdict of a driver outcome, points and boxes named by `domain`'s axes.
fn verdict(domain: &BoxDomain, outcome: Outcome<PolyCounterexample>) -> Verdict {
    let names = domain.axes().iter().map(|a| a.0.name());
    match outcome {
        Outcome::Proved {
            boxes,
            min_lower_bound,
        } => Verdict::Proved {
            boxes,
            min_lower_bound,
        },
        Outcome::Refuted {
            counterexamples, ..
        } => {
            let c = counterexamples
                .into_iter()
                .next()
                .expect("a refutation has a point");
            Verdict::Refuted {
                point: names.zip(c.point).collect(),
                value: c.value,
            }
        }
        Outcome::Undecided {
            boxes,
            lower_bound,
            x,
            ..
        } => Verdict::Undecided {
            boxes,
            worst_lower_bound: lower_bound,
            worst_box: names.zip(&x).map(|(n, x)| (n, x.inf(), x.sup())).collect(),
        },
    }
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

/// The polynomial back-end of the driver: first-order forms, the second-order form on
/// request, centre probes from the enclosure's own centre value, smear bisection.
struct PolyEvaluator<'a> {
    p: &'a CompiledPoly,
    second_order: bool,
    ev: Evaluator<'a>,
    /// The rigorous value at the centre of the last box evaluated by `ev`.
    at_center: Interval,
}

/// A refuting point in the compiled axis order, with `p`'s float value there.
struct PolyCounterexample {
    point: Vec<f64>,
    value: f64,
}

impl BoxEvaluator for PolyEvaluator<'_> {
    type Counterexample = PolyCounterexample;

    fn enclose(&mut self, x: &mut [Interval], margin: f64) -> Enclosure {
        let f = self.ev.first_order(x);
        self.at_center = f.at_center;
        let mut lb = f.lower_bound();
        if lb < margin && self.second_order && self.p.degree() >= 2 {
            lb = lb.max(self.ev.second_order_lower(f.at_center, false));
        }
        let axis = if lb >= margin {
            None
        } else {
            self.split_axis(x)
        };
        Enclosure { lower: lb, axis }
    }

    fn probe_centre(&mut self, x: &[Interval], margin: f64) -> Option<PolyCounterexample> {
        if !self.is_last_centre(x) {
            self.at_center = self.ev.first_order(x).at_center;
        }
        if upper(self.at_center) >= margin {
            return None;
        }
        let c = self.ev.center();
        let v = self.p.eval(c);
        let value = if self.at_center.contains(v) {
            v
        } else {
            self.at_center.mid()
        };
        Some(PolyCounterexample {
            point: c.to_vec(),
            value,
        })
    }

    /// The halves of `x` at the midpoint of `axis`.
    fn bisect(&self, x: &[Interval], axis: usize) -> Option<[Vec<Interval>; 2]> {
        let (lo, hi) = (x.get(axis)?.inf(), x[axis].sup());
        let m = midpoint(lo, hi);
        if !(lo < m && m < hi) {
            return None;
        }
        let mut left = x.to_vec();
        let mut right = x.to_vec();
        left[axis] = hull(lo, m);
        right[axis] = hull(m, hi);
        Some([left, right])
    }
}

impl PolyEvaluator<'_> {
    /// Whether `ev`'s centre is the centre of `x` (then `at_center` belongs to `x`).
    fn is_last_centre(&self, x: &[Interval]) -> bool {
        let c = self.ev.center();
        x.len() == c.len()
            && x.iter().zip(c).all(|(xk, &ck)| {
                !xk.is_empty() && midpoint(xk.inf(), xk.sup()).to_bits() == ck.to_bits()
            })
    }

    /// The splittable axis of largest smear `width × |∂p/∂x_k(X)|` (widest among equals);
    /// `None` when no axis with a non-zero smear can be split. Uses the gradient over the box
    /// last enclosed, which must be `x`.
    fn split_axis(&self, x: &[Interval]) -> Option<usize> {
        let grad = self.ev.grad_box();
        let mut best: Option<(usize, f64, f64)> = None;
        for (k, xk) in x.iter().enumerate() {
            let (lo, hi) = (xk.inf(), xk.sup());
            let m = midpoint(lo, hi);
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
            bernstein: false,
            ..opts()
        };
        let hard = (x().pow(2) - Poly::constant(0.25)).pow(2);
        // The double roots ±½ are split points of the exact univariate proof: decided at once.
        assert!(prove_at_least(&hard, &dom1(-1.0, 1.0), -1e-300, &opts())
            .unwrap()
            .is_proved());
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
        let interval = BnbOptions {
            bernstein: false,
            ..opts()
        };
        let v = prove_at_least(&(x() * x()), &pt, 0.1 * 0.1, &interval).unwrap();
        assert!(!v.is_refuted() && v.boxes().unwrap_or(0) <= 1, "{v:?}");
        // The exact univariate proof decides it: 0.1² is below the rounded product.
        let v = prove_at_least(&(x() * x()), &pt, 0.1 * 0.1, &opts()).unwrap();
        assert!(v.is_refuted(), "{v:?}");
        let none = BoxDomain::new(vec![]).unwrap();
        assert!(prove_at_least(&Poly::constant(2.0), &none, 1.0, &opts())
            .unwrap()
            .is_proved());
        assert!(prove_at_least(&Poly::constant(0.0), &none, 1.0, &opts())
            .unwrap()
            .is_refuted());
    }
}
