//! `smallgain simulate` on a spec report: the whole network under the synthesised hybrid
//! (switching) controller, every initial label separately, against that label's Corollary 5.8
//! bound. A run from label `p` starts with every subsystem uniform in `p`'s region; it
//! satisfies the specification iff no non-empty prefix of `L(x(0)), …, L(x(M − 1))` is
//! accepted by `A^c` and no subsystem leaves the state set.

use crate::report::json_string;
use crate::report::load::{class_of, representative, Loaded};
use crate::report::schema::{ClassEntry, SpecReport};
use crate::report::simulation::{LabelSimulation, SpecSimulationSummary};
use anyhow::{anyhow, Context};
use smallgain_barrier::SynthesisOutcome;
use smallgain_compose::spec_bound::plan;
use smallgain_poly::parse_expr;
use smallgain_simulate::{
    clopper_pearson, monte_carlo, ClassFeedback, ClosedLoop, DfaMonitor, InitialSampler,
    NetworkLabeller, Settings, SwitchingFeedback,
};
use smallgain_spec::HybridController;

fn laws(texts: &[String], what: &str) -> anyhow::Result<Vec<smallgain_poly::Expr>> {
    texts
        .iter()
        .map(|t| parse_expr(t).map_err(|e| anyhow!("{what}: controller `{t}`: {e}")))
        .collect()
}

/// Partition set `k`'s class laws: each class's synthesised controller, the case file's
/// (`fallback_texts`) where a class has no certificate.
fn set_laws(
    l: &Loaded,
    k: usize,
    classes: &[ClassEntry],
    fallback_texts: Option<&[String]>,
    notes: &mut Vec<String>,
) -> anyhow::Result<Vec<Vec<smallgain_poly::Expr>>> {
    let mut set_laws = Vec::new();
    for (j, (entry, c)) in classes.iter().zip(&l.classes).enumerate() {
        if entry.key != c.key {
            return Err(anyhow!(
                "spec.partition_sets[{k}].classes[{j}].key: expected {} (recomputed from \
                 the case), found {}",
                c.key,
                json_string(&entry.key)
            ));
        }
        let texts = match &entry.report.outcome {
            SynthesisOutcome::Verified { certificate } => certificate.controller_text.clone(),
            SynthesisOutcome::Unverified { certificate, .. } => {
                notes.push(format!(
                    "partition set {k} class {j}: its certificate FAILED verification; the \
                     simulation uses its (unverified) controller"
                ));
                certificate.controller_text.to_vec()
            }
            SynthesisOutcome::NoCertificate { reason } => match fallback_texts {
                Some(t) => {
                    notes.push(format!(
                        "partition set {k} class {j}: no certificate ({reason}); the \
                         simulation uses the case file's controller"
                    ));
                    t.to_vec()
                }
                None => {
                    return Err(anyhow!(
                        "partition set {k} class {j} has no certificate ({reason}) and the \
                         case gives no controller: nothing to simulate"
                    ))
                }
            },
        };
        set_laws.push(laws(&texts, &format!("partition set {k} class {j}"))?);
    }
    Ok(set_laws)
}

/// The hybrid controller of the report: per partition set, every class's synthesised law;
/// the case file's controller where a class or a switching state has none.
fn hybrid(
    l: &Loaded,
    r: &SpecReport,
    p: &smallgain_compose::spec_bound::SpecPlan,
    notes: &mut Vec<String>,
) -> anyhow::Result<HybridController<ClassFeedback>> {
    let parts = &r.spec.partition_sets;
    if parts.len() != p.partitions.len() {
        return Err(anyhow!(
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
        if part.q != *q || part.q1 != *q1 {
            return Err(anyhow!(
                "spec.partition_sets[{k}]: expected γ({q}, {q1}) (recomputed from the case), \
                 found γ({}, {})",
                json_string(&part.q),
                json_string(&part.q1)
            ));
        }
        let classes = &part.classes;
        if classes.len() != l.classes.len() {
            notes.push(format!(
                "partition set {k} γ({q}, {q1}): no certificates ({}); its mode uses the case \
                 file's controller",
                part.not_posed.as_deref().unwrap_or("no classes stored")
            ));
            per_set.push(None);
            continue;
        }
        let set_laws = set_laws(l, k, &part.classes, fallback_texts.as_deref(), notes)?;
        let fb = ClassFeedback::new(states, members.clone(), &set_laws)?;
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
            Some(ClassFeedback::new(states, members.clone(), &all)?)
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

/// How the spec experiment is set up (the first lines of `method`).
fn method_notes(l: &Loaded, spec: &smallgain_model::SpecTask) -> Vec<String> {
    vec![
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
    ]
}

/// Simulates every initial label of the report's spec (`runs` runs each, seed `seed`).
pub fn simulate_spec(
    l: &Loaded,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
) -> anyhow::Result<SpecSimulationSummary> {
    let spec = l.case.spec.as_ref().context("the case has no [spec]")?;
    let r = l
        .report
        .as_spec()
        .context("the report has no `spec` section")?;
    let p = plan(spec);
    let mut method = method_notes(l, spec);
    let hc = hybrid(l, r, &p, &mut method)?;
    let net = ClosedLoop::from_case_real(&l.case)?;
    let labeller = NetworkLabeller::new(
        &l.case,
        &p.complement,
        &net.parameter_names,
        net.parameters.clone(),
    )?;
    let ctl = SwitchingFeedback::new(hc, labeller);
    let mon = DfaMonitor::new(
        &l.case,
        p.complement.clone(),
        spec.horizon,
        &net.parameter_names,
        net.parameters.clone(),
    )?;
    let stored = &r.spec.initial_labels;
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
            .find(|e| e.label == *name)
            .map(|e| e.lower_bound)
            .ok_or_else(|| {
                anyhow!("field `spec.initial_labels`: no lower bound for initial label `{name}`")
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
        let out = monte_carlo(&net, &ctl, &mon, &init, &settings)?;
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
        return Err(anyhow!(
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
