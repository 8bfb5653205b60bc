//! Flags on a proved bound that is of no use: trivial (`P(satisfy) ≥ 0`) or weak (below
//! [`WEAK_BELOW`]), with the dominant reason read off the bound's breakdown — a class without a
//! certificate, the union over `N` subsystems, or inside the dominant class's Theorem 3.3 bound
//! (eq. 3.7) the `η/β` term, the `T·c/β` (and higher) terms, or the tube form's noise tail — and
//! the `require = P` threshold (`run --require P`, exit 5). `run` prints these on stdout and
//! `report.md` repeats them (`super::md`).

use super::schema::SafetyReport;
use smallgain_barrier::SynthesisOutcome;

/// A proved lower bound below this is flagged as weak (a 10 % chance of violation or more).
pub const WEAK_BELOW: f64 = 0.9;

/// A flagged bound: how bad it is and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Weakness {
    /// `P(satisfy) ≥ 0` (nothing proved), else merely weak.
    pub trivial: bool,
    /// The dominant reason, one sentence.
    pub reason: String,
}

impl Weakness {
    /// The one-line flag (`TRIVIAL BOUND: …` / `WEAK BOUND: …`).
    pub fn line(&self) -> String {
        if self.trivial {
            format!(
                "TRIVIAL BOUND: nothing is proved (P(satisfy) >= 0): {}",
                self.reason
            )
        } else {
            format!(
                "WEAK BOUND: below {WEAK_BELOW} (at least a 10 % chance of violation is allowed): {}",
                self.reason
            )
        }
    }
}

/// The flag of a safety report's bound, `None` when it is at least [`WEAK_BELOW`].
pub fn assess(r: &SafetyReport) -> Option<Weakness> {
    let lower = r.lower_bound;
    if lower >= WEAK_BELOW {
        return None;
    }
    Some(Weakness {
        trivial: lower <= 0.0,
        reason: dominant_reason(r),
    })
}

/// Why the network's bound is what it is (the largest contribution to `P(violate)`).
fn dominant_reason(r: &SafetyReport) -> String {
    // A class without a (verified) certificate counts with bound 1: that alone decides.
    for (k, c) in r.classes.iter().enumerate() {
        let why = match (&c.failure, &c.report.outcome) {
            (Some(f), _) => Some(format!("its job was not solved ({f})")),
            (None, SynthesisOutcome::NoCertificate { reason }) => {
                Some(format!("no certificate ({reason})"))
            }
            (None, SynthesisOutcome::Unverified { reason, .. }) => {
                Some(format!("its certificate failed verification ({reason})"))
            }
            (None, SynthesisOutcome::Verified { .. }) => None,
        };
        if let Some(why) = why {
            return format!(
                "class {k} ({} member(s), e.g. subsystem {}) has bound 1: {why}",
                c.members, c.representative
            );
        }
    }
    let union = r.bound.method.starts_with("union bound");
    let dominant = if union {
        r.classes.iter().enumerate().max_by(|a, b| {
            let f = |c: &super::schema::ClassEntry| c.members as f64 * c.report.outcome.bound();
            f(a.1).total_cmp(&f(b.1))
        })
    } else {
        r.classes.iter().enumerate().min_by(|a, b| {
            a.1.report
                .outcome
                .bound()
                .total_cmp(&b.1.report.outcome.bound())
        })
    };
    let Some((k, c)) = dominant else {
        return "the network has no classes".into();
    };
    let b = c.report.outcome.bound();
    let inner = inside_class(c, r.horizon);
    let n: usize = r.classes.iter().map(|c| c.members).sum();
    if union && b < 0.5 && n > 1 {
        let total: f64 = r
            .classes
            .iter()
            .map(|c| c.members as f64 * c.report.outcome.bound())
            .sum();
        format!(
            "the union over N = {n} subsystems: P(violate) <= sum of the subsystem bounds = {total:.3e}; \
             class {k} contributes {} x {b:.3e} ({inner})",
            c.members
        )
    } else {
        format!("class {k}'s own bound is {b:.3e} ({inner})")
    }
}

/// The dominant term of one class's Theorem 3.3 bound (eq. 3.7), or the tube form's tail.
fn inside_class(c: &super::schema::ClassEntry, horizon: u32) -> String {
    let Some(cert) = c.report.outcome.certificate() else {
        return "no certificate".into();
    };
    if let Some(t) = &cert.tube {
        return format!(
            "tube form: {} noise draws x P(|s| > {:.3} sigma) = {:.3e}",
            t.draws, t.radius, t.bound
        );
    }
    if let Some(g) = &cert.grid {
        return format!(
            "grid form: max of the table B_0 over X0 = {:.3e} (log10 {:.3}; the worst-case dynamic programme on {} cells, proved)",
            cert.bound.value,
            g.log10_bound,
            g.log10_b.first().map_or(0, Vec::len)
        );
    }
    let ratio = if cert.beta > 0.0 {
        cert.eta / cert.beta
    } else {
        f64::INFINITY
    };
    let rest = (cert.bound.value - ratio).max(0.0);
    if ratio >= rest {
        format!(
            "dominated by eta/beta = {:.3e}/{:.3e} = {ratio:.3e}: the barrier's level on the initial set is too close to its level on the unsafe set",
            cert.eta, cert.beta
        )
    } else {
        format!(
            "dominated by the T*c/beta terms = {rest:.3e} (T = {horizon}, c = {:.3e}, beta = {:.3e}): the per-step growth of the barrier over the horizon",
            cert.sum_form.c_bar, cert.beta
        )
    }
}

/// The `require = P` check: `Some(line)` when the proved lower bound is below `required`.
pub fn below_required(lower: f64, required: Option<f64>) -> Option<String> {
    let p = required?;
    (lower < p).then(|| {
        format!(
            "BELOW REQUIRED: the proved P(satisfy) >= {} is below the required {p} (exit 5)",
            (lower * 1e6).floor() / 1e6
        )
    })
}

/// The lines `report.md`'s `## Bound` adds: the weakness flag and the `require` check.
pub fn md_lines(r: &SafetyReport, required: Option<f64>) -> Vec<String> {
    let mut out: Vec<String> = assess(r).map(|w| w.line()).into_iter().collect();
    out.extend(below_required(r.lower_bound, required));
    out
}

/// Whether the paper's Theorem 4.2 composition means anything for this case: a network of
/// more than one subsystem coupled through internal inputs (without coupling there is nothing
/// to compose, and its max-form constants are not used).
pub fn composition_meaningful(case: &smallgain_model::Case) -> bool {
    case.network.count > 1 && !case.subsystem.internal_inputs.is_empty()
}

/// Which rows of a certificate's constants table mean something: none of the barrier
/// constants for the tube form (placeholders), and no internal-input gains (`ρ̄`, `ρ`, `ρ/α`)
/// or max-form constants without internal inputs.
pub fn constants_shown(
    cert: &smallgain_barrier::Certificate,
    coupled: bool,
) -> impl Fn(&str) -> bool {
    let tube = cert.tube.is_some() || cert.grid.is_some();
    move |name: &str| {
        if tube {
            return false;
        }
        let gains = name.contains('ρ') || name.contains("max form");
        coupled || !gains
    }
}

/// Why the paper's composed bound is trivial (appended after its number), or nothing.
pub fn paper_trivial_reason(p: &smallgain_compose::PaperComposition, horizon: u32) -> String {
    if p.bound.value < 1.0 {
        return String::new();
    }
    let why = if !p.condition_4_3 {
        format!("the composed eta = {:.3e} >= beta = {:.3e}", p.eta, p.beta)
    } else if p.kappa >= 1.0 {
        format!("the composed kappa = {:.6} >= 1", p.kappa)
    } else if p.c * f64::from(horizon) >= p.beta {
        format!(
            "T * c = {horizon} x {:.3e} >= beta = {:.3e} (the max form's c is large)",
            p.c, p.beta
        )
    } else {
        "the constants give nothing".to_string()
    };
    format!(" (trivial: {why})")
}

/// A tube's box as `x ∈ [lo, hi] × …`.
pub fn tube_box(b: &[(String, f64, f64)]) -> String {
    b.iter()
        .map(|(x, lo, hi)| format!("{x} ∈ [{lo}, {hi}]"))
        .collect::<Vec<_>>()
        .join(" × ")
}

/// What [`print_flags`] decided.
#[derive(Clone, Copy, Debug)]
pub struct Judged {
    /// `BelowRequired` when the proved bound is below the required one, else `Verified`.
    pub outcome: crate::exit::Outcome,
    /// The bound is trivial (`P(satisfy) ≥ 0`).
    pub trivial: bool,
}

/// Prints the weakness flag and the `require` check under `run`'s summary.
pub fn print_flags(r: &SafetyReport, required: Option<f64>) -> Judged {
    let w = assess(r);
    if let Some(w) = &w {
        println!("  {}", w.line());
    }
    let below = below_required(r.lower_bound, required);
    if let Some(line) = &below {
        println!("  {line}");
    }
    Judged {
        outcome: if below.is_some() {
            crate::exit::Outcome::BelowRequired
        } else {
            crate::exit::Outcome::Verified
        },
        trivial: w.is_some_and(|w| w.trivial),
    }
}

/// The flag of a spec run's bound (stdout): trivial or weak, with the largest element bound
/// (Theorem 5.6 sums them over the accepting runs of the complement).
pub fn spec_flag(r: &super::schema::SpecReport) -> Option<String> {
    if r.lower_bound >= WEAK_BELOW {
        return None;
    }
    let worst = r
        .spec
        .elements
        .iter()
        .max_by(|a, b| a.bound.total_cmp(&b.bound))
        .map(|e| {
            format!(
                "the largest reachability element bound is ({}, {}, {}, T_h = {}): {:.3e}",
                e.q, e.q1, e.q2, e.horizon, e.bound
            )
        })
        .unwrap_or_else(|| "no reachability elements".into());
    Some(if r.lower_bound <= 0.0 {
        format!("TRIVIAL BOUND: nothing is proved (P(satisfy) >= 0): {worst}")
    } else {
        format!("WEAK BOUND: below {WEAK_BELOW}: {worst}")
    })
}
