//! *Which* certificate proves a polynomial statement (like SumOfSquares.jl's `Certificate/`):
//! the Gram basis of a plain SOS constraint (Newton polytope) and the multipliers of a
//! Putinar / S-procedure certificate. How a certificate becomes cones is in [`crate::bridge`].

mod newton;
mod putinar;

pub use newton::newton_basis;
pub use putinar::{multiplier_basis, Multipliers};
