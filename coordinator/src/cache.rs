//! `--cache DIR`: job results keyed by the job's content key (SHA-256 of its canonical bytes),
//! so a rerun of an unchanged case solves nothing. One file per key (`DIR/<key>.result`),
//! written atomically (temporary file + rename): the protocol codec's encoding of a versioned
//! entry holding the key material (the job's canonical bytes) and the result. On read the
//! format and the key material must be the job's; an entry that is unreadable or names another
//! job is reported and solved again. A readable entry is no more trusted than a worker's answer:
//! the pipeline re-proves it before use (`crate::pipeline`).

use crate::options::CacheChoice;
use crate::runtime::nats::kv::KvCache;
use crate::runtime::nats::NatsError;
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
    /// The KV bucket could not be opened, read or written.
    #[error("nats: {0}")]
    Nats(#[from] NatsError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CacheError + '_ {
    move |source| CacheError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A result cache: a directory, or a NATS KV bucket.
pub struct Cache {
    dir: PathBuf,
    kv: Option<KvCache>,
}

impl Cache {
    /// Opens (creates) the cache directory.
    pub fn open(dir: &Path) -> Result<Cache, CacheError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        Ok(Cache {
            dir: dir.to_path_buf(),
            kv: None,
        })
    }

    /// The cache a run asks for: a directory, the KV bucket of a NATS server, or none.
    pub fn from_choice(choice: Option<&CacheChoice>) -> Result<Option<Cache>, CacheError> {
        match choice {
            None => Ok(None),
            Some(CacheChoice::Dir(dir)) => Cache::open(dir).map(Some),
            Some(CacheChoice::Nats(target)) => Ok(Some(Cache {
                dir: PathBuf::from("nats"),
                kv: Some(KvCache::open(target)?),
            })),
        }
    }

    fn file(&self, job: &SubsystemJob) -> PathBuf {
        self.dir.join(format!("{}.result", job.content_key()))
    }

    /// The cached result of `job`, if any (still to be re-proved).
    pub fn get(&self, job: &SubsystemJob) -> Option<SynthesisReport> {
        let (bytes, shown) = match &self.kv {
            Some(kv) => {
                let key = job.content_key();
                match kv.get(&key) {
                    Ok(b) => (b?, format!("nats:{key}")),
                    Err(e) => {
                        eprintln!("warning: cache: {e}");
                        return None;
                    }
                }
            }
            None => {
                let f = self.file(job);
                (std::fs::read(&f).ok()?, f.display().to_string())
            }
        };
        match decode_cached_report(&bytes, job) {
            Ok(r) => Some(r),
            Err(e) => {
                eprintln!("warning: cache entry {shown} ignored: {e}");
                None
            }
        }
    }

    /// Stores `report` as the result of `job`.
    pub fn put(&self, job: &SubsystemJob, report: &SynthesisReport) -> Result<(), CacheError> {
        let bytes = encode_cached_report(job, report)?;
        if let Some(kv) = &self.kv {
            return Ok(kv.put(&job.content_key(), bytes)?);
        }
        let f = self.file(job);
        let tmp = f.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &f).map_err(io(&f))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_barrier::{SynthesisOutcome, SynthesisSettings};
    use smallgain_model::case_file;

    #[test]
    fn an_entry_is_found_only_under_its_own_job_and_key_material() {
        let text = include_str!("../../examples/room-heterogeneous.toml");
        let case = case_file::parse(text, "room-heterogeneous.toml").expect("parses");
        let st = SynthesisSettings::default();
        let (a, b) = (
            SubsystemJob::from_case(&case, 0, &st),
            SubsystemJob::from_case(&case, 1, &st),
        );
        let dir = tempfile::tempdir().expect("tmp");
        let cache = Cache::open(dir.path()).expect("opens");
        let report = SynthesisReport {
            subsystem: 0,
            outcome: SynthesisOutcome::NoCertificate {
                reason: "test".into(),
            },
            solves: 0,
            synthesis_seconds: 0.0,
            verification_seconds: 0.0,
        };
        cache.put(&a, &report).expect("stored");
        assert!(cache.get(&a).is_some());
        assert!(cache.get(&b).is_none(), "no entry under b's key");
        // a's entry renamed to b's key: the key material is a's, so it is refused.
        std::fs::copy(cache.file(&a), cache.file(&b)).expect("copied");
        assert!(cache.get(&b).is_none(), "a's entry is not b's result");
        // A truncated entry is ignored, not a panic.
        let bytes = std::fs::read(cache.file(&a)).expect("entry");
        std::fs::write(cache.file(&a), &bytes[..bytes.len() / 2]).expect("truncated");
        assert!(cache.get(&a).is_none());
    }
}
