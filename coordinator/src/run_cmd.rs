//! `smallgain run`: classes → per-class synthesis and verification → network bound → report.

use crate::cli::EXIT_INPUT;
use crate::csbc_cmd::load_with_settings;
use crate::executor::{Executor, InProcess, JobResult};
use serde::Serialize;
use smallgain_worker::barrier::{SubsystemJob, SynthesisOutcome, SynthesisReport};
use smallgain_worker::compose::{classes, network_bound, Class, NetworkBound};
use smallgain_worker::model::{Network, Quantifier};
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
    classes: Vec<ClassEntry<'a>>,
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
    plots: bool,
    latex: bool,
) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let (case, settings) = match load_with_settings(path, method) {
        Ok(cs) => cs,
        Err(code) => return Ok(code),
    };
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
    let jobs: Vec<SubsystemJob> = classes
        .iter()
        .map(|c| SubsystemJob::from_case(&case, c.representative, &settings))
        .collect();
    let mut executor = InProcess;
    let mut progress = |done: usize, total: usize, job: &SubsystemJob, r: &JobResult| {
        let class = &classes[done - 1];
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
            Err(e) => eprintln!("[{done}/{total}] class {}: error: {e}", class.key),
        }
    };
    let results = executor.solve_all(&jobs, &mut progress);
    let mut reports = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Ok(report) => reports.push(report),
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(EXIT_INPUT));
            }
        }
    }
    let bound = network_bound(&case, &classes, &reports);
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
        classes: classes
            .iter()
            .zip(&reports)
            .map(|(c, r)| ClassEntry {
                key: &c.key,
                representative: c.representative,
                members: c.members.len(),
                report: r,
            })
            .collect(),
        seconds: t0.elapsed().as_secs_f64(),
        case_source: &source,
        class_of: crate::evidence::class_of(&classes, case.network.count),
    };
    std::fs::create_dir_all(out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
    let file = out.join("report.json");
    std::fs::write(&file, serde_json::to_string_pretty(&report)?)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", file.display()))?;

    println!("{}", case.name);
    println!(
        "  network:      {} subsystems ({:?}), {} class(es)",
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
        Err(why) => println!("  paper Thm 4.2: not formed: {why}"),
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
