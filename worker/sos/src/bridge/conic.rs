//! The whole program as `min qᵀx  s.t.  A x + s = b,  s ∈ K` with
//! `K = {0}^e × ℝ₊^l × Π S₊(k_i)` (Clarabel's standard form).

use crate::program::{Sense, SosProgram, VarKind};
use crate::solver::{Cone, ConicProblem};

pub(crate) fn compile(prog: &SosProgram) -> ConicProblem {
    let n = prog.kinds.len();
    let mut cp = ConicProblem::new(n);
    for (z, k) in prog.objective.terms() {
        cp.q[z.0] += k;
    }
    cp.q0 = prog.objective.constant;

    // Zero cone: Σ a x + c = 0  ⇔  Σ a x + s = −c, s = 0.
    let mut zero_rows = 0;
    for lc in prog.linear.iter().filter(|c| c.sense == Sense::Eq) {
        let row = cp.push_row(-lc.expr.constant);
        for (z, k) in lc.expr.terms() {
            cp.push_entry(row, z.0, *k);
        }
        zero_rows += 1;
    }
    cp.cones.push(Cone::Zero(zero_rows));

    // Non-negative cone: Σ a x + c ≥ 0  ⇔  −Σ a x + s = c, s ≥ 0.
    let mut nn_rows = 0;
    for lc in prog.linear.iter().filter(|c| c.sense == Sense::Ge) {
        let row = cp.push_row(lc.expr.constant);
        for (z, k) in lc.expr.terms() {
            cp.push_entry(row, z.0, -k);
        }
        nn_rows += 1;
    }
    for (j, kind) in prog.kinds.iter().enumerate() {
        if *kind == VarKind::NonNeg {
            let row = cp.push_row(0.0);
            cp.push_entry(row, j, -1.0);
            nn_rows += 1;
        }
    }
    cp.cones.push(Cone::NonNeg(nn_rows));

    // PSD triangle cones: s = svec(Q), upper triangle column-major, off-diagonals ×√2.
    for g in &prog.grams {
        let k = g.size();
        for j in 0..k {
            for i in 0..=j {
                let row = cp.push_row(0.0);
                let w = if i == j { 1.0 } else { std::f64::consts::SQRT_2 };
                cp.push_entry(row, g.entry(i, j).0, -w);
            }
        }
        cp.cones.push(Cone::PsdTriangle(k));
    }
    cp.cones.retain(|c| !c.is_empty());
    cp
}
