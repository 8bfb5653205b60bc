//! What `run --plots` and `simulate` share for a safety report: the class controllers, a
//! closed-loop Monte Carlo, the bound-versus-horizon curve (Theorem 3.3 recomputed for every
//! horizon), and the plots written next to the report. Reading the report back is
//! [`crate::report::load`]; the spec report's simulation is [`crate::spec_simulate`].

pub use crate::report::load::{class_of, load_report, representative, Loaded};
use crate::report::simulation::{HorizonPoint, SimulationSummary};
use anyhow::anyhow;
use smallgain_barrier::{CertifiedEvent, CsbcProblem, SubsystemJob, SynthesisOutcome};
use smallgain_compose::lower_bound_by_horizon;
use smallgain_poly::parse_expr;
use smallgain_simulate::{
    clopper_pearson, monte_carlo, Adversary, ClassFeedback, ClosedLoop, InitialSampler, Outcome,
    SafetyMonitor, Score, Settings,
};
use std::path::Path;

/// The synthesised controllers, one per class, plus notes on classes that had to fall back
/// to the case file's controller.
pub fn controllers(l: &Loaded) -> anyhow::Result<(ClassFeedback, Vec<String>)> {
    let mut laws = Vec::new();
    let mut notes = Vec::new();
    for (k, r) in l.reports.iter().enumerate() {
        let texts: Vec<String> = match &r.outcome {
            SynthesisOutcome::Verified { certificate } => certificate.controller_text.clone(),
            SynthesisOutcome::Unverified { certificate, .. } => {
                notes.push(format!(
                    "class {k}: its certificate FAILED verification; the simulation uses its \
                     (unverified) controller"
                ));
                certificate.controller_text.clone()
            }
            SynthesisOutcome::NoCertificate { reason } => match &l.case.synthesis.controller_text {
                Some(t) => {
                    notes.push(format!(
                        "class {k}: no certificate ({reason}); the simulation uses the case \
                         file's controller"
                    ));
                    t.clone()
                }
                None => {
                    return Err(anyhow!(
                        "class {k} has no certificate ({reason}) and the case gives no \
                         controller: nothing to simulate"
                    ))
                }
            },
        };
        let exprs = texts
            .iter()
            .map(|t| parse_expr(t).map_err(|e| anyhow!("class {k}: controller `{t}`: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        laws.push(exprs);
    }
    let fb = ClassFeedback::new(
        &l.case.subsystem.states,
        class_of(&l.classes, l.case.network.count),
        &laws,
    )?;
    Ok((fb, notes))
}

/// Which model the Monte Carlo runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SimModel {
    /// The case's `[simulation]` model when it has one, else the certified model.
    #[default]
    Real,
    /// The certified model with the internal inputs and uncertain parameters chosen by the
    /// adversary of `simulate --adversarial` (worst corner of `W × D` for the certificate).
    Adversarial,
}

/// The sentence saying which model was simulated.
pub fn model_note(l: &Loaded, model: SimModel) -> String {
    match (model, &l.case.simulation) {
        (SimModel::Adversarial, _) => "model simulated: the CERTIFIED model, adversarial: every \
            step each subsystem's internal inputs and uncertain parameters take the corner of W × D \
            that maximises its class barrier at the noise-free successor (a stress test the \
            certificate covers)"
            .into(),
        (SimModel::Real, Some(s)) => format!(
            "model simulated: the case's [simulation] model (the true closed loop: {}), not the \
             certified model",
            s.dynamics_text.join("; ")
        ),
        (SimModel::Real, None) => "model simulated: the certified model (the case has no \
            [simulation] section)"
            .into(),
    }
}

/// Runs the closed-loop Monte Carlo for the report's case (the real model, [`SimModel::Real`]).
pub fn simulate(
    l: &Loaded,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
) -> anyhow::Result<(Outcome, Vec<String>)> {
    simulate_model(l, runs, seed, threads, SimModel::Real)
}

/// The adversary of [`SimModel::Adversarial`]: per class its `W` (from its job's problem; an
/// input fed by no neighbour sits at its `unconnected` value) and its barrier.
fn adversary(l: &Loaded) -> anyhow::Result<Adversary> {
    let case = &l.case;
    let t = &case.subsystem;
    let mut w = Vec::new();
    let mut score = Vec::new();
    for (k, c) in l.classes.iter().enumerate() {
        let job = SubsystemJob::from_case(case, c.representative, &Default::default());
        let p = CsbcProblem::from_case_expr(&job.case, 0).map_err(|e| anyhow!("class {k}: {e}"))?;
        let fixed = match t.unconnected {
            Some(smallgain_model::Unconnected::Value(v)) => Some(v),
            _ => None,
        };
        let ranges = t
            .internal_inputs
            .iter()
            .map(|n| match p.w_box.bounds.iter().find(|b| &b.0 == n) {
                Some(b) => Ok((b.1, b.2)),
                None => fixed
                    .map(|v| (v, v))
                    .ok_or_else(|| anyhow!("class {k}: internal input `{n}` has no range")),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        w.push(ranges);
        let barrier = match l.reports.get(k).map(|r| &r.outcome) {
            Some(SynthesisOutcome::Verified { certificate })
                if certificate.method.has_barrier() =>
            {
                Some(parse_expr(&certificate.barrier_text)?)
            }
            _ => None,
        };
        score.push(match barrier {
            Some(b) => Score::barrier(&b, &t.states)?,
            None => Score::Distance(
                p.x_box
                    .bounds
                    .iter()
                    .map(|b| (0.5 * (b.1 + b.2), 0.5 * (b.2 - b.1)))
                    .collect(),
            ),
        });
    }
    Ok(Adversary {
        class_of: class_of(&l.classes, case.network.count),
        w,
        score,
    })
}

/// Runs the closed-loop Monte Carlo for the report's case with the chosen model.
pub fn simulate_model(
    l: &Loaded,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
    model: SimModel,
) -> anyhow::Result<(Outcome, Vec<String>)> {
    let (ctl, mut notes) = controllers(l)?;
    notes.insert(0, model_note(l, model));
    let net = match model {
        SimModel::Real => ClosedLoop::from_case_real(&l.case)?,
        SimModel::Adversarial => ClosedLoop::from_case(&l.case)?.with_adversary(adversary(l)?)?,
    };
    let mon = SafetyMonitor::from_case(&l.case, &net.parameter_names, net.parameters.clone())?
        .with_exit_violation(certified_event(l) == CertifiedEvent::ReachUnsafeOrLeaveStateSet);
    let init = InitialSampler::from_case(&l.case, &net.parameter_names, net.parameters.clone())?;
    let settings = Settings {
        runs,
        seed,
        record_subsystem: representative(l),
        record_runs: 10,
        threads,
    };
    let out = monte_carlo(&net, &ctl, &mon, &init, &settings)?;
    Ok((out, notes))
}

/// The event the report's bound covers at leaving `X` (what the simulation judges).
pub fn certified_event(l: &Loaded) -> CertifiedEvent {
    match &l.report {
        crate::report::schema::Report::Safety(r) => r.bound.certified_event,
        crate::report::schema::Report::Spec(_) => CertifiedEvent::ReachUnsafeOrLeaveStateSet,
    }
}

/// How the simulation draws what the model leaves open.
pub fn method_notes(l: &Loaded) -> Vec<String> {
    let coupling = if l.case.subsystem.internal_inputs.is_empty() {
        "no internal inputs: the model couples the subsystems only through what it abstracts \
         (e.g. uncertain parameters), so the runs simulate exactly that model"
            .to_string()
    } else {
        format!(
            "internal inputs bound to the in-neighbours' outputs ({} topology)",
            l.case.network.topology
        )
    };
    let mut m = vec![
        format!(
            "the full network: {} subsystems, {coupling}, per-subsystem parameters",
            l.case.network.count
        ),
        format!(
            "initial states: every subsystem independently uniform in region `{}` (within the \
             state set)",
            l.case.safety.initial
        ),
        "noise: the model's distributions, independent across subsystems and time".to_string(),
        format!(
            "a run satisfies the task iff no observation x(k), k = 0..{} (T_d transitions, the \
             last state included: the event Theorem 3.3 bounds), is in an unsafe region ({}) {}",
            l.case.safety.horizon,
            l.case
                .safety
                .unsafe_regions
                .iter()
                .map(|r| {
                    let q = l
                        .case
                        .regions
                        .iter()
                        .find(|x| &x.name == r)
                        .map(|x| format!("{:?}", x.quantifier).to_lowercase())
                        .unwrap_or_default();
                    format!("{r}: {q}")
                })
                .collect::<Vec<_>>()
                .join(", "),
            match certified_event(l) {
                CertifiedEvent::ReachUnsafeOrLeaveStateSet => {
                    "and no subsystem leaves the state set X (the certified event: reach the \
                     unsafe set or leave X)"
                }
                _ => {
                    "before some subsystem leaves the state set X (the certified event: reach \
                     the unsafe set before leaving X; a run that leaves X first is stopped \
                     there and is not a violation)"
                }
            }
        ),
        "each run draws from its own ChaCha8 stream seeded by (seed, run): results do not \
         depend on the thread count"
            .to_string(),
    ];
    if !l.case.subsystem.uncertain.is_empty() {
        m.push(format!(
            "uncertain parameters ({}): drawn uniformly in their intervals, independently per \
             subsystem and step (the model allows any value at any time; the certificate covers \
             every choice)",
            l.case
                .subsystem
                .uncertain
                .iter()
                .map(|u| format!("{} ∈ [{}, {}]", u.0, u.1.lo, u.1.hi))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    m
}

/// The summary of a Monte Carlo outcome against the report's bounds.
pub fn summarise(l: &Loaded, out: &Outcome, seed: u64, notes: Vec<String>) -> SimulationSummary {
    let certified = l.report.lower_bound();
    let empirical = out.satisfied as f64 / out.runs.max(1) as f64;
    let ci95 = clopper_pearson(out.satisfied, out.runs, 0.05);
    let curve = lower_bound_by_horizon(&l.case, &l.classes, &l.reports);
    let by_horizon = curve
        .iter()
        .map(|&(t, c)| {
            let k = out.satisfied_within(t);
            HorizonPoint {
                horizon: t,
                certified: c,
                empirical: Some(k as f64 / out.runs.max(1) as f64),
                ci95: Some(clopper_pearson(k, out.runs, 0.05)),
            }
        })
        .collect();
    let mut method = method_notes(l);
    method.extend(notes);
    let certified_event = certified_event(l);
    SimulationSummary {
        schema: "smallgain-simulation/0".into(),
        runs: out.runs,
        seed,
        threads: out.threads,
        seconds: out.seconds,
        subsystems: l.case.network.count,
        horizon: l.case.safety.horizon,
        satisfied: out.satisfied,
        empirical,
        ci95,
        certified_lower_bound: certified,
        soundness_alarm: ci95.1 < certified,
        outside_state_set: out.outside_state_set,
        stopped_at_exit: out.stopped_at_exit,
        certified_event,
        first_violation: out.first_violation.clone(),
        by_horizon,
        method,
    }
}

/// `report.workers[*]`: `(index, completions)`, if the report has a `workers` section.
pub fn workers(l: &Loaded) -> Option<Vec<(usize, Vec<f64>)>> {
    let ws = l.report.as_safety()?.workers.as_ref()?;
    Some(
        ws.iter()
            .map(|w| (w.index, w.completions.clone()))
            .collect(),
    )
}

/// Writes `report.md` (and `tables.tex` with `latex`) next to the report; with `outcome`,
/// also the plots (`crate::figures`, as `plots` says).
pub fn write_evidence(
    dir: &Path,
    l: &Loaded,
    outcome: Option<&smallgain_simulate::Outcome>,
    summary: Option<&SimulationSummary>,
    latex: bool,
    plots: &crate::figures::PlotOptions,
) -> anyhow::Result<Vec<String>> {
    let mut written = Vec::new();
    let mut notes = Vec::new();
    if let Some(out) = outcome {
        let (files, n) = crate::figures::write_plots(dir, l, out, summary, plots)?;
        written.extend(files.iter().map(|f| f.display().to_string()));
        notes = n;
    }
    let md = dir.join("report.md");
    crate::output::write_atomic(
        &md,
        crate::report::md::render(l, summary, dir, &notes).as_bytes(),
    )?;
    written.push(md.display().to_string());
    if latex {
        let tex = dir.join("tables.tex");
        crate::output::write_atomic(&tex, crate::report::latex::tables(l).as_bytes())?;
        written.push(tex.display().to_string());
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    Ok(written)
}
