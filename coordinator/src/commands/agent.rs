//! `smallgain agent --nats URL`: one per host; pulls the jobs of `run --nats` and solves them
//! on local worker processes (`crate::runtime::nats::agent`; docs/runtime.md).

use crate::exit::Outcome;
use crate::runtime::nats::agent::{run_agent, AgentOptions};

/// Runs the agent until SIGTERM / SIGINT; exit 0 after a clean drain.
pub fn agent(options: AgentOptions) -> anyhow::Result<Outcome> {
    let summary = run_agent(options)?;
    eprintln!(
        "agent: drained: {} job(s) solved, {} handed back",
        summary.solved, summary.handed_back
    );
    Ok(Outcome::Verified)
}
