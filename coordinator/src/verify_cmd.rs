//! `smallgain verify DIR/report.json`: re-checks a report without trusting any stored verdict —
//! the classes, every certificate (re-parsed from its printed text and re-proved by interval
//! branch and bound), every subsystem bound and the network bound arithmetic.

use crate::case_input::{load, EMBEDDED_NAME};
use crate::cli::{EXIT_INPUT, EXIT_OK, EXIT_UNVERIFIED};
use smallgain_barrier::cegis::{self, CegisSettings};
use smallgain_barrier::synthesis::subsystem_bound;
use smallgain_barrier::{
    verify, CertificateMethod, CsbcProblem, SubsystemJob, SynthesisOutcome, SynthesisReport,
    Verification,
};
use smallgain_compose::{classes, gain_graph, network_bound};
use smallgain_poly::{parse_poly, Poly, Var};
use std::path::Path;
use std::process::ExitCode;

fn input_error(msg: String) -> anyhow::Result<ExitCode> {
    eprintln!("error: {msg}");
    Ok(ExitCode::from(EXIT_INPUT))
}

fn poly_of(text: &str, states: &[Var], what: &str) -> Result<Poly, String> {
    parse_poly(
        text,
        &|n| states.iter().copied().find(|v| v.name() == n),
        &|_| None,
    )
    .map_err(|e| format!("{what}: `{text}`: {e}"))
}

/// Re-checks one stored class report against its problem: re-parses the certificate from its
/// printed text, re-proves every condition, recomputes the Theorem 3.3 bound (the stored one
/// must not be smaller). The report is updated with the recomputed values. `Err`: unreadable.
pub fn recheck_report(
    problem: &CsbcProblem,
    report: &mut SynthesisReport,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) -> Result<(), String> {
    if let SynthesisOutcome::Verified { certificate } = &mut report.outcome {
        let parsed = poly_of(&certificate.barrier_text, &problem.states, "barrier").and_then(|b| {
            certificate
                .controller_text
                .iter()
                .map(|t| poly_of(t, &problem.states, "controller"))
                .collect::<Result<Vec<_>, _>>()
                .map(|k| (b, k))
        });
        let (b, k) = parsed?;
        certificate.barrier = b;
        certificate.controller = k;
        let ver = match certificate.method {
            CertificateMethod::Cegis => {
                // A re-check is not a search: a generous budget, so a certificate that was
                // proved on a busy machine is not reported as failing for lack of time.
                let budget = CegisSettings {
                    condition_seconds: 600.0,
                    max_boxes: 20_000_000,
                    ..CegisSettings::default()
                };
                cegis::verify_certificate(problem, certificate, &budget)
            }
            CertificateMethod::Sos if problem.is_polynomial() => {
                verify::verify(problem, certificate)
            }
            CertificateMethod::Sos => {
                check(
                    false,
                    format!("{what}: an SOS certificate for dynamics that are not polynomial"),
                );
                Verification::default()
            }
        };
        for c in &ver.conditions {
            check(
                c.proved,
                format!(
                    "{what}: {} (proved lower bound {})",
                    c.name,
                    c.proved_lower_bound
                        .map(|x| format!("{x:+.3e}"))
                        .unwrap_or_else(|| "-".into())
                ),
            );
        }
        let b = subsystem_bound(problem, certificate.eta, &certificate.sum_form);
        check(
            certificate.bound.value >= b.value - 1e-12,
            format!(
                "{what}: bound {:.6e} (recomputed {:.6e}, Theorem 3.3 {:?})",
                certificate.bound.value, b.value, b.case
            ),
        );
        certificate.bound = b;
        certificate.verification = ver;
    } else {
        println!("         {what}: no verified certificate: bound 1");
    }
    Ok(())
}

/// `smallgain verify`.
pub fn verify_report(file: &Path) -> anyhow::Result<ExitCode> {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => return input_error(format!("{}: {e}", file.display())),
    };
    let v: serde_json::Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return input_error(format!("{}: not JSON: {e}", file.display())),
    };
    if v["schema"] != "smallgain-report/0" {
        return input_error(format!(
            "{}: field `schema`: expected \"smallgain-report/0\", found {}",
            file.display(),
            v["schema"]
        ));
    }
    let case_name = v["case"].as_str().unwrap_or("");
    // A self-contained report carries its case's text; older ones name the file.
    let case = match v["case_source"].as_str() {
        // Parsed under the original case path: files it names (a coupling matrix, a HOA or
        // MONA automaton) are found relative to it, as when the report was made.
        Some(src) => match smallgain_model::case_file::parse(
            src,
            if case_name.is_empty() || case_name == EMBEDDED_NAME {
                EMBEDDED_NAME
            } else {
                case_name
            },
        ) {
            Ok(c) => c,
            Err(e) => return input_error(e.to_string()),
        },
        None => match load((case_name != EMBEDDED_NAME).then(|| Path::new(case_name))) {
            Ok(c) => c,
            Err(e) => return input_error(e.0),
        },
    };
    if case.spec.is_some() {
        return crate::spec_check::verify_spec(file, &v, &case);
    }
    let mut failures: Vec<String> = Vec::new();
    let mut check = |ok: bool, what: String| {
        println!("  {} {what}", if ok { "ok    " } else { "FAILED" });
        if !ok {
            failures.push(what);
        }
    };
    println!("{}: re-checking against {case_name}", file.display());

    // Classes: recomputed from the case, compared with the report.
    let cls = match classes(&case) {
        Ok(c) => c,
        Err(e) => return input_error(format!("network: {e}")),
    };
    let stored = v["classes"].as_array().cloned().unwrap_or_default();
    check(
        stored.len() == cls.len(),
        format!("{} classes (report: {})", cls.len(), stored.len()),
    );
    let mut reports: Vec<SynthesisReport> = Vec::new();
    for (k, c) in cls.iter().enumerate() {
        let Some(entry) = stored.get(k) else { break };
        check(
            entry["key"] == c.key.as_str() && entry["members"] == c.members.len(),
            format!("class {k}: key {} with {} members", c.key, c.members.len()),
        );
        let mut report: SynthesisReport = match serde_json::from_value(entry["report"].clone()) {
            Ok(r) => r,
            Err(e) => return input_error(format!("classes[{k}].report: {e}")),
        };
        // Expression dynamics are accepted here: a CEGIS certificate is re-checked against
        // them; an SOS certificate needs the polynomial dynamics (checked in recheck_report).
        let job = SubsystemJob::from_case(&case, c.representative, &Default::default());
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
        if let Err(e) = recheck_report(&problem, &mut report, &format!("class {k}"), &mut check) {
            return input_error(format!("classes[{k}]: {e}"));
        }
        reports.push(report);
    }
    if reports.len() == cls.len() {
        let nb = network_bound(&case, &cls, &reports);
        let stored_upper = v["bound"]["upper_bound"].as_f64().unwrap_or(-1.0);
        check(
            stored_upper >= nb.upper_bound - 1e-12,
            format!(
                "network: P(violation) <= {stored_upper:.6} (recomputed {:.6}; {})",
                nb.upper_bound, nb.method
            ),
        );
        let stored_lower = v["lower_bound"].as_f64().unwrap_or(2.0);
        check(
            stored_lower <= nb.lower_bound + 1e-12,
            format!(
                "network: P(satisfy) >= {stored_lower:.6} (recomputed {:.6})",
                nb.lower_bound
            ),
        );
    }
    if reports.len() == cls.len() {
        check_composition(
            &case,
            &cls,
            &reports,
            &v["bound"]["paper_theorem_4_2"],
            &mut check,
        );
    }
    if failures.is_empty() {
        println!("all checks hold");
        Ok(ExitCode::from(EXIT_OK))
    } else {
        println!("{} check(s) FAILED", failures.len());
        Ok(ExitCode::from(EXIT_UNVERIFIED))
    }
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
    case: &smallgain_model::Case,
    cls: &[smallgain_compose::Class],
    reports: &[SynthesisReport],
    stored: &serde_json::Value,
    check: &mut dyn FnMut(bool, String),
) {
    let nb = network_bound(case, cls, reports);
    match (&nb.paper_theorem_4_2, stored.get("Ok"), stored.get("Err")) {
        (Ok(p), Some(s), _) => {
            let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
            for (name, mine) in [
                ("eta", p.eta),
                ("beta", p.beta),
                ("c", p.c),
                ("kappa", p.kappa),
            ] {
                check(
                    agrees(f(name), mine),
                    format!(
                        "Thm 4.2 composed {name} = {:.6e} (recomputed {mine:.6e})",
                        f(name)
                    ),
                );
            }
            check(
                s["condition_4_3"].as_bool() == Some(p.beta > p.eta),
                format!("Thm 4.2 condition (4.3) beta > eta: {}", p.beta > p.eta),
            );
            check(
                agrees(
                    s["bound"]["value"].as_f64().unwrap_or(f64::NAN),
                    p.bound.value,
                ),
                format!(
                    "Thm 4.2 bound {:.6e} (Theorem 3.3 recomputed)",
                    p.bound.value
                ),
            );
            if let Some(r) = s["varrho"].as_array() {
                let r: Vec<f64> = r.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
                match gain_graph(case, cls, reports) {
                    Ok((g, _)) => {
                        let m = g.scaled_max(&r);
                        check(
                            m < 1.0 && agrees(m, p.kappa),
                            format!(
                                "cycle condition: stored scalings give max_ij r_j k_ij / r_i = {m:.9} < 1"
                            ),
                        );
                    }
                    Err(e) => check(false, format!("gain graph: {}", e.reason)),
                }
            } else {
                println!("         (scalings not listed for this network size; recomputed)");
            }
        }
        (Err(e), None, Some(s)) => {
            let stored_mean = s["max_cycle_mean"].as_f64();
            check(
                match (stored_mean, e.max_cycle_mean) {
                    (Some(a), Some(b)) => agrees(a, b),
                    (None, None) => true,
                    _ => false,
                },
                format!("Thm 4.2 not formed, bound 1: {}", e.reason),
            );
        }
        (mine, _, _) => check(
            false,
            format!(
                "Thm 4.2: the report says {}, recomputed {}",
                if stored.get("Ok").is_some() {
                    "formed"
                } else {
                    "not formed"
                },
                if mine.is_ok() { "formed" } else { "not formed" }
            ),
        ),
    }
}
