//! Fault injection for the supervision tests, read by the worker process from its environment.
//! Each names the subsystem index of the job that misbehaves (the class representative):
//!
//! - `SMALLGAIN_FAULT_CRASH_SUBSYSTEM=i`: the worker aborts (SIGABRT) when it receives that job;
//! - `SMALLGAIN_FAULT_HANG_SUBSYSTEM=i`: the worker sleeps forever on that job;
//! - `SMALLGAIN_FAULT_GARBAGE_SUBSYSTEM=i`: the worker answers bytes that are no message;
//! - `SMALLGAIN_FAULT_DELAY_MS=n`: the worker sleeps `n` ms before every job (so a test can
//!   kill a worker while jobs are in flight).
//!
//! None is set in normal operation; a value that is not a number is ignored.

/// What the environment asks the worker to do wrong.
#[derive(Clone, Copy, Debug, Default)]
pub struct Faults {
    /// Abort on this subsystem.
    pub crash: Option<usize>,
    /// Hang on this subsystem.
    pub hang: Option<usize>,
    /// Answer garbage for this subsystem.
    pub garbage: Option<usize>,
    /// Delay before every job, milliseconds.
    pub delay_ms: u64,
}

fn var(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok())
}

impl Faults {
    /// Reads the `SMALLGAIN_FAULT_*` variables.
    pub fn from_env() -> Faults {
        Faults {
            crash: var("SMALLGAIN_FAULT_CRASH_SUBSYSTEM").map(|v| v as usize),
            hang: var("SMALLGAIN_FAULT_HANG_SUBSYSTEM").map(|v| v as usize),
            garbage: var("SMALLGAIN_FAULT_GARBAGE_SUBSYSTEM").map(|v| v as usize),
            delay_ms: var("SMALLGAIN_FAULT_DELAY_MS").unwrap_or(0),
        }
    }
}
