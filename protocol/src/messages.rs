//! The messages. Requests go coordinator → worker, responses worker → coordinator. Job and
//! result bodies are opaque byte payloads the protocol does not interpret.

use serde::{Deserialize, Serialize};

/// First field of every envelope: rejects bytes that are not a smallgain message at all.
pub const PROTOCOL_MAGIC: u32 = 0x5347_5031; // "SGP1"

/// Bumped whenever a message changes shape; a peer with another version is refused clearly.
pub const PROTOCOL_VERSION: u32 = 6;

/// What goes on the wire: magic and version first (checked before the body is decoded).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope<T> {
    /// [`PROTOCOL_MAGIC`].
    pub magic: u32,
    /// [`PROTOCOL_VERSION`] of the sender.
    pub version: u32,
    /// The message.
    pub body: T,
}

impl<T> Envelope<T> {
    /// Wraps a message with this binary's magic and version.
    pub fn new(body: T) -> Envelope<T> {
        Envelope {
            magic: PROTOCOL_MAGIC,
            version: PROTOCOL_VERSION,
            body,
        }
    }
}

/// Coordinator → worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// First request on a fresh worker: the worker answers [`Response::Hello`].
    Hello {
        /// The run the coordinator believes this worker belongs to.
        run_id: String,
        /// The worker index it believes it talks to.
        index: u32,
    },
    /// Solve one job.
    Job(JobRequest),
    /// Liveness probe (and IPC round-trip benchmark): the worker answers
    /// [`Response::Heartbeat`] with `reply_bytes` bytes of padding.
    Ping {
        /// Echoed back.
        correlation_id: u64,
        /// Ballast, ignored (to time a request of a real job's size).
        payload: Vec<u8>,
        /// Size of the padding in the answer (at most the response bound).
        reply_bytes: u32,
    },
    /// Finish: the worker answers nothing and exits.
    Shutdown,
}

/// One job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobRequest {
    /// The job (stable over retries; results are idempotent by it).
    pub job_id: u64,
    /// 1 for the first try, counted up at each retry.
    pub attempt: u32,
    /// Unique per message; echoed in the response.
    pub correlation_id: u64,
    /// The job's full key: SHA-256 (hex) of its canonical encoding (also the cache key).
    pub content_key: String,
    /// Wall-clock limit the coordinator enforces (informational for the worker).
    pub time_limit_seconds: f64,
    /// When the coordinator sent it: the host's monotonic clock, nanoseconds.
    pub sent_ns: u64,
    /// The encoded job (opaque to the protocol).
    pub payload: Vec<u8>,
}

/// Worker → coordinator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// Answer to [`Request::Hello`].
    Hello(WorkerHello),
    /// Answer to [`Request::Job`].
    Result(JobResponse),
    /// Answer to [`Request::Ping`].
    Heartbeat {
        /// The ping's correlation id.
        correlation_id: u64,
        /// Jobs this worker process finished so far.
        jobs_done: u64,
        /// `reply_bytes` zero bytes.
        padding: Vec<u8>,
    },
}

/// Who answered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerHello {
    /// Worker index.
    pub index: u32,
    /// Operating-system process id.
    pub pid: u32,
    /// The core the worker pinned itself to, if pinning succeeded.
    pub core: Option<u32>,
}

/// How a job ended on the worker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum JobStatus {
    /// The payload holds the encoded result.
    Solved,
    /// The job is the input's fault (it fails the same way on every worker; not retried).
    Rejected {
        /// Why.
        reason: String,
    },
}

/// Wall-clock seconds spent on the worker.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Decoding the request and the job.
    pub decode_seconds: f64,
    /// Solving.
    pub solve_seconds: f64,
    /// Encoding the result.
    pub encode_seconds: f64,
    /// Host monotonic clock (ns) when the worker was free to take this request (it finished
    /// its previous one, or started).
    pub free_since_ns: u64,
    /// Host monotonic clock (ns) when the worker took the request.
    pub received_ns: u64,
    /// Host monotonic clock (ns) when the worker sent the response.
    pub responded_ns: u64,
}

/// One job's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobResponse {
    /// The job.
    pub job_id: u64,
    /// The attempt this answers.
    pub attempt: u32,
    /// The request's correlation id.
    pub correlation_id: u64,
    /// The key of the job the worker solved, computed from the payload it decoded (not copied
    /// from the request): the coordinator refuses a result whose key is not its own job's.
    pub content_key: String,
    /// Outcome class.
    pub status: JobStatus,
    /// The encoded result when [`JobStatus::Solved`] (opaque to the protocol).
    pub payload: Vec<u8>,
    /// Where the time went.
    pub timings: Timings,
}
