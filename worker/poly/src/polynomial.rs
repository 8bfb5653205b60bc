//! Sparse multivariate polynomials `Σ c_m · m` over named variables.

use crate::{AffExpr, Coefficient, Monomial, Var};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

/// A sparse polynomial with coefficients of type `C` (no zero terms stored).
#[derive(Clone, PartialEq)]
pub struct Polynomial<C: Coefficient> {
    terms: BTreeMap<Monomial, C>,
}

/// A polynomial with real coefficients.
pub type Poly = Polynomial<f64>;
/// A polynomial whose coefficients are affine in decision variables (what SOS constraints
/// are written in).
pub type PolyAff = Polynomial<AffExpr>;

impl<C: Coefficient> Default for Polynomial<C> {
    fn default() -> Self {
        Polynomial {
            terms: BTreeMap::new(),
        }
    }
}

impl<C: Coefficient> Polynomial<C> {
    /// The zero polynomial.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The constant polynomial `c`.
    pub fn constant(c: C) -> Self {
        let mut p = Self::zero();
        p.add_term(Monomial::one(), &c, 1.0);
        p
    }

    /// `c · m`.
    pub fn term(m: Monomial, c: C) -> Self {
        let mut p = Self::zero();
        p.add_term(m, &c, 1.0);
        p
    }

    /// `self += k · c · m`.
    pub fn add_term(&mut self, m: Monomial, c: &C, k: f64) {
        use std::collections::btree_map::Entry;
        match self.terms.entry(m) {
            Entry::Occupied(mut o) => {
                o.get_mut().add_scaled(c, k);
                if o.get().is_zero() {
                    o.remove();
                }
            }
            Entry::Vacant(v) => {
                let s = c.scaled(k);
                if !s.is_zero() {
                    v.insert(s);
                }
            }
        }
    }

    /// The terms, in monomial order.
    pub fn terms(&self) -> impl Iterator<Item = (&Monomial, &C)> {
        self.terms.iter()
    }

    /// Number of (non-zero) terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the polynomial is zero.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Whether there are no terms (the same as [`Polynomial::is_zero`]).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Coefficient of `m` (zero when absent).
    pub fn coeff(&self, m: &Monomial) -> C {
        self.terms.get(m).cloned().unwrap_or_else(C::zero)
    }

    /// Total degree (0 for the zero polynomial).
    pub fn degree(&self) -> u32 {
        self.terms.keys().map(Monomial::degree).max().unwrap_or(0)
    }

    /// Highest exponent of `v`.
    pub fn degree_in(&self, v: Var) -> u32 {
        self.terms.keys().map(|m| m.exponent(v)).max().unwrap_or(0)
    }

    /// The variables that occur.
    pub fn vars(&self) -> BTreeSet<Var> {
        self.terms.keys().flat_map(|m| m.vars()).collect()
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Self {
        let mut p = Self::zero();
        if k == 0.0 {
            return p;
        }
        for (m, c) in &self.terms {
            p.terms.insert(m.clone(), c.scaled(k));
        }
        p
    }

    /// `self += k · other`.
    pub fn add_scaled(&mut self, other: &Self, k: f64) {
        for (m, c) in &other.terms {
            self.add_term(m.clone(), c, k);
        }
    }

    /// Product with a real polynomial.
    pub fn mul_poly(&self, q: &Poly) -> Self {
        let mut out = Self::zero();
        for (m1, c1) in &self.terms {
            for (m2, c2) in &q.terms {
                out.add_term(m1.mul(m2), c1, *c2);
            }
        }
        out
    }

    /// Partial derivative with respect to `v`.
    pub fn derivative(&self, v: Var) -> Self {
        let mut out = Self::zero();
        for (m, c) in &self.terms {
            let (rest, e) = m.split_off(v);
            if e == 0 {
                continue;
            }
            let nm = rest.mul(&Monomial::from_pairs([(v, e - 1)]));
            out.add_term(nm, c, e as f64);
        }
        out
    }

    /// **Simultaneous** substitution: every variable `v` in `subs` is replaced by `subs[v]`
    /// at once (so `x ↦ y, y ↦ x` swaps them); other variables stay. This is the composition
    /// `p(f(x))` even when the components of `f` couple the variables.
    pub fn compose(&self, subs: &HashMap<Var, Poly>) -> Self {
        let mut powers: HashMap<(Var, u32), Poly> = HashMap::new();
        let mut out = Self::zero();
        for (m, c) in &self.terms {
            let mut prod = Poly::constant(1.0);
            for &(v, e) in m.pairs() {
                let factor = match subs.get(&v) {
                    Some(s) => powers.entry((v, e)).or_insert_with(|| s.pow(e)).clone(),
                    None => Poly::term(Monomial::from_pairs([(v, e)]), 1.0),
                };
                prod = &prod * &factor;
            }
            for (pm, pc) in &prod.terms {
                out.add_term(pm.clone(), c, *pc);
            }
        }
        out
    }

    /// Value at a point: variables looked up by `value`; `None` when one has no value.
    pub fn eval_with(&self, value: impl Fn(Var) -> Option<f64>) -> Option<C> {
        let mut acc = C::zero();
        for (m, c) in &self.terms {
            let mv = m.eval_with(&value)?;
            acc.add_scaled(c, mv);
        }
        Some(acc)
    }

    /// Maps every coefficient through `f` (zero results dropped).
    pub fn map_coeffs<D: Coefficient>(&self, f: impl Fn(&C) -> D) -> Polynomial<D> {
        let mut out = Polynomial::<D>::zero();
        for (m, c) in &self.terms {
            out.add_term(m.clone(), &f(c), 1.0);
        }
        out
    }
}

impl Poly {
    /// The polynomial `v`.
    pub fn var(v: Var) -> Poly {
        Poly::term(Monomial::var(v), 1.0)
    }

    /// `self^n`, by repeated squaring.
    pub fn pow(&self, n: u32) -> Poly {
        let mut result = Poly::constant(1.0);
        let mut base = self.clone();
        let mut n = n;
        while n > 0 {
            if n & 1 == 1 {
                result = &result * &base;
            }
            n >>= 1;
            if n > 0 {
                base = &base * &base;
            }
        }
        result
    }

    /// Value at a point given as a map; `None` when a variable has no value.
    pub fn eval(&self, point: &HashMap<Var, f64>) -> Option<f64> {
        self.eval_with(|v| point.get(&v).copied())
    }

    /// Largest absolute coefficient.
    pub fn max_abs_coeff(&self) -> f64 {
        self.terms.values().fold(0.0, |a, c| a.max(c.abs()))
    }

    /// The same polynomial with affine (constant) coefficients.
    pub fn to_aff(&self) -> PolyAff {
        self.map_coeffs(|&c| AffExpr::constant(c))
    }
}

impl PolyAff {
    /// The real polynomial obtained by giving decision variables the values `z`.
    pub fn value(&self, z: &[f64]) -> Poly {
        self.map_coeffs(|c| c.value(z))
    }
}

impl<C: Coefficient> Add for &Polynomial<C> {
    type Output = Polynomial<C>;
    fn add(self, rhs: Self) -> Polynomial<C> {
        let mut out = self.clone();
        out.add_scaled(rhs, 1.0);
        out
    }
}

impl<C: Coefficient> Sub for &Polynomial<C> {
    type Output = Polynomial<C>;
    fn sub(self, rhs: Self) -> Polynomial<C> {
        let mut out = self.clone();
        out.add_scaled(rhs, -1.0);
        out
    }
}

impl<C: Coefficient> Add for Polynomial<C> {
    type Output = Polynomial<C>;
    fn add(mut self, rhs: Self) -> Polynomial<C> {
        self.add_scaled(&rhs, 1.0);
        self
    }
}

impl<C: Coefficient> Sub for Polynomial<C> {
    type Output = Polynomial<C>;
    fn sub(mut self, rhs: Self) -> Polynomial<C> {
        self.add_scaled(&rhs, -1.0);
        self
    }
}

impl<C: Coefficient> Neg for &Polynomial<C> {
    type Output = Polynomial<C>;
    fn neg(self) -> Polynomial<C> {
        self.scale(-1.0)
    }
}

impl<C: Coefficient> Neg for Polynomial<C> {
    type Output = Polynomial<C>;
    fn neg(self) -> Polynomial<C> {
        self.scale(-1.0)
    }
}

impl<C: Coefficient> Mul<&Poly> for &Polynomial<C> {
    type Output = Polynomial<C>;
    fn mul(self, rhs: &Poly) -> Polynomial<C> {
        self.mul_poly(rhs)
    }
}

impl<C: Coefficient> Mul<Poly> for Polynomial<C> {
    type Output = Polynomial<C>;
    fn mul(self, rhs: Poly) -> Polynomial<C> {
        self.mul_poly(&rhs)
    }
}

impl From<f64> for Poly {
    fn from(c: f64) -> Poly {
        Poly::constant(c)
    }
}

impl From<Var> for Poly {
    fn from(v: Var) -> Poly {
        Poly::var(v)
    }
}

impl fmt::Display for Poly {
    /// Full-precision text that [`crate::parse_poly`] reads back exactly.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        // Highest degree first reads like a textbook.
        let mut ts: Vec<(&Monomial, &f64)> = self.terms.iter().collect();
        ts.sort_by(|a, b| b.0.degree().cmp(&a.0.degree()).then(a.0.cmp(b.0)));
        for (k, (m, c)) in ts.into_iter().enumerate() {
            let c = *c;
            let (sign, mag) = if c < 0.0 { ("-", -c) } else { ("+", c) };
            if k == 0 {
                if sign == "-" {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            if m.is_one() {
                write!(f, "{mag:?}")?;
            } else if mag == 1.0 {
                write!(f, "{m}")?;
            } else {
                write!(f, "{mag:?}*{m}")?;
            }
        }
        Ok(())
    }
}

impl<C: Coefficient> fmt::Debug for Polynomial<C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_map().entries(self.terms.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x() -> Var {
        Var::new("px")
    }
    fn y() -> Var {
        Var::new("py")
    }

    #[test]
    fn simultaneous_substitution_swaps() {
        // p = x^2 y; x ↦ y, y ↦ x  ⇒  y^2 x (sequential substitution would give x^3 or y^3).
        let p = Poly::term(Monomial::from_pairs([(x(), 2), (y(), 1)]), 1.0);
        let subs = HashMap::from([(x(), Poly::var(y())), (y(), Poly::var(x()))]);
        let q = p.compose(&subs);
        assert_eq!(
            q,
            Poly::term(Monomial::from_pairs([(y(), 2), (x(), 1)]), 1.0)
        );
    }

    #[test]
    fn derivative_and_pow() {
        let p = (&Poly::var(x()) + &Poly::constant(1.0)).pow(3);
        let d = p.derivative(x());
        let pt = HashMap::from([(x(), 2.0)]);
        assert_eq!(p.eval(&pt), Some(27.0));
        assert_eq!(d.eval(&pt), Some(27.0));
    }
}
