//! The two opaque payloads of the protocol: a `SubsystemJob` (coordinator → worker) and its
//! `SynthesisReport` (worker → coordinator), both with the protocol's codec (bincode 2).
//!
//! bincode is not self-describing, so the report's outcome (an internally tagged enum in
//! JSON) travels as an externally tagged mirror, and so does the certificate's form
//! ([`WireCertified`]: the JSON form of a certificate is tagged by `form`, which bincode cannot
//! decode; the mirror has the same per-form types under an externally tagged enum). After decoding, the job's expression trees and
//! the certificate's polynomials are rebuilt from their text, so both sides see the same values
//! as in-process.
//!
//! A cache entry ([`encode_cached_report`]) is the report with its key material: the
//! canonical bytes of the job it answers, compared with the reader's own job on read.

use serde::{Deserialize, Serialize};
use smallgain_barrier::certificate::RestoreError;
use smallgain_barrier::forms::certified::{Certified, Incomplete, WireCertified};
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
    /// A cache entry of another format version.
    #[error("cached result: entry format {found}, this binary reads format {CACHE_FORMAT}")]
    CacheFormat {
        /// The entry's format.
        found: u32,
    },
    /// A cache entry whose key material is not the job's.
    #[error("cached result: the entry's key material is not this job's (entry key {found}, job key {expected})")]
    CacheKeyMaterial {
        /// The key of the entry's stored job bytes.
        found: String,
        /// The job's key.
        expected: String,
    },
    /// A result whose echoed job key is not the key of the job it was sent for.
    #[error("result is for job key {found}, the job's key is {expected}")]
    KeyMismatch {
        /// The key the worker echoed.
        found: String,
        /// The coordinator's key of its own job.
        expected: String,
    },
    /// A result for another subsystem than the job's.
    #[error("result payload is for subsystem {found}, the job was subsystem {expected}")]
    WrongSubsystem {
        /// The subsystem the result names.
        found: usize,
        /// The job's subsystem.
        expected: usize,
    },
    /// A certificate that lacks its form's own data (cannot be encoded).
    #[error(transparent)]
    Incomplete(#[from] Incomplete),
    /// A decoded certificate whose polynomials do not parse back.
    #[error(transparent)]
    RestoreCertificate(#[from] RestoreError),
}

/// The outcome as it travels.
#[derive(Serialize, Deserialize)]
enum WireOutcome {
    Verified(Box<WireCertified>),
    Unverified(Box<WireCertified>, String),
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

/// Format of a cache entry ([`CachedReport`]); bumped whenever it changes shape.
pub const CACHE_FORMAT: u32 = 3;

/// A cache entry: the format, the key material (the job's canonical bytes and their key) and
/// the report.
#[derive(Serialize, Deserialize)]
struct CachedReport {
    format: u32,
    key: String,
    job: Vec<u8>,
    report: WireReport,
}

/// Refuses a result whose echoed job key `found` is not the coordinator's key `expected`.
pub fn check_key(found: &str, expected: &str) -> Result<(), PayloadError> {
    if found == expected {
        Ok(())
    } else {
        Err(PayloadError::KeyMismatch {
            found: found.to_string(),
            expected: expected.to_string(),
        })
    }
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

/// The report as it travels.
fn wire(r: &SynthesisReport) -> Result<WireReport, Incomplete> {
    let on_wire = |c: &Certificate| Certified::of(c).map(|c| Box::new(WireCertified::from(c)));
    let outcome = match &r.outcome {
        SynthesisOutcome::Verified { certificate } => WireOutcome::Verified(on_wire(certificate)?),
        SynthesisOutcome::Unverified {
            certificate,
            reason,
        } => WireOutcome::Unverified(on_wire(certificate)?, reason.clone()),
        SynthesisOutcome::NoCertificate { reason } => WireOutcome::NoCertificate(reason.clone()),
    };
    Ok(WireReport {
        subsystem: r.subsystem,
        outcome,
        solves: r.solves,
        synthesis_seconds: r.synthesis_seconds,
        verification_seconds: r.verification_seconds,
    })
}

/// Encodes a report for the wire.
pub fn encode_report(r: &SynthesisReport) -> Result<Vec<u8>, PayloadError> {
    encode_payload(&wire(r)?).map_err(|source| PayloadError::EncodeReport {
        subsystem: r.subsystem,
        source,
    })
}

/// Encodes `r` as the cache entry of `job` (with the job's canonical bytes as key material).
pub fn encode_cached_report(
    job: &SubsystemJob,
    r: &SynthesisReport,
) -> Result<Vec<u8>, PayloadError> {
    let job_bytes = job.canonical_bytes();
    encode_payload(&CachedReport {
        format: CACHE_FORMAT,
        key: smallgain_barrier::key_of(&job_bytes),
        job: job_bytes,
        report: wire(r)?,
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

/// Decodes a cache entry for `job`: its format and key material must be `job`'s (the stored
/// canonical bytes equal to `job`'s, and their key); the report (solved for another member of
/// the same content class, perhaps) is labelled with `job`'s subsystem. The caller still has to
/// re-prove it: the entry's report is as untrusted as a worker's.
pub fn decode_cached_report(
    bytes: &[u8],
    job: &SubsystemJob,
) -> Result<SynthesisReport, PayloadError> {
    let e: CachedReport =
        decode_payload(bytes, MAX_RESPONSE_BYTES).map_err(PayloadError::DecodeCached)?;
    if e.format != CACHE_FORMAT {
        return Err(PayloadError::CacheFormat { found: e.format });
    }
    let expected = job.content_key();
    if e.job != job.canonical_bytes() || e.key != expected {
        return Err(PayloadError::CacheKeyMaterial {
            found: smallgain_barrier::key_of(&e.job),
            expected,
        });
    }
    let mut w = e.report;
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
    let in_memory = |c: Box<WireCertified>| -> Result<Box<Certificate>, RestoreError> {
        let mut c = Certified::from(*c).into_certificate();
        c.restore(states)?;
        Ok(Box::new(c))
    };
    let outcome = match w.outcome {
        WireOutcome::Verified(c) => SynthesisOutcome::Verified {
            certificate: in_memory(c)?,
        },
        WireOutcome::Unverified(c, reason) => SynthesisOutcome::Unverified {
            certificate: in_memory(c)?,
            reason,
        },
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

    #[test]
    fn keys_and_cache_key_material_are_checked() {
        let text = include_str!("../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let st = SynthesisSettings::default();
        let job = SubsystemJob::from_case(&case, 3, &st);
        let other = SubsystemJob::from_case(&case, 4, &st);
        let (k, k2) = (job.content_key(), other.content_key());
        assert!(check_key(&k, &k).is_ok());
        assert!(matches!(
            check_key(&k2, &k),
            Err(PayloadError::KeyMismatch { found, expected }) if found == k2 && expected == k
        ));
        let report = SynthesisReport {
            subsystem: 3,
            outcome: SynthesisOutcome::NoCertificate {
                reason: "test".into(),
            },
            solves: 0,
            synthesis_seconds: 0.0,
            verification_seconds: 0.0,
        };
        let entry = encode_cached_report(&job, &report).expect("encodes");
        let back = decode_cached_report(&entry, &job).expect("own entry reads back");
        assert_eq!(back.outcome.bound(), 1.0);
        // Another member of the same class (equal problem, other index) reads it too.
        let mut twin = job.clone();
        twin.subsystem = 9;
        assert_eq!(
            decode_cached_report(&entry, &twin)
                .expect("reads")
                .subsystem,
            9
        );
        // The entry of another job, e.g. renamed to this job's key, is refused.
        assert!(matches!(
            decode_cached_report(&entry, &other),
            Err(PayloadError::CacheKeyMaterial { found, expected }) if found == k && expected == k2
        ));
        // A bare report (the previous format) is not an entry.
        let bare = encode_report(&report).expect("encodes");
        assert!(decode_cached_report(&bare, &job).is_err());
    }
}
