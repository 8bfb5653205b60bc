//! Effort follows the bound. The network bound is the union bound `Σ_c members_c·ϰ_c`, so
//! synthesis effort is spent where it moves that sum, not by a class's size: every class gets a
//! first, cheap pass ([`Effort::Configured`]: the case's barrier degree, the portfolio without
//! the exponential barrier unless the case lists it), then the classes whose `members·ϰ`
//! dominates get the further passes of [`PASSES`] ([`Effort::Full`]: the exponential barrier
//! and the degree ladder where they apply), largest contribution first, until the time budget
//! is spent or no class can move the sum materially. A class stops ([`StopReason`]) when its
//! contribution is below [`DONE_SHARE`] of the sum (`negligible`), when the budget was spent
//! before its next pass (`budget`: no pass starts after it, running jobs finish), when no pass
//! left would differ from those it had (`nothing left to try`), or when its last pass improved
//! its bound by less than [`MIN_IMPROVEMENT`] (`improved below 1 %`).
//!
//! Deterministic given the same budget outcome: which classes get a pass depends only on the
//! earlier passes' bounds (ties by class order), and each pass is an ordinary job, keyed by its
//! content (its effort is part of its settings), so the cache serves a pass as it serves any
//! job. Every pass's result is re-proved like any other (`crate::pipeline`); the class keeps the
//! smallest verified bound. Spec runs and robust classes keep the size rule of
//! [`crate::case_input::class_settings`].

use crate::executor::{JobFailure, JobResult};
use crate::pipeline::{Collected, Pipeline};
use crate::report::schema::effort::{EffortPass, StopReason};
use crate::report::schema::{Breakdown, ClassEffort, ClassEntry};
use smallgain_barrier::forms::{self, Form};
use smallgain_barrier::synthesis::{Effort, LADDER_MAX_DEGREE};
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::Class;
use smallgain_model::ControllerMethod;
use std::time::Instant;

/// The passes a class may get, in order: the first runs for every class.
pub const PASSES: [Effort; 2] = [Effort::Configured, Effort::Full];

/// A class whose `members·ϰ` is below this fraction of the union bound's sum is done.
pub const DONE_SHARE: f64 = 0.01;

/// A pass that improves a class's bound by less than this fraction ends its passes.
pub const MIN_IMPROVEMENT: f64 = 0.01;

/// What a job at one effort runs: its portfolio and its degrees.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The job's effort.
    pub effort: Effort,
    /// The forms its portfolio runs, cheapest first.
    pub forms: Vec<Form>,
    /// The configured barrier degree.
    pub degree: u32,
    /// Whether the polynomial form may climb its degree ladder.
    pub ladder: bool,
}

impl Plan {
    /// The plan of `job` at `effort`, as the worker decides it (`SubsystemJob::solve`): the
    /// forms by `forms::for_job`, the ladder where the polynomial form runs, the method is not
    /// CEGIS, the settings give a target and the decrease proof is small enough.
    pub fn of(job: &SubsystemJob, effort: Effort) -> Plan {
        // A problem that cannot be formed runs nothing beyond the configured certificate.
        let variables = job
            .problem()
            .map_or(usize::MAX, |p| p.verification_variables());
        let forms = forms::for_job(&job.case.synthesis.forms, effort, variables);
        let ladder = forms.contains(&Form::Sos)
            && job.settings.method != ControllerMethod::Cegis
            && job.settings.ladder_target.is_some()
            && effort.climbs_ladder(variables);
        Plan {
            effort,
            forms,
            degree: job.settings.barrier_degree,
            ladder,
        }
    }

    /// Whether this plan tries nothing `other` did not (same forms, same degrees).
    fn same_work(&self, other: &Plan) -> bool {
        self.forms == other.forms && self.ladder == other.ladder && self.degree == other.degree
    }

    /// The pass's record, from its result (`Err`: why it has none).
    fn record(&self, r: Result<&SynthesisReport, &JobFailure>, states: &[String]) -> EffortPass {
        let (outcome, breakdown, seconds) = match r {
            Ok(rep) => (
                match &rep.outcome {
                    SynthesisOutcome::Verified { .. } => "verified",
                    SynthesisOutcome::Unverified { .. } => "unverified",
                    SynthesisOutcome::NoCertificate { .. } => "no_certificate",
                },
                Some(Breakdown::of(rep, states)),
                rep.synthesis_seconds + rep.verification_seconds,
            ),
            Err(JobFailure::Interrupted) => ("interrupted", None, 0.0),
            Err(_) => ("failed", None, 0.0),
        };
        EffortPass {
            effort: self.effort,
            forms: forms::names(&self.forms),
            barrier_degree: self.degree,
            ladder: self.ladder,
            ladder_max_degree: if self.ladder {
                LADDER_MAX_DEGREE.max(self.degree)
            } else {
                self.degree
            },
            outcome: outcome.into(),
            form: breakdown.as_ref().map_or("none".into(), |b| b.form.clone()),
            certificate_degree: breakdown.as_ref().and_then(|b| b.barrier_degree),
            bound: breakdown.as_ref().map_or(1.0, |b| b.bound),
            seconds,
        }
    }
}

/// The job of `job`'s class at `effort` (the same case and settings otherwise: a warm-start
/// controller stays).
pub fn at_effort(job: &SubsystemJob, effort: Effort) -> SubsystemJob {
    let mut j = job.clone();
    j.settings.effort = effort;
    j
}

/// What the scheduler decides for a class before a further pass: run it, or stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    /// Give it the pass.
    Pass,
    /// No further pass, for this reason.
    Stop(StopReason),
}

/// The decision for a class contributing `contribution = members·ϰ` to the union bound's
/// `sum`, with bound `bound`, whose next pass would try something new (`differs`). Only the
/// share decides: a class that dominates a tiny sum still gets its pass (the worker's
/// portfolio skips the costly forms after a bound ≤ [`forms::NEGLIGIBLE`], but the grid's table
/// runs, and it is what brings such a bound near the truth).
pub fn decide(contribution: f64, sum: f64, bound: f64, differs: bool) -> Next {
    let negligible = bound.is_nan()
        || contribution.is_nan()
        || contribution <= 0.0
        || (sum > 0.0 && contribution < DONE_SHARE * sum);
    if negligible {
        Next::Stop(StopReason::Negligible)
    } else if !differs {
        Next::Stop(StopReason::NothingLeftToTry)
    } else {
        Next::Pass
    }
}

/// Whether `new` should replace `old` as the class's result: a verified certificate where
/// there was none, or a smaller verified bound.
fn better(new: &SynthesisReport, old: &SynthesisReport) -> bool {
    let (nv, ov) = (
        new.outcome.certificate().is_some(),
        old.outcome.certificate().is_some(),
    );
    nv && (!ov || new.outcome.bound() < old.outcome.bound())
}

/// One class's state across passes.
struct Track {
    plans: Vec<Plan>,
    effort: ClassEffort,
    done: bool,
}

impl Track {
    fn stop(&mut self, why: StopReason) {
        if !self.done {
            self.effort.stopped = why;
            self.done = true;
        }
    }
}

/// What the later passes need besides the pipeline.
pub struct Passes<'a> {
    /// The run's classes (one job per class).
    pub classes: &'a [Class],
    /// The subsystem's state names (for the pass records).
    pub states: &'a [String],
    /// No pass starts at or after this instant.
    pub deadline: Instant,
    /// Jobs started together (the executor's slots): the budget is checked between groups.
    pub slots: usize,
}

/// The passes after the first: `jobs` and `collected` hold the first pass's jobs and results
/// (the first pass's effort in every job) and are updated in place with each class's best
/// result and the job that gave it (so the small-gain loop re-solves that job). Returns every
/// class's effort record, in class order.
pub fn later_passes(
    pipeline: &mut Pipeline,
    p: &Passes,
    jobs: &mut [SubsystemJob],
    collected: &mut Collected,
) -> Vec<ClassEffort> {
    let n = jobs.len();
    let mut tracks: Vec<Track> = (0..n)
        .map(|k| {
            let plan = Plan::of(&jobs[k], PASSES[0]);
            let first = match &collected.failures[k] {
                None => plan.record(Ok(&collected.reports[k]), p.states),
                Some(_) => plan.record(Err(&JobFailure::Interrupted), p.states),
            };
            Track {
                plans: vec![plan],
                effort: ClassEffort {
                    share: 0.0,
                    passes: vec![first],
                    won: 0,
                    stopped: StopReason::NothingLeftToTry,
                },
                done: false,
            }
        })
        .collect();
    let contribution =
        |c: &Collected, k: usize| p.classes[k].members.len() as f64 * c.reports[k].outcome.bound();
    let sum0: f64 = (0..n).map(|k| contribution(collected, k)).sum();
    for (k, t) in tracks.iter_mut().enumerate() {
        t.effort.share = if sum0 > 0.0 {
            contribution(collected, k) / sum0
        } else {
            0.0
        };
    }
    // A failed or interrupted first pass is its own reason: no further passes for anyone.
    let mut stopped_all = collected.failed + collected.interrupted > 0;
    for (pass, &effort) in PASSES.iter().enumerate().skip(1) {
        if stopped_all {
            break;
        }
        let sum: f64 = (0..n).map(|k| contribution(collected, k)).sum();
        let mut next: Vec<(usize, Plan)> = Vec::new();
        for (k, t) in tracks.iter_mut().enumerate().filter(|(_, t)| !t.done) {
            let plan = Plan::of(&jobs[k], effort);
            let differs = t.plans.iter().all(|q| !plan.same_work(q));
            let bound = collected.reports[k].outcome.bound();
            match decide(contribution(collected, k), sum, bound, differs) {
                Next::Pass => next.push((k, plan)),
                Next::Stop(why) => t.stop(why),
            }
        }
        // Largest contribution first; ties in class order.
        next.sort_by(|a, b| {
            contribution(collected, b.0)
                .total_cmp(&contribution(collected, a.0))
                .then(a.0.cmp(&b.0))
        });
        for group in next.chunks(p.slots.max(1)) {
            if stopped_all || Instant::now() >= p.deadline {
                for (k, _) in group {
                    let why = if stopped_all {
                        StopReason::Interrupted
                    } else {
                        StopReason::Budget
                    };
                    tracks[*k].stop(why);
                }
                continue;
            }
            let batch: Vec<SubsystemJob> = group
                .iter()
                .map(|(k, _)| at_effort(&jobs[*k], effort))
                .collect();
            let total = batch.len();
            let solved = pipeline.solve(&batch, &mut |done, _, i, r| {
                pass_line(pass, done, total, &p.classes[group[i].0], r)
            });
            for (((k, plan), job), r) in group.iter().zip(batch).zip(solved.results) {
                let t = &mut tracks[*k];
                t.effort.passes.push(plan.record(r.as_ref(), p.states));
                t.plans.push(plan.clone());
                let report = match r {
                    Ok(report) => report,
                    Err(_) => {
                        stopped_all = true;
                        t.stop(StopReason::Interrupted);
                        continue;
                    }
                };
                let old = collected.reports[*k].outcome.bound();
                if better(&report, &collected.reports[*k]) {
                    t.effort.won = t.effort.passes.len() - 1;
                    collected.reports[*k] = report;
                    collected.failures[*k] = None;
                    jobs[*k] = job;
                }
                let new = collected.reports[*k].outcome.bound();
                if new > old * (1.0 - MIN_IMPROVEMENT) {
                    t.stop(StopReason::ImprovedBelow1Percent);
                }
            }
        }
    }
    // A class still going has had every pass there is.
    tracks.into_iter().map(|t| t.effort).collect()
}

/// A later pass's progress line on stderr.
fn pass_line(pass: usize, done: usize, total: usize, class: &Class, r: &JobResult) {
    let what = match r {
        Ok(report) => format!(
            "{}, subsystem bound {:.3e}, {:.0} ms",
            match &report.outcome {
                SynthesisOutcome::Verified { .. } => {
                    crate::commands::csbc::verified_word(report.outcome.bound())
                }
                SynthesisOutcome::Unverified { .. } => "UNVERIFIED",
                SynthesisOutcome::NoCertificate { .. } => "no certificate",
            },
            report.outcome.bound(),
            (report.synthesis_seconds + report.verification_seconds) * 1e3
        ),
        Err(e) => e.to_string(),
    };
    eprintln!(
        "[pass {}: {done}/{total}] class {} ({} member(s), e.g. subsystem {}): {what}",
        pass + 1,
        class.key,
        class.members.len(),
        class.representative
    );
}

/// Classes listed one by one on stdout; the rest are counted by reason.
const LISTED: usize = 8;

/// stdout's effort lines for the report's classes: the classes that got more than one pass
/// or have the largest shares (at most [`LISTED`]), and a count of the others by reason.
pub fn stdout_lines(classes: &[ClassEntry], budget: std::time::Duration) -> Vec<String> {
    let with: Vec<(usize, &ClassEffort)> = classes
        .iter()
        .enumerate()
        .filter_map(|(k, c)| c.effort.as_ref().map(|e| (k, e)))
        .collect();
    if with.is_empty() {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..with.len()).collect();
    order.sort_by(|&a, &b| {
        let key = |i: usize| (with[i].1.passes.len(), with[i].1.share);
        key(b)
            .0
            .cmp(&key(a).0)
            .then(key(b).1.total_cmp(&key(a).1))
            .then(a.cmp(&b))
    });
    let mut out = vec![format!(
        "budget {} s; a first pass for every class, further passes for the classes that dominate the bound",
        budget.as_secs_f64()
    )];
    for &i in order.iter().take(LISTED) {
        let (k, e) = with[i];
        out.push(format!(
            "class {k} ({} member(s)): {}",
            classes[k].members,
            e.line()
        ));
    }
    let rest = &order[order.len().min(LISTED)..];
    if !rest.is_empty() {
        let mut counts: Vec<(&'static str, usize)> = Vec::new();
        for &i in rest {
            let why = with[i].1.stopped.text();
            match counts.iter_mut().find(|(w, _)| *w == why) {
                Some(c) => c.1 += 1,
                None => counts.push((why, 1)),
            }
        }
        let text: Vec<String> = counts.iter().map(|(w, c)| format!("{c} {w}")).collect();
        out.push(format!(
            "{} more class(es), stopped: {}",
            rest.len(),
            text.join("; ")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_share_of_the_sum_decides() {
        // 3 members at 0.1 against 100 members at 1e-6: 0.3 of a sum ≈ 0.3001.
        let sum = 3.0 * 0.1 + 100.0 * 1e-6;
        assert_eq!(decide(0.3, sum, 0.1, true), Next::Pass);
        assert_eq!(
            decide(1e-4, sum, 1e-6, true),
            Next::Stop(StopReason::Negligible)
        );
        assert_eq!(
            decide(0.3, sum, 0.1, false),
            Next::Stop(StopReason::NothingLeftToTry)
        );
        // A bound negligible in itself that dominates the sum still gets its pass; a zero
        // contribution, a zero sum do not.
        assert_eq!(decide(1e-31, 1e-31, 1e-31, true), Next::Pass);
        assert_eq!(
            decide(0.0, 0.0, 0.0, true),
            Next::Stop(StopReason::Negligible)
        );
        // Exactly at the share: still worth a pass.
        assert_eq!(decide(0.01, 1.0, 0.01, true), Next::Pass);
    }

    #[test]
    fn a_later_result_replaces_only_a_better_one() {
        let r = |outcome| SynthesisReport {
            subsystem: 0,
            outcome,
            solves: 0,
            synthesis_seconds: 0.0,
            verification_seconds: 0.0,
        };
        let none = r(SynthesisOutcome::NoCertificate { reason: "x".into() });
        let none2 = r(SynthesisOutcome::NoCertificate { reason: "y".into() });
        assert!(!better(&none, &none2), "no certificate never replaces");
    }
}
