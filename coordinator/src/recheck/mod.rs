//! Re-proving what a report claims, for `smallgain verify` (safety and spec reports): a stored
//! class report against its problem (the certificate re-parsed from its printed text, every
//! condition of Definition 3.2 re-proved by interval branch and bound, Lemma 6.1's max form
//! recomputed from the sum form and the stored conversion parameters, the gain `ρ/α`, the
//! Theorem 3.3 bound), the case the report is checked against ([`case`]), the field-by-field
//! comparison of a report with its recomputation ([`claims`]), and the safety ([`safety`])
//! and spec ([`spec`]) reports' network-level claims.

pub mod case;
pub mod claims;
pub mod safety;
pub mod spec;

use crate::exit::Outcome;
use smallgain_barrier::cegis::{self, CegisSettings};
use smallgain_barrier::centring::recompute_centring;
use smallgain_barrier::forms::certificate_bound;
use smallgain_barrier::forms::tube::{adopt_placeholders, canonical_tube, prove_tube};
use smallgain_barrier::sum_to_max::sum_to_max;
use smallgain_barrier::synthesis::gain_of;
use smallgain_barrier::{
    verify, CertificateMethod, CsbcProblem, SynthesisOutcome, SynthesisReport, Verification,
};
use smallgain_poly::{parse_poly, Poly, PolyTextError, Var};
use std::fmt;

/// The longest line a check prints (characters).
const MAX_LINE_CHARS: usize = 400;

/// The checks of one `verify` run: each printed as it is made (`ok` or `FAILED`), the failures
/// kept for the verdict.
#[derive(Default)]
pub struct Checks {
    failures: Vec<String>,
}

impl Checks {
    /// Prints one check and remembers it if it failed.
    pub fn record(&mut self, ok: bool, what: String) {
        // A line quotes report text only in excerpts; this keeps any line short regardless.
        let what = match what.char_indices().nth(MAX_LINE_CHARS) {
            Some((i, _)) => format!("{}…", &what[..i]),
            None => what,
        };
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

/// The status rule of every report (safety and spec alike): `complete` exactly when no job
/// has a `failure`, and a failed job has no certificate (it counts with bound 1, so a
/// certificate kept beside a failure is a claim nothing proved). `jobs`: each job's label
/// for the messages (`class 3`, `partition set 1 class 0`) and its entry.
pub fn check_status<'a>(
    status: crate::report::schema::Status,
    jobs: impl IntoIterator<Item = (String, &'a crate::report::schema::ClassEntry)>,
    check: &mut dyn FnMut(bool, String),
) {
    let mut failed = 0;
    for (what, c) in jobs {
        if c.failure.is_some() {
            failed += 1;
            check(
                matches!(c.report.outcome, SynthesisOutcome::NoCertificate { .. }),
                format!("{what}: failed, so no certificate"),
            );
        }
    }
    check(
        (status == crate::report::schema::Status::Complete) == (failed == 0),
        format!("status {status}: {failed} job(s) with a failure"),
    );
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
        write!(
            f,
            "{}: `{}`: {}",
            self.what,
            crate::report::schema::limits::excerpt(&self.text),
            self.source
        )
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
/// must not be smaller). The report is updated to what the case and the printed certificate
/// determine (docs/report-schema.md, "Claims"): the subsystem index, the verification, the
/// max form from the sum form and the stored `π`, `π̄`, `δ̄`, the gain and the bound; what is
/// not a claim (timings, solver evidence, CEGIS history) is kept. `Err`: unreadable.
pub fn recheck_report(
    problem: &CsbcProblem,
    report: &mut SynthesisReport,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) -> Result<(), UnparsableCertificate> {
    report.subsystem = problem.index;
    if let SynthesisOutcome::Verified { certificate } = &mut report.outcome {
        certificate.subsystem = problem.index;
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
        // Fields naming variables (controller per input, centring, tube) name exactly the
        // subsystem's, in order (checked before the centring is recomputed).
        if let Err(e) = smallgain_barrier::forms::check_names(problem, certificate) {
            check(false, format!("{what}: {e}"));
        }
        // The centring and the user-unit barrier are recomputed (claims like the rest; a
        // changed centring shows as a changed claim).
        recompute_centring(problem, certificate);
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
            CertificateMethod::Tube => match &certificate.tube {
                Some(t) => prove_tube(
                    problem,
                    &certificate.controller,
                    &t.tube,
                    t.radius,
                    2_000_000,
                )
                .unwrap_or_else(|e| {
                    check(false, format!("{what}: tube: {e}"));
                    Verification::default()
                }),
                None => {
                    check(
                        false,
                        format!("{what}: a tube certificate without its tube"),
                    );
                    Verification::default()
                }
            },
            CertificateMethod::Exp => exp_verification(problem, certificate, what, check),
            CertificateMethod::Grid => grid_verification(problem, certificate, what, check),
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
        let ver = keep_non_claims(ver, &certificate.verification, certificate.method);
        let m = &certificate.max_form;
        let tube = certificate
            .tube
            .clone()
            .filter(|_| certificate.method == CertificateMethod::Tube);
        if let Some(t) = tube {
            // A tube certificate's barrier fields are placeholders: the canonical ones are
            // claims too (nothing else may be stored there).
            let canon = canonical_tube(problem, certificate, t, &ver);
            adopt_placeholders(certificate, canon);
        } else {
            match sum_to_max(
            certificate.sum_form,
            m.conversion,
            m.pi,
            m.pi_bar.unwrap_or(0.0),
            m.delta_bar,
        ) {
            Some(recomputed) => certificate.max_form = recomputed,
            None => check(
                false,
                format!(
                    "{what}: max form: pi = {}, pi_bar = {:?}, delta_bar = {} are outside Lemma 6.1's ranges",
                    m.pi, m.pi_bar, m.delta_bar
                ),
            ),
        }
            certificate.gain = gain_of(certificate.max_form.rho, certificate.alpha);
        }
        finish(problem, certificate, ver, what, check);
    } else {
        println!("         {what}: no verified certificate: bound 1");
    }
    Ok(())
}

/// A grid certificate re-proved from its printed table: every fixed cell at 1, every free
/// cell's Bellman inequality at every step, recomputed by `grid::check`; the placeholder
/// barrier fields are claims too (canonical ones adopted).
fn grid_verification(
    problem: &CsbcProblem,
    certificate: &mut smallgain_barrier::Certificate,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) -> Verification {
    use smallgain_barrier::forms::grid;
    let Some(g) = certificate.grid.clone() else {
        check(
            false,
            format!("{what}: a grid certificate without its table"),
        );
        return Verification::default();
    };
    check(
        g.controller_text == certificate.controller_text,
        format!("{what}: grid: the table's controller is the certificate's"),
    );
    match grid::check(problem, &certificate.controller, &g) {
        Ok(proof) => {
            let ver = grid::certificate::verification(
                &proof,
                problem.horizon,
                certificate.verification.seconds,
            );
            let canon = grid::certificate::grid_certificate(
                problem,
                certificate.controller.clone(),
                g,
                ver.clone(),
            );
            *certificate = smallgain_barrier::Certificate {
                bound: certificate.bound,
                certified_event: certificate.certified_event,
                verification: certificate.verification.clone(),
                ..canon
            };
            ver
        }
        Err(e) => {
            check(false, format!("{what}: {e}"));
            // A table that does not prove anything bounds nothing: the recomputed bound is 1.
            certificate.grid = None;
            Verification::default()
        }
    }
}

/// An exponential certificate re-proved from its printed exponent, controller, `κ̄` and `c̄`;
/// `η` is a function of the printed exponent and is recomputed (a claim).
fn exp_verification(
    problem: &CsbcProblem,
    certificate: &mut smallgain_barrier::Certificate,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) -> Verification {
    match smallgain_barrier::forms::exp::prove_exp(
        problem,
        &certificate.barrier,
        &certificate.controller,
        certificate.sum_form.kappa_bar,
        certificate.sum_form.c_bar,
    ) {
        Ok((v, eta)) => {
            certificate.eta = eta;
            // The form's fixed fields are claims too: `B = exp(q)` in user units with β = 1,
            // no internal-input gain and no centred text (nothing else may be stored there).
            certificate.beta = 1.0;
            certificate.alpha = 0.0;
            certificate.sum_form.rho_bar = 0.0;
            certificate.barrier_centred_text = String::new();
            certificate.barrier_centred = Poly::zero();
            v
        }
        Err(e) => {
            check(false, format!("{what}: exp: {e}"));
            Verification::default()
        }
    }
}

/// The bound and the certified event recomputed from the re-run verification `ver` (which
/// replaces the stored one).
fn finish(
    problem: &CsbcProblem,
    certificate: &mut smallgain_barrier::Certificate,
    ver: Verification,
    what: &str,
    check: &mut dyn FnMut(bool, String),
) {
    let b = certificate_bound(problem, certificate);
    check(
        // One-sided: a printed bound below its recomputation is not proved (the recomputed
        // bound is rounded up by a few units in the last place, which absorbs a JSON round
        // trip of an honest value).
        certificate.bound.value >= b.value * (1.0 - f64::EPSILON),
        format!(
            "{what}: bound {:.6e} (recomputed {:.6e}, {})",
            certificate.bound.value,
            b.value,
            b.case.source()
        ),
    );
    certificate.bound = b;
    certificate.verification = ver;
    let event = smallgain_barrier::exit::event_of(problem, certificate);
    check(
        event != smallgain_barrier::CertifiedEvent::None,
        format!("{what}: certified event: {}", event.describe()),
    );
    certificate.certified_event = event;
}

/// The re-run verification with what is not a claim taken from the stored one: its seconds,
/// and for a CEGIS certificate (re-checked with `verify`'s own, larger budget) every
/// condition's diagnostics (sampled minimum, proved lower bound, witness, boxes) — its names
/// and proved flags stay claims. An SOS certificate's verification is deterministic and is
/// compared whole.
fn keep_non_claims(
    mut ver: Verification,
    stored: &Verification,
    method: CertificateMethod,
) -> Verification {
    ver.seconds = stored.seconds;
    if method == CertificateMethod::Cegis && ver.conditions.len() == stored.conditions.len() {
        for (c, s) in ver.conditions.iter_mut().zip(&stored.conditions) {
            c.sampled_min = s.sampled_min;
            c.proved_lower_bound = s.proved_lower_bound;
            c.witness = s.witness.clone();
            c.boxes = s.boxes;
        }
    }
    ver
}
