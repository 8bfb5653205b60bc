//! Where one run's iceoryx2 files live, who may touch them, and their removal.
//!
//! Every user gets a private base directory (`$XDG_RUNTIME_DIR/smallgain` when that is a 0700
//! directory of this user, else `$TMPDIR/smallgain-<uid>` when `TMPDIR` is set, else
//! `/dev/shm/smallgain-<uid>` when `/dev/shm` is a directory, else `/tmp/smallgain-<uid>`),
//! created 0700. If it exists but is not private (another owner — another user can create
//! `/dev/shm/smallgain-<uid>` first —, a symlink, group/other permissions), the run warns and
//! uses a fresh private directory beside it instead (`<base>.XXXXXX`, made by `mkdtemp`,
//! 0700, removed at the end of the run; [`usable_base`]). `/dev/shm` (memory) before `/tmp`: iceoryx2 creates and `fsync`s some thirty
//! small files per run, which on a disk-backed `/tmp` cost a run of two workers some 40 ms
//! (measured on ext4). Each run gets:
//!
//! - `BASE/<tag>/`, 0700: iceoryx2's root directory (node, service and socket files);
//! - `BASE/<tag>.lock`: held with `flock` for the run's lifetime, holding the run's file prefix;
//! - the file prefix `<prefix><tag>_` of its /dev/shm segments,
//!
//! where `<tag>` is 32 random bits in hex (other users cannot guess the names ahead; short,
//! because a socket path under the root must fit in 108 bytes).
//!
//! iceoryx2 0.10 makes every segment 0600 except its per-prefix node counter ("global
//! management segment"), which it creates 0666. That segment is created here first, 0600, with
//! the content iceoryx2 would write, so iceoryx2 opens it instead; any file of the prefix that
//! still ends up group/other-accessible is restricted right after the node exists
//! ([`RunDir::harden`]).
//!
//! At the end of the run (drop) the prefix's /dev/shm files, the root directory and the lock
//! are removed, whatever state the workers left them in (a worker killed while creating its
//! node leaves files iceoryx2's dead-node cleanup does not recognise). A run whose coordinator
//! died leaves its lock unlocked; the next run of the same user removes its files
//! ([`sweep`]).

use std::fs::{DirBuilder, File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Where POSIX shared memory lives on Linux (`shm_open` names).
pub const SHM_DIR: &str = "/dev/shm";

/// The name (after the prefix) of iceoryx2 0.10.0's global management segment: the SHA-1 of
/// its Rust type name, `_node`, the package version and the suffix.
const GLOBAL_MGMT: &str = "9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt";
/// iceoryx2 0.10.0's package version as its dynamic storages store it (major<<32 | minor<<16 |
/// patch), the mark of an initialised segment.
const ICEORYX2_VERSION: u64 = 10 << 16;
/// Longest Unix socket path (`sun_path` is 108 bytes with the NUL).
const MAX_SOCKET_PATH: usize = 107;
/// What iceoryx2 appends to `ROOT/PREFIX` for an event socket: a decimal u128 id and `.event`.
const SOCKET_NAME_TAIL: usize = 39 + ".event".len();
/// A `.lock.tmp` older than this belongs to a coordinator that died while creating it.
const STALE_TMP: Duration = Duration::from_secs(60);

/// Why a run's private directory could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// A file operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The run's socket paths would not fit a Unix socket address.
    #[error("{}: too long for iceoryx2's sockets with file prefix `{prefix}` (at most {} bytes together); set TMPDIR or XDG_RUNTIME_DIR to a shorter directory, or a shorter SMALLGAIN_IPC_PREFIX", path.display(), MAX_SOCKET_PATH - SOCKET_NAME_TAIL - 1)]
    TooLong {
        /// The run's root directory.
        path: PathBuf,
        /// The run's file prefix.
        prefix: String,
    },
    /// The per-user directory exists but is not private to this user.
    #[error("{}: {reason}; refusing to put shared-memory files there (remove it, or point XDG_RUNTIME_DIR at a private directory)", path.display())]
    NotPrivate {
        /// The directory.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RunDirError + '_ {
    move |source| RunDirError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// This process's effective user id.
pub fn euid() -> u32 {
    // SAFETY: geteuid(2) has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// The per-user base directory (not created).
pub fn user_base() -> PathBuf {
    let uid = euid();
    if let Some(x) = std::env::var_os("XDG_RUNTIME_DIR").filter(|x| !x.is_empty()) {
        let x = PathBuf::from(x);
        if let Ok(m) = std::fs::symlink_metadata(&x) {
            if m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0 {
                return x.join("smallgain");
            }
        }
    }
    let name = format!("smallgain-{uid}");
    if std::env::var_os("TMPDIR").is_some_and(|t| !t.is_empty()) {
        return std::env::temp_dir().join(name);
    }
    let shm = Path::new(SHM_DIR);
    if shm.is_dir() {
        return shm.join(name);
    }
    std::env::temp_dir().join(name)
}

/// Creates `path` 0700 if missing; refuses it unless it is a real directory of this user with
/// no group or other permissions.
pub fn private_dir(path: &Path) -> Result<(), RunDirError> {
    match DirBuilder::new().mode(0o700).create(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => return Err(io(path)(e)),
    }
    let m = std::fs::symlink_metadata(path).map_err(io(path))?;
    let not_private = |reason: String| RunDirError::NotPrivate {
        path: path.to_path_buf(),
        reason,
    };
    if !m.file_type().is_dir() {
        return Err(not_private("is not a directory".into()));
    }
    if m.uid() != euid() {
        return Err(not_private(format!(
            "is owned by uid {}, not by this user (uid {})",
            m.uid(),
            euid()
        )));
    }
    if m.mode() & 0o077 != 0 {
        return Err(not_private(format!(
            "has mode {:04o}; group and others must have no access (0700)",
            m.mode() & 0o7777
        )));
    }
    Ok(())
}

/// One run's iceoryx2 place: its prefix, root directory and lock.
#[derive(Debug)]
pub struct RunDir {
    prefix: String,
    root: PathBuf,
    lock_path: PathBuf,
    // Held (flock) while the run lives; closing it releases the lock.
    _lock: File,
    // The fallback base directory of this run, removed after the lock (fields drop in order).
    _fallback: Option<Fallback>,
}

/// A run's own base directory (when the per-user one is not private), removed when dropped.
#[derive(Debug)]
struct Fallback(PathBuf);

impl Drop for Fallback {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir(&self.0);
    }
}

/// The per-user base directory, made private; if it exists but is not private, a fresh
/// private directory beside it, with a warning on stderr: another user who creates
/// `/dev/shm/smallgain-<uid>` first cannot stop this user's runs.
fn usable_base() -> Result<(PathBuf, Option<Fallback>), RunDirError> {
    let base = user_base();
    match private_dir(&base) {
        Ok(()) => Ok((base, None)),
        Err(RunDirError::NotPrivate { path, reason }) => {
            let dir = fallback_dir(&path)?;
            eprintln!(
                "warning: {}: {reason}; not using it for shared-memory files: this run uses the private directory {} instead (remove {} or set XDG_RUNTIME_DIR to a private directory)",
                path.display(),
                dir.display(),
                path.display()
            );
            Ok((dir.clone(), Some(Fallback(dir))))
        }
        Err(e) => Err(e),
    }
}

/// Creates `<base>.XXXXXX` with `mkdtemp(3)` (a fresh name, 0700, never an existing file),
/// after removing what dead runs left in earlier ones.
fn fallback_dir(base: &Path) -> Result<PathBuf, RunDirError> {
    use std::os::unix::ffi::OsStringExt;
    let parent = base.parent().unwrap_or(Path::new("/"));
    let name = base
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "smallgain".into());
    sweep_fallbacks(parent, &name);
    let template = parent.join(format!("{name}.XXXXXX"));
    let mut bytes = template.clone().into_os_string().into_vec();
    bytes.push(0);
    // SAFETY: mkdtemp(3) rewrites the X's of the NUL-terminated template in place.
    if unsafe { libc::mkdtemp(bytes.as_mut_ptr().cast()) }.is_null() {
        return Err(io(&template)(std::io::Error::last_os_error()));
    }
    bytes.pop();
    let dir = PathBuf::from(std::ffi::OsString::from_vec(bytes));
    if let Err(e) = private_dir(&dir) {
        let _ = std::fs::remove_dir(&dir);
        return Err(e);
    }
    Ok(dir)
}

/// Removes this user's fallback directories `<name>.XXXXXX` in `parent` that dead runs left
/// (swept like the base directory; removed once empty and older than a minute, so a run that
/// has just made its own is not disturbed).
fn sweep_fallbacks(parent: &Path, name: &str) {
    let Ok(rd) = std::fs::read_dir(parent) else {
        return;
    };
    let uid = euid();
    for e in rd.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let is_ours = file
            .strip_prefix(name)
            .and_then(|t| t.strip_prefix('.'))
            .is_some_and(|t| t.len() == 6);
        let Ok(m) = std::fs::symlink_metadata(e.path()) else {
            continue;
        };
        if !is_ours || !m.file_type().is_dir() || m.uid() != uid || m.mode() & 0o077 != 0 {
            continue;
        }
        sweep(&e.path());
        let old = m
            .modified()
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_TMP);
        if old {
            let _ = std::fs::remove_dir(e.path());
        }
    }
}

impl RunDir {
    /// Sets up a run's place under the user's base directory, with file prefix
    /// `<base_prefix><tag>_`; first removes what dead runs of this user left.
    pub fn create(base_prefix: &str) -> Result<RunDir, RunDirError> {
        let (base, fallback) = usable_base()?;
        // ROOT/PREFIX<id>.event must fit a socket address (the tag is 8 hex digits, twice).
        let socket_len = base.as_os_str().len() + 10 + base_prefix.len() + 9 + SOCKET_NAME_TAIL;
        if socket_len > MAX_SOCKET_PATH {
            return Err(RunDirError::TooLong {
                path: base.join("<tag>"),
                prefix: format!("{base_prefix}<tag>_"),
            });
        }
        sweep(&base);
        let (tag, tmp, mut lock) = new_lock(&base)?;
        let prefix = format!("{base_prefix}{tag}_");
        let lock_path = base.join(format!("{tag}.lock"));
        let locked = (|| {
            // SAFETY: flock(2) on a descriptor we own.
            if unsafe { libc::flock(lock.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                return Err(io(&tmp)(std::io::Error::last_os_error()));
            }
            lock.write_all(prefix.as_bytes()).map_err(io(&tmp))?;
            std::fs::rename(&tmp, &lock_path).map_err(io(&lock_path))
        })();
        if let Err(e) = locked {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        let root = base.join(&tag);
        // From here on, drop removes whatever was made.
        let run = RunDir {
            prefix,
            root,
            lock_path,
            _lock: lock,
            _fallback: fallback,
        };
        DirBuilder::new()
            .mode(0o700)
            .create(&run.root)
            .map_err(io(&run.root))?;
        private_dir(&run.root)?;
        let mgmt = Path::new(SHM_DIR).join(format!("{}{GLOBAL_MGMT}", run.prefix));
        precreate_global_mgmt(&mgmt).map_err(io(&mgmt))?;
        Ok(run)
    }

    /// The run's iceoryx2 file prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The run's iceoryx2 root directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Restricts to 0600 every /dev/shm file of the run's prefix that group or others can
    /// access (a safety net: none should be, see the module docs); names each on stderr.
    pub fn harden(&self) {
        for (path, mode) in shm_files(&self.prefix) {
            if mode & 0o077 != 0 {
                let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600));
                eprintln!(
                    "note: iceoryx2 created {} with mode {:04o}; restricted to 0600",
                    path.display(),
                    mode & 0o7777
                );
            }
        }
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        remove_run(&self.prefix, &self.root);
        let _ = std::fs::remove_file(&self.lock_path);
    }
}

/// A fresh tag and its lock file `BASE/<tag>.lock.tmp`, created exclusively (a new tag on the
/// rare clash).
fn new_lock(base: &Path) -> Result<(String, PathBuf, File), RunDirError> {
    let mut tries = 0;
    loop {
        let tag = format!("{:08x}", random_u32());
        let tmp = base.join(format!("{tag}.lock.tmp"));
        let taken = base.join(format!("{tag}.lock")).exists() || base.join(&tag).exists();
        let opened = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(&tmp);
        match opened {
            Ok(f) if !taken => return Ok((tag, tmp, f)),
            Ok(_) => {
                let _ = std::fs::remove_file(&tmp);
            }
            Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists || tries >= 8 => {
                return Err(io(&tmp)(e))
            }
            Err(_) => {}
        }
        tries += 1;
    }
}

/// This user's /dev/shm files whose names start with `prefix` (regular files only), with their
/// modes.
fn shm_files(prefix: &str) -> Vec<(PathBuf, u32)> {
    let Ok(rd) = std::fs::read_dir(SHM_DIR) else {
        return Vec::new();
    };
    let uid = euid();
    rd.flatten()
        .filter(|e| {
            e.file_name()
                .as_encoded_bytes()
                .starts_with(prefix.as_bytes())
        })
        .filter_map(|e| {
            let m = std::fs::symlink_metadata(e.path()).ok()?;
            (m.file_type().is_file() && m.uid() == uid).then(|| (e.path(), m.mode()))
        })
        .collect()
}

/// Removes a run's /dev/shm files and its root directory.
fn remove_run(prefix: &str, root: &Path) {
    for (path, _) in shm_files(prefix) {
        let _ = std::fs::remove_file(path);
    }
    let _ = std::fs::remove_dir_all(root);
}

/// Removes the files of this user's runs whose coordinator died (their lock is free).
pub fn sweep(base: &Path) {
    let Ok(rd) = std::fs::read_dir(base) else {
        return;
    };
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let path = e.path();
        if let Some(tag) = name.strip_suffix(".lock") {
            let Ok(mut f) = File::open(&path) else {
                continue;
            };
            // SAFETY: flock(2) on a descriptor we own.
            if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                continue; // a live run
            }
            let mut prefix = String::new();
            let tag_ok = !tag.is_empty() && !tag.contains('/') && tag != "." && tag != "..";
            if f.read_to_string(&mut prefix).is_ok() && !prefix.is_empty() && tag_ok {
                remove_run(&prefix, &base.join(tag));
            }
            let _ = std::fs::remove_file(&path);
        } else if name.ends_with(".lock.tmp") {
            let old = e
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age > STALE_TMP);
            if old {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
}

/// Creates iceoryx2's global management segment at `path`, 0600, initialised as iceoryx2 0.10
/// initialises it (version word, node counter 0); iceoryx2 then opens it instead of creating
/// its own 0666 one. Written while 0200 (iceoryx2 reads "owner may read" as "initialised").
fn precreate_global_mgmt(path: &Path) -> std::io::Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o200)
        .open(path)?;
    let mut bytes = [0u8; 16];
    bytes[..8].copy_from_slice(&ICEORYX2_VERSION.to_ne_bytes());
    f.write_all(&bytes)?;
    f.set_permissions(std::fs::Permissions::from_mode(0o600))
}

/// 32 random bits from the kernel (the clock if /dev/urandom cannot be read).
fn random_u32() -> u32 {
    let mut b = [0u8; 4];
    if File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut b))
        .is_ok()
    {
        return u32::from_ne_bytes(b);
    }
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_open_to_others_is_refused() {
        let t = tempfile::tempdir().expect("tmp");
        let d = t.path().join("wide");
        std::fs::create_dir(&d).expect("mkdir");
        std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).expect("chmod");
        let e = private_dir(&d).expect_err("0755 is refused");
        assert!(e.to_string().contains("mode 0755"), "{e}");
        let link = t.path().join("link");
        std::os::unix::fs::symlink(t.path(), &link).expect("symlink");
        let e = private_dir(&link).expect_err("a symlink is refused");
        assert!(e.to_string().contains("not a directory"), "{e}");
        let fresh = t.path().join("fresh");
        private_dir(&fresh).expect("created");
        let m = std::fs::metadata(&fresh).expect("stat");
        assert_eq!(m.mode() & 0o777, 0o700);
    }

    #[test]
    fn a_prefix_too_long_for_a_socket_path_is_refused() {
        let e = RunDir::create(&"p".repeat(80)).expect_err("too long");
        assert!(
            e.to_string().contains("too long for iceoryx2's sockets"),
            "{e}"
        );
    }

    #[test]
    fn a_run_dir_is_private_and_leaves_nothing() {
        let run = RunDir::create("sgunit_").expect("run dir");
        let root = run.root().to_path_buf();
        let prefix = run.prefix().to_string();
        assert_eq!(
            std::fs::metadata(&root).expect("root").mode() & 0o777,
            0o700
        );
        let files = shm_files(&prefix);
        assert_eq!(files.len(), 1, "{files:?}");
        assert_eq!(files[0].1 & 0o777, 0o600);
        // A second run of the same user does not sweep a live run.
        let other = RunDir::create("sgunit_").expect("second run dir");
        assert!(root.exists());
        drop(other);
        drop(run);
        assert!(!root.exists());
        assert!(shm_files(&prefix).is_empty());
    }
}
