//! What a CEGIS certificate is on a boundary ([`CegisCertificate`]): a polynomial barrier in
//! user units with its constants and the CEGIS evidence; no centring, no SDP constants.

use crate::certificate::{CegisEvidence, Certificate, SolverEvidence};
use crate::sum_to_max::{MaxForm, SumForm};
use serde::{Deserialize, Serialize};

/// A CEGIS certificate's own fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CegisCertificate {
    /// `B(x)` in user units, full precision.
    pub barrier_text: String,
    /// `η`, proved.
    pub eta: f64,
    /// `β`.
    pub beta: f64,
    /// `α`.
    pub alpha: f64,
    /// The additive decrease condition.
    pub sum_form: SumForm,
    /// The max form used for composition.
    pub max_form: MaxForm,
    /// Max-form gain `ρ/α`.
    pub gain: f64,
    /// The learner's LP evidence.
    pub solver: SolverEvidence,
    /// What CEGIS did.
    pub cegis: CegisEvidence,
}

impl CegisCertificate {
    /// The CEGIS fields of `c` (`None`: `c` has no CEGIS evidence).
    pub fn of(c: &Certificate) -> Option<CegisCertificate> {
        Some(CegisCertificate {
            barrier_text: c.barrier_text.clone(),
            eta: c.eta,
            beta: c.beta,
            alpha: c.alpha,
            sum_form: c.sum_form,
            max_form: c.max_form,
            gain: c.gain,
            solver: c.solver.clone(),
            cegis: c.cegis.clone()?,
        })
    }

    /// Writes these fields into the in-memory certificate `c`.
    pub fn fill(self, c: &mut Certificate) {
        c.barrier_text = self.barrier_text;
        c.eta = self.eta;
        c.beta = self.beta;
        c.alpha = self.alpha;
        c.sum_form = self.sum_form;
        c.max_form = self.max_form;
        c.gain = self.gain;
        c.solver = self.solver;
        c.cegis = Some(self.cegis);
    }
}
