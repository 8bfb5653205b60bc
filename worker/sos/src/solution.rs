//! A solved SOS program: the solver's status, the decision values, the independent post-check,
//! and the typed outcome derived from both.

use crate::postcheck::{PostCheck, Tolerances};
use crate::program::SosProgram;
use crate::solver::{RawSolution, SolverStatus};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use smallgain_poly::{AffExpr, Poly, PolyAff};

/// What an SOS solve established.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// The solver returned a point (`Solved` or `AlmostSolved`) and the post-check passed.
    Verified,
    /// The solver returned a point but the post-check failed (or the solver stopped at a
    /// limit): not a certificate.
    Unverified(String),
    /// The program is infeasible (the polynomial is not SOS with this basis/multipliers).
    Infeasible,
    /// The objective is unbounded below.
    Unbounded,
    /// The solver failed numerically.
    SolverFailure(String),
}

/// A solved program.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The solver's own status.
    pub status: SolverStatus,
    /// Decision values.
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solver time in seconds.
    pub solve_seconds: f64,
    /// The independent post-check at `x`.
    pub check: PostCheck,
}

impl Solution {
    pub(crate) fn from_raw(prog: &SosProgram, raw: RawSolution) -> Solution {
        let check = PostCheck::run(prog, &raw.x);
        Solution {
            status: raw.status,
            x: raw.x,
            objective: raw.objective,
            iterations: raw.iterations,
            solve_seconds: raw.solve_seconds,
            check,
        }
    }

    /// The outcome under the given post-check tolerances.
    pub fn outcome(&self, tol: &Tolerances) -> Outcome {
        match self.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => match self.check.failure(tol) {
                None => Outcome::Verified,
                Some(why) => Outcome::Unverified(format!(
                    "solver said {:?}, post-check failed: {why}",
                    self.status
                )),
            },
            SolverStatus::Infeasible | SolverStatus::AlmostInfeasible => Outcome::Infeasible,
            SolverStatus::Unbounded => Outcome::Unbounded,
            SolverStatus::IterationLimit => {
                Outcome::Unverified("iteration limit reached".to_string())
            }
            SolverStatus::TimeLimit => Outcome::Unverified("time limit reached".to_string()),
            SolverStatus::NumericalError => {
                Outcome::SolverFailure("numerical error or insufficient progress".to_string())
            }
        }
    }

    /// Whether the outcome is [`Outcome::Verified`] under default tolerances.
    pub fn is_verified(&self) -> bool {
        self.outcome(&Tolerances::default()) == Outcome::Verified
    }

    /// Value of an affine expression.
    pub fn value(&self, e: &AffExpr) -> f64 {
        e.value(&self.x)
    }

    /// A decision polynomial with the solved coefficients.
    pub fn poly(&self, p: &PolyAff) -> Poly {
        p.value(&self.x)
    }

    /// Gram matrix of block `block`.
    pub fn gram(&self, prog: &SosProgram, block: usize) -> DMatrix<f64> {
        let g = &prog.grams()[block];
        DMatrix::from_fn(g.size(), g.size(), |i, j| self.x[g.entry(i, j).0])
    }
}
