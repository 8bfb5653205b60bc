//! Independent verification of a certificate, in user units, without the SDP solver: every
//! condition of Definition 3.2 ([`crate::definition32`]) as a polynomial inequality on a box,
//! checked pointwise (a tensor grid whose lowest local minima are polished by Newton steps,
//! `tighten/sample.rs`; only a candidate and the reported sampled minimum) and proved by
//! interval branch and bound (the proof). The expectation `E[B(f(x, u(x), w))]` is computed
//! exactly from the noise moments.
//!
//! A certificate with a centring ([`crate::centring`]) is verified in its centred coordinates:
//! the problem is rewritten there ([`centred`]) and `B(z)` is taken from its printed centred
//! text, so the high-degree coefficients that proofs see are of order one.

use super::centring::{centred_poly, centred_problem};
use super::certificate::{Certificate, ConditionCheck, Verification};
use super::definition32::{self, required, Kind, Pieces};
use super::problem::{CsbcProblem, Piece};
use super::tighten::grid_for;
use smallgain_poly::{expectation, point, IntervalPoly, Poly, Var};
use smallgain_verify::{prove_enclosed_at_least, sample_min, BnbOptions, BoxDomain, Verdict};
use std::collections::HashMap;
use std::convert::Infallible;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One condition `poly ≥ 0` on a box, for every polynomial in the coefficient box of `poly`
/// (the condition as formed in outward-rounded interval arithmetic: it contains the exact
/// real-arithmetic condition polynomial).
pub struct Condition {
    /// Name.
    pub name: String,
    /// The polynomial that must be non-negative, enclosed coefficient by coefficient.
    pub poly: IntervalPoly,
    /// The box.
    pub domain: Vec<(Var, f64, f64)>,
}

fn product(pieces: &[&Piece]) -> Vec<(Var, f64, f64)> {
    pieces.iter().flat_map(|p| p.vars()).collect()
}

/// The pieces of a certificate as interval polynomials in the certificate's coordinates (the
/// centred ones `z`, if it has a centring), formed from the **user-unit** problem and the
/// printed polynomials by outward-rounded arithmetic: the states `x = c + h z`, the controller
/// `K(c + h z)`, the dynamics `z⁺ = (f(c + h z, K, w, d, s) − c)/h`, `B(z⁺)`, the noise moments
/// and the constants all enclosed. The printed `B(z)` and `K(x)` (their `f64` coefficients)
/// and the parsed dynamics are the exact objects the certificate speaks of.
struct EnclosedPieces<'a> {
    p: &'a CsbcProblem,
    c: &'a Certificate,
    /// `B` in the certificate's coordinates.
    barrier: IntervalPoly,
    /// `K_j(c + h z)`.
    controller: Vec<IntervalPoly>,
    /// `x_k ↦ c_k + h_k z_k` (empty without a centring).
    to_user: HashMap<Var, IntervalPoly>,
}

impl<'a> EnclosedPieces<'a> {
    fn new(p: &'a CsbcProblem, c: &'a Certificate) -> Self {
        let to_user: HashMap<Var, IntervalPoly> = c
            .centring
            .iter()
            .map(|a| {
                let z = Var::new(&a.state);
                let x = IntervalPoly::var(z)
                    .scale(point(a.half_width))
                    .add(&IntervalPoly::constant(point(a.centre)));
                (z, x)
            })
            .collect();
        let barrier = if c.centring.is_empty() {
            &c.barrier
        } else {
            &c.barrier_centred
        };
        let controller = c
            .controller
            .iter()
            .map(|k| IntervalPoly::from_poly(k).compose(&to_user))
            .collect();
        EnclosedPieces {
            p,
            c,
            barrier: IntervalPoly::from_poly(barrier),
            controller,
            to_user,
        }
    }

    /// `E[B(z⁺)]` with `z⁺_k = (f_k(c + h z, K(z), w, d, s) − c_k)/h_k`.
    fn expected_next(&self) -> IntervalPoly {
        let mut subs = self.to_user.clone();
        for (&u, k) in self.p.inputs.iter().zip(&self.controller) {
            subs.insert(u, k.clone());
        }
        let next: HashMap<Var, IntervalPoly> = self
            .p
            .states
            .iter()
            .zip(&self.p.dynamics)
            .map(|(&x, f)| {
                let fx = IntervalPoly::from_poly(f).compose(&subs);
                let z = match self.c.centring.iter().find(|a| a.state == x.name()) {
                    Some(a) => fx
                        .sub(&IntervalPoly::constant(point(a.centre)))
                        .scale(point(1.0) / point(a.half_width)),
                    None => fx,
                };
                (x, z)
            })
            .collect();
        let bf = self.barrier.compose(&next);
        bf.expectation(&self.p.noise).unwrap_or(bf)
    }
}

impl Pieces for EnclosedPieces<'_> {
    type Expr = IntervalPoly;
    type Error = Infallible;
    fn barrier(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(self.barrier.clone())
    }
    fn eta(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(IntervalPoly::constant(point(self.c.eta)))
    }
    fn beta(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(IntervalPoly::constant(point(self.c.beta)))
    }
    fn alpha_hh(&mut self) -> Result<IntervalPoly, Infallible> {
        let hh = self.p.outputs.iter().fold(IntervalPoly::zero(), |a, h| {
            a.add(&IntervalPoly::from_poly(h).compose(&self.to_user).pow(2))
        });
        Ok(hh.scale(point(self.c.alpha)))
    }
    fn kappa_b(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(self.barrier.scale(point(self.c.sum_form.kappa_bar)))
    }
    fn rho_ww(&mut self) -> Result<IntervalPoly, Infallible> {
        let p = self.p;
        let pdim = p.internal.len().max(1) as f64;
        let ww = p.internal.iter().fold(IntervalPoly::zero(), |a, &w| {
            a.add(&IntervalPoly::var(w).pow(2))
        });
        Ok(ww.scale(point(self.c.sum_form.rho_bar) / point(pdim)))
    }
    fn c_bar(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(IntervalPoly::constant(point(self.c.sum_form.c_bar)))
    }
    /// `E[B(f(x, K(x), w, d, s))]`.
    fn expected_next(&mut self) -> Result<IntervalPoly, Infallible> {
        Ok(EnclosedPieces::expected_next(self))
    }
    fn input(&mut self, j: usize) -> Result<IntervalPoly, Infallible> {
        Ok(self.controller[j].clone())
    }
    fn input_low(&mut self, j: usize) -> Result<IntervalPoly, Infallible> {
        Ok(IntervalPoly::constant(point(self.p.u_box.bounds[j].1)))
    }
    fn input_high(&mut self, j: usize) -> Result<IntervalPoly, Infallible> {
        Ok(IntervalPoly::constant(point(self.p.u_box.bounds[j].2)))
    }
    fn add(&mut self, a: IntervalPoly, b: IntervalPoly) -> IntervalPoly {
        a.add(&b)
    }
    fn sub(&mut self, a: IntervalPoly, b: IntervalPoly) -> IntervalPoly {
        a.sub(&b)
    }
}

/// `E[B(f(x, K(x), w, d, s))]`, exactly from the noise moments (in the coordinates of `p`).
pub fn expected_next(p: &CsbcProblem, barrier: &Poly, controller: &[Poly]) -> Poly {
    let ksub: HashMap<Var, Poly> = p
        .inputs
        .iter()
        .copied()
        .zip(controller.iter().cloned())
        .collect();
    let next: HashMap<Var, Poly> = p
        .states
        .iter()
        .copied()
        .zip(p.dynamics.iter().map(|f| f.compose(&ksub)))
        .collect();
    let bf = barrier.compose(&next);
    expectation(&bf, &p.noise).unwrap_or(bf)
}

/// The conditions a certificate must satisfy ([`definition32::conditions`]: sos1–sos4 and the
/// input set, for the inputs the certificate has a controller for), formed rigorously
/// ([`EnclosedPieces`]) from the user-unit problem `p` and the certificate `c`, on the boxes of
/// `q` (`p` in the certificate's coordinates, [`centred`]; the boxes there are outward rounded).
pub fn conditions(p: &CsbcProblem, q: &CsbcProblem, c: &Certificate) -> Vec<Condition> {
    let mut pieces = EnclosedPieces::new(p, c);
    let mut polys: Vec<(Kind, IntervalPoly)> = Vec::new();
    let mut out = Vec::new();
    for d in definition32::conditions(q) {
        if let Kind::InputLow(j) | Kind::InputHigh(j) = d.kind {
            if j >= c.controller.len() {
                continue;
            }
        }
        let poly = match polys.iter().find(|(k, _)| *k == d.kind) {
            Some((_, poly)) => poly.clone(),
            None => {
                let Ok(poly) = required(d.kind, &mut pieces);
                polys.push((d.kind, poly.clone()));
                poly
            }
        };
        out.push(Condition {
            name: d.name.clone(),
            poly,
            domain: product(&d.boxes(q)),
        });
    }
    out
}

/// How many of the sampling grid's lowest local minima are polished (one basin's grid points
/// would all polish to the same point).
const SAMPLE_STARTS: usize = 5;

/// The lowest value of `poly` found on `domain` and where (float arithmetic, **not** a proof):
/// the tensor-grid sampler with Newton polish from the grid's lowest local minima
/// ([`crate::tighten::sample::lowest_point`]), or
/// the verifier's refined sampling ([`sample_min`]) where that sampler cannot run (a grid too
/// large, a value that is not finite).
fn sampled_lowest(poly: &Poly, domain: &BoxDomain) -> Result<(f64, Vec<(String, f64)>), String> {
    if let Some(l) =
        crate::tighten::sample::lowest_point(poly, domain.axes(), grid_for, SAMPLE_STARTS)
    {
        let at = domain
            .axes()
            .iter()
            .zip(&l.point)
            .map(|(a, &v)| (a.0.name(), v))
            .collect();
        return Ok((l.value, at));
    }
    let s = sample_min(poly, domain, grid_for(domain.dim()), true).map_err(|e| e.to_string())?;
    Ok((s.min_value, s.argmin))
}

/// Whether [`check`] samples (see [`leave_sampling_to_the_receiver`]).
static SAMPLING: AtomicBool = AtomicBool::new(true);

/// For a worker process, whose every result the receiver re-proves from its printed text
/// (`crate::reprove`: each condition checked again, its sampled minimum included, and the
/// sender's verification replaced by the receiver's): [`check`] no longer samples there,
/// `sampled_min` is NaN and the branch-and-bound proof alone decides, as it does everywhere
/// (the sampled minimum is reported, not proved). Never called where a verification is final:
/// in-process runs, the coordinator's re-proofs and `smallgain verify` keep sampling. The
/// sampling was some 40 % of a fixed room's verification.
pub fn leave_sampling_to_the_receiver() {
    SAMPLING.store(false, Ordering::Relaxed);
}

/// Checks one condition: sampling (candidates and the reported sampled minimum), then branch
/// and bound (the proof).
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
    let (mid, _) = cond.poly.split();
    let (sampled_min, argmin) = if SAMPLING.load(Ordering::Relaxed) {
        match sampled_lowest(&mid, &domain) {
            Ok(s) => s,
            Err(e) => return fail(e),
        }
    } else {
        (f64::NAN, Vec::new())
    };
    let opts = BnbOptions {
        time_limit: Some(time_limit),
        ..Default::default()
    };
    let verdict = match prove_enclosed_at_least(&cond.poly, &domain, 0.0, &opts) {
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
    let witness = witness.or_else(|| (sampled_min < 0.0).then_some(argmin));
    ConditionCheck {
        name: cond.name.clone(),
        sampled_min,
        proved_lower_bound: lb,
        // A NaN (not sampled) does not count against the proof.
        proved: proved && (sampled_min.is_nan() || sampled_min >= 0.0),
        witness,
        boxes,
    }
}

/// The problem and certificate the verification works on: for a certificate with a centring,
/// the centred problem with `B(z)` and the controller `K(c + h z)`; otherwise both as given.
pub fn centred(p: &CsbcProblem, c: &Certificate) -> (CsbcProblem, Certificate) {
    if c.centring.is_empty() {
        return (p.clone(), c.clone());
    }
    let q = centred_problem(p, &c.centring);
    let mut cc = c.clone();
    cc.barrier = c.barrier_centred.clone();
    cc.controller = c
        .controller
        .iter()
        .map(|k| centred_poly(k, &c.centring))
        .collect();
    (q, cc)
}

/// A point of the centred coordinates (`z`) in user units: `x = c + h·z` on every centred
/// state, the other coordinates (internal inputs, parameters) as they are. The conditions are
/// proved in centred coordinates; a witness is printed in the user's.
pub fn user_point(point: &mut [(String, f64)], centring: &[crate::centring::CentredAxis]) {
    for (name, v) in point.iter_mut() {
        if let Some(a) = centring.iter().find(|a| &a.state == name) {
            *v = a.centre + a.half_width * *v;
        }
    }
}

/// Verifies every condition of a certificate (in its centred coordinates, if it has them);
/// the witnesses of conditions it does not prove are given in user units ([`user_point`]).
pub fn verify(p: &CsbcProblem, c: &Certificate) -> Verification {
    let t0 = Instant::now();
    let (q, cc) = centred(p, c);
    let conds = conditions(p, &q, c);
    let mut checks: Vec<ConditionCheck> = conds
        .iter()
        .map(|k| check(k, Duration::from_secs(20)))
        .collect();
    checks.extend(crate::exit::exit_checks(&q, &cc.barrier, cc.beta, 20.0));
    for check in &mut checks {
        if let Some(w) = &mut check.witness {
            user_point(w, &c.centring);
        }
    }
    Verification {
        verified: checks.iter().all(|c| c.proved),
        conditions: checks,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
