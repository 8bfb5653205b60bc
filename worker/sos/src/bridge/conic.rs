//! The whole program as `min qᵀx  s.t.  A x + s = b,  s ∈ K` with
//! `K = {0}^e × ℝ₊^l × Π S₊(k_i)` (Clarabel's standard form).
//!
//! Coefficient-matching equalities are eliminated rather than passed to the solver (the
//! "image" form of an SOS program, as SeDuMi users know it from the dual): in every equality a
//! Gram entry that occurs in no other equality is solved for and substituted into its PSD row.
//! For the room program this shrinks the KKT system from 264 to about 170 rows; since its
//! factorisation is nearly dense, that is most of the solve time.

use crate::program::{Sense, SosProgram, VarKind};
use crate::solver::{Cone, ConicProblem};
use smallgain_poly::{AffExpr, Coefficient, DecisionVar};

/// How each decision variable of the program is recovered from the solver's columns.
#[derive(Clone, Debug)]
pub(crate) struct ColumnMap {
    /// Per program variable: its value as an affine expression in solver columns.
    pub(crate) of_var: Vec<AffExpr>,
}

impl ColumnMap {
    /// Program variable values from solver column values.
    pub(crate) fn recover(&self, cols: &[f64]) -> Vec<f64> {
        self.of_var.iter().map(|e| e.value(cols)).collect()
    }
}

pub(crate) fn compile(prog: &SosProgram) -> (ConicProblem, ColumnMap) {
    let n = prog.kinds.len();
    let eqs: Vec<&AffExpr> = prog
        .linear
        .iter()
        .filter(|c| c.sense == Sense::Eq)
        .map(|c| &c.expr)
        .collect();

    // Occurrences of every variable across equalities.
    let mut count = vec![0u32; n];
    for e in &eqs {
        for (z, _) in e.terms() {
            count[z.0] += 1;
        }
    }
    // Pivot selection: a Gram entry occurring only in this equality.
    let mut subst: Vec<Option<AffExpr>> = vec![None; n];
    let mut kept_eqs: Vec<&AffExpr> = Vec::new();
    for e in &eqs {
        let pivot = e.terms().iter().find(|(z, k)| {
            matches!(prog.kinds[z.0], VarKind::Gram { .. })
                && count[z.0] == 1
                && subst[z.0].is_none()
                && k.abs() > 0.0
        });
        match pivot {
            Some(&(p, k)) => {
                // k·p + rest = 0  ⇒  p = −rest/k
                let mut rest = (*e).clone();
                rest.add_term(p, -k);
                subst[p.0] = Some(rest.scaled(-1.0 / k));
            }
            None => kept_eqs.push(e),
        }
    }
    // Solver columns: every variable that is not substituted.
    let mut col_of = vec![usize::MAX; n];
    let mut ncols = 0;
    for j in 0..n {
        if subst[j].is_none() {
            col_of[j] = ncols;
            ncols += 1;
        }
    }
    // Program variable → affine expression in columns (substitutions only reference columns:
    // a pivot occurs in one equality only, so no other pivot's expression contains it).
    let of_var: Vec<AffExpr> = (0..n)
        .map(|j| match &subst[j] {
            None => AffExpr::var(DecisionVar(col_of[j]), 1.0),
            Some(e) => AffExpr::from_terms(
                e.constant,
                e.terms()
                    .iter()
                    .map(|&(z, k)| (DecisionVar(col_of[z.0]), k)),
            ),
        })
        .collect();
    let to_cols = |e: &AffExpr| -> AffExpr {
        let mut out = AffExpr::constant(e.constant);
        for &(z, k) in e.terms() {
            out.add_scaled(&of_var[z.0], k);
        }
        out
    };

    let mut cp = ConicProblem::new(ncols);
    let obj = to_cols(&prog.objective);
    for (z, k) in obj.terms() {
        cp.q[z.0] += k;
    }
    cp.q0 = obj.constant;
    // Each row is s = expr (in columns): b = expr.constant, A = −expr.coefficients.
    let push = |cp: &mut ConicProblem, expr: &AffExpr| {
        let row = cp.push_row(expr.constant);
        for (z, k) in expr.terms() {
            cp.push_entry(row, z.0, -k);
        }
    };

    for e in &kept_eqs {
        push(&mut cp, &to_cols(e));
    }
    cp.cones.push(Cone::Zero(kept_eqs.len()));

    let mut nn_rows = 0;
    for lc in prog.linear.iter().filter(|c| c.sense == Sense::Ge) {
        push(&mut cp, &to_cols(&lc.expr));
        nn_rows += 1;
    }
    for (j, kind) in prog.kinds.iter().enumerate() {
        if *kind == VarKind::NonNeg {
            push(&mut cp, &of_var[j]);
            nn_rows += 1;
        }
    }
    cp.cones.push(Cone::NonNeg(nn_rows));

    // PSD triangle cones: s = svec(Q), upper triangle column-major, off-diagonals ×√2.
    // A 2×2 block is a second-order cone instead (cheaper per iteration):
    // [[a, b], [b, c]] ⪰ 0  ⇔  (a + c, a − c, 2b) ∈ SOC₃.
    for g in &prog.grams {
        let k = g.size();
        if k == 2 {
            let (a, b, c) = (
                &of_var[g.entry(0, 0).0],
                &of_var[g.entry(0, 1).0],
                &of_var[g.entry(1, 1).0],
            );
            let mut sum = a.clone();
            sum.add_scaled(c, 1.0);
            let mut diff = a.clone();
            diff.add_scaled(c, -1.0);
            push(&mut cp, &sum);
            push(&mut cp, &diff);
            push(&mut cp, &b.scaled(2.0));
            cp.cones.push(Cone::SecondOrder(3));
            continue;
        }
        for j in 0..k {
            for i in 0..=j {
                let w = if i == j {
                    1.0
                } else {
                    std::f64::consts::SQRT_2
                };
                push(&mut cp, &of_var[g.entry(i, j).0].scaled(w));
            }
        }
        cp.cones.push(Cone::PsdTriangle(k));
    }
    cp.cones.retain(|c| !c.is_empty());
    (cp, ColumnMap { of_var })
}
