//! `smallgain verify` on a safety report: the classes recomputed from the case, every
//! certificate re-proved ([`super::recheck_report`]), the network bound (union bound over
//! subsystems) and the paper's Theorem 4.2 composition (eq. 4.2 scalings, condition 4.3,
//! Theorem 3.3 on the composed constants) recomputed from the re-proved certificates, and then
//! the whole report compared field by field with its recomputation ([`super::claims`]).

use super::case::UsedCase;
use super::{claims, recheck_report, Checks};
use crate::exit::Outcome;
use crate::report::load::class_of_fields;
use crate::report::schema::safety::Element;
use crate::report::schema::{Breakdown, ClassEntry, SafetyReport, SCHEMA};
use smallgain_barrier::robust::{box_job, ParameterBox};
use smallgain_barrier::{CsbcProblem, SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::{
    classes, gain_graph, network_bound, Class, CompositionFailure, PaperComposition,
};
use smallgain_model::Case;

/// Re-checks a safety report against `used` (the case, resolved and hash-checked).
/// `Err`: bad input (a network the case cannot form, a certificate whose text does not parse).
pub fn verify_safety(r: &SafetyReport, used: &UsedCase) -> anyhow::Result<Outcome> {
    let case = &used.case;
    let mut checks = Checks::default();
    let mut check = |ok: bool, what: String| checks.record(ok, what);
    // Robust classes are the report's, checked (crate::robust::verify); exact ones recomputed.
    let (cls, boxes) = if crate::robust::verify::is_robust(r) {
        match crate::robust::verify::stored_classes(case, r, &mut check) {
            Ok(x) => x,
            Err(_) => return Ok(checks.verdict()),
        }
    } else {
        let cls = classes(case).map_err(|e| anyhow::anyhow!("network: {e}"))?;
        (cls, Vec::new())
    };
    let reports = recheck_classes(case, &cls, &boxes, r, &mut check)?;
    if reports.len() == cls.len() {
        // Recomputed by the run's own deterministic arithmetic (upward-rounded sum, `1 − p`
        // rounded down): exact comparisons, each on the side that keeps the claim proved.
        let nb = network_bound(case, &cls, &reports);
        check_network(r, &nb, &mut check);
        check_composition(case, &cls, &reports, &r.bound.paper_theorem_4_2, &mut check);
        super::check_status(
            r.status,
            r.classes
                .iter()
                .enumerate()
                .map(|(k, c)| (format!("class {k}"), c)),
            &mut check,
        );
        let (class_of, class_runs) = class_of_fields(&cls, case.network.count);
        let recomputed = SafetyReport {
            schema: SCHEMA.into(),
            case: r.case.clone(),
            network: case.network.clone(),
            horizon: case.safety.horizon,
            lower_bound: nb.lower_bound,
            elements: vec![Element::of_safety(case, &nb)],
            bound: nb,
            gain_rounds: r.gain_rounds.clone(),
            classes: cls
                .iter()
                .zip(reports)
                .zip(&r.classes)
                .map(|((c, report), stored)| ClassEntry {
                    key: c.key.clone(),
                    representative: c.representative,
                    members: c.members.len(),
                    breakdown: Some(Breakdown::of(&report, &case.subsystem.states)),
                    report,
                    failure: stored.failure.clone(),
                    parameter_box: stored.parameter_box.clone(),
                    // How the run spent its effort: not a claim (docs/report-schema.md).
                    effort: stored.effort.clone(),
                })
                .collect(),
            status: r.status,
            execution: r.execution.clone(),
            workers: r.workers.clone(),
            seconds: r.seconds,
            case_source: used.text.clone(),
            case_sha256: used.sha256.clone(),
            case_file: r.case_file.clone(),
            case_files: used.case.files.clone(),
            class_of,
            class_runs,
            robust: r.robust.clone(),
        };
        claims::compare(r, &recomputed, "report", &mut check);
    }
    Ok(checks.verdict())
}

/// The stored network bounds against their recomputation `nb`, exactly: every upper bound
/// at or above it, every lower bound at or below it (docs/security.md, "Comparison rule for
/// bounds"; the field comparison then requires equality).
fn check_network(
    r: &SafetyReport,
    nb: &smallgain_compose::NetworkBound,
    check: &mut dyn FnMut(bool, String),
) {
    let uppers = std::iter::once(("bound.upper_bound", r.bound.upper_bound)).chain(
        r.elements
            .iter()
            .map(|e| ("elements[].upper_bound", e.upper_bound)),
    );
    for (what, stored) in uppers {
        check(
            stored >= nb.upper_bound,
            format!(
                "network: P(violation) <= {} (recomputed {}; {what}; {})",
                crate::report::upper_text(stored),
                crate::report::upper_text(nb.upper_bound),
                nb.method
            ),
        );
    }
    for (what, stored) in [
        ("lower_bound", r.lower_bound),
        ("bound.lower_bound", r.bound.lower_bound),
    ] {
        check(
            stored <= nb.lower_bound,
            format!(
                "network: P(satisfy) >= {} (recomputed {}; {what})",
                crate::report::lower_text(stored),
                crate::report::lower_text(nb.lower_bound)
            ),
        );
    }
}

/// Re-checks every stored class against the recomputed classes (key, members) and re-proves
/// its certificate; returns the re-checked reports (fewer than `cls` if the report has fewer
/// classes). `Err`: a certificate's text does not parse (`classes[k]: …`).
fn recheck_classes(
    case: &Case,
    cls: &[Class],
    boxes: &[ParameterBox],
    r: &SafetyReport,
    check: &mut dyn FnMut(bool, String),
) -> anyhow::Result<Vec<SynthesisReport>> {
    let stored = &r.classes;
    check(
        stored.len() == cls.len(),
        format!("{} classes (report: {})", cls.len(), stored.len()),
    );
    let mut reports: Vec<SynthesisReport> = Vec::new();
    for (k, c) in cls.iter().enumerate() {
        let Some(entry) = stored.get(k) else { break };
        check(
            entry.key == c.key && entry.members == c.members.len(),
            format!("class {k}: key {} with {} members", c.key, c.members.len()),
        );
        let mut report = entry.report.clone();
        // Expression dynamics are accepted here: a CEGIS certificate is re-checked against
        // them; an SOS certificate needs the polynomial dynamics (checked in recheck_report).
        // A robust class's certificate is re-proved over its box.
        let job = match boxes.get(k) {
            Some(b) => box_job(case, c.representative, b, &Default::default()),
            None => SubsystemJob::from_case(case, c.representative, &Default::default()),
        };
        let problem = match CsbcProblem::from_case_expr(&job.case, 0).map(|mut p| {
            p.index = c.representative;
            p
        }) {
            Ok(p) => p,
            Err(e) => {
                // No problem, no certificate: the stored outcome must not claim one.
                check(
                    !matches!(report.outcome, SynthesisOutcome::Verified { .. }),
                    format!("class {k}: no certificate possible ({e})"),
                );
                reports.push(report);
                continue;
            }
        };
        if let Err(e) = recheck_report(&problem, &mut report, &format!("class {k}"), check) {
            return Err(anyhow::anyhow!("classes[{k}]: {e}"));
        }
        reports.push(report);
    }
    Ok(reports)
}

/// Whether `a` and `b` agree to 1e-9 relative (or both are not finite).
fn agrees(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300) || (!a.is_finite() && !b.is_finite())
}

/// Re-checks the paper's Theorem 4.2 composition as reported (it is not the proved bound, but
/// its arithmetic must still be right): the cycle condition through the stored scalings
/// (eq. 4.2, checked directly on the gain graph of the re-verified certificates), the composed
/// constants, condition (4.3) and the Theorem 3.3 value.
fn check_composition(
    case: &Case,
    cls: &[Class],
    reports: &[SynthesisReport],
    stored: &Result<PaperComposition, CompositionFailure>,
    check: &mut dyn FnMut(bool, String),
) {
    let nb = network_bound(case, cls, reports);
    match (&nb.paper_theorem_4_2, stored) {
        (Ok(p), Ok(s)) => check_formed(case, cls, reports, p, s, check),
        (Err(e), Err(s)) => {
            check(
                match (s.max_cycle_mean, e.max_cycle_mean) {
                    (Some(a), Some(b)) => agrees(a, b),
                    (None, None) => true,
                    _ => false,
                },
                format!("Thm 4.2 not formed, bound 1: {}", e.reason),
            );
        }
        (mine, _) => check(
            false,
            format!(
                "Thm 4.2: the report says {}, recomputed {}",
                if stored.is_ok() {
                    "formed"
                } else {
                    "not formed"
                },
                if mine.is_ok() { "formed" } else { "not formed" }
            ),
        ),
    }
}

/// [`check_composition`] when both the report and the recomputation formed it: `p` is
/// recomputed, `s` stored.
fn check_formed(
    case: &Case,
    cls: &[Class],
    reports: &[SynthesisReport],
    p: &PaperComposition,
    s: &PaperComposition,
    check: &mut dyn FnMut(bool, String),
) {
    for (name, stored, mine) in [
        ("eta", s.eta, p.eta),
        ("beta", s.beta, p.beta),
        ("c", s.c, p.c),
        ("kappa", s.kappa, p.kappa),
    ] {
        check(
            agrees(stored, mine),
            format!("Thm 4.2 composed {name} = {stored:.6e} (recomputed {mine:.6e})"),
        );
    }
    check(
        s.condition_4_3 == (p.beta > p.eta),
        format!("Thm 4.2 condition (4.3) beta > eta: {}", p.beta > p.eta),
    );
    check(
        agrees(s.bound.value, p.bound.value),
        format!(
            "Thm 4.2 bound {:.6e} (Theorem 3.3 recomputed)",
            p.bound.value
        ),
    );
    match &s.varrho {
        Some(r) => match gain_graph(case, cls, reports) {
            Ok((g, _)) => {
                let m = g.scaled_max(r);
                check(
                    m < 1.0 && agrees(m, p.kappa),
                    format!(
                        "cycle condition: stored scalings give max_ij r_j k_ij / r_i = {m:.9} < 1"
                    ),
                );
            }
            Err(e) => check(false, format!("gain graph: {}", e.reason)),
        },
        None => println!("         (scalings not listed for this network size; recomputed)"),
    }
}
