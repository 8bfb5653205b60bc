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

use super::error::CegisError;
use super::noise::{expected_next, next_var, widened, AdditiveDynamics};
use crate::definition32::{self, required, Pieces};
use crate::problem::{CsbcProblem, Piece};
use crate::sum_to_max::SumForm;
use smallgain_poly::{expectation, Poly, Var};
use smallgain_verify::{Node, Tape, TapeBuilder};
use std::collections::HashMap;

pub use crate::definition32::Kind;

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

fn spec(name: String, kind: Kind, pieces: &[&Piece]) -> Result<Spec, CegisError> {
    let mut vars = Vec::new();
    let mut domain = Vec::new();
    for piece in pieces {
        for (v, lo, hi) in piece.vars() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(CegisError::Unbounded {
                    condition: name,
                    var: v.to_string(),
                    lo,
                    hi,
                });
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

/// Every condition of the problem ([`definition32::conditions`]; the controller fixed).
pub fn specs(p: &CsbcProblem) -> Result<Vec<Spec>, CegisError> {
    definition32::conditions(p)
        .into_iter()
        .map(|d| spec(d.name.clone(), d.kind, &d.boxes(p)))
        .collect()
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
    ) -> Result<Conditions<'a>, CegisError> {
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
    pub fn tape(&self, s: &Spec) -> Result<Tape, CegisError> {
        let mut pieces = TapePieces::new(self, s)?;
        let root = required(s.kind, &mut pieces)?;
        Ok(pieces.b.finish(root))
    }

    /// The value of condition `s` at `point` in floats, computed independently of the tape:
    /// the drift by [`smallgain_poly::Expr::eval`], the expectation by
    /// [`smallgain_poly::expectation`] of `B(g + n(s))` at that drift.
    pub fn value_at(&self, s: &Spec, point: &[f64]) -> Result<f64, CegisError> {
        let mut pieces = FloatPieces::new(self, s, point)?;
        required(s.kind, &mut pieces)
    }
}

/// The pieces of a candidate as nodes of one condition's tape.
struct TapePieces<'c> {
    conds: &'c Conditions<'c>,
    name: &'c str,
    b: TapeBuilder,
    nodes: HashMap<Var, Node>,
    /// `B(x)`, built first.
    bx: Node,
}

impl<'c> TapePieces<'c> {
    fn new(conds: &'c Conditions<'c>, s: &'c Spec) -> Result<TapePieces<'c>, CegisError> {
        let mut b = TapeBuilder::new(s.vars.len());
        let mut nodes: HashMap<Var, Node> = HashMap::new();
        for (i, &v) in s.vars.iter().enumerate() {
            let n = b.var(i);
            nodes.insert(v, n);
        }
        let bx = b
            .poly(&conds.cand.barrier, &|v| nodes.get(&v).copied())
            .map_err(|source| CegisError::Tape {
                condition: s.name.clone(),
                source,
            })?;
        Ok(TapePieces {
            conds,
            name: &s.name,
            b,
            nodes,
            bx,
        })
    }

    fn err(&self, source: smallgain_verify::TapeError) -> CegisError {
        CegisError::Tape {
            condition: self.name.to_string(),
            source,
        }
    }

    fn poly(&mut self, q: &Poly) -> Result<Node, CegisError> {
        let nodes = &self.nodes;
        let r = self.b.poly(q, &|v| nodes.get(&v).copied());
        r.map_err(|e| self.err(e))
    }
}

impl Pieces for TapePieces<'_> {
    type Expr = Node;
    type Error = CegisError;
    fn barrier(&mut self) -> Result<Node, CegisError> {
        Ok(self.bx)
    }
    fn eta(&mut self) -> Result<Node, CegisError> {
        Ok(self.b.constant(self.conds.cand.eta))
    }
    fn beta(&mut self) -> Result<Node, CegisError> {
        Ok(self.b.constant(self.conds.cand.beta))
    }
    fn alpha_hh(&mut self) -> Result<Node, CegisError> {
        let mut hs = Vec::new();
        for h in &self.conds.p.outputs {
            let hn = self.poly(h)?;
            hs.push(self.b.pow(hn, 2));
        }
        let hh = self.b.sum(&hs);
        let a = self.b.constant(self.conds.cand.alpha);
        Ok(self.b.mul(a, hh))
    }
    fn kappa_b(&mut self) -> Result<Node, CegisError> {
        let kb = self.b.constant(self.conds.cand.sum.kappa_bar);
        Ok(self.b.mul(kb, self.bx))
    }
    fn rho_ww(&mut self) -> Result<Node, CegisError> {
        let p = self.conds.p;
        let mut ws = Vec::new();
        for w in &p.internal {
            if let Some(&n) = self.nodes.get(w) {
                ws.push(self.b.pow(n, 2));
            }
        }
        let ww = self.b.sum(&ws);
        let pdim = self.b.constant(p.internal.len().max(1) as f64);
        let ww = self.b.div(ww, pdim);
        let rho = self.b.constant(self.conds.cand.sum.rho_bar);
        Ok(self.b.mul(rho, ww))
    }
    fn c_bar(&mut self) -> Result<Node, CegisError> {
        Ok(self.b.constant(self.conds.cand.sum.c_bar))
    }
    /// `Q(g(x, K(x), w, d))`: controller nodes, then the drift with `u ↦ K(x)`, then `Q` with
    /// its coefficients widened by the rounding allowance.
    fn expected_next(&mut self) -> Result<Node, CegisError> {
        let (p, c) = (self.conds.p, self.conds.cand);
        let mut sym: HashMap<String, Node> =
            self.nodes.iter().map(|(v, n)| (v.name(), *n)).collect();
        for (&u, k) in p.inputs.iter().zip(&c.controller) {
            let kn = self.poly(k)?;
            sym.insert(u.name(), kn);
        }
        let mut next: HashMap<Var, Node> = HashMap::new();
        for (&x, g) in p.states.iter().zip(&self.conds.dynamics.drift) {
            let gn = self.b.expr(g, &mut |_, name| sym.get(name).copied());
            next.insert(next_var(x), gn.map_err(|e| self.err(e))?);
        }
        let q_abs = &self.conds.q_abs;
        let eq = self
            .b
            .poly_with(&self.conds.q, &|v| next.get(&v).copied(), &|m, x| {
                widened(q_abs, m, x)
            });
        eq.map_err(|e| self.err(e))
    }
    fn input(&mut self, j: usize) -> Result<Node, CegisError> {
        let k = &self.conds.cand.controller[j];
        self.poly(k)
    }
    fn input_low(&mut self, j: usize) -> Result<Node, CegisError> {
        Ok(self.b.constant(self.conds.p.u_box.bounds[j].1))
    }
    fn input_high(&mut self, j: usize) -> Result<Node, CegisError> {
        Ok(self.b.constant(self.conds.p.u_box.bounds[j].2))
    }
    fn add(&mut self, a: Node, b: Node) -> Node {
        self.b.add(a, b)
    }
    fn sub(&mut self, a: Node, b: Node) -> Node {
        self.b.sub(a, b)
    }
}

/// The pieces of a candidate as floats at one point of a condition's box.
struct FloatPieces<'c> {
    conds: &'c Conditions<'c>,
    name: &'c str,
    at: HashMap<Var, f64>,
    /// `B(x)`, evaluated first.
    bx: f64,
}

impl<'c> FloatPieces<'c> {
    fn new(
        conds: &'c Conditions<'c>,
        s: &'c Spec,
        point: &[f64],
    ) -> Result<FloatPieces<'c>, CegisError> {
        let at: HashMap<Var, f64> = s.vars.iter().copied().zip(point.iter().copied()).collect();
        let mut pieces = FloatPieces {
            conds,
            name: &s.name,
            at,
            bx: 0.0,
        };
        pieces.bx = pieces.ev(&conds.cand.barrier)?;
        Ok(pieces)
    }

    fn ev(&self, q: &Poly) -> Result<f64, CegisError> {
        q.eval(&self.at).ok_or_else(|| CegisError::NoValue {
            condition: self.name.to_string(),
        })
    }
}

impl Pieces for FloatPieces<'_> {
    type Expr = f64;
    type Error = CegisError;
    fn barrier(&mut self) -> Result<f64, CegisError> {
        Ok(self.bx)
    }
    fn eta(&mut self) -> Result<f64, CegisError> {
        Ok(self.conds.cand.eta)
    }
    fn beta(&mut self) -> Result<f64, CegisError> {
        Ok(self.conds.cand.beta)
    }
    fn alpha_hh(&mut self) -> Result<f64, CegisError> {
        let mut hh = 0.0;
        for h in &self.conds.p.outputs {
            hh += self.ev(h)?.powi(2);
        }
        Ok(self.conds.cand.alpha * hh)
    }
    fn kappa_b(&mut self) -> Result<f64, CegisError> {
        Ok(self.conds.cand.sum.kappa_bar * self.bx)
    }
    fn rho_ww(&mut self) -> Result<f64, CegisError> {
        let p = self.conds.p;
        let ww: f64 = p
            .internal
            .iter()
            .map(|w| self.at.get(w).copied().unwrap_or(0.0).powi(2))
            .sum::<f64>()
            / p.internal.len().max(1) as f64;
        Ok(self.conds.cand.sum.rho_bar * ww)
    }
    fn c_bar(&mut self) -> Result<f64, CegisError> {
        Ok(self.conds.cand.sum.c_bar)
    }
    /// `E[B(g + n(s))]` with the drift `g` evaluated at the point (`u = K(x)`).
    fn expected_next(&mut self) -> Result<f64, CegisError> {
        let (p, c) = (self.conds.p, self.conds.cand);
        let mut names: HashMap<String, f64> = self.at.iter().map(|(v, x)| (v.name(), *x)).collect();
        for (&u, k) in p.inputs.iter().zip(&c.controller) {
            names.insert(u.name(), self.ev(k)?);
        }
        let mut subs: HashMap<Var, Poly> = HashMap::new();
        let dynamics = self.conds.dynamics;
        for ((&x, g), n) in p.states.iter().zip(&dynamics.drift).zip(&dynamics.noise) {
            let gv =
                g.eval(&|name| names.get(name).copied())
                    .map_err(|source| CegisError::Eval {
                        condition: self.name.to_string(),
                        source,
                    })?;
            subs.insert(x, &Poly::constant(gv) + n);
        }
        let e = expectation(&c.barrier.compose(&subs), &p.noise)?;
        Ok(e.eval(&HashMap::new()).unwrap_or(f64::NAN))
    }
    fn input(&mut self, j: usize) -> Result<f64, CegisError> {
        self.ev(&self.conds.cand.controller[j])
    }
    fn input_low(&mut self, j: usize) -> Result<f64, CegisError> {
        Ok(self.conds.p.u_box.bounds[j].1)
    }
    fn input_high(&mut self, j: usize) -> Result<f64, CegisError> {
        Ok(self.conds.p.u_box.bounds[j].2)
    }
    fn add(&mut self, a: f64, b: f64) -> f64 {
        a + b
    }
    fn sub(&mut self, a: f64, b: f64) -> f64 {
        a - b
    }
}
