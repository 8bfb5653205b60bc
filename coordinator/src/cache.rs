//! `--cache DIR`: job results keyed by the job's content hash, so a rerun of an unchanged case
//! solves nothing. One file per key (`DIR/<key>.result`, the protocol codec's encoding of the
//! result payload), written atomically (temporary file + rename); an unreadable entry is
//! reported and solved again.

use crate::runtime::payload::{decode_cached_report, encode_report};
use smallgain_barrier::{SubsystemJob, SynthesisReport};
use std::path::{Path, PathBuf};

/// A result cache directory.
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// Opens (creates) the cache directory.
    pub fn open(dir: &Path) -> Result<Cache, String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cache directory {}: {e}", dir.display()))?;
        Ok(Cache {
            dir: dir.to_path_buf(),
        })
    }

    fn file(&self, job: &SubsystemJob) -> PathBuf {
        self.dir.join(format!("{}.result", job.content_key()))
    }

    /// The cached result of `job`, if any.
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
    pub fn put(&self, job: &SubsystemJob, report: &SynthesisReport) -> Result<(), String> {
        let f = self.file(job);
        let bytes = encode_report(report).map_err(|e| e.to_string())?;
        let tmp = f.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &f).map_err(|e| format!("{}: {e}", f.display()))
    }
}
