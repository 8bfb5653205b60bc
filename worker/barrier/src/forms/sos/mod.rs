//! The paper's form: the Lemma 6.1 polynomial barrier (its program in [`crate::lemma61`], the
//! search in [`crate::synthesis`], verification in [`crate::verify`]). This folder holds what
//! the form is on a boundary ([`SosCertificate`]).

use crate::centring::CentredAxis;
use crate::certificate::{Certificate, SdpConstants, SolverEvidence};
use crate::sum_to_max::{MaxForm, SumForm};
use serde::{Deserialize, Serialize};

/// An SOS certificate's own fields (Definition 3.2's constants of a polynomial barrier).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SosCertificate {
    /// `B(x)` in user units (with a centring: the rounded expansion, for reading only).
    pub barrier_text: String,
    /// `x_k = c_k + h_k z_k` per state; empty: `B` is given in user units only.
    pub centring: Vec<CentredAxis>,
    /// `B` in the centred coordinates (what is proved); empty without a centring.
    pub barrier_centred_text: String,
    /// `η` (sos2), proved.
    pub eta: f64,
    /// `β` (sos3).
    pub beta: f64,
    /// `α` (sos1).
    pub alpha: f64,
    /// The additive decrease condition proved by sos4.
    pub sum_form: SumForm,
    /// The max form used for composition.
    pub max_form: MaxForm,
    /// Max-form gain `ρ/α`.
    pub gain: f64,
    /// The SDP post-check (evidence, not the proof).
    pub solver: SolverEvidence,
    /// The SOS program's own constants (`null`: not recorded).
    pub sdp: Option<SdpConstants>,
}

impl SosCertificate {
    /// The SOS fields of `c`.
    pub fn of(c: &Certificate) -> SosCertificate {
        SosCertificate {
            barrier_text: c.barrier_text.clone(),
            centring: c.centring.clone(),
            barrier_centred_text: c.barrier_centred_text.clone(),
            eta: c.eta,
            beta: c.beta,
            alpha: c.alpha,
            sum_form: c.sum_form,
            max_form: c.max_form,
            gain: c.gain,
            solver: c.solver.clone(),
            sdp: c.sdp,
        }
    }

    /// Writes these fields into the in-memory certificate `c`.
    pub fn fill(self, c: &mut Certificate) {
        c.barrier_text = self.barrier_text;
        c.centring = self.centring;
        c.barrier_centred_text = self.barrier_centred_text;
        c.eta = self.eta;
        c.beta = self.beta;
        c.alpha = self.alpha;
        c.sum_form = self.sum_form;
        c.max_form = self.max_form;
        c.gain = self.gain;
        c.solver = self.solver;
        c.sdp = self.sdp;
    }
}
