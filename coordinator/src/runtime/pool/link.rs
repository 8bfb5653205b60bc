//! The coordinator's own iceoryx2 endpoint for one run: the run's private place (its
//! [`RunDir`]: prefix, root directory, lock; setting it up also removes the leftovers of
//! crashed runs), its node, the done event every worker notifies when it answered, and the
//! list of the run's dead nodes.

use super::rundir::RunDir;
use super::PoolError;
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use smallgain_protocol::names;
use smallgain_worker::ipc::{self, Svc};

/// Notifiers the done service admits (every worker generation of a run notifies it).
const MAX_DONE_NOTIFIERS: usize = 256;

/// The coordinator's node and done listener (fields drop in order: the port, its service, then
/// the node).
pub struct Link {
    /// Woken by every worker answer.
    pub done: Listener<Svc>,
    // Keeps the done service alive while workers notify it.
    _done_factory: EventFactory<Svc>,
    /// The coordinator's node.
    pub node: Node<Svc>,
    config: Config,
    // Dropped last: removes the run's files once the node and its services are gone.
    run_dir: RunDir,
}

/// What the link is opened for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Purpose {
    /// A run of jobs: admit many notifiers (every worker generation).
    Run,
    /// The IPC round-trip benchmark: one worker.
    Ping,
}

fn setup(action: &'static str) -> impl Fn(&dyn std::fmt::Debug) -> PoolError {
    move |e| PoolError::Setup {
        action,
        reason: format!("{e:?}"),
    }
}

impl Link {
    /// Creates the private place, the node and the done service of run `run_id`, whose file
    /// prefix starts with `prefix`.
    pub fn open(prefix: &str, run_id: &str, purpose: Purpose) -> Result<Link, PoolError> {
        let run_dir = RunDir::create(prefix)?;
        let config = ipc::config_at(run_dir.prefix(), run_dir.root())?;
        let node = NodeBuilder::new()
            .name(&ipc::node_name(&format!("smallgain-{run_id}-coordinator"))?)
            .config(&config)
            .create::<Svc>()
            .map_err(|e| PoolError::Node {
                reason: format!("{e:?}"),
            })?;
        run_dir.harden();
        let builder = node
            .service_builder(&ipc::service_name(&names::done_service(run_id))?)
            .event();
        let builder = match purpose {
            Purpose::Run => builder.max_notifiers(MAX_DONE_NOTIFIERS),
            Purpose::Ping => builder,
        };
        let done_factory = builder
            .create()
            .map_err(|e| setup("create the done service")(&e))?;
        let done = done_factory
            .listener_builder()
            .create()
            .map_err(|e| setup("create the done listener")(&e))?;
        Ok(Link {
            done,
            _done_factory: done_factory,
            node,
            config,
            run_dir,
        })
    }

    /// The run's iceoryx2 file prefix (the workers get it too).
    pub fn prefix(&self) -> &str {
        self.run_dir.prefix()
    }

    /// The run's iceoryx2 configuration (prefix and root).
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The run's iceoryx2 root directory (the workers get it too).
    pub fn root(&self) -> &std::path::Path {
        self.run_dir.root()
    }

    /// Names of the dead nodes under this prefix (a killed worker shows here within a few ms).
    pub fn dead_nodes(&self) -> Vec<String> {
        let mut dead = Vec::new();
        let _ = Node::<Svc>::list(&self.config, |state| {
            if let NodeState::Dead(view) = state {
                if let Some(d) = view.details() {
                    dead.push(d.name().as_str().to_string());
                }
            }
            CallbackProgression::Continue
        });
        dead
    }
}
