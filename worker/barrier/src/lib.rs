//! Barrier-certificate math for one subsystem (the paper's Sections 3 and 6.1): the problem,
//! Definition 3.2's conditions (listed once, [`definition32`]), Lemma 6.1's SOS program, the
//! sum-to-max conversion, Theorem 3.3, synthesis and independent verification, and CEGIS for
//! dynamics that are not polynomial (Section 6.2), and certificate forms beyond the paper's
//! ([`forms`]: the tube). Knows nothing of processes.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod aggregate;
pub mod centring;
pub mod certificate;
pub mod definition32;
pub mod exit;
pub mod forms;
pub mod job;
pub mod kappa_search;
pub mod kushner;
pub mod lemma61;
pub mod problem;
pub mod progress;
pub mod reprove;
pub mod robust;
pub mod sum_to_max;
pub mod synthesis;
pub mod tighten;
pub mod verify;

pub use certificate::{Certificate, CertificateMethod, ConditionCheck, Verification};
pub use exit::CertifiedEvent;
/// CEGIS (Section 6.2), a certificate form: its code lives in [`forms::cegis`].
pub use forms::cegis;
pub use job::{key_of, JobError, SubsystemJob};
pub use kushner::{kushner_bound, KushnerBound, KushnerCase};
pub use problem::{CsbcProblem, Piece, ProblemError};
pub use reprove::{reprove, Rejection};
pub use synthesis::{
    synthesize, SynthesisOutcome, SynthesisReport, SynthesisSettings, WarmStart, WARM_SOLVES,
    WARM_STARTS,
};
