//! `--cache DIR`: job results keyed by the job's content key (SHA-256 of its canonical bytes),
//! so a rerun of an unchanged case solves nothing. One file per key (`DIR/<key>.result`),
//! written atomically (temporary file + rename): the protocol codec's encoding of a versioned
//! entry holding the key material (the job's canonical bytes) and the result. On read the
//! format and the key material must be the job's; an entry that is unreadable or names another
//! job is reported and solved again. A readable entry is no more trusted than a worker's answer:
//! the pipeline re-proves it before use (`crate::pipeline`).

use crate::runtime::payload::{decode_cached_report, encode_cached_report};
use smallgain_barrier::{SubsystemJob, SynthesisReport};
use std::path::{Path, PathBuf};

/// Why the cache could not be opened or written.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    /// A file or directory operation failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
    /// The result could not be encoded.
    #[error(transparent)]
    Encode(#[from] smallgain_worker::payload::PayloadError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CacheError + '_ {
    move |source| CacheError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A result cache directory.
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// Opens (creates) the cache directory.
    pub fn open(dir: &Path) -> Result<Cache, CacheError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        Ok(Cache {
            dir: dir.to_path_buf(),
        })
    }

    fn file(&self, job: &SubsystemJob) -> PathBuf {
        self.dir.join(format!("{}.result", job.content_key()))
    }

    /// The cached result of `job`, if any (still to be re-proved).
    pub fn get(&self, job: &SubsystemJob) -> Option<SynthesisReport> {
        let f = self.file(job);
        let bytes = std::fs::read(&f).ok()?;
        match decode_cached_report(&bytes, job) {
            Ok(r) => Some(r),
            Err(e) => {
                eprintln!("warning: cache entry {} ignored: {e}", f.display());
                None
            }
        }
    }

    /// Stores `report` as the result of `job`.
    pub fn put(&self, job: &SubsystemJob, report: &SynthesisReport) -> Result<(), CacheError> {
        let f = self.file(job);
        let bytes = encode_cached_report(job, report)?;
        let tmp = f.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &f).map_err(io(&f))
    }
}
