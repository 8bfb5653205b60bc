//! The worker runtime end to end: real `smallgain run` processes, real worker processes, real
//! iceoryx2 shared memory. Each test uses its own iceoryx2 file prefix
//! (`SMALLGAIN_IPC_PREFIX`), so it can check that none of its files is left in /dev/shm.

use crate::common::*;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn command(prefix: &str, args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_smallgain"));
    c.args(args)
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("SMALLGAIN_IPC_PREFIX", prefix);
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

/// `smallgain run CASE --out DIR ARGS` with the test's prefix; waits for it.
fn run(prefix: &str, case: &str, out: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let a = fixed_run_args(case, &out.to_string_lossy(), args);
    command(prefix, &[], env)
        .args(a)
        .output()
        .expect("smallgain runs")
}

fn classes(r: &Value) -> &Vec<Value> {
    r["classes"].as_array().expect("classes")
}

fn workers(r: &Value) -> &Vec<Value> {
    r["workers"].as_array().expect("workers section")
}

fn sum(r: &Value, field: &str) -> u64 {
    workers(r)
        .iter()
        .map(|w| w[field].as_u64().expect("count"))
        .sum()
}

fn assert_all_verified(r: &Value) {
    assert_eq!(r["status"], "complete");
    for c in classes(r) {
        assert_eq!(c["report"]["outcome"]["status"], "verified", "{}", c["key"]);
        assert!(c.get("failure").is_none());
    }
}

/// A running `smallgain run` whose stderr lines arrive on a channel.
struct Live {
    child: Child,
    lines: mpsc::Receiver<String>,
    log: Vec<String>,
}

impl Live {
    fn start(prefix: &str, case: &str, out: &Path, args: &[&str]) -> Live {
        let a = fixed_run_args(case, &out.to_string_lossy(), args);
        let mut child = command(prefix, &[], &[])
            .args(a)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("smallgain starts");
        let err = child.stderr.take().expect("stderr");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for l in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Live {
            child,
            lines,
            log: Vec::new(),
        }
    }

    /// Waits for a line satisfying `f` (120 s at most) and returns it.
    fn wait_for(&mut self, f: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(120);
        while Instant::now() < deadline {
            if let Ok(l) = self.lines.recv_timeout(Duration::from_millis(200)) {
                self.log.push(l.clone());
                if f(&l) {
                    return l;
                }
            }
        }
        panic!("line not seen; log:\n{}", self.log.join("\n"));
    }

    /// Waits until `n` more jobs finished.
    fn wait_jobs(&mut self, n: usize) {
        for _ in 0..n {
            self.wait_for(|l| l.starts_with('['));
        }
    }

    fn finish(mut self) -> (i32, String) {
        let status = self.child.wait().expect("waits");
        while let Ok(l) = self.lines.recv_timeout(Duration::from_secs(5)) {
            self.log.push(l);
        }
        (status.code().unwrap_or(-1), self.log.join("\n"))
    }
}

/// The pid in a line `worker K ready: pid P (…)`.
fn ready_pid(line: &str) -> i32 {
    line.split("pid ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no pid in {line}"))
}

fn sigkill(pid: i32) {
    signal(pid, libc::SIGKILL);
}

fn assert_no_process(pid: u64) {
    assert!(
        !Path::new(&format!("/proc/{pid}")).exists()
            || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .map(|s| s.contains(") Z "))
                .unwrap_or(true),
        "worker {pid} still alive"
    );
}

#[test]
fn thousand_heterogeneous_rooms_through_two_workers_match_the_in_process_run() {
    let p = ipc_prefix("thousand");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 1000);
    let (a, b) = (dir.path().join("workers"), dir.path().join("in-process"));
    let o = run(&p, &case, &a, &["--workers", "2"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&p, &case, &b, &["--in-process"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let (ra, rb) = (report(&a), report(&b));
    assert_eq!(classes(&ra).len(), 1000);
    assert_all_verified(&ra);
    assert_eq!(sum(&ra, "jobs_done"), 1000, "every result arrives once");
    assert_eq!(workers(&ra).len(), 2);
    assert_eq!(ra["execution"]["executor"], "workers");
    assert!(strip(&ra) == strip(&rb), "reports differ beyond timings");
    assert_no_ipc_leftovers(&p);
}

#[test]
fn a_worker_killed_mid_run_loses_and_duplicates_no_job() {
    let p = ipc_prefix("kill");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 60);
    let out = dir.path().join("out");
    let mut live = Live::start(&p, &case, &out, &["--workers", "2"]);
    let pid = ready_pid(&live.wait_for(|l| l.starts_with("worker 0 ready")));
    live.wait_jobs(5);
    sigkill(pid);
    live.wait_for(|l| l.starts_with("worker 0 replaced"));
    let (code, log) = live.finish();
    assert_eq!(code, 0, "{log}");
    assert!(log.contains("SIGKILL"), "{log}");
    let r = report(&out);
    assert_all_verified(&r);
    assert_eq!(classes(&r).len(), 60);
    assert_eq!(sum(&r, "jobs_done"), 60, "no job lost, none counted twice");
    assert_eq!(sum(&r, "restarts"), 1);
    assert_eq!(workers(&r)[0]["pids"].as_array().expect("pids").len(), 2);
    assert_no_ipc_leftovers(&p);
}

#[test]
fn a_worker_killed_again_and_again_still_completes_the_run() {
    let p = ipc_prefix("rekill");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 60);
    let out = dir.path().join("out");
    let mut live = Live::start(&p, &case, &out, &["--workers", "2"]);
    let mut pid = ready_pid(&live.wait_for(|l| l.starts_with("worker 0 ready")));
    for round in 0..3 {
        live.wait_jobs(4);
        sigkill(pid);
        let ready = live.wait_for(|l| l.starts_with("worker 0 ready"));
        assert!(
            ready.contains(&format!("generation {}", round + 1)),
            "{ready}"
        );
        pid = ready_pid(&ready);
    }
    let (code, log) = live.finish();
    assert_eq!(code, 0, "{log}");
    let r = report(&out);
    assert_all_verified(&r);
    assert_eq!(sum(&r, "jobs_done"), 60, "no job lost, none counted twice");
    assert_eq!(workers(&r)[0]["restarts"], 3);
    for w in workers(&r) {
        for pid in w["pids"].as_array().expect("pids") {
            assert_no_process(pid.as_u64().expect("pid"));
        }
    }
    assert_no_ipc_leftovers(&p);
}

#[test]
fn two_runs_at_the_same_time_on_different_cases_are_both_correct() {
    let p = ipc_prefix("concurrent");
    let dir = tempfile::tempdir().expect("tmp");
    let rooms = rooms(&dir, 24);
    let kuramoto = root()
        .join("examples/kuramoto.toml")
        .to_string_lossy()
        .into_owned();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let oa = a.to_string_lossy().into_owned();
    let ob = b.to_string_lossy().into_owned();
    let args = |case: &str, out: &str| fixed_run_args(case, out, &["--workers", "2"]);
    // Start both, then wait for both.
    let mut first = command(&p, &[], &[])
        .args(args(&rooms, &oa))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("first run starts");
    let mut second = command(&p, &[], &[])
        .args(args(&kuramoto, &ob))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("second run starts");
    assert_eq!(first.wait().expect("waits").code(), Some(0));
    assert_eq!(second.wait().expect("waits").code(), Some(0));
    for (case, out) in [(&rooms, &a), (&kuramoto, &b)] {
        let reference = dir.path().join("reference");
        let o = run(&p, case, &reference, &["--in-process"], &[]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(
            strip(&report(out)) == strip(&report(&reference)),
            "{case}: concurrent run differs from the in-process run"
        );
    }
    assert_no_ipc_leftovers(&p);
}

#[test]
fn a_job_that_always_crashes_its_worker_fails_after_k_tries_and_the_rest_completes() {
    let p = ipc_prefix("crash");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 12);
    let out = dir.path().join("out");
    let o = run(
        &p,
        &case,
        &out,
        &["--workers", "2", "--max-attempts", "3"],
        &[("SMALLGAIN_FAULT_CRASH_SUBSYSTEM", "5")],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stdout(&o).contains("INCOMPLETE"), "{}", stdout(&o));
    let r = report(&out);
    assert_eq!(r["status"], "incomplete");
    for c in classes(&r) {
        if c["representative"] == 5 {
            let why = c["failure"].as_str().expect("failure reason");
            assert!(why.contains("failed after 3 attempt(s)"), "{why}");
            assert!(why.contains("SIGABRT"), "{why}");
            assert_eq!(c["report"]["outcome"]["status"], "no_certificate");
        } else {
            assert_eq!(c["report"]["outcome"]["status"], "verified", "{}", c["key"]);
        }
    }
    assert_eq!(sum(&r, "jobs_done"), 11);
    let crashes = stderr(&o)
        .matches(") exited (signal: 6 (SIGABRT)); re-queued")
        .count();
    assert_eq!(crashes, 3, "{}", stderr(&o));
    // Every crash but possibly the last (when nothing is left to do) gets a replacement.
    let restarts = sum(&r, "restarts");
    assert!((2..=3).contains(&restarts), "{restarts} restarts");
    assert_eq!(
        r["bound"]["upper_bound"], 1.0,
        "a failed class counts as bound 1"
    );
    assert_no_ipc_leftovers(&p);
}

#[test]
fn a_hanging_worker_and_a_garbage_answer_are_detected() {
    let p = ipc_prefix("hang");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 8);
    let out = dir.path().join("out");
    let o = run(
        &p,
        &case,
        &out,
        &[
            "--workers",
            "2",
            "--max-attempts",
            "2",
            "--job-timeout",
            "3",
        ],
        &[
            ("SMALLGAIN_FAULT_HANG_SUBSYSTEM", "2"),
            ("SMALLGAIN_FAULT_GARBAGE_SUBSYSTEM", "6"),
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = report(&out);
    for c in classes(&r) {
        let why = c["failure"].as_str().unwrap_or("");
        match c["representative"].as_u64() {
            Some(2) => assert!(why.contains("exceeded the time limit"), "{why}"),
            Some(6) => assert!(why.contains("garbage"), "{why}"),
            _ => assert_eq!(c["report"]["outcome"]["status"], "verified"),
        }
    }
    assert_eq!(sum(&r, "jobs_done"), 6);
    assert_no_ipc_leftovers(&p);
}

#[test]
fn ctrl_c_stops_workers_cleans_shared_memory_and_keeps_partial_results() {
    let p = ipc_prefix("sigint");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 200);
    let out = dir.path().join("out");
    let mut live = Live::start(&p, &case, &out, &["--workers", "2"]);
    live.wait_for(|l| l.starts_with("worker 1 ready"));
    live.wait_jobs(6);
    signal(live.child.id() as i32, libc::SIGINT);
    let (code, log) = live.finish();
    assert_eq!(code, 130, "{log}");
    let r = report(&out);
    assert_eq!(r["status"], "partial");
    let done = classes(&r)
        .iter()
        .filter(|c| c["report"]["outcome"]["status"] == "verified")
        .count();
    let open = classes(&r)
        .iter()
        .filter(|c| {
            c["failure"]
                .as_str()
                .is_some_and(|f| f.contains("interrupted"))
        })
        .count();
    assert!(done >= 6, "finished results are kept ({done})");
    assert!(open > 0 && done + open == 200, "{done} + {open}");
    // The counts add up: what was solved is what was sent and neither failed nor interrupted.
    let x = &r["execution"];
    let n = |k: &str| {
        x[k].as_u64()
            .unwrap_or_else(|| panic!("execution.{k}: {x}"))
    };
    assert_eq!(n("jobs"), 200, "{x}");
    assert_eq!(n("solved"), done as u64, "{x}");
    assert_eq!(n("interrupted"), open as u64, "{x}");
    assert_eq!(
        n("solved") + n("failed") + n("interrupted") + n("from_cache"),
        n("jobs"),
        "{x}"
    );
    for w in workers(&r) {
        for pid in w["pids"].as_array().expect("pids") {
            assert_no_process(pid.as_u64().expect("pid"));
        }
    }
    assert_no_ipc_leftovers(&p);
}

#[test]
fn a_rerun_with_a_cache_solves_nothing_and_reports_the_same() {
    let p = ipc_prefix("cache");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 10);
    let cache = dir.path().join("cache").to_string_lossy().into_owned();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = run(&p, &case, &a, &["--workers", "2", "--cache", &cache], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("10 sent to the executor, 0 from cache"));
    let o = run(&p, &case, &b, &["--workers", "2", "--cache", &cache], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("0 sent to the executor, 10 from cache"),
        "{}",
        stderr(&o)
    );
    let rb = report(&b);
    assert_eq!(rb["execution"]["solved"], 0);
    assert!(strip(&report(&a)) == strip(&rb));
    // The cached report still verifies.
    let f = b.join("report.json").to_string_lossy().into_owned();
    let v = command(&p, &["verify", &f], &[])
        .output()
        .expect("verify runs");
    assert_eq!(v.status.code(), Some(0), "{}", stdout(&v));
    assert_no_ipc_leftovers(&p);
}

#[test]
fn the_worker_subcommand_refuses_a_bad_run_id() {
    let o = command(
        "sgtbad_",
        &[
            "worker",
            "--run-id",
            "a/b",
            "--index",
            "0",
            "--parent",
            &std::process::id().to_string(),
            "--ipc-prefix",
            "sgtbad_",
        ],
        &[],
    )
    .output()
    .expect("runs");
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("run id"), "{}", stderr(&o));
}

#[test]
fn workers_exit_when_the_coordinator_dies_and_the_next_run_cleans_up() {
    let p = ipc_prefix("orphan");
    let dir = tempfile::tempdir().expect("tmp");
    let case = rooms(&dir, 200);
    let out = dir.path().join("out");
    let mut live = Live::start(&p, &case, &out, &["--workers", "2"]);
    // The two workers answer their hello in either order.
    let (mut w0, mut w1) = (None, None);
    while w0.is_none() || w1.is_none() {
        let l =
            live.wait_for(|l| l.starts_with("worker 0 ready") || l.starts_with("worker 1 ready"));
        let pid = Some(ready_pid(&l));
        if l.starts_with("worker 0") {
            w0 = pid;
        } else {
            w1 = pid;
        }
    }
    let (w0, w1) = (w0.expect("worker 0"), w1.expect("worker 1"));
    live.wait_jobs(2);
    sigkill(live.child.id() as i32);
    let (code, _) = live.finish();
    assert_eq!(code, -1, "killed by a signal");
    let deadline = Instant::now() + Duration::from_secs(10);
    let gone = |pid: i32| !Path::new(&format!("/proc/{pid}")).exists();
    while !(gone(w0) && gone(w1)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(gone(w0) && gone(w1), "orphaned workers {w0} {w1}");
    assert!(
        !ipc_leftovers(&p).is_empty(),
        "a killed coordinator leaves its files"
    );
    // The next run (any case, same prefix) removes the crashed run's leftovers.
    let small = rooms(&dir, 4);
    let o = run(
        &p,
        &small,
        &dir.path().join("next"),
        &["--workers", "1"],
        &[],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_no_ipc_leftovers(&p);
}
