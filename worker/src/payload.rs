//! The two opaque payloads of the protocol: a `SubsystemJob` (coordinator → worker) and its
//! `SynthesisReport` (worker → coordinator), both with the protocol's codec (bincode 2).
//!
//! bincode is not self-describing, so the report's outcome (an internally tagged enum in
//! JSON) travels as an externally tagged mirror. After decoding, the job's expression trees and
//! the certificate's polynomials are rebuilt from their text, so both sides see the same values
//! as in-process.

use serde::{Deserialize, Serialize};
use smallgain_barrier::certificate::RestoreError;
use smallgain_barrier::{Certificate, JobError, SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_protocol::codec::{decode_payload, encode_payload, CodecError};
use smallgain_protocol::limits::{MAX_REQUEST_BYTES, MAX_RESPONSE_BYTES};

/// Why a payload could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum PayloadError {
    /// A job the codec cannot carry.
    #[error("job of subsystem {subsystem}: {source}")]
    EncodeJob {
        /// The job's subsystem.
        subsystem: usize,
        /// The codec's reason.
        source: CodecError,
    },
    /// A job payload that does not decode.
    #[error("job payload: {0}")]
    DecodeJob(#[source] CodecError),
    /// A decoded job whose expressions do not parse back.
    #[error(transparent)]
    RestoreJob(#[from] JobError),
    /// A report the codec cannot carry.
    #[error("report of subsystem {subsystem}: {source}")]
    EncodeReport {
        /// The report's subsystem.
        subsystem: usize,
        /// The codec's reason.
        source: CodecError,
    },
    /// A result payload that does not decode.
    #[error("result payload: {0}")]
    DecodeReport(#[source] CodecError),
    /// A cache entry that does not decode.
    #[error("cached result: {0}")]
    DecodeCached(#[source] CodecError),
    /// A result for another subsystem than the job's.
    #[error("result payload is for subsystem {found}, the job was subsystem {expected}")]
    WrongSubsystem {
        /// The subsystem the result names.
        found: usize,
        /// The job's subsystem.
        expected: usize,
    },
    /// A decoded certificate whose polynomials do not parse back.
    #[error(transparent)]
    RestoreCertificate(#[from] RestoreError),
}

/// The outcome as it travels.
#[derive(Serialize, Deserialize)]
enum WireOutcome {
    Verified(Box<Certificate>),
    Unverified(Box<Certificate>, String),
    NoCertificate(String),
}

/// The report as it travels.
#[derive(Serialize, Deserialize)]
struct WireReport {
    subsystem: usize,
    outcome: WireOutcome,
    solves: usize,
    synthesis_seconds: f64,
    verification_seconds: f64,
}

/// Encodes a job for the wire.
pub fn encode_job(job: &SubsystemJob) -> Result<Vec<u8>, PayloadError> {
    encode_payload(job).map_err(|source| PayloadError::EncodeJob {
        subsystem: job.subsystem,
        source,
    })
}

/// Decodes and restores a job received from the coordinator.
pub fn decode_job(bytes: &[u8]) -> Result<SubsystemJob, PayloadError> {
    let mut job: SubsystemJob =
        decode_payload(bytes, MAX_REQUEST_BYTES).map_err(PayloadError::DecodeJob)?;
    job.restore()?;
    Ok(job)
}

/// Encodes a report for the wire.
pub fn encode_report(r: &SynthesisReport) -> Result<Vec<u8>, PayloadError> {
    let outcome = match &r.outcome {
        SynthesisOutcome::Verified { certificate } => WireOutcome::Verified(certificate.clone()),
        SynthesisOutcome::Unverified {
            certificate,
            reason,
        } => WireOutcome::Unverified(certificate.clone(), reason.clone()),
        SynthesisOutcome::NoCertificate { reason } => WireOutcome::NoCertificate(reason.clone()),
    };
    encode_payload(&WireReport {
        subsystem: r.subsystem,
        outcome,
        solves: r.solves,
        synthesis_seconds: r.synthesis_seconds,
        verification_seconds: r.verification_seconds,
    })
    .map_err(|source| PayloadError::EncodeReport {
        subsystem: r.subsystem,
        source,
    })
}

/// Decodes a report for `job` and rebuilds its certificate's polynomials.
pub fn decode_report(bytes: &[u8], job: &SubsystemJob) -> Result<SynthesisReport, PayloadError> {
    let w: WireReport =
        decode_payload(bytes, MAX_RESPONSE_BYTES).map_err(PayloadError::DecodeReport)?;
    finish(w, job)
}

/// Decodes a cached report (solved for another member of the same content class, perhaps) and
/// labels it with `job`'s subsystem.
pub fn decode_cached_report(
    bytes: &[u8],
    job: &SubsystemJob,
) -> Result<SynthesisReport, PayloadError> {
    let mut w: WireReport =
        decode_payload(bytes, MAX_RESPONSE_BYTES).map_err(PayloadError::DecodeCached)?;
    w.subsystem = job.subsystem;
    match &mut w.outcome {
        WireOutcome::Verified(c) | WireOutcome::Unverified(c, _) => c.subsystem = job.subsystem,
        WireOutcome::NoCertificate(_) => {}
    }
    finish(w, job)
}

fn finish(w: WireReport, job: &SubsystemJob) -> Result<SynthesisReport, PayloadError> {
    if w.subsystem != job.subsystem {
        return Err(PayloadError::WrongSubsystem {
            found: w.subsystem,
            expected: job.subsystem,
        });
    }
    let states = &job.case.subsystem.states;
    let outcome = match w.outcome {
        WireOutcome::Verified(mut c) => {
            c.restore(states)?;
            SynthesisOutcome::Verified { certificate: c }
        }
        WireOutcome::Unverified(mut c, reason) => {
            c.restore(states)?;
            SynthesisOutcome::Unverified {
                certificate: c,
                reason,
            }
        }
        WireOutcome::NoCertificate(reason) => SynthesisOutcome::NoCertificate { reason },
    };
    Ok(SynthesisReport {
        subsystem: w.subsystem,
        outcome,
        solves: w.solves,
        synthesis_seconds: w.synthesis_seconds,
        verification_seconds: w.verification_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_barrier::SynthesisSettings;
    use smallgain_model::case_file;

    #[test]
    fn a_solved_job_crosses_the_wire_unchanged() {
        let text = include_str!("../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let st = SynthesisSettings {
            method: smallgain_model::ControllerMethod::Fixed,
            ..SynthesisSettings::default()
        };
        let job = SubsystemJob::from_case(&case, 3, &st);
        let back = decode_job(&encode_job(&job).expect("encodes")).expect("decodes");
        assert_eq!(back, job);
        let report = job.solve().expect("solves");
        let wire = decode_report(&encode_report(&report).expect("encodes"), &job).expect("decodes");
        assert_eq!(
            serde_json::to_value(&wire).expect("json"),
            serde_json::to_value(&report).expect("json")
        );
        let (a, b) = (wire.outcome.certificate(), report.outcome.certificate());
        let (a, b) = (a.expect("verified"), b.expect("verified"));
        assert_eq!(a.barrier, b.barrier);
        assert_eq!(a.controller, b.controller);
        let other = SubsystemJob::from_case(&case, 4, &st);
        assert!(matches!(
            decode_report(&encode_report(&report).expect("encodes"), &other),
            Err(PayloadError::WrongSubsystem {
                found: 3,
                expected: 4
            })
        ));
    }
}
