//! Service naming: one fixed project prefix for every file iceoryx2 creates, plus a run id in
//! every service name, so concurrent runs never see each other's services while a new run's
//! node creation still finds (and cleans) the leftovers of a crashed run.

/// The file prefix of every shared-memory and node file of smallgain (iceoryx2
/// `config.global.prefix`).
pub const FILE_PREFIX: &str = "smallgain_";

/// Root of every service name.
pub const SERVICE_ROOT: &str = "smallgain";

/// The request-response service on which worker `index` (generation `generation`, counted up
/// at each replacement) of run `run_id` receives jobs.
pub fn jobs_service(run_id: &str, index: usize, generation: u32) -> String {
    format!("{SERVICE_ROOT}/{run_id}/worker/{index}/{generation}/jobs")
}

/// The event service the coordinator notifies when it sent worker `index` a request.
pub fn wake_service(run_id: &str, index: usize, generation: u32) -> String {
    format!("{SERVICE_ROOT}/{run_id}/worker/{index}/{generation}/wake")
}

/// The event service every worker of run `run_id` notifies when it sent a response.
pub fn done_service(run_id: &str) -> String {
    format!("{SERVICE_ROOT}/{run_id}/done")
}

/// Whether `run_id` is a well-formed run id (it becomes part of service names): 1–64 ASCII
/// letters, digits, `-` or `_`.
pub fn valid_run_id(run_id: &str) -> bool {
    !run_id.is_empty()
        && run_id.len() <= 64
        && run_id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_separate_runs_and_generations() {
        assert_ne!(jobs_service("a", 0, 0), jobs_service("b", 0, 0));
        assert_ne!(jobs_service("a", 0, 0), jobs_service("a", 0, 1));
        assert_ne!(jobs_service("a", 0, 0), wake_service("a", 0, 0));
        assert!(valid_run_id("1234-abcd_X"));
        assert!(!valid_run_id(""));
        assert!(!valid_run_id("a/b"));
        assert!(!valid_run_id(&"x".repeat(65)));
    }
}
