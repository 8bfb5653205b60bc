//! *How* certificates become cones (like SumOfSquares.jl's `Bridges/`): an SOS polynomial
//! becomes a Gram block and coefficient equalities, non-negativity on a set becomes SOS
//! multipliers, and the whole program becomes zero / non-negative / PSD-triangle cone rows.

mod conic;
mod sos_in_semialgebraic_set;
mod sos_polynomial;

pub(crate) use conic::compile;
pub(crate) use sos_in_semialgebraic_set::sos_in_semialgebraic_set;
pub(crate) use sos_polynomial::{gram_polynomial, sos_polynomial};
