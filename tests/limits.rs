//! Input limits and hostile input, end to end: every case that once crashed, aborted, ran for
//! minutes or echoed another file's content is refused by `check` (and `csbc`) with exit 2
//! and a located message (FILE:LINE:COL, the key, the limit, how to raise it), quickly.

use crate::common::*;
use std::time::{Duration, Instant};

/// `examples/NAME` with `replace` replaced by `with` (which must occur), written to a temp dir
/// as `bad.toml`; the example's neighbour files are copied along.
fn case(dir: &tempfile::TempDir, name: &str, replace: &str, with: &str) -> String {
    let text = std::fs::read_to_string(root().join("examples").join(name)).expect("example");
    assert!(text.contains(replace), "`{replace}` not in {name}");
    std::fs::copy(
        root().join("examples/room-A.txt"),
        dir.path().join("room-A.txt"),
    )
    .expect("A");
    write_case(dir, "bad.toml", &text.replacen(replace, with, 1))
}

/// Runs `smallgain ARGS CASE` with extra environment; (exit code, stderr, wall time).
fn run(args: &[&str], path: &str, env: &[(&str, &str)]) -> (i32, String, Duration) {
    let start = Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .arg(path)
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .envs(env.iter().copied())
        .output()
        .expect("runs");
    (o.status.code().unwrap_or(-1), stderr(&o), start.elapsed())
}

/// Exit 2 within a few seconds, with `bad.toml:LINE:COL: key `KEY`` and every `needles`.
fn refused(args: &[&str], path: &str, key: &str, needles: &[&str]) -> String {
    let (code, err, took) = run(args, path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(took < Duration::from_secs(5), "took {took:?}: {err}");
    let at = err
        .find("bad.toml:")
        .unwrap_or_else(|| panic!("no location: {err}"));
    let rest = &err[at + "bad.toml:".len()..];
    let mut parts = rest.splitn(3, ':');
    for what in ["line", "column"] {
        let n = parts.next().unwrap_or("");
        assert!(n.parse::<usize>().is_ok(), "no {what} in {err}");
    }
    assert!(err.contains(&format!("key `{key}`")), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in {err}");
    }
    err
}

#[test]
fn huge_networks_are_refused_up_front_and_the_limit_can_be_moved() {
    let dir = tempfile::tempdir().expect("tmp");
    // Used to panic with "capacity overflow" (monolithic) or exhaust memory.
    for (name, count) in [
        ("room-monolithic.toml", "9223372036854775807"),
        ("room-monolithic.toml", "1000000000"),
        ("room.toml", "1000000000"),
    ] {
        let p = case(&dir, name, "count = 1000\n", &format!("count = {count}\n"));
        refused(
            &["check"],
            &p,
            "network.count",
            &["SMALLGAIN_MAX_MEMORY", "limit of 4.0 GiB"],
        );
    }
    // The limit is the user's (the environment), not the case's: 1000 rooms need ~640 KiB.
    let p = root()
        .join("examples/room.toml")
        .to_string_lossy()
        .into_owned();
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "100K")]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("room.toml:12:9: key `network.count`"), "{err}");
    assert!(err.contains("limit of 100.0 KiB"), "{err}");
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "1M")]);
    assert_eq!(code, 0, "{err}");
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_MEMORY", "lots")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("SMALLGAIN_MAX_MEMORY: `lots` is not a size"),
        "{err}"
    );
}

#[test]
fn degrees_are_capped_by_the_size_of_the_sdp() {
    let dir = tempfile::tempdir().expect("tmp");
    // Passed `check`, then `csbc` ran for minutes.
    let p = case(
        &dir,
        "room.toml",
        "barrier_degree = 4",
        "barrier_degree = 1000",
    );
    for cmd in ["check", "csbc"] {
        refused(
            &[cmd],
            &p,
            "synthesis.barrier_degree",
            &[
                "the barrier of degree 1000",
                "Gram block of side 501",
                "SMALLGAIN_MAX_GRAM",
            ],
        );
    }
    // Aborted on a 5.7 GB allocation.
    let p = case(
        &dir,
        "room.toml",
        "margin = 1e-6",
        "margin = 1e-6\nmultiplier_degree = 40",
    );
    refused(
        &["csbc"],
        &p,
        "synthesis.multiplier_degree",
        &["degree 40", "limit of 200"],
    );
    // The limit is the user's: raised, the same case passes `check`.
    let (code, err, _) = run(&["check"], &p, &[("SMALLGAIN_MAX_GRAM", "5000")]);
    assert_eq!(code, 0, "{err}");
    // A high power in the dynamics: `check` took over 30 s.
    let p = case(
        &dir,
        "room.toml",
        "T = \"(1 - 2*eps - iota)*T + mu*u*(TH - T) + eps*(w1 + w2) + iota*TE + 0.1*s\"",
        "T = \"(T+u+w1+w2+s)^20\"",
    );
    refused(
        &["check"],
        &p,
        "subsystem.dynamics.T",
        &["degree 80", "Gram block"],
    );
}

/// `room.toml` with its state set a union of `n` boxes tiling [1, 50].
fn boxes(dir: &tempfile::TempDir, n: usize) -> String {
    let w = 49.0 / n as f64;
    let list: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "{{ T = [{}, {}] }}",
                1.0 + i as f64 * w,
                1.0 + (i + 1) as f64 * w
            )
        })
        .collect();
    case(
        dir,
        "room.toml",
        "state = { T = [1, 50] }",
        &format!("state = [{}]", list.join(", ")),
    )
}

#[test]
fn a_state_set_of_1000_boxes_is_checked_within_a_second_and_2001_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = boxes(&dir, 1000);
    let (code, err, took) = run(&["check"], &p, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(took <= Duration::from_secs(1), "check took {took:?}");
    let p = boxes(&dir, 2001);
    refused(
        &["check"],
        &p,
        "subsystem.sets.state",
        &["2001 boxes", "limit of 2000"],
    );
}

#[test]
fn no_message_echoes_the_content_of_a_file_the_case_names() {
    let dir = tempfile::tempdir().expect("tmp");
    let secret = dir.path().join("secret");
    std::fs::write(&secret, "root:$y$j9T$SECRETHASH:19000:0:99999:7:::\n").expect("write");
    let s = secret.to_string_lossy().into_owned();
    for target in [s.as_str(), "/proc/self/environ", "/etc/shadow"] {
        let p = case(
            &dir,
            "room-monolithic.toml",
            "entries = \"room-A.txt\"",
            &format!("matrix = \"{target}\""),
        );
        let (code, err, _) = run(
            &["check"],
            &p,
            &[("SMALLGAIN_TEST_SECRET", "TOPSECRETVALUE")],
        );
        assert_eq!(code, 2, "{err}");
        for leak in ["SECRETHASH", "TOPSECRETVALUE", "j9T", "root:", "PATH="] {
            assert!(!err.contains(leak), "{target}: `{leak}` echoed: {err}");
        }
        assert!(err.contains(":1:") || err.contains("cannot read"), "{err}");
    }
    // An automaton file: located in that file, its content not echoed beyond a short token.
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let text = format!("{}hoa = \"{s}\"{}", &spec[..i], &spec[j..]);
    let p = write_case(&dir, "bad.toml", &text);
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("SECRETHASH"), "{err}");
}

#[test]
fn reserved_names_are_refused_where_the_user_writes_them() {
    let dir = tempfile::tempdir().expect("tmp");
    // A DFA state named like the sink the completion adds: the report would list two `⊥`.
    let p = case(&dir, "room-spec.toml", "\"q2\"]", "\"⊥\"]");
    refused(
        &["check"],
        &p,
        "spec.dfa.states[2]",
        &["reserved for the rejecting sink"],
    );
    // A region named `else` (the label of states in no region), with or without a [spec].
    let p = case(&dir, "room.toml", "p2 = {", "else = {");
    refused(&["check"], &p, "regions.else", &["reserved"]);
    // An HOA state named `⊥`.
    let hoa = std::fs::read_to_string(root().join("examples/spec/room.hoa")).expect("hoa");
    let named = hoa.replacen("State: 2", "State: 2 \"⊥\"", 1);
    assert_ne!(named, hoa);
    std::fs::write(dir.path().join("named.hoa"), named).expect("hoa");
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}hoa = \"named.hoa\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("named.hoa:"), "{err}");
    assert!(err.contains("reserved for the rejecting sink"), "{err}");
}

#[test]
fn errors_found_while_building_the_problem_are_located_too() {
    let dir = tempfile::tempdir().expect("tmp");
    // The initial region outside the state set: found by the problem, not the parser.
    let p = case(
        &dir,
        "room.toml",
        "p0 = { box = { T = [19.5, 20] }",
        "p0 = { box = { T = [60, 70] }",
    );
    for args in [
        &["check"][..],
        &["csbc"],
        &["run", "--in-process", "--out", "/nonexistent"],
    ] {
        refused(args, &p, "safety.initial", &["does not meet the state set"]);
    }
    // A sin in the dynamics with an SOS method, set on the command line.
    let p = root()
        .join("examples/kuramoto-sin.toml")
        .to_string_lossy()
        .into_owned();
    let (code, err, _) = run(&["csbc", "--method", "search"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("kuramoto-sin.toml:34:9: key `subsystem.dynamics.theta`"),
        "{err}"
    );
}

#[test]
fn oversized_formulas_and_automata_are_located_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let spec = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = spec.find("dfa = {").expect("inline dfa");
    let j = spec[i..].find("] }").expect("end") + i + 3;
    let deep = format!("{}p0", "!".repeat(100_000));
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}ltlf = \"{deep}\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml:"), "{err}");
    assert!(err.contains("more than 1000 tokens"), "{err}");
    let hoa = "HOA: v1\nStates: 99999999999\nStart: 0\nAP: 1 \"p0\"\nAcceptance: 0 t\n--BODY--\n--END--\n";
    std::fs::write(dir.path().join("big.hoa"), hoa).expect("hoa");
    let p = write_case(
        &dir,
        "bad.toml",
        &format!("{}hoa = \"big.hoa\"{}", &spec[..i], &spec[j..]),
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("big.hoa:2:9"), "{err}");
    assert!(err.contains("above the limit of 100000"), "{err}");
}

/// What one `smallgain` process used: exit code, stderr, wall time and its own peak resident
/// memory (`wait4` on that child alone, so tests running beside it do not count).
struct Measured {
    code: i32,
    stdout: String,
    stderr: String,
    took: Duration,
    /// User plus system CPU time of that child.
    cpu: Duration,
    max_rss_bytes: u64,
}

/// Runs `smallgain ARGS` in `dir` and measures it.
#[allow(clippy::zombie_processes)] // the child is reaped by `wait4` below (for its rusage)
fn measured(args: &[&str], dir: &std::path::Path) -> Measured {
    use std::io::Read;
    let start = Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .current_dir(dir)
        .env("OPENBLAS_NUM_THREADS", "1")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let mut out = child.stdout.take().expect("stdout");
    let mut err = child.stderr.take().expect("stderr");
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let mut status: libc::c_int = 0;
    // SAFETY: an all-zero `rusage` is a valid value of the plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, whose pid we hold; `status` and `usage` are valid for
    // writes. `child` is not waited for again.
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as libc::pid_t, "wait4");
    let took = start.elapsed();
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -libc::WTERMSIG(status)
    };
    Measured {
        code,
        stdout: t_out.join().expect("stdout"),
        stderr: t_err.join().expect("stderr"),
        took,
        cpu: Duration::from_micros(
            (usage.ru_utime.tv_sec as u64 + usage.ru_stime.tv_sec as u64) * 1_000_000
                + usage.ru_utime.tv_usec as u64
                + usage.ru_stime.tv_usec as u64,
        ),
        // ru_maxrss is in KiB on Linux.
        max_rss_bytes: usage.ru_maxrss as u64 * 1024,
    }
}

/// `check` on the case at `path` (in `dir`) answers `want` within 5 s of CPU and 1 GiB of peak
/// resident memory; the measurement.
fn check_within_bounds(dir: &std::path::Path, path: &str, want: i32, what: &str) -> Measured {
    let m = measured(&["check", path], dir);
    assert_eq!(
        m.code, want,
        "{what}: exit {}\n{}\n{}",
        m.code, m.stdout, m.stderr
    );
    // CPU time, not wall time: the bound is on the work, and a loaded CI machine stretches
    // the wall clock (a generous wall-clock cap still catches a process that sleeps or hangs).
    assert!(
        m.cpu <= Duration::from_secs(5),
        "{what}: check used {:?} of CPU",
        m.cpu
    );
    assert!(
        m.took <= Duration::from_secs(60),
        "{what}: check took {:?}",
        m.took
    );
    assert!(
        m.max_rss_bytes <= 1 << 30,
        "{what}: check used {} MiB",
        m.max_rss_bytes >> 20
    );
    m
}

/// `examples/room-spec.toml` with its inline DFA replaced by `spec` (a `[spec]` source line)
/// and its horizon by `horizon`, written as `bad.toml` in `dir`; `count` rooms.
fn spec_case(dir: &tempfile::TempDir, spec: &str, horizon: u32, count: usize) -> String {
    let text = std::fs::read_to_string(root().join("examples/room-spec.toml")).expect("spec");
    let i = text.find("dfa = {").expect("inline dfa");
    let j = text[i..].find("] }").expect("end") + i + 3;
    let mut t = format!("{}{spec}{}", &text[..i], &text[j..]);
    let h = t.find("horizon = ").expect("horizon");
    let e = t[h..].find('\n').expect("eol") + h;
    t.replace_range(h..e, &format!("horizon = {horizon}"));
    let t = t.replacen("count = 1000\n", &format!("count = {count}\n"), 1);
    write_case(dir, "bad.toml", &t)
}

/// An inline DFA over the room's labels (`p0`, `p1`, `p2`, `else`) of `n` states in a chain:
/// `q_k` goes to `q_{k+1}` on `p0` and stays on the other letters; the last state accepts.
fn chain_dfa(n: usize) -> String {
    let states: Vec<String> = (0..n).map(|k| format!("\"q{k}\"")).collect();
    let mut tr: Vec<String> = Vec::new();
    for k in 0..n {
        let next = (k + 1).min(n - 1);
        tr.push(format!("[\"q{k}\", \"p0\", \"q{next}\"]"));
        tr.push(format!("[\"q{k}\", [\"p1\", \"p2\", \"else\"], \"q{k}\"]"));
    }
    format!(
        "dfa = {{ states = [{}], initial = \"q0\", accepting = [\"q{}\"], transitions = [{}] }}",
        states.join(", "),
        n - 1,
        tr.join(", ")
    )
}

/// The same chain in HOA (`p0` is AP 0, `p1` AP 1, `p2` AP 2).
fn chain_hoa(n: usize) -> String {
    let mut s = format!(
        "HOA: v1\nStates: {n}\nStart: 0\nAP: 3 \"p0\" \"p1\" \"p2\"\nacc-name: Buchi\n\
         Acceptance: 1 Inf(0)\n--BODY--\n"
    );
    for k in 0..n {
        let next = (k + 1).min(n - 1);
        let mark = if k == n - 1 { " {0}" } else { "" };
        s.push_str(&format!("State: {k}{mark}\n[0] {next}\n[!0] {k}\n"));
    }
    s.push_str("--END--\n");
    s
}

#[test]
fn check_answers_within_5_s_and_1_gib_on_the_largest_input_of_every_limit() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let max_states = smallgain_spec::dfa::MAX_STATES;
    // An inline DFA and an HOA file of the most states (was > 20 s: quadratic lookups).
    let p = spec_case(&dir, &chain_dfa(max_states - 1), 10, 1000);
    check_within_bounds(d, &p, 0, "inline DFA of 100 000 states");
    std::fs::write(d.join("chain.hoa"), chain_hoa(max_states)).expect("hoa");
    let p = spec_case(&dir, "hoa = \"chain.hoa\"", 10, 1000);
    check_within_bounds(d, &p, 0, "HOA of 100 000 states");
    // The longest horizon with a cycle between two states (overflowed the stack at
    // M ≥ 80 000).
    let cycle = "dfa = { states = [\"q0\", \"q1\", \"q2\"], initial = \"q0\", accepting = [\"q0\", \"q1\"], \
        transitions = [[\"q0\", \"p0\", \"q1\"], [\"q1\", \"p0\", \"q0\"], [\"q0\", [\"p1\", \"else\"], \"q0\"], \
        [\"q1\", [\"p1\", \"else\"], \"q1\"], [\"q0\", \"p2\", \"q2\"], [\"q1\", \"p2\", \"q2\"]] }";
    let p = spec_case(&dir, cycle, smallgain_model::limits::MAX_HORIZON, 1000);
    check_within_bounds(d, &p, 0, "a cycle at M = 100 000");
    // The longest LTLf formula: 1000 tokens.
    let f = format!("{}p0", "X ".repeat(998));
    let p = spec_case(&dir, &format!("ltlf = \"{f}\""), 10, 1000);
    check_within_bounds(d, &p, 0, "an LTLf formula of 1000 tokens");
    // Formulas whose automaton explodes: refused within the same bounds (was several GB and
    // SIGABRT).
    for f in [
        format!("F(p1 & {}p2)", "X ".repeat(40)),
        format!(
            "G(p0 -> {}p2) & F(p1 & {}p2)",
            "X ".repeat(20),
            "X ".repeat(30)
        ),
    ] {
        let p = spec_case(&dir, &format!("ltlf = \"{f}\""), 10, 1000);
        let m = check_within_bounds(d, &p, 2, &f);
        assert!(m.stderr.contains("bad.toml:"), "{}", m.stderr);
        assert!(m.stderr.contains("key `spec.ltlf`"), "{}", m.stderr);
    }
    // 2 000 region boxes in 5 dimensions (was > 20 s).
    let text = five_d_case(2000);
    let p = write_case(&dir, "bad.toml", &text);
    check_within_bounds(d, &p, 0, "2 000 region boxes in 5-D");
    // The longest safety horizon.
    let p = case(&dir, "room.toml", "horizon = 10", "horizon = 100000");
    check_within_bounds(d, &p, 0, "safety horizon 100 000");
}

/// A 5-state decoupled subsystem whose `n` region boxes (in 4 regions) are scattered cubes.
fn five_d_case(n: usize) -> String {
    let v = ["a", "b", "c", "d", "e"];
    let cube = |k: usize| {
        let parts: Vec<String> = v
            .iter()
            .enumerate()
            .map(|(j, x)| {
                let lo = ((k * (7 + 3 * j) + j * 13) % 97) as f64 / 10.0;
                format!("{x} = [{lo}, {}]", lo + 0.35)
            })
            .collect();
        format!("{{ {} }}", parts.join(", "))
    };
    let mut regions = String::new();
    for r in 0..4 {
        let boxes: Vec<String> = (0..n).filter(|k| k % 4 == r).map(cube).collect();
        regions.push_str(&format!("r{r} = {{ boxes = [{}] }}\n", boxes.join(", ")));
    }
    format!(
        "name = \"five\"\n[network]\ncount = 1\n[subsystem]\nstates = {:?}\n\
         [subsystem.dynamics]\n{}\n[subsystem.sets]\nstate = {{ {} }}\n[regions]\n{regions}\
         [safety]\ninitial = \"r0\"\nunsafe = [\"r1\"]\nhorizon = 5\n",
        v,
        v.iter()
            .map(|x| format!("{x} = \"0.5*{x}\""))
            .collect::<Vec<_>>()
            .join("\n"),
        v.iter()
            .map(|x| format!("{x} = [0, 10]"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

#[test]
fn numbers_outside_the_supported_range_are_located_errors_in_every_field() {
    // `run` panicked in nalgebra's SVD on a state set of ±1e308; `simulate` on an uncertain
    // parameter of ±1e308. Every numeric field is held to |value| ≤ 1e12.
    let dir = tempfile::tempdir().expect("tmp");
    let room = [
        (
            "state = { T = [1, 50] }",
            "state = { T = [-1e308, 1e308] }",
            "subsystem.sets.state.T[0]",
        ),
        (
            "input = { u = [0, 1] }",
            "input = { u = [0, 2e12] }",
            "subsystem.sets.input.u[1]",
        ),
        (
            "mu = 0.145, TH = 45.0",
            "mu = 1e300, TH = 45.0",
            "subsystem.parameters.mu",
        ),
        (
            "s = \"normal\"",
            "s = { normal = [0, 1e13] }",
            "subsystem.noise.s.normal[1]",
        ),
        (
            "s = \"normal\"",
            "s = { uniform = [-1e308, 1e308] }",
            "subsystem.noise.s.uniform[0]",
        ),
        (
            "s = \"normal\"",
            "s = { laplace = [-5e12, 1] }",
            "subsystem.noise.s.laplace[0]",
        ),
        (
            "s = \"normal\"",
            "s = { moments = [0, 1e25, 0, 1e300] }",
            "subsystem.noise.s.moments[1]",
        ),
        (
            "p1 = { box = { T = [1, 17] }",
            "p1 = { box = { T = [-1e200, 17] }",
            "regions.p1.box.T[0]",
        ),
        ("margin = 1e-6", "margin = 1e100", "synthesis.margin"),
        (
            "internal_inputs = [\"w1\", \"w2\"]\n",
            "internal_inputs = [\"w1\", \"w2\"]\nuncertain = { d = [-1e308, 1e308] }\n",
            "subsystem.uncertain.d[0]",
        ),
    ];
    for (replace, with, key) in room {
        let p = case(&dir, "room.toml", replace, with);
        refused(&["check"], &p, key, &["magnitude at most 1e"]);
    }
    // A mean 1/rate outside the range.
    let p = case(
        &dir,
        "room.toml",
        "s = \"normal\"",
        "s = { exponential = 1e-300 }",
    );
    refused(
        &["check"],
        &p,
        "subsystem.noise.s.exponential",
        &["rate >= 1e-12"],
    );
    // Heterogeneous draws: a list entry, and a scale that takes a parameter out of range.
    let het = [
        (
            "eps = { scale_uniform = [0.9, 1.1] }",
            "eps = { list = [0.005, 1e15] }",
            "heterogeneity.eps.list[1]",
        ),
        (
            "eps = { scale_uniform = [0.9, 1.1] }",
            "TH = { scale_uniform = [0.9, 1e11] }",
            "heterogeneity.TH.scale_uniform",
        ),
    ];
    for (replace, with, key) in het {
        let p = case(&dir, "room-heterogeneous.toml", replace, with);
        refused(&["check"], &p, key, &["1e12"]);
    }
    // An inline coupling weight, and one in a coupling file (located in that file).
    let p = case(
        &dir,
        "room-monolithic.toml",
        "entries = \"room-A.txt\"",
        "entries = [[0, 1, 1e300]]",
    );
    refused(
        &["check"],
        &p,
        "network.coupling.entries[0][2]",
        &["magnitude at most 1e12"],
    );
    std::fs::write(dir.path().join("big-A.txt"), "0 1 0.5\n1 0 -3e12\n").expect("A");
    let p = case(
        &dir,
        "room-monolithic.toml",
        "entries = \"room-A.txt\"",
        "entries = \"big-A.txt\"",
    );
    let (code, err, _) = run(&["check"], &p, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("big-A.txt:2:5"), "{err}");
    assert!(err.contains("magnitude above 1e12"), "{err}");
    // At the edge of the range: no panic, an answer (a certificate or none).
    let p = case(
        &dir,
        "room.toml",
        "state = { T = [1, 50] }",
        "state = { T = [-1e12, 1e12] }",
    );
    let p = std::fs::read_to_string(&p)
        .expect("case")
        .replacen("count = 1000\n", "count = 3\n", 1);
    let p = write_case(&dir, "edge.toml", &p);
    let out = dir.path().join("out");
    let (code, err, _) = run(
        &["run", "--in-process", "--out", &out.to_string_lossy()],
        &p,
        &[],
    );
    assert!(code == 0 || code == 3, "exit {code}: {err}");
}

#[test]
fn horizons_above_the_limit_are_refused_before_anything_spins() {
    // 2^32 − 1 passed `check`, then `run` spun over every horizon.
    let dir = tempfile::tempdir().expect("tmp");
    let p = case(&dir, "room.toml", "horizon = 10", "horizon = 4294967295");
    for cmd in ["check", "csbc"] {
        refused(
            &[cmd],
            &p,
            "safety.horizon",
            &["at most 100000", "4294967295"],
        );
    }
    let p = spec_case(&dir, &chain_dfa(100), 100_001, 10);
    refused(&["check"], &p, "spec.horizon", &["at most 100000"]);
    // Within the horizon limit, a decomposition too large for the machine is refused with
    // its estimate: 30 000 states at M = 100 000.
    let p = spec_case(&dir, &chain_dfa(30_000), 100_000, 10);
    refused(
        &["check"],
        &p,
        "spec.horizon",
        &["needs an estimated", "above the limit of"],
    );
}
