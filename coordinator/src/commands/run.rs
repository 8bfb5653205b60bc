//! `smallgain run`: the whole network through `crate::pipeline` (classes → jobs → cache →
//! executor → results, the small-gain loop), the network bound, DIR/report.json, report.md,
//! and with `--plots` / `--latex` the plots and tables.tex. A safety case has one job per
//! class; a `[spec]` case one per (partition set, class) (`crate::spec_report`).

use crate::case_input::{load_with_settings, BadInput, CaseInput};
use crate::executor::{JobFailure, JobResult};
use crate::exit::Outcome;
use crate::options::{Diagnose, Probability, RunOptions};
use crate::pipeline::{worker_entries, Collected, Pipeline, Solved};
use crate::report::load::{absolute_case_file, class_of_fields, sha256_hex, Loaded};
use crate::report::schema::safety::Element;
use crate::report::schema::{Breakdown, ClassEntry, Report, SafetyReport, SpecReport, SCHEMA};
use crate::report::spec_report::{assemble, spec_jobs, SpecBound};
use crate::robust::ClassMode;
use serde::Serialize;
use smallgain_barrier::robust::NotRobust;
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport, SynthesisSettings};
use smallgain_compose::spec_bound::plan;
use smallgain_compose::{Class, NetworkBound};
use smallgain_model::{Case, Quantifier};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `smallgain run`.
pub fn run(a: &RunOptions) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let mut input = load_with_settings(a.case.as_deref(), a.method)?;
    input.restrict_forms(a.method, a.forms.as_deref())?;
    // Before any solving: an unwritable output directory would lose every result.
    crate::output::check_dir(&a.out).map_err(|e| BadInput::new(e.to_string()))?;
    if input.case.spec.is_some() {
        return run_spec(&input, a, t0);
    }
    let case = &input.case;
    // The per-subsystem bounds assume every subsystem starts in its initial set (a product
    // set). "Some subsystem starts there" would need η_j = sup B_j over X_j for the others.
    let initial_any = case
        .regions
        .iter()
        .any(|r| r.name == case.safety.initial && r.quantifier == Quantifier::Any);
    if initial_any && case.network.count > 1 {
        return Err(BadInput::new(format!(
            "initial region `{}` has quantifier `any`; `run` supports product (`all`) initial sets only for now",
            case.safety.initial
        ))
        .into());
    }
    if let Some(w) = crate::exit_warning::nominal_exit_warning(case) {
        eprintln!("warning: {w}");
    }
    let mut pipeline = Pipeline::open(&a.runtime)?;
    let (robust, robust_summary) = robust_grouping(a, &input, &mut pipeline)?;
    let budget = a.budget_for(case);
    let (classes, mut jobs, workers, mut collected, boxes, efforts) = match robust {
        Some(g) => (
            g.classes,
            g.jobs,
            g.workers,
            g.collected,
            g.boxes,
            Vec::new(),
        ),
        None => {
            let deadline = t0 + budget;
            let (e, efforts) = solve_with_passes(&mut pipeline, &input, deadline, a)?;
            (e.0, e.1, e.2, e.3, Vec::new(), efforts)
        }
    };
    let (bound, gain_rounds) = pipeline.tighten_gains(
        case,
        &classes,
        &mut jobs,
        &mut collected.reports,
        // Without internal inputs there is nothing to compose: no re-solves for small gain.
        if crate::report::flags::composition_meaningful(case) {
            a.gain_rounds
        } else {
            0
        },
    );
    let source = input.source()?;
    let (class_of, class_runs) = class_of_fields(&classes, case.network.count);
    let report = SafetyReport {
        schema: SCHEMA.into(),
        case: input.shown.clone(),
        network: case.network.clone(),
        horizon: case.safety.horizon,
        lower_bound: bound.lower_bound,
        bound: bound.clone(),
        gain_rounds,
        elements: vec![Element::of_safety(case, &bound)],
        classes: classes
            .iter()
            .zip(&collected.reports)
            .zip(&collected.failures)
            .enumerate()
            .map(|(k, ((c, r), failure))| ClassEntry {
                key: c.key.clone(),
                representative: c.representative,
                members: c.members.len(),
                report: r.clone(),
                failure: failure.clone(),
                parameter_box: boxes.get(k).cloned(),
                breakdown: Some(Breakdown::of(r, &case.subsystem.states)),
                effort: efforts.get(k).cloned(),
            })
            .collect(),
        status: collected.status(),
        execution: pipeline.execution(&collected),
        workers: workers.as_deref().map(worker_entries),
        seconds: t0.elapsed().as_secs_f64(),
        case_sha256: sha256_hex(&source),
        case_file: absolute_case_file(input.path.as_deref()),
        case_files: case.files.clone(),
        case_source: source,
        class_of,
        class_runs,
        robust: robust_summary,
    };
    let file = write_report(&a.out, &report)?;
    print_safety(case, classes.len(), &bound, &collected.reports);
    for line in crate::effort::stdout_lines(&report.classes, budget) {
        println!("  effort:       {line}");
    }
    for line in crate::report::figures_md::stdout_lines(&report) {
        println!("{line}");
    }
    let required = a.require.map(Probability::get).or(case.require);
    let judged = crate::report::flags::print_flags(&report, required);
    if let Some(s) = &report.robust {
        print_robust(s);
    }
    println!("  report:       {}", file.display());
    let seconds = report.seconds;
    // report.md from the report in memory (what was just written), not re-read and re-parsed.
    let loaded = Loaded {
        report: Report::Safety(Box::new(report)),
        case: input.case.clone(),
        classes,
        reports: collected.reports.clone(),
    };
    // The proved result is in report.json already; a failure to draw is reported, not fatal.
    match evidence(&file, &loaded, a) {
        Ok(written) => print_written(&written),
        Err(e) => eprintln!("warning: report.md/plots not written: {e:#}"),
    }
    println!("  time:         {seconds:.2} s");
    let outcome = finish(&collected).worst(judged.outcome);
    // Automatically only for a complete run: a failed or interrupted class is its own reason.
    let complete = collected.failed == 0 && collected.interrupted == 0;
    let diagnose = match a.diagnose {
        Diagnose::Always => true,
        Diagnose::WhenTrivial => judged.trivial && complete,
        Diagnose::Never => false,
    };
    if diagnose {
        if let Report::Safety(report) = &loaded.report {
            crate::diagnose::diagnose(
                &mut pipeline,
                case,
                &loaded.classes,
                &jobs,
                report,
                a.diagnose == Diagnose::Always,
            );
        }
    }
    Ok(outcome)
}

/// Robust classes (`crate::robust`): parameter boxes sharing one certificate, when asked for
/// and sound for the case; `None` for the exact classes (with the reason when robust classes
/// were asked for but are not sound here).
fn robust_grouping(
    a: &RunOptions,
    input: &CaseInput,
    pipeline: &mut Pipeline,
) -> anyhow::Result<(
    Option<crate::robust::Grouped>,
    Option<crate::robust::RobustSummary>,
)> {
    let case = &input.case;
    Ok(match (a.classes, crate::robust::applicable(case)) {
        (ClassMode::Robust, Ok(names)) => {
            let rs = crate::robust::RobustSettings {
                max_boxes: a.max_boxes.get(),
                ..Default::default()
            };
            let threads = a.runtime.threads();
            match crate::robust::group(case, &names, &input.settings, &rs, pipeline, threads)? {
                crate::robust::Grouping::Boxes(g) => {
                    let s = g.summary.clone();
                    (Some(*g), Some(s))
                }
                crate::robust::Grouping::Exact(s) => {
                    eprintln!("note: {}", s.note.as_deref().unwrap_or_default());
                    (None, Some(s))
                }
            }
        }
        (ClassMode::Robust, Err(NotRobust::Homogeneous)) | (ClassMode::Exact, _) => (None, None),
        (ClassMode::Robust, Err(why)) => {
            let s = crate::robust::fallback(&why);
            eprintln!("note: {}", s.note.as_deref().unwrap_or_default());
            (None, Some(s))
        }
    })
}

/// The exact classes of identical subsystems, solved: classes, jobs, workers, results.
type Exact = (
    Vec<Class>,
    Vec<SubsystemJob>,
    Option<Vec<crate::executor::WorkerStats>>,
    Collected,
);

/// [`solve_exact`], then the passes after the first (`crate::effort`) until `deadline`: the
/// solved classes and each class's effort record.
fn solve_with_passes(
    pipeline: &mut Pipeline,
    input: &CaseInput,
    deadline: Instant,
    a: &RunOptions,
) -> anyhow::Result<(Exact, Vec<crate::report::schema::ClassEffort>)> {
    let (classes, mut jobs, workers, mut collected) = solve_exact(pipeline, input)?;
    let passes = crate::effort::Passes {
        classes: &classes,
        states: &input.case.subsystem.states,
        deadline,
        slots: a.runtime.threads(),
    };
    let efforts = crate::effort::later_passes(pipeline, &passes, &mut jobs, &mut collected);
    Ok(((classes, jobs, workers, collected), efforts))
}

/// Solves the exact classes (one job per class of identical subsystems) at the first pass's
/// effort (`crate::effort`: the passes after it follow the bound).
fn solve_exact(pipeline: &mut Pipeline, input: &CaseInput) -> anyhow::Result<Exact> {
    let case = &input.case;
    let classes = input.classes.clone();
    eprintln!(
        "{}: {} subsystems in {} class(es) of identical subsystems",
        case.name,
        case.network.count,
        classes.len()
    );
    let mut jobs: Vec<SubsystemJob> = classes
        .iter()
        .map(|c| crate::case_input::first_pass_job(case, c.representative, &input.settings))
        .collect();
    let solved = solve_classes(pipeline, case, &classes, &mut jobs, &input.settings);
    let workers = solved.workers.clone();
    let collected = solved.collect(&jobs, &|k| {
        format!("class {} (subsystem {})", classes[k].key, jobs[k].subsystem)
    })?;
    Ok((classes, jobs, workers, collected))
}

/// Solves the classes' jobs; with a warm-start plan (`crate::warm`) the leaders first, then
/// the others from their nearest leader's controller. Results in job order.
fn solve_classes(
    pipeline: &mut Pipeline,
    case: &Case,
    classes: &[Class],
    jobs: &mut [SubsystemJob],
    settings: &SynthesisSettings,
) -> Solved {
    let Some(plan) = crate::warm::plan(case, classes, settings) else {
        return pipeline.solve(jobs, &mut |done, total, k, r| {
            class_line(done, total, &classes[k], r)
        });
    };
    let n = jobs.len();
    let lead: Vec<SubsystemJob> = plan.leaders.iter().map(|&l| jobs[l].clone()).collect();
    eprintln!(
        "controller search: {} leader class(es) first, the other {} start from the nearest leader",
        lead.len(),
        n - lead.len()
    );
    let first = pipeline.solve(&lead, &mut |done, _, k, r| {
        class_line(done, n, &classes[plan.leaders[k]], r)
    });
    let reports: Vec<Option<&SynthesisReport>> =
        first.results.iter().map(|r| r.as_ref().ok()).collect();
    crate::warm::apply(case, &plan, jobs, &reports);
    let rest: Vec<usize> = (0..n)
        .filter(|k| plan.leaders.binary_search(k).is_err())
        .collect();
    let rest_jobs: Vec<SubsystemJob> = rest.iter().map(|&k| jobs[k].clone()).collect();
    let offset = lead.len();
    let second = pipeline.solve(&rest_jobs, &mut |done, _, k, r| {
        class_line(done + offset, n, &classes[rest[k]], r)
    });
    let mut results: Vec<Option<JobResult>> = (0..n).map(|_| None).collect();
    for (&k, r) in plan.leaders.iter().zip(first.results) {
        results[k] = Some(r);
    }
    for (&k, r) in rest.iter().zip(second.results) {
        results[k] = Some(r);
    }
    Solved {
        results: results
            .into_iter()
            .map(|r| r.unwrap_or(Err(JobFailure::Interrupted)))
            .collect(),
        from_cache: first.from_cache + second.from_cache,
        sent: first.sent + second.sent,
        workers: second.workers.or(first.workers),
    }
}

/// A safety class's progress line.
fn class_line(done: usize, total: usize, class: &Class, r: &JobResult) {
    match r {
        Ok(report) => {
            let what = match &report.outcome {
                SynthesisOutcome::Verified { .. } => {
                    crate::commands::csbc::verified_word(report.outcome.bound()).to_string()
                }
                SynthesisOutcome::Unverified { reason, .. } => format!("UNVERIFIED ({reason})"),
                SynthesisOutcome::NoCertificate { reason } => format!("no certificate ({reason})"),
            };
            eprintln!(
                "[{done}/{total}] class {} ({} member(s), e.g. subsystem {}): {what}, subsystem bound {:.3e}, {:.0} ms",
                class.key,
                class.members.len(),
                class.representative,
                report.outcome.bound(),
                (report.synthesis_seconds + report.verification_seconds) * 1e3
            );
        }
        Err(e) => eprintln!(
            "[{done}/{total}] class {} (subsystem {}): {e}",
            class.key, class.representative
        ),
    }
}

/// The summary of a safety run on stdout (before the report's path).
fn print_safety(case: &Case, classes: usize, bound: &NetworkBound, reports: &[SynthesisReport]) {
    println!("{}", case.name);
    println!(
        "  network:      {} subsystems ({}), {} class(es)",
        case.network.count, case.network.topology, classes
    );
    for line in crate::commands::csbc::forms_summary(reports) {
        println!("  form:         {line}");
    }
    println!(
        "  safety:       from {} avoid {} for {} steps",
        case.safety.initial,
        crate::names::list(&case.safety.unsafe_regions),
        case.safety.horizon
    );
    println!(
        "  PROVED:       P(satisfy) >= {}, P(violation) <= {}   ({})",
        shown_lower(bound.lower_bound, bound.upper_bound),
        crate::report::upper_text(bound.upper_bound),
        bound.method
    );
    println!("  event:        {}", bound.certified_event.describe());
    match &bound.paper_theorem_4_2 {
        _ if !crate::report::flags::composition_meaningful(case) => {}
        Ok(p) => println!(
            "  paper Thm 4.2 (NOT proved): P(satisfy) >= {}{} with eta {:.3e}, beta {:.3}, c {:.3e}, kappa {:.6}; max cycle gain {}",
            shown_lower(1.0 - p.bound.value, p.bound.value),
            crate::report::flags::paper_trivial_reason(p, case.safety.horizon),
            p.eta,
            p.beta,
            p.c,
            p.kappa,
            p.max_cycle_mean
                .map(|m| format!("{m:.6}"))
                .unwrap_or_else(|| "none (no cycles)".into())
        ),
        Err(why) => println!("  paper Thm 4.2: not formed, bound 1: {}", why.reason),
    }
}

/// The robust classes' line (or the note why exact classes were used).
fn print_robust(s: &crate::robust::RobustSummary) {
    match &s.note {
        Some(note) => println!("  classes:      exact ({note})"),
        None => println!(
            "  classes:      robust: parameter boxes over {}, one tube certificate each (box total {:.3e}; estimated exact classes {:.3e}, from {} sampled member(s))",
            s.parameters.join(", "), s.box_total, s.estimated_exact_total, s.sampled
        ),
    }
}

fn print_written(written: &[String]) {
    for w in written {
        println!("                {w}");
    }
}

/// The closing lines for jobs that were not solved, and the run's outcome.
fn finish(collected: &Collected) -> Outcome {
    if collected.interrupted > 0 {
        println!(
            "  PARTIAL:      interrupted; {} class(es) not solved (counted with bound 1)",
            collected.interrupted
        );
    } else if collected.failed > 0 {
        println!(
            "  INCOMPLETE:   {} class(es) failed (counted with bound 1)",
            collected.failed
        );
    }
    collected.outcome()
}

/// Monte Carlo runs behind `run --plots`' simulation (trajectories and the interval of the
/// bound-versus-horizon plot).
const PLOT_RUNS: u64 = 1000;

/// Writes report.md (always), the plots (with `plots`: a closed-loop Monte Carlo of
/// [`PLOT_RUNS`] runs for the trajectory figures and the bound plot's interval) and tables.tex
/// (with `latex`) next to `file`.
fn evidence(file: &Path, l: &Loaded, a: &RunOptions) -> anyhow::Result<Vec<String>> {
    let dir = file.parent().unwrap_or(Path::new("."));
    let simulated = if a.plots {
        match crate::evidence::simulate(l, PLOT_RUNS, 0, None) {
            Ok((o, notes)) => {
                let summary = crate::evidence::summarise(l, &o, 0, notes);
                Some((o, summary))
            }
            Err(e) => {
                eprintln!("note: no plots: the network cannot be simulated: {e}");
                None
            }
        }
    } else {
        None
    };
    let plots = crate::figures::PlotOptions {
        subsystems: a.plot_subsystems,
    };
    crate::evidence::write_evidence(
        dir,
        l,
        simulated.as_ref().map(|s| &s.0),
        simulated.as_ref().map(|s| &s.1),
        a.latex,
        &plots,
    )
}

/// Writes `DIR/report.json` atomically (creating `DIR`); returns its path.
fn write_report(out: &Path, report: &impl Serialize) -> anyhow::Result<PathBuf> {
    crate::output::check_dir(out)?;
    let file = out.join("report.json");
    crate::output::write_atomic(&file, serde_json::to_string_pretty(report)?.as_bytes())?;
    Ok(file)
}

/// `smallgain run` on a `[spec]` case: the jobs of every partition set through the same
/// pipeline, the element and label bounds, the `spec` section.
fn run_spec(input: &CaseInput, a: &RunOptions, t0: Instant) -> anyhow::Result<Outcome> {
    let case = &input.case;
    let spec = case
        .spec
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("no [spec]"))?;
    let p = plan(spec);
    let cls = input.classes.clone();
    eprintln!(
        "{}: spec with {} reachability element(s) in {} partition set(s); {} class(es): {} job(s)",
        case.name,
        p.elements.len(),
        p.partitions.len(),
        cls.len(),
        p.partitions.len() * cls.len()
    );
    let sj = spec_jobs(case, &p, &cls, &input.settings);
    let mut pipeline = Pipeline::open(&a.runtime)?;
    let c = &p.complement;
    let gamma = |k: usize| {
        let g = &p.partitions[sj.owner[k]];
        format!("γ({}, {})", c.states[g.q], c.states[g.q1])
    };
    let solved = pipeline.solve(&sj.jobs, &mut |done, total, k, r| {
        let g = &p.partitions[sj.owner[k]];
        match r {
            Ok(rep) => eprintln!(
                "[{done}/{total}] {} subsystem {}: {}, subsystem bound {:.3e} at T = {}",
                gamma(k),
                sj.jobs[k].subsystem,
                if rep.outcome.certificate().is_some() {
                    crate::commands::csbc::verified_word(rep.outcome.bound())
                } else {
                    "no verified certificate"
                },
                rep.outcome.bound(),
                g.max_horizon
            ),
            Err(e) => eprintln!("[{done}/{total}] error: {e}"),
        }
    });
    let workers = solved.workers.clone();
    let collected = solved.collect(&sj.jobs, &|k| {
        format!("{} subsystem {}", gamma(k), sj.jobs[k].subsystem)
    })?;
    let sec = assemble(case, &p, &cls, &sj, &collected.reports, &collected.failures)?;
    let source = input.source()?;
    let report = SpecReport {
        schema: SCHEMA.into(),
        case: input.shown.clone(),
        network: case.network.clone(),
        horizon: sec.horizon,
        lower_bound: sec.lower_bound,
        bound: SpecBound::of(sec.lower_bound),
        classes: Vec::new(),
        spec: sec,
        status: collected.status(),
        execution: pipeline.execution(&collected),
        workers: workers.as_deref().map(worker_entries),
        seconds: t0.elapsed().as_secs_f64(),
        case_sha256: sha256_hex(&source),
        case_file: absolute_case_file(input.path.as_deref()),
        case_files: case.files.clone(),
        case_source: source,
    };
    let file = write_report(&a.out, &report)?;
    print_spec(case, cls.len(), &report);
    if let Some(flag) = crate::report::flags::spec_flag(&report) {
        println!("  {flag}");
    }
    let below = crate::report::flags::below_required(
        report.lower_bound,
        a.require.map(Probability::get).or(case.require),
    );
    if let Some(line) = &below {
        println!("  {line}");
    }
    println!("  report:       {}", file.display());
    match crate::report::spec_md::write(&file, case, &report, a.plots, a.latex) {
        Ok(written) => print_written(&written),
        Err(e) => eprintln!("warning: report.md/plots not written: {e:#}"),
    }
    println!("  time:         {:.2} s", report.seconds);
    Ok(match below {
        Some(_) => finish(&collected).worst(Outcome::BelowRequired),
        None => finish(&collected),
    })
}

/// The summary of a spec run on stdout (before the report's path).
fn print_spec(case: &Case, classes: usize, report: &SpecReport) {
    println!("{}", case.name);
    println!(
        "  network:      {} subsystems ({}), {} class(es)",
        case.network.count, case.network.topology, classes
    );
    let reports: Vec<SynthesisReport> = (report.spec.partition_sets.iter())
        .flat_map(|p| p.classes.iter().map(|c| c.report.clone()))
        .collect();
    for line in crate::commands::csbc::forms_summary(&reports) {
        println!("  form:         {line}");
    }
    println!(
        "  spec:         {} over M = {} steps: {} element(s), {} partition set(s)",
        report.spec.source,
        report.spec.horizon,
        report.spec.elements.len(),
        report.spec.partition_sets.len()
    );
    for e in &report.spec.elements {
        println!(
            "  element      ({}, {}, {}, T_h = {}): bound {}",
            e.q,
            e.q1,
            e.q2,
            e.horizon,
            crate::report::upper_text(e.bound)
        );
    }
    for l in &report.spec.initial_labels {
        println!(
            "  PROVED:       from {}: P(satisfy) >= {}   (Theorem 5.6 sum {} over {} run(s))",
            l.label,
            // The lower bound is formed from the smaller of the two sums.
            shown_lower(
                l.lower_bound,
                l.upper_bound_enumerated
                    .map_or(l.upper_bound_dp, |e| e.min(l.upper_bound_dp))
            ),
            crate::report::upper_text(l.upper_bound_dp),
            l.runs
                .map(|n| n.to_string())
                .unwrap_or_else(|| "many".into())
        );
    }
}

/// A proved lower bound `lower` (formed as `1 − upper` rounded down) printed without claiming
/// more than is proved: `1 - upper` (rounded up in decimal) where `upper` is below 10⁻³ (the
/// exact statement, which the float `lower` cannot hold), else `lower` rounded down in decimal
/// (`crate::report::lower_text`).
fn shown_lower(lower: f64, upper: f64) -> String {
    if upper > 0.0 && upper < 1e-3 {
        return format!("1 - {}", crate::report::upper_text(upper));
    }
    crate::report::lower_text(lower)
}
