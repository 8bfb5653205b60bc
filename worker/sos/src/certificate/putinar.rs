//! Putinar / S-procedure certificates for `p ≥ 0` on `{g_k ≥ 0}`:
//! `p − Σ_k σ_k g_k ∈ Σ[x]` with SOS multipliers `σ_k`.

use smallgain_poly::{Monomial, Poly, Var};

/// How the SOS multipliers `σ_k` of a Putinar certificate are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Multipliers {
    /// `σ_k` of total degree `d` (rounded down to even); `0` means non-negative constants.
    Degree(u32),
    /// `deg σ_k = deg p − deg g_k` rounded down to even (at least 0): the largest degree that
    /// does not raise the degree of the certificate.
    Auto,
}

impl Multipliers {
    /// The multiplier degree for a polynomial of degree `p_deg` and an inequality `g`.
    pub fn degree_for(self, p_deg: u32, g: &Poly) -> u32 {
        let d = match self {
            Multipliers::Degree(d) => d,
            Multipliers::Auto => p_deg.saturating_sub(g.degree()),
        };
        d - d % 2
    }
}

/// Gram basis of a multiplier of degree `deg` in `vars`: all monomials of degree ≤ `deg/2`.
pub fn multiplier_basis(vars: &[Var], deg: u32) -> Vec<Monomial> {
    Monomial::all_up_to(vars, 0, deg / 2)
}
