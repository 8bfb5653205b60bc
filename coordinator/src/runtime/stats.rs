//! Per-worker statistics, as written to the `workers` section of report.json.

use serde::Serialize;

/// One worker slot (a slot keeps its index over replacements).
#[derive(Clone, Debug, Default, Serialize)]
pub struct WorkerStats {
    /// Worker index (pinned to the `index mod n`-th of the n cores the coordinator may use).
    pub index: usize,
    /// Process ids, one per generation (the first is the original, later ones replacements).
    pub pids: Vec<u32>,
    /// The core the worker pinned itself to (last generation), if pinning succeeded.
    pub core: Option<u32>,
    /// Jobs whose result this worker delivered (and that were counted).
    pub jobs_done: usize,
    /// Seconds the worker spent on jobs (decode + solve + encode, as it measured them).
    pub busy_seconds: f64,
    /// `jobs_done / busy_seconds`.
    pub jobs_per_second: f64,
    /// Mean IPC latency per job: request delivery (coordinator send → worker receive, from when
    /// the worker was free) plus response delivery (worker send → coordinator receive),
    /// measured on the host's monotonic clock.
    pub mean_ipc_latency_seconds: f64,
    /// Replacements spawned for this slot (after a crash, a hang or garbage).
    pub restarts: u32,
    /// Completion times of its jobs, seconds since the run started (for throughput plots).
    pub completions: Vec<f64>,
    /// Sum of IPC latencies (for the mean; not written).
    #[serde(skip)]
    pub ipc_seconds_total: f64,
    /// Each job's IPC latency (for medians in benchmarks; not written).
    #[serde(skip)]
    pub ipc_samples: Vec<f64>,
}

impl WorkerStats {
    /// Counts one delivered job.
    pub fn record(&mut self, busy: f64, ipc: f64, at: f64) {
        self.jobs_done += 1;
        self.busy_seconds += busy;
        self.ipc_seconds_total += ipc;
        self.ipc_samples.push(ipc);
        self.completions.push(at);
        self.jobs_per_second = if self.busy_seconds > 0.0 {
            self.jobs_done as f64 / self.busy_seconds
        } else {
            0.0
        };
        self.mean_ipc_latency_seconds = self.ipc_seconds_total / self.jobs_done as f64;
    }
}
