//! `smallgain run`: classes → per-class synthesis and verification → network bound → report.

use crate::cache::Cache;
use crate::cli::{RuntimeArgs, EXIT_INPUT, EXIT_INTERNAL};
use crate::csbc_cmd::load_with_settings;
use crate::executor::{Executor, InProcess, JobFailure, JobResult};
use crate::gain_loop::{tighten_gains, GainRound};
use crate::runtime::stats::WorkerStats;
use crate::runtime::{PoolOptions, WorkerPool};
use serde::Serialize;
use smallgain_barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_compose::{classes, Class, NetworkBound};
use smallgain_model::{Network, Quantifier};
use std::io::IsTerminal;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// One class in the report.
#[derive(Serialize)]
struct ClassEntry<'a> {
    key: &'a str,
    representative: usize,
    members: usize,
    report: &'a SynthesisReport,
    /// Why the class has no solved report (job failed after its retries, or interrupted).
    #[serde(skip_serializing_if = "Option::is_none")]
    failure: Option<String>,
}

/// How the jobs were executed (not part of the result: differs between executors).
#[derive(Serialize)]
struct Execution {
    executor: &'static str,
    jobs: usize,
    solved: usize,
    from_cache: usize,
    failed: usize,
    interrupted: usize,
}

/// The paper's composed constants of one element (Theorem 4.2; reported, not proved).
#[derive(Serialize)]
struct Composed {
    eta: f64,
    beta: f64,
    c: f64,
    kappa: f64,
    condition_4_3: bool,
    upper_bound: f64,
    proved: bool,
}

/// One reachability element of the specification (the safety task is a single element).
#[derive(Serialize)]
struct Element<'a> {
    initial: &'a str,
    unsafe_regions: &'a [String],
    horizon: u32,
    /// Proved upper bound on reaching the unsafe set from the initial set.
    upper_bound: f64,
    method: &'a str,
    /// The paper's composition, when it could be formed.
    composed: Option<Composed>,
}

/// `DIR/report.json` (schema: docs/report-schema.md).
#[derive(Serialize)]
struct Report<'a> {
    schema: &'static str,
    case: &'a str,
    network: &'a Network,
    horizon: u32,
    lower_bound: f64,
    bound: &'a NetworkBound,
    gain_rounds: &'a [GainRound],
    elements: Vec<Element<'a>>,
    classes: Vec<ClassEntry<'a>>,
    /// `complete`, `incomplete` (some jobs failed) or `partial` (interrupted).
    status: &'static str,
    execution: Execution,
    #[serde(skip_serializing_if = "Option::is_none")]
    workers: Option<Vec<WorkerStats>>,
    seconds: f64,
    /// The case file's text, so the report is self-contained (`simulate`, `verify`).
    case_source: &'a str,
    /// `class_of[i]`: the class (index into `classes`) of subsystem `i`.
    class_of: Vec<usize>,
}

/// `smallgain run`.
pub fn run(
    path: Option<&Path>,
    out: &Path,
    method: Option<&str>,
    gain_rounds: usize,
    rt: &RuntimeArgs,
    plots: bool,
    latex: bool,
) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let (case, settings) = match load_with_settings(path, method) {
        Ok(cs) => cs,
        Err(code) => return Ok(code),
    };
    if case.spec.is_some() {
        let shown = path
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| crate::csbc_cmd::EMBEDDED_NAME.to_string());
        return crate::spec_cmd::run_spec(&case, &settings, &shown, out);
    }
    // The per-subsystem bounds assume every subsystem starts in its initial set (a product
    // set). "Some subsystem starts there" would need η_j = sup B_j over X_j for the others.
    let initial_any = case
        .regions
        .iter()
        .any(|r| r.name == case.safety.initial && r.quantifier == Quantifier::Any);
    if initial_any && case.network.count > 1 {
        eprintln!(
            "error: initial region `{}` has quantifier `any`; `run` supports product (`all`) initial sets only for now",
            case.safety.initial
        );
        return Ok(ExitCode::from(EXIT_INPUT));
    }
    let classes: Vec<Class> = match classes(&case) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: network: {e}");
            return Ok(ExitCode::from(EXIT_INPUT));
        }
    };
    eprintln!(
        "{}: {} subsystems in {} class(es) of identical subsystems",
        case.name,
        case.network.count,
        classes.len()
    );
    let mut jobs: Vec<SubsystemJob> = classes
        .iter()
        .map(|c| SubsystemJob::from_case(&case, c.representative, &settings))
        .collect();
    let cache = match rt.cache.as_deref().map(Cache::open).transpose() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(EXIT_INPUT));
        }
    };
    let mut results: Vec<Option<JobResult>> = jobs
        .iter()
        .map(|j| cache.as_ref().and_then(|c| c.get(j)).map(Ok))
        .collect();
    let from_cache = results.iter().filter(|r| r.is_some()).count();
    let todo: Vec<usize> = (0..jobs.len()).filter(|&k| results[k].is_none()).collect();
    let todo_jobs: Vec<SubsystemJob> = todo.iter().map(|&k| jobs[k].clone()).collect();
    let mut executor: Box<dyn Executor> = if rt.in_process {
        Box::new(InProcess)
    } else {
        let mut opts = PoolOptions::default();
        if let Some(w) = rt.workers {
            if w == 0 {
                eprintln!("error: --workers: expected at least 1");
                return Ok(ExitCode::from(EXIT_INPUT));
            }
            opts.workers = w;
        }
        if !(rt.job_timeout.is_finite() && rt.job_timeout > 0.0) {
            eprintln!("error: --job-timeout: expected a positive number of seconds");
            return Ok(ExitCode::from(EXIT_INPUT));
        }
        opts.job_time_limit = std::time::Duration::from_secs_f64(rt.job_timeout);
        opts.max_attempts = rt.max_attempts.max(1);
        Box::new(WorkerPool::new(opts)?)
    };
    // On a terminal the pool draws a progress bar; otherwise one line per finished class.
    let lines = rt.in_process || !std::io::stderr().is_terminal();
    let mut progress = |done: usize, total: usize, local: usize, r: &JobResult| {
        if !lines {
            return;
        }
        let class = &classes[todo[local]];
        let job = &jobs[todo[local]];
        match r {
            Ok(report) => {
                let what = match &report.outcome {
                    SynthesisOutcome::Verified { .. } => "verified".to_string(),
                    SynthesisOutcome::Unverified { reason, .. } => {
                        format!("UNVERIFIED ({reason})")
                    }
                    SynthesisOutcome::NoCertificate { reason } => {
                        format!("no certificate ({reason})")
                    }
                };
                eprintln!(
                    "[{done}/{total}] class {} ({} member(s), e.g. subsystem {}): {what}, subsystem bound {:.3e}, {:.0} ms",
                    class.key,
                    class.members.len(),
                    job.subsystem,
                    report.outcome.bound(),
                    (report.synthesis_seconds + report.verification_seconds) * 1e3
                );
            }
            Err(e) => eprintln!(
                "[{done}/{total}] class {} (subsystem {}): {e}",
                class.key, job.subsystem
            ),
        }
    };
    let solved = executor.solve_all(&todo_jobs, &mut progress);
    let workers = executor.worker_stats();
    for (&k, r) in todo.iter().zip(solved) {
        if let (Ok(report), Some(c)) = (&r, &cache) {
            if let Err(e) = c.put(&jobs[k], report) {
                eprintln!("warning: cache: {e}");
            }
        }
        results[k] = Some(r);
    }
    eprintln!(
        "{} job(s): {} sent to the executor, {} from cache",
        jobs.len(),
        todo.len(),
        from_cache
    );
    let mut reports = Vec::with_capacity(results.len());
    let mut failures: Vec<Option<String>> = Vec::with_capacity(results.len());
    let (mut failed, mut interrupted) = (0, 0);
    for (k, r) in results.into_iter().enumerate() {
        match r.unwrap_or(Err(JobFailure::Interrupted)) {
            Ok(report) => {
                reports.push(report);
                failures.push(None);
            }
            Err(JobFailure::Input(e)) => {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(EXIT_INPUT));
            }
            Err(f) => {
                if matches!(f, JobFailure::Interrupted) {
                    interrupted += 1;
                } else {
                    failed += 1;
                    eprintln!(
                        "error: class {} (subsystem {}): {f}",
                        classes[k].key, jobs[k].subsystem
                    );
                }
                // No certificate for this class: its subsystems count with the trivial bound.
                reports.push(SynthesisReport {
                    subsystem: jobs[k].subsystem,
                    outcome: SynthesisOutcome::NoCertificate {
                        reason: format!("not solved: {f}"),
                    },
                    solves: 0,
                    synthesis_seconds: 0.0,
                    verification_seconds: 0.0,
                });
                failures.push(Some(f.to_string()));
            }
        }
    }
    let (bound, gain_rounds) = tighten_gains(
        &case,
        &classes,
        &mut jobs,
        &mut reports,
        executor.as_mut(),
        gain_rounds,
    );
    let shown = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| crate::csbc_cmd::EMBEDDED_NAME.to_string());
    let source = match path {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display()))?,
        None => crate::csbc_cmd::EMBEDDED_ROOM.to_string(),
    };
    let report = Report {
        schema: "smallgain-report/0",
        case: &shown,
        network: &case.network,
        horizon: case.safety.horizon,
        lower_bound: bound.lower_bound,
        bound: &bound,
        gain_rounds: &gain_rounds,
        elements: vec![Element {
            initial: &case.safety.initial,
            unsafe_regions: &case.safety.unsafe_regions,
            horizon: case.safety.horizon,
            upper_bound: bound.upper_bound,
            method: &bound.method,
            composed: bound.paper_theorem_4_2.as_ref().ok().map(|p| Composed {
                eta: p.eta,
                beta: p.beta,
                c: p.c,
                kappa: p.kappa,
                condition_4_3: p.condition_4_3,
                upper_bound: p.bound.value,
                proved: false,
            }),
        }],
        classes: classes
            .iter()
            .zip(&reports)
            .zip(failures)
            .map(|((c, r), failure)| ClassEntry {
                key: &c.key,
                representative: c.representative,
                members: c.members.len(),
                report: r,
                failure,
            })
            .collect(),
        status: if interrupted > 0 {
            "partial"
        } else if failed > 0 {
            "incomplete"
        } else {
            "complete"
        },
        execution: Execution {
            executor: if rt.in_process {
                "in-process"
            } else {
                "workers"
            },
            jobs: jobs.len(),
            solved: todo.len(),
            from_cache,
            failed,
            interrupted,
        },
        workers,
        seconds: t0.elapsed().as_secs_f64(),
        case_source: &source,
        class_of: crate::evidence::class_of(&classes, case.network.count),
    };
    let file = write_report(out, &report)?;

    println!("{}", case.name);
    println!(
        "  network:      {} subsystems ({}), {} class(es)",
        case.network.count,
        case.network.topology,
        classes.len()
    );
    println!(
        "  safety:       from {} avoid {:?} for {} steps",
        case.safety.initial, case.safety.unsafe_regions, case.safety.horizon
    );
    println!(
        "  PROVED:       P(satisfy) >= {:.6}   ({})",
        bound.lower_bound, bound.method
    );
    match &bound.paper_theorem_4_2 {
        Ok(p) => println!(
            "  paper Thm 4.2 (NOT proved): P(satisfy) >= {:.6} with eta {:.3e}, beta {:.3}, c {:.3e}, kappa {:.6}; max cycle gain {}",
            1.0 - p.bound.value,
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
    println!("  report:       {}", file.display());
    // The proved result is in report.json already; a failure to draw is reported, not fatal.
    match evidence(&file, plots, latex) {
        Ok(written) => {
            for w in written {
                println!("                {w}");
            }
        }
        Err(e) => eprintln!("warning: report.md/plots not written: {e:#}"),
    }
    println!("  time:         {:.2} s", report.seconds);
    if interrupted > 0 {
        println!("  PARTIAL:      interrupted; {interrupted} class(es) not solved (counted with bound 1)");
        return Ok(ExitCode::from(130));
    }
    if failed > 0 {
        println!("  INCOMPLETE:   {failed} class(es) failed (counted with bound 1)");
        return Ok(ExitCode::from(EXIT_INTERNAL));
    }
    Ok(crate::csbc_cmd::exit_code(&reports))
}

/// Writes report.md (always), the plots (with `plots`: a 10-run closed-loop simulation for
/// the trajectory figure) and tables.tex (with `latex`) next to `file`.
fn evidence(file: &Path, plots: bool, latex: bool) -> anyhow::Result<Vec<String>> {
    let l = crate::evidence::load_report(file).map_err(anyhow::Error::msg)?;
    let dir = file.parent().unwrap_or(Path::new("."));
    let outcome = if plots {
        match crate::evidence::simulate(&l, 10, 0, None) {
            Ok((o, _)) => Some(o),
            Err(e) => {
                eprintln!("note: no plots: the network cannot be simulated: {e}");
                None
            }
        }
    } else {
        None
    };
    crate::simulate_cmd::write_evidence(dir, &l, outcome.as_ref(), None, latex)
}

/// Writes `DIR/report.json` (creating `DIR`); returns its path.
pub fn write_report(out: &Path, report: &impl Serialize) -> anyhow::Result<std::path::PathBuf> {
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let file = out.join("report.json");
    std::fs::write(&file, serde_json::to_string_pretty(report)?)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", file.display()))?;
    Ok(file)
}
