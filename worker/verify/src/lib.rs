//! # smallgain-verify
//!
//! Checks polynomial inequalities `p(x) ≥ margin` on axis-aligned boxes without trusting any
//! SDP solver. Every barrier certificate smallgain prints is re-checked here.
//!
//! Beside polynomials, [`Tape`]s (expressions with `sin`, `cos`, `exp` and interval constants)
//! are proved by [`prove_tape_at_least`] — the verifier of counter-example guided synthesis.
//!
//! Two kinds of check, not to be confused:
//!
//! - **Rigorous** ([`prove_at_least`], [`prove_at_most`], [`enclose`]): interval branch and
//!   bound with inari's outward-rounded interval arithmetic. [`Verdict::Proved`] means the
//!   inequality holds at *every* real point of the box for the polynomial exactly as given
//!   (its `f64` coefficients taken as exact numbers): every leaf box has a rigorous lower
//!   bound at least the margin. [`Verdict::Refuted`] gives a point where the rigorous
//!   enclosure of `p` lies entirely below the margin. When neither is reached within the
//!   budget the answer is [`Verdict::Undecided`], never a guess.
//! - **Rigorous for a coefficient box** ([`prove_enclosed_at_least`]): the same for every
//!   polynomial whose coefficients lie in the intervals of a
//!   [`smallgain_poly::IntervalPoly`] (the condition polynomials of a certificate, formed with
//!   outward rounding), by proving the midpoint polynomial above the margin plus the
//!   coefficients' radii times the largest monomial values on the box.
//! - **Pointwise** ([`sample_min`]): the smallest value on a grid, polished by local descent,
//!   in float arithmetic. Cheap and good at finding counterexamples, but it proves nothing —
//!   a violation between grid points goes unseen.
//!
//! Bounds come from three enclosures, intersected: natural interval evaluation with tight
//! even powers, the mean-value (centred) form, and a second-order Taylor form whose
//! quadratic part is bounded below through a certified positive definite underestimator
//! (see the `quadratic` module). The last makes inequalities that are tight along curves —
//! `(x² + y² − 1)² + ½ ≥ ½ − 10⁻⁹` — provable with tens of thousands of boxes instead of
//! millions.
//!
//! An inequality that holds with equality somewhere can be proved with margin exactly 0
//! only where the enclosure there is computed exactly (as for `1 − x²` at `x = ±1`); in
//! general prove `p ≥ −ε` with a small `ε`.
//!
//! ```
//! use smallgain_poly::{Poly, Var};
//! use smallgain_verify::{prove_at_least, BnbOptions, BoxDomain, Verdict};
//! let x = Var::new("x");
//! let p = Poly::constant(1.0) - Poly::var(x).pow(2);
//! let domain = BoxDomain::new(vec![(x, -1.0, 1.0)]).unwrap();
//! let v = prove_at_least(&p, &domain, 0.0, &BnbOptions::default()).unwrap();
//! assert!(matches!(v, Verdict::Proved { .. }));
//! ```

#![warn(missing_docs)]
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

mod arith;
mod bnb;
mod compiled;
mod domain;
mod enclosed;
mod enclosure;
mod error;
mod exact1d;
mod linalg;
mod powers;
mod quadratic;
mod sampling;
mod tape;

pub use bnb::{
    prove_at_least, prove_at_most, prove_tape_at_least, BnbOptions, Counterexample, TapeBnbOptions,
    TapeVerdict, Verdict,
};
pub use compiled::{CompiledPoly, MAX_EXPONENT};
pub use domain::BoxDomain;
pub use enclosed::{coefficient_slack, prove_enclosed_at_least};
pub use enclosure::{enclose, enclose_second_order};
pub use error::VerifyError;
pub use sampling::{grid_values, odometer_step, sample_min, SampleResult, MAX_GRID_POINTS};
pub use tape::{Node, Tape, TapeBuilder, TapeError};
