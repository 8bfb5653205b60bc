//! What `run --plots` and `simulate` share: a report read back with its embedded case, the
//! class controllers, a closed-loop Monte Carlo, the bound-versus-horizon curve, and the plots
//! written next to the report.

use crate::case_input::{EMBEDDED_NAME, EMBEDDED_ROOM};
use crate::plots;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use smallgain_barrier::{SynthesisOutcome, SynthesisReport};
use smallgain_compose::{classes, lower_bound_by_horizon, Class};
use smallgain_model::{case_file, Case};
use smallgain_poly::parse_expr;
use smallgain_simulate::{
    clopper_pearson, monte_carlo, ClassFeedback, ClosedLoop, InitialSampler, Outcome,
    SafetyMonitor, Settings,
};
use std::path::{Path, PathBuf};

/// A report read back, with the case it was computed for.
pub struct Loaded {
    /// The report as JSON.
    pub value: Value,
    /// The case (from `case_source`, else from the `case` path).
    pub case: Case,
    /// Classes, recomputed from the case.
    pub classes: Vec<Class>,
    /// The classes' synthesis reports (empty for a spec report).
    pub reports: Vec<SynthesisReport>,
}

/// Reads `file` (a `report.json`). Errors are input errors, with the file and field.
pub fn load_report(file: &Path) -> Result<Loaded, String> {
    let text = std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let value: Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: not JSON: {e}", file.display()))?;
    if value["schema"] != "smallgain-report/0" {
        return Err(format!(
            "{}: field `schema`: expected \"smallgain-report/0\", found {}",
            file.display(),
            value["schema"]
        ));
    }
    let name = value["case"].as_str().unwrap_or(EMBEDDED_NAME).to_string();
    let case = match value["case_source"].as_str() {
        // Parsed under the original case path, so files it names resolve as when the report
        // was made.
        Some(src) => case_file::parse(src, &name),
        None if name == EMBEDDED_NAME => case_file::parse(EMBEDDED_ROOM, EMBEDDED_NAME),
        None => case_file::load(Path::new(&name)),
    }
    .map_err(|e| e.to_string())?;
    let classes = classes(&case).map_err(|e| format!("network: {e}"))?;
    if case.spec.is_some() {
        // A spec report: the certificates live in `spec.partition_sets[*].classes`
        // (read by `crate::spec_simulate`).
        return Ok(Loaded {
            value,
            case,
            classes,
            reports: Vec::new(),
        });
    }
    let stored = value["classes"]
        .as_array()
        .ok_or_else(|| format!("{}: field `classes`: expected an array", file.display()))?;
    if stored.len() != classes.len() {
        return Err(format!(
            "{}: field `classes`: {} entries, but the case has {} classes",
            file.display(),
            stored.len(),
            classes.len()
        ));
    }
    let mut reports = Vec::with_capacity(stored.len());
    for (k, (entry, c)) in stored.iter().zip(&classes).enumerate() {
        if entry["key"] != c.key.as_str() {
            return Err(format!(
                "{}: classes[{k}].key: expected {} (recomputed from the case), found {}",
                file.display(),
                c.key,
                entry["key"]
            ));
        }
        let r: SynthesisReport = serde_json::from_value(entry["report"].clone())
            .map_err(|e| format!("{}: classes[{k}].report: {e}", file.display()))?;
        reports.push(r);
    }
    Ok(Loaded {
        value,
        case,
        classes,
        reports,
    })
}

/// Subsystem `i`'s class, for every subsystem.
pub fn class_of(classes: &[Class], n: usize) -> Vec<usize> {
    let mut out = vec![0; n];
    for (k, c) in classes.iter().enumerate() {
        for &i in &c.members {
            out[i] = k;
        }
    }
    out
}

/// The synthesised controllers, one per class, plus notes on classes that had to fall back
/// to the case file's controller.
pub fn controllers(l: &Loaded) -> Result<(ClassFeedback, Vec<String>), String> {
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
                    return Err(format!(
                        "class {k} has no certificate ({reason}) and the case gives no \
                         controller: nothing to simulate"
                    ))
                }
            },
        };
        let exprs = texts
            .iter()
            .map(|t| parse_expr(t).map_err(|e| format!("class {k}: controller `{t}`: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        laws.push(exprs);
    }
    let fb = ClassFeedback::new(
        &l.case.subsystem.states,
        class_of(&l.classes, l.case.network.count),
        &laws,
    )
    .map_err(|e| e.to_string())?;
    Ok((fb, notes))
}

/// Runs the closed-loop Monte Carlo for the report's case.
pub fn simulate(
    l: &Loaded,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
) -> Result<(Outcome, Vec<String>), String> {
    let (ctl, notes) = controllers(l)?;
    let net = ClosedLoop::from_case(&l.case).map_err(|e| e.to_string())?;
    let mon = SafetyMonitor::from_case(&l.case, &net.parameter_names, net.parameters.clone())
        .map_err(|e| e.to_string())?;
    let init = InitialSampler::from_case(&l.case, &net.parameter_names, net.parameters.clone())
        .map_err(|e| e.to_string())?;
    let settings = Settings {
        runs,
        seed,
        record_subsystem: representative(l),
        record_runs: 10,
        threads,
    };
    let out = monte_carlo(&net, &ctl, &mon, &init, &settings).map_err(|e| e.to_string())?;
    Ok((out, notes))
}

/// The subsystem whose trajectories are plotted: the representative of the largest class.
pub fn representative(l: &Loaded) -> usize {
    l.classes
        .iter()
        .max_by_key(|c| c.members.len())
        .map_or(0, |c| c.representative)
}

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
    /// Runs first violated at `x(k)`, `k = 0..=T_d`.
    pub first_violation: Vec<u64>,
    /// Bound and empirical probability for every horizon.
    pub by_horizon: Vec<HorizonPoint>,
    /// How the experiment was set up (initial states, uncertain parameters, controllers).
    pub method: Vec<String>,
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
             is in an unsafe region ({}) and no subsystem leaves the state set X",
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
                .join(", ")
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
    let certified = l.value["lower_bound"].as_f64().unwrap_or(0.0);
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
) -> Result<(Vec<PathBuf>, Vec<String>), String> {
    let mut files = Vec::new();
    let mut notes = Vec::new();
    let case = &l.case;
    let state = case.subsystem.states[0].clone();
    let interval_of = |name: &str| -> Vec<(f64, f64)> {
        case.regions
            .iter()
            .filter(|r| r.name == name)
            .flat_map(|r| r.set.boxes.iter().filter_map(|b| b.get(&state)))
            .map(|i| (i.lo, i.hi))
            .collect()
    };
    let mut bands = Vec::new();
    for (lo, hi) in interval_of(&case.safety.initial) {
        bands.push(plots::Band {
            lo,
            hi,
            label: format!("initial {}", case.safety.initial),
            unsafe_region: false,
        });
    }
    for u in &case.safety.unsafe_regions {
        for (lo, hi) in interval_of(u) {
            bands.push(plots::Band {
                lo,
                hi,
                label: format!("unsafe {u}"),
                unsafe_region: true,
            });
        }
    }
    let xs: Vec<_> = case
        .subsystem
        .state_set
        .boxes
        .iter()
        .filter_map(|b| b.get(&state))
        .collect();
    let mut lo = xs.iter().map(|i| i.lo).fold(f64::INFINITY, f64::min);
    let mut hi = xs.iter().map(|i| i.hi).fold(f64::NEG_INFINITY, f64::max);
    let values: Vec<Vec<f64>> = out
        .trajectories
        .iter()
        .map(|t| t.iter().map(|x| x[0]).collect())
        .collect();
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
    // Zoom on what matters: the safe gap around the initial region (up to the nearest unsafe
    // boundaries) and the trajectories, padded, inside X.
    let init = interval_of(&case.safety.initial);
    if let (Some(ilo), Some(ihi)) = (
        init.iter().map(|b| b.0).reduce(f64::min),
        init.iter().map(|b| b.1).reduce(f64::max),
    ) {
        let unsafe_ivs: Vec<(f64, f64)> = case
            .safety
            .unsafe_regions
            .iter()
            .flat_map(|u| interval_of(u))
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
    match workers(&l.value) {
        Some(w) if !w.is_empty() => files.extend(plots::throughput(
            &dir.join("throughput"),
            &plots::Throughput {
                title: format!("jobs completed per worker ({} workers)", w.len()),
                workers: w,
            },
        )?),
        _ => notes.push(
            "per-worker throughput: not plotted — the report has no `workers` section (the run \
             was in-process)"
                .to_string(),
        ),
    }
    Ok((files, notes))
}

/// `report.workers[*]`: `(index, completions)`, if present and well-formed.
pub fn workers(v: &Value) -> Option<Vec<(usize, Vec<f64>)>> {
    let arr = v.get("workers")?.as_array()?;
    arr.iter()
        .map(|w| {
            let index = w.get("index")?.as_u64()? as usize;
            let times = w
                .get("completions")?
                .as_array()?
                .iter()
                .map(Value::as_f64)
                .collect::<Option<Vec<f64>>>()?;
            Some((index, times))
        })
        .collect()
}
