//! Monomials: products of variables raised to positive integer powers.

use crate::Var;
use std::collections::HashMap;
use std::fmt;

/// A monomial `Π v^e` stored sparsely as `(variable, exponent)` pairs sorted by variable,
/// every exponent positive. The empty monomial is the constant `1`.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Monomial(Vec<(Var, u32)>);

impl Monomial {
    /// The constant monomial `1`.
    pub fn one() -> Monomial {
        Monomial(Vec::new())
    }

    /// The monomial `v`.
    pub fn var(v: Var) -> Monomial {
        Monomial(vec![(v, 1)])
    }

    /// Builds a monomial from arbitrary `(variable, exponent)` pairs (merged, zeros dropped).
    pub fn from_pairs(pairs: impl IntoIterator<Item = (Var, u32)>) -> Monomial {
        let mut v: Vec<(Var, u32)> = pairs.into_iter().filter(|p| p.1 > 0).collect();
        v.sort_by_key(|p| p.0);
        let mut out: Vec<(Var, u32)> = Vec::with_capacity(v.len());
        for (var, e) in v {
            match out.last_mut() {
                Some(last) if last.0 == var => last.1 += e,
                _ => out.push((var, e)),
            }
        }
        Monomial(out)
    }

    /// The `(variable, exponent)` pairs, sorted by variable.
    pub fn pairs(&self) -> &[(Var, u32)] {
        &self.0
    }

    /// Total degree.
    pub fn degree(&self) -> u32 {
        self.0.iter().map(|p| p.1).sum()
    }

    /// Exponent of `v` (0 when absent).
    pub fn exponent(&self, v: Var) -> u32 {
        self.0.iter().find(|p| p.0 == v).map(|p| p.1).unwrap_or(0)
    }

    /// Whether this is the constant monomial.
    pub fn is_one(&self) -> bool {
        self.0.is_empty()
    }

    /// Product of two monomials.
    pub fn mul(&self, other: &Monomial) -> Monomial {
        let (a, b) = (&self.0, &other.0);
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].0.cmp(&b[j].0) {
                std::cmp::Ordering::Less => {
                    out.push(a[i]);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    out.push(b[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    out.push((a[i].0, a[i].1 + b[j].1));
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        Monomial(out)
    }

    /// The monomial without variable `v`, and the exponent `v` had.
    pub fn split_off(&self, v: Var) -> (Monomial, u32) {
        let mut e = 0;
        let rest = self
            .0
            .iter()
            .filter(|p| {
                if p.0 == v {
                    e = p.1;
                    false
                } else {
                    true
                }
            })
            .copied()
            .collect();
        (Monomial(rest), e)
    }

    /// Value at a point given by a lookup; `None` when a variable has no value.
    pub fn eval_with(&self, value: impl Fn(Var) -> Option<f64>) -> Option<f64> {
        let mut acc = 1.0;
        for &(v, e) in &self.0 {
            acc *= value(v)?.powi(e as i32);
        }
        Some(acc)
    }

    /// Value at a point given as a map.
    pub fn eval(&self, point: &HashMap<Var, f64>) -> Option<f64> {
        self.eval_with(|v| point.get(&v).copied())
    }

    /// The variables occurring in the monomial.
    pub fn vars(&self) -> impl Iterator<Item = Var> + '_ {
        self.0.iter().map(|p| p.0)
    }

    /// All monomials in `vars` of total degree between `min_deg` and `max_deg` inclusive,
    /// in graded order (degree first).
    pub fn all_up_to(vars: &[Var], min_deg: u32, max_deg: u32) -> Vec<Monomial> {
        let mut sorted: Vec<Var> = vars.to_vec();
        sorted.sort();
        sorted.dedup();
        let mut out = Vec::new();
        for d in min_deg..=max_deg {
            let mut cur = Vec::new();
            gen_degree(&sorted, d, 0, &mut cur, &mut out);
        }
        out
    }
}

fn gen_degree(
    vars: &[Var],
    remaining: u32,
    start: usize,
    cur: &mut Vec<(Var, u32)>,
    out: &mut Vec<Monomial>,
) {
    if remaining == 0 {
        out.push(Monomial(cur.clone()));
        return;
    }
    for i in start..vars.len() {
        for e in (1..=remaining).rev() {
            cur.push((vars[i], e));
            gen_degree(vars, remaining - e, i + 1, cur, out);
            cur.pop();
        }
    }
}

impl fmt::Display for Monomial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, "1");
        }
        for (k, (v, e)) in self.0.iter().enumerate() {
            if k > 0 {
                write!(f, "*")?;
            }
            if *e == 1 {
                write!(f, "{v}")?;
            } else {
                write!(f, "{v}^{e}")?;
            }
        }
        Ok(())
    }
}

impl fmt::Debug for Monomial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_counts() {
        let x = Var::new("mx");
        let y = Var::new("my");
        let z = Var::new("mz");
        assert_eq!(Monomial::all_up_to(&[x, y, z], 0, 2).len(), 10);
        assert_eq!(Monomial::all_up_to(&[x, y], 0, 3).len(), 10);
        assert_eq!(Monomial::all_up_to(&[x], 2, 2).len(), 1);
    }

    #[test]
    fn mul_merges() {
        let x = Var::new("mx");
        let y = Var::new("my");
        let a = Monomial::from_pairs([(x, 2), (y, 1)]);
        let b = Monomial::from_pairs([(y, 3)]);
        let c = a.mul(&b);
        assert_eq!(c.exponent(x), 2);
        assert_eq!(c.exponent(y), 4);
        assert_eq!(c.degree(), 6);
    }
}
