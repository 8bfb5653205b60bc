//! The only module that touches Clarabel.

use super::{Cone, ConicProblem, RawSolution, SolverOptions, SolverStatus};
use crate::SosError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as CS, SupportedConeT,
};

extern "C" {
    // OpenBLAS (linked through openblas-src) would otherwise start a thread pool that spins
    // against Clarabel on our two cores.
    fn openblas_set_num_threads(n: std::os::raw::c_int);
}

/// Makes OpenBLAS single-threaded and stops the thread pool it started when the program was
/// loaded (unless `OPENBLAS_NUM_THREADS=1` kept it from starting). The pool's threads spin
/// (`sched_yield`) for some 10⁸ cycles after start-up: in a coordinator, which never needs
/// them, that is CPU taken from its workers while they start. Call once, early, before any
/// other thread uses BLAS.
pub fn single_threaded_blas() {
    set_blas_threads(1);
    // OpenBLAS's own stop of its thread pool (what its fork handler calls), looked up at run
    // time: the serial build the binary prefers has no pool and no such symbol. A later
    // threaded call would start the pool again, which `openblas_set_num_threads(1)` rules out.
    // SAFETY: dlsym with a NUL-terminated name; the symbol, where it exists, is OpenBLAS's
    // `int blas_thread_shutdown_(void)`, called before any BLAS work of this process.
    unsafe {
        let f = libc::dlsym(libc::RTLD_DEFAULT, c"blas_thread_shutdown_".as_ptr());
        if !f.is_null() {
            let shutdown: extern "C" fn() -> std::os::raw::c_int = std::mem::transmute(f);
            shutdown();
        }
    }
}

fn set_blas_threads(n: u32) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: a plain setter of OpenBLAS's global thread count, called once.
        unsafe { openblas_set_num_threads(n.max(1) as std::os::raw::c_int) }
    });
}

/// The KKT solver: `"auto"` picks faer's supernodal LDL for Gram blocks of side ≥ 12 (measured
/// 2–6× faster there) and QDLDL below (less overhead on small problems).
fn direct_method(cp: &ConicProblem, requested: &str) -> String {
    if requested != "auto" {
        return requested.to_string();
    }
    let largest = cp
        .cones
        .iter()
        .map(|c| match c {
            Cone::PsdTriangle(k) => *k,
            _ => 0,
        })
        .max()
        .unwrap_or(0);
    if largest >= 12 { "faer" } else { "qdldl" }.to_string()
}

/// Solves a conic problem with Clarabel.
pub fn solve(cp: &ConicProblem, opts: &SolverOptions) -> Result<RawSolution, SosError> {
    set_blas_threads(opts.threads);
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
        .direct_solve_method(direct_method(cp, &opts.direct_solve_method))
        .tol_gap_abs(opts.tolerance)
        .tol_gap_rel(opts.tolerance)
        .tol_feas(opts.tolerance)
        // Chordal decomposition panics inside Clarabel 0.11 on some programs whose
        // coefficient equalities were eliminated (Motzkin); our Gram blocks are small anyway.
        .chordal_decomposition_enable(false)
        .iterative_refinement_reltol(1e-10)
        .iterative_refinement_abstol(1e-10)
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
