//! What a tube certificate is on a boundary ([`TubeCertificate`]): the invariant box, the
//! radius and the Gaussian tail. No barrier, no `η`, no Gram matrix: the bound and the
//! verification are the shared part's ([`crate::forms::certified::Certified`]).

use super::TubeProof;
use crate::certificate::{Certificate, SolverEvidence};
use crate::sum_to_max::{MaxForm, SumForm};
use serde::{Deserialize, Serialize};

/// The solver status a tube carries in memory (no solver: an interval proof).
pub const TUBE_SOLVER: &str = "none (interval proof of an invariant box)";

/// A tube certificate's own fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeCertificate {
    /// The invariant box `R`: `(state, lo, hi)`.
    pub tube: Vec<(String, f64, f64)>,
    /// `r`: Gaussian noise components within `r` standard deviations of their means.
    pub radius: f64,
    /// `T_d · m`: the Gaussian draws over the horizon.
    pub draws: u64,
    /// An upper bound of `P(|s| > r)` for a standard normal `s`.
    pub tail: f64,
}

impl TubeCertificate {
    /// The tube fields of `c` (`None`: `c` has no tube).
    pub fn of(c: &Certificate) -> Option<TubeCertificate> {
        let t = c.tube.as_ref()?;
        Some(TubeCertificate {
            tube: t.tube.clone(),
            radius: t.radius,
            draws: t.draws,
            tail: t.tail,
        })
    }

    /// Writes the tube into the in-memory certificate `c` (whose shared part is set): the
    /// proof, and the in-memory constants a tube has (no barrier, no gain).
    pub fn fill(self, c: &mut Certificate) {
        c.tube = Some(TubeProof {
            tube: self.tube,
            radius: self.radius,
            draws: self.draws,
            tail: self.tail,
            bound: c.bound.value,
            controller_text: c.controller_text.clone(),
            verification: c.verification.clone(),
        });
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
        c.solver = SolverEvidence::none(TUBE_SOLVER);
    }
}
