//! The only module that touches Clarabel.

use super::{Cone, ConicProblem, RawSolution, SolverOptions, SolverStatus};
use crate::SosError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as CS, SupportedConeT,
};

/// Solves a conic problem with Clarabel.
pub fn solve(cp: &ConicProblem, opts: &SolverOptions) -> Result<RawSolution, SosError> {
    let n = cp.n;
    let m = cp.m();
    let p = CscMatrix::<f64>::zeros((n, n));
    let a = CscMatrix::new_from_triplets(m, n, cp.rows.clone(), cp.cols.clone(), cp.vals.clone());
    let cones: Vec<SupportedConeT<f64>> = cp
        .cones
        .iter()
        .map(|c| match *c {
            Cone::Zero(r) => SupportedConeT::ZeroConeT(r),
            Cone::NonNeg(r) => SupportedConeT::NonnegativeConeT(r),
            Cone::PsdTriangle(k) => SupportedConeT::PSDTriangleConeT(k),
            Cone::SecondOrder(r) => SupportedConeT::SecondOrderConeT(r),
        })
        .collect();
    let settings = DefaultSettingsBuilder::<f64>::default()
        .verbose(opts.verbose)
        .max_iter(opts.max_iter)
        .time_limit(opts.time_limit.unwrap_or(f64::INFINITY))
        .max_threads(opts.threads)
        .direct_solve_method(opts.direct_solve_method.clone())
        .tol_gap_abs(opts.tolerance)
        .tol_gap_rel(opts.tolerance)
        .tol_feas(opts.tolerance)
        // Chordal decomposition panics inside Clarabel 0.11 on some programs whose
        // coefficient equalities were eliminated (Motzkin); our Gram blocks are small anyway.
        .chordal_decomposition_enable(false)
        .build()
        .map_err(|e| SosError::Solver(format!("invalid solver settings: {e}")))?;
    // Clarabel is a library we do not control: a panic inside it becomes an error, not a crash.
    let run = std::panic::catch_unwind(move || {
        let mut solver = DefaultSolver::new(&p, &cp.q, &a, &cp.b, &cones, settings)
            .map_err(|e| SosError::Solver(format!("Clarabel rejected the problem: {e}")))?;
        solver.solve();
        Ok::<_, SosError>(solver.solution)
    });
    let solution = match run {
        Ok(r) => r?,
        Err(_) => return Err(SosError::Solver("Clarabel panicked".to_string())),
    };
    let s = &solution;
    let status = match s.status {
        CS::Solved => SolverStatus::Solved,
        CS::AlmostSolved => SolverStatus::AlmostSolved,
        CS::PrimalInfeasible => SolverStatus::Infeasible,
        CS::AlmostPrimalInfeasible => SolverStatus::AlmostInfeasible,
        CS::DualInfeasible | CS::AlmostDualInfeasible => SolverStatus::Unbounded,
        CS::MaxIterations => SolverStatus::IterationLimit,
        CS::MaxTime => SolverStatus::TimeLimit,
        _ => SolverStatus::NumericalError,
    };
    Ok(RawSolution {
        status,
        x: s.x.clone(),
        objective: s.obj_val + cp.q0,
        iterations: s.iterations,
        solve_seconds: s.solve_time,
    })
}
