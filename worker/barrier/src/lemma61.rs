//! Lemma 6.1 (sos1–sos4): the SOS program whose solution is a control sub-barrier certificate
//! `B` for one subsystem, with `β = 1` fixed by scaling. Every indeterminate is mapped to unit
//! coordinates before the program is built (interior-point solvers fail in raw units): the
//! states to the centred coordinates of [`crate::centring`] (`|z| ≤ 1` on the decrease domain,
//! where sos1 and sos4 live), the other indeterminates from their boxes to `[−1, 1]`. The
//! unsafe pieces are extended to infinity across the sides of `X`, so sos3 lives on half-lines.

use super::aggregate::{aggregate, Aggregation};
use super::centring::centring_of;
use super::definition32::{self, required, Family, Kind, Pieces};
use super::problem::{CsbcProblem, Piece};
use smallgain_poly::{expectation, AffExpr, BoxScaling, Coefficient, Monomial, Poly, PolyAff, Var};
use smallgain_sos::{BasicSet, Multipliers, SosProgram};
use std::collections::HashMap;
use std::convert::Infallible;

/// How the controller enters sos4.
#[derive(Clone, Debug)]
pub enum ControllerForm {
    /// `u = K(x)` given (user units, polynomials in the states): substituted into `f`.
    Fixed(Vec<Poly>),
    /// The paper's relaxation: `u` stays an indeterminate on `U`, `λ(x)` of this degree is a
    /// decision polynomial and sos4 gets `−Σ_j (u_j − λ_j(x))`.
    Relaxation {
        /// Degree of `λ`.
        degree: u32,
    },
}

/// Fixed parameters of one program instance.
#[derive(Clone, Debug)]
pub struct Lemma61Params {
    /// `κ̄` (fixed: `κ̄·B` would be bilinear).
    pub kappa_bar: f64,
    /// Gain budget on the sum form: `ρ̄ ≤ gamma_sum · α`.
    pub gamma_sum: f64,
    /// Weight of `c̄` in the objective `η + c_weight·c̄ + rho_weight·ρ̄` (a linearisation of
    /// Theorem 3.3).
    pub c_weight: f64,
    /// Weight of `ρ̄` in the objective.
    pub rho_weight: f64,
    /// Degree of `B` (even).
    pub barrier_degree: u32,
    /// Degree of the sos4 multipliers (`None`: automatic).
    pub multiplier_degree: Option<u32>,
    /// Margin on every condition.
    pub margin: f64,
    /// The power family instead of a free SOS barrier (`None`: `B = σ + ε Σ z^d`).
    pub seed: Option<PowerSeed>,
}

/// The centred power family of one state: `B = t·((z − centre)/scale)^degree + ε z^d`
/// (`t ≥ 0` the program's one barrier variable, `degree` even, `z` the centred coordinate of
/// [`crate::centring`]). `B` is SOS by construction, and Lemma 6.1's conditions are imposed as
/// for a free barrier. Its use: a free SOS barrier's small values on `X0` (10⁻⁹ of `β = 1` and
/// below) are what the interior-point solver cannot resolve (the multipliers' Gram entries are
/// of order one and cancel there), while a power centred near the closed loop's rest point has
/// them exactly; the centre is chosen by the caller (the degree ladder, on sampled constants).
#[derive(Clone, Debug, PartialEq)]
pub struct PowerSeed {
    /// The centre, in centred coordinates.
    pub centre: f64,
    /// The scale, in centred coordinates (`> 0`).
    pub scale: f64,
    /// The exponent (even).
    pub degree: u32,
}

impl PowerSeed {
    /// `((z − centre)/scale)^degree` in the (only) state `x`.
    pub fn poly(&self, x: Var) -> Poly {
        (&Poly::var(x) - &Poly::constant(self.centre))
            .scale(1.0 / self.scale)
            .pow(self.degree)
    }
}

/// The built program and the handles to read a certificate from its solution.
pub struct Lemma61Program {
    /// The SOS program.
    pub prog: SosProgram,
    /// `B` in unit coordinates.
    pub b: PolyAff,
    /// `η`.
    pub eta: AffExpr,
    /// `c̄`.
    pub c_bar: AffExpr,
    /// `α`.
    pub alpha: AffExpr,
    /// `ρ̄`.
    pub rho_bar: AffExpr,
    /// `λ(x)` in unit coordinates of `u` (relaxation only).
    pub lambda: Vec<PolyAff>,
    /// Unit ↔ user coordinates (the states centred, [`centred_scaling`]).
    pub scaling: BoxScaling,
}

/// `ε` of `B = σ + ε Σ_k z_k^d` (centred coordinates, `β = 1`).
pub const TOP_DEGREE_FLOOR: f64 = 1e-6;

/// The constant of the power family ([`PowerSeed`]): `B ≥ POWER_FLOOR > 0` everywhere, so
/// that sos1 and `B ≥ 0` outside `X` are proved with room at the family's centre (it costs
/// `η` this much, 10⁻³ of a per-subsystem bound of 10⁻⁸).
pub const POWER_FLOOR: f64 = 1e-11;

/// Unit ↔ user scaling of every bounded indeterminate of the problem.
pub fn problem_scaling(p: &CsbcProblem) -> BoxScaling {
    let mut s = BoxScaling::new();
    for piece in [&p.x_box, &p.u_box, &p.w_box, &p.d_box] {
        for (n, lo, hi) in &piece.bounds {
            if let Some(next) = s.clone().with(Var::new(n), *lo, *hi) {
                s = next;
            }
        }
    }
    s
}

/// The scaling of Lemma 6.1's program: the states in the centred coordinates of
/// [`crate::centring`] (`|z| ≤ 1` on the decrease domain), every other bounded indeterminate
/// from its box to `[−1, 1]`. A barrier read from the solution is in centred coordinates.
pub fn centred_scaling(p: &CsbcProblem) -> BoxScaling {
    let mut s = problem_scaling(p);
    for a in centring_of(p) {
        if let Some(next) = s
            .clone()
            .with_centre(Var::new(&a.state), a.centre, a.half_width)
        {
            s = next;
        }
    }
    s
}

/// An unsafe piece for the program: every side that lies on the boundary of `X` is extended to
/// infinity (`B ≥ β` on a superset of `Xu`, sound, and in centred coordinates a half-line
/// `z ≥ a` instead of an interval reaching `|z| ≫ 1`, where high-degree terms are huge).
fn extended_unsafe(piece: &Piece, x_box: &Piece) -> Piece {
    let mut out = piece.clone();
    for b in out.bounds.iter_mut() {
        if let Some(x) = x_box.bounds.iter().find(|x| x.0 == b.0) {
            if b.1 <= x.1 && b.2 > x.1 {
                b.1 = f64::NEG_INFINITY;
            }
            if b.2 >= x.2 && b.1 < x.2 {
                b.2 = f64::INFINITY;
            }
        }
    }
    out
}

/// A piece as a basic semialgebraic set in unit coordinates: `(x−lo)(hi−x) ≥ 0` per bounded
/// side pair, a linear inequality per half-bounded side.
pub fn piece_set(piece: &Piece, s: &BoxScaling) -> BasicSet {
    let mut ineqs = Vec::new();
    for (v, lo, hi) in piece.vars() {
        let (lo, hi) = (s.to_unit_value(v, lo), s.to_unit_value(v, hi));
        let x = Poly::var(v);
        match (lo.is_finite(), hi.is_finite()) {
            (true, true) => ineqs.push(&(&x - &Poly::constant(lo)) * &(&Poly::constant(hi) - &x)),
            (true, false) => ineqs.push(&x - &Poly::constant(lo)),
            (false, true) => ineqs.push(&Poly::constant(hi) - &x),
            (false, false) => {}
        }
    }
    BasicSet::new(ineqs)
}

fn aff(e: &AffExpr) -> PolyAff {
    PolyAff::constant(e.clone())
}

/// Builds the program.
pub fn build(p: &CsbcProblem, controller: &ControllerForm, prm: &Lemma61Params) -> Lemma61Program {
    let s = centred_scaling(p);
    let mut prog = SosProgram::new();
    // B: SOS over all monomials of degree ≤ d/2 in the states (unit coordinates), or the
    // power family of one state.
    let sigma = match (&prm.seed, &p.states[..]) {
        (Some(seed), [x]) => {
            let t = prog.new_nonneg();
            let floor = Poly::constant(POWER_FLOOR);
            PolyAff::constant(t).mul_poly(&seed.poly(*x)) + floor.to_aff()
        }
        _ => {
            let basis = Monomial::all_up_to(&p.states, 0, prm.barrier_degree / 2);
            prog.new_sos(&basis).0
        }
    };
    // B = σ + ε Σ_k z_k^d: a top-degree part bounded away from zero, so that B's growth outside
    // X is provable with a moderate radius (crate::exit) and the solver's round-off in σ's
    // Gram matrix cannot make B negative far out. On the decrease domain (|z| ≤ 1) it adds at
    // most ε per state.
    let mut b = sigma;
    if prm.barrier_degree >= 2 {
        for &x in &p.states {
            let top = Monomial::from_pairs([(x, prm.barrier_degree)]);
            b = &b + &PolyAff::term(top, AffExpr::constant(TOP_DEGREE_FLOOR));
        }
    }
    let eta = prog.new_nonneg();
    let c_bar = prog.new_nonneg();
    // α and ρ̄ multiply ‖h‖² and ‖w‖² in user units (≈ 10³ for temperatures): their decision
    // variables are scaled by those magnitudes so a solver error of 1e-9 in them does not
    // become 1e-6 in the conditions.
    let alpha_var = prog.new_nonneg();
    let rho_var = prog.new_nonneg();
    let margin = prm.margin;
    let extra: Vec<Poly> = p.state_ineqs.iter().map(|g| s.to_unit(g)).collect();
    let with_extra = |set: BasicSet| set.and(&BasicSet::new(extra.clone()));

    let (hh, ww) = squared_norms(p, &s);
    let alpha = alpha_var.scaled(1.0 / magnitude(&hh));
    let rho_bar = rho_var.scaled(1.0 / magnitude(&ww));
    let next = next_state(p, controller, &s);
    let mut pieces = UnitPieces {
        p,
        b: &b,
        eta: &eta,
        c_bar: &c_bar,
        alpha: &alpha,
        rho_bar: &rho_bar,
        kappa_bar: prm.kappa_bar,
        hh,
        ww,
        next,
    };
    let mult = prm
        .multiplier_degree
        .map(Multipliers::Degree)
        .unwrap_or(Multipliers::Auto);
    // sos1–sos4 of Definition 3.2; u ∈ U is proved apart (synthesis) or relaxed (below).
    let mut lambda = Vec::new();
    let mut polys: Vec<(Kind, PolyAff)> = Vec::new();
    let mut sos4_dom = None;
    for d in definition32::conditions(p) {
        if d.kind.is_input() {
            continue;
        }
        let poly = match polys.iter().find(|(k, _)| *k == d.kind) {
            Some((_, poly)) => poly.clone(),
            None => {
                let Ok(mut poly) = required(d.kind, &mut pieces);
                if let (Kind::Sos4, ControllerForm::Relaxation { degree }) = (d.kind, controller) {
                    poly = relax_inputs(&mut prog, p, *degree, poly, &mut lambda);
                }
                polys.push((d.kind, poly.clone()));
                poly
            }
        };
        let piece = match d.family {
            Family::Unsafe => piece_set(&extended_unsafe(d.piece(p), &p.x_box), &s),
            _ => piece_set(d.piece(p), &s),
        };
        let (set, mult) = match d.family {
            Family::DecreaseDomain if d.with_w_d => {
                let dom = sos4_dom.get_or_insert_with(|| {
                    decrease_extra_domain(p, controller, &s, pieces.next.w_dom.clone())
                });
                (with_extra(piece).and(dom), mult)
            }
            Family::DecreaseDomain => (with_extra(piece), Multipliers::Auto),
            Family::Initial | Family::Unsafe => (piece, Multipliers::Auto),
        };
        // No margin on sos1: it would floor B (and so η) at the margin on X0 ⊂ the decrease
        // domain. Tightening proves sos1 for the B found (shifting B up if it must); on sos2–4
        // the margin only shifts η, β and c̄, which tightening replaces by proved values, and
        // keeps the program's own constants valid where tightening fails.
        let m = if d.kind == Kind::Sos1 { 0.0 } else { margin };
        prog.add_nonneg_on(&d.name, &poly, &set, mult, m);
    }

    // Without internal inputs (outputs) ρ̄ (α) means nothing: pin it to 0.
    if p.internal.is_empty() {
        prog.add_eq("no internal inputs: rho = 0", rho_bar.clone());
    }
    if p.outputs.is_empty() {
        prog.add_eq("no outputs: alpha = 0", alpha.clone());
    } else if prm.seed.is_some() && p.states.len() == 1 {
        // The power family is ≈ POWER_FLOOR at its centre: `α‖h‖² ≤ B` would leave α at the
        // solver's round-off, and sos1 unprovable. Its certificates do without the gain.
        prog.add_eq("power family: alpha = 0", alpha.clone());
    }
    // Gain budget: ρ̄ ≤ γ·α.
    let mut gap = alpha.scaled(prm.gamma_sum);
    gap.add_scaled(&rho_bar, -1.0);
    prog.add_ge("gain budget", gap);
    let mut obj = eta.clone();
    obj.add_scaled(&c_bar, prm.c_weight);
    obj.add_scaled(&rho_bar, prm.rho_weight);
    prog.minimize(obj);
    Lemma61Program {
        prog,
        b,
        eta,
        c_bar,
        alpha,
        rho_bar,
        lambda,
        scaling: s,
    }
}

/// `‖h‖²` and `‖w‖²/p` in unit coordinates.
fn squared_norms(p: &CsbcProblem, s: &BoxScaling) -> (Poly, Poly) {
    let hh = p
        .outputs
        .iter()
        .fold(Poly::zero(), |acc, h| &acc + &s.to_unit(&h.pow(2)));
    let pdim = p.internal.len().max(1) as f64;
    let ww = p
        .internal
        .iter()
        .fold(Poly::zero(), |acc, &w| {
            &acc + &s.to_unit(&Poly::var(w).pow(2))
        })
        .scale(1.0 / pdim);
    (hh, ww)
}

/// The paper's relaxation of sos4: `u` an indeterminate on `U`, `λ(x)` of `degree` a decision
/// polynomial per input, and `−Σ_j (u_j − λ_j(x))` added.
fn relax_inputs(
    prog: &mut SosProgram,
    p: &CsbcProblem,
    degree: u32,
    mut sos4: PolyAff,
    lambda: &mut Vec<PolyAff>,
) -> PolyAff {
    let lb = Monomial::all_up_to(&p.states, 0, degree);
    for &u in &p.inputs {
        let l = prog.new_poly(&lb);
        sos4 = &sos4 - &(&PolyAff::term(Monomial::var(u), AffExpr::constant(1.0)) - &l);
        lambda.push(l);
    }
    sos4
}

/// `f` in unit coordinates of the states (the controller substituted when it is fixed), or
/// its aggregate form when the internal inputs enter only as one linear combination.
struct NextState {
    /// `B ∘ f` needs: the substitution of the next state, per state.
    subs: HashMap<Var, Poly>,
    /// `‖w‖²/p` in the aggregate's variable (when aggregated).
    ww: Option<Poly>,
    /// The set of the internal inputs (or of the aggregate).
    w_dom: BasicSet,
}

fn next_state(p: &CsbcProblem, controller: &ControllerForm, s: &BoxScaling) -> NextState {
    let closed: Vec<Poly> = match controller {
        ControllerForm::Fixed(k) => {
            let subs: HashMap<Var, Poly> =
                p.inputs.iter().copied().zip(k.iter().cloned()).collect();
            p.dynamics.iter().map(|f| f.compose(&subs)).collect()
        }
        ControllerForm::Relaxation { .. } => p.dynamics.clone(),
    };
    let unit_next: HashMap<Var, Poly> = p
        .states
        .iter()
        .zip(&closed)
        .map(|(&x, f)| {
            let (c, h) = s.get(x).unwrap_or((0.0, 1.0));
            (x, (&s.to_unit(f) - &Poly::constant(c)).scale(1.0 / h))
        })
        .collect();
    // Internal inputs entering only as one linear combination: impose sos4 over the aggregate.
    let w_scale: Option<Vec<(f64, f64)>> = p.internal.iter().map(|&w| s.get(w)).collect();
    let agg = match (&w_scale, p.w_box.is_bounded()) {
        (Some(sc), true) => aggregate(&unit_next, &p.internal, sc),
        _ => None,
    };
    match agg {
        Some(a) => {
            if p.d_box.bounds.is_empty() && matches!(controller, ControllerForm::Fixed(_)) {
                if let Some(lifted) = lift_next_state(p, &a) {
                    return lifted;
                }
            }
            let v = Poly::var(a.v);
            NextState {
                subs: a.next,
                ww: Some(a.ww),
                w_dom: BasicSet::new(vec![&Poly::constant(1.0) - &v.pow(2)]),
            }
        }
        None => NextState {
            subs: unit_next,
            ww: None,
            w_dom: piece_set(&p.w_box, s),
        },
    }
}

/// The lifted next state's name (not a valid case-file identifier, so it cannot clash).
pub const LIFTED: &str = "y#next";

/// sos4 over the noise-free next state instead of the aggregate. For one state whose unit
/// next state is `A(z) + m·v + Σ_k σ_k s_k` (`A` a polynomial in the state only, `m ≠ 0` and
/// `σ_k` constants), the triangular change of variables `y = A(z) + m·v` maps
/// `{z ∈ piece, v ∈ [−1, 1]}` one-to-one onto `{z ∈ piece, m² − (y − A(z))² ≥ 0}`, and sos4
/// becomes `κ̄B(z) + ρ̄L((y − A(z))/m) + c̄ − E[B(y + Σ σ_k s_k)] ≥ 0` there: the same
/// statement, but of degree `deg B` in `(z, y)` instead of `deg A · deg B` in `(z, v)`, so the
/// Gram blocks of a closed loop quadratic in the state (a controller linear in the state times
/// an input-affine term) stay small at barrier degrees 8–12. `None` when the next state has
/// another shape. (The independent verification checks sos4 in the original `(z, w)`.)
fn lift_next_state(p: &CsbcProblem, a: &Aggregation) -> Option<NextState> {
    let [x] = p.states[..] else { return None };
    let next = a.next.get(&x)?;
    let noise: Vec<Var> = p.noise.iter().map(|(s, _)| *s).collect();
    let (mut base, mut noisy) = (Poly::zero(), Poly::zero());
    let mut m = 0.0;
    for (mono, &c) in next.terms() {
        if *mono == Monomial::var(a.v) {
            m += c;
        } else if noise.iter().any(|&s| *mono == Monomial::var(s)) {
            noisy.add_term(mono.clone(), &c, 1.0);
        } else if mono.pairs().iter().all(|(v, _)| *v == x) {
            base.add_term(mono.clone(), &c, 1.0);
        } else {
            return None;
        }
    }
    if m == 0.0 || !m.is_finite() || base.degree() < 2 {
        return None;
    }
    let y = Var::new(LIFTED);
    // v = (y − A(z))/m.
    let v_of = (&Poly::var(y) - &base).scale(1.0 / m);
    let ww = a.ww.compose(&HashMap::from([(a.v, v_of)]));
    let gap = &Poly::constant(m * m) - &(&Poly::var(y) - &base).pow(2);
    // The range of y on |z| ≤ 1 (which holds on the decrease domain, crate::centring), a
    // redundant constraint that lets the certificate's multipliers control large |y| at
    // degree deg B (in `gap`, y enters only to the second power against A(z)²).
    let unit = Piece {
        bounds: vec![(x.name(), -1.0, 1.0)],
    };
    let (lo, hi) = super::problem::poly_range(&base, &unit);
    let (lo, hi) = (lo - m.abs(), hi + m.abs());
    let range = &(&Poly::var(y) - &Poly::constant(lo)) * &(&Poly::constant(hi) - &Poly::var(y));
    Some(NextState {
        subs: HashMap::from([(x, &Poly::var(y) + &noisy)]),
        ww: Some(ww),
        w_dom: BasicSet::new(vec![gap, range]),
    })
}

/// The factors of sos4's set besides the decrease-domain piece: `U` (relaxation), `W` (or the
/// aggregate's interval) and `D`.
fn decrease_extra_domain(
    p: &CsbcProblem,
    controller: &ControllerForm,
    s: &BoxScaling,
    w_dom: BasicSet,
) -> BasicSet {
    let mut dom = BasicSet::new(Vec::new());
    if let ControllerForm::Relaxation { .. } = controller {
        dom = dom.and(&piece_set(&p.u_box, s));
    }
    dom.and(&w_dom).and(&piece_set(&p.d_box, s))
}

/// The pieces of Lemma 6.1's program: `B` and the constants are decision variables.
struct UnitPieces<'a> {
    p: &'a CsbcProblem,
    b: &'a PolyAff,
    eta: &'a AffExpr,
    c_bar: &'a AffExpr,
    alpha: &'a AffExpr,
    rho_bar: &'a AffExpr,
    kappa_bar: f64,
    hh: Poly,
    ww: Poly,
    next: NextState,
}

impl Pieces for UnitPieces<'_> {
    type Expr = PolyAff;
    type Error = Infallible;
    fn barrier(&mut self) -> Result<PolyAff, Infallible> {
        Ok(self.b.clone())
    }
    fn eta(&mut self) -> Result<PolyAff, Infallible> {
        Ok(aff(self.eta))
    }
    /// `β = 1` (fixed by scaling).
    fn beta(&mut self) -> Result<PolyAff, Infallible> {
        Ok(PolyAff::constant(AffExpr::constant(1.0)))
    }
    fn alpha_hh(&mut self) -> Result<PolyAff, Infallible> {
        Ok(aff(self.alpha).mul_poly(&self.hh))
    }
    fn kappa_b(&mut self) -> Result<PolyAff, Infallible> {
        Ok(self.b.scale(self.kappa_bar))
    }
    fn rho_ww(&mut self) -> Result<PolyAff, Infallible> {
        let ww = self.next.ww.as_ref().unwrap_or(&self.ww);
        Ok(aff(self.rho_bar).mul_poly(ww))
    }
    fn c_bar(&mut self) -> Result<PolyAff, Infallible> {
        Ok(aff(self.c_bar))
    }
    fn expected_next(&mut self) -> Result<PolyAff, Infallible> {
        let bf = self.b.compose(&self.next.subs);
        Ok(match expectation(&bf, &self.p.noise) {
            Ok(e) => e,
            Err(_) => bf, // moments were validated when the case was read
        })
    }
    fn input(&mut self, _: usize) -> Result<PolyAff, Infallible> {
        unreachable!("Lemma 6.1's program does not impose u ∈ U")
    }
    fn input_low(&mut self, _: usize) -> Result<PolyAff, Infallible> {
        unreachable!("Lemma 6.1's program does not impose u ∈ U")
    }
    fn input_high(&mut self, _: usize) -> Result<PolyAff, Infallible> {
        unreachable!("Lemma 6.1's program does not impose u ∈ U")
    }
    fn add(&mut self, a: PolyAff, b: PolyAff) -> PolyAff {
        &a + &b
    }
    fn sub(&mut self, a: PolyAff, b: PolyAff) -> PolyAff {
        &a - &b
    }
}

/// `Σ |coefficients|`: a bound of `|p|` on the unit box (at least 1).
fn magnitude(p: &Poly) -> f64 {
    p.terms().map(|(_, c)| c.abs()).sum::<f64>().max(1.0)
}

/// `name` for a single piece, `name[k]` when a condition has several pieces (the same names in
/// the program and in verification).
pub fn indexed(name: &str, k: usize, n: usize) -> String {
    if n == 1 {
        name.to_string()
    } else {
        format!("{name}[{k}]")
    }
}
