//! A closed standard output (`smallgain verify R | head -2`): every command that writes to
//! stdout, run as the real binary with its stdout a pipe whose read end is closed before the
//! first line, ends quietly with exit 141 (`Outcome::STDOUT_CLOSED`, README "Exit codes") —
//! no panic message, no exit 101 — and leaves no shared-memory files behind. A stdout that
//! fails otherwise (`/dev/full`) is exit 1 with one `error:` line.

use crate::common::*;
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

/// `smallgain ARGS` with stdout a pipe nobody reads (closed before the child writes).
fn with_closed_stdout(args: &[&str], prefix: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(args)
        .current_dir(root())
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("SMALLGAIN_IPC_PREFIX", prefix)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the smallgain binary starts");
    drop(child.stdout.take());
    child.wait_with_output().expect("smallgain ends")
}

fn assert_quiet_141(what: &str, o: &Output) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(141), "{what}: {}\n{err}", o.status);
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe") && !err.contains("error:"),
        "{what}: stderr should say nothing of the closed pipe:\n{err}"
    );
}

/// A two-room case and the report of its run (on two real workers), made once.
fn fixture() -> &'static (tempfile::TempDir, String, String) {
    static F: OnceLock<(tempfile::TempDir, String, String)> = OnceLock::new();
    F.get_or_init(|| {
        let d = tempfile::tempdir().expect("tmp");
        let case = rooms(&d, 2);
        let out = d.path().join("out").to_string_lossy().into_owned();
        let args = fixed_run_args(&case, &out, &["--workers", "2", "--no-diagnose"]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = smallgain(&args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let report = format!("{out}/report.json");
        (d, case, report)
    })
}

#[test]
fn every_command_ends_quietly_with_141_when_stdout_is_closed() {
    let (d, case, report) = fixture();
    let out2 = d.path().join("out2").to_string_lossy().into_owned();
    let run = fixed_run_args(case, &out2, &["--workers", "2", "--no-diagnose"]);
    let exported = d.path().join("cert.json").to_string_lossy().into_owned();
    let commands: Vec<(&str, Vec<&str>)> = vec![
        ("run", run.iter().map(String::as_str).collect()),
        ("check", vec!["check", case]),
        (
            "csbc",
            vec!["csbc", case, "--method", "fixed", "--forms", "sos"],
        ),
        (
            "csbc --json",
            vec!["csbc", case, "--forms", "sos", "--json"],
        ),
        ("verify", vec!["verify", report]),
        ("simulate", vec!["simulate", report, "--runs", "200"]),
        (
            "export",
            vec!["export", report, "--to", "json", "-o", &exported],
        ),
        (
            "bench workers",
            vec![
                "bench",
                "workers",
                case,
                "--method",
                "fixed",
                "--max-workers",
                "1",
            ],
        ),
        ("--help", vec!["--help"]),
        ("verify --help", vec!["verify", "--help"]),
    ];
    for (k, (what, args)) in commands.iter().enumerate() {
        let prefix = ipc_prefix(&format!("pipe{k}"));
        let o = with_closed_stdout(args, &prefix);
        if what.ends_with("--help") {
            // clap prints help itself and ignores the write error: it must not panic.
            assert!(!stderr(&o).contains("panicked"), "{what}: {}", stderr(&o));
            continue;
        }
        assert_quiet_141(what, &o);
        assert_no_ipc_leftovers(&prefix);
    }
}

/// Another failure of stdout is not a closed reader: one located line, exit 1, no panic.
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let (_, case, _) = fixture();
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let o = Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(["check", case])
        .current_dir(root())
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .expect("smallgain runs");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("error: cannot write to standard output: No space left on device"),
        "{err}"
    );
}
