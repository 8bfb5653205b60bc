//! `smallgain verify` on a report of a `[spec]` case (docs/report-schema.md, `spec` section):
//! the decomposition of Section 5 recomputed from the case, every certificate re-proved, every
//! element bound (Lemma 5.4) and Theorem 5.6 / Corollary 5.8's sum-product recomputed, and
//! the whole report compared field by field with its recomputation ([`super::claims`]).

use super::case::UsedCase;
use super::{claims, Checks};
use crate::exit::Outcome;
use crate::report::schema::limits::excerpt;
use crate::report::schema::{SpecReport, SCHEMA};
use crate::report::spec_report::{assemble, dfa_json, spec_jobs, SpecBound, SpecSection};
use smallgain_barrier::{CsbcProblem, SynthesisReport};
use smallgain_compose::spec_bound::{element_bounds, label_bounds, plan, task_case, SpecPlan};
use smallgain_compose::{classes, Class};

/// `smallgain verify` on a spec report: the decomposition recomputed from the case, every
/// certificate re-proved, every element bound and the sum-product recomputed, then every
/// field compared. `Err`: bad input (the case's network, an unparsable certificate).
pub fn verify_spec(r: &SpecReport, used: &UsedCase) -> anyhow::Result<Outcome> {
    let case = &used.case;
    let Some(spec) = &case.spec else {
        return Err(anyhow::anyhow!("the case has no [spec]"));
    };
    let sec = &r.spec;
    let mut checks = Checks::default();
    let mut check = |ok: bool, what: String| checks.record(ok, what);
    let p = plan(spec);
    check_structure(sec, &p, &mut check);
    let cls = classes(case).map_err(|e| anyhow::anyhow!("network: {e}"))?;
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
                        return Err(anyhow::anyhow!(
                            "spec.partition_sets[{k}].classes[{j}]: {e}"
                        ));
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
        check_bounds(r, &p, &bounds, &mut check);
        let jobs = r.spec.partition_sets.iter().enumerate().flat_map(|(k, g)| {
            g.classes
                .iter()
                .enumerate()
                .map(move |(j, c)| (format!("partition set {k} class {j}"), c))
        });
        super::check_status(r.status, jobs, &mut check);
        compare_all(r, used, &p, &cls, &per, &mut check);
    }
    Ok(checks.verdict())
}

/// The stored element, label and spec bounds against their recomputation from the re-proved
/// elements `bounds`, exactly: every upper bound at or above it, every lower bound at or below
/// it (docs/security.md, "Comparison rule for bounds"; the field comparison then requires
/// equality).
fn check_bounds(
    r: &SpecReport,
    p: &SpecPlan,
    bounds: &[smallgain_compose::spec_bound::ElementBound],
    check: &mut dyn FnMut(bool, String),
) {
    use crate::report::{lower_text, upper_text};
    let sec = &r.spec;
    for (i, (b, s)) in bounds.iter().zip(&sec.elements).enumerate() {
        check(
            s.bound >= b.bound,
            format!(
                "element {i} ({}, {}, {}, T_h = {}): bound {} (recomputed {})",
                excerpt(&s.q),
                excerpt(&s.q1),
                excerpt(&s.q2),
                s.horizon,
                upper_text(s.bound),
                upper_text(b.bound)
            ),
        );
    }
    let labels = match label_bounds(p, bounds) {
        Ok(labels) => labels,
        Err(e) => return check(false, e.to_string()),
    };
    for (l, s) in labels.iter().zip(&sec.initial_labels) {
        let uppers = s.upper_bound_dp >= l.upper_bound_dp
            && match (s.upper_bound_enumerated, l.upper_bound_enumerated) {
                (Some(a), Some(b)) => a >= b,
                (None, None) => true,
                _ => false,
            };
        check(
            s.label == l.label && s.lower_bound <= l.lower_bound && uppers,
            format!(
                "from {}: P(satisfy) >= {} (recomputed {}; Theorem 5.6 by DP {}{})",
                excerpt(&l.label),
                lower_text(s.lower_bound),
                lower_text(l.lower_bound),
                upper_text(l.upper_bound_dp),
                l.upper_bound_enumerated
                    .map(|e| format!(", by enumeration {}", upper_text(e)))
                    .unwrap_or_default()
            ),
        );
    }
    let min = labels.iter().map(|l| l.lower_bound).fold(1.0f64, f64::min);
    let stored = r.lower_bound;
    check(
        stored <= min && sec.lower_bound <= min && r.bound.lower_bound <= min,
        format!(
            "spec: P(satisfy) >= {} (recomputed {})",
            lower_text(stored),
            lower_text(min)
        ),
    );
    let upper = crate::report::spec_report::SpecBound::of(min).upper_bound;
    check(
        r.bound.upper_bound >= upper,
        format!(
            "spec: P(violation) <= {} (recomputed {})",
            upper_text(r.bound.upper_bound),
            upper_text(upper)
        ),
    );
}

/// The report recomputed from the case and the re-proved reports `per` (one per partition set
/// whose task can be posed), compared with the stored one field by field.
fn compare_all(
    r: &SpecReport,
    used: &UsedCase,
    p: &SpecPlan,
    cls: &[Class],
    per: &[Option<Vec<SynthesisReport>>],
    check: &mut dyn FnMut(bool, String),
) {
    let case = &used.case;
    let sj = spec_jobs(case, p, cls, &Default::default());
    let mut reports = Vec::new();
    let mut failures = Vec::new();
    for (k, reps) in per.iter().enumerate() {
        let Some(reps) = reps else { continue };
        if reps.len() != cls.len() {
            check(
                false,
                format!(
                    "partition set {k}: {} class reports, {} classes",
                    reps.len(),
                    cls.len()
                ),
            );
            return;
        }
        reports.extend(reps.iter().cloned());
        failures.extend(
            r.spec.partition_sets[k]
                .classes
                .iter()
                .map(|c| c.failure.clone()),
        );
    }
    let sec = match assemble(case, p, cls, &sj, &reports, &failures) {
        Ok(sec) => sec,
        Err(e) => return check(false, format!("spec section: {e}")),
    };
    let recomputed = SpecReport {
        schema: SCHEMA.into(),
        case: r.case.clone(),
        network: case.network.clone(),
        horizon: sec.horizon,
        lower_bound: sec.lower_bound,
        bound: SpecBound::of(sec.lower_bound),
        classes: Vec::new(),
        spec: sec,
        status: r.status,
        execution: r.execution.clone(),
        workers: r.workers.clone(),
        seconds: r.seconds,
        case_source: used.text.clone(),
        case_sha256: used.sha256.clone(),
        case_file: r.case_file.clone(),
        case_files: used.case.files.clone(),
    };
    claims::compare(r, &recomputed, "report", check);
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
