//! Why CEGIS cannot take a case or form a condition (input errors, not answers: "no
//! certificate" is reported in the synthesis outcome).

use smallgain_poly::{EvalError, MomentError, ToPolyError};
use smallgain_verify::TapeError;

/// An error of CEGIS.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CegisError {
    /// The subsystem has inputs but the case gives no controller.
    #[error("method `cegis` needs a controller (it is kept fixed)")]
    NoController,
    /// A term of the dynamics multiplies noise by something else.
    #[error(
        "dynamics of `{state}`: the term `{term}` multiplies noise by `{other}`; method \
         `cegis` needs additive noise, x+ = g(x, u, w, d) + n(s)"
    )]
    MultiplicativeNoise {
        /// The state.
        state: String,
        /// The term.
        term: String,
        /// The symbol the noise is multiplied by.
        other: String,
    },
    /// A noise term is not a polynomial in the noise variables.
    #[error("dynamics of `{state}`: noise term `{term}`: {source}")]
    NoiseTerm {
        /// The state.
        state: String,
        /// The term.
        term: String,
        /// Why.
        source: ToPolyError,
    },
    /// A set of a condition is not compact (the paper's Assumption 2).
    #[error(
        "{condition}: `{var}` ranges over [{lo}, {hi}]; method `cegis` needs compact sets \
         (the paper's Assumption 2): bound every state, input and internal input"
    )]
    Unbounded {
        /// The condition.
        condition: String,
        /// The unbounded variable.
        var: String,
        /// Its lower end.
        lo: f64,
        /// Its upper end.
        hi: f64,
    },
    /// A noise moment or an expectation.
    #[error(transparent)]
    Moments(#[from] MomentError),
    /// A condition's tape could not be built.
    #[error("{condition}: {source}")]
    Tape {
        /// The condition.
        condition: String,
        /// Why.
        source: TapeError,
    },
    /// A condition's polynomial misses a variable at a point.
    #[error("{condition}: a variable has no value")]
    NoValue {
        /// The condition.
        condition: String,
    },
    /// A condition's drift could not be evaluated at a point.
    #[error("{condition}: {source}")]
    Eval {
        /// The condition.
        condition: String,
        /// Why.
        source: EvalError,
    },
    /// The learner could not evaluate a drift at a sample.
    #[error("drift of `{state}`: {source}")]
    Drift {
        /// The state.
        state: String,
        /// Why.
        source: EvalError,
    },
    /// The learner's LP solver failed (its message).
    #[error("{0}")]
    Solver(String),
}
