//! The one error type of this crate: inputs that cannot be verified as given.

use thiserror::Error;

/// Why a verification (or a box) could not even be set up. Every public entry point returns
/// this instead of panicking on bad input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VerifyError {
    /// A bound of the box is NaN or infinite.
    #[error("bounds of `{var}` must be finite, got [{lo}, {hi}]")]
    NonFiniteBound {
        /// The axis.
        var: String,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// The lower bound of an axis exceeds its upper bound.
    #[error("empty range for `{var}`: lower bound {lo} exceeds upper bound {hi}")]
    EmptyRange {
        /// The axis.
        var: String,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// The same variable names two axes.
    #[error("variable `{0}` appears twice in the box")]
    DuplicateVar(String),
    /// The polynomial uses a variable the box does not bound.
    #[error("the polynomial uses `{0}`, which the box does not bound")]
    UnknownVar(String),
    /// A coefficient of the polynomial is NaN or infinite.
    #[error("coefficient {coeff} of monomial `{monomial}` is not finite")]
    NonFiniteCoefficient {
        /// The monomial, as text.
        monomial: String,
        /// Its coefficient.
        coeff: f64,
    },
    /// An exponent is beyond [`crate::MAX_EXPONENT`].
    #[error("exponent {exponent} of `{var}` exceeds the supported maximum {max}")]
    ExponentTooLarge {
        /// The variable.
        var: String,
        /// Its exponent.
        exponent: u32,
        /// The supported maximum.
        max: u32,
    },
    /// The margin (or bound) to prove is NaN or infinite.
    #[error("the margin must be finite, got {0}")]
    NonFiniteMargin(f64),
    /// A grid of this many points would take too long to evaluate.
    #[error("a grid of {points} points exceeds the maximum of {max}")]
    GridTooLarge {
        /// Points requested (saturated at `usize::MAX`).
        points: usize,
        /// The supported maximum.
        max: usize,
    },
}
