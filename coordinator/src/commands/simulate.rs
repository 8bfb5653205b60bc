//! `smallgain simulate DIR/report.json --runs N --seed S`, and the evidence `run --plots`
//! writes: plots, `report.md`, `tables.tex`.

use crate::evidence;
use crate::exit::Outcome;
use crate::options::SimulateOptions;
use crate::report::load::{load_report, Loaded};
use std::path::Path;

/// `smallgain simulate`.
pub fn simulate(o: &SimulateOptions) -> anyhow::Result<Outcome> {
    let report = o.report.as_path();
    let (runs, seed, latex, adversarial) = (o.runs.get(), o.seed, o.latex, o.adversarial);
    let threads = o.threads.map(std::num::NonZeroUsize::get);
    let l = match load_report(report) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(Outcome::BadInput);
        }
    };
    let dir = report.parent().unwrap_or(Path::new("."));
    // Before simulating: the results go next to the report.
    if let Err(e) = crate::output::check_dir(dir) {
        eprintln!("error: {e}");
        return Ok(Outcome::BadInput);
    }
    if l.case.spec.is_some() {
        if adversarial {
            eprintln!("error: --adversarial: only for a [safety] report, not a [spec] one");
            return Ok(Outcome::BadInput);
        }
        return simulate_spec(&l, report, dir, runs, seed, threads);
    }
    eprintln!(
        "simulating {} runs of {} subsystems for {} steps …",
        runs, l.case.network.count, l.case.safety.horizon
    );
    let model = if adversarial {
        evidence::SimModel::Adversarial
    } else {
        evidence::SimModel::Real
    };
    let (out, notes) = match evidence::simulate_model(&l, runs, seed, threads, model) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {}: {e}", report.display());
            return Ok(Outcome::BadInput);
        }
    };
    let summary = evidence::summarise(&l, &out, seed, notes);
    // The adversarial stress test has files of its own: it never overwrites the simulation of
    // the real model (simulation.json, the plots, report.md).
    let sim_file = dir.join(if adversarial {
        "simulation-adversarial.json"
    } else {
        "simulation.json"
    });
    crate::output::write_atomic(
        &sim_file,
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let written: Vec<String> = if adversarial {
        crate::figures::bound_plot(&dir.join("bound-adversarial"), &l, Some(&summary))?
            .iter()
            .map(|f| f.display().to_string())
            .collect()
    } else {
        let plots = crate::figures::PlotOptions::default();
        evidence::write_evidence(dir, &l, Some(&out), Some(&summary), latex, &plots)?
    };

    println!("{}", l.case.name);
    println!(
        "  simulated:    {} runs × {} subsystems × {} steps in {:.2} s ({} threads, seed {seed})",
        summary.runs, summary.subsystems, summary.horizon, summary.seconds, summary.threads
    );
    println!(
        "  empirical:    P(satisfy) = {}/{} = {:.6}, 95% Clopper-Pearson [{:.6}, {:.6}]",
        summary.satisfied, summary.runs, summary.empirical, summary.ci95.0, summary.ci95.1
    );
    println!(
        "  certified:    P(satisfy) >= {:.6}",
        summary.certified_lower_bound
    );
    println!(
        "  event:        {} (the certified event)",
        summary.certified_event.describe()
    );
    if summary.stopped_at_exit > 0 || summary.outside_state_set > 0 {
        println!(
            "  left X:       {} run(s) stopped at leaving X (not violations), {} run(s) violated by leaving X",
            summary.stopped_at_exit, summary.outside_state_set
        );
    }
    for n in &summary.method {
        if n.starts_with("class ") || n.starts_with("model simulated") {
            println!("  note:         {n}");
        }
    }
    println!("  wrote:        {}", sim_file.display());
    for w in &written {
        println!("                {w}");
    }
    if summary.soundness_alarm {
        let msg = format!(
            "SOUNDNESS ALARM: the empirical 95% interval [{:.6}, {:.6}] lies entirely BELOW the \
             certified lower bound {:.6}. A certificate or the composition is wrong; do not \
             trust this report.",
            summary.ci95.0, summary.ci95.1, summary.certified_lower_bound
        );
        println!("  !!! {msg}");
        eprintln!("error: {msg}");
        return Ok(Outcome::Unverified);
    }
    println!("  consistent:   the certified bound is not contradicted by the simulation");
    Ok(Outcome::Verified)
}

/// `smallgain simulate` on a spec report: every initial label against its bound.
fn simulate_spec(
    l: &Loaded,
    report: &Path,
    dir: &Path,
    runs: u64,
    seed: u64,
    threads: Option<usize>,
) -> anyhow::Result<Outcome> {
    let horizon = l.case.spec.as_ref().map_or(0, |s| s.horizon);
    eprintln!(
        "simulating {} runs per initial label of {} subsystems for {} steps under the \
         switching controller …",
        runs, l.case.network.count, horizon
    );
    let summary = match crate::spec_simulate::simulate_spec(l, runs, seed, threads) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", report.display());
            return Ok(Outcome::BadInput);
        }
    };
    let sim_file = dir.join("simulation.json");
    crate::output::write_atomic(
        &sim_file,
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    println!("{}", l.case.name);
    println!(
        "  simulated:    {} runs per initial label × {} subsystems × {} steps ({} threads, \
         seed {seed}), spec {}",
        summary.runs, summary.subsystems, summary.horizon, summary.threads, summary.spec
    );
    for s in &summary.labels {
        println!(
            "  label {}:     P(satisfy) = {}/{} = {:.6}, 95% Clopper-Pearson [{:.6}, {:.6}]; \
             certified >= {:.6}{}",
            s.label,
            s.satisfied,
            s.runs,
            s.empirical,
            s.ci95.0,
            s.ci95.1,
            s.certified_lower_bound,
            if s.soundness_alarm { "  !!! ALARM" } else { "" }
        );
    }
    for n in &summary.method {
        if n.starts_with("partition set ") || n.starts_with("initial label ") {
            println!("  note:         {n}");
        }
    }
    println!("  wrote:        {}", sim_file.display());
    if summary.soundness_alarm {
        let bad: Vec<String> = summary
            .labels
            .iter()
            .filter(|s| s.soundness_alarm)
            .map(|s| {
                format!(
                    "label {}: [{:.6}, {:.6}] below {:.6}",
                    s.label, s.ci95.0, s.ci95.1, s.certified_lower_bound
                )
            })
            .collect();
        let msg = format!(
            "SOUNDNESS ALARM: the empirical 95% interval lies entirely BELOW the certified \
             lower bound ({}). A certificate or the composition is wrong; do not trust this \
             report.",
            bad.join("; ")
        );
        println!("  !!! {msg}");
        eprintln!("error: {msg}");
        return Ok(Outcome::Unverified);
    }
    println!("  consistent:   the certified bounds are not contradicted by the simulation");
    Ok(Outcome::Verified)
}
