//! Re-proving what a report claims, for `smallgain verify` (safety and spec reports): a stored class report
//! against its problem (the certificate re-parsed from its printed text, every condition
//! re-proved by interval branch and bound, the Theorem 3.3 bound recomputed), and a spec
//! report's decomposition and bounds ([`spec`]).

pub mod spec;

use crate::exit::Outcome;
use smallgain_barrier::cegis::{self, CegisSettings};
use smallgain_barrier::synthesis::subsystem_bound;
use smallgain_barrier::{
    verify, CertificateMethod, CsbcProblem, SynthesisOutcome, SynthesisReport, Verification,
};
use smallgain_poly::{parse_poly, Poly, PolyTextError, Var};
use std::fmt;

/// The checks of one `verify` run: each printed as it is made (`ok` or `FAILED`), the failures
/// kept for the verdict.
#[derive(Default)]
pub struct Checks {
    failures: Vec<String>,
}

impl Checks {
    /// Prints one check and remembers it if it failed.
    pub fn record(&mut self, ok: bool, what: String) {
        println!("  {} {what}", if ok { "ok    " } else { "FAILED" });
        if !ok {
            self.failures.push(what);
        }
    }

    /// Prints the verdict: verified if every check held, else unverified.
    pub fn verdict(self) -> Outcome {
        if self.failures.is_empty() {
            println!("all checks hold");
            Outcome::Verified
        } else {
            println!("{} check(s) FAILED", self.failures.len());
            Outcome::Unverified
        }
    }
}

/// A stored certificate whose printed polynomial does not parse back (the report is
/// unreadable, not unverified).
#[derive(Debug)]
pub struct UnparsableCertificate {
    /// `barrier` or `controller`.
    pub what: &'static str,
    /// The stored text.
    pub text: String,
    /// Why it does not parse.
    pub source: PolyTextError,
}

impl fmt::Display for UnparsableCertificate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: `{}`: {}", self.what, self.text, self.source)
    }
}

impl std::error::Error for UnparsableCertificate {}

fn poly_of(text: &str, states: &[Var], what: &'static str) -> Result<Poly, UnparsableCertificate> {
    parse_poly(
        text,
        &|n| states.iter().copied().find(|v| v.name() == n),
        &|_| None,
    )
    .map_err(|source| UnparsableCertificate {
        what,
        text: text.to_string(),
        source,
    })
}

/// Re-checks one stored class report against its problem: re-parses the certificate from its
/// printed text, re-proves every condition, recomputes the Theorem 3.3 bound (the stored one
/// must not be smaller). The report is updated with the recomputed values. `Err`: unreadable.
pub fn recheck_report(
    problem: &CsbcProblem,
    report: &mut SynthesisReport,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) -> Result<(), UnparsableCertificate> {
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
        if !certificate.centring.is_empty() {
            // The certificate is the centred text (`barrier_text` is its rounded expansion).
            certificate.barrier_centred = poly_of(
                &certificate.barrier_centred_text,
                &problem.states,
                "centred barrier",
            )?;
        }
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
