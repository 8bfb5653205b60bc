//! # smallgain-poly
//!
//! The algebra layer of smallgain, modelled on MultivariatePolynomials.jl: it knows nothing of
//! sum-of-squares or barrier certificates.
//!
//! - [`Var`], [`Monomial`], [`Polynomial`] (with [`Poly`] = real coefficients and [`PolyAff`] =
//!   coefficients affine in decision variables, the type SOS constraints are written in);
//! - [`IntervalPoly`]: interval coefficients with outward rounding, the rigorous twin of
//!   [`Poly`] arithmetic (what the verifier forms its conditions in);
//! - [`expectation`] over independent noise variables from exact moments ([`Distribution`]);
//! - [`BoxScaling`]: affine maps of every indeterminate from a box to `[-1, 1]` and back;
//! - [`Expr`] and [`parse_expr`]/[`parse_poly`]: text such as
//!   `(1 - 2*eps - iota)*T + mu*u*(TH - T) + 0.1*s` to a polynomial, or to an expression tree
//!   with `sin`/`cos`/`exp` that evaluates at points and over intervals.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

mod affine;
mod coefficient;
mod enclosure;
mod expr;
mod func;
mod interval_poly;
mod moments;
mod monomial;
mod parser;
mod polynomial;
mod scaling;
mod var;

pub use affine::{AffExpr, DecisionVar};
pub use coefficient::Coefficient;
pub use expr::{AddOp, EvalError, Expr, Func, MulOp, Span, ToPolyError, MAX_DEGREE};
pub use interval_poly::{ipow, point, IntervalPoly};
pub use moments::{expectation, Distribution, MomentError};
pub use monomial::Monomial;
pub use parser::{parse_expr, parse_poly, ParseError, PolyTextError, MAX_NESTING, PI_NAME};
pub use polynomial::{Poly, PolyAff, Polynomial};
pub use scaling::BoxScaling;
pub use var::Var;
