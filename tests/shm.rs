//! Shared-memory isolation and the output directory, end to end with the real binary:
//!
//! - two users (root and `nobody`) run `smallgain run` at the same time on one host; both
//!   succeed, no file of theirs under /dev/shm or their iceoryx2 roots is world-writable while
//!   they run, and nothing of theirs is left afterwards (skipped with a note unless root);
//! - a worker killed right after it was spawned leaves nothing behind once the run ends;
//! - an unwritable output directory fails with exit 2 before any solving.

use crate::common::*;
use std::io::{BufRead, BufReader};
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A copy of the heterogeneous room example with `count` rooms (one class per room).
fn rooms_in(dir: &Path, count: usize) -> PathBuf {
    let f = dir.join(format!("rooms-{count}.toml"));
    std::fs::write(&f, rooms_text(count)).expect("case");
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).expect("chmod");
    f
}

fn uid_of(user: &str) -> Option<u32> {
    let o = Command::new("id").args(["-u", user]).output().ok()?;
    String::from_utf8_lossy(&o.stdout).trim().parse().ok()
}

/// Whether this test may run commands as `nobody` (root, and `runuser` works).
fn can_run_as_nobody() -> Option<u32> {
    // SAFETY: geteuid(2) has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return None;
    }
    let ok = Command::new("runuser")
        .args(["-u", "nobody", "--", "true"])
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        uid_of("nobody")
    } else {
        None
    }
}

/// A directory in /tmp that `nobody` can traverse, holding a 0755 copy of the binary.
fn shared_dir() -> (tempfile::TempDir, PathBuf) {
    let d = tempfile::Builder::new()
        .prefix("sgshm")
        .tempdir_in("/tmp")
        .expect("tmp");
    std::fs::set_permissions(d.path(), std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let bin = d.path().join("smallgain");
    std::fs::copy(env!("CARGO_BIN_EXE_smallgain"), &bin).expect("copy the binary");
    std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    (d, bin)
}

/// `smallgain ARGS` as `user` (None: this user), with the iceoryx2 prefix `prefix` and the
/// per-user directory under /dev/shm (no XDG_RUNTIME_DIR, no TMPDIR).
fn command(bin: &Path, user: Option<&str>, prefix: &str, args: &[&str]) -> Command {
    let mut c = match user {
        Some(u) => {
            let mut c = Command::new("runuser");
            c.args(["-u", u, "--"]).arg(bin);
            c
        }
        None => Command::new(bin),
    };
    c.args(args)
        .current_dir("/")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("TMPDIR")
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("SMALLGAIN_IPC_PREFIX", prefix);
    c
}

fn chown(path: &Path, uid: u32) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).expect("path");
    // SAFETY: chown(2) on a NUL-terminated path we own.
    assert_eq!(
        unsafe { libc::chown(c.as_ptr(), uid, u32::MAX) },
        0,
        "chown"
    );
}

/// What one look at the shared-memory files found.
#[derive(Default)]
struct Seen {
    /// World-writable files of the runs (path and mode).
    world_writable: Vec<String>,
    /// Owners of /dev/shm files of the prefix seen.
    owners: std::collections::BTreeSet<u32>,
    /// Run tags (lock files of the prefix) seen in the per-user directories.
    tags: std::collections::BTreeSet<(PathBuf, String)>,
}

/// Looks at /dev/shm (files of `prefix`) and everything under the per-user directories
/// `bases`.
fn look(prefix: &str, bases: &[PathBuf], seen: &mut Seen) {
    let shm = entries_under(Path::new("/dev/shm"));
    for (p, m) in &shm {
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with(prefix) {
            seen.owners.insert(m.uid());
            if m.mode() & 0o002 != 0 {
                seen.world_writable
                    .push(format!("{} {:o}", p.display(), m.mode() & 0o7777));
            }
        }
    }
    for base in bases {
        let all = entries_under(base);
        for (p, m) in &all {
            if m.mode() & 0o002 != 0 && !m.file_type().is_symlink() {
                seen.world_writable
                    .push(format!("{} {:o}", p.display(), m.mode() & 0o7777));
            }
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            if let Some(tag) = name.strip_suffix(".lock") {
                let text = std::fs::read_to_string(p).unwrap_or_default();
                if text.starts_with(prefix) {
                    seen.tags.insert((base.clone(), tag.to_string()));
                }
            }
        }
    }
}

/// What of the runs of `prefix` is left: /dev/shm files of the prefix, anything of the prefix
/// under /tmp/iceoryx2 ([`ipc_leftovers`]), and their tags' directories and locks.
fn leftovers(prefix: &str, tags: &std::collections::BTreeSet<(PathBuf, String)>) -> Vec<String> {
    let mut left = ipc_leftovers(prefix);
    for (base, tag) in tags {
        for p in [base.join(tag), base.join(format!("{tag}.lock"))] {
            if p.exists() {
                left.push(p.display().to_string());
            }
        }
    }
    left
}

#[test]
fn two_users_run_at_once_with_private_shared_memory_and_leave_nothing() {
    let Some(nobody) = can_run_as_nobody() else {
        eprintln!("note: skipped: needs root and `runuser -u nobody` to run as a second user");
        return;
    };
    let (d, bin) = shared_dir();
    let case = rooms_in(d.path(), 12);
    let out_root = d.path().join("out-root");
    let out_nobody = d.path().join("out-nobody");
    std::fs::create_dir(&out_nobody).expect("mkdir");
    chown(&out_nobody, nobody);
    let prefix = ipc_prefix("shm");
    let bases = vec![
        PathBuf::from("/dev/shm/smallgain-0"),
        PathBuf::from(format!("/dev/shm/smallgain-{nobody}")),
    ];
    let case = case.display().to_string();
    let args = |out: &Path| fixed_run_args(&case, &out.display().to_string(), &["--workers", "2"]);
    let spawn = |user: Option<&str>, out: &Path| {
        let a = args(out);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        command(&bin, user, &prefix, &a)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("smallgain starts")
    };
    let mut as_root = spawn(None, &out_root);
    let mut as_nobody = spawn(Some("nobody"), &out_nobody);
    let mut seen = Seen::default();
    let deadline = Instant::now() + Duration::from_secs(300);
    let (mut r, mut n) = (None, None);
    while (r.is_none() || n.is_none()) && Instant::now() < deadline {
        look(&prefix, &bases, &mut seen);
        r = r.or_else(|| as_root.try_wait().expect("wait"));
        n = n.or_else(|| as_nobody.try_wait().expect("wait"));
        std::thread::sleep(Duration::from_millis(20));
    }
    let outputs = [as_root, as_nobody].map(|c| c.wait_with_output().expect("output"));
    for (who, o) in ["root", "nobody"].iter().zip(&outputs) {
        assert_eq!(
            o.status.code(),
            Some(0),
            "{who}: {}\n{}",
            stdout(o),
            stderr(o)
        );
        assert!(stdout(o).contains("PROVED"), "{who}: {}", stdout(o));
        assert!(
            !stderr(o).contains("restricted to 0600"),
            "{who}: iceoryx2 made a file group/other-accessible: {}",
            stderr(o)
        );
    }
    assert!(out_root.join("report.json").is_file());
    assert!(out_nobody.join("report.json").is_file());
    assert!(
        seen.world_writable.is_empty(),
        "world-writable while running: {:?}",
        seen.world_writable
    );
    // The polls saw both users' runs at work, in their own directories.
    assert!(
        seen.owners.contains(&0) && seen.owners.contains(&nobody),
        "owners seen: {:?}",
        seen.owners
    );
    let bases_seen: std::collections::BTreeSet<_> = seen.tags.iter().map(|(b, _)| b).collect();
    assert_eq!(bases_seen.len(), 2, "{:?}", seen.tags);
    for base in &bases {
        let m = std::fs::symlink_metadata(base).expect("per-user directory");
        assert_eq!(m.mode() & 0o777, 0o700, "{}", base.display());
    }
    let left = leftovers(&prefix, &seen.tags);
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_worker_killed_right_after_spawn_leaves_nothing_behind() {
    let d = tempfile::tempdir().expect("tmp");
    let case = rooms_in(d.path(), 6);
    let prefix = ipc_prefix("shmk");
    let out = d.path().join("out");
    let c = case.display().to_string();
    let o = out.display().to_string();
    let a = fixed_run_args(&c, &o, &["--workers", "2"]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let mut child = command(
        Path::new(env!("CARGO_BIN_EXE_smallgain")),
        None,
        &prefix,
        &a,
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .expect("starts");
    let base = PathBuf::from(format!("/dev/shm/smallgain-{}", unsafe { libc::geteuid() }));
    let mut seen = Seen::default();
    let mut killed = 0;
    let mut lines = Vec::new();
    for l in BufReader::new(child.stderr.take().expect("stderr")).lines() {
        let l = l.expect("line");
        // "worker K started: pid P (run R)" and "worker K replaced: pid P (generation 1)": SIGKILL
        // the first at once and the replacement a few milliseconds in, so the kills land at
        // different points of start-up (before exec, while it creates its node or services).
        let first = l.contains(" started: pid ");
        let second = l.contains(" replaced: pid ") && l.ends_with("(generation 1)");
        if l.starts_with("worker ") && (first || second) {
            let pid: i32 = l
                .split(" pid ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|p| p.parse().ok())
                .expect("pid");
            if second {
                std::thread::sleep(Duration::from_millis(3 + 4 * (killed as u64 % 2)));
            }
            // SAFETY: kill(2) on a worker the run just spawned.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            killed += 1;
        }
        look(&prefix, std::slice::from_ref(&base), &mut seen);
        lines.push(l);
    }
    let status = child.wait().expect("wait");
    let log = lines.join("\n");
    assert_eq!(killed, 4, "two workers and their first replacements: {log}");
    assert_eq!(status.code(), Some(0), "{log}");
    assert!(log.contains("replaced"), "{log}");
    assert!(!seen.tags.is_empty(), "the run's directory was seen");
    assert!(
        seen.world_writable.is_empty(),
        "world-writable while running: {:?}",
        seen.world_writable
    );
    let left = leftovers(&prefix, &seen.tags);
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// `smallgain run CASE --method fixed --classes exact --out OUT` as `user`, timed.
fn timed_run(
    bin: &Path,
    user: Option<&str>,
    prefix: &str,
    case: &str,
    out: &str,
) -> (Output, Duration) {
    let a = fixed_run_args(case, out, &[]);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    timed(&mut command(bin, user, prefix, &a))
}

fn timed(c: &mut Command) -> (Output, Duration) {
    let t = Instant::now();
    let o = c.output().expect("runs");
    (o, t.elapsed())
}

#[test]
fn an_unwritable_output_directory_fails_before_solving() {
    let d = tempfile::tempdir().expect("tmp");
    let case = rooms_in(d.path(), 16);
    let c = case.display().to_string();
    let bin = Path::new(env!("CARGO_BIN_EXE_smallgain"));
    let prefix = ipc_prefix("shmo");
    // A path under a regular file.
    let plain = d.path().join("plain");
    std::fs::write(&plain, "x").expect("write");
    let bad = plain.join("out").display().to_string();
    let (o, t_bad) = timed_run(bin, None, &prefix, &c, &bad);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(&format!("output directory {bad}: cannot create it")),
        "{err}"
    );
    assert!(!err.contains("[1/"), "nothing was solved: {err}");
    // The same case with a writable directory solves (and takes far longer).
    let good = d.path().join("good").display().to_string();
    let (o, t_good) = timed_run(bin, None, &prefix, &c, &good);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        t_bad * 5 < t_good,
        "refused in {t_bad:?}, solved in {t_good:?}"
    );
    // A directory the user cannot write (as nobody: root writes anywhere).
    let Some(nobody) = can_run_as_nobody() else {
        eprintln!("note: the read-only directory case skipped: needs root and runuser");
        return;
    };
    let (sd, sbin) = shared_dir();
    let case = rooms_in(sd.path(), 16);
    let ro = sd.path().join("ro");
    std::fs::create_dir(&ro).expect("mkdir");
    chown(&ro, nobody);
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o500)).expect("chmod");
    let (c, r) = (case.display().to_string(), ro.display().to_string());
    let (o, t_ro) = timed_run(&sbin, Some("nobody"), &prefix, &c, &r);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(&format!("output directory {r}: cannot write in it")),
        "{err}"
    );
    assert!(err.contains("Permission denied"), "{err}");
    // runuser itself takes a while (PAM): compare with it starting the binary for nothing.
    let (v, t_runuser) = timed(&mut command(&sbin, Some("nobody"), &prefix, &["--version"]));
    assert!(v.status.success(), "{}", stderr(&v));
    assert!(
        t_ro < t_runuser + t_good / 4,
        "refused in {t_ro:?} (runuser alone {t_runuser:?}), solved in {t_good:?}"
    );
}

/// Runs 2 rooms on 2 real workers with the per-user directory under `tmpdir` (`TMPDIR`, so
/// that the host's own `/dev/shm/smallgain-<uid>`, which other runs use, is not touched).
fn run_with_tmpdir(tmpdir: &Path, test: &str) -> Output {
    let d = tempfile::tempdir().expect("tmp");
    let case = rooms_in(d.path(), 2);
    let out = d.path().join("out");
    let prefix = ipc_prefix(test);
    let args = fixed_run_args(
        &case.to_string_lossy(),
        &out.to_string_lossy(),
        &["--workers", "2", "--no-diagnose"],
    );
    let o = Command::new(env!("CARGO_BIN_EXE_smallgain"))
        .args(&args)
        .current_dir(root())
        .env_remove("XDG_RUNTIME_DIR")
        .env("TMPDIR", tmpdir)
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("SMALLGAIN_IPC_PREFIX", &prefix)
        .output()
        .expect("smallgain runs");
    assert!(out.join("report.json").is_file() || !o.status.success());
    assert_no_ipc_leftovers(&prefix);
    o
}

/// Asserts that a run with the per-user directory `base` not private succeeded on its workers,
/// warned with `why`, left `base` alone and no fallback directory behind.
fn assert_fell_back(o: &Output, base: &Path, why: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: ") && err.contains(why) && err.contains("private directory"),
        "no warning naming {why}:\n{err}"
    );
    assert!(!err.contains("failed"), "{err}");
    assert!(base.is_dir(), "the other user's directory is left alone");
    let name = base
        .file_name()
        .expect("name")
        .to_string_lossy()
        .into_owned();
    let left: Vec<_> = std::fs::read_dir(base.parent().expect("parent"))
        .expect("ls")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("{name}.")))
        .collect();
    assert!(left.is_empty(), "fallback directories left: {left:?}");
}

/// Someone else's `smallgain-<uid>` (created first by another user: chowned to 65534 here),
/// or one of this user's open to others: the run warns and uses a fresh private directory
/// instead of failing every job. (The other-owner case needs root to chown; CI runs as root.)
#[test]
fn a_per_user_directory_that_is_not_private_is_replaced_by_a_private_one() {
    // SAFETY: geteuid(2) has no preconditions.
    let uid = unsafe { libc::geteuid() };
    // Short paths: the fallback's socket paths must fit 108 bytes with the test's prefix.
    let t = tempfile::Builder::new()
        .prefix("s")
        .tempdir_in("/tmp")
        .expect("tmp");
    let base = t.path().join(format!("smallgain-{uid}"));
    std::fs::create_dir(&base).expect("mkdir");
    std::fs::set_permissions(&base, std::fs::Permissions::from_mode(0o777)).expect("chmod");
    let o = run_with_tmpdir(t.path(), "o");
    assert_fell_back(&o, &base, "has mode 0777");
    if uid != 0 {
        eprintln!("note: the other-owner case skipped: needs root to chown a directory to 65534");
        return;
    }
    std::fs::set_permissions(&base, std::fs::Permissions::from_mode(0o700)).expect("chmod");
    chown(&base, 65534);
    let o = run_with_tmpdir(t.path(), "q");
    assert_fell_back(&o, &base, "is owned by uid 65534");
}
