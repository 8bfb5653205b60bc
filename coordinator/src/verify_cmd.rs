//! `smallgain verify DIR/report.json`: re-checks a report without trusting any stored verdict —
//! the classes, every certificate (re-parsed from its printed text and re-proved by interval
//! branch and bound), every subsystem bound and the network bound arithmetic.

use crate::cli::{EXIT_INPUT, EXIT_OK, EXIT_UNVERIFIED};
use crate::csbc_cmd::{load, EMBEDDED_NAME};
use smallgain_poly::{parse_poly, Poly, Var};
use smallgain_worker::barrier::cegis::{self, CegisSettings};
use smallgain_worker::barrier::synthesis::subsystem_bound;
use smallgain_worker::barrier::{
    verify, CertificateMethod, CsbcProblem, SynthesisOutcome, SynthesisReport, Verification,
};
use smallgain_worker::compose::{classes, network_bound};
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
    let case = match load((case_name != EMBEDDED_NAME).then(|| Path::new(case_name))) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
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
        // them; an SOS certificate needs the polynomial dynamics (checked below).
        let problem = match CsbcProblem::from_case_expr(&case, c.representative) {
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
        if let SynthesisOutcome::Verified { certificate } = &mut report.outcome {
            let parsed =
                poly_of(&certificate.barrier_text, &problem.states, "barrier").and_then(|b| {
                    certificate
                        .controller_text
                        .iter()
                        .map(|t| poly_of(t, &problem.states, "controller"))
                        .collect::<Result<Vec<_>, _>>()
                        .map(|k| (b, k))
                });
            match parsed {
                Ok((b, k)) => {
                    certificate.barrier = b;
                    certificate.controller = k;
                }
                Err(e) => return input_error(format!("classes[{k}]: {e}")),
            }
            let ver = match certificate.method {
                CertificateMethod::Cegis => {
                    // A re-check is not a search: a generous budget, so a certificate that was
                    // proved on a busy machine is not reported as failing for lack of time.
                    let budget = CegisSettings {
                        condition_seconds: 600.0,
                        max_boxes: 20_000_000,
                        ..CegisSettings::default()
                    };
                    cegis::verify_certificate(&problem, certificate, &budget)
                }
                CertificateMethod::Sos if problem.is_polynomial() => {
                    verify::verify(&problem, certificate)
                }
                CertificateMethod::Sos => {
                    check(
                        false,
                        format!(
                            "class {k}: an SOS certificate for dynamics that are not polynomial"
                        ),
                    );
                    Verification::default()
                }
            };
            for c in &ver.conditions {
                check(
                    c.proved,
                    format!(
                        "class {k}: {} (proved lower bound {})",
                        c.name,
                        c.proved_lower_bound
                            .map(|x| format!("{x:+.3e}"))
                            .unwrap_or_else(|| "-".into())
                    ),
                );
            }
            let b = subsystem_bound(&problem, certificate.eta, &certificate.sum_form);
            check(
                certificate.bound.value >= b.value - 1e-12,
                format!(
                    "class {k}: bound {:.6e} (recomputed {:.6e}, Theorem 3.3 {:?})",
                    certificate.bound.value, b.value, b.case
                ),
            );
            certificate.bound = b;
            certificate.verification = ver;
        } else {
            println!("         class {k}: no verified certificate: bound 1");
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
    if failures.is_empty() {
        println!("all checks hold");
        Ok(ExitCode::from(EXIT_OK))
    } else {
        println!("{} check(s) FAILED", failures.len());
        Ok(ExitCode::from(EXIT_UNVERIFIED))
    }
}
