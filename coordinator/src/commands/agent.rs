//! `smallgain agent --nats URL`: one per host; pulls the jobs of `run --nats` and solves them
//! on local worker processes (`crate::runtime::nats::agent`; docs/runtime.md).

use crate::case_input::BadInput;
use crate::cli::AgentArgs;
use crate::exit::Outcome;
use crate::runtime::default_workers;
use crate::runtime::nats::agent::{run_agent, AgentOptions};
use crate::runtime::nats::NatsTarget;
use std::time::Duration;

/// Runs the agent until SIGTERM / SIGINT; exit 0 after a clean drain.
pub fn agent(a: &AgentArgs) -> anyhow::Result<Outcome> {
    let target =
        NatsTarget::new(&a.nats, &a.namespace).map_err(|e| BadInput::new(e.to_string()))?;
    let seconds = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(Duration::from_secs_f64(v))
        } else {
            Err(BadInput::new(format!(
                "{what}: expected a positive number of seconds"
            )))
        }
    };
    let workers = a.workers.unwrap_or_else(default_workers);
    if workers == 0 {
        return Err(BadInput::new("--workers: expected at least 1").into());
    }
    if a.max_deliver == 0 {
        return Err(BadInput::new("--max-deliver: expected at least 1").into());
    }
    let summary = run_agent(AgentOptions {
        target,
        workers,
        ack_wait: seconds("--ack-wait", a.ack_wait)?,
        max_deliver: i64::from(a.max_deliver),
        job_time_limit: seconds("--job-timeout", a.job_timeout)?,
        worker_program: None,
    })?;
    eprintln!(
        "agent: drained: {} job(s) solved, {} handed back",
        summary.solved, summary.handed_back
    );
    Ok(Outcome::Verified)
}
