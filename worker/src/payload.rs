//! The two opaque payloads of the protocol: a `SubsystemJob` (coordinator → worker) and its
//! `SynthesisReport` (worker → coordinator), both with the protocol's codec (bincode 2).
//!
//! bincode is not self-describing, so the report's outcome (an internally tagged enum in
//! JSON) travels as an externally tagged mirror. After decoding, the job's expression trees and
//! the certificate's polynomials are rebuilt from their text, so both sides see the same values
//! as in-process.

use serde::{Deserialize, Serialize};
use smallgain_barrier::{Certificate, SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_protocol::codec::{decode_payload, encode_payload};
use smallgain_protocol::limits::{MAX_REQUEST_BYTES, MAX_RESPONSE_BYTES};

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
pub fn encode_job(job: &SubsystemJob) -> Result<Vec<u8>, String> {
    encode_payload(job).map_err(|e| format!("job of subsystem {}: {e}", job.subsystem))
}

/// Decodes and restores a job received from the coordinator.
pub fn decode_job(bytes: &[u8]) -> Result<SubsystemJob, String> {
    let mut job: SubsystemJob =
        decode_payload(bytes, MAX_REQUEST_BYTES).map_err(|e| format!("job payload: {e}"))?;
    job.restore().map_err(|e| e.to_string())?;
    Ok(job)
}

/// Encodes a report for the wire.
pub fn encode_report(r: &SynthesisReport) -> Result<Vec<u8>, String> {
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
    .map_err(|e| format!("report of subsystem {}: {e}", r.subsystem))
}

/// Decodes a report for `job` and rebuilds its certificate's polynomials.
pub fn decode_report(bytes: &[u8], job: &SubsystemJob) -> Result<SynthesisReport, String> {
    let w: WireReport =
        decode_payload(bytes, MAX_RESPONSE_BYTES).map_err(|e| format!("result payload: {e}"))?;
    finish(w, job)
}

/// Decodes a cached report (solved for another member of the same content class, perhaps) and
/// labels it with `job`'s subsystem.
pub fn decode_cached_report(bytes: &[u8], job: &SubsystemJob) -> Result<SynthesisReport, String> {
    let mut w: WireReport =
        decode_payload(bytes, MAX_RESPONSE_BYTES).map_err(|e| format!("cached result: {e}"))?;
    w.subsystem = job.subsystem;
    match &mut w.outcome {
        WireOutcome::Verified(c) | WireOutcome::Unverified(c, _) => c.subsystem = job.subsystem,
        WireOutcome::NoCertificate(_) => {}
    }
    finish(w, job)
}

fn finish(w: WireReport, job: &SubsystemJob) -> Result<SynthesisReport, String> {
    if w.subsystem != job.subsystem {
        return Err(format!(
            "result payload is for subsystem {}, the job was subsystem {}",
            w.subsystem, job.subsystem
        ));
    }
    let states = &job.case.subsystem.states;
    let outcome = match w.outcome {
        WireOutcome::Verified(mut c) => {
            c.restore(states).map_err(|e| e.to_string())?;
            SynthesisOutcome::Verified { certificate: c }
        }
        WireOutcome::Unverified(mut c, reason) => {
            c.restore(states).map_err(|e| e.to_string())?;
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
        assert!(decode_report(&encode_report(&report).expect("encodes"), &other).is_err());
    }
}
