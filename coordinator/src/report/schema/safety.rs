//! The safety report: one reachability element (the `[safety]` task), one certificate per
//! class of identical subsystems (Definition 3.2, Theorem 3.3), the proved network bound and
//! the paper's Theorem 4.2 composition (reported, not proved).

use serde::{Deserialize, Serialize};
use smallgain_barrier::SynthesisReport;
use smallgain_compose::NetworkBound;
use smallgain_model::{Case, Network};

/// `DIR/report.json` of a `[safety]` case (docs/report-schema.md). Fields in the order written.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyReport {
    /// Schema id, [`super::SCHEMA`].
    pub schema: String,
    /// The case file as given on the command line (or `<embedded examples/room.toml>`).
    pub case: String,
    /// The network: subsystem count and topology.
    pub network: Network,
    /// The task's horizon `T_d` (the specification over `k ∈ [0, T_d)`).
    pub horizon: u32,
    /// PROVED lower bound on `P(satisfy the safety task)` (`bound.lower_bound`).
    pub lower_bound: f64,
    /// The proved network bound, how it was combined, and the paper's Theorem 4.2
    /// composition (`{"ok": …}` or `{"err": …}`).
    pub bound: NetworkBound,
    /// The small-gain loop's rounds (empty if the cycle condition held at once).
    pub gain_rounds: Vec<GainRound>,
    /// Reachability elements (one for a `[safety]` task).
    pub elements: Vec<Element>,
    /// Identical subsystems share one certificate: one entry per class.
    pub classes: Vec<ClassEntry>,
    /// Whether every job was solved.
    pub status: Status,
    /// How the jobs were executed (differs between executors, not part of the result).
    pub execution: Execution,
    /// Per-worker statistics (absent when the run was in-process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workers: Option<Vec<Worker>>,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
    /// The case file's text, so the report is self-contained.
    pub case_source: String,
    /// SHA-256 of `case_source` (lowercase hex): `verify` checks the case it uses against it.
    pub case_sha256: String,
    /// The case file's absolute path when the run was made (`null`: the embedded room).
    pub case_file: Option<String>,
    /// Every file the case read (coupling matrix, HOA or MONA automaton): its name as written
    /// in the case and the SHA-256 of its bytes (empty: it names none); `verify` recomputes
    /// them.
    pub case_files: Vec<smallgain_model::CaseFile>,
    /// `class_of[i]`: the class (index into `classes`) of subsystem `i`; empty above
    /// `crate::report::load::CLASS_OF_LISTED` subsystems (then `class_runs`).
    pub class_of: Vec<usize>,
    /// Above `CLASS_OF_LISTED` subsystems: `class_of` as maximal runs `[first, count, class]`
    /// of consecutive subsystems, by `first` (empty otherwise, and in older reports).
    #[serde(default)]
    pub class_runs: Vec<[usize; 3]>,
    /// How robust classes were formed, or why they were not (absent: exact classes, nothing
    /// varies or `--classes exact`). Not a claim.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<super::robust::RobustSummary>,
}

/// One round of the small-gain loop: the cycle that failed and the classes re-solved.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainRound {
    /// 1-based round.
    pub round: usize,
    /// The failing maximum cycle geometric mean that triggered the round (≥ 1).
    pub max_cycle_mean: f64,
    /// The critical cycle (first ≤ 20 nodes).
    pub critical_cycle: Vec<usize>,
    /// Classes re-solved (indices into `classes`) and their new gain budgets.
    pub resolved: Vec<(usize, f64)>,
    /// Of those, how many came back verified and replaced the previous certificate.
    pub replaced: usize,
}

/// One reachability element of the specification (the safety task is a single element).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Element {
    /// The initial region.
    pub initial: String,
    /// The unsafe regions.
    pub unsafe_regions: Vec<String>,
    /// Its horizon.
    pub horizon: u32,
    /// PROVED upper bound on reaching the unsafe set from the initial set.
    pub upper_bound: f64,
    /// How the proved bound was combined over the subsystems.
    pub method: String,
    /// The paper's composed constants, when the composition could be formed (`null` else).
    pub composed: Option<Composed>,
}

impl Element {
    /// A `[safety]` task as the report's single element, with its network bound.
    pub fn of_safety(case: &Case, bound: &NetworkBound) -> Element {
        Element {
            initial: case.safety.initial.clone(),
            unsafe_regions: case.safety.unsafe_regions.clone(),
            horizon: case.safety.horizon,
            upper_bound: bound.upper_bound,
            method: bound.method.clone(),
            composed: bound.paper_theorem_4_2.as_ref().ok().map(|p| Composed {
                eta: p.eta,
                beta: p.beta,
                c: p.c,
                kappa: p.kappa,
                condition_4_3: p.condition_4_3,
                upper_bound: p.bound.value,
                proved: false,
            }),
        }
    }
}

/// The paper's composed constants of one element (Theorem 4.2; reported, not proved).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Composed {
    /// Composed `η = max_i ϱ_i⁻¹(η_i)`.
    pub eta: f64,
    /// Composed `β`.
    pub beta: f64,
    /// Composed `c`.
    pub c: f64,
    /// Composed `κ` (achieved by the scalings).
    pub kappa: f64,
    /// Condition (4.3): `β > η`.
    pub condition_4_3: bool,
    /// Theorem 3.3 with these constants.
    pub upper_bound: f64,
    /// Always `false`: the composition is not a proof (docs/report-schema.md).
    pub proved: bool,
}

/// One class of identical subsystems and its certificate.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassEntry {
    /// FNV-1a 64 of (in-degree, parameter bits), hex.
    pub key: String,
    /// The subsystem the certificate was synthesised for.
    pub representative: usize,
    /// Number of subsystems in the class.
    pub members: usize,
    /// The class's `smallgain csbc --json` report (docs/csbc-schema.md).
    pub report: SynthesisReport,
    /// Why the class has no solved report (its job failed after its retries, or the run was
    /// interrupted; the report is then `no_certificate`, bound 1). Absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// A robust class's parameter box: the certificate holds for every parameter value in it,
    /// and every member's parameters lie in it (`verify` re-proves both). Absent for exact
    /// classes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter_box: Option<smallgain_barrier::robust::ParameterBox>,
    /// The class's bound broken down (form, degrees, `η/β`, drift and tail terms), derived
    /// from `report` (`verify` recomputes it). Absent in spec reports' class entries.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakdown: Option<super::Breakdown>,
    /// How the run spent the class's synthesis effort: its passes, the one that won, why it
    /// stopped (not a claim). Absent for robust classes, in spec reports' class entries and in
    /// reports written before the effort scheduler (the field is optional within schema 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<super::ClassEffort>,
}

/// Whether every job of the run was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Every job solved.
    Complete,
    /// Some jobs failed after their retries (exit 1).
    Incomplete,
    /// Interrupted (exit 130).
    Partial,
}

impl std::fmt::Display for Status {
    /// The word the report writes: `complete`, `incomplete` or `partial`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::Complete => "complete",
            Status::Incomplete => "incomplete",
            Status::Partial => "partial",
        })
    }
}

/// Which executor ran the jobs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Executor {
    /// `--in-process`.
    #[serde(rename = "in-process")]
    InProcess,
    /// The worker processes.
    #[serde(rename = "workers")]
    Workers,
}

/// How the jobs were executed (not part of the result: differs between executors).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Execution {
    /// The executor.
    pub executor: Executor,
    /// Jobs (one per class).
    pub jobs: usize,
    /// Jobs the executor solved (sent to it, and neither failed nor interrupted).
    pub solved: usize,
    /// Jobs answered from the cache.
    pub from_cache: usize,
    /// Jobs that failed after their retries.
    pub failed: usize,
    /// Jobs not run because of an interruption.
    pub interrupted: usize,
    /// Results from a worker or the cache that failed their re-proof and were discarded.
    pub rejected: Vec<RejectedResult>,
    /// Answers from a worker or the cache without a verified certificate ("no certificate",
    /// or a certificate the sender itself could not verify): nothing to re-prove, accepted
    /// with the trivial bound 1 and listed here (`reason`: the sender's).
    pub declined: Vec<RejectedResult>,
}

/// A result from outside this process that failed its re-proof: discarded, the job solved again
/// (a cache entry by the executor, a worker's answer in-process).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RejectedResult {
    /// The job's index in the batch it belonged to (the run's jobs, or a small-gain round's).
    pub job: usize,
    /// The job's subsystem (its class representative).
    pub subsystem: usize,
    /// The job's key (SHA-256 of its canonical bytes).
    pub key: String,
    /// Where the result came from.
    pub source: ResultSource,
    /// Why it was rejected.
    pub reason: String,
}

/// Where a result that is re-proved came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResultSource {
    /// A worker process (or another executor outside this process).
    Worker,
    /// The `--cache` directory.
    Cache,
}

impl std::fmt::Display for ResultSource {
    /// `worker` or `cache`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ResultSource::Worker => "worker",
            ResultSource::Cache => "cache",
        })
    }
}

/// One worker slot's statistics (a slot keeps its index over replacements).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Worker {
    /// Slot index; pinned to the index-th allowed core.
    pub index: usize,
    /// Process ids, one per generation (later ones: replacements).
    pub pids: Vec<u32>,
    /// The core it pinned itself to (`null`: not pinned).
    pub core: Option<u32>,
    /// Results it delivered that were counted.
    pub jobs_done: usize,
    /// Decode + solve + encode, as the worker timed it.
    #[serde(deserialize_with = "super::nullable_f64")]
    pub busy_seconds: f64,
    /// `jobs_done / busy_seconds`.
    #[serde(deserialize_with = "super::nullable_f64")]
    pub jobs_per_second: f64,
    /// Mean request + response delivery time (`null` when it did no job).
    #[serde(deserialize_with = "super::nullable_f64")]
    pub mean_ipc_latency_seconds: f64,
    /// Replacements spawned for this slot.
    pub restarts: u32,
    /// Seconds since the run started of each of its results (the throughput plot).
    pub completions: Vec<f64>,
    /// `run --nats`: the host of this entry's agent (one entry per agent, `pids` the agent's);
    /// `null` for a local worker.
    #[serde(default)]
    pub host: Option<String>,
    /// `run --nats`: the agent's local worker processes; `null` for a local worker.
    #[serde(default)]
    pub agent_workers: Option<u32>,
}
