//! The hidden `smallgain worker`: the clap [`WorkerArgs`] as the worker's own
//! ([`smallgain::runtime::worker_main::WorkerArgs`]).

use crate::cli::WorkerArgs;
use smallgain::runtime::worker_main::WorkerArgs as Worker;

impl From<WorkerArgs> for Worker {
    fn from(a: WorkerArgs) -> Worker {
        Worker {
            run_id: a.run_id,
            index: a.index,
            generation: a.generation,
            core: a.core,
            parent: a.parent,
            ipc_prefix: a.ipc_prefix,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};
    use clap::Parser;

    #[test]
    fn clap_reads_what_the_pool_writes() {
        let w = Worker {
            run_id: "r".into(),
            index: 2,
            generation: 5,
            core: Some(1),
            parent: 77,
            ipc_prefix: "p_".into(),
        };
        let argv = ["smallgain".to_string(), "worker".into()]
            .into_iter()
            .chain(w.to_args());
        let Command::Worker(a) = Cli::try_parse_from(argv).expect("parses").command else {
            panic!("worker")
        };
        assert_eq!(format!("{:?}", Worker::from(a)), format!("{w:?}"));
    }
}
