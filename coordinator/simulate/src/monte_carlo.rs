//! Closed-loop Monte Carlo: many independent runs of the whole network, in parallel over runs.
//! Run `r` draws everything from its own ChaCha8 stream seeded by `(seed, r)`, so the result
//! depends on the seed only — not on the number of threads or the order runs finish in.

use super::closed_loop::{ClosedLoop, Scratch};
use super::controller::Controller;
use super::initial::InitialSampler;
use super::monitor::{Monitor, Verdict, Violation};
use super::SimulateError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What to simulate.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Number of runs.
    pub runs: u64,
    /// Seed of the whole experiment.
    pub seed: u64,
    /// Subsystem whose trajectory is recorded.
    pub record_subsystem: usize,
    /// Runs `0..record_runs` record it (for the trajectory plot).
    pub record_runs: usize,
    /// Threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
}

/// The result of a Monte Carlo experiment.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outcome {
    /// Runs simulated.
    pub runs: u64,
    /// Runs that satisfy the specification: no violation in any observed state
    /// `x(0), …, x(K)` (`K` = [`Monitor::last_step`]: `T_d` for a safety task).
    pub satisfied: u64,
    /// `first_violation[k]`: runs whose first violation was seen in the observation of
    /// `x(k)`, `k = 0, …, K`; every entry counts against `satisfied`.
    pub first_violation: Vec<u64>,
    /// Runs (among the violating ones) whose first violation was leaving the state set.
    pub outside_state_set: u64,
    /// Runs stopped, without a violation, when a subsystem left the state set (the certified
    /// event "reach the unsafe set before leaving `X`").
    pub stopped_at_exit: u64,
    /// Recorded trajectories of the chosen subsystem: `[run][k][state]`, `k = 0, …, K`
    /// (recorded runs are simulated to the end even after a violation).
    pub trajectories: Vec<Vec<Vec<f64>>>,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Threads used.
    pub threads: usize,
}

impl Outcome {
    /// Runs satisfying the safety task of horizon `t` (`t` transitions: no violation in
    /// `x(0), …, x(t)`; first violation after step `t`, or none). The event Theorem 3.3 bounds
    /// at horizon `t` (docs/soundness.md §5). Meaningful for safety monitors (a violated prefix
    /// stays violated).
    pub fn satisfied_within(&self, t: u32) -> u64 {
        let violated: u64 = self
            .first_violation
            .iter()
            .take((t as usize).saturating_add(1))
            .sum();
        self.runs - violated
    }
}

/// The seed of run `r`'s stream (SplitMix64 finaliser of `seed` and `r`).
fn run_seed(seed: u64, r: u64) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    mix(mix(seed) ^ r)
}

struct RunResult {
    first_violation: Option<(u32, Violation)>,
    stopped_at_exit: bool,
    trajectory: Option<Vec<Vec<f64>>>,
}

struct Buffers {
    scratch: Scratch,
    x: Vec<f64>,
    next: Vec<f64>,
}

fn one_run<C: Controller + ?Sized, M: Monitor + ?Sized>(
    net: &ClosedLoop,
    controller: &C,
    monitor: &M,
    initial: &InitialSampler,
    settings: &Settings,
    r: u64,
    b: &mut Buffers,
) -> Result<RunResult, SimulateError> {
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed(settings.seed, r));
    initial.sample(&mut rng, &mut b.x)?;
    let d = net.dim();
    let record = (r as usize) < settings.record_runs && settings.record_subsystem < net.count;
    let at = settings.record_subsystem * d;
    let mut trajectory = record.then(Vec::new);
    let mut mode = controller.initial_mode(&b.x);
    let mut mstate = monitor.start();
    let mut first = None;
    let mut stopped = false;
    let mut decided = false;
    let last = monitor.last_step();
    for k in 0..=last {
        if let Some(t) = trajectory.as_mut() {
            t.push(b.x[at..at + d].to_vec());
        }
        if !decided {
            let (s, v) = monitor.observe(mstate, &b.x);
            mstate = s;
            match v {
                Verdict::Pending => {}
                Verdict::Accepted => decided = true,
                Verdict::StoppedAtExit => {
                    stopped = true;
                    decided = true;
                }
                Verdict::Violated(why) => {
                    first = Some((k, why));
                    decided = true;
                }
            }
            if decided && !record {
                break;
            }
        }
        if k == last {
            break;
        }
        net.step(
            &b.x,
            mode,
            controller,
            &mut rng,
            &mut b.scratch,
            &mut b.next,
        );
        mode = controller.next_mode(mode, &b.next);
        std::mem::swap(&mut b.x, &mut b.next);
    }
    if !decided && !monitor.pending_at_end_satisfies(mstate) {
        first = Some((last, Violation::Unsafe));
    }
    Ok(RunResult {
        first_violation: first,
        stopped_at_exit: stopped,
        trajectory,
    })
}

/// Runs `settings.runs` closed-loop simulations of `net` under `controller`, monitored by
/// `monitor`, from initial states drawn by `initial`.
///
/// # Errors
/// An initial state that cannot be drawn, or a thread pool that cannot be built.
pub fn monte_carlo<C: Controller, M: Monitor>(
    net: &ClosedLoop,
    controller: &C,
    monitor: &M,
    initial: &InitialSampler,
    settings: &Settings,
) -> Result<Outcome, SimulateError> {
    let t0 = Instant::now();
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = settings.threads {
        builder = builder.num_threads(t);
    }
    let pool = builder
        .build()
        .map_err(|e| SimulateError::Model(format!("thread pool: {e}")))?;
    let last = monitor.last_step();
    let n = net.count * net.dim();
    let results: Vec<Result<RunResult, SimulateError>> = pool.install(|| {
        (0..settings.runs as usize)
            .into_par_iter()
            .with_min_len(16)
            .map_init(
                || Buffers {
                    scratch: net.scratch(),
                    x: vec![0.0; n],
                    next: vec![0.0; n],
                },
                |b, r| one_run(net, controller, monitor, initial, settings, r as u64, b),
            )
            .collect()
    });
    let mut out = Outcome {
        runs: settings.runs,
        satisfied: 0,
        first_violation: vec![0; last as usize + 1],
        outside_state_set: 0,
        stopped_at_exit: 0,
        trajectories: Vec::new(),
        seconds: 0.0,
        threads: pool.current_num_threads(),
    };
    for r in results {
        let r = r?;
        if let Some((k, why)) = r.first_violation {
            out.first_violation[k as usize] += 1;
            if why == Violation::OutsideStateSet {
                out.outside_state_set += 1;
            }
        }
        out.stopped_at_exit += u64::from(r.stopped_at_exit);
        if let Some(t) = r.trajectory {
            out.trajectories.push(t);
        }
    }
    out.satisfied = out.runs - out.first_violation.iter().sum::<u64>();
    out.seconds = t0.elapsed().as_secs_f64();
    Ok(out)
}
