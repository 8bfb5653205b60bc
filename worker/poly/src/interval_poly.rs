//! Polynomials whose coefficients are intervals, computed with outward rounding: the rigorous
//! twin of [`Poly`] arithmetic. Every operation returns a polynomial whose coefficient
//! intervals contain the coefficients of the exact (real-arithmetic) result of the same
//! operation on any polynomials inside the operands' coefficient boxes. A [`Poly`]'s `f64`
//! coefficients are taken as exact numbers ([`IntervalPoly::from_poly`]).
//!
//! What a prover then needs ([`IntervalPoly::split`]): a midpoint polynomial with `f64`
//! coefficients and, per monomial, a radius (rounded up) with `|c − mid| ≤ rad` for every `c`
//! in the coefficient interval.

use crate::{Distribution, MomentError, Monomial, Poly, Var};
use inari::Interval;
use std::collections::{BTreeMap, HashMap};

/// `[v, v]` (an `f64` is an exact real).
pub fn point(v: f64) -> Interval {
    Interval::try_from((v, v)).unwrap_or(Interval::ENTIRE)
}

/// `x^n` by repeated outward-rounded multiplication (inari's `powi` needs its `gmp` feature).
pub fn ipow(x: Interval, n: u32) -> Interval {
    (0..n).fold(point(1.0), |acc, _| acc * x)
}

/// A polynomial with interval coefficients (no identically-zero terms stored).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IntervalPoly {
    terms: BTreeMap<Monomial, Interval>,
}

impl IntervalPoly {
    /// The zero polynomial.
    pub fn zero() -> Self {
        Self::default()
    }

    /// The constant `c`.
    pub fn constant(c: Interval) -> Self {
        let mut p = Self::zero();
        p.add_term(Monomial::one(), c);
        p
    }

    /// The variable `v`.
    pub fn var(v: Var) -> Self {
        let mut p = Self::zero();
        p.add_term(Monomial::var(v), point(1.0));
        p
    }

    /// `p` with its `f64` coefficients as exact (point) intervals.
    pub fn from_poly(p: &Poly) -> Self {
        IntervalPoly {
            terms: p.terms().map(|(m, &c)| (m.clone(), point(c))).collect(),
        }
    }

    /// `self += c · m`.
    pub fn add_term(&mut self, m: Monomial, c: Interval) {
        if c == point(0.0) {
            return;
        }
        use std::collections::btree_map::Entry;
        match self.terms.entry(m) {
            Entry::Occupied(mut o) => {
                let s = *o.get() + c;
                if s == point(0.0) {
                    o.remove();
                } else {
                    *o.get_mut() = s;
                }
            }
            Entry::Vacant(v) => {
                v.insert(c);
            }
        }
    }

    /// The terms, in monomial order.
    pub fn terms(&self) -> impl Iterator<Item = (&Monomial, &Interval)> {
        self.terms.iter()
    }

    /// Number of stored terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether no term is stored.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The coefficient interval of `m` (`[0, 0]` when absent).
    pub fn coeff(&self, m: &Monomial) -> Interval {
        self.terms.get(m).copied().unwrap_or(point(0.0))
    }

    /// `k · self`.
    pub fn scale(&self, k: Interval) -> Self {
        let mut out = Self::zero();
        for (m, &c) in &self.terms {
            out.add_term(m.clone(), k * c);
        }
        out
    }

    /// `self + other`.
    pub fn add(&self, other: &Self) -> Self {
        let mut out = self.clone();
        for (m, &c) in &other.terms {
            out.add_term(m.clone(), c);
        }
        out
    }

    /// `self − other`.
    pub fn sub(&self, other: &Self) -> Self {
        let mut out = self.clone();
        for (m, &c) in &other.terms {
            out.add_term(m.clone(), -c);
        }
        out
    }

    /// `self · other`.
    pub fn mul(&self, other: &Self) -> Self {
        let mut out = Self::zero();
        for (m1, &c1) in &self.terms {
            for (m2, &c2) in &other.terms {
                out.add_term(m1.mul(m2), c1 * c2);
            }
        }
        out
    }

    /// `self^n` (square and multiply).
    pub fn pow(&self, n: u32) -> Self {
        let mut result = Self::constant(point(1.0));
        let mut base = self.clone();
        let mut e = n;
        while e > 0 {
            if e & 1 == 1 {
                result = result.mul(&base);
            }
            e >>= 1;
            if e > 0 {
                base = base.mul(&base);
            }
        }
        result
    }

    /// Simultaneous substitution `v ↦ subs[v]` (other variables stay), as
    /// [`crate::Polynomial::compose`].
    pub fn compose(&self, subs: &HashMap<Var, IntervalPoly>) -> Self {
        let mut powers: HashMap<(Var, u32), IntervalPoly> = HashMap::new();
        let mut out = Self::zero();
        for (m, &c) in &self.terms {
            let mut prod = Self::constant(c);
            for &(v, e) in m.pairs() {
                match subs.get(&v) {
                    Some(s) => {
                        let f = powers.entry((v, e)).or_insert_with(|| s.pow(e));
                        prod = prod.mul(f);
                    }
                    None => {
                        let mono = Monomial::from_pairs([(v, e)]);
                        prod = IntervalPoly {
                            terms: prod
                                .terms
                                .into_iter()
                                .map(|(k, c)| (k.mul(&mono), c))
                                .collect(),
                        };
                    }
                }
            }
            for (pm, pc) in prod.terms {
                out.add_term(pm, pc);
            }
        }
        out
    }

    /// `E[self]` over independent noise variables, from enclosures of their raw moments
    /// ([`Distribution::moment_enclosure`]); the other variables stay.
    pub fn expectation(&self, noise: &[(Var, Distribution)]) -> Result<Self, MomentError> {
        let mut out = Self::zero();
        for (m, &c) in &self.terms {
            let mut factor = point(1.0);
            let mut rest: Vec<(Var, u32)> = Vec::with_capacity(m.pairs().len());
            for &(v, e) in m.pairs() {
                match noise.iter().find(|(nv, _)| *nv == v) {
                    Some((_, d)) => factor *= d.moment_enclosure(e, v)?,
                    None => rest.push((v, e)),
                }
            }
            out.add_term(Monomial::from_pairs(rest), factor * c);
        }
        Ok(out)
    }

    /// The midpoint polynomial and each monomial's radius (rounded up): every polynomial in
    /// the coefficient box is `mid + Σ_m e_m·m` with `|e_m| ≤ rad_m`. A coefficient interval
    /// with an infinite end gives an infinite radius.
    pub fn split(&self) -> (Poly, Vec<(Monomial, f64)>) {
        let mut mid = Poly::zero();
        let mut rad = Vec::new();
        for (m, c) in &self.terms {
            let (lo, hi) = (c.inf(), c.sup());
            let md = if lo.is_finite() && hi.is_finite() {
                let md = c.mid();
                if md.is_finite() {
                    md
                } else {
                    0.0
                }
            } else {
                0.0
            };
            mid.add_term(m.clone(), &md, 1.0);
            // |c − md| ≤ max(md − lo, hi − md), each difference rounded up.
            let r = (point(md) - point(lo))
                .sup()
                .max((point(hi) - point(md)).sup());
            let r = if r.is_nan() {
                f64::INFINITY
            } else {
                r.max(0.0)
            };
            if r > 0.0 {
                rad.push((m.clone(), r));
            }
        }
        (mid, rad)
    }

    /// Whether every coefficient interval contains the matching coefficient of `p` (as an
    /// exact number), and `p` has no term outside them.
    pub fn contains(&self, p: &Poly) -> bool {
        p.terms().all(|(m, &c)| self.coeff(m).contains(c))
            && self
                .terms
                .iter()
                .all(|(m, c)| p.terms().any(|(pm, _)| pm == m) || c.contains(0.0))
    }
}

impl From<&Poly> for IntervalPoly {
    fn from(p: &Poly) -> Self {
        IntervalPoly::from_poly(p)
    }
}

impl Distribution {
    /// An interval containing the raw moment `E[s^k]` (the same formulas as
    /// [`Distribution::moment`] in outward-rounded interval arithmetic).
    pub fn moment_enclosure(&self, k: u32, var: Var) -> Result<Interval, MomentError> {
        self.validate(var)?;
        if k == 0 {
            return Ok(point(1.0));
        }
        let fact = |j: u32| (1..=j).fold(point(1.0), |acc, i| acc * point(i as f64));
        Ok(match self {
            Distribution::StandardNormal => std_normal_moment(k),
            Distribution::Normal { mean, std } => shifted(k, *mean, *std, std_normal_moment),
            Distribution::Exponential { rate } => fact(k) / ipow(point(*rate), k),
            Distribution::Laplace { mean, scale } => shifted(k, *mean, *scale, |j| {
                if j % 2 == 1 {
                    point(0.0)
                } else {
                    fact(j)
                }
            }),
            Distribution::Uniform { a, b } => {
                let e = k + 1;
                (ipow(point(*b), e) - ipow(point(*a), e))
                    / (point(k as f64 + 1.0) * (point(*b) - point(*a)))
            }
            Distribution::RawMoments(m) => {
                point(*m.get(k as usize - 1).ok_or(MomentError::MissingMoment {
                    var: var.name(),
                    order: k,
                    given: m.len(),
                })?)
            }
        })
    }
}

/// `Σ_j C(k,j) m^{k−j} σ^j E[L^j]`, enclosed.
fn shifted(k: u32, m: f64, sigma: f64, base: impl Fn(u32) -> Interval) -> Interval {
    let mut s = point(0.0);
    let mut binom = point(1.0);
    for j in 0..=k {
        if j > 0 {
            binom = binom * point((k - j + 1) as f64) / point(j as f64);
        }
        let term = binom * ipow(point(m), k - j) * ipow(point(sigma), j) * base(j);
        s += term;
    }
    s
}

fn std_normal_moment(k: u32) -> Interval {
    if k % 2 == 1 {
        return point(0.0);
    }
    let mut r = point(1.0);
    let mut j = k as i64 - 1;
    while j > 1 {
        r *= point(j as f64);
        j -= 2;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encloses_the_float_result_and_rounds_outward() {
        let x = Var::new("ip_x");
        let p = (&Poly::var(x).scale(0.1) + &Poly::constant(0.3)).pow(3);
        let ip = IntervalPoly::from_poly(&(&Poly::var(x).scale(0.1) + &Poly::constant(0.3))).pow(3);
        // The float result is one rounding of the same real result: inside up to an ulp or so,
        // and the enclosure is tight (relative width ~1e-15).
        for (m, c) in ip.terms() {
            let f = p.coeff(m);
            assert!((c.mid() - f).abs() <= 1e-15 * f.abs().max(1e-300) * 8.0);
            assert!(c.wid() <= 1e-14 * f.abs());
        }
        let (mid, rad) = ip.split();
        assert_eq!(mid.len(), ip.len());
        assert!(rad.iter().all(|(_, r)| *r >= 0.0 && *r < 1e-15));
    }

    #[test]
    fn normal_and_uniform_moments_are_enclosed() {
        let s = Var::new("ip_s");
        let d = Distribution::Normal {
            mean: 0.1,
            std: 0.3,
        };
        for k in 0..8 {
            let e = d.moment_enclosure(k, s).unwrap();
            let f = d.moment(k, s).unwrap();
            assert!((e.mid() - f).abs() <= 1e-14 * f.abs().max(1e-12), "k = {k}");
        }
        let u = Distribution::Uniform { a: -1.0, b: 3.0 };
        // E[s²] = (27 + 1)/(3·4) = 7/3.
        assert!(u.moment_enclosure(2, s).unwrap().contains(7.0 / 3.0));
        assert!(!u.moment_enclosure(2, s).unwrap().is_singleton());
    }
}
