//! The exponential barrier form: `B(x) = exp(q(x))` with `q` a separable convex quadratic
//! `q(x) = Σ_k (α_k x_k² + b_k x_k) + γ` (`α_k > 0`), printed as the polynomial `q` (the
//! certificate's `barrier_text`; `B` itself is `exp` of it).
//!
//! It produces Definition 3.2's constants with `β = 1` and feeds Theorem 3.3 (eq. 3.7) like
//! the SOS form: `η` bounds `B` on `X0`, `B ≥ 1` on `Xu`, and on the decrease domain × `W` × `D`
//! `E[B(x⁺)] ≤ κ̄ B(x) + c̄` (`ρ̄ = 0`: the internal inputs range over all of `W`, as the
//! stopped-process union bound of docs/soundness.md needs).
//!
//! **The closed form.** The form applies when the closed loop is affine in Gaussian noise with
//! constant coefficients, each noise variable driving one state:
//! `x_k⁺ = M_k(x, w, d) + Σ_j σ_kj s_j`, `s_j ~ N(μ_j, τ_j²)` independent. Then
//! `x_k⁺ ~ N(m_k, V_k)` with `m_k = M_k + Σ_j σ_kj μ_j`, `V_k = Σ_j σ_kj² τ_j²`, independent
//! across `k`, and (the Gaussian moment generating function of a quadratic, for
//! `D_k = 1 − 2α_k V_k > 0`)
//!
//! `E[exp(α y² + b y)] = D^{-1/2} · exp((α m² + b m + b² V/2) / D)`,  `y ~ N(m, V)`,
//!
//! so `E[B(x⁺)] = K · exp(γ + Q(x, w, d))`, `K = Π_k D_k^{-1/2}`,
//! `Q = Σ_k (α_k m_k² + b_k m_k + b_k² V_k/2)/D_k`. The decrease condition divided by
//! `B(x) > 0` is the elementary inequality
//!
//! `κ̄ + c̄ · exp(−γ − q₀(x)) − K · exp(Q(x, w, d) − q₀(x)) ≥ 0`,   `q₀ = q − γ`,
//!
//! proved by interval branch and bound on a tape (`smallgain_verify::prove_tape_at_least`,
//! outward-rounded `exp` and `sqrt`), every constant (`α_k`, `b_k`, `γ` as printed, `σ`, `μ`,
//! `τ` from the model, `κ̄`, `c̄`) entered exactly, `D_k > 0` proved first. Dividing by `B` keeps
//! every term bounded (no overflow of `exp` far from the centre).
//!
//! **The other obligations.** `q` is convex, so `max_{X0} B` is attained at a vertex of each
//! `X0` piece: `η` is the largest rigorous upper bound of `exp(q)` over the vertices (a
//! function of the printed `q`, recomputed by `verify`). `B ≥ 1` on `Xu` is `q ≥ 0` there
//! (polynomial branch and bound). Outside `X`: `q ≥ 0` on `ℝⁿ \ X` gives event (i) "reach `Xu`
//! or leave `X`" ([`crate::exit`]); otherwise event (ii) holds for free, since `B > 0`
//! everywhere. The controller is proved to stay in `U` on the decrease domain.
//!
//! Noise that is not Gaussian, noise entering with a state-dependent coefficient or in two
//! states, non-polynomial dynamics and state sets with inequalities are refused
//! ([`ExpError::NotApplicable`]); the portfolio then uses the other forms.

pub mod certificate;
pub mod search;

use crate::certificate::{Certificate, CertificateMethod, ConditionCheck, Verification};
use crate::kushner::{kushner_bound, KushnerBound};
use crate::problem::{CsbcProblem, Piece};
use crate::sum_to_max::{nominal, MaxForm, SumForm};
use crate::synthesis::gain_of;
use crate::verify::{check, Condition};
use smallgain_poly::{point, Distribution, Func, IntervalPoly, Monomial, Poly, Var};
use smallgain_verify::{prove_tape_at_least, Node, Tape, TapeBnbOptions, TapeBuilder, TapeVerdict};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Branch-and-bound budget of the decrease condition (the same in `run` and `verify`, so the
/// re-proof is the same computation).
pub const EXP_MAX_BOXES: usize = 200_000;

/// Why the exponential form does not apply, or found nothing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExpError {
    /// The problem is outside what the form handles.
    #[error("exp form: {0}")]
    NotApplicable(String),
    /// No candidate was proved.
    #[error("exp form: no certificate proved ({0})")]
    NotFound(String),
}

fn na(s: impl Into<String>) -> ExpError {
    ExpError::NotApplicable(s.into())
}

/// One Gaussian noise term `σ·s` of a state's update, `s ~ N(mean, std²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseTerm {
    /// `σ`: the constant coefficient of `s` in the dynamics.
    pub coef: f64,
    /// Mean of `s`.
    pub mean: f64,
    /// Standard deviation of `s`.
    pub std: f64,
}

/// The closed loop split as `x_k⁺ = drift_k(x, w, d) + Σ σ s` (Gaussian, independent across
/// states).
#[derive(Clone, Debug)]
pub struct GaussianLoop {
    /// `M_k`: the noise-free part, controller substituted, per state.
    pub drift: Vec<Poly>,
    /// The noise terms of each state.
    pub noise: Vec<Vec<NoiseTerm>>,
}

impl GaussianLoop {
    /// `V_k = Σ σ² τ²` in floats (for the search; the proof recomputes it on intervals).
    pub fn variance(&self, k: usize) -> f64 {
        self.noise[k].iter().map(|t| (t.coef * t.std).powi(2)).sum()
    }

    /// `m_k = M_k + Σ σ μ` at a point, in floats.
    pub fn mean_at(&self, k: usize, point: &HashMap<Var, f64>) -> f64 {
        let m = self.drift[k].eval(point).unwrap_or(f64::NAN);
        m + self.noise[k].iter().map(|t| t.coef * t.mean).sum::<f64>()
    }
}

/// Splits the closed loop of `p` under `controller` into drift and Gaussian noise, or says why
/// the closed form does not apply.
pub fn gaussian_loop(p: &CsbcProblem, controller: &[Poly]) -> Result<GaussianLoop, ExpError> {
    if !p.is_polynomial() {
        return Err(na("the dynamics are not polynomial"));
    }
    if controller.len() != p.inputs.len() {
        return Err(na(format!(
            "{} controller components for {} inputs",
            controller.len(),
            p.inputs.len()
        )));
    }
    if !p.state_ineqs.is_empty() {
        return Err(na("the state set has inequalities (boxes only)"));
    }
    let subs: HashMap<Var, Poly> = p
        .inputs
        .iter()
        .copied()
        .zip(controller.iter().cloned())
        .collect();
    let mut used: HashMap<Var, usize> = HashMap::new();
    let mut drift = Vec::new();
    let mut noise = Vec::new();
    for (k, f) in p.dynamics.iter().enumerate() {
        let f = f.compose(&subs);
        let mut m = Poly::zero();
        let mut terms = Vec::new();
        for (mono, &c) in f.terms() {
            let hit = p.noise.iter().find(|(v, _)| mono.exponent(*v) > 0);
            let Some((v, dist)) = hit else {
                m.add_term(mono.clone(), &c, 1.0);
                continue;
            };
            if *mono != Monomial::var(*v) {
                return Err(na(format!(
                    "noise `{}` enters `{}⁺` through `{mono}`: the closed form needs the \
                     dynamics affine in the noise with constant coefficients",
                    v.name(),
                    p.states[k].name()
                )));
            }
            if used.insert(*v, k).is_some_and(|j| j != k) {
                return Err(na(format!(
                    "noise `{}` drives two states (the closed form takes independent \
                     coordinates)",
                    v.name()
                )));
            }
            let (mean, std) = match *dist {
                Distribution::StandardNormal => (0.0, 1.0),
                Distribution::Normal { mean, std } => (mean, std),
                ref other => {
                    return Err(na(format!(
                        "noise `{}` has distribution {other}: the closed-form moment \
                         generating function is for Gaussian noise",
                        v.name()
                    )))
                }
            };
            terms.push(NoiseTerm { coef: c, mean, std });
        }
        drift.push(m);
        noise.push(terms);
    }
    Ok(GaussianLoop { drift, noise })
}

/// The printed exponent read back: `q = Σ_k (α_k x_k² + b_k x_k) + γ`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quadratic {
    /// `α_k` per state (all `> 0`).
    pub alpha: Vec<f64>,
    /// `b_k` per state.
    pub b: Vec<f64>,
    /// `γ`.
    pub gamma: f64,
}

impl Quadratic {
    /// Reads a separable convex quadratic over `states` from `q`.
    pub fn of(q: &Poly, states: &[Var]) -> Result<Quadratic, ExpError> {
        let n = states.len();
        let (mut alpha, mut b, mut gamma) = (vec![0.0; n], vec![0.0; n], 0.0);
        for (m, &c) in q.terms() {
            if !c.is_finite() {
                return Err(na(format!("coefficient {c} of q is not finite")));
            }
            if m.is_one() {
                gamma = c;
                continue;
            }
            let pairs = m.pairs();
            let k = match pairs {
                [(v, _)] => states.iter().position(|s| s == v),
                _ => None,
            };
            match (k, pairs.first().map(|p| p.1)) {
                (Some(k), Some(1)) => b[k] = c,
                (Some(k), Some(2)) => alpha[k] = c,
                _ => {
                    return Err(na(format!(
                        "q has the term `{m}`: the form takes a separable quadratic in the states"
                    )))
                }
            }
        }
        if let Some(k) = alpha.iter().position(|a| a.is_nan() || *a <= 0.0) {
            return Err(na(format!(
                "q's coefficient of {}² is {} (the form needs it > 0)",
                states[k].name(),
                alpha[k]
            )));
        }
        Ok(Quadratic { alpha, b, gamma })
    }
}

/// The tape variables: states, internal inputs, uncertain parameters (in that order).
fn tape_vars(p: &CsbcProblem) -> Vec<Var> {
    let mut v = p.states.clone();
    v.extend(p.internal.iter().copied());
    v.extend(p.uncertain.iter().copied());
    v
}

/// `(lo, hi)` of each tape variable on `piece × W × D`.
fn tape_domain(p: &CsbcProblem, piece: &Piece, vars: &[Var]) -> Result<Vec<(f64, f64)>, ExpError> {
    vars.iter()
        .map(|v| {
            let n = v.name();
            [piece, &p.w_box, &p.d_box]
                .iter()
                .find_map(|b| b.bounds.iter().find(|x| x.0 == n))
                .map(|x| (x.1, x.2))
                .filter(|(lo, hi)| lo.is_finite() && hi.is_finite())
                .ok_or_else(|| na(format!("`{n}` has no bounded range on the decrease domain")))
        })
        .collect()
}

struct Builder<'a> {
    t: TapeBuilder,
    vars: &'a [Var],
    nodes: Vec<Node>,
}

impl<'a> Builder<'a> {
    fn new(vars: &'a [Var]) -> Self {
        let mut t = TapeBuilder::new(vars.len().max(1));
        let nodes = (0..vars.len()).map(|i| t.var(i)).collect();
        Builder { t, vars, nodes }
    }
    fn poly(&mut self, p: &Poly) -> Result<Node, ExpError> {
        let (vars, nodes) = (self.vars, &self.nodes);
        self.t
            .poly(p, &|v| vars.iter().position(|w| *w == v).map(|i| nodes[i]))
            .map_err(|e| na(format!("tape: {e}")))
    }
    /// `1 − 2 α V_k` on intervals, and `V_k`.
    fn d_and_v(&mut self, alpha: f64, noise: &[NoiseTerm]) -> (Node, Node) {
        let mut parts = Vec::new();
        for t in noise {
            let c = self.t.constant(t.coef);
            let s = self.t.constant(t.std);
            let cs = self.t.mul(c, s);
            parts.push(self.t.pow(cs, 2));
        }
        let v = self.t.sum(&parts);
        let two_a = self.t.constant(2.0 * alpha);
        let tav = self.t.mul(two_a, v);
        let one = self.t.constant(1.0);
        (self.t.sub(one, tav), v)
    }
}

/// Proves `1 − 2 α_k V_k ≥ 1e-12` for every state (so `D_k^{-1/2}` is a real number and no
/// interval operation below sees an empty argument).
fn prove_d_positive(q: &Quadratic, lp: &GaussianLoop) -> bool {
    let none: [Var; 0] = [];
    (0..q.alpha.len()).all(|k| {
        let mut b = Builder::new(&none);
        let (d, _) = b.d_and_v(q.alpha[k], &lp.noise[k]);
        let tape = b.t.finish(d);
        matches!(
            prove_tape_at_least(&tape, &[(0.0, 0.0)], 1e-12, &TapeBnbOptions::default()),
            TapeVerdict::Proved { .. }
        )
    })
}

/// The tape of `κ̄ + c̄·exp(−γ − q₀) − K·exp(Q − q₀)` over [`tape_vars`].
fn decrease_tape(
    p: &CsbcProblem,
    q: &Quadratic,
    lp: &GaussianLoop,
    kappa_bar: f64,
    c_bar: f64,
) -> Result<Tape, ExpError> {
    let vars = tape_vars(p);
    let mut b = Builder::new(&vars);
    let mut q0 = Poly::zero();
    for (k, s) in p.states.iter().enumerate() {
        let x = Poly::var(*s);
        q0 = &q0 + &(&x.pow(2).scale(q.alpha[k]) + &x.scale(q.b[k]));
    }
    let q0n = b.poly(&q0)?;
    let mut qsum = Vec::new();
    let mut k_fac = b.t.constant(1.0);
    for k in 0..p.states.len() {
        let (d, v) = b.d_and_v(q.alpha[k], &lp.noise[k]);
        let mut m = b.poly(&lp.drift[k])?;
        for t in &lp.noise[k] {
            let c = b.t.constant(t.coef);
            let mu = b.t.constant(t.mean);
            let cm = b.t.mul(c, mu);
            m = b.t.add(m, cm);
        }
        let a = b.t.constant(q.alpha[k]);
        let bk = b.t.constant(q.b[k]);
        let m2 = b.t.pow(m, 2);
        let am2 = b.t.mul(a, m2);
        let bm = b.t.mul(bk, m);
        let bb = b.t.mul(bk, bk);
        let bbv = b.t.mul(bb, v);
        let half = b.t.constant(0.5);
        let hbv = b.t.mul(half, bbv);
        let num0 = b.t.add(am2, bm);
        let num = b.t.add(num0, hbv);
        qsum.push(b.t.div(num, d));
        let sd = b.t.call(Func::Sqrt, d);
        k_fac = b.t.div(k_fac, sd);
    }
    let qn = b.t.sum(&qsum);
    let e1 = b.t.sub(qn, q0n);
    let ex1 = b.t.call(Func::Exp, e1);
    let lhs = b.t.mul(k_fac, ex1);
    let g = b.t.constant(-q.gamma);
    let e2 = b.t.sub(g, q0n);
    let ex2 = b.t.call(Func::Exp, e2);
    let cb = b.t.constant(c_bar);
    let rhs2 = b.t.mul(cb, ex2);
    let kb = b.t.constant(kappa_bar);
    let rhs = b.t.add(kb, rhs2);
    let root = b.t.sub(rhs, lhs);
    Ok(b.t.finish(root))
}

fn tape_check(name: String, v: &TapeVerdict, vars: &[Var]) -> ConditionCheck {
    let (sampled_min, lower, witness, boxes) = match v {
        TapeVerdict::Proved {
            boxes,
            min_lower_bound,
        } => (*min_lower_bound, Some(*min_lower_bound), None, *boxes),
        TapeVerdict::Refuted {
            counterexamples,
            boxes,
        } => {
            let c = counterexamples.first();
            (
                c.map_or(f64::NEG_INFINITY, |c| c.upper_bound),
                None,
                c.map(|c| {
                    vars.iter()
                        .map(|v| v.name())
                        .zip(c.point.iter().copied())
                        .collect()
                }),
                *boxes,
            )
        }
        TapeVerdict::Undecided {
            boxes,
            worst_lower_bound,
            ..
        } => (*worst_lower_bound, None, None, *boxes),
    };
    ConditionCheck {
        name,
        sampled_min,
        proved_lower_bound: lower,
        proved: lower.is_some(),
        witness,
        boxes,
    }
}

/// `η`: the largest rigorous upper bound of `exp(q)` over the vertices of the `X0` pieces (the
/// maximum of a convex function on a box is at a vertex). `None` if an `X0` piece is unbounded.
pub fn eta_of(p: &CsbcProblem, q: &Poly) -> Option<f64> {
    let states = &p.states;
    let mut b = Builder::new(states);
    let qn = b.poly(q).ok()?;
    let e = b.t.call(Func::Exp, qn);
    let neg = b.t.neg(e);
    let tape = b.t.finish(neg);
    let mut eta: f64 = 0.0;
    for piece in &p.initial {
        let sides: Vec<(f64, f64)> = states
            .iter()
            .map(|v| {
                piece
                    .bounds
                    .iter()
                    .find(|x| x.0 == v.name())
                    .map(|x| (x.1, x.2))
            })
            .collect::<Option<_>>()?;
        if sides
            .iter()
            .any(|(lo, hi)| !(lo.is_finite() && hi.is_finite()))
        {
            return None;
        }
        for corner in 0..(1u64 << sides.len()) {
            let point: Vec<(f64, f64)> = sides
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let v = if corner >> i & 1 == 1 { s.1 } else { s.0 };
                    (v, v)
                })
                .collect();
            match prove_tape_at_least(&tape, &point, f64::MIN, &TapeBnbOptions::default()) {
                TapeVerdict::Proved {
                    min_lower_bound, ..
                } if min_lower_bound.is_finite() => eta = eta.max(-min_lower_bound),
                _ => return None,
            }
        }
    }
    Some(eta)
}

/// The decrease conditions (one per decrease piece) for `κ̄`, `c̄`.
pub fn prove_decrease(
    p: &CsbcProblem,
    q: &Quadratic,
    lp: &GaussianLoop,
    (kappa_bar, c_bar): (f64, f64),
    max_boxes: usize,
) -> Result<Vec<ConditionCheck>, ExpError> {
    let vars = tape_vars(p);
    let tape = decrease_tape(p, q, lp, kappa_bar, c_bar)?;
    let opts = TapeBnbOptions {
        max_boxes: max_boxes.min(EXP_MAX_BOXES),
        ..TapeBnbOptions::default()
    };
    let mut out = Vec::new();
    for (i, piece) in p.decrease_domain.iter().enumerate() {
        let dom = tape_domain(p, piece, &vars)?;
        let v = prove_tape_at_least(&tape, &dom, 0.0, &opts);
        out.push(tape_check(
            format!("decrease[{i}]: κ̄·B + c̄ − E[B⁺] ≥ 0 (closed-form Gaussian MGF)"),
            &v,
            &vars,
        ));
    }
    Ok(out)
}

/// Every obligation of an exponential certificate with exponent `q`, controller, `κ̄` and
/// `c̄`; returns the verification and the recomputed `η`. This is what `verify` and the
/// re-proof of a received result run.
pub fn prove_exp(
    p: &CsbcProblem,
    q: &Poly,
    controller: &[Poly],
    kappa_bar: f64,
    c_bar: f64,
) -> Result<(Verification, f64), ExpError> {
    prove_exp_within(p, q, controller, (kappa_bar, c_bar), EXP_MAX_BOXES)
}

/// [`prove_exp`] with at most `max_boxes` (≤ [`EXP_MAX_BOXES`]) boxes per decrease proof: the
/// search's budget. The branch and bound is deterministic and explores boxes in the same
/// order whatever its budget, so what the search proves, `verify` proves with the same boxes.
pub fn prove_exp_within(
    p: &CsbcProblem,
    q: &Poly,
    controller: &[Poly],
    (kappa_bar, c_bar): (f64, f64),
    max_boxes: usize,
) -> Result<(Verification, f64), ExpError> {
    let t0 = Instant::now();
    let lp = gaussian_loop(p, controller)?;
    let quad = Quadratic::of(q, &p.states)?;
    let limit = Duration::from_secs(600);
    let mut conditions = Vec::new();
    let ok_d = prove_d_positive(&quad, &lp);
    conditions.push(ConditionCheck {
        name: "1 − 2α_k V_k > 0 (the MGF is finite)".into(),
        sampled_min: if ok_d { 0.0 } else { -1.0 },
        proved_lower_bound: ok_d.then_some(0.0),
        proved: ok_d,
        witness: None,
        boxes: 1,
    });
    let eta = eta_of(p, q).ok_or_else(|| na("X0 is unbounded or exp(q) overflows on it"))?;
    let range_ok = (0.0..1.0).contains(&kappa_bar) && c_bar >= 0.0 && c_bar.is_finite();
    conditions.push(ConditionCheck {
        name: "0 ≤ κ̄ < 1, c̄ ≥ 0".into(),
        sampled_min: if range_ok { 0.0 } else { -1.0 },
        proved_lower_bound: range_ok.then_some(0.0),
        proved: range_ok,
        witness: None,
        boxes: 0,
    });
    if ok_d && range_ok {
        conditions.extend(prove_decrease(
            p,
            &quad,
            &lp,
            (kappa_bar, c_bar),
            max_boxes,
        )?);
    }
    for (i, piece) in p.unsafe_pieces.iter().enumerate() {
        conditions.push(check(
            &Condition {
                name: format!("unsafe[{i}]: q ≥ 0 (B ≥ β = 1)"),
                poly: IntervalPoly::from_poly(q),
                domain: piece.vars(),
            },
            limit,
        ));
    }
    for piece in &p.decrease_domain {
        for (j, ((name, lo, hi), u)) in p.u_box.bounds.iter().zip(controller).enumerate() {
            // Formed in outward-rounded interval arithmetic, like every verifier condition.
            let ui = IntervalPoly::from_poly(u);
            for (side, poly) in [
                ("≥", ui.sub(&IntervalPoly::constant(point(*lo)))),
                ("≤", IntervalPoly::constant(point(*hi)).sub(&ui)),
            ] {
                conditions.push(check(
                    &Condition {
                        name: format!("input[{j}]: {name} {side} bound on the decrease domain"),
                        poly,
                        domain: piece.vars(),
                    },
                    limit,
                ));
            }
        }
    }
    let mut exit = crate::exit::exit_checks(p, q, 0.0, 600.0);
    if !exit.iter().all(|c| c.proved) {
        exit = vec![ConditionCheck {
            name: "exit (ii): B = exp(q) > 0 everywhere".into(),
            sampled_min: 0.0,
            proved_lower_bound: Some(0.0),
            proved: true,
            witness: None,
            boxes: 0,
        }];
    }
    conditions.extend(exit);
    let verified = conditions.iter().all(|c| c.proved);
    Ok((
        Verification {
            conditions,
            verified,
            seconds: t0.elapsed().as_secs_f64(),
        },
        eta,
    ))
}

/// The max form the certificate carries (Lemma 6.1's direct conversion at `π = ½`, `δ̄ = 1`;
/// `ρ̄ = 0`, so no gain), as `verify` recomputes it.
fn max_form_of(s: SumForm) -> MaxForm {
    nominal(s).unwrap_or(MaxForm::PLACEHOLDER)
}

/// Theorem 3.3 for the form's constants (`β = 1`).
pub fn exp_bound(p: &CsbcProblem, eta: f64, s: &SumForm) -> KushnerBound {
    kushner_bound(eta, 1.0, s.c_bar, s.kappa_bar, Some(p.horizon))
}

/// An exponential certificate in the shape the report and `verify` read: method `exp`, the
/// barrier text the exponent `q`, `β = 1`, `α = 0`, `ρ̄ = 0`.
pub fn exp_certificate(
    p: &CsbcProblem,
    q: Poly,
    controller: Vec<Poly>,
    (kappa_bar, c_bar): (f64, f64),
    verification: Verification,
    eta: f64,
) -> Certificate {
    let sum_form = SumForm {
        kappa_bar,
        rho_bar: 0.0,
        c_bar,
    };
    let max_form = max_form_of(sum_form);
    let bound = if verification.verified {
        exp_bound(p, eta, &sum_form)
    } else {
        kushner_bound(1.0, 1.0, 0.0, 0.0, None)
    };
    Certificate {
        subsystem: p.index,
        barrier_text: q.to_string(),
        barrier: q,
        centring: Vec::new(),
        barrier_centred_text: String::new(),
        barrier_centred: Poly::zero(),
        controller_text: controller.iter().map(|u| u.to_string()).collect(),
        controller,
        eta,
        beta: 1.0,
        alpha: 0.0,
        sum_form,
        gain: gain_of(max_form.rho, 0.0),
        max_form,
        bound,
        solver: crate::certificate::SolverEvidence::none(certificate::EXP_SOLVER),
        certified_event: crate::exit::event_from(p, CertificateMethod::Exp, &verification),
        verification,
        method: CertificateMethod::Exp,
        cegis: None,
        sdp: None,
        tube: None,
        grid: None,
    }
}

/// Re-proves a received or stored exponential certificate from its printed exponent,
/// controller, `κ̄` and `c̄`, and replaces every other field by its recomputation; an error if a
/// condition fails or the stored bound is below the recomputed one.
pub fn reprove_exp(p: &CsbcProblem, c: &mut Certificate) -> Result<(), String> {
    let (ver, eta) = prove_exp(
        p,
        &c.barrier,
        &c.controller,
        c.sum_form.kappa_bar,
        c.sum_form.c_bar,
    )
    .map_err(|e| e.to_string())?;
    if !ver.verified {
        return Err(ver
            .first_failure("violated at")
            .unwrap_or_else(|| "no condition was checked".into()));
    }
    let canon = exp_certificate(
        p,
        c.barrier.clone(),
        c.controller.clone(),
        (c.sum_form.kappa_bar, c.sum_form.c_bar),
        ver,
        eta,
    );
    if c.bound.value.is_nan()
        || c.bound.value < canon.bound.value
        || c.eta != canon.eta
        || c.beta != 1.0
    {
        return Err(format!(
            "exp form: stored bound {:e} / η {:e} / β {} are not the recomputed {:e} / {:e} / 1",
            c.bound.value, c.eta, c.beta, canon.bound.value, canon.eta
        ));
    }
    *c = Certificate {
        controller_text: c.controller_text.clone(),
        ..canon
    };
    Ok(())
}
