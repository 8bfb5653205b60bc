//! Basic semialgebraic sets `{x : g_k(x) ≥ 0 ∀k}` and finite unions of them.

use smallgain_poly::{Poly, Var};

/// A basic semialgebraic set `{x : g_k(x) ≥ 0 for every k}`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BasicSet {
    /// The defining inequalities `g_k ≥ 0`.
    pub ineqs: Vec<Poly>,
}

impl BasicSet {
    /// The whole space (no inequalities).
    pub fn whole() -> Self {
        Self::default()
    }

    /// `{x : g_k(x) ≥ 0}` for the given `g_k`.
    pub fn new(ineqs: Vec<Poly>) -> Self {
        BasicSet { ineqs }
    }

    /// The box `Π [lo_i, hi_i]`, written as one quadratic `(x − lo)(hi − x) ≥ 0` per variable
    /// (with a degree-2 multiplier this is the usual Putinar description of an interval).
    pub fn boxed(bounds: &[(Var, f64, f64)]) -> Self {
        let ineqs = bounds
            .iter()
            .map(|&(v, lo, hi)| {
                let x = Poly::var(v);
                &(&x - &Poly::constant(lo)) * &(&Poly::constant(hi) - &x)
            })
            .collect();
        BasicSet { ineqs }
    }

    /// The intersection of two basic sets.
    pub fn and(mut self, other: &BasicSet) -> Self {
        self.ineqs.extend(other.ineqs.iter().cloned());
        self
    }

    /// Whether a point satisfies every inequality (with slack `tol`).
    pub fn contains(&self, value: &dyn Fn(Var) -> Option<f64>, tol: f64) -> bool {
        self.ineqs
            .iter()
            .all(|g| g.eval_with(value).is_some_and(|v| v >= -tol))
    }
}

/// A finite union of basic sets (non-negativity on a union is one constraint per piece).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SetUnion {
    /// The pieces.
    pub pieces: Vec<BasicSet>,
}

impl SetUnion {
    /// A union of the given pieces.
    pub fn new(pieces: Vec<BasicSet>) -> Self {
        SetUnion { pieces }
    }
}

impl From<BasicSet> for SetUnion {
    fn from(s: BasicSet) -> Self {
        SetUnion { pieces: vec![s] }
    }
}
