//! The fields each certificate form carries, and nothing else: one rule for every certificate
//! that crosses a boundary (a report read by `verify`, `simulate` or `export`; a result
//! re-proved by `run`, [`crate::reprove`]). A [`Certificate`] has the union of every form's
//! fields; a form's proof reads only its own, so a field of another form (a `tube` object on an
//! `sos` certificate, SOS constants on a tube) would be carried along unproved and shown as if
//! it were part of the proof. [`foreign_field`] names the first such field by its JSON path
//! inside the certificate. (One type per form is the structural fix; until then this rule.)
//!
//! | form    | may carry                                   | fixed (the form's placeholders)     |
//! |---------|---------------------------------------------|-------------------------------------|
//! | `sos`   | everything but `cegis` and `tube`           | —                                   |
//! | `cegis` | everything but `sdp`, `tube`, a centring    | —                                   |
//! | `tube`  | `tube`, `controller_text`, the proof        | `barrier_text = "0"`, no centring, `eta = alpha = gain = 0`, `beta = 1`, `sum_form = 0`, `max_form` placeholder, [`fixed_solver`] |
//! | `exp`   | everything but `cegis`, `sdp`, `tube`, a centring | `beta = 1`, `alpha = 0`, `sum_form.rho_bar = 0`, [`fixed_solver`] |

use crate::certificate::{Certificate, CertificateMethod, SolverEvidence};
use crate::sum_to_max::MaxForm;

/// A field a certificate carries that its form does not have (or a fixed field of the form
/// with another value).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{path}`: {why} (a `{method}` certificate carries only the fields of its form)")]
pub struct ForeignField {
    /// The JSON path inside the certificate (`tube`, `solver.status`, `sum_form.kappa_bar`).
    pub path: &'static str,
    /// The certificate's form.
    pub method: CertificateMethod,
    /// What is wrong there.
    pub why: &'static str,
}

/// The solver status of a tube certificate (no solver: an interval proof).
pub const TUBE_SOLVER: &str = "none (interval proof of an invariant box)";
/// The solver status of an exponential certificate.
pub const EXP_SOLVER: &str = "none (closed-form Gaussian MGF, interval proof)";

/// The solver evidence of a form without a solver: `status`, no Gram matrix, no residual.
pub fn no_solver(status: &str) -> SolverEvidence {
    SolverEvidence {
        status: status.into(),
        min_gram_eigenvalue: 0.0,
        max_projected_residual: 0.0,
    }
}

/// The solver evidence a form without a solver always carries (`None`: an SOS or CEGIS
/// certificate, whose evidence is the solver's).
pub fn fixed_solver(method: CertificateMethod) -> Option<SolverEvidence> {
    match method {
        CertificateMethod::Tube => Some(no_solver(TUBE_SOLVER)),
        CertificateMethod::Exp => Some(no_solver(EXP_SOLVER)),
        CertificateMethod::Sos | CertificateMethod::Cegis => None,
    }
}

/// The first field of `c` that is not a field of its form (or a fixed field with another
/// value), by its JSON path inside the certificate; `None`: `c` carries exactly its form's
/// fields.
pub fn foreign_field(c: &Certificate) -> Option<ForeignField> {
    let m = c.method;
    let absent = |path: &'static str, present: bool| {
        present.then_some(ForeignField {
            path,
            method: m,
            why: "not a field of this form",
        })
    };
    let fixed = |path: &'static str, same: bool| {
        (!same).then_some(ForeignField {
            path,
            method: m,
            why: "not the form's fixed value",
        })
    };
    let (cegis, sdp, tube, centring) = match m {
        CertificateMethod::Sos => (false, true, false, true),
        CertificateMethod::Cegis => (true, false, false, false),
        CertificateMethod::Tube | CertificateMethod::Exp => {
            (false, false, m == CertificateMethod::Tube, false)
        }
    };
    let s = &c.sum_form;
    absent("cegis", !cegis && c.cegis.is_some())
        .or_else(|| absent("sdp", !sdp && c.sdp.is_some()))
        .or_else(|| absent("tube", !tube && c.tube.is_some()))
        .or_else(|| absent("centring", !centring && !c.centring.is_empty()))
        .or_else(|| {
            absent(
                "barrier_centred_text",
                !centring && !c.barrier_centred_text.is_empty(),
            )
        })
        .or_else(|| match fixed_solver(m) {
            Some(e) => fixed("solver", c.solver == e),
            None => None,
        })
        .or_else(|| match m {
            CertificateMethod::Tube => fixed("barrier_text", c.barrier_text == "0")
                .or_else(|| fixed("eta", c.eta == 0.0))
                .or_else(|| fixed("beta", c.beta == 1.0))
                .or_else(|| fixed("alpha", c.alpha == 0.0))
                .or_else(|| fixed("sum_form.kappa_bar", s.kappa_bar == 0.0))
                .or_else(|| fixed("sum_form.rho_bar", s.rho_bar == 0.0))
                .or_else(|| fixed("sum_form.c_bar", s.c_bar == 0.0))
                .or_else(|| fixed("max_form", c.max_form == MaxForm::PLACEHOLDER))
                .or_else(|| fixed("gain", c.gain == 0.0)),
            CertificateMethod::Exp => fixed("beta", c.beta == 1.0)
                .or_else(|| fixed("alpha", c.alpha == 0.0))
                .or_else(|| fixed("sum_form.rho_bar", s.rho_bar == 0.0)),
            CertificateMethod::Sos | CertificateMethod::Cegis => None,
        })
}
