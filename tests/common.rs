//! Helpers for end-to-end tests: run the real `smallgain` binary.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

#[path = "../worker/barrier/tests/common/digits.rs"]
mod digits;
#[allow(unused_imports)] // used by some of the test targets that include this module
pub use digits::bump_last_digit;

/// The repository root.
pub fn root() -> PathBuf {
    // The test target belongs to the binary's package, coordinator/cli.
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the repository root")
}

/// Runs `smallgain ARGS` from the repository root.
pub fn smallgain(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .expect("the smallgain binary runs")
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `smallgain csbc ... --json` and parses the reports.
pub fn csbc_json(args: &[&str]) -> (i32, serde_json::Value) {
    let mut a = vec!["csbc"];
    a.extend_from_slice(args);
    a.push("--json");
    let o = smallgain(&a);
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("JSON ({e}): {}\n{}", stdout(&o), stderr(&o)));
    (o.status.code().unwrap_or(-1), v)
}

/// Writes a case file to a temporary directory and returns its path (kept alive by the dir).
pub fn write_case(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, text).expect("write case");
    p.to_string_lossy().into_owned()
}

/// Runs `smallgain ARGS` from `dir` (paths in ARGS must then be absolute).
pub fn smallgain_in(dir: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .current_dir(dir)
        .env("OPENBLAS_NUM_THREADS", "1")
        .output()
        .expect("the smallgain binary runs")
}

/// The heterogeneous room example with `count` rooms instead of 100 (one class per room).
pub fn rooms_text(count: usize) -> String {
    let text =
        std::fs::read_to_string(root().join("examples/room-heterogeneous.toml")).expect("example");
    assert!(text.contains("count = 100\n"), "fixture changed");
    text.replace("count = 100\n", &format!("count = {count}\n"))
}

/// [`rooms_text`] written to `dir` as `rooms-COUNT.toml`; its path.
pub fn rooms(dir: &tempfile::TempDir, count: usize) -> String {
    write_case(dir, &format!("rooms-{count}.toml"), &rooms_text(count))
}

/// `OUT/report.json`, parsed.
pub fn report(out: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("report.json")).expect("report.json written");
    serde_json::from_str(&text).expect("report.json is JSON")
}

/// The report fields that legitimately differ between executors and runs: timings, the
/// execution summary and the per-worker section.
pub const RUN_FIELDS: &[&str] = &[
    "seconds",
    "synthesis_seconds",
    "verification_seconds",
    "execution",
    "workers",
];

/// `v` without the object fields named in `fields`, at any depth.
pub fn strip_fields(v: &serde_json::Value, fields: &[&str]) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| !fields.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), strip_fields(v, fields)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(|x| strip_fields(x, fields)).collect()),
        other => other.clone(),
    }
}

/// The report without [`RUN_FIELDS`].
pub fn strip(v: &serde_json::Value) -> serde_json::Value {
    strip_fields(v, RUN_FIELDS)
}

/// Sends `sig` to process `pid` (a process the test started, or read from its output).
pub fn signal(pid: i32, sig: libc::c_int) {
    // SAFETY: kill(2) has no memory preconditions.
    let rc = unsafe { libc::kill(pid, sig) };
    assert_eq!(rc, 0, "kill({pid}, {sig})");
}

/// A unique iceoryx2 file prefix (`SMALLGAIN_IPC_PREFIX`) for one test of this process, so
/// that the test can check that none of its files is left behind.
pub fn ipc_prefix(test: &str) -> String {
    format!("sgt{}{}_", std::process::id(), test)
}

/// The arguments of `smallgain run CASE --method fixed --classes exact --budget 1e-6 EXTRA
/// --out OUT`: one pass (no later pass starts after the budget), so every job is sent once and
/// runs of different executors do the same work whatever the machine's load (the effort tests
/// show the later passes).
pub fn fixed_run_args(case: &str, out: &str, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "run",
        case,
        "--method",
        "fixed",
        "--classes",
        "exact",
        "--budget",
        "0.000001",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a.extend(["--out".to_string(), out.to_string()]);
    a
}

/// Every entry under `dir` (depth first, directories after their contents, links not
/// followed), with its metadata.
pub fn entries_under(dir: &std::path::Path) -> Vec<(PathBuf, std::fs::Metadata)> {
    let mut out = Vec::new();
    let mut walk = vec![dir.to_path_buf()];
    while let Some(d) = walk.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let Ok(m) = std::fs::symlink_metadata(e.path()) else {
                continue;
            };
            if m.is_dir() {
                walk.push(e.path());
            }
            out.push((e.path(), m));
        }
    }
    out
}

/// The files and directories of the iceoryx2 prefix `prefix` left in /dev/shm or under
/// /tmp/iceoryx2 (a run removes every one of them at its end).
pub fn ipc_leftovers(prefix: &str) -> Vec<String> {
    ["/dev/shm", "/tmp/iceoryx2"]
        .iter()
        .flat_map(|d| entries_under(std::path::Path::new(d)))
        .filter(|(p, _)| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
        })
        .map(|(p, _)| p.display().to_string())
        .collect()
}

/// Asserts that no file of the iceoryx2 prefix `prefix` is left ([`ipc_leftovers`]).
pub fn assert_no_ipc_leftovers(prefix: &str) {
    let left = ipc_leftovers(prefix);
    assert!(left.is_empty(), "left behind: {left:?}");
}
