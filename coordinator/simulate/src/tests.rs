//! Tests of the simulator against the model's closed forms.

use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use smallgain_model::case_file;
use smallgain_poly::{expectation, parse_expr, Var};

const ROOM: &str = include_str!("../../../examples/room.toml");

fn small_room(n: usize) -> smallgain_model::Case {
    let text = ROOM.replace("count = 1000", &format!("count = {n}"));
    case_file::parse(&text, "room.toml").unwrap()
}

fn paper_controller(case: &smallgain_model::Case) -> ClassFeedback {
    let law = vec![vec![parse_expr("-0.012*T + 0.8").unwrap()]];
    ClassFeedback::new(&case.subsystem.states, vec![0; case.network.count], &law).unwrap()
}

/// One step from a fixed network state: the sample mean and variance of each room's next
/// temperature match `E[f]` and `E[f²] − E[f]²` computed exactly from the model's dynamics
/// polynomial and noise moments (with u, w1, w2 substituted by the controller and the
/// neighbours' outputs).
#[test]
fn one_step_mean_and_variance_match_the_closed_form() {
    let case = small_room(5);
    let net = ClosedLoop::from_case(&case).unwrap();
    let ctl = paper_controller(&case);
    let x = [18.0, 19.5, 21.0, 22.5, 20.0];
    let mut scratch = net.scratch();
    let mut next = vec![0.0; 5];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let m = 200_000;
    let (mut s1, mut s2) = (vec![0.0; 5], vec![0.0; 5]);
    for _ in 0..m {
        net.step(&x, 0, &ctl, &mut rng, &mut scratch, &mut next);
        for i in 0..5 {
            s1[i] += next[i];
            s2[i] += next[i] * next[i];
        }
    }
    let t = &case.subsystem;
    let s = Var::new("s");
    let noise = vec![(s, t.noise[0].1.clone())];
    for i in 0..5 {
        let p = case.parameters_for(i);
        let (l, r) = ((i + 4) % 5, (i + 1) % 5);
        let u = -0.012 * x[i] + 0.8;
        let val = |n: &str| match n {
            "T" => Some(x[i]),
            "u" => Some(u),
            "w1" => Some(x[l]),
            "w2" => Some(x[r]),
            _ => p.get(n).copied(),
        };
        let f = t.dynamics[0]
            .to_poly(&|n| (n == "s").then_some(s), &val)
            .unwrap();
        let mean = expectation(&f, &noise).unwrap().coeff(&Default::default());
        let second = expectation(&f.mul_poly(&f), &noise)
            .unwrap()
            .coeff(&Default::default());
        let var = second - mean * mean;
        assert!((var - 0.01).abs() < 1e-9, "closed-form variance {var}");
        let sm = s1[i] / m as f64;
        let sv = s2[i] / m as f64 - sm * sm;
        // Standard errors: sqrt(var/m) ≈ 2.2e-4 for the mean, var·sqrt(2/m) ≈ 3.2e-5 for the
        // variance; 5 standard errors.
        assert!(
            (sm - mean).abs() < 5.0 * (var / m as f64).sqrt(),
            "room {i}: mean {sm} vs {mean}"
        );
        assert!(
            (sv - var).abs() < 5.0 * var * (2.0 / m as f64).sqrt(),
            "room {i}: var {sv} vs {var}"
        );
    }
}

#[test]
fn results_do_not_depend_on_threads_and_monitor_follows_quantifiers() {
    let case = small_room(20);
    let net = ClosedLoop::from_case(&case).unwrap();
    let ctl = paper_controller(&case);
    let mon =
        SafetyMonitor::from_case(&case, &net.parameter_names, net.parameters.clone()).unwrap();
    let init =
        InitialSampler::from_case(&case, &net.parameter_names, net.parameters.clone()).unwrap();
    let run = |threads| {
        monte_carlo(
            &net,
            &ctl,
            &mon,
            &init,
            &Settings {
                runs: 300,
                seed: 11,
                record_subsystem: 0,
                record_runs: 3,
                threads: Some(threads),
            },
        )
        .unwrap()
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.satisfied, b.satisfied);
    assert_eq!(a.first_violation, b.first_violation);
    assert_eq!(a.trajectories, b.trajectories);
    assert_eq!(a.trajectories.len(), 3);
    assert_eq!(a.trajectories[0].len(), 11);
    assert!(a.trajectories[0][0][0] >= 19.5 && a.trajectories[0][0][0] <= 20.0);
    // `any`: one room in [23, 50] is a violation; every room inside [17, 23] is not.
    let mut x = vec![20.0; 20];
    assert_eq!(mon.observe(0, &x).1, Verdict::Pending);
    x[7] = 23.5;
    assert_eq!(mon.observe(0, &x).1, Verdict::Violated(Violation::Unsafe));
    x[7] = 60.0;
    assert_eq!(
        mon.observe(0, &x).1,
        Verdict::Violated(Violation::OutsideStateSet)
    );
    // The event "reach Xu before leaving X": leaving X stops the run, but the unsafe set
    // reached at the same step still counts.
    let stopped = mon.clone().with_exit_violation(false);
    assert_eq!(stopped.observe(0, &x).1, Verdict::StoppedAtExit);
    x[8] = 24.0;
    assert_eq!(
        stopped.observe(0, &x).1,
        Verdict::Violated(Violation::Unsafe)
    );
    // `all`: with p1 as a product set, one cold room is not enough.
    let all = ROOM.replace("count = 1000", "count = 20").replace(
        "T = [1, 17] }, quantifier = \"any\"",
        "T = [1, 17] }, quantifier = \"all\"",
    );
    let c2 = case_file::parse(&all, "room.toml").unwrap();
    let m2 = SafetyMonitor::from_case(&c2, &net.parameter_names, net.parameters.clone()).unwrap();
    let mut y = vec![20.0; 20];
    y[3] = 10.0;
    assert_eq!(m2.observe(0, &y).1, Verdict::Pending);
    let y = vec![10.0; 20];
    assert_eq!(m2.observe(0, &y).1, Verdict::Violated(Violation::Unsafe));
}

/// A chain given by a coupling matrix: the end rooms have one neighbour, and their second
/// internal input takes the `unconnected` value (0, weight 0), as in the certificate's job.
#[test]
fn unfed_internal_inputs_take_the_unconnected_value() {
    let text = include_str!("../../../examples/room-chain-3.toml");
    let case = case_file::parse(text, "room-chain-3.toml").unwrap();
    let net = ClosedLoop::from_case(&case).unwrap();
    let nominal = net.nominal();
    let ctl = ClassFeedback::new(
        &case.subsystem.states,
        vec![0; 3],
        &[vec![smallgain_poly::parse_expr("0.5").unwrap()]],
    )
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut scratch = nominal.scratch();
    let x = vec![20.0, 21.0, 22.0];
    let mut next = vec![0.0; 3];
    nominal.step(&x, 0, &ctl, &mut rng, &mut scratch, &mut next);
    // T⁺ = 0.93 T + 0.005 (neighbours) + mu u (TH − T) + iota TE.
    let local = |t: f64| 0.145 * 0.5 * (45.0 - t) + 0.06 * -15.0;
    let want = [
        0.93 * 20.0 + 0.005 * 21.0 + local(20.0),
        0.93 * 21.0 + 0.005 * (20.0 + 22.0) + local(21.0),
        0.93 * 22.0 + 0.005 * 21.0 + local(22.0),
    ];
    for (a, b) in next.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{next:?} vs {want:?}");
    }
}

/// Deterministic drift `T⁺ = T + 0.31` from `T(0) ∈ [19.95, 20]`: `T(9) ≤ 22.79 < 23` and
/// `T(10) ≥ 23.05`, so every run is safe at `k = 0, …, 9` and unsafe (`p2 = [23, 50]`) exactly
/// at the last step `k = T_d = 10`. The certified event includes `x(T_d)` (docs/soundness.md
/// §5): every run violates, and the curve over horizons counts `x(0), …, x(t)`.
#[test]
fn a_violation_at_the_last_step_counts() {
    let text = ROOM
        .replace("count = 1000", "count = 3")
        .replace(
            "T = \"(1 - 2*eps - iota)*T + mu*u*(TH - T) + eps*(w1 + w2) + iota*TE + 0.1*s\"",
            "T = \"T + 0.31 + 0*u + 0*(w1 + w2) + 0.1*s\"",
        )
        .replace(
            "p0 = { box = { T = [19.5, 20] }",
            "p0 = { box = { T = [19.95, 20] }",
        );
    let case = case_file::parse(&text, "drift.toml").unwrap();
    assert_eq!(case.safety.horizon, 10);
    // Noise at its mean (0): the drift is exact.
    let net = ClosedLoop::from_case(&case).unwrap().nominal();
    let ctl = paper_controller(&case);
    let mon =
        SafetyMonitor::from_case(&case, &net.parameter_names, net.parameters.clone()).unwrap();
    let init =
        InitialSampler::from_case(&case, &net.parameter_names, net.parameters.clone()).unwrap();
    let runs = 200;
    let out = monte_carlo(
        &net,
        &ctl,
        &mon,
        &init,
        &Settings {
            runs,
            seed: 3,
            record_subsystem: 0,
            record_runs: 2,
            threads: Some(1),
        },
    )
    .unwrap();
    let mut want = vec![0; 11];
    want[10] = runs;
    assert_eq!(out.first_violation, want, "first violations by step");
    assert_eq!(out.satisfied, 0, "every run is unsafe at k = T_d");
    assert_eq!(out.satisfied_within(9), runs, "x(0..=9) are all safe");
    assert_eq!(out.satisfied_within(10), 0);
    // The recorded trajectory has the 11 observed states, the last one unsafe.
    let t = &out.trajectories[0];
    assert_eq!(t.len(), 11);
    assert!(t[9][0] < 23.0 && t[10][0] >= 23.0, "{t:?}");
}
