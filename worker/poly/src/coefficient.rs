//! What a polynomial's coefficients must support: a real vector space.

/// Coefficients of a [`crate::Polynomial`]: `f64`, or an affine expression in decision
/// variables ([`crate::AffExpr`]). Only vector-space operations are needed, so a polynomial
/// with affine coefficients can be multiplied by a real polynomial but never by itself.
pub trait Coefficient: Clone + std::fmt::Debug {
    /// The additive identity.
    fn zero() -> Self;
    /// Whether this is exactly zero (terms with zero coefficients are dropped).
    fn is_zero(&self) -> bool;
    /// `self += k * other`.
    fn add_scaled(&mut self, other: &Self, k: f64);
    /// `k * self`.
    fn scaled(&self, k: f64) -> Self;
}

impl Coefficient for f64 {
    fn zero() -> Self {
        0.0
    }
    fn is_zero(&self) -> bool {
        *self == 0.0
    }
    fn add_scaled(&mut self, other: &Self, k: f64) {
        *self += k * other;
    }
    fn scaled(&self, k: f64) -> Self {
        k * self
    }
}
