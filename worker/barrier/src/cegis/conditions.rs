//! The conditions of Definition 3.2 that CEGIS learns and verifies, each on one box of the
//! paper's compact sets (Assumption 2), for dynamics given as expression trees:
//!
//! - sos1 `B(x) − α‖h(x)‖² ≥ 0` on the decrease domain,
//! - sos2 `η − B(x) ≥ 0` on `X0`, sos3 `B(x) − β ≥ 0` on `Xu`,
//! - sos4 `κ̄B(x) + ρ̄‖w‖²/p + c̄ − E[B(g(x, K(x), w, d) + n(s))] ≥ 0` on the decrease
//!   domain × `W` × `D` (the expectation as the polynomial `Q(g)`, see [`super::noise`]),
//! - the controller in `U`: `K_j(x) − lo_j ≥ 0`, `hi_j − K_j(x) ≥ 0` on the decrease domain.
//!
//! Each condition becomes a [`Tape`] (rigorous) and has an independent pointwise evaluation in
//! floats (for sampling and for checking counterexamples).

use super::noise::{expected_next, next_var, widened, AdditiveDynamics};
use crate::lemma61::indexed;
use crate::problem::{CsbcProblem, Piece};
use crate::sum_to_max::SumForm;
use smallgain_poly::{expectation, Poly, Var};
use smallgain_verify::{Node, Tape, TapeBuilder};
use std::collections::HashMap;

/// Which condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `B − α‖h‖² ≥ 0`.
    Sos1,
    /// `η − B ≥ 0`.
    Sos2,
    /// `B − β ≥ 0`.
    Sos3,
    /// The decrease condition.
    Sos4,
    /// `K_j − lo_j ≥ 0`.
    InputLow(usize),
    /// `hi_j − K_j ≥ 0`.
    InputHigh(usize),
}

/// One condition on one box.
#[derive(Clone, Debug)]
pub struct Spec {
    /// Name (the same names as the SOS program and its verifier).
    pub name: String,
    /// Which condition.
    pub kind: Kind,
    /// The box's variables, in order.
    pub vars: Vec<Var>,
    /// The box, `(lo, hi)` per variable.
    pub domain: Vec<(f64, f64)>,
}

fn spec(name: String, kind: Kind, pieces: &[&Piece]) -> Result<Spec, String> {
    let mut vars = Vec::new();
    let mut domain = Vec::new();
    for piece in pieces {
        for (v, lo, hi) in piece.vars() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(format!(
                    "{name}: `{v}` ranges over [{lo}, {hi}]; method `cegis` needs compact sets \
                     (the paper's Assumption 2): bound every state, input and internal input"
                ));
            }
            vars.push(v);
            domain.push((lo, hi));
        }
    }
    Ok(Spec {
        name,
        kind,
        vars,
        domain,
    })
}

/// Every condition of the problem (controller fixed).
pub fn specs(p: &CsbcProblem) -> Result<Vec<Spec>, String> {
    let mut out = Vec::new();
    let nd = p.decrease_domain.len();
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        out.push(spec(indexed("sos1", k, nd), Kind::Sos1, &[piece])?);
    }
    for (k, piece) in p.initial.iter().enumerate() {
        out.push(spec(
            indexed("sos2", k, p.initial.len()),
            Kind::Sos2,
            &[piece],
        )?);
    }
    for (k, piece) in p.unsafe_pieces.iter().enumerate() {
        let n = p.unsafe_pieces.len();
        out.push(spec(indexed("sos3", k, n), Kind::Sos3, &[piece])?);
    }
    for (k, piece) in p.decrease_domain.iter().enumerate() {
        out.push(spec(
            indexed("sos4", k, nd),
            Kind::Sos4,
            &[piece, &p.w_box, &p.d_box],
        )?);
    }
    for (j, (u, (_, lo, hi))) in p.inputs.iter().zip(&p.u_box.bounds).enumerate() {
        for (k, piece) in p.decrease_domain.iter().enumerate() {
            out.push(spec(
                indexed(&format!("{u} >= {lo}"), k, nd),
                Kind::InputLow(j),
                &[piece],
            )?);
            out.push(spec(
                indexed(&format!("{u} <= {hi}"), k, nd),
                Kind::InputHigh(j),
                &[piece],
            )?);
        }
    }
    Ok(out)
}

/// A candidate certificate in user units.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// `B(x)`.
    pub barrier: Poly,
    /// `K_j(x)`.
    pub controller: Vec<Poly>,
    /// `η`.
    pub eta: f64,
    /// `β`.
    pub beta: f64,
    /// `α`.
    pub alpha: f64,
    /// `κ̄, ρ̄, c̄`.
    pub sum: SumForm,
}

/// What a candidate's conditions need besides the candidate: the problem, the split dynamics
/// and `Q = E[B(y + n)]` with its rounding allowance.
pub struct Conditions<'a> {
    p: &'a CsbcProblem,
    dynamics: &'a AdditiveDynamics,
    cand: &'a Candidate,
    q: Poly,
    q_abs: Poly,
}

impl<'a> Conditions<'a> {
    /// Prepares the conditions of `cand`.
    pub fn new(
        p: &'a CsbcProblem,
        dynamics: &'a AdditiveDynamics,
        cand: &'a Candidate,
    ) -> Result<Conditions<'a>, String> {
        let (q, q_abs) = expected_next(&cand.barrier, &p.states, &dynamics.noise, &p.noise)?;
        Ok(Conditions {
            p,
            dynamics,
            cand,
            q,
            q_abs,
        })
    }

    /// The rigorous tape of condition `s` (variables in `s.vars` order).
    pub fn tape(&self, s: &Spec) -> Result<Tape, String> {
        let p = self.p;
        let c = self.cand;
        let mut b = TapeBuilder::new(s.vars.len());
        let mut nodes: HashMap<Var, Node> = HashMap::new();
        for (i, &v) in s.vars.iter().enumerate() {
            let n = b.var(i);
            nodes.insert(v, n);
        }
        let err = |e: smallgain_verify::TapeError| format!("{}: {e}", s.name);
        let var_of = |nodes: &HashMap<Var, Node>| {
            let nodes = nodes.clone();
            move |v: Var| nodes.get(&v).copied()
        };
        let bx = b.poly(&c.barrier, &var_of(&nodes)).map_err(err)?;
        let root = match s.kind {
            Kind::Sos1 => {
                let mut hs = Vec::new();
                for h in &p.outputs {
                    let hn = b.poly(h, &var_of(&nodes)).map_err(err)?;
                    hs.push(b.pow(hn, 2));
                }
                let hh = b.sum(&hs);
                let a = b.constant(c.alpha);
                let ahh = b.mul(a, hh);
                b.sub(bx, ahh)
            }
            Kind::Sos2 => {
                let e = b.constant(c.eta);
                b.sub(e, bx)
            }
            Kind::Sos3 => {
                let beta = b.constant(c.beta);
                b.sub(bx, beta)
            }
            Kind::InputLow(j) | Kind::InputHigh(j) => {
                let k = b.poly(&c.controller[j], &var_of(&nodes)).map_err(err)?;
                let (_, lo, hi) = p.u_box.bounds[j];
                if matches!(s.kind, Kind::InputLow(_)) {
                    let lo = b.constant(lo);
                    b.sub(k, lo)
                } else {
                    let hi = b.constant(hi);
                    b.sub(hi, k)
                }
            }
            Kind::Sos4 => {
                // Controller nodes, then the drift with u ↦ K(x).
                let mut sym: HashMap<String, Node> =
                    nodes.iter().map(|(v, n)| (v.name(), *n)).collect();
                for (&u, k) in p.inputs.iter().zip(&c.controller) {
                    let kn = b.poly(k, &var_of(&nodes)).map_err(err)?;
                    sym.insert(u.name(), kn);
                }
                let mut next: HashMap<Var, Node> = HashMap::new();
                for (&x, g) in p.states.iter().zip(&self.dynamics.drift) {
                    let gn = b
                        .expr(g, &mut |_, name| sym.get(name).copied())
                        .map_err(err)?;
                    next.insert(next_var(x), gn);
                }
                let q_abs = &self.q_abs;
                let eq = b
                    .poly_with(&self.q, &|v| next.get(&v).copied(), &|m, x| {
                        widened(q_abs, m, x)
                    })
                    .map_err(err)?;
                let kb = b.constant(c.sum.kappa_bar);
                let kbx = b.mul(kb, bx);
                let mut ws = Vec::new();
                for w in &p.internal {
                    if let Some(&n) = nodes.get(w) {
                        ws.push(b.pow(n, 2));
                    }
                }
                let ww = b.sum(&ws);
                let pdim = b.constant(p.internal.len().max(1) as f64);
                let ww = b.div(ww, pdim);
                let rho = b.constant(c.sum.rho_bar);
                let rww = b.mul(rho, ww);
                let cb = b.constant(c.sum.c_bar);
                let lhs = b.add(kbx, rww);
                let lhs = b.add(lhs, cb);
                b.sub(lhs, eq)
            }
        };
        Ok(b.finish(root))
    }

    /// The value of condition `s` at `point` in floats, computed independently of the tape:
    /// the drift by [`smallgain_poly::Expr::eval`], the expectation by
    /// [`smallgain_poly::expectation`] of `B(g + n(s))` at that drift.
    pub fn value_at(&self, s: &Spec, point: &[f64]) -> Result<f64, String> {
        let p = self.p;
        let c = self.cand;
        let at: HashMap<Var, f64> = s.vars.iter().copied().zip(point.iter().copied()).collect();
        let ev = |q: &Poly| {
            q.eval(&at)
                .ok_or_else(|| format!("{}: a variable has no value", s.name))
        };
        let bx = ev(&c.barrier)?;
        Ok(match s.kind {
            Kind::Sos1 => {
                let mut hh = 0.0;
                for h in &p.outputs {
                    hh += ev(h)?.powi(2);
                }
                bx - c.alpha * hh
            }
            Kind::Sos2 => c.eta - bx,
            Kind::Sos3 => bx - c.beta,
            Kind::InputLow(j) => ev(&c.controller[j])? - p.u_box.bounds[j].1,
            Kind::InputHigh(j) => p.u_box.bounds[j].2 - ev(&c.controller[j])?,
            Kind::Sos4 => {
                let mut names: HashMap<String, f64> =
                    at.iter().map(|(v, x)| (v.name(), *x)).collect();
                for (&u, k) in p.inputs.iter().zip(&c.controller) {
                    names.insert(u.name(), ev(k)?);
                }
                let mut subs: HashMap<Var, Poly> = HashMap::new();
                for ((&x, g), n) in p
                    .states
                    .iter()
                    .zip(&self.dynamics.drift)
                    .zip(&self.dynamics.noise)
                {
                    let gv = g
                        .eval(&|name| names.get(name).copied())
                        .map_err(|e| format!("{}: {e}", s.name))?;
                    subs.insert(x, &Poly::constant(gv) + n);
                }
                let e =
                    expectation(&c.barrier.compose(&subs), &p.noise).map_err(|e| e.to_string())?;
                let e = e.eval(&HashMap::new()).unwrap_or(f64::NAN);
                let ww: f64 = p
                    .internal
                    .iter()
                    .map(|w| at.get(w).copied().unwrap_or(0.0).powi(2))
                    .sum::<f64>()
                    / p.internal.len().max(1) as f64;
                c.sum.kappa_bar * bx + c.sum.rho_bar * ww + c.sum.c_bar - e
            }
        })
    }
}
