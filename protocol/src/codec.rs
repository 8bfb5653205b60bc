//! The codec: bincode 2 (standard configuration), behind this one module. Messages are encoded
//! straight into a caller's buffer (the loaned shared-memory slice); decoding checks size,
//! magic and version before it touches the body and never allocates past the size bound.

use crate::limits::MAX_RESPONSE_BYTES;
use crate::messages::{Envelope, PROTOCOL_MAGIC, PROTOCOL_VERSION};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Why bytes from a peer were refused (or a message could not be encoded).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodecError {
    /// Larger than the bound for its direction.
    #[error("message of {len} bytes exceeds the limit of {limit} bytes")]
    Oversized {
        /// Size received.
        len: usize,
        /// Bound.
        limit: usize,
    },
    /// Not a smallgain message.
    #[error(
        "not a smallgain protocol message (magic {found:#010x}, expected {PROTOCOL_MAGIC:#010x})"
    )]
    BadMagic {
        /// What the first field held.
        found: u32,
    },
    /// A peer built from another protocol version.
    #[error("protocol version mismatch: peer speaks version {theirs}, this binary speaks version {ours}; run coordinator and workers from the same build")]
    VersionMismatch {
        /// The peer's version.
        theirs: u32,
        /// Ours.
        ours: u32,
    },
    /// The body does not decode.
    #[error("malformed message: {0}")]
    Malformed(String),
    /// Bytes after the message.
    #[error("malformed message: {0} trailing bytes")]
    Trailing(usize),
    /// Encoding failed (buffer too small, or a value bincode cannot carry).
    #[error("cannot encode message: {0}")]
    Encode(String),
}

type Config = bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Varint,
    bincode::config::Limit<MAX_RESPONSE_BYTES>,
>;

fn config() -> Config {
    bincode::config::standard().with_limit::<MAX_RESPONSE_BYTES>()
}

/// Encoded size of `Envelope::new(body)`, to loan a slice of exactly that length.
pub fn encoded_len<T: Serialize>(body: &T) -> Result<usize, CodecError> {
    let mut w = bincode::enc::write::SizeWriter::default();
    bincode::serde::encode_into_writer(Envelope::new(body), &mut w, config())
        .map_err(|e| CodecError::Encode(e.to_string()))?;
    Ok(w.bytes_written)
}

/// Encodes `Envelope::new(body)` into `dst`; returns the bytes written.
pub fn encode_into<T: Serialize>(body: &T, dst: &mut [u8]) -> Result<usize, CodecError> {
    bincode::serde::encode_into_slice(Envelope::new(body), dst, config())
        .map_err(|e| CodecError::Encode(e.to_string()))
}

/// Encodes `Envelope::new(body)` into a new vector (for files and tests).
pub fn encode_to_vec<T: Serialize>(body: &T) -> Result<Vec<u8>, CodecError> {
    let mut v = vec![0u8; encoded_len(body)?];
    let n = encode_into(body, &mut v)?;
    v.truncate(n);
    Ok(v)
}

/// Decodes a message of at most `limit` bytes: size, then magic and version, then the body;
/// the whole slice must be consumed.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], limit: usize) -> Result<T, CodecError> {
    if bytes.len() > limit {
        return Err(CodecError::Oversized {
            len: bytes.len(),
            limit,
        });
    }
    let ((magic, version), _): ((u32, u32), usize) =
        bincode::serde::decode_from_slice(bytes, config())
            .map_err(|e| CodecError::Malformed(e.to_string()))?;
    if magic != PROTOCOL_MAGIC {
        return Err(CodecError::BadMagic { found: magic });
    }
    if version != PROTOCOL_VERSION {
        return Err(CodecError::VersionMismatch {
            theirs: version,
            ours: PROTOCOL_VERSION,
        });
    }
    let (env, used): (Envelope<T>, usize) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| CodecError::Malformed(e.to_string()))?;
    if used != bytes.len() {
        return Err(CodecError::Trailing(bytes.len() - used));
    }
    Ok(env.body)
}

/// Encodes an arbitrary payload value (a job, a result) with the same codec, for the opaque
/// `payload` fields.
pub fn encode_payload<T: Serialize>(value: &T) -> Result<Vec<u8>, CodecError> {
    encode_to_vec(value)
}

/// Decodes a payload written by [`encode_payload`].
pub fn decode_payload<T: DeserializeOwned>(bytes: &[u8], limit: usize) -> Result<T, CodecError> {
    decode(bytes, limit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::MAX_REQUEST_BYTES;
    use crate::messages::*;

    fn job() -> Request {
        Request::Job(JobRequest {
            job_id: 7,
            attempt: 2,
            correlation_id: 99,
            content_key: "00ff".into(),
            time_limit_seconds: f64::INFINITY,
            sent_ns: 12,
            payload: vec![1, 2, 3, 255],
        })
    }

    #[test]
    fn round_trips_into_an_exact_slice() {
        let m = job();
        let n = encoded_len(&m).expect("size");
        let mut buf = vec![0u8; n];
        assert_eq!(encode_into(&m, &mut buf).expect("encodes"), n);
        let back: Request = decode(&buf, MAX_REQUEST_BYTES).expect("decodes");
        assert_eq!(back, m);
        let r = Response::Result(JobResponse {
            job_id: 7,
            attempt: 2,
            correlation_id: 99,
            content_key: "00ff".into(),
            status: JobStatus::Rejected {
                reason: "bad".into(),
            },
            payload: vec![],
            timings: Timings::default(),
        });
        let v = encode_to_vec(&r).expect("encodes");
        assert_eq!(
            decode::<Response>(&v, MAX_RESPONSE_BYTES).expect("decodes"),
            r
        );
    }

    #[test]
    fn too_small_a_slice_is_an_error_not_a_panic() {
        let mut buf = [0u8; 3];
        assert!(matches!(
            encode_into(&job(), &mut buf),
            Err(CodecError::Encode(_))
        ));
    }

    #[test]
    fn oversized_truncated_foreign_and_mismatched_messages_are_refused() {
        let v = encode_to_vec(&job()).expect("encodes");
        assert!(matches!(
            decode::<Request>(&v, 4),
            Err(CodecError::Oversized { .. })
        ));
        for cut in 0..v.len() {
            assert!(
                decode::<Request>(&v[..cut], MAX_REQUEST_BYTES).is_err(),
                "cut {cut}"
            );
        }
        let mut extra = v.clone();
        extra.push(0);
        assert_eq!(
            decode::<Request>(&extra, MAX_REQUEST_BYTES),
            Err(CodecError::Trailing(1))
        );
        let mut foreign = v.clone();
        foreign[0] ^= 0xff;
        assert!(matches!(
            decode::<Request>(&foreign, MAX_REQUEST_BYTES),
            Err(CodecError::BadMagic { .. })
        ));
        let other = bincode::serde::encode_to_vec(
            Envelope {
                magic: PROTOCOL_MAGIC,
                version: PROTOCOL_VERSION + 1,
                body: job(),
            },
            config(),
        )
        .expect("encodes");
        let e = decode::<Request>(&other, MAX_REQUEST_BYTES).expect_err("refused");
        assert!(matches!(e, CodecError::VersionMismatch { .. }));
        assert!(e.to_string().contains("same build"), "{e}");
    }

    #[test]
    fn a_huge_length_prefix_does_not_allocate() {
        // Magic, version, variant Job, then fields with a payload length of 2^60.
        let mut v = encode_to_vec(&Request::Shutdown).expect("encodes");
        v.truncate(v.len() - 1);
        v.push(1); // Job
        v.extend_from_slice(&[7, 2, 99]); // job_id, attempt, correlation
        v.push(0); // empty content key
        v.extend_from_slice(&0f64.to_le_bytes());
        v.push(0); // sent_ns
        v.push(253); // varint u64 marker
        v.extend_from_slice(&(1u64 << 60).to_le_bytes());
        assert!(decode::<Request>(&v, MAX_REQUEST_BYTES).is_err());
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for len in 0..200 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            let _ = decode::<Request>(&bytes, MAX_REQUEST_BYTES);
            let _ = decode::<Response>(&bytes, MAX_RESPONSE_BYTES);
        }
    }
}
