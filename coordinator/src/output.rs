//! Writing results: an output directory is checked (created, write-probed) before any work
//! starts, so an unwritable one fails in milliseconds instead of after the solve; and every
//! result file (report.json, report.md, simulation.json, tables.tex, the plots) is written
//! atomically — into a temporary file in the same directory, flushed, then renamed over the
//! target — so a crash leaves the old file or the new one, never half of one.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why a result could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output directory cannot be created or written.
    #[error("output directory {}: {what}: {source}", dir.display())]
    Dir {
        /// The directory.
        dir: PathBuf,
        /// What failed (`cannot create it`, `cannot write in it`).
        what: &'static str,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A result file cannot be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// Creates `dir` (with its parents) and proves it writable by creating and removing a probe
/// file in it.
pub fn check_dir(dir: &Path) -> Result<(), OutputError> {
    let fail = |what, source| OutputError::Dir {
        dir: dir.to_path_buf(),
        what,
        source,
    };
    std::fs::create_dir_all(dir).map_err(|e| fail("cannot create it", e))?;
    let probe = temp_path(&dir.join("write-probe"));
    let created = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .and_then(|mut f| f.write_all(b"probe"));
    let _ = std::fs::remove_file(&probe);
    created.map_err(|e| fail("cannot write in it", e))
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    replace_with(path, |tmp| {
        let mut f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(tmp)
            .map_err(|source| write_error(path, source))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .map_err(|source| write_error(path, source))
    })
}

/// Lets `write` create the file at the temporary path it is given (in `path`'s directory, with
/// `path`'s extension, for writers that pick the format by it), then renames it to `path`; the
/// temporary file is removed if anything fails.
pub fn replace_with<E: From<OutputError>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temp_path(path);
    let done = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| E::from(write_error(path, source)))
    });
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

fn write_error(path: &Path, source: std::io::Error) -> OutputError {
    OutputError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// `DIR/.NAME.tmp-PID-N.EXT` next to `DIR/NAME.EXT`: hidden, unique in this process and
/// across processes, same extension.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    path.with_file_name(format!(".{stem}.tmp-{}-{n}{ext}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let t = tempfile::tempdir().expect("tmp");
        let f = t.path().join("report.json");
        std::fs::write(&f, "old").expect("write");
        write_atomic(&f, b"new").expect("atomic write");
        assert_eq!(std::fs::read_to_string(&f).expect("read"), "new");
        let names: Vec<_> = std::fs::read_dir(t.path())
            .expect("list")
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("report.json")]);
    }

    #[test]
    fn a_failed_writer_keeps_the_old_file() {
        let t = tempfile::tempdir().expect("tmp");
        let f = t.path().join("plot.png");
        std::fs::write(&f, "old").expect("write");
        let r: Result<(), OutputError> = replace_with(&f, |tmp| {
            assert_eq!(tmp.extension().and_then(|e| e.to_str()), Some("png"));
            std::fs::write(tmp, "half").expect("partial");
            Err(write_error(tmp, std::io::Error::other("crashed")))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&f).expect("read"), "old");
        assert_eq!(std::fs::read_dir(t.path()).expect("list").count(), 1);
    }

    #[test]
    fn a_path_under_a_regular_file_is_not_a_directory() {
        let t = tempfile::tempdir().expect("tmp");
        let file = t.path().join("plain");
        std::fs::write(&file, "x").expect("write");
        let e = check_dir(&file.join("out")).expect_err("refused");
        assert!(e.to_string().contains("cannot create it"), "{e}");
        check_dir(&t.path().join("a/b")).expect("created");
    }
}
