//! Wire types between the smallgain coordinator and its worker processes, and the one codec
//! (bincode 2) that puts them on the wire.
//!
//! The protocol knows nothing of the mathematics: a job and its result travel as opaque byte
//! payloads (the worker decodes the job; the coordinator decodes the result) next to the
//! bookkeeping the runtime needs — job id, attempt, content key, correlation id, timings.
//!
//! Every message is self-contained and carries its correlation id, so the two directions can
//! travel as two publish-subscribe topics (`jobs`, `results`) on a transport without
//! request-response (the NATS JetStream transport between hosts, [`nats`]) as well as over the iceoryx2
//! request-response service used on one host.
#![cfg_attr(test, allow(unused_crate_dependencies))] // dev-dependencies serve only some tests

pub mod codec;
pub mod limits;
pub mod messages;
pub mod names;
pub mod nats;

pub use codec::{
    decode, decode_payload, encode_into, encode_payload, encode_to_vec, encoded_len, CodecError,
};
pub use messages::{
    Envelope, JobRequest, JobResponse, JobStatus, Request, Response, Timings, WorkerHello,
    PROTOCOL_MAGIC, PROTOCOL_VERSION,
};
pub use nats::{NatsJob, NatsOutcome, NatsResult};
