//! Lemma 6.1 (sos1–sos4): the SOS program whose solution is a control sub-barrier certificate
//! `B` for one subsystem, with `β = 1` fixed by scaling. Every indeterminate is mapped from its
//! box to `[−1, 1]` before the program is built (interior-point solvers fail in raw units).

use super::aggregate::aggregate;
use super::problem::{CsbcProblem, Piece};
use smallgain_poly::{expectation, AffExpr, BoxScaling, Coefficient, Monomial, Poly, PolyAff, Var};
use smallgain_sos::{BasicSet, Multipliers, SosProgram};
use std::collections::HashMap;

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
    /// Unit ↔ user coordinates.
    pub scaling: BoxScaling,
}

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
    let s = problem_scaling(p);
    let mut prog = SosProgram::new();
    // B: SOS over all monomials of degree ≤ d/2 in the states (unit coordinates).
    let basis = Monomial::all_up_to(&p.states, 0, prm.barrier_degree / 2);
    let (b, _) = prog.new_sos(&basis);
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

    // sos1: B − α‖h‖² ≥ 0 on the decrease domain.
    let hh = p
        .outputs
        .iter()
        .fold(Poly::zero(), |acc, h| &acc + &s.to_unit(&h.pow(2)));
    let alpha = alpha_var.scaled(1.0 / magnitude(&hh));
    let sos1 = &b - &aff(&alpha).mul_poly(&hh);
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        let name = indexed("sos1", k, p.decrease_domain.len());
        prog.add_nonneg_on(
            &name,
            &sos1,
            &with_extra(piece_set(piece, &s)),
            Multipliers::Auto,
            margin,
        );
    }
    // sos2: η − B ≥ 0 on X0.
    let sos2 = &aff(&eta) - &b;
    for (k, piece) in p.initial.iter().enumerate() {
        let name = indexed("sos2", k, p.initial.len());
        prog.add_nonneg_on(
            &name,
            &sos2,
            &piece_set(piece, &s),
            Multipliers::Auto,
            margin,
        );
    }
    // sos3: B − β ≥ 0 on Xu (β = 1).
    let sos3 = &b - &PolyAff::constant(AffExpr::constant(1.0));
    for (k, piece) in p.unsafe_pieces.iter().enumerate() {
        let name = indexed("sos3", k, p.unsafe_pieces.len());
        prog.add_nonneg_on(
            &name,
            &sos3,
            &piece_set(piece, &s),
            Multipliers::Auto,
            margin,
        );
    }

    // sos4: κ̄B + ρ̄‖w‖²/p + c̄ − E[B(f)] ≥ 0 on D × U(relaxation) × W × Dd.
    let mut lambda = Vec::new();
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
    let pdim = p.internal.len().max(1) as f64;
    let ww = p
        .internal
        .iter()
        .fold(Poly::zero(), |acc, &w| {
            &acc + &s.to_unit(&Poly::var(w).pow(2))
        })
        .scale(1.0 / pdim);
    let rho_bar = rho_var.scaled(1.0 / magnitude(&ww));
    // Internal inputs entering only as one linear combination: impose sos4 over the aggregate.
    let w_scale: Option<Vec<(f64, f64)>> = p.internal.iter().map(|&w| s.get(w)).collect();
    let agg = match (&w_scale, p.w_box.is_bounded()) {
        (Some(sc), true) => aggregate(&unit_next, &p.internal, sc),
        _ => None,
    };
    let (bf, ww, w_dom) = match &agg {
        Some(a) => {
            let v = Poly::var(a.v);
            let unit_interval = BasicSet::new(vec![&Poly::constant(1.0) - &v.pow(2)]);
            (b.compose(&a.next), a.ww.clone(), unit_interval)
        }
        None => (b.compose(&unit_next), ww, piece_set(&p.w_box, &s)),
    };
    let ebf = match expectation(&bf, &p.noise) {
        Ok(e) => e,
        Err(_) => bf.clone(), // moments were validated when the case was read
    };
    let mut sos4 =
        &(&(&b.scale(prm.kappa_bar) + &aff(&rho_bar).mul_poly(&ww)) + &aff(&c_bar)) - &ebf;
    let mut dom = BasicSet::new(Vec::new());
    if let ControllerForm::Relaxation { degree } = controller {
        let lb = Monomial::all_up_to(&p.states, 0, *degree);
        for &u in &p.inputs {
            let l = prog.new_poly(&lb);
            sos4 = &sos4 - &(&PolyAff::term(Monomial::var(u), AffExpr::constant(1.0)) - &l);
            lambda.push(l);
        }
        dom = dom.and(&piece_set(&p.u_box, &s));
    }
    dom = dom.and(&w_dom).and(&piece_set(&p.d_box, &s));
    let mult = prm
        .multiplier_degree
        .map(Multipliers::Degree)
        .unwrap_or(Multipliers::Auto);
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        let name = indexed("sos4", k, p.decrease_domain.len());
        let set = with_extra(piece_set(piece, &s)).and(&dom);
        prog.add_nonneg_on(&name, &sos4, &set, mult, margin);
    }

    // Without internal inputs (outputs) ρ̄ (α) means nothing: pin it to 0.
    if p.internal.is_empty() {
        prog.add_eq("no internal inputs: rho = 0", rho_bar.clone());
    }
    if p.outputs.is_empty() {
        prog.add_eq("no outputs: alpha = 0", alpha.clone());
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
