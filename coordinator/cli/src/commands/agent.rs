//! `smallgain agent`: [`AgentArgs`] as the agent's [`AgentOptions`].

use crate::cli::AgentArgs;
use smallgain::case_input::BadInput;
use smallgain::runtime::default_workers;
use smallgain::runtime::nats::agent::AgentOptions;
use smallgain::runtime::nats::NatsTarget;

impl TryFrom<&AgentArgs> for AgentOptions {
    type Error = BadInput;

    fn try_from(a: &AgentArgs) -> Result<AgentOptions, BadInput> {
        let target =
            NatsTarget::new(&a.nats, &a.namespace).map_err(|e| BadInput::new(e.to_string()))?;
        let workers = super::at_least_one("--workers", a.workers.unwrap_or_else(default_workers))?;
        if a.max_deliver == 0 {
            return Err(BadInput::new("--max-deliver: expected at least 1"));
        }
        Ok(AgentOptions {
            target,
            workers: workers.get(),
            ack_wait: super::seconds("--ack-wait", a.ack_wait)?,
            max_deliver: i64::from(a.max_deliver),
            job_time_limit: super::seconds("--job-timeout", a.job_timeout)?,
            worker_program: None,
        })
    }
}
