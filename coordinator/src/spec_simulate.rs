//! `smallgain simulate` on a spec report: the whole network under the synthesised hybrid
//! (switching) controller, every initial label separately, against that label's Corollary 5.8
//! bound. A run from label `p` starts with every subsystem uniform in `p`'s region; it
//! satisfies the specification iff no non-empty prefix of `L(x(0)), …, L(x(M − 1))` is
//! accepted by `A^c` and no subsystem leaves the state set.

use crate::evidence::{class_of, representative, Loaded};
use serde::{Deserialize, Serialize};
use smallgain_barrier::{SynthesisOutcome, SynthesisReport};
use smallgain_compose::spec_bound::plan;
use smallgain_poly::parse_expr;
use smallgain_simulate::{
    clopper_pearson, monte_carlo, ClassFeedback, ClosedLoop, DfaMonitor, InitialSampler,
    NetworkLabeller, Settings, SwitchingFeedback,
};
use smallgain_spec::HybridController;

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
    /// Runs first violated at `x(k)`, `k = 0..=M`.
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

fn laws(texts: &[String], what: &str) -> Result<Vec<smallgain_poly::Expr>, String> {
    texts
        .iter()
        .map(|t| parse_expr(t).map_err(|e| format!("{what}: controller `{t}`: {e}")))
        .collect()
}

/// The hybrid controller of the report: per partition set, every class's synthesised law;
/// the case file's controller where a class or a switching state has none.
fn hybrid(
    l: &Loaded,
    p: &smallgain_compose::spec_bound::SpecPlan,
    notes: &mut Vec<String>,
) -> Result<HybridController<ClassFeedback>, String> {
    let parts = l.value["spec"]["partition_sets"]
        .as_array()
        .ok_or("field `spec.partition_sets`: expected an array")?;
    if parts.len() != p.partitions.len() {
        return Err(format!(
            "field `spec.partition_sets`: {} entries, but the case has {} partition sets",
            parts.len(),
            p.partitions.len()
        ));
    }
    let states = &l.case.subsystem.states;
    let members = class_of(&l.classes, l.case.network.count);
    let fallback_texts = l.case.synthesis.controller_text.clone();
    let mut per_set: Vec<Option<ClassFeedback>> = Vec::new();
    for (k, part) in parts.iter().enumerate() {
        let g = &p.partitions[k];
        let (q, q1) = (&p.complement.states[g.q], &p.complement.states[g.q1]);
        if part["q"] != q.as_str() || part["q1"] != q1.as_str() {
            return Err(format!(
                "spec.partition_sets[{k}]: expected γ({q}, {q1}) (recomputed from the case), \
                 found γ({}, {})",
                part["q"], part["q1"]
            ));
        }
        let classes = part["classes"].as_array().map_or(&[][..], Vec::as_slice);
        if classes.len() != l.classes.len() {
            notes.push(format!(
                "partition set {k} γ({q}, {q1}): no certificates ({}); its mode uses the case \
                 file's controller",
                part["not_posed"].as_str().unwrap_or("no classes stored")
            ));
            per_set.push(None);
            continue;
        }
        let mut set_laws = Vec::new();
        for (j, (entry, c)) in classes.iter().zip(&l.classes).enumerate() {
            if entry["key"] != c.key.as_str() {
                return Err(format!(
                    "spec.partition_sets[{k}].classes[{j}].key: expected {} (recomputed from \
                     the case), found {}",
                    c.key, entry["key"]
                ));
            }
            let r: SynthesisReport = serde_json::from_value(entry["report"].clone())
                .map_err(|e| format!("spec.partition_sets[{k}].classes[{j}].report: {e}"))?;
            let texts = match &r.outcome {
                SynthesisOutcome::Verified { certificate } => certificate.controller_text.clone(),
                SynthesisOutcome::Unverified { certificate, .. } => {
                    notes.push(format!(
                        "partition set {k} class {j}: its certificate FAILED verification; the \
                         simulation uses its (unverified) controller"
                    ));
                    certificate.controller_text.clone()
                }
                SynthesisOutcome::NoCertificate { reason } => match &fallback_texts {
                    Some(t) => {
                        notes.push(format!(
                            "partition set {k} class {j}: no certificate ({reason}); the \
                             simulation uses the case file's controller"
                        ));
                        t.clone()
                    }
                    None => {
                        return Err(format!(
                            "partition set {k} class {j} has no certificate ({reason}) and the \
                             case gives no controller: nothing to simulate"
                        ))
                    }
                },
            };
            set_laws.push(laws(&texts, &format!("partition set {k} class {j}"))?);
        }
        let fb =
            ClassFeedback::new(states, members.clone(), &set_laws).map_err(|e| e.to_string())?;
        per_set.push(Some(fb));
    }
    let fallback = match &fallback_texts {
        Some(t) => {
            notes.push(
                "switching states without a certified controller (the start state, final \
                 states, modes without a certificate) use the case file's controller"
                    .to_string(),
            );
            let law = laws(t, "the case file")?;
            let all = vec![law; l.classes.len().max(1)];
            Some(ClassFeedback::new(states, members.clone(), &all).map_err(|e| e.to_string())?)
        }
        None => {
            notes.push(
                "switching states without a certified controller (the start state, final \
                 states, modes without a certificate) apply zero inputs: the case file gives \
                 no controller"
                    .to_string(),
            );
            None
        }
    };
    Ok(HybridController::new(
        p.switching.clone(),
        |q, q1| {
            p.partitions
                .iter()
                .position(|g| (g.q, g.q1) == (q, q1))
                .and_then(|k| per_set[k].clone())
        },
        fallback,
    ))
}

/// Simulates every initial label of the report's spec (`runs` runs each, seed `seed`).
pub fn simulate_spec(
    l: &Loaded,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
) -> Result<SpecSimulationSummary, String> {
    let spec = l.case.spec.as_ref().ok_or("the case has no [spec]")?;
    let p = plan(spec);
    let mut method = vec![
        format!(
            "the full network: {} subsystems under the hybrid (switching) controller of A^c_s: \
             the label of the network state (first matching region in file order, `all`/`any` \
             over the subsystems, else `else`) drives the switching state, and every subsystem \
             applies its class's law of the partition set whose mode is current",
            l.case.network.count
        ),
        "each initial label is simulated separately: every subsystem independently uniform in \
         the label's region (within the state set)"
            .to_string(),
        format!(
            "a run satisfies the specification iff no non-empty prefix of L(x(0)), …, L(x({})) \
             is accepted by the complement A^c (Theorem 5.6's event) and no subsystem leaves \
             the state set X",
            spec.horizon.saturating_sub(1)
        ),
        "noise: the model's distributions, independent across subsystems and time; uncertain \
         parameters uniform in their intervals per subsystem and step; each run draws from its \
         own ChaCha8 stream seeded by (seed, run)"
            .to_string(),
    ];
    let hc = hybrid(l, &p, &mut method)?;
    let net = ClosedLoop::from_case(&l.case).map_err(|e| e.to_string())?;
    let labeller = NetworkLabeller::new(
        &l.case,
        &p.complement,
        &net.parameter_names,
        net.parameters.clone(),
    )
    .map_err(|e| e.to_string())?;
    let ctl = SwitchingFeedback::new(hc, labeller);
    let mon = DfaMonitor::new(
        &l.case,
        p.complement.clone(),
        spec.horizon,
        &net.parameter_names,
        net.parameters.clone(),
    )
    .map_err(|e| e.to_string())?;
    let stored = l.value["spec"]["initial_labels"]
        .as_array()
        .ok_or("field `spec.initial_labels`: expected an array")?;
    let settings = Settings {
        runs,
        seed,
        record_subsystem: representative(l),
        record_runs: 0,
        threads,
    };
    let mut labels = Vec::new();
    let mut used_threads = 0;
    for name in &spec.initial {
        let certified = stored
            .iter()
            .find(|e| e["label"] == name.as_str())
            .and_then(|e| e["lower_bound"].as_f64())
            .ok_or_else(|| {
                format!("field `spec.initial_labels`: no lower bound for initial label `{name}`")
            })?;
        let mut case = l.case.clone();
        case.safety.initial = name.clone();
        let init =
            match InitialSampler::from_case(&case, &net.parameter_names, net.parameters.clone()) {
                Ok(i) => i,
                Err(e) => {
                    method.push(format!("initial label `{name}`: not simulated ({e})"));
                    continue;
                }
            };
        let out = monte_carlo(&net, &ctl, &mon, &init, &settings).map_err(|e| e.to_string())?;
        used_threads = out.threads;
        let ci95 = clopper_pearson(out.satisfied, out.runs, 0.05);
        labels.push(LabelSimulation {
            label: name.clone(),
            runs: out.runs,
            satisfied: out.satisfied,
            empirical: out.satisfied as f64 / out.runs.max(1) as f64,
            ci95,
            certified_lower_bound: certified,
            soundness_alarm: ci95.1 < certified,
            outside_state_set: out.outside_state_set,
            first_violation: out.first_violation,
            seconds: out.seconds,
        });
    }
    if labels.is_empty() {
        return Err(format!(
            "no initial label of the spec can be sampled: {}",
            method.last().cloned().unwrap_or_default()
        ));
    }
    Ok(SpecSimulationSummary {
        schema: "smallgain-spec-simulation/0".into(),
        spec: spec.source.clone(),
        runs,
        seed,
        threads: used_threads,
        subsystems: l.case.network.count,
        horizon: spec.horizon,
        soundness_alarm: labels.iter().any(|x| x.soundness_alarm),
        labels,
        method,
    })
}
