//! `run --diagnose` (and, briefly, every run whose bound is trivial): which condition of the
//! bound binds, and a small sweep on one representative class — the barrier degree raised, the
//! horizon halved, the state set `X` narrowed towards the initial set (a derived internal-input
//! set `W` narrows with it) — with the subsystem bound and the network bound each change gives.
//!
//! The sweep re-solves only the dominant class (the one contributing most to `P(violate)`),
//! one job per change, through the run's own pipeline (workers and cache). The network bound of
//! a change is the run's union bound (or best single subsystem) with that class's bound
//! replaced; the other classes keep theirs. Nothing here is written to `report.json`: the
//! diagnosis is advice, not a proof (the variants' certificates are verified like any other,
//! but they certify another case).

use crate::pipeline::Pipeline;
use crate::report::schema::SafetyReport;
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport, SynthesisSettings};
use smallgain_compose::Class;
use smallgain_model::{Case, Interval};

/// One change of the sweep.
struct Variant {
    /// What was changed, for the user (`barrier degree 2 -> 4`).
    what: String,
    /// The job of the changed class.
    job: SubsystemJob,
}

/// Prints the diagnosis of `report` (the run's classes and jobs) on stdout. `full`: asked for
/// with `--diagnose` (else it was triggered by a trivial bound and says so).
pub fn diagnose(
    pipeline: &mut Pipeline,
    case: &Case,
    classes: &[Class],
    jobs: &[SubsystemJob],
    report: &SafetyReport,
    full: bool,
) {
    let Some(k) = dominant_class(report) else {
        return;
    };
    let entry = &report.classes[k];
    println!(
        "diagnosis{}: class {k} ({} member(s), e.g. subsystem {}) dominates the bound",
        if full {
            ""
        } else {
            " (the bound is trivial; `--diagnose` asks for this on any run)"
        },
        entry.members,
        entry.representative
    );
    println!("  binds:        {}", binding(&entry.report, report.horizon));
    if separates_not(&entry.report) {
        for line in separation_hint(case) {
            println!("  cause:        {line}");
        }
    }
    if let Some(w) = internal_inputs(case, &entry.report) {
        println!("  W:            {w}");
    }
    // A trivial bound spread over many classes: no change to one class can help, so the
    // automatic diagnosis says so instead of re-solving it (`--diagnose` still sweeps).
    if !full && network_lower_with(report, k, 0.0) <= 0.0 {
        let rest = union_sum_with(report, k, 0.0);
        println!(
            "  sweep:        not run: with class {k}'s bound at 0 the other classes' bounds still \
             sum to {rest:.3e} >= 1, so no change to one class helps (`--diagnose` sweeps anyway)"
        );
        return;
    }
    let (variants, refused) = variants(case, classes[k].representative, &jobs[k]);
    for r in &refused {
        println!("  not proposed: {r}");
    }
    if variants.is_empty() {
        println!(
            "  suggestion:   no change of the sweep passes `check` here; {}",
            LEFT_TO_THE_USER
        );
        return;
    }
    let vjobs: Vec<SubsystemJob> = variants.iter().map(|v| v.job.clone()).collect();
    let solved = pipeline.solve(&vjobs, &mut |_, _, _, _| {});
    let collected = match solved.collect(&vjobs, &|i| variants[i].what.clone()) {
        Ok(c) => c,
        Err(e) => {
            println!("  sweep:        not run: {e}");
            return;
        }
    };
    println!(
        "  sweep (class {k} alone re-solved; now subsystem bound {:.3e}, network P(satisfy) >= {:.6}):",
        entry.report.outcome.bound(),
        report.lower_bound
    );
    let mut best: Option<(f64, &str)> = None;
    let mut unfinished: Vec<&str> = Vec::new();
    for ((v, r), failure) in variants
        .iter()
        .zip(&collected.reports)
        .zip(&collected.failures)
    {
        if let Some(why) = failure {
            println!(
                "    {:<52} not finished ({why}): unknown whether it helps",
                v.what
            );
            unfinished.push(&v.what);
            continue;
        }
        let b = r.outcome.bound();
        let lower = network_lower_with(report, k, b);
        let same = |why: &str| matches!(&entry.report.outcome, SynthesisOutcome::NoCertificate { reason } if reason == why);
        let how = match &r.outcome {
            SynthesisOutcome::Verified { .. } => String::new(),
            SynthesisOutcome::NoCertificate { reason } if same(reason) => {
                " (no certificate, the same reason)".to_string()
            }
            SynthesisOutcome::NoCertificate { reason } => format!(" (no certificate: {reason})"),
            SynthesisOutcome::Unverified { reason, .. } => format!(" (unverified: {reason})"),
        };
        println!(
            "    {:<52} subsystem bound {b:.3e}, network P(satisfy) >= {lower:.6}{how}",
            v.what
        );
        if lower > report.lower_bound && best.is_none_or(|(l, _)| lower > l) {
            best = Some((lower, &v.what));
        }
    }
    let finished = variants.len() - unfinished.len();
    println!(
        "  solved:       {finished} of {} change(s){}",
        variants.len(),
        if unfinished.is_empty() {
            String::new()
        } else {
            format!("; not finished: {}", unfinished.join("; "))
        }
    );
    match best {
        Some((l, what)) => println!("  suggestion:   {what} (network P(satisfy) >= {l:.6})"),
        None if !unfinished.is_empty() => {
            let head = if finished == 0 {
                "no change of the sweep finished".to_string()
            } else {
                format!("none of the {finished} finished change(s) helps")
            };
            println!(
                "  suggestion:   {head}; {} did not finish, so whether {} is unknown (run \
                 `--diagnose` again with a longer `--job-timeout`); {LEFT_TO_THE_USER}",
                unfinished.len(),
                if unfinished.len() == 1 {
                    "it helps"
                } else {
                    "they help"
                }
            )
        }
        None => println!("  suggestion:   none of these changes helps; {LEFT_TO_THE_USER}"),
    }
}

/// What the sweep cannot try for the user: changes of the model itself.
const LEFT_TO_THE_USER: &str = "a larger margin between the initial and unsafe sets, less noise \
     or a stronger input are left (changes of the model: yours to make)";

/// The class contributing most to `P(violate)` (members × bound; ties: the first).
fn dominant_class(r: &SafetyReport) -> Option<usize> {
    (0..r.classes.len()).max_by(|&a, &b| {
        let f = |k: usize| r.classes[k].members as f64 * r.classes[k].report.outcome.bound();
        f(a).total_cmp(&f(b)).then(b.cmp(&a))
    })
}

/// Which condition binds in one class's result.
fn binding(r: &SynthesisReport, horizon: u32) -> String {
    let cert = match &r.outcome {
        SynthesisOutcome::NoCertificate { reason } => {
            return format!("no certificate: {reason}");
        }
        SynthesisOutcome::Unverified { reason, .. } => {
            return format!("the certificate failed verification: {reason}");
        }
        SynthesisOutcome::Verified { certificate } => certificate,
    };
    if let Some(t) = &cert.tube {
        return format!(
            "the tube form's noise tail: {} draws x P(|s| > {:.3} sigma) = {:.3e}; a wider box between the initial and unsafe sets raises the radius",
            t.draws, t.radius, t.bound
        );
    }
    let ratio = cert.eta / cert.beta;
    let rest = (cert.bound.value - ratio).max(0.0);
    if ratio >= 1.0 {
        format!(
            "eta = {:.6} >= beta = {:.6} (condition eta < beta of Definition 3.2 fails): the barrier cannot separate the initial set from the unsafe set",
            cert.eta, cert.beta
        )
    } else if ratio >= rest {
        format!(
            "eta/beta = {ratio:.3e} (initial set vs unsafe set) is the larger term of Theorem 3.3"
        )
    } else {
        format!(
            "the growth term over T = {horizon} steps ({rest:.3e}; c = {:.3e}, beta = {:.3e}) is the larger term of Theorem 3.3: a shorter horizon or a smaller c helps",
            cert.sum_form.c_bar, cert.beta
        )
    }
}

/// Whether the class's result fails because its barrier does not separate the initial set from
/// the unsafe set (`η ≥ β`, of a certificate or of the best candidate the synthesis found).
fn separates_not(r: &SynthesisReport) -> bool {
    match &r.outcome {
        SynthesisOutcome::Verified { certificate: c } => c.tube.is_none() && c.eta >= c.beta,
        SynthesisOutcome::NoCertificate { reason } => {
            reason.contains("≥ β") || reason.contains("does not separate")
        }
        SynthesisOutcome::Unverified { .. } => false,
    }
}

/// `η ≥ β` in the user's terms: which sets (by region name, with their boxes in user units),
/// how far apart they are on each state, what the certificate must hold against (noise, the
/// neighbour range `W`), and what to change.
fn separation_hint(case: &Case) -> Vec<String> {
    let t = &case.subsystem;
    let region = |name: &str| case.regions.iter().find(|r| r.name == name);
    let boxes = |name: &str| region(name).map_or_else(Vec::new, |r| r.set.boxes.clone());
    let init = boxes(&case.safety.initial);
    let mut out = vec![format!(
        "eta >= beta means the barrier is not lower on the initial set `{}` ({}) than on the \
         unsafe set ({}): no certificate of this form separates them within {} steps",
        case.safety.initial,
        describe_boxes(&init),
        case.safety
            .unsafe_regions
            .iter()
            .map(|u| format!("`{u}`: {}", describe_boxes(&boxes(u))))
            .collect::<Vec<_>>()
            .join("; "),
        case.safety.horizon
    )];
    let mut gaps = Vec::new();
    for x in &t.states {
        let gap = init
            .iter()
            .filter_map(|b| b.get(x))
            .flat_map(|i| {
                (case.safety.unsafe_regions.iter())
                    .flat_map(|u| boxes(u))
                    .filter_map(|b| b.get(x))
                    .map(move |u| (u.lo - i.hi).max(i.lo - u.hi).max(0.0))
            })
            .fold(f64::INFINITY, f64::min);
        if gap.is_finite() {
            gaps.push(format!("{x}: {gap}"));
        }
    }
    if !gaps.is_empty() {
        out.push(format!(
            "the smallest distance from the initial box to an unsafe box, per state: {}",
            gaps.join(", ")
        ));
    }
    let noise: Vec<&str> = t.noise.iter().map(|n| n.0.as_str()).collect();
    let w = if t.internal_inputs.is_empty() {
        String::new()
    } else {
        match &t.internal_input_set {
            Some(b) => format!(
                "; the neighbours' outputs {} range over W = {} (given), and the certificate must \
                 hold for all of it",
                t.internal_inputs.join(", "),
                describe_boxes(std::slice::from_ref(b))
            ),
            None => format!(
                "; the neighbours' outputs {} range over W derived from their state set X: a \
                 narrower X narrows W",
                t.internal_inputs.join(", ")
            ),
        }
    };
    out.push(format!(
        "what to change: a smaller initial set `{}` or unsafe sets farther from it, less noise \
         ({}), a shorter horizon (now {}), or a stronger input ({}){w}",
        case.safety.initial,
        if noise.is_empty() {
            "none in the model".to_string()
        } else {
            noise.join(", ")
        },
        case.safety.horizon,
        if t.inputs.is_empty() {
            "the model has none".to_string()
        } else {
            format!("now {}", describe_boxes(std::slice::from_ref(&t.input_set)))
        }
    ));
    out
}

/// Boxes in user units: `T in [19.5, 20]` (several joined by ` or `).
fn describe_boxes(bs: &[smallgain_model::BoxSet]) -> String {
    if bs.is_empty() {
        return "no box".into();
    }
    bs.iter()
        .map(|b| {
            b.bounds
                .iter()
                .map(|(n, i)| format!("{n} in [{}, {}]", i.lo, i.hi))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect::<Vec<_>>()
        .join(" or ")
}

/// The internal-input set and what it costs in the sum form (`ρ̄·max|w|²` against `c̄`).
fn internal_inputs(case: &Case, r: &SynthesisReport) -> Option<String> {
    let t = &case.subsystem;
    if t.internal_inputs.is_empty() {
        return None;
    }
    let (set, how) = match &t.internal_input_set {
        Some(b) => (b.clone(), "given"),
        None => return Some("derived from the outputs over X (narrowing X narrows it)".into()),
    };
    let max_sq: f64 = t
        .internal_inputs
        .iter()
        .filter_map(|w| set.get(w))
        .map(|iv| iv.lo.abs().max(iv.hi.abs()).powi(2))
        .sum();
    let text = set
        .bounds
        .iter()
        .map(|(n, i)| format!("{n} in [{}, {}]", i.lo, i.hi))
        .collect::<Vec<_>>()
        .join(", ");
    let cost = r
        .outcome
        .certificate()
        .filter(|c| c.tube.is_none())
        .map(|c| {
            let w = c.sum_form.rho_bar * max_sq;
            format!(
                "; rho_bar * max|w|^2 = {w:.3e} against c_bar = {:.3e}{}",
                c.sum_form.c_bar,
                if w > c.sum_form.c_bar {
                    " (W too large: it dominates the per-step growth)"
                } else {
                    ""
                }
            )
        })
        .unwrap_or_default();
    Some(format!("{text} ({how}){cost}"))
}

/// The sweep's changes of the representative `rep`'s job that pass `check`'s validation (the
/// SOS program's largest Gram block within the limit, the changed class's problem formed), and
/// why each other one is not proposed.
fn variants(case: &Case, rep: usize, job: &SubsystemJob) -> (Vec<Variant>, Vec<String>) {
    let mut out = Vec::new();
    let mut refused = Vec::new();
    let d = job.settings.barrier_degree;
    let mut consider =
        |what: String, c: Case, settings: SynthesisSettings| match passes_check(&c, rep, &settings)
        {
            Ok(()) => out.push(Variant {
                what,
                job: SubsystemJob::from_case(&c, rep, &settings),
            }),
            Err(why) => refused.push(format!("{what}: `check` would refuse it ({why})")),
        };
    if d + 2 <= 8 {
        let mut settings = job.settings.clone();
        settings.barrier_degree = d + 2;
        let mut c = case.clone();
        c.synthesis.barrier_degree = d + 2;
        consider(format!("barrier degree {d} -> {}", d + 2), c, settings);
    }
    let t = case.safety.horizon;
    if t >= 2 {
        let mut c = case.clone();
        c.safety.horizon = t / 2;
        consider(
            format!("horizon {t} -> {} (another task)", t / 2),
            c,
            job.settings.clone(),
        );
    }
    if let Some((c, what)) = narrowed(case) {
        consider(what, c, job.settings.clone());
    }
    (out, refused)
}

/// `check`'s validation of a changed case: its SOS program's estimated largest Gram block
/// within the limit (`smallgain_model::case_file::largest_gram_block`, the limit from the
/// environment as `check` reads it) and the changed class's problem formed.
fn passes_check(c: &Case, rep: usize, settings: &SynthesisSettings) -> Result<(), String> {
    let limit = smallgain_model::limits::Limits::from_env()
        .unwrap_or_default()
        .max_gram;
    let side = smallgain_model::case_file::largest_gram_block(c);
    if side > limit {
        return Err(format!(
            "its SOS program's largest Gram block would be {side} > {limit}, the limit \
             (SMALLGAIN_MAX_GRAM raises it)"
        ));
    }
    match SubsystemJob::from_case(c, rep, settings).problem() {
        Ok(_) | Err(smallgain_barrier::ProblemError::Infeasible(_)) => Ok(()),
        Err(e) => Err(e.to_string()),
    }
}

/// The case with its state set `X` (one box) halved on every axis towards the least box that
/// holds the initial region's box and meets every unsafe box, the regions clipped to it; `None`
/// when `X` is not one box. (Another model: the certificate then assumes the states stay in the
/// smaller `X`.)
fn narrowed(case: &Case) -> Option<(Case, String)> {
    let t = &case.subsystem;
    if t.state_set.boxes.len() != 1 {
        return None;
    }
    let init = case
        .regions
        .iter()
        .find(|r| r.name == case.safety.initial)?
        .set
        .boxes
        .first()?
        .clone();
    let unsafe_boxes: Vec<_> = case
        .regions
        .iter()
        .filter(|r| case.safety.unsafe_regions.contains(&r.name))
        .flat_map(|r| r.set.boxes.iter().cloned())
        .collect();
    let mut c = case.clone();
    let x = &mut c.subsystem.state_set.boxes[0];
    let mut changed = Vec::new();
    for (name, iv) in &mut x.bounds {
        let Some(i0) = init.get(name) else { continue };
        // What must stay: the initial box, and a part of every unsafe box.
        let (mut keep_lo, mut keep_hi) = (i0.lo, i0.hi);
        for u in unsafe_boxes.iter().filter_map(|b| b.get(name)) {
            keep_lo = keep_lo.min(u.hi);
            keep_hi = keep_hi.max(u.lo);
        }
        let new = Interval {
            lo: iv.lo + (keep_lo - iv.lo).max(0.0) / 2.0,
            hi: iv.hi - (iv.hi - keep_hi).max(0.0) / 2.0,
        };
        if new.hi - new.lo < iv.hi - iv.lo {
            changed.push(format!("{name} in [{}, {}]", new.lo, new.hi));
            *iv = new;
        }
    }
    if changed.is_empty() {
        return None;
    }
    let xb = c.subsystem.state_set.boxes[0].clone();
    for r in &mut c.regions {
        for b in &mut r.set.boxes {
            for (name, iv) in &mut b.bounds {
                if let Some(xi) = xb.get(name) {
                    iv.lo = iv.lo.max(xi.lo);
                    iv.hi = iv.hi.min(xi.hi).max(iv.lo);
                }
            }
        }
    }
    Some((
        c,
        format!(
            "state set X narrowed to {} (another model)",
            changed.join(", ")
        ),
    ))
}

/// Each class's `(members, subsystem bound)`, class `k`'s bound replaced by `b`.
fn bounds_with(r: &SafetyReport, k: usize, b: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    r.classes.iter().enumerate().map(move |(j, c)| {
        let bound = if j == k { b } else { c.report.outcome.bound() };
        (c.members as f64, bound)
    })
}

/// The union bound's sum `Σ members · bound`, class `k`'s bound replaced by `b` (not clamped
/// to 1).
fn union_sum_with(r: &SafetyReport, k: usize, b: f64) -> f64 {
    bounds_with(r, k, b).map(|(m, bound)| m * bound).sum()
}

/// The run's network lower bound with class `k`'s subsystem bound replaced by `b`.
fn network_lower_with(r: &SafetyReport, k: usize, b: f64) -> f64 {
    let upper = if r.bound.method.starts_with("union bound") {
        union_sum_with(r, k, b).min(1.0)
    } else {
        bounds_with(r, k, b)
            .map(|(_, bound)| bound)
            .fold(1.0, f64::min)
    };
    1.0 - upper
}
