//! The coordinator's "collect gains, solve centrally" loop: when the small-gain
//! cycle condition (Assumption 1) fails, tighten the gain budget `γ` of the classes on the
//! critical cycle and re-solve them, a bounded number of rounds.

use crate::executor::{Executor, JobResult};
use smallgain_barrier::kushner_bound;
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::{network_bound, unsafe_when_any, Class, NetworkBound};
use smallgain_model::Case;
use std::collections::BTreeSet;

/// Default number of tightening rounds.
pub const DEFAULT_ROUNDS: usize = 3;

/// Aim for this cycle gain when tightening (a little below 1, for slack).
const TARGET_CYCLE_GAIN: f64 = 0.95;

/// One round of the loop, as the report writes it.
pub use crate::report::schema::safety::GainRound;

/// Why re-solving the classes `on` the critical cycle at a tighter gain budget cannot close
/// it, if it cannot: no class on it has a verified certificate.
fn hopeless(on: &BTreeSet<usize>, reports: &[SynthesisReport]) -> Option<String> {
    // A gain above the budget a class was solved with is still lowered by a re-solve at a
    // tighter budget (the room's cycle gain 1.8e5 goes to 0.99999 in one round), so only a
    // cycle without any verified certificate is skipped.
    let movable = on
        .iter()
        .any(|&k| matches!(&reports[k].outcome, SynthesisOutcome::Verified { .. }));
    (!movable).then(|| {
        format!(
            "no class on the critical cycle ({} class(es)) has a verified certificate, so re-solving at a tighter budget cannot help",
            on.len()
        )
    })
}

/// Why the paper's composition stays trivial whatever the classes `on` the critical cycle
/// prove, if it does. For an `any` unsafe region, Theorem 4.2 composes `η = max_i η_i/r_i`,
/// `c = max_i c_i/r_i`, `β = min_i β_i/r_i` and `κ ≥ κ_i` (the scaled self gains), so
/// `η/β ≥ η_j/β_j`, `c/β ≥ c_j/β_j` for every class `j` and any scalings `r`; Theorem 3.3 grows
/// with each, so a class off the cycle (its certificate is kept) whose own max-form constants
/// give the trivial bound 1 makes the composition's bound 1 too: the loop would spend its
/// solves on a number that cannot be formed (it is reported, never proved, either way).
fn stays_trivial(case: &Case, on: &BTreeSet<usize>, reports: &[SynthesisReport]) -> Option<String> {
    if !unsafe_when_any(case) {
        return None;
    }
    reports.iter().enumerate().find_map(|(k, r)| {
        let SynthesisOutcome::Verified { certificate: c } = &r.outcome else {
            return None;
        };
        if on.contains(&k) {
            return None;
        }
        let m = &c.max_form;
        let alone = kushner_bound(c.eta, c.beta, m.c, m.kappa, Some(case.safety.horizon));
        (alone.value >= 1.0).then(|| {
            format!(
                "class {k} (off the cycle) alone gives Theorem 3.3 the trivial bound with its \
                 max-form constants (eta {:.3e}, beta {:.3e}, c {:.3e}, kappa {:.6}), so the \
                 paper's composition stays trivial whatever the cycle's classes prove (the \
                 certified union bound does not use the gains)",
                c.eta, c.beta, m.c, m.kappa
            )
        })
    })
}

/// Runs the loop; updates `reports` (and the class budgets in `jobs`) in place and returns the
/// final bound with the rounds taken. A re-solved class replaces its certificate only when the
/// new one is verified and its gain is smaller.
pub fn tighten_gains(
    case: &Case,
    classes: &[Class],
    jobs: &mut [SubsystemJob],
    reports: &mut [SynthesisReport],
    executor: &mut dyn Executor,
    rounds: usize,
) -> (NetworkBound, Vec<GainRound>) {
    let mut class_of = vec![0usize; case.network.count];
    for (k, c) in classes.iter().enumerate() {
        for &i in &c.members {
            class_of[i] = k;
        }
    }
    let gain = |r: &SynthesisReport| match &r.outcome {
        SynthesisOutcome::Verified { certificate } => Some(certificate.gain),
        _ => None,
    };
    let mut taken = Vec::new();
    let mut bound = network_bound(case, classes, reports);
    for round in 1..=rounds {
        let Err(fail) = &bound.paper_theorem_4_2 else {
            break;
        };
        let Some(mean) = fail.max_cycle_mean else {
            break;
        };
        let on: BTreeSet<usize> = fail.full_cycle.iter().map(|&i| class_of[i]).collect();
        if let Some(note) = hopeless(&on, reports).or_else(|| stays_trivial(case, &on, reports)) {
            eprintln!("note: small-gain loop skipped (cycle gain {mean:.4} >= 1): {note}");
            break;
        }
        let factor = TARGET_CYCLE_GAIN / mean;
        let mut idx = Vec::new();
        let mut batch = Vec::new();
        for &k in &on {
            let current = gain(&reports[k]).unwrap_or(jobs[k].settings.gain_budget);
            let budget = (jobs[k].settings.gain_budget.min(current) * factor).max(1e-9);
            let mut job = jobs[k].clone();
            job.settings.gain_budget = budget;
            idx.push((k, budget));
            batch.push(job);
        }
        eprintln!(
            "small-gain round {round}: cycle gain {mean:.4} >= 1; re-solving {} class(es) on the critical cycle with a tighter gain budget",
            batch.len()
        );
        let results: Vec<JobResult> = executor.solve_all(&batch, &mut |_, _, _, _| {});
        let mut replaced = 0;
        for ((k, budget), r) in idx.iter().zip(results) {
            let Ok(new) = r else { continue };
            let better = match (gain(&new), gain(&reports[*k])) {
                (Some(g), Some(old)) => g < old,
                (Some(_), None) => true,
                _ => false,
            };
            if better {
                reports[*k] = new;
                jobs[*k].settings.gain_budget = *budget;
                replaced += 1;
            }
        }
        taken.push(GainRound {
            round,
            max_cycle_mean: mean,
            critical_cycle: fail.critical_cycle.clone(),
            resolved: idx,
            replaced,
        });
        if replaced == 0 {
            break;
        }
        bound = network_bound(case, classes, reports);
    }
    (bound, taken)
}
