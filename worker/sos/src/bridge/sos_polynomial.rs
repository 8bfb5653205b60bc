//! `p ∈ Σ[x]` ⇔ `p ≡ b(x)ᵀ Q b(x)` for some `Q ⪰ 0`: one Gram block plus one linear equality
//! per monomial.

use crate::certificate::newton_basis;
use crate::program::{ConstraintRef, GramBlock, SosConstraint, SosProgram};
use smallgain_poly::{AffExpr, Coefficient, Monomial, PolyAff};
use std::collections::BTreeSet;

/// The polynomial `b(x)ᵀ Q b(x) = Σ_i Q_ii b_i² + Σ_{i<j} 2 Q_ij b_i b_j`.
pub(crate) fn gram_polynomial(g: &GramBlock) -> PolyAff {
    let mut p = PolyAff::zero();
    for j in 0..g.size() {
        for i in 0..=j {
            let w = if i == j { 1.0 } else { 2.0 };
            let m = g.basis[i].mul(&g.basis[j]);
            p.add_term(m, &AffExpr::var(g.entry(i, j), w), 1.0);
        }
    }
    p
}

/// Adds "`p − margin` is SOS": a Newton-pruned Gram block and coefficient matching.
pub(crate) fn sos_polynomial(
    prog: &mut SosProgram,
    name: &str,
    p: &PolyAff,
    margin: f64,
) -> ConstraintRef {
    let mut q = p.clone();
    if margin != 0.0 {
        q.add_term(Monomial::one(), &AffExpr::constant(-margin), 1.0);
    }
    let support: BTreeSet<Monomial> = q.terms().map(|(m, _)| m.clone()).collect();
    let vars: Vec<_> = q.vars().into_iter().collect();
    let basis = newton_basis(&support, &vars);
    let gram = if basis.is_empty() {
        None
    } else {
        let (s, block) = prog.new_sos(&basis);
        // q − s ≡ 0, coefficient by coefficient.
        let diff = &q - &s;
        for (m, c) in diff.terms() {
            prog.add_eq(&format!("{name}: coefficient of {m}"), c.clone());
        }
        Some(block)
    };
    if gram.is_none() {
        for (m, c) in q.terms() {
            if !c.is_zero() {
                prog.add_eq(&format!("{name}: coefficient of {m}"), c.clone());
            }
        }
    }
    let idx = prog.sos.len();
    prog.sos.push(SosConstraint {
        name: name.to_string(),
        poly: q,
        gram,
    });
    ConstraintRef {
        sos: idx,
        multipliers: Vec::new(),
    }
}
