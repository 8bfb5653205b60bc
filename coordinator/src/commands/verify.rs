//! `smallgain verify DIR/report.json`: re-checks a report without trusting any stored verdict —
//! the classes, every certificate (re-parsed from its printed text and re-proved by interval
//! branch and bound), every subsystem bound and the network bound arithmetic.

use crate::exit::Outcome;
use crate::recheck::{recheck_report, Checks};
use crate::report::load::case_of;
use crate::report::schema::{self, Report, SafetyReport};
use smallgain_barrier::{CsbcProblem, SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::{
    classes, gain_graph, network_bound, Class, CompositionFailure, PaperComposition,
};
use smallgain_model::Case;
use std::fmt;
use std::path::Path;

fn input_error(msg: impl fmt::Display) -> anyhow::Result<Outcome> {
    eprintln!("error: {msg}");
    Ok(Outcome::BadInput)
}

/// `smallgain verify`: exit 0 if every check holds, 4 if one fails, 2 for a report that
/// cannot be read (not JSON, another schema, a malformed structure, a case that does not load).
pub fn verify_report(file: &Path) -> anyhow::Result<Outcome> {
    let report = match schema::read(file) {
        Ok(r) => r,
        Err(e) => return input_error(e),
    };
    let case = match case_of(&report) {
        Ok(c) => c,
        Err(e) => return input_error(e),
    };
    let r = match (&report, case.spec.is_some()) {
        (Report::Spec(r), true) => return crate::recheck::spec::verify_spec(file, r, &case),
        (Report::Safety(r), false) => r,
        (Report::Safety(_), true) => {
            return input_error(format!(
                "{}: the case has a [spec] but the report has no `spec` section",
                file.display()
            ))
        }
        (Report::Spec(_), false) => {
            return input_error(format!(
                "{}: the report has a `spec` section but its case has no [spec]",
                file.display()
            ))
        }
    };
    let mut checks = Checks::default();
    let mut check = |ok: bool, what: String| checks.record(ok, what);
    println!("{}: re-checking against {}", file.display(), r.case);

    // Classes: recomputed from the case, compared with the report.
    let cls = match classes(&case) {
        Ok(c) => c,
        Err(e) => return input_error(format!("network: {e}")),
    };
    let reports = match recheck_classes(&case, &cls, r, &mut check) {
        Ok(reports) => reports,
        Err(e) => return input_error(e),
    };
    if reports.len() == cls.len() {
        let nb = network_bound(&case, &cls, &reports);
        let stored_upper = r.bound.upper_bound;
        check(
            stored_upper >= nb.upper_bound - 1e-12,
            format!(
                "network: P(violation) <= {stored_upper:.6} (recomputed {:.6}; {})",
                nb.upper_bound, nb.method
            ),
        );
        let stored_lower = r.lower_bound;
        check(
            stored_lower <= nb.lower_bound + 1e-12,
            format!(
                "network: P(satisfy) >= {stored_lower:.6} (recomputed {:.6})",
                nb.lower_bound
            ),
        );
        check_composition(
            &case,
            &cls,
            &reports,
            &r.bound.paper_theorem_4_2,
            &mut check,
        );
    }
    Ok(checks.verdict())
}

/// Re-checks every stored class against the recomputed classes (key, members) and re-proves
/// its certificate; returns the re-checked reports (fewer than `cls` if the report has fewer
/// classes). `Err`: a certificate's text does not parse (`classes[k]: …`).
fn recheck_classes(
    case: &Case,
    cls: &[Class],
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
        let job = SubsystemJob::from_case(case, c.representative, &Default::default());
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
