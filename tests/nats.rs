//! Many hosts through NATS JetStream: a real `nats-server -js` on a free loopback port with a
//! temporary store, agents as separate processes (`smallgain agent`, 1 worker each), and
//! `run --nats`. The report must equal the in-process report apart from timing and execution
//! fields, and `verify` must pass — undisturbed, and after each fault: an agent SIGKILLed
//! mid-run (its jobs are redelivered after the ack wait), the server restarted mid-run (file
//! storage), an agent whose worker forges a certificate (re-proved, rejected, re-solved,
//! reported), and the coordinator killed and run again (it resumes; no job is solved twice).
//! Skipped with a note if `nats-server` cannot be started (deploy/setup.sh installs it).

use crate::common::*;
use serde_json::Value;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The tests share two cores: one scenario at a time.
static SERIAL: Mutex<()> = Mutex::new(());
/// Rooms of the fault scenarios (the undisturbed test runs 200).
const FAULT_ROOMS: usize = 12;

/// A nats-server with JetStream on a free port and a temporary store.
struct Server {
    child: Child,
    port: u16,
    store: PathBuf,
}

impl Server {
    /// Starts one, or `None` (with a note) if nats-server cannot be started.
    fn start(dir: &Path) -> Option<Server> {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map(|a| a.port())
            .expect("a free port");
        let store = dir.join("js");
        let child = spawn_server(port, &store)?;
        Some(Server { child, port, store })
    }

    fn url(&self) -> String {
        format!("nats://127.0.0.1:{}", self.port)
    }

    /// Stops the server (SIGTERM) and starts it again on the same port and store.
    fn restart(&mut self) {
        signal(self.child.id() as i32, libc::SIGTERM);
        let _ = self.child.wait();
        self.child = spawn_server(self.port, &self.store).expect("nats-server restarts");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn spawn_server(port: u16, store: &Path) -> Option<Child> {
    let p = port.to_string();
    let spawned = Command::new("nats-server")
        .args(["-js", "-a", "127.0.0.1", "-p", &p, "-sd"])
        .arg(store)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => {
            eprintln!("SKIPPED: nats-server cannot be started ({e}); deploy/setup.sh installs it");
            return None;
        }
    };
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        if TcpStream::connect(("127.0.0.1", port)).is_ok() {
            return Some(child);
        }
        if let Ok(Some(st)) = child.try_wait() {
            eprintln!("SKIPPED: nats-server exited at start ({st})");
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    eprintln!("SKIPPED: nats-server did not listen on port {port} within 10 s");
    None
}

/// An agent process with its stderr in a file.
struct Agent {
    child: Child,
    log: PathBuf,
}

impl Agent {
    fn start(server: &Server, ns: &str, log: PathBuf, env: &[(&str, &str)]) -> Agent {
        let file = std::fs::File::create(&log).expect("agent log");
        let mut c = Command::new(env!("CARGO_BIN_EXE_smallgain"));
        c.args(["agent", "--nats", &server.url(), "--namespace", ns])
            .args(["--workers", "1", "--ack-wait", "2"])
            .current_dir(root())
            .env("OPENBLAS_NUM_THREADS", "1")
            .env(
                "SMALLGAIN_IPC_PREFIX",
                format!(
                    "sgn{}{}_",
                    std::process::id(),
                    log.file_stem().unwrap().to_string_lossy()
                ),
            )
            .stdout(Stdio::null())
            .stderr(file);
        for (k, v) in env {
            c.env(k, v);
        }
        Agent {
            child: c.spawn().expect("agent starts"),
            log,
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn solved(&self) -> usize {
        self.log().matches("agent: solved job").count()
    }

    /// SIGTERM, then waits: the agent must drain and exit 0.
    fn stop(mut self) -> String {
        signal(self.child.id() as i32, libc::SIGTERM);
        let st = self.child.wait().expect("agent exits");
        let log = self.log();
        assert!(st.success(), "agent exit {st}:\n{log}");
        assert!(log.contains("agent: drained"), "{log}");
        log
    }
}

impl Drop for Agent {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A copy of the heterogeneous room example with `count` rooms (one class each, degree 2), at
/// one path per count for the whole test binary (the report names the case file, so the
/// reference and the runs must read the same file).
fn rooms(count: usize) -> String {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    let dir = DIR.get_or_init(|| tempfile::tempdir().expect("tmp")).path();
    let p = dir.join(format!("rooms-{count}.toml"));
    if !p.exists() {
        let text = rooms_text(count);
        assert!(text.contains("barrier_degree = 2\n"), "fixture changed");
        let tmp = dir.join(format!("rooms-{count}.tmp"));
        std::fs::write(&tmp, text).expect("case written");
        std::fs::rename(&tmp, &p).expect("case renamed");
    }
    p.to_string_lossy().into_owned()
}

fn run_cmd(case: &str, out: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_smallgain"));
    c.args([
        "run",
        case,
        "--method",
        "fixed",
        "--gain-rounds",
        "0",
        // One job per room through the stream (robust classes would solve boxes in the
        // coordinator), in the paper's SOS form (the quick one at degree 2).
        "--classes",
        "exact",
        "--forms",
        "sos",
        // The bound of 200 degree-2 rooms is trivial: no automatic diagnosis, whose extra
        // solves would go through the agents too and spoil the job counts.
        "--no-diagnose",
        // One pass per class as configured: further passes for the dominant classes would
        // depend on the wall clock (the budget) and spoil both the job counts and the
        // comparison with the in-process report.
        "--budget",
        "0.000001",
        "--out",
    ])
    .arg(out)
    .args(args)
    .current_dir(root())
    .env("OPENBLAS_NUM_THREADS", "1");
    c
}

fn nats_run(server: &Server, ns: &str, case: &str, out: &Path) -> Command {
    let url = server.url();
    run_cmd(case, out, &["--nats", &url, "--nats-namespace", ns])
}

fn output(mut c: Command) -> Output {
    c.output().expect("smallgain runs")
}

/// The report without what differs between executors and runs (and the case file's path and
/// the robust classes' box timings).
fn strip(v: &Value) -> Value {
    let mut fields = RUN_FIELDS.to_vec();
    fields.extend(["case_file", "box_seconds"]);
    strip_fields(v, &fields)
}

/// The in-process report of `count` rooms (computed once per count).
fn reference(count: usize) -> &'static Value {
    static R200: OnceLock<Value> = OnceLock::new();
    static RF: OnceLock<Value> = OnceLock::new();
    let cell = if count == 200 { &R200 } else { &RF };
    cell.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tmp");
        let case = rooms(count);
        let out = dir.path().join("ref");
        let o = output(run_cmd(&case, &out, &["--in-process"]));
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        strip(&report(&out))
    })
}

/// Asserts exit 0, the in-process report and a passing `verify`; returns the report.
fn check_same(o: &Output, out: &Path, count: usize) -> Value {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    let r = report(out);
    assert!(
        strip(&r) == *reference(count),
        "report differs from the in-process one beyond timings"
    );
    let file = out.join("report.json");
    let v = smallgain(&["verify", &file.to_string_lossy()]);
    assert_eq!(v.status.code(), Some(0), "verify: {}", stdout(&v));
    r
}

fn wait_for(what: &str, limit: Duration, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn setup() -> Option<(tempfile::TempDir, Server)> {
    let dir = tempfile::tempdir().expect("tmp");
    let server = Server::start(dir.path())?;
    Some((dir, server))
}

#[test]
fn two_agents_solve_200_rooms_like_in_process() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let a = Agent::start(&server, "plain", d.join("a.log"), &[]);
    let b = Agent::start(&server, "plain", d.join("b.log"), &[]);
    let case = rooms(200);
    let out = d.join("out");
    let o = output(nats_run(&server, "plain", &case, &out));
    let r = check_same(&o, &out, 200);
    let workers = r["workers"].as_array().expect("workers");
    let done: u64 = workers
        .iter()
        .map(|w| w["jobs_done"].as_u64().unwrap())
        .sum();
    assert_eq!(done, 200, "{workers:?}");
    assert!(workers
        .iter()
        .all(|w| w["host"].is_string() && w["agent_workers"] == 1));
    assert_eq!(r["execution"]["rejected"].as_array().map(Vec::len), Some(0));
    let (la, lb) = (a.stop(), b.stop());
    assert!(la.contains("1 worker(s)") && la.contains("jobs/s"), "{la}");
    // Each agent starts its worker once for all its jobs (the pool stays up across jobs).
    for log in [&la, &lb] {
        assert_eq!(log.matches("worker 0 started").count(), 1, "{log}");
    }
    assert_eq!(
        la.matches("agent: solved job").count() + lb.matches("agent: solved job").count(),
        200
    );
}

#[test]
fn a_sigkilled_agent_loses_its_jobs_to_the_other() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let slow = [("SMALLGAIN_FAULT_DELAY_MS", "100")];
    let a = Agent::start(&server, "kill", d.join("a.log"), &slow);
    let _b = Agent::start(&server, "kill", d.join("b.log"), &slow);
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let mut run = nats_run(&server, "kill", &case, &out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run starts");
    wait_for("agent a's first results", Duration::from_secs(60), || {
        a.solved() >= 2
    });
    signal(a.child.id() as i32, libc::SIGKILL);
    let _ = run.try_wait();
    let o = run.wait_with_output().expect("run ends");
    check_same(&o, &out, FAULT_ROOMS);
}

#[test]
fn a_server_restart_mid_run_is_survived() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, mut server)) = setup() else {
        return;
    };
    let d = dir.path();
    let slow = [("SMALLGAIN_FAULT_DELAY_MS", "100")];
    let a = Agent::start(&server, "restart", d.join("a.log"), &slow);
    let b = Agent::start(&server, "restart", d.join("b.log"), &slow);
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let run = nats_run(&server, "restart", &case, &out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run starts");
    wait_for("the first results", Duration::from_secs(60), || {
        a.solved() + b.solved() >= 4
    });
    server.restart();
    let o = run.wait_with_output().expect("run ends");
    check_same(&o, &out, FAULT_ROOMS);
    a.stop();
    b.stop();
}

#[test]
fn a_forged_result_is_rejected_re_solved_and_reported() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let forge = [("SMALLGAIN_FAULT_FORGE_SUBSYSTEM", "3")];
    let a = Agent::start(&server, "forge", d.join("a.log"), &forge);
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let o = output(nats_run(&server, "forge", &case, &out));
    let r = check_same(&o, &out, FAULT_ROOMS);
    let rejected = r["execution"]["rejected"].as_array().expect("rejected");
    assert_eq!(rejected.len(), 1, "{rejected:?}");
    assert_eq!(rejected[0]["subsystem"], 3);
    assert!(stderr(&o).contains("rejected"), "{}", stderr(&o));
    assert!(a.stop().contains("SMALLGAIN_FAULT_FORGE_SUBSYSTEM=3"));
}

#[test]
fn a_killed_coordinator_is_resumed_without_solving_jobs_twice() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let slow = [("SMALLGAIN_FAULT_DELAY_MS", "100")];
    let a = Agent::start(&server, "resume", d.join("a.log"), &slow);
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let mut first = nats_run(&server, "resume", &case, &out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("run starts");
    wait_for("the first results", Duration::from_secs(60), || {
        a.solved() >= 5
    });
    first.kill().expect("coordinator killed");
    let _ = first.wait();
    // The agent drains and stops; the jobs it did not take stay queued in the stream.
    let before = a.stop().matches("agent: solved job").count();
    assert!(before < FAULT_ROOMS, "all solved before the kill: {before}");
    let b = Agent::start(&server, "resume", d.join("b.log"), &[]);
    let o = output(nats_run(&server, "resume", &case, &out));
    check_same(&o, &out, FAULT_ROOMS);
    let after = b.stop().matches("agent: solved job").count();
    assert_eq!(
        before + after,
        FAULT_ROOMS,
        "a job was solved twice (or never)"
    );
    let err = stderr(&o);
    assert!(
        err.contains(&format!("{before} result(s) already in the stream"))
            && err.contains(" 0 published, "),
        "{err}"
    );
}

/// Rewrites every entry of the `--cache nats` bucket that `edit` changes; returns how many.
fn kv_edit(url: &str, edit: impl Fn(&[u8]) -> Option<Vec<u8>>) -> usize {
    use futures_util::StreamExt;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let client = async_nats::connect(url).await.expect("connects");
        let js = async_nats::jetstream::new(client);
        let kv = js.get_key_value("smallgain-cache").await.expect("bucket");
        let mut keys = kv.keys().await.expect("keys");
        let mut edited = 0;
        while let Some(k) = keys.next().await {
            let k = k.expect("key");
            let v = kv.get(&k).await.expect("get").expect("value");
            if let Some(new) = edit(&v) {
                kv.put(&k, new.into()).await.expect("put");
                edited += 1;
            }
        }
        edited
    })
}

#[test]
fn the_nats_cache_answers_a_rerun_and_a_tampered_entry_is_re_solved() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let case = rooms(FAULT_ROOMS);
    let cached = |ns: &str, out: &Path| {
        let mut c = nats_run(&server, ns, &case, out);
        c.args(["--cache", "nats"]);
        output(c)
    };
    let a = Agent::start(&server, "cache1", d.join("a.log"), &[]);
    let first = d.join("first");
    let o = cached("cache1", &first);
    let honest = check_same(&o, &first, FAULT_ROOMS);
    assert_eq!(a.stop().matches("agent: solved job").count(), FAULT_ROOMS);
    // Another namespace and no agent at all: every result must come from the bucket.
    let second = d.join("second");
    let o = cached("cache2", &second);
    let r = check_same(&o, &second, FAULT_ROOMS);
    let err = stderr(&o);
    assert!(
        err.contains(&format!("0 sent to the executor, {FAULT_ROOMS} from cache")),
        "{err}"
    );
    assert_eq!(r["execution"]["from_cache"], FAULT_ROOMS as u64);
    assert_eq!(r["execution"]["solved"], 0);
    // Class 1's cached bound lowered to 1e-30 (the f64's bytes, allowing one ulp of JSON).
    let v = honest["classes"][1]["report"]["outcome"]["certificate"]["bound"]["value"]
        .as_f64()
        .expect("bound");
    let candidates: Vec<[u8; 8]> = [
        v,
        f64::from_bits(v.to_bits() + 1),
        f64::from_bits(v.to_bits() - 1),
    ]
    .into_iter()
    .map(f64::to_le_bytes)
    .collect();
    let edited = kv_edit(&server.url(), |entry| {
        candidates.iter().find_map(|b| {
            let at = entry.windows(8).position(|w| w == b)?;
            let mut e = entry.to_vec();
            e[at..at + 8].copy_from_slice(&1e-30f64.to_le_bytes());
            Some(e)
        })
    });
    assert_eq!(edited, 1, "one entry holds class 1's bound");
    let b = Agent::start(&server, "cache3", d.join("b.log"), &[]);
    let third = d.join("third");
    let o = cached("cache3", &third);
    let r = check_same(&o, &third, FAULT_ROOMS);
    let rejected = r["execution"]["rejected"].as_array().expect("rejected");
    assert_eq!(rejected.len(), 1, "{rejected:?}");
    assert_eq!(rejected[0]["source"], "cache", "{rejected:?}");
    assert_eq!(r["execution"]["from_cache"], FAULT_ROOMS as u64 - 1);
    assert_eq!(
        b.stop().matches("agent: solved job").count(),
        1,
        "only the tampered job is solved again"
    );
}

#[test]
fn a_job_that_always_fails_is_given_up_after_max_deliver_and_the_rest_completes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    const ROOMS: usize = 6;
    let crash = [("SMALLGAIN_FAULT_CRASH_SUBSYSTEM", "2")];
    let mut c = Command::new(env!("CARGO_BIN_EXE_smallgain"));
    c.args(["agent", "--nats", &server.url(), "--namespace", "crash"])
        .args(["--workers", "1", "--ack-wait", "2", "--max-deliver", "3"])
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .env(
            "SMALLGAIN_IPC_PREFIX",
            format!("sgn{}crash_", std::process::id()),
        )
        .envs(crash)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(d.join("a.log")).expect("log"));
    let a = Agent {
        child: c.spawn().expect("agent starts"),
        log: d.join("a.log"),
    };
    let case = rooms(ROOMS);
    let out = d.join("out");
    let o = output(nats_run(&server, "crash", &case, &out));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let r = report(&out);
    assert_eq!(r["execution"]["failed"], 1, "{}", stderr(&o));
    assert_eq!(r["execution"]["solved"], ROOMS as u64 - 1);
    for (k, class) in r["classes"].as_array().expect("classes").iter().enumerate() {
        let verified = class["report"]["outcome"]["status"] == "verified";
        assert_eq!(verified, k != 2, "class {k}: {class}");
    }
    let log = a.stop();
    // Three deliveries, each crashing a worker the pool replaces; the last one is reported.
    assert_eq!(log.matches("handing it back").count(), 2, "{log}");
    assert!(log.contains("failed on its last delivery (3)"), "{log}");
    assert!(log.contains("replaced"), "{log}");
}

#[test]
fn ctrl_c_leaves_a_partial_report_and_the_next_run_resumes() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((dir, server)) = setup() else { return };
    let d = dir.path();
    let slow = [("SMALLGAIN_FAULT_DELAY_MS", "100")];
    let a = Agent::start(&server, "sigint", d.join("a.log"), &slow);
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let first = nats_run(&server, "sigint", &case, &out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run starts");
    wait_for("the first results", Duration::from_secs(60), || {
        a.solved() >= 3
    });
    signal(first.id() as i32, libc::SIGINT);
    let o = first.wait_with_output().expect("run ends");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let r = report(&out);
    assert_eq!(r["status"], "partial");
    let e = &r["execution"];
    let n = |f: &str| e[f].as_u64().unwrap_or_else(|| panic!("{f}: {e}"));
    assert!(n("interrupted") > 0, "{e}");
    assert_eq!(
        n("solved"),
        n("jobs") - n("from_cache") - n("failed") - n("interrupted"),
        "{e}"
    );
    assert!(n("solved") >= 3, "{e}");
    let o = output(nats_run(&server, "sigint", &case, &out));
    check_same(&o, &out, FAULT_ROOMS);
    let log = a.stop();
    assert_eq!(
        log.matches("agent: solved job").count(),
        FAULT_ROOMS,
        "every job solved once over both runs:\n{log}"
    );
}

/// nats-server with `deploy/nats/nats-server.conf` itself (only its listen address, monitoring
/// port and store directory changed): users `coordinator` and `agent` with the shipped
/// permissions for namespace `prod`.
fn spawn_shipped_config(dir: &Path) -> Option<Server> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port");
    let store = dir.join("js");
    let shipped = std::fs::read_to_string(root().join("deploy/nats/nats-server.conf"))
        .expect("the shipped config");
    let mut conf = shipped.clone();
    for (from, to) in [
        ("listen: 0.0.0.0:4222", format!("listen: 127.0.0.1:{port}")),
        ("http: 127.0.0.1:8222", String::new()),
        (
            "store_dir: /var/lib/nats/jetstream",
            format!("store_dir: \"{}\"", store.display()),
        ),
    ] {
        assert!(
            conf.contains(from),
            "deploy/nats/nats-server.conf changed: {from}"
        );
        conf = conf.replace(from, &to);
    }
    let path = dir.join("nats-server.conf");
    std::fs::write(&path, conf).expect("config");
    let log = std::fs::File::create(dir.join("nats-server.log")).expect("log");
    let child = match Command::new("nats-server")
        .arg("-c")
        .arg(&path)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            eprintln!("SKIPPED: nats-server cannot be started ({e}); deploy/setup.sh installs it");
            return None;
        }
    };
    let mut server = Server { child, port, store };
    let t0 = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            server.child.try_wait().expect("wait").is_none(),
            "nats-server refused the shipped config:\n{}",
            std::fs::read_to_string(dir.join("nats-server.log")).unwrap_or_default()
        );
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "nats-server did not listen"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(server)
}

/// A client of the server as `user` (None: no credentials), or why the server refused it;
/// the server's asynchronous errors (permission violations) are collected in `events`.
async fn client_as(
    url: &str,
    user: Option<(&str, &str)>,
    events: &std::sync::Arc<Mutex<Vec<String>>>,
) -> Result<async_nats::Client, String> {
    let ev = events.clone();
    let mut o = async_nats::ConnectOptions::new()
        .connection_timeout(Duration::from_secs(2))
        .event_callback(move |e| {
            let ev = ev.clone();
            async move {
                ev.lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(e.to_string())
            }
        });
    if let Some((u, p)) = user {
        o = o.user_and_password(u.into(), p.into());
    }
    o.connect(url).await.map_err(|e| e.to_string())
}

/// Publishes `subject` as `client` (a request for the JetStream API) and asserts that the
/// server refused it with a permission violation naming the subject.
async fn assert_refused(
    client: &async_nats::Client,
    events: &std::sync::Arc<Mutex<Vec<String>>>,
    who: &str,
    subject: &str,
) {
    let answer = tokio::time::timeout(
        Duration::from_secs(2),
        client.request(subject.to_string(), "{}".into()),
    )
    .await;
    if let Ok(Ok(m)) = &answer {
        panic!(
            "{who} may publish {subject}: answered {}",
            String::from_utf8_lossy(&m.payload)
        );
    }
    let wanted = format!("permissions violation for publish to \"{subject}\"").to_lowercase();
    let seen = || {
        let e = events.lock().unwrap_or_else(|p| p.into_inner());
        e.iter().any(|x| x.to_lowercase().contains(&wanted))
    };
    let t0 = Instant::now();
    while !seen() {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "{who}: no permission violation for {subject}: {:?}",
            events.lock().unwrap_or_else(|p| p.into_inner())
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The shipped server configuration: a run and an agent with their own users (credentials
/// from the environment and a password file) work, `--cache nats` included; a client without
/// credentials or with a wrong password is refused; the coordinator's user cannot publish a
/// result, the agent's cannot publish a job or write the cache, and neither can purge, delete
/// or reconfigure a stream, read another role's data or touch another namespace — and nothing
/// of it reaches the streams the coordinator reads.
#[test]
fn the_shipped_server_config_lets_only_agents_publish_results_and_only_coordinators_jobs() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let Some(server) = spawn_shipped_config(d) else {
        return;
    };
    let url = server.url();
    let coordinator = ("coordinator", "CHANGE-ME-coordinator");
    let agent = ("agent", "CHANGE-ME-agent");
    let secret = d.join("agent.password");
    std::fs::write(&secret, format!("{}\n", agent.1)).expect("password file");
    let a = Agent::start(
        &server,
        "prod",
        d.join("a.log"),
        &[
            ("SMALLGAIN_NATS_USER", agent.0),
            ("SMALLGAIN_NATS_PASSWORD_FILE", &secret.to_string_lossy()),
        ],
    );
    let t0 = Instant::now();
    while !a.log().contains("worker(s), namespace prod") {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the agent did not connect with its user and password file:\n{}",
            a.log()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let case = rooms(FAULT_ROOMS);
    let out = d.join("out");
    let mut run = nats_run(&server, "prod", &case, &out);
    run.args(["--cache", "nats"])
        .env("SMALLGAIN_NATS_USER", coordinator.0)
        .env("SMALLGAIN_NATS_PASSWORD", coordinator.1);
    let o = output(run);
    check_same(&o, &out, FAULT_ROOMS);
    assert_eq!(a.stop().matches("agent: solved job").count(), FAULT_ROOMS);

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let events = std::sync::Arc::new(Mutex::new(Vec::new()));
        for (who, user) in [
            ("no credentials", None),
            ("a wrong password", Some(("agent", "x"))),
        ] {
            let e = client_as(&url, user, &events).await.err();
            let e = e.unwrap_or_else(|| panic!("a client with {who} was let in"));
            assert!(e.to_lowercase().contains("authorization"), "{who}: {e}");
        }
        let c = client_as(&url, Some(coordinator), &events)
            .await
            .expect("coordinator");
        let g = client_as(&url, Some(agent), &events).await.expect("agent");
        let js = async_nats::jetstream::new(c.clone());
        let state = |name: &'static str| {
            let js = js.clone();
            async move {
                let mut s = js.get_stream(name).await.expect("stream");
                let st = s.info().await.expect("info").state.clone();
                (st.messages, st.last_sequence)
            }
        };
        let before = (state("SG_prod_RESULTS").await, state("SG_prod_JOBS").await);
        assert_eq!(before.0 .0, FAULT_ROOMS as u64, "one result per job");
        let key = "0".repeat(64);
        let results = format!("sg.prod.results.{key}");
        assert_refused(&c, &events, "the coordinator", &results).await;
        for subject in [
            format!("sg.prod.jobs.{key}"),
            format!("sg.other.results.{key}"),
            format!("$KV.smallgain-cache.{key}"),
            "$JS.API.STREAM.PURGE.SG_prod_RESULTS".into(),
            "$JS.API.STREAM.DELETE.SG_prod_RESULTS".into(),
            "$JS.API.STREAM.UPDATE.SG_prod_JOBS".into(),
            "$JS.API.STREAM.MSG.DELETE.SG_prod_RESULTS".into(),
            "$JS.API.CONSUMER.CREATE.SG_prod_RESULTS".into(),
            "$JS.API.CONSUMER.DELETE.SG_prod_JOBS.agents".into(),
            "$JS.API.STREAM.CREATE.SG_other_JOBS".into(),
        ] {
            assert_refused(&g, &events, "an agent", &subject).await;
        }
        for subject in [
            "$JS.API.STREAM.PURGE.SG_prod_JOBS",
            "$JS.API.STREAM.DELETE.SG_prod_RESULTS",
            "$JS.API.STREAM.UPDATE.SG_prod_RESULTS",
            "$JS.API.CONSUMER.DELETE.SG_prod_JOBS.agents",
        ] {
            assert_refused(&c, &events, "the coordinator", subject).await;
        }
        let after = (state("SG_prod_RESULTS").await, state("SG_prod_JOBS").await);
        assert_eq!(before, after, "a refused publish reached a stream");
    });
    // The results the coordinator reads are still the agents' only: a rerun takes them all.
    let again = d.join("again");
    let mut run = nats_run(&server, "prod", &case, &again);
    run.env("SMALLGAIN_NATS_USER", coordinator.0)
        .env("SMALLGAIN_NATS_PASSWORD", coordinator.1);
    let o = output(run);
    check_same(&o, &again, FAULT_ROOMS);
    assert!(
        stderr(&o).contains(&format!("{FAULT_ROOMS} result(s) already in the stream")),
        "{}",
        stderr(&o)
    );
}
