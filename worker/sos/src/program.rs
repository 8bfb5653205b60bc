//! An SOS program: decision variables, constraints and a linear objective, built with
//! polynomial expressions and compiled to a conic problem ([`crate::solver::ConicProblem`]).

use crate::bridge;
use crate::certificate::Multipliers;
use crate::set::{BasicSet, SetUnion};
use crate::solver::{self, ConicProblem, SolverOptions};
use crate::{Solution, SosError};
use smallgain_poly::{AffExpr, DecisionVar, Monomial, PolyAff};

/// What a decision variable is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    /// A free real scalar.
    Free,
    /// A scalar constrained to be ≥ 0.
    NonNeg,
    /// Entry `(i, j)`, `i ≤ j`, of Gram block `block`.
    Gram {
        /// Gram block index.
        block: usize,
        /// Row.
        i: usize,
        /// Column.
        j: usize,
    },
}

/// A Gram matrix `Q ⪰ 0` over a monomial basis: the polynomial `b(x)ᵀ Q b(x)`.
#[derive(Clone, Debug)]
pub struct GramBlock {
    /// The basis `b(x)`.
    pub basis: Vec<Monomial>,
    /// Decision variable of `Q_00`; entries are laid out upper-triangle column-major.
    pub first: usize,
}

impl GramBlock {
    /// Decision variable of `Q_ij` (either order).
    pub fn entry(&self, i: usize, j: usize) -> DecisionVar {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        DecisionVar(self.first + j * (j + 1) / 2 + i)
    }

    /// Side length.
    pub fn size(&self) -> usize {
        self.basis.len()
    }
}

/// Sense of a scalar linear constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// `expr = 0`.
    Eq,
    /// `expr ≥ 0`.
    Ge,
}

/// A scalar linear constraint on decision variables.
#[derive(Clone, Debug)]
pub struct LinearConstraint {
    /// Name for reports.
    pub name: String,
    /// The affine expression.
    pub expr: AffExpr,
    /// `= 0` or `≥ 0`.
    pub sense: Sense,
}

/// A constraint "`poly` is SOS", proved by Gram block `gram` (`poly ≡ bᵀQb`).
#[derive(Clone, Debug)]
pub struct SosConstraint {
    /// Name for reports (e.g. `sos4` or `sos3[1]` for the second piece of a union).
    pub name: String,
    /// The polynomial required to be SOS (after subtracting multipliers and margin).
    pub poly: PolyAff,
    /// Gram block certifying it; `None` when the basis is empty (then `poly ≡ 0` is required).
    pub gram: Option<usize>,
}

/// Handle to a constraint added with [`SosProgram::add_sos`] or [`SosProgram::add_nonneg_on`].
#[derive(Clone, Debug)]
pub struct ConstraintRef {
    /// Index of the SOS constraint in [`SosProgram::sos_constraints`].
    pub sos: usize,
    /// The multipliers `σ_k` used (one per inequality of the set).
    pub multipliers: Vec<PolyAff>,
}

/// A sum-of-squares program. Build it, then [`SosProgram::solve`].
#[derive(Clone, Debug, Default)]
pub struct SosProgram {
    pub(crate) kinds: Vec<VarKind>,
    pub(crate) grams: Vec<GramBlock>,
    pub(crate) sos: Vec<SosConstraint>,
    pub(crate) linear: Vec<LinearConstraint>,
    pub(crate) objective: AffExpr,
}

impl SosProgram {
    /// An empty program.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of decision variables.
    pub fn num_vars(&self) -> usize {
        self.kinds.len()
    }

    /// Kind of every decision variable.
    pub fn kinds(&self) -> &[VarKind] {
        &self.kinds
    }

    /// Gram blocks.
    pub fn grams(&self) -> &[GramBlock] {
        &self.grams
    }

    /// SOS constraints.
    pub fn sos_constraints(&self) -> &[SosConstraint] {
        &self.sos
    }

    /// Scalar linear constraints.
    pub fn linear_constraints(&self) -> &[LinearConstraint] {
        &self.linear
    }

    /// The objective (minimised).
    pub fn objective(&self) -> &AffExpr {
        &self.objective
    }

    /// A new free scalar.
    pub fn new_free(&mut self) -> AffExpr {
        self.kinds.push(VarKind::Free);
        AffExpr::var(DecisionVar(self.kinds.len() - 1), 1.0)
    }

    /// A new non-negative scalar.
    pub fn new_nonneg(&mut self) -> AffExpr {
        self.kinds.push(VarKind::NonNeg);
        AffExpr::var(DecisionVar(self.kinds.len() - 1), 1.0)
    }

    /// A polynomial `Σ_m c_m m` over `basis` with fresh free coefficients `c_m`.
    pub fn new_poly(&mut self, basis: &[Monomial]) -> PolyAff {
        let mut p = PolyAff::zero();
        for m in basis {
            let c = self.new_free();
            p.add_term(m.clone(), &c, 1.0);
        }
        p
    }

    /// A polynomial that is SOS by construction, `b(x)ᵀQb(x)` with `Q ⪰ 0` over `basis`;
    /// returns the polynomial and its Gram block index.
    pub fn new_sos(&mut self, basis: &[Monomial]) -> (PolyAff, usize) {
        let k = basis.len();
        let first = self.kinds.len();
        let block = self.grams.len();
        for j in 0..k {
            for i in 0..=j {
                self.kinds.push(VarKind::Gram { block, i, j });
            }
        }
        self.grams.push(GramBlock {
            basis: basis.to_vec(),
            first,
        });
        (bridge::gram_polynomial(&self.grams[block]), block)
    }

    /// Adds the scalar constraint `expr = 0`.
    pub fn add_eq(&mut self, name: &str, expr: AffExpr) {
        self.linear.push(LinearConstraint {
            name: name.to_string(),
            expr,
            sense: Sense::Eq,
        });
    }

    /// Adds the scalar constraint `expr ≥ 0`.
    pub fn add_ge(&mut self, name: &str, expr: AffExpr) {
        self.linear.push(LinearConstraint {
            name: name.to_string(),
            expr,
            sense: Sense::Ge,
        });
    }

    /// Requires `p − margin` to be SOS, with a Newton-polytope-pruned Gram basis.
    pub fn add_sos(&mut self, name: &str, p: &PolyAff, margin: f64) -> ConstraintRef {
        bridge::sos_polynomial(self, name, p, margin)
    }

    /// Requires `p ≥ margin` on `set`, via `p − margin − Σ σ_k g_k ∈ Σ` with SOS multipliers.
    pub fn add_nonneg_on(
        &mut self,
        name: &str,
        p: &PolyAff,
        set: &BasicSet,
        multipliers: Multipliers,
        margin: f64,
    ) -> ConstraintRef {
        bridge::sos_in_semialgebraic_set(self, name, p, set, multipliers, margin)
    }

    /// Requires `p ≥ margin` on every piece of `union` (one certificate per piece, named
    /// `name[k]`).
    pub fn add_nonneg_on_union(
        &mut self,
        name: &str,
        p: &PolyAff,
        union: &SetUnion,
        multipliers: Multipliers,
        margin: f64,
    ) -> Vec<ConstraintRef> {
        union
            .pieces
            .iter()
            .enumerate()
            .map(|(k, piece)| {
                let n = if union.pieces.len() == 1 {
                    name.to_string()
                } else {
                    format!("{name}[{k}]")
                };
                self.add_nonneg_on(&n, p, piece, multipliers, margin)
            })
            .collect()
    }

    /// Sets the objective to minimise.
    pub fn minimize(&mut self, objective: AffExpr) {
        self.objective = objective;
    }

    /// Compiles to conic form (zero, non-negative and PSD-triangle cones), with the
    /// coefficient equalities eliminated where possible.
    pub fn to_conic(&self) -> ConicProblem {
        bridge::compile(self).0
    }

    /// Compiles, solves with Clarabel and post-checks the answer independently of the solver.
    pub fn solve(&self, options: &SolverOptions) -> Result<Solution, SosError> {
        let (conic, map) = bridge::compile(self);
        let mut raw = solver::clarabel::solve(&conic, options)?;
        raw.x = map.recover(&raw.x);
        Ok(Solution::from_raw(self, raw))
    }
}
