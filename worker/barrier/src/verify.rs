//! Independent verification of a certificate, in user units, without the SDP solver: every
//! condition of Definition 3.2 as a polynomial inequality on a box, checked pointwise (dense
//! sampling plus local refinement) and proved by interval branch and bound. The expectation
//! `E[B(f(x, u(x), w))]` is computed exactly from the noise moments.

use super::certificate::{Certificate, ConditionCheck, Verification};
use super::lemma61::indexed;
use super::problem::{CsbcProblem, Piece};
use smallgain_poly::{expectation, Poly, Var};
use smallgain_verify::{prove_at_least, sample_min, BnbOptions, BoxDomain, Verdict};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// One condition `poly ≥ 0` on a box.
pub struct Condition {
    /// Name.
    pub name: String,
    /// The polynomial that must be non-negative.
    pub poly: Poly,
    /// The box.
    pub domain: Vec<(Var, f64, f64)>,
}

fn product(pieces: &[&Piece]) -> Vec<(Var, f64, f64)> {
    pieces.iter().flat_map(|p| p.vars()).collect()
}

/// The conditions a certificate must satisfy (sos1–sos4 and the input set).
pub fn conditions(p: &CsbcProblem, c: &Certificate) -> Vec<Condition> {
    let b = &c.barrier;
    let mut out = Vec::new();
    let hh = p.outputs.iter().fold(Poly::zero(), |a, h| &a + &h.pow(2));
    let nd = p.decrease_domain.len();
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        out.push(Condition {
            name: indexed("sos1", k, nd),
            poly: b - &hh.scale(c.alpha),
            domain: piece.vars(),
        });
    }
    for (k, piece) in p.initial.iter().enumerate() {
        out.push(Condition {
            name: indexed("sos2", k, p.initial.len()),
            poly: &Poly::constant(c.eta) - b,
            domain: piece.vars(),
        });
    }
    for (k, piece) in p.unsafe_pieces.iter().enumerate() {
        out.push(Condition {
            name: indexed("sos3", k, p.unsafe_pieces.len()),
            poly: b - &Poly::constant(c.beta),
            domain: piece.vars(),
        });
    }
    // sos4 with the controller substituted: κ̄B + ρ̄‖w‖²/p + c̄ − E[B(f(x, K(x), w, d, s))].
    let ksub: HashMap<Var, Poly> = p
        .inputs
        .iter()
        .copied()
        .zip(c.controller.iter().cloned())
        .collect();
    let next: HashMap<Var, Poly> = p
        .states
        .iter()
        .copied()
        .zip(p.dynamics.iter().map(|f| f.compose(&ksub)))
        .collect();
    let bf = b.compose(&next);
    let ebf = expectation(&bf, &p.noise).unwrap_or(bf);
    let pdim = p.internal.len().max(1) as f64;
    let ww = p
        .internal
        .iter()
        .fold(Poly::zero(), |a, &w| &a + &Poly::var(w).pow(2))
        .scale(1.0 / pdim);
    let s = c.sum_form;
    let sos4 = &(&(&b.scale(s.kappa_bar) + &ww.scale(s.rho_bar)) + &Poly::constant(s.c_bar)) - &ebf;
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        out.push(Condition {
            name: indexed("sos4", k, nd),
            poly: sos4.clone(),
            domain: product(&[piece, &p.w_box, &p.d_box]),
        });
    }
    for ((u, ku), (_, lo, hi)) in p.inputs.iter().zip(&c.controller).zip(&p.u_box.bounds) {
        for (k, piece) in p.decrease_domain.iter().enumerate() {
            out.push(Condition {
                name: indexed(&format!("{u} >= {lo}"), k, nd),
                poly: ku - &Poly::constant(*lo),
                domain: piece.vars(),
            });
            out.push(Condition {
                name: indexed(&format!("{u} <= {hi}"), k, nd),
                poly: &Poly::constant(*hi) - ku,
                domain: piece.vars(),
            });
        }
    }
    out
}

/// Checks one condition: sampling, then branch and bound.
pub fn check(cond: &Condition, time_limit: Duration) -> ConditionCheck {
    let fail = |why: String| ConditionCheck {
        name: format!("{} ({why})", cond.name),
        sampled_min: f64::NEG_INFINITY,
        proved_lower_bound: None,
        proved: false,
        witness: None,
        boxes: 0,
    };
    let domain = match BoxDomain::new(cond.domain.clone()) {
        Ok(d) => d,
        Err(e) => return fail(e.to_string()),
    };
    let grid = match domain.dim() {
        0 | 1 => 201,
        2 => 41,
        3 => 17,
        _ => 9,
    };
    let sampled = match sample_min(&cond.poly, &domain, grid, true) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let opts = BnbOptions {
        time_limit: Some(time_limit),
        ..Default::default()
    };
    let verdict = match prove_at_least(&cond.poly, &domain, 0.0, &opts) {
        Ok(v) => v,
        Err(e) => return fail(e.to_string()),
    };
    let (proved, lb, witness, boxes) = match verdict {
        Verdict::Proved {
            boxes,
            min_lower_bound,
        } => (true, Some(min_lower_bound), None, boxes),
        Verdict::Refuted { point, .. } => (false, None, Some(point), 0),
        Verdict::Undecided { boxes, .. } => (false, None, None, boxes),
    };
    let witness = witness.or_else(|| (sampled.min_value < 0.0).then(|| sampled.argmin.clone()));
    ConditionCheck {
        name: cond.name.clone(),
        sampled_min: sampled.min_value,
        proved_lower_bound: lb,
        proved: proved && sampled.min_value >= 0.0,
        witness,
        boxes,
    }
}

/// Verifies every condition of a certificate.
pub fn verify(p: &CsbcProblem, c: &Certificate) -> Verification {
    let t0 = Instant::now();
    let conds = conditions(p, c);
    let checks: Vec<ConditionCheck> = conds
        .iter()
        .map(|k| check(k, Duration::from_secs(20)))
        .collect();
    Verification {
        verified: checks.iter().all(|c| c.proved),
        conditions: checks,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
