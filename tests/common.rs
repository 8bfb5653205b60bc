//! Helpers for end-to-end tests: run the real `smallgain` binary.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("coordinator/ has a parent")
        .to_path_buf()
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
