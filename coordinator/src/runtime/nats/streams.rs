//! The run's JetStream names and settings, shared by the coordinator and the agents (whoever
//! comes first creates them; later ones use what exists):
//!
//! - `SG_<ns>_JOBS`, subjects `sg.<ns>.jobs.<key>`: work-queue retention (a job is removed
//!   when an agent acks it), file storage, de-duplication by message id (the job's content key)
//!   over [`JOB_DEDUP_WINDOW`];
//! - `SG_<ns>_RESULTS`, subjects `sg.<ns>.results.<key>`: the last result per job key (limits
//!   retention, one message per subject, kept [`RESULT_MAX_AGE`]), file storage; a later run of
//!   the same case reads what is there before it publishes anything;
//! - the durable pull consumer [`AGENT_CONSUMER`] on the jobs, shared by every agent:
//!   explicit ack, ack wait and max-deliver from the agent's options.

use super::{js_err, NatsError, NatsTarget};
use async_nats::jetstream::{self, consumer, stream};
use std::time::Duration;

/// The agents' durable consumer on the jobs stream.
pub const AGENT_CONSUMER: &str = "agents";
/// How long a job's message id is remembered (a re-publish within it is a no-op).
pub const JOB_DEDUP_WINDOW: Duration = Duration::from_secs(3600);
/// How long results stay in the results stream.
pub const RESULT_MAX_AGE: Duration = Duration::from_secs(7 * 24 * 3600);
/// The default ack wait: an agent that stops sending progress for this long (killed, cut
/// off) has its jobs redelivered. Agents heartbeat every third of it while a job runs.
pub const DEFAULT_ACK_WAIT: Duration = Duration::from_secs(30);
/// Deliveries of a job before it is reported failed.
pub const DEFAULT_MAX_DELIVER: i64 = 3;

/// The jobs stream's name.
pub fn jobs_stream(t: &NatsTarget) -> String {
    format!("SG_{}_JOBS", t.namespace)
}

/// The results stream's name.
pub fn results_stream(t: &NatsTarget) -> String {
    format!("SG_{}_RESULTS", t.namespace)
}

/// The subject of job `key`.
pub fn job_subject(t: &NatsTarget, key: &str) -> String {
    format!("sg.{}.jobs.{key}", t.namespace)
}

/// The subject of job `key`'s result.
pub fn result_subject(t: &NatsTarget, key: &str) -> String {
    format!("sg.{}.results.{key}", t.namespace)
}

/// The key a job or result subject names.
pub fn key_of_subject(subject: &str) -> &str {
    subject.rsplit('.').next().unwrap_or("")
}

/// Creates (or opens) the run's two streams.
pub async fn ensure_streams(
    js: &jetstream::Context,
    t: &NatsTarget,
) -> Result<(stream::Stream, stream::Stream), NatsError> {
    let jobs = open_or_create(
        js,
        stream::Config {
            name: jobs_stream(t),
            subjects: vec![format!("sg.{}.jobs.*", t.namespace)],
            retention: stream::RetentionPolicy::WorkQueue,
            storage: stream::StorageType::File,
            duplicate_window: JOB_DEDUP_WINDOW,
            description: Some("smallgain class jobs (work queue)".into()),
            ..Default::default()
        },
        "create the jobs stream",
    )
    .await?;
    let results = open_or_create(
        js,
        stream::Config {
            name: results_stream(t),
            subjects: vec![format!("sg.{}.results.*", t.namespace)],
            retention: stream::RetentionPolicy::Limits,
            storage: stream::StorageType::File,
            max_messages_per_subject: 1,
            max_age: RESULT_MAX_AGE,
            duplicate_window: Duration::from_secs(120),
            description: Some("smallgain job results (last per job key)".into()),
            ..Default::default()
        },
        "create the results stream",
    )
    .await?;
    Ok((jobs, results))
}

/// Attempts of [`open_or_create`] before its error is returned.
const CREATE_ATTEMPTS: u32 = 6;

/// Opens the stream `config` names, or creates it. When the coordinator and an agent create
/// the same stream at the same moment, a standalone server can refuse the later creation with
/// "subjects overlap with an existing stream" (the earlier one, of the same name, is being
/// added); the stream then exists, so the open is retried after a short pause.
pub async fn open_or_create(
    js: &jetstream::Context,
    config: stream::Config,
    action: &'static str,
) -> Result<stream::Stream, NatsError> {
    let mut attempt = 1;
    loop {
        if let Ok(s) = js.get_stream(&config.name).await {
            return Ok(s);
        }
        match js.create_stream(config.clone()).await {
            Ok(s) => return Ok(s),
            Err(e) if attempt >= CREATE_ATTEMPTS => return Err(js_err(action)(&e)),
            Err(_) => tokio::time::sleep(Duration::from_millis(50 << attempt)).await,
        }
        attempt += 1;
    }
}

/// The agents' shared durable consumer on the jobs stream.
pub async fn agent_consumer(
    jobs: &stream::Stream,
    ack_wait: Duration,
    max_deliver: i64,
) -> Result<consumer::PullConsumer, NatsError> {
    jobs.get_or_create_consumer(
        AGENT_CONSUMER,
        consumer::pull::Config {
            durable_name: Some(AGENT_CONSUMER.into()),
            ack_policy: consumer::AckPolicy::Explicit,
            ack_wait,
            max_deliver,
            description: Some("smallgain agents".into()),
            ..Default::default()
        },
    )
    .await
    .map_err(|e| js_err("create the agents' consumer")(&e))
}
