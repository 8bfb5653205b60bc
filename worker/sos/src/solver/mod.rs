//! The solver boundary: a solver-agnostic conic problem and options. Only
//! [`clarabel`] touches the Clarabel crate.

pub mod clarabel;

use serde::{Deserialize, Serialize};

/// A cone of Clarabel's standard form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cone {
    /// `s = 0` (that many rows).
    Zero(usize),
    /// `s ≥ 0` (that many rows).
    NonNeg(usize),
    /// `s = svec(S)`, `S ⪰ 0` of this side length (`k(k+1)/2` rows).
    PsdTriangle(usize),
    /// `s₀ ≥ ‖s₁..‖₂` (that many rows).
    SecondOrder(usize),
}

impl Cone {
    /// Number of rows the cone takes.
    pub fn rows(&self) -> usize {
        match *self {
            Cone::Zero(r) | Cone::NonNeg(r) | Cone::SecondOrder(r) => r,
            Cone::PsdTriangle(k) => k * (k + 1) / 2,
        }
    }

    /// Whether the cone has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows() == 0
    }
}

/// `min qᵀx + q0  s.t.  A x + s = b,  s ∈ K`, `A` as triplets.
#[derive(Clone, Debug, Default)]
pub struct ConicProblem {
    /// Number of variables.
    pub n: usize,
    /// Linear objective.
    pub q: Vec<f64>,
    /// Objective constant.
    pub q0: f64,
    /// Row indices of `A`'s entries.
    pub rows: Vec<usize>,
    /// Column indices of `A`'s entries.
    pub cols: Vec<usize>,
    /// Values of `A`'s entries.
    pub vals: Vec<f64>,
    /// Right-hand side `b` (its length is the number of rows).
    pub b: Vec<f64>,
    /// Cones, in row order.
    pub cones: Vec<Cone>,
}

impl ConicProblem {
    /// An empty problem over `n` variables.
    pub fn new(n: usize) -> Self {
        ConicProblem {
            n,
            q: vec![0.0; n],
            ..Default::default()
        }
    }

    /// Appends a row with right-hand side `b`; returns its index.
    pub fn push_row(&mut self, b: f64) -> usize {
        self.b.push(b);
        self.b.len() - 1
    }

    /// Adds `A[row, col] += val`.
    pub fn push_entry(&mut self, row: usize, col: usize, val: f64) {
        if val != 0.0 {
            self.rows.push(row);
            self.cols.push(col);
            self.vals.push(val);
        }
    }

    /// Number of rows.
    pub fn m(&self) -> usize {
        self.b.len()
    }
}

/// Options for the SDP solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// Iteration limit.
    pub max_iter: u32,
    /// Wall-clock limit in seconds (`None`: no limit).
    pub time_limit: Option<f64>,
    /// Print the solver's log.
    pub verbose: bool,
    /// Threads the solver may use (1 in core-pinned workers).
    pub threads: u32,
    /// Linear solver for the KKT system: `"qdldl"`, `"faer"` or `"auto"` (by Gram size).
    pub direct_solve_method: String,
    /// Absolute/relative gap and feasibility tolerance.
    pub tolerance: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iter: 200,
            time_limit: None,
            verbose: false,
            threads: 1,
            direct_solve_method: "auto".to_string(),
            tolerance: 1e-8,
        }
    }
}

/// What the solver said, before any post-check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolverStatus {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to reduced accuracy (never success without a post-check).
    AlmostSolved,
    /// Certificate of primal infeasibility.
    Infeasible,
    /// Primal infeasibility to reduced accuracy.
    AlmostInfeasible,
    /// Dual infeasible (the objective is unbounded below).
    Unbounded,
    /// Iteration limit reached.
    IterationLimit,
    /// Time limit reached.
    TimeLimit,
    /// Numerical error or insufficient progress.
    NumericalError,
}

/// The solver's raw answer.
#[derive(Clone, Debug)]
pub struct RawSolution {
    /// Status.
    pub status: SolverStatus,
    /// Primal variables (meaningful for `Solved`/`AlmostSolved`/limits).
    pub x: Vec<f64>,
    /// Objective value including `q0`.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solver time in seconds (setup excluded).
    pub solve_seconds: f64,
}
