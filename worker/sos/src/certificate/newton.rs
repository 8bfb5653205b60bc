//! Gram basis for `p ∈ Σ[x]` pruned with the Newton polytope (Reznick): a monomial `m` can
//! occur in an SOS decomposition of `p` only if `2m ∈ New(p)`.

use smallgain_poly::{Monomial, Var};
use std::collections::BTreeSet;

/// A Gram basis that loses no SOS decomposition of a polynomial with the given support.
///
/// Two exact prunings: (1) the bounding box of `½·New(p)` per variable and in total degree;
/// (2) diagonal consistency — if `m²` is not in the support and no two *distinct* basis
/// monomials multiply to `m²`, then `Q_mm = 0`, so positive semidefiniteness forces the whole
/// row of `m` to vanish and `m` is dropped; repeated until nothing changes.
pub fn newton_basis(support: &BTreeSet<Monomial>, vars: &[Var]) -> Vec<Monomial> {
    if support.is_empty() {
        return Vec::new();
    }
    let mut vars: Vec<Var> = vars.to_vec();
    for m in support {
        vars.extend(m.vars());
    }
    vars.sort();
    vars.dedup();

    let min_deg = support.iter().map(Monomial::degree).min().unwrap_or(0);
    let max_deg = support.iter().map(Monomial::degree).max().unwrap_or(0);
    let lo_d = min_deg.div_ceil(2);
    let hi_d = max_deg / 2;
    let bounds: Vec<(u32, u32)> = vars
        .iter()
        .map(|&v| {
            let lo = support.iter().map(|m| m.exponent(v)).min().unwrap_or(0);
            let hi = support.iter().map(|m| m.exponent(v)).max().unwrap_or(0);
            (lo.div_ceil(2), hi / 2)
        })
        .collect();
    if lo_d > hi_d {
        return Vec::new();
    }
    let mut basis: Vec<Monomial> = Monomial::all_up_to(&vars, lo_d, hi_d)
        .into_iter()
        .filter(|m| {
            vars.iter()
                .zip(&bounds)
                .all(|(&v, &(lo, hi))| (lo..=hi).contains(&m.exponent(v)))
        })
        .collect();

    loop {
        let set: BTreeSet<Monomial> = basis.iter().cloned().collect();
        let before = basis.len();
        basis.retain(|m| {
            let sq = m.mul(m);
            if support.contains(&sq) {
                return true;
            }
            // Is m² = a·b for distinct a, b in the basis?
            set.iter().any(|a| {
                a != m && divides(a, &sq) && {
                    let b = quotient(&sq, a);
                    b != *a && set.contains(&b)
                }
            })
        });
        if basis.len() == before {
            break;
        }
    }
    basis
}

fn divides(a: &Monomial, m: &Monomial) -> bool {
    a.pairs().iter().all(|&(v, e)| m.exponent(v) >= e)
}

fn quotient(m: &Monomial, a: &Monomial) -> Monomial {
    Monomial::from_pairs(m.pairs().iter().map(|&(v, e)| (v, e - a.exponent(v))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motzkin_basis_is_the_four_monomials() {
        let x = Var::new("nx");
        let y = Var::new("ny");
        let support: BTreeSet<Monomial> = [
            Monomial::from_pairs([(x, 4), (y, 2)]),
            Monomial::from_pairs([(x, 2), (y, 4)]),
            Monomial::from_pairs([(x, 2), (y, 2)]),
            Monomial::one(),
        ]
        .into_iter()
        .collect();
        let b = newton_basis(&support, &[x, y]);
        let want: BTreeSet<Monomial> = [
            Monomial::one(),
            Monomial::from_pairs([(x, 1), (y, 1)]),
            Monomial::from_pairs([(x, 2), (y, 1)]),
            Monomial::from_pairs([(x, 1), (y, 2)]),
        ]
        .into_iter()
        .collect();
        assert_eq!(b.into_iter().collect::<BTreeSet<_>>(), want);
    }

    #[test]
    fn dense_quartic_keeps_full_basis() {
        let x = Var::new("nx");
        let support: BTreeSet<Monomial> = (0..=4).map(|e| Monomial::from_pairs([(x, e)])).collect();
        assert_eq!(newton_basis(&support, &[x]).len(), 3);
    }
}
