//! The report of a case with a `[spec]`: one synthesis job per (partition set, class), every
//! element's bound at its horizon, Theorem 5.6 / Corollary 5.8 per initial label, the `spec`
//! section of report.json (docs/report-schema.md). `smallgain run` solves the jobs through
//! `crate::pipeline` like a safety case's; `crate::recheck::spec` re-checks the section.

pub use crate::report::schema::spec::{
    Dfa as DfaJson, PartitionSet as PartitionJson, Run as RunJson, SpecBound,
    SpecElement as ElementJson, SpecSection, SwitchingAutomaton as SwitchingJson,
};
pub use crate::report::schema::ClassEntry;
use smallgain_barrier::{SubsystemJob, SynthesisReport, SynthesisSettings};
use smallgain_compose::spec_bound::{
    element_bounds, label_bounds, run_elements, task_case, ElementBound, LabelBound, SpecPlan,
};
use smallgain_compose::Class;
use smallgain_model::Case;
use smallgain_spec::{Dfa, HybridController, SwitchState};

/// `A^c` as the report writes it.
pub fn dfa_json(d: &Dfa) -> DfaJson {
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

impl SpecBound {
    /// The bound of the worst initial label.
    pub fn of(lower: f64) -> SpecBound {
        SpecBound {
            upper_bound: smallgain_spec::upward::decimal_above(smallgain_spec::upward::add_up(
                1.0, -lower,
            )),
            lower_bound: lower,
            method: "Theorem 5.6 / Corollary 5.8 over the spec (worst initial label); see spec"
                .into(),
        }
    }
}

/// The jobs of a spec case: one per (partition set, class), in partition-set order.
pub struct SpecJobs {
    /// The jobs.
    pub jobs: Vec<SubsystemJob>,
    /// `owner[j]`: the partition set of job `j`.
    pub owner: Vec<usize>,
    /// Per partition set: why no task could be posed (Remark 5.7), if so.
    pub not_posed: Vec<Option<String>>,
}

/// One job per (partition set, class) whose task can be posed.
pub fn spec_jobs(
    case: &Case,
    p: &SpecPlan,
    cls: &[Class],
    settings: &SynthesisSettings,
) -> SpecJobs {
    let mut out = SpecJobs {
        jobs: Vec::new(),
        owner: Vec::new(),
        not_posed: Vec::new(),
    };
    for k in 0..p.partitions.len() {
        match task_case(case, p, k) {
            Ok(tc) => {
                for c in cls {
                    out.jobs.push(crate::case_input::class_job(
                        &tc,
                        c.representative,
                        c.members.len(),
                        settings,
                    ));
                    out.owner.push(k);
                }
                out.not_posed.push(None);
            }
            Err(why) => {
                eprintln!("partition set {k}: no task: {why} (bound 1, Remark 5.7)");
                out.not_posed.push(Some(why.to_string()));
            }
        }
    }
    out
}

/// The `spec` section from the jobs' reports and failures (in job order).
pub fn assemble(
    case: &Case,
    p: &SpecPlan,
    cls: &[Class],
    sj: &SpecJobs,
    reports: &[SynthesisReport],
    failures: &[Option<String>],
) -> anyhow::Result<SpecSection> {
    let spec = case
        .spec
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("no [spec]"))?;
    let mut per: Vec<Option<Vec<SynthesisReport>>> = sj
        .not_posed
        .iter()
        .map(|n| n.is_none().then(Vec::new))
        .collect();
    let mut per_failures: Vec<Vec<Option<String>>> = vec![Vec::new(); p.partitions.len()];
    for ((r, f), &k) in reports.iter().zip(failures).zip(&sj.owner) {
        if let Some(v) = per[k].as_mut() {
            v.push(r.clone());
            per_failures[k].push(f.clone());
        }
    }
    let bounds = element_bounds(case, p, cls, &per);
    let labels = label_bounds(p, &bounds).map_err(|e| anyhow::anyhow!(e))?;
    let parts = (0..p.partitions.len())
        .map(|k| {
            let g = PartitionInput {
                not_posed: sj.not_posed[k].clone(),
                reports: per[k].as_ref(),
                failures: &per_failures[k],
            };
            partition_json(p, k, cls, g)
        })
        .collect();
    Ok(section(spec, p, &bounds, labels, parts))
}

/// One partition set's results.
struct PartitionInput<'a> {
    not_posed: Option<String>,
    reports: Option<&'a Vec<SynthesisReport>>,
    failures: &'a [Option<String>],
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
    // `p.elements` is sorted and deduplicated (`reachable_elements`).
    let index_of = |e: &smallgain_spec::Element| p.elements.binary_search(e).ok();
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

fn partition_json(p: &SpecPlan, k: usize, cls: &[Class], g_in: PartitionInput) -> PartitionJson {
    let PartitionInput {
        not_posed,
        reports,
        failures,
    } = g_in;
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
                    .enumerate()
                    .map(|(j, (cl, r))| ClassEntry {
                        key: cl.key.clone(),
                        representative: cl.representative,
                        members: cl.members.len(),
                        report: r.clone(),
                        failure: failures.get(j).cloned().flatten(),
                        parameter_box: None,
                        breakdown: None,
                        effort: None,
                    })
                    .collect()
            })
            .unwrap_or_default(),
    }
}
