//! What `run --plots` and `simulate` share for a safety report: the class controllers, a
//! closed-loop Monte Carlo, the bound-versus-horizon curve (Theorem 3.3 recomputed for every
//! horizon), and the plots written next to the report. Reading the report back is
//! [`crate::report::load`]; the spec report's simulation is [`crate::spec_simulate`].

pub use crate::report::load::{class_of, load_report, representative, Loaded};
use crate::report::plots;
use crate::report::simulation::{HorizonPoint, SimulationSummary};
use anyhow::anyhow;
use smallgain_barrier::{CertifiedEvent, CsbcProblem, SubsystemJob, SynthesisOutcome};
use smallgain_compose::lower_bound_by_horizon;
use smallgain_model::Case;
use smallgain_poly::parse_expr;
use smallgain_simulate::{
    clopper_pearson, monte_carlo, Adversary, ClassFeedback, ClosedLoop, InitialSampler, Outcome,
    SafetyMonitor, Score, Settings,
};
use std::path::{Path, PathBuf};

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
                if certificate.method != smallgain_barrier::CertificateMethod::Tube =>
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
            "internal inputs bound to the in-neighbours' outputs ({:?} topology)",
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
            "a run satisfies the task iff no observation x(k), k = 0..{} (the paper's [0, T_d)), \
             is in an unsafe region ({}) {}",
            l.case.safety.horizon.saturating_sub(1),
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

/// Writes the plots next to the report: trajectories (from `out`'s recorded runs), bound
/// versus horizon (with the empirical points of `summary`), per-worker throughput (if the
/// report has a `workers` section). Returns the files written and notes on skipped plots.
pub fn write_plots(
    dir: &Path,
    l: &Loaded,
    out: &Outcome,
    summary: Option<&SimulationSummary>,
) -> anyhow::Result<(Vec<PathBuf>, Vec<String>)> {
    let mut files = Vec::new();
    let mut notes = Vec::new();
    let case = &l.case;
    let state = case.subsystem.states[0].clone();
    let bands = bands(case, &state);
    let values: Vec<Vec<f64>> = out
        .trajectories
        .iter()
        .map(|t| t.iter().map(|x| x[0]).collect())
        .collect();
    let (lo, hi) = y_range(case, &state, &values);
    files.extend(plots::trajectories(
        &dir.join("trajectories"),
        &plots::Trajectories {
            title: format!(
                "subsystem {} of {}, {} noise realisations",
                representative(l),
                case.network.count,
                values.len()
            ),
            state: state.clone(),
            values,
            bands,
            y_range: (lo, hi),
        },
    )?);
    let certified = lower_bound_by_horizon(case, &l.classes, &l.reports);
    let empirical = summary
        .map(|s| {
            s.by_horizon
                .iter()
                .filter_map(|p| Some((p.horizon, p.empirical?, p.ci95?.0, p.ci95?.1)))
                .collect()
        })
        .unwrap_or_default();
    files.extend(plots::bound_curve(
        &dir.join("bound"),
        &plots::BoundCurve {
            title: format!("P(safe) vs horizon, {} subsystems", case.network.count),
            certified,
            empirical,
        },
    )?);
    match workers(l) {
        Some(w) if !w.is_empty() => files.extend(plots::throughput(
            &dir.join("throughput"),
            &plots::Throughput::of_workers(w),
        )?),
        _ => notes.push(
            "per-worker throughput: not plotted — the report has no `workers` section (the run \
             was in-process)"
                .to_string(),
        ),
    }
    Ok((files, notes))
}

/// The intervals of region `name` on the plotted state's axis.
fn interval_of(case: &Case, state: &str, name: &str) -> Vec<(f64, f64)> {
    case.regions
        .iter()
        .filter(|r| r.name == name)
        .flat_map(|r| r.set.boxes.iter().filter_map(|b| b.get(state)))
        .map(|i| (i.lo, i.hi))
        .collect()
}

/// The shaded bands of the trajectory plot: the initial region, then the unsafe ones.
fn bands(case: &Case, state: &str) -> Vec<plots::Band> {
    let mut bands = Vec::new();
    for (lo, hi) in interval_of(case, state, &case.safety.initial) {
        bands.push(plots::Band {
            lo,
            hi,
            label: format!("initial {}", case.safety.initial),
            unsafe_region: false,
        });
    }
    for u in &case.safety.unsafe_regions {
        for (lo, hi) in interval_of(case, state, u) {
            bands.push(plots::Band {
                lo,
                hi,
                label: format!("unsafe {u}"),
                unsafe_region: true,
            });
        }
    }
    bands
}

/// The trajectory plot's vertical range: the state set, zoomed on the safe gap around the
/// initial region (up to the nearest unsafe boundaries) and the trajectories, padded.
fn y_range(case: &Case, state: &str, values: &[Vec<f64>]) -> (f64, f64) {
    let xs: Vec<_> = case
        .subsystem
        .state_set
        .boxes
        .iter()
        .filter_map(|b| b.get(state))
        .collect();
    let mut lo = xs.iter().map(|i| i.lo).fold(f64::INFINITY, f64::min);
    let mut hi = xs.iter().map(|i| i.hi).fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        lo = values
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min);
        hi = values
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
    }
    let init = interval_of(case, state, &case.safety.initial);
    if let (Some(ilo), Some(ihi)) = (
        init.iter().map(|b| b.0).reduce(f64::min),
        init.iter().map(|b| b.1).reduce(f64::max),
    ) {
        let unsafe_ivs: Vec<(f64, f64)> = case
            .safety
            .unsafe_regions
            .iter()
            .flat_map(|u| interval_of(case, state, u))
            .collect();
        let below = unsafe_ivs
            .iter()
            .filter(|u| u.1 <= ilo)
            .map(|u| u.1)
            .fold(ilo, |a, b| if a == ilo { b } else { a.max(b) });
        let above = unsafe_ivs
            .iter()
            .filter(|u| u.0 >= ihi)
            .map(|u| u.0)
            .fold(ihi, |a, b| if a == ihi { b } else { a.min(b) });
        let tmin = values.iter().flatten().copied().fold(below, f64::min);
        let tmax = values.iter().flatten().copied().fold(above, f64::max);
        let pad = 0.15 * (tmax - tmin).max(1e-9);
        lo = (tmin - pad).max(lo);
        hi = (tmax + pad).min(hi);
    }
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        hi = lo + 1.0;
    }
    (lo, hi)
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
/// also the plots.
pub fn write_evidence(
    dir: &Path,
    l: &Loaded,
    outcome: Option<&smallgain_simulate::Outcome>,
    summary: Option<&SimulationSummary>,
    latex: bool,
) -> anyhow::Result<Vec<String>> {
    let mut written = Vec::new();
    let mut notes = Vec::new();
    if let Some(out) = outcome {
        let (files, n) = write_plots(dir, l, out, summary)?;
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
