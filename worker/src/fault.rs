//! Fault injection for the supervision tests, read by the worker process from its environment.
//! Each names the subsystem index of the job that misbehaves (the class representative):
//!
//! - `SMALLGAIN_FAULT_CRASH_SUBSYSTEM=i`: the worker aborts (SIGABRT) when it receives that job;
//! - `SMALLGAIN_FAULT_HANG_SUBSYSTEM=i`: the worker sleeps forever on that job;
//! - `SMALLGAIN_FAULT_GARBAGE_SUBSYSTEM=i`: the worker answers bytes that are no message;
//! - `SMALLGAIN_FAULT_FORGE_SUBSYSTEM=i`: the worker solves that job with other dynamics (every
//!   noise variable fixed to 0) and returns that certificate under the real job's key;
//! - `SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM=i`: the worker solves that job honestly, then lowers
//!   the claimed bound, max-form constants and gain a thousandfold;
//! - `SMALLGAIN_FAULT_DECLINE_SUBSYSTEM=i`: the worker answers "no certificate" for that job
//!   without solving it;
//! - `SMALLGAIN_FAULT_DELAY_MS=n`: the worker sleeps `n` ms before every job (so a test can
//!   kill a worker while jobs are in flight).
//!
//! None is set in normal operation; a value that is not a number is ignored.

use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};

/// What the environment asks the worker to do wrong.
#[derive(Clone, Copy, Debug, Default)]
pub struct Faults {
    /// Abort on this subsystem.
    pub crash: Option<usize>,
    /// Hang on this subsystem.
    pub hang: Option<usize>,
    /// Answer garbage for this subsystem.
    pub garbage: Option<usize>,
    /// Solve this subsystem's job with noise-free dynamics.
    pub forge: Option<usize>,
    /// Lower this subsystem's claimed bound and derived constants.
    pub forge_bound: Option<usize>,
    /// Answer "no certificate" for this subsystem without solving.
    pub decline: Option<usize>,
    /// Delay before every job, milliseconds.
    pub delay_ms: u64,
}

fn var(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

impl Faults {
    /// Reads the `SMALLGAIN_FAULT_*` variables.
    pub fn from_env() -> Faults {
        Faults {
            crash: var("SMALLGAIN_FAULT_CRASH_SUBSYSTEM").map(|v| v as usize),
            hang: var("SMALLGAIN_FAULT_HANG_SUBSYSTEM").map(|v| v as usize),
            garbage: var("SMALLGAIN_FAULT_GARBAGE_SUBSYSTEM").map(|v| v as usize),
            forge: var("SMALLGAIN_FAULT_FORGE_SUBSYSTEM").map(|v| v as usize),
            forge_bound: var("SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM").map(|v| v as usize),
            decline: var("SMALLGAIN_FAULT_DECLINE_SUBSYSTEM").map(|v| v as usize),
            delay_ms: var("SMALLGAIN_FAULT_DELAY_MS").unwrap_or(0),
        }
    }
}

/// The job with different dynamics: every noise variable becomes a parameter fixed to 0.
pub fn forge_job(job: &SubsystemJob) -> SubsystemJob {
    let mut forged = job.clone();
    let t = &mut forged.case.subsystem;
    for (name, _) in t.noise.drain(..) {
        t.parameters.insert(name, 0.0);
    }
    forged
}

/// Lowers what `report` claims (if it has a verified certificate): the bound, the max form's
/// `ρ` and `c`, and the gain, each a thousandfold.
pub fn forge_bound(report: &mut SynthesisReport) {
    if let SynthesisOutcome::Verified { certificate } = &mut report.outcome {
        certificate.bound.value *= 1e-3;
        certificate.max_form.rho *= 1e-3;
        certificate.max_form.c *= 1e-3;
        certificate.gain *= 1e-3;
    }
}

/// The answer of a worker that declines a job: no certificate, without solving it.
pub fn decline(subsystem: usize) -> SynthesisReport {
    SynthesisReport {
        subsystem,
        outcome: SynthesisOutcome::NoCertificate {
            reason: "declined (SMALLGAIN_FAULT_DECLINE_SUBSYSTEM)".into(),
        },
        solves: 0,
        synthesis_seconds: 0.0,
        verification_seconds: 0.0,
    }
}
