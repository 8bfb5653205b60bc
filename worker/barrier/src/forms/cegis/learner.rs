//! The CEGIS learner (paper, Section 6.2): a linear program over `B`'s coefficients and the
//! constants `η, c̄, α, ρ̄` with the conditions sos1–sos4 imposed at finitely many sample points
//! (κ̄ and the controller fixed, so every condition is linear in the unknowns). The
//! expectation is exact: `E[m(x⁺)] = Q_m(g)` for every basis monomial `m`, with `Q_m` from the
//! noise moments. `B` lives in unit coordinates (every state mapped to `[−1, 1]`), like the SOS
//! program. The LP goes through `smallgain-sos` (a program with only linear constraints), so
//! Clarabel stays behind its one module.

use super::conditions::{Candidate, Kind, Spec};
use super::error::CegisError;
use super::noise::{next_var, AdditiveDynamics};
use crate::lemma61::problem_scaling;
use crate::problem::CsbcProblem;
use crate::sum_to_max::SumForm;
use smallgain_poly::{expectation, AffExpr, BoxScaling, Coefficient, Monomial, Poly, Var};
use smallgain_sos::{Outcome, SolverOptions, SosProgram, Tolerances};
use std::collections::HashMap;

/// Bound on every unit-coordinate coefficient of `B` (keeps the LP bounded; `B` is of order
/// `β = 1` on the sets).
const COEFF_BOUND: f64 = 1e4;

/// What the learner needs to build its LP.
pub struct Learner<'a> {
    p: &'a CsbcProblem,
    dynamics: &'a AdditiveDynamics,
    controller: &'a [Poly],
    scaling: BoxScaling,
    basis: Vec<Monomial>,
    /// `Q_m(y) = E[m(unit(y + n(s)))]` per basis monomial, `y` the drift in user units.
    q_basis: Vec<Poly>,
}

/// Learner settings that vary per solve.
pub struct LearnerParams {
    /// `κ̄`.
    pub kappa_bar: f64,
    /// `ρ̄ ≤ gamma_sum·α`.
    pub gamma_sum: f64,
    /// Objective `η + c_weight·c̄ + rho_weight·ρ̄`.
    pub c_weight: f64,
    /// Weight of `ρ̄`.
    pub rho_weight: f64,
    /// Condition `k` must hold with margin `margins[k]` at its samples.
    pub margins: Vec<f64>,
}

/// Why the learner has no candidate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoCandidate {
    /// The LP is infeasible.
    #[error("the learner's LP (κ̄ = {kappa_bar}) is infeasible at the samples")]
    Infeasible {
        /// `κ̄` of the LP.
        kappa_bar: f64,
    },
    /// The solver ended otherwise.
    #[error("the learner's LP (κ̄ = {kappa_bar}): {outcome}")]
    Unsolved {
        /// `κ̄` of the LP.
        kappa_bar: f64,
        /// The solver's outcome.
        outcome: String,
    },
}

/// The learner's answer.
pub enum Learned {
    /// A candidate (to be verified).
    Candidate(Candidate),
    /// No `B` of this degree meets the conditions even at the samples: no certificate.
    Infeasible(NoCandidate),
}

impl<'a> Learner<'a> {
    /// Prepares the learner for a barrier of `degree` (unit coordinates).
    pub fn new(
        p: &'a CsbcProblem,
        dynamics: &'a AdditiveDynamics,
        controller: &'a [Poly],
        degree: u32,
    ) -> Result<Learner<'a>, CegisError> {
        let scaling = problem_scaling(p);
        let basis = Monomial::all_up_to(&p.states, 0, degree);
        let subs: HashMap<Var, Poly> = p
            .states
            .iter()
            .zip(&dynamics.noise)
            .map(|(&x, n)| {
                let (c, h) = scaling.get(x).unwrap_or((0.0, 1.0));
                let y = &(&Poly::var(next_var(x)) + n) - &Poly::constant(c);
                (x, y.scale(1.0 / h))
            })
            .collect();
        let q_basis = basis
            .iter()
            .map(|m| expectation(&Poly::term(m.clone(), 1.0).compose(&subs), &p.noise))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Learner {
            p,
            dynamics,
            controller,
            scaling,
            basis,
            q_basis,
        })
    }

    /// Values of the basis monomials of `B` at user point `x` (states only).
    fn basis_at(&self, at: &HashMap<Var, f64>) -> Vec<f64> {
        let unit: HashMap<Var, f64> = self
            .p
            .states
            .iter()
            .map(|&x| {
                let v = at.get(&x).copied().unwrap_or(0.0);
                (x, self.scaling.to_unit_value(x, v))
            })
            .collect();
        self.basis
            .iter()
            .map(|m| m.eval(&unit).unwrap_or(0.0))
            .collect()
    }

    /// `E[m(x⁺)]` per basis monomial at a point of sos4's box.
    fn expected_basis_at(&self, at: &HashMap<Var, f64>) -> Result<Vec<f64>, CegisError> {
        let mut names: HashMap<String, f64> = at.iter().map(|(v, x)| (v.name(), *x)).collect();
        for (&u, k) in self.p.inputs.iter().zip(self.controller) {
            names.insert(u.name(), k.eval(at).unwrap_or(f64::NAN));
        }
        let mut y: HashMap<Var, f64> = HashMap::new();
        for (&x, g) in self.p.states.iter().zip(&self.dynamics.drift) {
            let v = g
                .eval(&|n| names.get(n).copied())
                .map_err(|source| CegisError::Drift {
                    state: x.to_string(),
                    source,
                })?;
            y.insert(next_var(x), v);
        }
        Ok(self
            .q_basis
            .iter()
            .map(|q| q.eval(&y).unwrap_or(f64::NAN))
            .collect())
    }

    /// Solves the LP with the conditions of `specs` at `samples[i]` (points of `specs[i]`).
    pub fn solve(
        &self,
        specs: &[Spec],
        samples: &[Vec<Vec<f64>>],
        prm: &LearnerParams,
        solver: &SolverOptions,
    ) -> Result<Learned, CegisError> {
        let p = self.p;
        let mut prog = SosProgram::new();
        let coefs: Vec<AffExpr> = self.basis.iter().map(|_| prog.new_free()).collect();
        let eta = prog.new_nonneg();
        let c_bar = prog.new_nonneg();
        let alpha = prog.new_nonneg();
        let rho = prog.new_nonneg();
        for (k, c) in coefs.iter().enumerate() {
            let mut up = AffExpr::constant(COEFF_BOUND);
            up.add_scaled(c, -1.0);
            prog.add_ge(&format!("coefficient {k} <= bound"), up);
            let mut lo = AffExpr::constant(COEFF_BOUND);
            lo.add_scaled(c, 1.0);
            prog.add_ge(&format!("coefficient {k} >= -bound"), lo);
        }
        let unknowns = Unknowns {
            coefs,
            eta,
            c_bar,
            alpha,
            rho,
        };
        for ((s, pts), &margin) in specs.iter().zip(samples).zip(&prm.margins) {
            for pt in pts {
                if let Some(row) = self.sample_row(s, pt, margin, prm.kappa_bar, &unknowns)? {
                    prog.add_ge(&s.name, row);
                }
            }
        }
        let Unknowns {
            coefs,
            eta,
            c_bar,
            alpha,
            rho,
        } = unknowns;
        if p.internal.is_empty() {
            prog.add_eq("no internal inputs: rho = 0", rho.clone());
        }
        if p.outputs.is_empty() {
            prog.add_eq("no outputs: alpha = 0", alpha.clone());
        }
        let mut gap = alpha.scaled(prm.gamma_sum);
        gap.add_scaled(&rho, -1.0);
        prog.add_ge("gain budget", gap);
        let mut obj = eta.clone();
        obj.add_scaled(&c_bar, prm.c_weight);
        obj.add_scaled(&rho, prm.rho_weight);
        prog.minimize(obj);
        let sol = prog
            .solve(solver)
            .map_err(|e| CegisError::Solver(e.to_string()))?;
        match sol.outcome(&Tolerances::default()) {
            Outcome::Verified => {}
            Outcome::Infeasible => {
                return Ok(Learned::Infeasible(NoCandidate::Infeasible {
                    kappa_bar: prm.kappa_bar,
                }))
            }
            other => {
                return Ok(Learned::Infeasible(NoCandidate::Unsolved {
                    kappa_bar: prm.kappa_bar,
                    outcome: format!("{other:?}"),
                }))
            }
        }
        let mut unit = Poly::zero();
        for (m, c) in self.basis.iter().zip(&coefs) {
            unit.add_term(m.clone(), &sol.value(c), 1.0);
        }
        Ok(Learned::Candidate(Candidate {
            barrier: self.scaling.to_user(&unit),
            controller: self.controller.to_vec(),
            eta: sol.value(&eta).max(0.0),
            beta: 1.0,
            alpha: sol.value(&alpha).max(0.0),
            sum: SumForm {
                kappa_bar: prm.kappa_bar,
                rho_bar: sol.value(&rho).max(0.0),
                c_bar: sol.value(&c_bar).max(0.0),
            },
        }))
    }

    /// Condition `s` at sample `pt` as a linear row `≥ 0` in the unknowns (`None` for the
    /// input conditions: the controller is fixed, its range is checked, not learned).
    fn sample_row(
        &self,
        s: &Spec,
        pt: &[f64],
        margin: f64,
        kappa_bar: f64,
        u: &Unknowns,
    ) -> Result<Option<AffExpr>, CegisError> {
        let p = self.p;
        let b_row = |vals: &[f64], k: f64, row: &mut AffExpr| {
            for (c, v) in u.coefs.iter().zip(vals) {
                row.add_scaled(c, k * v);
            }
        };
        let at: HashMap<Var, f64> = s.vars.iter().copied().zip(pt.iter().copied()).collect();
        let mut row = AffExpr::constant(-margin);
        match s.kind {
            Kind::Sos1 => {
                b_row(&self.basis_at(&at), 1.0, &mut row);
                let hh: f64 = p
                    .outputs
                    .iter()
                    .map(|h| h.eval(&at).unwrap_or(f64::NAN).powi(2))
                    .sum();
                row.add_scaled(&u.alpha, -hh);
            }
            Kind::Sos2 => {
                row.add_scaled(&u.eta, 1.0);
                b_row(&self.basis_at(&at), -1.0, &mut row);
            }
            Kind::Sos3 => {
                b_row(&self.basis_at(&at), 1.0, &mut row);
                row.add_scaled(&AffExpr::constant(1.0), -1.0); // − β
            }
            Kind::Sos4 => {
                b_row(&self.basis_at(&at), kappa_bar, &mut row);
                b_row(&self.expected_basis_at(&at)?, -1.0, &mut row);
                let ww: f64 = p
                    .internal
                    .iter()
                    .map(|w| at.get(w).copied().unwrap_or(0.0).powi(2))
                    .sum::<f64>()
                    / p.internal.len().max(1) as f64;
                row.add_scaled(&u.rho, ww);
                row.add_scaled(&u.c_bar, 1.0);
            }
            Kind::InputLow(_) | Kind::InputHigh(_) => return Ok(None),
        }
        Ok(Some(row))
    }
}

/// The learner LP's unknowns: `B`'s unit-coordinate coefficients and the constants.
struct Unknowns {
    coefs: Vec<AffExpr>,
    eta: AffExpr,
    c_bar: AffExpr,
    alpha: AffExpr,
    rho: AffExpr,
}
