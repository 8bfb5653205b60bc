//! `smallgain bench workers`: the same job set through the in-process executor (optional) and
//! through 1..N worker processes; prints the scaling table (wall time, jobs/s, speed-up, mean
//! IPC latency per job (mean and median), IPC as a share of solve time, wall time versus
//! in-process), then the IPC round trip of a real job's request and result sizes without the
//! solve (median of 200 pings).

use crate::case_input::load_with_settings;
use crate::executor::{Executor, InProcess, JobResult};
use crate::exit::Outcome;
use crate::runtime::payload::{encode_job, encode_report};
use crate::runtime::{default_workers, PoolOptions, WorkerPool};
use smallgain_barrier::SubsystemJob;
use smallgain_compose::classes;
use smallgain_model::ControllerMethod;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn solved(results: &[JobResult]) -> usize {
    results.iter().filter(|r| r.is_ok()).count()
}

/// `smallgain bench workers`.
pub fn workers(
    path: Option<&Path>,
    method: Option<ControllerMethod>,
    max_workers: Option<usize>,
    in_process: bool,
) -> anyhow::Result<Outcome> {
    let input = load_with_settings(path, method)?;
    let (case, settings) = (&input.case, &input.settings);
    let classes = classes(case).map_err(|e| anyhow::anyhow!("network: {e}"))?;
    let jobs: Vec<SubsystemJob> = classes
        .iter()
        .map(|c| SubsystemJob::from_case(case, c.representative, settings))
        .collect();
    let n = jobs.len();
    let max = max_workers.unwrap_or_else(default_workers).max(1);
    println!(
        "{}: {} subsystems, {n} job(s) (classes), method {}",
        case.name, case.network.count, settings.method
    );
    println!(
        "{:>10} {:>9} {:>9} {:>8} {:>10} {:>13} {:>13} {:>12} {:>11}",
        "executor",
        "wall s",
        "jobs/s",
        "speedup",
        "solve s",
        "IPC mean us",
        "IPC median us",
        "IPC/solve %",
        "vs in-proc"
    );
    let mut quiet = |_: usize, _: usize, _: usize, _: &JobResult| {};
    let mut base: Option<f64> = None;
    if in_process {
        let t = Instant::now();
        let r = InProcess.solve_all(&jobs, &mut quiet);
        let wall = t.elapsed().as_secs_f64();
        anyhow::ensure!(solved(&r) == n, "in-process: not every job solved");
        base = Some(wall);
        println!(
            "{:>10} {:>9.2} {:>9.2} {:>8} {:>10.2} {:>13} {:>13} {:>12} {:>11}",
            "in-proc",
            wall,
            n as f64 / wall,
            "-",
            wall,
            "-",
            "-",
            "-",
            "-"
        );
    }
    let mut one: Option<f64> = None;
    for k in 1..=max {
        let mut pool = WorkerPool::new(PoolOptions {
            workers: k,
            ..PoolOptions::default()
        })?;
        let t = Instant::now();
        let r = pool.solve_all(&jobs, &mut quiet);
        let wall = t.elapsed().as_secs_f64();
        anyhow::ensure!(solved(&r) == n, "{k} worker(s): not every job solved");
        let stats = pool.worker_stats().unwrap_or_default();
        let busy: f64 = stats.iter().map(|s| s.busy_seconds).sum();
        let ipc: f64 = stats.iter().map(|s| s.ipc_seconds_total).sum();
        let done: usize = stats.iter().map(|s| s.jobs_done).sum();
        let samples: Vec<f64> = stats.iter().flat_map(|s| s.ipc_samples.clone()).collect();
        let first = *one.get_or_insert(wall);
        println!(
            "{:>10} {:>9.2} {:>9.2} {:>8.2} {:>10.2} {:>13.1} {:>13.1} {:>12.3} {:>11}",
            format!("{k} worker"),
            wall,
            n as f64 / wall,
            first / wall,
            busy,
            ipc / done.max(1) as f64 * 1e6,
            median(samples) * 1e6,
            ipc / busy.max(1e-12) * 100.0,
            base.map_or("-".to_string(), |b| format!(
                "{:+.2}%",
                (wall / b - 1.0) * 100.0
            ))
        );
    }
    // The round trip of a real job's sizes, without the solve.
    if let Some(job) = jobs.first() {
        let request = encode_job(job).map_err(|e| anyhow::anyhow!(e))?;
        let report = job.solve().map_err(|e| anyhow::anyhow!("{e}"))?;
        let reply = encode_report(&report)
            .map_err(|e| anyhow::anyhow!(e))?
            .len();
        let mut pool = WorkerPool::new(PoolOptions {
            workers: 1,
            ..PoolOptions::default()
        })?;
        let rt = pool
            .ping_round_trips(&request, reply, 200)
            .map_err(|e| anyhow::anyhow!("IPC round trip: {e}"))?;
        println!(
            "IPC round trip, request {} B + result {} B, no solve: median {:.1} us (min {:.1}, 200 pings); job solve {:.1} ms",
            request.len(),
            reply,
            median(rt.clone()) * 1e6,
            rt.iter().copied().fold(f64::INFINITY, f64::min) * 1e6,
            (report.synthesis_seconds + report.verification_seconds) * 1e3
        );
    }
    Ok(Outcome::Verified)
}
