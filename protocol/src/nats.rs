//! The messages between `smallgain run --nats` (the coordinator) and `smallgain agent` (one per
//! host) over NATS JetStream. They travel in the same versioned envelope and codec as the
//! iceoryx2 messages (`crate::codec`), so a peer of another build is refused by version. A
//! job and its result are opaque payloads here as well: the agent decodes the job, the
//! coordinator decodes the result and re-proves it before use.

use serde::{Deserialize, Serialize};

/// Coordinator → agents: one class job, published on the run's job subject with the job's
/// content key as the JetStream message id (a re-publish is a no-op).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NatsJob {
    /// The job's content key (SHA-256 of its canonical bytes); the result must echo it.
    pub key: String,
    /// The encoded job (`smallgain_worker::payload::encode_job`).
    pub payload: Vec<u8>,
}

/// What became of a job on an agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum NatsOutcome {
    /// The encoded report (`smallgain_worker::payload::encode_report`), still to be re-proved.
    Report(Vec<u8>),
    /// The job failed on the agent's last allowed delivery (worker crashed, hung, garbage).
    Failed {
        /// Deliveries spent (JetStream's count).
        attempts: u32,
        /// The last failure.
        reason: String,
    },
    /// The job does not decode or is refused by the worker (the same anywhere).
    Input(String),
}

/// Agent → coordinator: the result of one job, published on the run's result subject for
/// the job's key.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NatsResult {
    /// The job's content key, echoed.
    pub key: String,
    /// The agent's host name.
    pub host: String,
    /// The agent's process id on that host.
    pub agent_pid: u32,
    /// The agent's worker processes.
    pub workers: u32,
    /// Seconds from the agent receiving the job to the result being ready (solve plus local
    /// iceoryx2 round trip and any wait for a free worker).
    pub agent_seconds: f64,
    /// Of `agent_seconds`, the seconds the worker spent on the job (decode, solve, encode); the
    /// rest is the agent's and the local round trip's overhead, and queueing.
    pub worker_seconds: f64,
    /// JetStream's delivery count of the job when this agent solved it.
    pub delivered: u32,
    /// The outcome.
    pub outcome: NatsOutcome,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode_to_vec};
    use crate::limits::MAX_RESPONSE_BYTES;

    #[test]
    fn a_result_round_trips_and_garbage_is_refused() {
        let r = NatsResult {
            key: "ab".into(),
            host: "h".into(),
            agent_pid: 7,
            workers: 2,
            agent_seconds: 0.5,
            worker_seconds: 0.25,
            delivered: 1,
            outcome: NatsOutcome::Failed {
                attempts: 3,
                reason: "crash".into(),
            },
        };
        let bytes = encode_to_vec(&r).expect("encodes");
        let back: NatsResult = decode(&bytes, MAX_RESPONSE_BYTES).expect("decodes");
        assert_eq!(back, r);
        assert!(decode::<NatsResult>(&bytes[..bytes.len() - 1], MAX_RESPONSE_BYTES).is_err());
        let job = NatsJob {
            key: "k".into(),
            payload: vec![1, 2, 3],
        };
        let bytes = encode_to_vec(&job).expect("encodes");
        assert!(decode::<NatsResult>(&bytes, MAX_RESPONSE_BYTES).is_err());
    }
}
