//! The spec report: a `[spec]` case decomposed into reachability elements (Section 5), one
//! synthesis per (partition set, class), each element's network-level bound at its horizon
//! `T_h`, and Theorem 5.6 / Corollary 5.8 per initial label.

use super::{ClassEntry, Execution, Status, Worker};
use serde::{Deserialize, Serialize};
use smallgain_compose::spec_bound::LabelBound;
use smallgain_model::Network;

/// `DIR/report.json` of a `[spec]` case (docs/report-schema.md, "The `spec` section").
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecReport {
    /// Schema id, [`super::SCHEMA`].
    pub schema: String,
    /// The case file as given on the command line.
    pub case: String,
    /// The network.
    pub network: Network,
    /// The spec's horizon `M`.
    pub horizon: u32,
    /// The worst initial label's Corollary 5.8 lower bound.
    pub lower_bound: f64,
    /// The overall bound.
    pub bound: SpecBound,
    /// Always empty: the certificates live in `spec.partition_sets[*].classes`.
    pub classes: Vec<ClassEntry>,
    /// The decomposition and its bounds.
    pub spec: SpecSection,
    /// Whether every job was solved.
    pub status: Status,
    /// How the jobs were executed.
    pub execution: Execution,
    /// Per-worker statistics (only with worker processes).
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
}

/// The overall bound of a spec report.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecBound {
    /// `1 − lower_bound`.
    pub upper_bound: f64,
    /// The worst initial label's lower bound.
    pub lower_bound: f64,
    /// How it was obtained.
    pub method: String,
}

/// The `spec` section.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecSection {
    /// Where the specification came from (`ltlf: …`, `inline`, `hoa: FILE`, `mona: FILE`).
    pub source: String,
    /// `M`.
    pub horizon: u32,
    /// The labels, `else` last.
    pub alphabet: Vec<String>,
    /// `A^c`, the complement automaton (accepting = `F̄`).
    pub complement: Dfa,
    /// `∪_p R^p_M` over the initial labels (`null`: too many to enumerate).
    pub runs: Option<Vec<Run>>,
    /// The reachability elements `P^p(q)`, deduplicated.
    pub elements: Vec<SpecElement>,
    /// The partition sets `γ(q, q', Δ(q'))`, one synthesis per class each.
    pub partition_sets: Vec<PartitionSet>,
    /// `A^c_s`, the switching automaton.
    pub switching_automaton: SwitchingAutomaton,
    /// Theorem 5.6 / Corollary 5.8 per initial label.
    pub initial_labels: Vec<LabelBound>,
    /// `min_p` of the per-label lower bounds.
    pub lower_bound: f64,
}

/// A deterministic automaton as written in the report.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dfa {
    /// State names.
    pub states: Vec<String>,
    /// The initial state.
    pub initial: String,
    /// The accepting states.
    pub accepting: Vec<String>,
    /// `[from, [labels], to]`, self-loops included.
    pub transitions: Vec<(String, Vec<String>, String)>,
}

/// One accepting run of `A^c` (an element of `R^p_M`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Its states.
    pub states: Vec<String>,
    /// `σ(q)`: per transition, the labels taking it.
    pub word: Vec<Vec<String>>,
    /// Indices into `elements` (empty for runs of length ≤ 2: Remark 5.3, trivial).
    pub elements: Vec<usize>,
}

/// One reachability element `(q, q', q'', T_h)`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecElement {
    /// `q`.
    pub q: String,
    /// `q'`.
    pub q1: String,
    /// `q''`.
    pub q2: String,
    /// `T_h`.
    pub horizon: u32,
    /// Its partition set (index into `partition_sets`).
    pub partition: usize,
    /// `ϰ_{ϑ T_h}`: the network-level bound at `horizon`.
    pub bound: f64,
    /// How it was combined over the subsystems (or why it is 1).
    pub method: String,
}

/// One partition set and its synthesis.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartitionSet {
    /// `q`.
    pub q: String,
    /// `q'`.
    pub q1: String,
    /// `Δ(q')`: the states leaving `q'`.
    pub exits: Vec<String>,
    /// The labels of the initial region.
    pub initial: Vec<String>,
    /// The labels of the target (unsafe) regions.
    pub targets: Vec<String>,
    /// Its elements (indices into `elements`).
    pub elements: Vec<usize>,
    /// The horizon the job was synthesised for (the set's largest `T_h`).
    pub horizon: u32,
    /// Why no task could be posed (then no classes and every element bound is 1).
    pub not_posed: Option<String>,
    /// One certificate per class.
    pub classes: Vec<ClassEntry>,
}

/// `A^c_s` as written in the report.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingAutomaton {
    /// State names.
    pub states: Vec<String>,
    /// The initial state.
    pub initial: String,
    /// The final states.
    pub final_states: Vec<String>,
    /// `[from, label, to]`, self-loops omitted.
    pub transitions: Vec<(String, String, String)>,
    /// Mode state → the partition set whose controller acts there.
    pub modes: Vec<(String, usize)>,
}
