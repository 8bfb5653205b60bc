//! What an exponential certificate is on a boundary ([`ExpCertificate`]): the exponent `q`
//! (the barrier is `B = exp(q)`), `η` (a bound of `B = exp(q)` on `X0`, not of `q`), `κ̄`,
//! `c̄`, and the max form with its gain. `β = 1`, `α = 0` and `ρ̄ = 0` are the form's, not
//! fields.

use crate::certificate::Certificate;
use crate::sum_to_max::{MaxForm, SumForm};
use serde::{Deserialize, Serialize};

/// The solver status an exponential certificate carries in memory.
pub const EXP_SOLVER: &str = "none (closed-form Gaussian MGF, interval proof)";

/// An exponential certificate's own fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpCertificate {
    /// `q(x)` in user units, full precision: the barrier is `B(x) = exp(q(x))`.
    pub exponent: String,
    /// `η ≥ sup_{X0} exp(q)`, proved (a bound of `B`, not of `q`).
    pub eta: f64,
    /// `κ̄` of `E[B(x⁺)] ≤ κ̄ B(x) + c̄`.
    pub kappa_bar: f64,
    /// `c̄` of the same.
    pub c_bar: f64,
    /// The max form used for composition.
    pub max_form: MaxForm,
    /// Max-form gain.
    pub gain: f64,
}

impl ExpCertificate {
    /// The exponential fields of `c`.
    pub fn of(c: &Certificate) -> ExpCertificate {
        ExpCertificate {
            exponent: c.barrier_text.clone(),
            eta: c.eta,
            kappa_bar: c.sum_form.kappa_bar,
            c_bar: c.sum_form.c_bar,
            max_form: c.max_form,
            gain: c.gain,
        }
    }

    /// Writes these fields into the in-memory certificate `c` (the exponent in
    /// `barrier_text`, `β = 1`, `α = 0`, `ρ̄ = 0`).
    pub fn fill(self, c: &mut Certificate) {
        c.barrier_text = self.exponent;
        c.eta = self.eta;
        c.beta = 1.0;
        c.alpha = 0.0;
        c.sum_form = SumForm {
            kappa_bar: self.kappa_bar,
            rho_bar: 0.0,
            c_bar: self.c_bar,
        };
        c.max_form = self.max_form;
        c.gain = self.gain;
        c.solver = crate::certificate::SolverEvidence::none(EXP_SOLVER);
    }
}
