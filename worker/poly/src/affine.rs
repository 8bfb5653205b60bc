//! Affine expressions `c + Σ a_k z_k` in decision variables `z_k`.
//!
//! Decision variables are plain indices here; the optimisation layer that creates them
//! decides what they mean. The algebra only needs to add and scale them.

use crate::Coefficient;
use std::fmt;

/// Index of a decision variable (owned by whatever program created it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DecisionVar(pub usize);

/// An affine expression `constant + Σ coef·var`, terms sorted by variable, no zero terms.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct AffExpr {
    /// The constant part.
    pub constant: f64,
    terms: Vec<(DecisionVar, f64)>,
}

impl AffExpr {
    /// The constant expression `c`.
    pub fn constant(c: f64) -> AffExpr {
        AffExpr {
            constant: c,
            terms: Vec::new(),
        }
    }

    /// The expression `k·z`.
    pub fn var(z: DecisionVar, k: f64) -> AffExpr {
        let mut e = AffExpr::default();
        if k != 0.0 {
            e.terms.push((z, k));
        }
        e
    }

    /// Builds an expression from a constant and arbitrary terms (merged, zeros dropped).
    pub fn from_terms(
        constant: f64,
        terms: impl IntoIterator<Item = (DecisionVar, f64)>,
    ) -> AffExpr {
        let mut e = AffExpr::constant(constant);
        for (z, k) in terms {
            e.add_term(z, k);
        }
        e
    }

    /// The linear terms, sorted by variable.
    pub fn terms(&self) -> &[(DecisionVar, f64)] {
        &self.terms
    }

    /// `self += k·z`.
    pub fn add_term(&mut self, z: DecisionVar, k: f64) {
        if k == 0.0 {
            return;
        }
        match self.terms.binary_search_by_key(&z, |t| t.0) {
            Ok(i) => {
                self.terms[i].1 += k;
                if self.terms[i].1 == 0.0 {
                    self.terms.remove(i);
                }
            }
            Err(i) => self.terms.insert(i, (z, k)),
        }
    }

    /// Value for given decision-variable values (indexed by `DecisionVar.0`).
    pub fn value(&self, z: &[f64]) -> f64 {
        self.constant + self.terms.iter().map(|&(v, k)| k * z[v.0]).sum::<f64>()
    }

    /// Whether the expression has no variable terms.
    pub fn is_constant(&self) -> bool {
        self.terms.is_empty()
    }
}

impl Coefficient for AffExpr {
    fn zero() -> Self {
        AffExpr::default()
    }
    fn is_zero(&self) -> bool {
        self.constant == 0.0 && self.terms.is_empty()
    }
    fn add_scaled(&mut self, other: &Self, k: f64) {
        if k == 0.0 {
            return;
        }
        self.constant += k * other.constant;
        if self.terms.is_empty() {
            self.terms = other.terms.iter().map(|&(z, c)| (z, k * c)).collect();
            self.terms.retain(|t| t.1 != 0.0);
            return;
        }
        // Merge two sorted lists.
        let mut out = Vec::with_capacity(self.terms.len() + other.terms.len());
        let (a, b) = (&self.terms, &other.terms);
        let (mut i, mut j) = (0, 0);
        while i < a.len() || j < b.len() {
            let take_a = j >= b.len() || (i < a.len() && a[i].0 < b[j].0);
            let take_b = i >= a.len() || (j < b.len() && b[j].0 < a[i].0);
            if take_a {
                out.push(a[i]);
                i += 1;
            } else if take_b {
                out.push((b[j].0, k * b[j].1));
                j += 1;
            } else {
                let s = a[i].1 + k * b[j].1;
                if s != 0.0 {
                    out.push((a[i].0, s));
                }
                i += 1;
                j += 1;
            }
        }
        self.terms = out;
    }
    fn scaled(&self, k: f64) -> Self {
        if k == 0.0 {
            return AffExpr::default();
        }
        AffExpr {
            constant: k * self.constant,
            terms: self.terms.iter().map(|&(z, c)| (z, k * c)).collect(),
        }
    }
}

impl fmt::Display for AffExpr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.constant)?;
        for (z, k) in &self.terms {
            write!(f, " + {}·z{}", k, z.0)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_scaled_merges_and_cancels() {
        let mut a = AffExpr::from_terms(1.0, [(DecisionVar(0), 2.0), (DecisionVar(2), 1.0)]);
        let b = AffExpr::from_terms(3.0, [(DecisionVar(1), 1.0), (DecisionVar(2), 0.5)]);
        a.add_scaled(&b, -2.0);
        assert_eq!(a.constant, -5.0);
        assert_eq!(a.terms(), &[(DecisionVar(0), 2.0), (DecisionVar(1), -2.0)]);
        assert_eq!(a.value(&[1.0, 1.0, 7.0]), -5.0);
    }
}
