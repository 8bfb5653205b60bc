//! `p ≥ 0` on `{g_k ≥ 0}` ⇐ `p − Σ_k σ_k g_k ∈ Σ[x]`, `σ_k ∈ Σ[x]` (Putinar / S-procedure).

use crate::certificate::{multiplier_basis, Multipliers};
use crate::program::{ConstraintRef, SosProgram};
use crate::set::BasicSet;
use smallgain_poly::{PolyAff, Var};
use std::collections::BTreeSet;

pub(crate) fn sos_in_semialgebraic_set(
    prog: &mut SosProgram,
    name: &str,
    p: &PolyAff,
    set: &BasicSet,
    multipliers: Multipliers,
    margin: f64,
) -> ConstraintRef {
    let mut vars: BTreeSet<Var> = p.vars();
    for g in &set.ineqs {
        vars.extend(g.vars());
    }
    let vars: Vec<Var> = vars.into_iter().collect();
    let p_deg = p.degree();
    let mut q = p.clone();
    let mut sigmas = Vec::with_capacity(set.ineqs.len());
    for g in &set.ineqs {
        let d = multipliers.degree_for(p_deg, g);
        let sigma = if d == 0 {
            PolyAff::constant(prog.new_nonneg())
        } else {
            prog.new_sos(&multiplier_basis(&vars, d)).0
        };
        q.add_scaled(&sigma.mul_poly(g), -1.0);
        sigmas.push(sigma);
    }
    let mut r = prog.add_sos(name, &q, margin);
    r.multipliers = sigmas;
    r
}
