//! `smallgain run` and `smallgain verify` for a case with a `[spec]`: one synthesis job per
//! (class, partition set), every element's bound at its horizon, Theorem 5.6 / Corollary 5.8
//! per initial label, the `spec` section of report.json (docs/report-schema.md).

use crate::cli::EXIT_INPUT;
use crate::executor::{Executor, InProcess, JobResult};
use serde::{Deserialize, Serialize};
use smallgain_barrier::{CsbcProblem, SubsystemJob, SynthesisReport, SynthesisSettings};
use smallgain_compose::spec_bound::{
    element_bounds, label_bounds, plan, run_elements, task_case, ElementBound, LabelBound, SpecPlan,
};
use smallgain_compose::{classes, Class};
use smallgain_model::{Case, Network};
use smallgain_spec::{Dfa, HybridController, SwitchState};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// `A^c` in the report.
#[derive(Serialize, Deserialize)]
pub struct DfaJson {
    states: Vec<String>,
    initial: String,
    accepting: Vec<String>,
    /// `[from, [labels], to]`, self-loops included.
    transitions: Vec<(String, Vec<String>, String)>,
}

fn dfa_json(d: &Dfa) -> DfaJson {
    let mut transitions = Vec::new();
    for q in 0..d.len() {
        let mut targets: Vec<usize> = d.delta[q].clone();
        targets.sort_unstable();
        targets.dedup();
        for r in targets {
            let labels = d
                .labels(q, r)
                .iter()
                .map(|&a| d.alphabet[a].clone())
                .collect();
            transitions.push((d.states[q].clone(), labels, d.states[r].clone()));
        }
    }
    DfaJson {
        states: d.states.clone(),
        initial: d.states[d.initial].clone(),
        accepting: (0..d.len())
            .filter(|&q| d.accepting[q])
            .map(|q| d.states[q].clone())
            .collect(),
        transitions,
    }
}

/// One run of `R^p_M`.
#[derive(Serialize, Deserialize)]
pub struct RunJson {
    states: Vec<String>,
    /// `σ(q)`: per transition, the labels taking it.
    word: Vec<Vec<String>>,
    /// Indices into `elements` (empty for runs of length ≤ 2: Remark 5.3, trivial).
    elements: Vec<usize>,
}

/// One reachability element.
#[derive(Serialize, Deserialize)]
pub struct ElementJson {
    q: String,
    q1: String,
    q2: String,
    horizon: u32,
    partition: usize,
    /// `ϰ_{ϑ T_h}`: the network-level bound at `horizon`.
    bound: f64,
    method: String,
}

/// One class's certificate for a partition set.
#[derive(Serialize, Deserialize)]
pub struct ClassEntry {
    key: String,
    representative: usize,
    members: usize,
    report: SynthesisReport,
}

/// One partition set and its synthesis.
#[derive(Serialize, Deserialize)]
pub struct PartitionJson {
    q: String,
    q1: String,
    exits: Vec<String>,
    initial: Vec<String>,
    targets: Vec<String>,
    elements: Vec<usize>,
    /// The horizon the job was synthesised for (the set's largest `T_h`).
    horizon: u32,
    /// Why no task could be posed (then no classes and every element bound is 1).
    not_posed: Option<String>,
    classes: Vec<ClassEntry>,
}

/// `A^c_s` in the report.
#[derive(Serialize, Deserialize)]
pub struct SwitchingJson {
    states: Vec<String>,
    initial: String,
    final_states: Vec<String>,
    /// `[from, label, to]`, self-loops omitted.
    transitions: Vec<(String, String, String)>,
    /// Mode state → the partition set whose controller acts there.
    modes: Vec<(String, usize)>,
}

/// The `spec` section of report.json.
#[derive(Serialize, Deserialize)]
pub struct SpecSection {
    source: String,
    horizon: u32,
    alphabet: Vec<String>,
    complement: DfaJson,
    /// `∪_p R^p_M` over the initial labels (`None`: too many to enumerate).
    runs: Option<Vec<RunJson>>,
    elements: Vec<ElementJson>,
    partition_sets: Vec<PartitionJson>,
    switching_automaton: SwitchingJson,
    initial_labels: Vec<LabelBound>,
    /// `min_p` of the per-label lower bounds.
    lower_bound: f64,
}

/// The overall bound of a spec report.
#[derive(Serialize, Deserialize)]
struct SpecBound {
    upper_bound: f64,
    lower_bound: f64,
    method: String,
}

#[derive(Serialize)]
struct Report<'a> {
    schema: &'static str,
    case: &'a str,
    network: &'a Network,
    horizon: u32,
    lower_bound: f64,
    bound: SpecBound,
    classes: Vec<()>,
    spec: SpecSection,
    seconds: f64,
}

fn names(d: &Dfa, ls: &[usize]) -> Vec<String> {
    ls.iter().map(|&l| d.alphabet[l].clone()).collect()
}

fn switching_json(p: &SpecPlan) -> SwitchingJson {
    let c = &p.complement;
    let s = &p.switching;
    let name = |i: usize| s.name(i, c);
    let mut transitions = Vec::new();
    for i in 0..s.states.len() {
        for a in 0..c.alphabet.len() {
            let j = s.step(i, a);
            if j != i {
                transitions.push((name(i), c.alphabet[a].clone(), name(j)));
            }
        }
    }
    // The hybrid controller's mode → partition-set map, as `run` would hand it to a simulator.
    let hc: HybridController<usize> = HybridController::new(
        s.clone(),
        |q, q1| p.partitions.iter().position(|g| (g.q, g.q1) == (q, q1)),
        None,
    );
    let modes = (0..s.states.len())
        .filter(|&i| matches!(s.states[i], SwitchState::Mode { .. }))
        .filter_map(|i| {
            // Entering mode i from any predecessor shows its controller.
            (0..s.states.len())
                .flat_map(|from| (0..c.alphabet.len()).map(move |a| (from, a)))
                .find(|&(from, a)| s.step(from, a) == i)
                .and_then(|(from, a)| hc.decide(from, a).controller.copied())
                .map(|k| (name(i), k))
        })
        .collect();
    SwitchingJson {
        states: (0..s.states.len()).map(name).collect(),
        initial: name(s.initial()),
        final_states: (0..s.states.len())
            .filter(|&i| s.is_final(i))
            .map(name)
            .collect(),
        transitions,
        modes,
    }
}

fn section(
    spec: &smallgain_model::SpecTask,
    p: &SpecPlan,
    bounds: &[ElementBound],
    labels: Vec<LabelBound>,
    parts: Vec<PartitionJson>,
) -> SpecSection {
    let c = &p.complement;
    let st = |q: usize| c.states[q].clone();
    let index_of = |e: &smallgain_spec::Element| p.elements.iter().position(|x| x == e);
    let runs = p.runs.as_ref().map(|rs| {
        rs.iter()
            .map(|r| RunJson {
                states: r.states.iter().map(|&q| st(q)).collect(),
                word: r.word(c).iter().map(|ls| names(c, ls)).collect(),
                elements: run_elements(p, r).iter().filter_map(index_of).collect(),
            })
            .collect()
    });
    let lower = labels.iter().map(|l| l.lower_bound).fold(1.0f64, f64::min);
    SpecSection {
        source: spec.source.clone(),
        horizon: spec.horizon,
        alphabet: c.alphabet.clone(),
        complement: dfa_json(c),
        runs,
        elements: bounds
            .iter()
            .map(|b| ElementJson {
                q: st(b.element.q),
                q1: st(b.element.q1),
                q2: st(b.element.q2),
                horizon: b.element.horizon,
                partition: b.partition,
                bound: b.bound,
                method: b.method.clone(),
            })
            .collect(),
        partition_sets: parts,
        switching_automaton: switching_json(p),
        initial_labels: labels,
        lower_bound: lower,
    }
}

fn partition_json(
    p: &SpecPlan,
    k: usize,
    not_posed: Option<String>,
    cls: &[Class],
    reports: Option<&Vec<SynthesisReport>>,
) -> PartitionJson {
    let c = &p.complement;
    let g = &p.partitions[k];
    PartitionJson {
        q: c.states[g.q].clone(),
        q1: c.states[g.q1].clone(),
        exits: g.exits.iter().map(|&q| c.states[q].clone()).collect(),
        initial: names(c, &g.initial_letters),
        targets: names(c, &g.target_letters),
        elements: g.elements.clone(),
        horizon: g.max_horizon,
        not_posed,
        classes: reports
            .map(|rs| {
                cls.iter()
                    .zip(rs)
                    .map(|(cl, r)| ClassEntry {
                        key: cl.key.clone(),
                        representative: cl.representative,
                        members: cl.members.len(),
                        report: r.clone(),
                    })
                    .collect()
            })
            .unwrap_or_default(),
    }
}

/// `smallgain run` on a spec case.
pub fn run_spec(
    case: &Case,
    settings: &SynthesisSettings,
    shown: &str,
    out: &Path,
) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let spec = case
        .spec
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("no [spec]"))?;
    let p = plan(spec);
    let cls = match classes(case) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: network: {e}");
            return Ok(ExitCode::from(EXIT_INPUT));
        }
    };
    eprintln!(
        "{}: spec with {} reachability element(s) in {} partition set(s); {} class(es): {} job(s)",
        case.name,
        p.elements.len(),
        p.partitions.len(),
        cls.len(),
        p.partitions.len() * cls.len()
    );
    // One job per (partition set, class).
    let mut jobs: Vec<SubsystemJob> = Vec::new();
    let mut owner: Vec<usize> = Vec::new();
    let mut not_posed: Vec<Option<String>> = Vec::new();
    for k in 0..p.partitions.len() {
        match task_case(case, &p, k) {
            Ok(tc) => {
                for c in &cls {
                    jobs.push(SubsystemJob::from_case(&tc, c.representative, settings));
                    owner.push(k);
                }
                not_posed.push(None);
            }
            Err(why) => {
                eprintln!("partition set {k}: no task: {why} (bound 1, Remark 5.7)");
                not_posed.push(Some(why));
            }
        }
    }
    let mut executor = InProcess;
    let c = &p.complement;
    let mut progress = |done: usize, total: usize, local: usize, r: &JobResult| {
        let k = owner[local];
        let job = &jobs[local];
        let g = &p.partitions[k];
        match r {
            Ok(rep) => eprintln!(
                "[{done}/{total}] γ({}, {}) subsystem {}: {}, subsystem bound {:.3e} at T = {}",
                c.states[g.q],
                c.states[g.q1],
                job.subsystem,
                if rep.outcome.certificate().is_some() {
                    "verified"
                } else {
                    "no verified certificate"
                },
                rep.outcome.bound(),
                g.max_horizon
            ),
            Err(e) => eprintln!("[{done}/{total}] error: {e}"),
        }
    };
    let results = executor.solve_all(&jobs, &mut progress);
    let mut per: Vec<Option<Vec<SynthesisReport>>> = not_posed
        .iter()
        .map(|n| if n.is_none() { Some(Vec::new()) } else { None })
        .collect();
    let mut all = Vec::new();
    for (r, &k) in results.into_iter().zip(&owner) {
        match r {
            Ok(rep) => {
                all.push(rep.clone());
                if let Some(v) = per[k].as_mut() {
                    v.push(rep);
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(EXIT_INPUT));
            }
        }
    }
    let bounds = element_bounds(case, &p, &cls, &per);
    let labels = label_bounds(&p, &bounds).map_err(|e| anyhow::anyhow!(e))?;
    let parts = (0..p.partitions.len())
        .map(|k| partition_json(&p, k, not_posed[k].clone(), &cls, per[k].as_ref()))
        .collect();
    let sec = section(spec, &p, &bounds, labels, parts);
    let lower = sec.lower_bound;
    let report = Report {
        schema: "smallgain-report/0",
        case: shown,
        network: &case.network,
        horizon: sec.horizon,
        lower_bound: lower,
        bound: SpecBound {
            upper_bound: 1.0 - lower,
            lower_bound: lower,
            method: "Theorem 5.6 / Corollary 5.8 over the spec (worst initial label); see spec"
                .into(),
        },
        classes: Vec::new(),
        spec: sec,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let file = crate::run_cmd::write_report(out, &report)?;
    println!("{}", case.name);
    println!(
        "  network:      {} subsystems ({}), {} class(es)",
        case.network.count,
        case.network.topology,
        cls.len()
    );
    println!(
        "  spec:         {} over M = {} steps: {} element(s), {} partition set(s)",
        report.spec.source,
        report.spec.horizon,
        report.spec.elements.len(),
        report.spec.partition_sets.len()
    );
    for e in &report.spec.elements {
        println!(
            "  element      ({}, {}, {}, T_h = {}): bound {:.6}",
            e.q, e.q1, e.q2, e.horizon, e.bound
        );
    }
    for l in &report.spec.initial_labels {
        println!(
            "  PROVED:       from {}: P(satisfy) >= {:.6}   (Theorem 5.6 sum {:.6} over {} run(s))",
            l.label,
            l.lower_bound,
            l.upper_bound_dp,
            l.runs
                .map(|n| n.to_string())
                .unwrap_or_else(|| "many".into())
        );
    }
    println!("  report:       {}", file.display());
    println!("  time:         {:.2} s", report.seconds);
    Ok(crate::csbc_cmd::exit_code(&all))
}

/// `smallgain verify` on a spec report: the decomposition recomputed from the case, every
/// certificate re-proved, every element bound and the sum-product recomputed.
pub fn verify_spec(
    file: &Path,
    v: &serde_json::Value,
    case: &Case,
) -> anyhow::Result<crate::exit::Outcome> {
    let Some(spec) = &case.spec else {
        return Err(anyhow::anyhow!("no [spec]"));
    };
    let sec: SpecSection = match serde_json::from_value(v["spec"].clone()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: field `spec`: {e}", file.display());
            return Ok(crate::exit::Outcome::BadInput);
        }
    };
    let mut failures: Vec<String> = Vec::new();
    let mut check = |ok: bool, what: String| {
        println!("  {} {what}", if ok { "ok    " } else { "FAILED" });
        if !ok {
            failures.push(what);
        }
    };
    println!("{}: re-checking the spec against the case", file.display());
    let p = plan(spec);
    let c = &p.complement;
    let st = |q: usize| c.states[q].clone();
    check(
        dfa_json(c).transitions == sec.complement.transitions,
        "A^c recomputed from the case equals the report's".into(),
    );
    let same_elements = sec.elements.len() == p.elements.len()
        && sec.elements.iter().zip(&p.elements).all(|(s, e)| {
            (s.q.as_str(), s.q1.as_str(), s.q2.as_str(), s.horizon)
                == (
                    st(e.q).as_str(),
                    st(e.q1).as_str(),
                    st(e.q2).as_str(),
                    e.horizon,
                )
        });
    check(
        same_elements,
        format!("{} reachability elements with horizons", p.elements.len()),
    );
    let same_parts = sec.partition_sets.len() == p.partitions.len()
        && sec.partition_sets.iter().zip(&p.partitions).all(|(s, g)| {
            (s.q.clone(), s.q1.clone(), &s.elements) == (st(g.q), st(g.q1), &g.elements)
        });
    check(same_parts, format!("{} partition sets", p.partitions.len()));
    if let (Some(stored), Some(runs)) = (&sec.runs, &p.runs) {
        check(
            stored.len() == runs.len(),
            format!(
                "{} accepting runs of A^c (R^p_M over the initial labels)",
                runs.len()
            ),
        );
    }
    let cls = match classes(case) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: network: {e}");
            return Ok(crate::exit::Outcome::BadInput);
        }
    };
    let mut per: Vec<Option<Vec<SynthesisReport>>> = Vec::new();
    for (k, part) in sec.partition_sets.iter().enumerate() {
        if k >= p.partitions.len() {
            break;
        }
        let tc = match task_case(case, &p, k) {
            Ok(tc) => tc,
            Err(why) => {
                check(
                    part.classes
                        .iter()
                        .all(|e| e.report.outcome.certificate().is_none()),
                    format!("partition set {k}: no task ({why}) and no certificate claimed"),
                );
                per.push(None);
                continue;
            }
        };
        check(
            part.classes.len() == cls.len(),
            format!("partition set {k}: {} classes", cls.len()),
        );
        let mut reps = Vec::new();
        for (j, (entry, cl)) in part.classes.iter().zip(&cls).enumerate() {
            check(
                entry.key == cl.key && entry.members == cl.members.len(),
                format!(
                    "partition set {k} class {j}: key {} with {} members",
                    cl.key,
                    cl.members.len()
                ),
            );
            let mut report = entry.report.clone();
            match CsbcProblem::from_case(&tc, cl.representative) {
                Ok(problem) => {
                    if let Err(e) = crate::verify_cmd::recheck_report(
                        &problem,
                        &mut report,
                        &format!("partition set {k} class {j}"),
                        &mut check,
                    ) {
                        eprintln!("error: spec.partition_sets[{k}].classes[{j}]: {e}");
                        return Ok(crate::exit::Outcome::BadInput);
                    }
                }
                Err(e) => check(
                    report.outcome.certificate().is_none(),
                    format!("partition set {k} class {j}: no certificate possible ({e})"),
                ),
            }
            reps.push(report);
        }
        per.push(Some(reps));
    }
    if per.len() == p.partitions.len() {
        let bounds = element_bounds(case, &p, &cls, &per);
        for (i, (b, s)) in bounds.iter().zip(&sec.elements).enumerate() {
            check(
                s.bound >= b.bound - 1e-12,
                format!(
                    "element {i} ({}, {}, {}, T_h = {}): bound {:.6} (recomputed {:.6})",
                    s.q, s.q1, s.q2, s.horizon, s.bound, b.bound
                ),
            );
        }
        match label_bounds(&p, &bounds) {
            Ok(labels) => {
                for (l, s) in labels.iter().zip(&sec.initial_labels) {
                    check(
                        s.label == l.label && s.lower_bound <= l.lower_bound + 1e-12,
                        format!(
                            "from {}: P(satisfy) >= {:.6} (recomputed {:.6}; Theorem 5.6 by DP {:.6}{})",
                            l.label,
                            s.lower_bound,
                            l.lower_bound,
                            l.upper_bound_dp,
                            l.upper_bound_enumerated
                                .map(|e| format!(", by enumeration {e:.6}"))
                                .unwrap_or_default()
                        ),
                    );
                }
                let min = labels.iter().map(|l| l.lower_bound).fold(1.0f64, f64::min);
                let stored = v["lower_bound"].as_f64().unwrap_or(2.0);
                check(
                    stored <= min + 1e-12 && sec.lower_bound <= min + 1e-12,
                    format!("spec: P(satisfy) >= {stored:.6} (recomputed {min:.6})"),
                );
            }
            Err(e) => check(false, e),
        }
    }
    if failures.is_empty() {
        println!("all checks hold");
        Ok(crate::exit::Outcome::Verified)
    } else {
        println!("{} check(s) FAILED", failures.len());
        Ok(crate::exit::Outcome::Unverified)
    }
}
