//! The CEGIS verifier: every condition of a candidate proved by rigorous interval branch and
//! bound on its expression tree ([`smallgain_verify::prove_tape_at_least`], δ-complete in the
//! sense of dReal: boxes are not split below `δ × side`), or counterexample points that go back
//! to the learner. A reported counterexample is rigorous (the outward-rounded enclosure at the
//! point is below 0) and is re-evaluated pointwise by the independent float route
//! ([`Conditions::value_at`]) before it is called a violation.

use super::conditions::{Candidate, Conditions, Spec};
use super::error::CegisError;
use super::noise::AdditiveDynamics;
use crate::certificate::{ConditionCheck, Verification};
use crate::problem::CsbcProblem;
use smallgain_verify::{prove_tape_at_least, TapeBnbOptions, TapeVerdict};
use std::time::{Duration, Instant};

/// Verifier budgets.
#[derive(Clone, Debug)]
pub struct VerifierOptions {
    /// δ (relative box side below which boxes are not split).
    pub delta: f64,
    /// Boxes per condition.
    pub max_boxes: usize,
    /// Time per condition.
    pub time_limit: Duration,
    /// Counterexamples returned per failed condition.
    pub counterexamples: usize,
}

/// One condition's verdict with the points to learn from.
pub struct Checked {
    /// The check as reported.
    pub check: ConditionCheck,
    /// Points to add to the learner's samples (counterexamples, or the unresolved δ-box).
    pub points: Vec<Vec<f64>>,
}

/// A grid of `n` points per axis over a box (the ends included).
pub fn grid(domain: &[(f64, f64)], n: usize) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new()];
    for &(lo, hi) in domain {
        let vals: Vec<f64> = if hi > lo && n > 1 {
            (0..n)
                .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
                .collect()
        } else {
            vec![lo]
        };
        out = out
            .into_iter()
            .flat_map(|p| {
                vals.iter().map(move |&v| {
                    let mut q = p.clone();
                    q.push(v);
                    q
                })
            })
            .collect();
    }
    out
}

/// Points per axis of the pointwise grid for a box of `dim` axes.
pub fn grid_size(dim: usize) -> usize {
    match dim {
        0 | 1 => 61,
        2 => 15,
        3 => 9,
        4 => 5,
        _ => 3,
    }
}

/// Checks one condition.
pub fn check(conds: &Conditions, s: &Spec, opts: &VerifierOptions) -> Checked {
    let name = s.name.clone();
    let failed = |why: CegisError| Checked {
        check: ConditionCheck {
            name: format!("{name} ({why})"),
            sampled_min: f64::NEG_INFINITY,
            proved_lower_bound: None,
            proved: false,
            witness: None,
            boxes: 0,
        },
        points: Vec::new(),
    };
    let tape = match conds.tape(s) {
        Ok(t) => t,
        Err(e) => return failed(e),
    };
    // Pointwise minimum on a grid (independent float route).
    let mut sampled_min = f64::INFINITY;
    let mut argmin: Vec<f64> = Vec::new();
    for pt in grid(&s.domain, grid_size(s.domain.len())) {
        match conds.value_at(s, &pt) {
            Ok(v) if v < sampled_min => {
                sampled_min = v;
                argmin = pt;
            }
            Ok(_) => {}
            Err(e) => return failed(e),
        }
    }
    let bnb = TapeBnbOptions {
        max_boxes: opts.max_boxes,
        time_limit: Some(opts.time_limit),
        delta: opts.delta,
        max_counterexamples: opts.counterexamples,
    };
    let named = |pt: &[f64]| -> Vec<(String, f64)> {
        s.vars
            .iter()
            .map(|v| v.name())
            .zip(pt.iter().copied())
            .collect()
    };
    let verdict = prove_tape_at_least(&tape, &s.domain, 0.0, &bnb);
    let (proved, lb, witness, boxes, mut points) = match verdict {
        TapeVerdict::Proved {
            boxes,
            min_lower_bound,
        } => (true, Some(min_lower_bound), None, boxes, Vec::new()),
        TapeVerdict::Refuted {
            counterexamples,
            boxes,
        } => {
            let pts: Vec<Vec<f64>> = counterexamples.iter().map(|c| c.point.clone()).collect();
            // The first counterexample that the independent pointwise route confirms.
            let confirmed = pts
                .iter()
                .find(|pt| conds.value_at(s, pt).is_ok_and(|v| v < 0.0))
                .map(|pt| named(pt));
            (false, None, confirmed, boxes, pts)
        }
        TapeVerdict::Undecided {
            boxes, worst_point, ..
        } => (false, None, None, boxes, vec![worst_point]),
    };
    let witness = witness.or_else(|| (sampled_min < 0.0).then(|| named(&argmin)));
    if sampled_min < 0.0 {
        points.push(argmin);
    }
    Checked {
        check: ConditionCheck {
            name,
            sampled_min,
            proved_lower_bound: lb,
            proved: proved && sampled_min >= 0.0,
            witness,
            boxes,
        },
        points,
    }
}

/// Verifies every condition of a candidate; also returns, per condition, the points to learn.
pub fn verify(
    p: &CsbcProblem,
    dynamics: &AdditiveDynamics,
    specs: &[Spec],
    cand: &Candidate,
    opts: &VerifierOptions,
) -> (Verification, Vec<Vec<Vec<f64>>>) {
    let t0 = Instant::now();
    let conds = match Conditions::new(p, dynamics, cand) {
        Ok(c) => c,
        Err(e) => {
            let check = ConditionCheck {
                name: format!("E[B(x+)] ({e})"),
                sampled_min: f64::NEG_INFINITY,
                proved_lower_bound: None,
                proved: false,
                witness: None,
                boxes: 0,
            };
            return (
                Verification {
                    conditions: vec![check],
                    verified: false,
                    seconds: t0.elapsed().as_secs_f64(),
                },
                vec![Vec::new(); specs.len()],
            );
        }
    };
    let mut checks = Vec::new();
    let mut points = Vec::new();
    for s in specs {
        let c = check(&conds, s, opts);
        checks.push(c.check);
        points.push(c.points);
    }
    (
        Verification {
            verified: checks.iter().all(|c| c.proved),
            conditions: checks,
            seconds: t0.elapsed().as_secs_f64(),
        },
        points,
    )
}
