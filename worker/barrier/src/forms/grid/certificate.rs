//! The grid form as the rest of the system sees it: the in-memory [`Certificate`] of a proved
//! table (placeholder barrier fields, the table in [`Certificate::grid`]), its verification
//! record, the bound at a shorter horizon read from the proved table, and the re-proof of a
//! received certificate.

use super::{check, ln_kappa, GridCertificate, GridProof};
use crate::certificate::Verification;
use crate::certificate::{Certificate, CertificateMethod, ConditionCheck, SolverEvidence};
use crate::kushner::{KushnerBound, KushnerCase};
use crate::problem::CsbcProblem;
use crate::sum_to_max::{MaxForm, SumForm};
use cells::Grid;
use smallgain_poly::Poly;

use super::cells;
use super::round::exp_up;

/// The solver status a grid certificate carries in memory (no solver: an interval proof).
pub const GRID_SOLVER: &str = "none (interval proof of a dynamic programme's table)";

/// The verification record of a proved table: one condition naming what was proved.
pub fn verification(proof: &GridProof, horizon: u32, seconds: f64) -> Verification {
    Verification {
        conditions: vec![ConditionCheck {
            name: format!(
                "grid: Bellman inequality on {} free cells x {horizon} steps, B = 1 on {} fixed \
                 cells ({} cells)",
                proof.free_cells,
                proof.cells - proof.free_cells,
                proof.cells
            ),
            sampled_min: 0.0,
            proved_lower_bound: Some(0.0),
            proved: true,
            witness: None,
            boxes: proof.inequalities,
        }],
        verified: true,
        seconds,
    }
}

/// The bound of a proved table at `horizon` steps: `max_{X0} B_{T_d − horizon}` (the
/// dynamics are time-invariant, so step `T_d − h` of the table bounds a violation within `h`
/// steps); trivial beyond the table's horizon or for a malformed table.
pub fn bound_at(p: &CsbcProblem, g: &GridCertificate, horizon: u32) -> KushnerBound {
    let trivial = KushnerBound {
        value: 1.0,
        case: KushnerCase::Trivial,
    };
    if horizon > g.horizon || g.log10_b.len() != g.horizon as usize + 1 {
        return trivial;
    }
    let Ok(grid) = Grid::new(g.cuts.clone(), p.states.len()) else {
        return trivial;
    };
    let step = &g.log10_b[(g.horizon - horizon) as usize];
    if step.len() != grid.len() {
        return trivial;
    }
    let value = exp_up(ln_kappa(p, &grid, step)).min(1.0);
    if value >= 1.0 {
        return trivial;
    }
    KushnerBound {
        value,
        case: KushnerCase::Grid,
    }
}

/// A proved table in the certificate shape the report and `verify` read: method `grid`, the
/// barrier fields placeholders (`B = 0`, no gain), the table in `grid`.
pub fn grid_certificate(
    p: &CsbcProblem,
    controller: Vec<Poly>,
    g: GridCertificate,
    verification: Verification,
) -> Certificate {
    let bound = bound_at(p, &g, p.horizon);
    let mut c = Certificate {
        subsystem: p.index,
        barrier: Poly::zero(),
        barrier_text: String::new(),
        centring: Vec::new(),
        barrier_centred_text: String::new(),
        barrier_centred: Poly::zero(),
        controller_text: g.controller_text.clone(),
        controller,
        eta: 0.0,
        beta: 1.0,
        alpha: 0.0,
        sum_form: SumForm {
            kappa_bar: 0.0,
            rho_bar: 0.0,
            c_bar: 0.0,
        },
        max_form: MaxForm::PLACEHOLDER,
        gain: 0.0,
        bound,
        solver: SolverEvidence::none(GRID_SOLVER),
        certified_event: crate::exit::event_from(p, CertificateMethod::Grid, &verification),
        verification,
        method: CertificateMethod::Grid,
        cegis: None,
        sdp: None,
        tube: None,
        grid: None,
    };
    g.fill(&mut c);
    c
}

impl GridCertificate {
    /// Writes the table into the in-memory certificate `c` (whose shared part is set), with
    /// the placeholder constants a grid has (no barrier polynomial, no gain).
    pub fn fill(self, c: &mut Certificate) {
        c.grid = Some(self);
        c.barrier_text = "0".into();
        c.eta = 0.0;
        c.beta = 1.0;
        c.alpha = 0.0;
        c.sum_form = SumForm {
            kappa_bar: 0.0,
            rho_bar: 0.0,
            c_bar: 0.0,
        };
        c.max_form = MaxForm::PLACEHOLDER;
        c.gain = 0.0;
        c.solver = SolverEvidence::none(GRID_SOLVER);
    }
}

/// Re-proves a received grid certificate against the receiver's problem: every cell's
/// inequality from the stored table ([`check`]), the shared bound at or above the table's
/// proved value. `Ok`: `c` is replaced by the canonical certificate (recomputed bound,
/// verification and event; the sender's time kept).
pub fn reprove_grid(p: &CsbcProblem, c: &mut Certificate) -> Result<(), String> {
    let Some(g) = c.grid.clone() else {
        return Err("a grid certificate without its table".into());
    };
    if g.controller_text != c.controller_text {
        return Err(format!(
            "certificate.proof.controller_text {:?} is not the certificate's controller {:?}",
            g.controller_text, c.controller_text
        ));
    }
    let proof = check(p, &c.controller, &g).map_err(|e| e.to_string())?;
    let ver = verification(&proof, p.horizon, c.verification.seconds);
    let canon = grid_certificate(p, c.controller.clone(), g, ver);
    if c.bound.value.is_nan() || c.bound.value < canon.bound.value {
        return Err(format!(
            "grid form: stored bound {:e} is below the table's {:e}",
            c.bound.value, canon.bound.value
        ));
    }
    if c.certified_event != canon.certified_event {
        return Err(format!(
            "the certificate claims the event `{}`, but its proof gives `{}`",
            c.certified_event.describe(),
            canon.certified_event.describe()
        ));
    }
    *c = canon;
    Ok(())
}
