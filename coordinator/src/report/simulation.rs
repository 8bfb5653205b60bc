//! `DIR/simulation.json`: what `smallgain simulate` writes, schema
//! `smallgain-simulation/0` for a safety report and `smallgain-spec-simulation/0` for a spec
//! report (docs/report-schema.md, "Next to the report").

use serde::{Deserialize, Serialize};

/// One horizon of the bound-versus-horizon table.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HorizonPoint {
    /// Horizon `T` (the specification over `k ∈ [0, T)`).
    pub horizon: u32,
    /// Proved lower bound on `P(satisfy over [0, T))`.
    pub certified: f64,
    /// Empirical probability, if simulated.
    pub empirical: Option<f64>,
    /// 95 % Clopper–Pearson interval of the empirical probability.
    pub ci95: Option<(f64, f64)>,
}

/// `DIR/simulation.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimulationSummary {
    /// Schema id.
    pub schema: String,
    /// Runs.
    pub runs: u64,
    /// Seed.
    pub seed: u64,
    /// Threads used.
    pub threads: usize,
    /// Wall-clock seconds of the Monte Carlo.
    pub seconds: f64,
    /// Subsystems per run.
    pub subsystems: usize,
    /// Horizon `T_d`.
    pub horizon: u32,
    /// Runs satisfying the specification over `[0, T_d)`.
    pub satisfied: u64,
    /// `satisfied / runs`.
    pub empirical: f64,
    /// 95 % Clopper–Pearson interval.
    pub ci95: (f64, f64),
    /// The report's proved lower bound.
    pub certified_lower_bound: f64,
    /// The interval's upper end is below the certified bound: a soundness bug.
    pub soundness_alarm: bool,
    /// Violating runs whose first violation was leaving the state set.
    pub outside_state_set: u64,
    /// Runs stopped without a violation when a subsystem left `X` (the certified event is
    /// "reach the unsafe set before leaving `X`").
    #[serde(default)]
    pub stopped_at_exit: u64,
    /// The event judged: the report's certified event.
    #[serde(default)]
    pub certified_event: smallgain_barrier::CertifiedEvent,
    /// Runs first violated at `x(k)`, `k = 0..=T_d`.
    pub first_violation: Vec<u64>,
    /// Bound and empirical probability for every horizon.
    pub by_horizon: Vec<HorizonPoint>,
    /// How the experiment was set up (initial states, uncertain parameters, controllers).
    pub method: Vec<String>,
}

/// One initial label's experiment.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LabelSimulation {
    /// The initial label `p`.
    pub label: String,
    /// Runs.
    pub runs: u64,
    /// Runs whose label word satisfies the specification within the horizon.
    pub satisfied: u64,
    /// `satisfied / runs`.
    pub empirical: f64,
    /// 95 % Clopper–Pearson interval.
    pub ci95: (f64, f64),
    /// The report's Corollary 5.8 lower bound for `p`.
    pub certified_lower_bound: f64,
    /// The interval's upper end is below the certified bound: a soundness bug.
    pub soundness_alarm: bool,
    /// Violating runs whose first violation was leaving the state set.
    pub outside_state_set: u64,
    /// Runs first violated at the label of `x(k)`, `k = 0..M-1` (`M` letters; `x(M)` is not
    /// simulated).
    pub first_violation: Vec<u64>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// `DIR/simulation.json` of a spec report.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpecSimulationSummary {
    /// Schema id (`smallgain-spec-simulation/0`).
    pub schema: String,
    /// The specification's source.
    pub spec: String,
    /// Runs per initial label.
    pub runs: u64,
    /// Seed (the same for every label).
    pub seed: u64,
    /// Threads used.
    pub threads: usize,
    /// Subsystems per run.
    pub subsystems: usize,
    /// Horizon `M`.
    pub horizon: u32,
    /// Per initial label.
    pub labels: Vec<LabelSimulation>,
    /// Some label raised a soundness alarm.
    pub soundness_alarm: bool,
    /// How the experiment was set up, and which controllers act where.
    pub method: Vec<String>,
}
