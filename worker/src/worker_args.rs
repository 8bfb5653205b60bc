//! The worker process's arguments as the pool writes them and every host reads them back: the
//! words after the `worker` subcommand, `--run-id ID --index N --generation G --core C
//! --parent PID --ipc-prefix P`. The `smallgain` binary parses the same words with clap; a host
//! without a command line (the Python interpreter) parses them with [`WorkerArgs::parse`].

use crate::worker_main::WorkerArgs;

/// Arguments that are not a worker's.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum WorkerArgsError {
    /// A word that is no flag of the worker's.
    #[error("worker: unexpected argument `{0}`")]
    Unexpected(String),
    /// A flag without its value.
    #[error("worker: `{0}` needs a value")]
    NoValue(&'static str),
    /// A value that is not a number.
    #[error("worker: `{flag}`: expected a number, found `{value}`")]
    NotANumber {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
    },
    /// A required flag that is absent.
    #[error("worker: `{0}` is required")]
    Missing(&'static str),
}

impl WorkerArgs {
    /// The words after `worker` that start this worker.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = vec![
            "--run-id".to_string(),
            self.run_id.clone(),
            "--index".into(),
            self.index.to_string(),
            "--generation".into(),
            self.generation.to_string(),
        ];
        if let Some(core) = self.core {
            v.extend(["--core".into(), core.to_string()]);
        }
        v.extend([
            "--parent".into(),
            self.parent.to_string(),
            "--ipc-prefix".into(),
            self.ipc_prefix.clone(),
        ]);
        v
    }

    /// Reads the words after `worker` back ([`WorkerArgs::to_args`]'s form; `--generation`
    /// defaults to 0 and `--core` to none, as on the command line).
    pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<WorkerArgs, WorkerArgsError> {
        let (mut run_id, mut index, mut generation, mut core, mut parent, mut prefix) =
            (None, None, 0, None, None, None);
        let mut words = args.into_iter();
        while let Some(flag) = words.next() {
            let flag: &'static str = match flag.as_str() {
                "--run-id" => "--run-id",
                "--index" => "--index",
                "--generation" => "--generation",
                "--core" => "--core",
                "--parent" => "--parent",
                "--ipc-prefix" => "--ipc-prefix",
                _ => return Err(WorkerArgsError::Unexpected(flag)),
            };
            let value = words.next().ok_or(WorkerArgsError::NoValue(flag))?;
            let bad = || WorkerArgsError::NotANumber {
                flag,
                value: value.clone(),
            };
            match flag {
                "--run-id" => run_id = Some(value),
                "--index" => index = Some(value.parse::<usize>().map_err(|_| bad())?),
                "--generation" => generation = value.parse::<u32>().map_err(|_| bad())?,
                "--core" => core = Some(value.parse::<usize>().map_err(|_| bad())?),
                "--parent" => parent = Some(value.parse::<u32>().map_err(|_| bad())?),
                _ => prefix = Some(value),
            }
        }
        Ok(WorkerArgs {
            run_id: run_id.ok_or(WorkerArgsError::Missing("--run-id"))?,
            index: index.ok_or(WorkerArgsError::Missing("--index"))?,
            generation,
            core,
            parent: parent.ok_or(WorkerArgsError::Missing("--parent"))?,
            ipc_prefix: prefix.ok_or(WorkerArgsError::Missing("--ipc-prefix"))?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn what_the_pool_writes_reads_back() {
        for core in [Some(1), None] {
            let a = WorkerArgs {
                run_id: "r1".into(),
                index: 3,
                generation: 2,
                core,
                parent: 4242,
                ipc_prefix: "sg_abc_".into(),
            };
            let b = WorkerArgs::parse(a.to_args()).expect("reads back");
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }

    #[test]
    fn bad_words_are_errors() {
        let e = |s: &str| WorkerArgs::parse(words(s)).expect_err(s);
        assert_eq!(
            e("--run-id r --index 1 --parent 2"),
            WorkerArgsError::Missing("--ipc-prefix")
        );
        assert_eq!(e("--run-id"), WorkerArgsError::NoValue("--run-id"));
        assert_eq!(
            e("--bogus 1"),
            WorkerArgsError::Unexpected("--bogus".into())
        );
        assert!(matches!(
            e("--run-id r --index x --parent 2 --ipc-prefix p"),
            WorkerArgsError::NotANumber {
                flag: "--index",
                ..
            }
        ));
        let ok = WorkerArgs::parse(words("--run-id r --index 1 --parent 2 --ipc-prefix p"))
            .expect("defaults");
        assert_eq!((ok.generation, ok.core), (0, None));
    }
}
