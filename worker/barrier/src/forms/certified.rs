//! A certificate as it crosses a boundary (`report.json`, the worker wire, a cache entry): the
//! part every form shares ([`Certified`]: subsystem, controller, proved bound, verification,
//! certified event) beside exactly one form's own fields ([`FormCertificate`], one type per
//! form, each in its folder: `forms/sos/`, `forms/cegis/`, `forms/tube/`, `forms/exp/`).
//! There are no placeholders: a tube has no barrier, `η` or Gram fields, an exponential
//! certificate carries its exponent `q` as `exponent` (its barrier is `B = exp(q)`), and a
//! field of another form is an error by construction (`deny_unknown_fields` per form).
//!
//! **Two encodings.** `report.json` is JSON: the form is an internally tagged enum
//! (`"proof": {"form": "tube", …}`, `#[serde(tag = "form")]`). The worker wire and the cache
//! entries are bincode 2, which is not self-describing and cannot decode an internally tagged
//! enum (it needs `deserialize_any`); they carry [`WireCertified`], the same structs under an
//! externally tagged enum ([`WireForm`], a variant index then the struct). Both convert to and
//! from [`Certified`] without loss.
//!
//! In memory a certificate is still the [`Certificate`] every reader takes (its form in
//! [`Certificate::method`]); [`Certified::of`] and [`Certified::into_certificate`] are the only
//! way between the two, and `Certificate`'s serde goes through them.

use super::cegis::certificate::CegisCertificate;
use super::exp::certificate::ExpCertificate;
use super::grid::GridCertificate;
use super::sos::SosCertificate;
use super::tube::certificate::TubeCertificate;
use crate::certificate::{Certificate, CertificateMethod, Verification};
use crate::exit::CertifiedEvent;
use crate::kushner::KushnerBound;
use serde::{Deserialize, Serialize};
use smallgain_poly::Poly;

/// The part of a certificate every form has.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Certified {
    /// Subsystem index.
    pub subsystem: usize,
    /// The controller, one text per input (full precision; parses back exactly).
    pub controller_text: Vec<String>,
    /// The proved bound of the subsystem (Theorem 3.3, or the tube's tail bound).
    pub bound: KushnerBound,
    /// The independent verification of the form's conditions.
    pub verification: Verification,
    /// The event the bound covers at leaving `X` ([`crate::exit`]).
    pub certified_event: CertifiedEvent,
    /// The form and its own fields.
    pub proof: FormCertificate,
}

/// One form's own fields (JSON: tagged by `form`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "form", rename_all = "lowercase")]
pub enum FormCertificate {
    /// The paper's Lemma 6.1 polynomial barrier.
    Sos(SosCertificate),
    /// A polynomial barrier found by CEGIS (Section 6.2).
    Cegis(CegisCertificate),
    /// An invariant box and the Gaussian tail.
    Tube(TubeCertificate),
    /// The exponential barrier `B = exp(q)`.
    Exp(ExpCertificate),
    /// The grid form: the table `log10 B_k(cell)` of a time-varying piecewise-constant barrier.
    Grid(GridCertificate),
}

/// The form of a certificate on the bincode wire (externally tagged: bincode-safe).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WireForm {
    /// [`FormCertificate::Sos`].
    Sos(SosCertificate),
    /// [`FormCertificate::Cegis`].
    Cegis(CegisCertificate),
    /// [`FormCertificate::Tube`].
    Tube(TubeCertificate),
    /// [`FormCertificate::Exp`].
    Exp(ExpCertificate),
    /// [`FormCertificate::Grid`].
    Grid(GridCertificate),
}

/// [`Certified`] on the bincode wire.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WireCertified {
    /// [`Certified::subsystem`].
    pub subsystem: usize,
    /// [`Certified::controller_text`].
    pub controller_text: Vec<String>,
    /// [`Certified::bound`].
    pub bound: KushnerBound,
    /// [`Certified::verification`].
    pub verification: Verification,
    /// [`Certified::certified_event`].
    pub certified_event: CertifiedEvent,
    /// [`Certified::proof`].
    pub proof: WireForm,
}

/// An in-memory certificate that lacks its form's own data (a tube without its tube, a CEGIS
/// certificate without its evidence): it cannot be written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("certificate of subsystem {subsystem}: a `{method}` certificate without its {what}")]
pub struct Incomplete {
    /// Subsystem index.
    pub subsystem: usize,
    /// Its form.
    pub method: CertificateMethod,
    /// What is missing.
    pub what: &'static str,
}

impl FormCertificate {
    /// The form's name (`sos`, `cegis`, `tube`, `exp`, `grid`).
    pub fn method(&self) -> CertificateMethod {
        match self {
            FormCertificate::Sos(_) => CertificateMethod::Sos,
            FormCertificate::Cegis(_) => CertificateMethod::Cegis,
            FormCertificate::Tube(_) => CertificateMethod::Tube,
            FormCertificate::Exp(_) => CertificateMethod::Exp,
            FormCertificate::Grid(_) => CertificateMethod::Grid,
        }
    }
}

impl Certified {
    /// The boundary form of `c`: the shared part and `c`'s own form's fields, nothing else.
    pub fn of(c: &Certificate) -> Result<Certified, Incomplete> {
        let incomplete = |what| Incomplete {
            subsystem: c.subsystem,
            method: c.method,
            what,
        };
        let proof = match c.method {
            CertificateMethod::Sos => FormCertificate::Sos(SosCertificate::of(c)),
            CertificateMethod::Cegis => FormCertificate::Cegis(
                CegisCertificate::of(c).ok_or_else(|| incomplete("CEGIS evidence"))?,
            ),
            CertificateMethod::Tube => {
                FormCertificate::Tube(TubeCertificate::of(c).ok_or_else(|| incomplete("tube"))?)
            }
            CertificateMethod::Exp => FormCertificate::Exp(ExpCertificate::of(c)),
            CertificateMethod::Grid => {
                FormCertificate::Grid(c.grid.clone().ok_or_else(|| incomplete("table"))?)
            }
        };
        Ok(Certified {
            subsystem: c.subsystem,
            controller_text: c.controller_text.clone(),
            bound: c.bound,
            verification: c.verification.clone(),
            certified_event: c.certified_event,
            proof,
        })
    }

    /// The in-memory certificate (polynomials still to be parsed: [`Certificate::restore`]).
    pub fn into_certificate(self) -> Certificate {
        let mut c = Certificate {
            subsystem: self.subsystem,
            barrier: Poly::zero(),
            barrier_text: String::new(),
            centring: Vec::new(),
            barrier_centred_text: String::new(),
            barrier_centred: Poly::zero(),
            controller: Vec::new(),
            controller_text: self.controller_text,
            eta: 0.0,
            beta: 1.0,
            alpha: 0.0,
            sum_form: crate::sum_to_max::SumForm {
                kappa_bar: 0.0,
                rho_bar: 0.0,
                c_bar: 0.0,
            },
            max_form: crate::sum_to_max::MaxForm::PLACEHOLDER,
            gain: 0.0,
            bound: self.bound,
            solver: crate::certificate::SolverEvidence {
                status: String::new(),
                min_gram_eigenvalue: 0.0,
                max_projected_residual: 0.0,
            },
            verification: self.verification,
            method: self.proof.method(),
            sdp: None,
            cegis: None,
            tube: None,
            grid: None,
            certified_event: self.certified_event,
        };
        match self.proof {
            FormCertificate::Sos(f) => f.fill(&mut c),
            FormCertificate::Cegis(f) => f.fill(&mut c),
            FormCertificate::Tube(f) => f.fill(&mut c),
            FormCertificate::Exp(f) => f.fill(&mut c),
            FormCertificate::Grid(f) => f.fill(&mut c),
        }
        c
    }
}

impl From<Certified> for WireCertified {
    fn from(c: Certified) -> WireCertified {
        WireCertified {
            subsystem: c.subsystem,
            controller_text: c.controller_text,
            bound: c.bound,
            verification: c.verification,
            certified_event: c.certified_event,
            proof: match c.proof {
                FormCertificate::Sos(f) => WireForm::Sos(f),
                FormCertificate::Cegis(f) => WireForm::Cegis(f),
                FormCertificate::Tube(f) => WireForm::Tube(f),
                FormCertificate::Exp(f) => WireForm::Exp(f),
                FormCertificate::Grid(f) => WireForm::Grid(f),
            },
        }
    }
}

impl From<WireCertified> for Certified {
    fn from(c: WireCertified) -> Certified {
        Certified {
            subsystem: c.subsystem,
            controller_text: c.controller_text,
            bound: c.bound,
            verification: c.verification,
            certified_event: c.certified_event,
            proof: match c.proof {
                WireForm::Sos(f) => FormCertificate::Sos(f),
                WireForm::Cegis(f) => FormCertificate::Cegis(f),
                WireForm::Tube(f) => FormCertificate::Tube(f),
                WireForm::Exp(f) => FormCertificate::Exp(f),
                WireForm::Grid(f) => FormCertificate::Grid(f),
            },
        }
    }
}

impl Serialize for Certificate {
    /// As [`Certified`] (the shared part and the form's own fields).
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Certified::of(self)
            .map_err(serde::ser::Error::custom)?
            .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Certificate {
    /// From [`Certified`]: every field of the form required, any other field an error.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Certificate, D::Error> {
        Certified::deserialize(d).map(Certified::into_certificate)
    }
}
