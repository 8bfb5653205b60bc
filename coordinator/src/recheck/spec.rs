//! `smallgain verify` on a report of a `[spec]` case (docs/report-schema.md, `spec` section).

use super::Checks;
use crate::exit::Outcome;
use crate::report::schema::SpecReport;
use crate::report::spec_report::{dfa_json, SpecSection};
use smallgain_barrier::{CsbcProblem, SynthesisReport};
use smallgain_compose::classes;
use smallgain_compose::spec_bound::{element_bounds, label_bounds, plan, task_case, SpecPlan};
use smallgain_model::Case;
use std::path::Path;

/// `smallgain verify` on a spec report: the decomposition recomputed from the case, every
/// certificate re-proved, every element bound and the sum-product recomputed.
pub fn verify_spec(file: &Path, r: &SpecReport, case: &Case) -> anyhow::Result<Outcome> {
    let Some(spec) = &case.spec else {
        return Err(anyhow::anyhow!("no [spec]"));
    };
    let sec = &r.spec;
    let mut checks = Checks::default();
    let mut check = |ok: bool, what: String| checks.record(ok, what);
    println!("{}: re-checking the spec against the case", file.display());
    let p = plan(spec);
    check_structure(sec, &p, &mut check);
    let cls = match classes(case) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: network: {e}");
            return Ok(Outcome::BadInput);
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
                    if let Err(e) = super::recheck_report(
                        &problem,
                        &mut report,
                        &format!("partition set {k} class {j}"),
                        &mut check,
                    ) {
                        eprintln!("error: spec.partition_sets[{k}].classes[{j}]: {e}");
                        return Ok(Outcome::BadInput);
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
                let stored = r.lower_bound;
                check(
                    stored <= min + 1e-12 && sec.lower_bound <= min + 1e-12,
                    format!("spec: P(satisfy) >= {stored:.6} (recomputed {min:.6})"),
                );
            }
            Err(e) => check(false, e.to_string()),
        }
    }
    Ok(checks.verdict())
}

/// The decomposition recomputed from the case against the report's: `A^c`, the elements with
/// their horizons, the partition sets, the number of accepting runs.
fn check_structure(sec: &SpecSection, p: &SpecPlan, check: &mut dyn FnMut(bool, String)) {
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
}
