//! # smallgain-sos
//!
//! Sum-of-squares programs over [`smallgain_poly`] polynomials, solved by Clarabel. Layering
//! follows SumOfSquares.jl: [`certificate`] decides *which* certificate (Newton-polytope Gram
//! basis, Putinar multipliers), `bridge` turns certificates into cones, [`solver`] is the one
//! boundary to the SDP solver, and [`postcheck`] re-checks every answer without trusting it.
//! This crate knows nothing of barrier certificates.
//!
//! ```no_run
//! use smallgain_poly::{Poly, Var};
//! use smallgain_sos::{SosProgram, SolverOptions};
//! let x = Var::new("x");
//! let mut prog = SosProgram::new();
//! let gamma = prog.new_free();
//! // x⁴ + 2x³ + 3x² + 2x + 1 − γ is SOS; maximise γ.
//! let p = Poly::var(x).pow(4) + Poly::var(x).pow(3).scale(2.0) + Poly::var(x).pow(2).scale(3.0)
//!     + Poly::var(x).scale(2.0) + Poly::constant(1.0);
//! let q = p.to_aff() - smallgain_poly::PolyAff::constant(gamma.clone());
//! prog.add_sos("quartic", &q, 0.0);
//! prog.minimize(smallgain_poly::AffExpr::var(smallgain_poly::DecisionVar(0), -1.0));
//! let sol = prog.solve(&SolverOptions::default()).unwrap();
//! assert!(sol.is_verified());
//! ```
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

mod bridge;
pub mod certificate;
pub mod postcheck;
mod program;
mod set;
mod solution;
pub mod solver;

pub use certificate::Multipliers;
pub use postcheck::{PostCheck, SosCheck, Tolerances};
pub use program::{
    ConstraintRef, GramBlock, LinearConstraint, Sense, SosConstraint, SosProgram, VarKind,
};
pub use set::{BasicSet, SetUnion};
pub use solution::{Outcome, Solution};
pub use solver::{SolverOptions, SolverStatus};

/// Errors building or solving a program (an infeasible program is *not* an error: it is
/// [`Outcome::Infeasible`]).
#[derive(Debug, thiserror::Error)]
pub enum SosError {
    /// The solver refused the problem or its settings.
    #[error("SDP solver: {0}")]
    Solver(String),
}
