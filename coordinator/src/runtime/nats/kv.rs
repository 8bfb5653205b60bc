//! `--cache nats`: the result cache in a JetStream key-value bucket shared by every host,
//! keyed by the job's content key (SHA-256 of its canonical bytes). The values are the file
//! cache's entries byte for byte (`crate::cache`: format, key material, result), so the same
//! rules apply: an entry whose key material is another job's is ignored, and a readable one is
//! re-proved by the pipeline before use.

use super::{connect, js_err, runtime, NatsError, NatsTarget};
use async_nats::jetstream::{self, kv};

use std::time::Duration;

/// The bucket (one for every namespace: an entry is valid for any run whose job has its key).
pub const BUCKET: &str = "smallgain-cache";

/// An open KV cache.
pub struct KvCache {
    rt: tokio::runtime::Runtime,
    store: kv::Store,
}

impl KvCache {
    /// Connects and opens (or creates) the bucket.
    pub fn open(target: &NatsTarget) -> Result<KvCache, NatsError> {
        let rt = runtime()?;
        let store = rt.block_on(async {
            let client = connect(target, "smallgain cache", Duration::from_secs(10)).await?;
            let js = jetstream::new(client);
            if let Ok(s) = js.get_key_value(BUCKET).await {
                return Ok(s);
            }
            // The bucket's stream, made here: the client's `create_key_value` first reads the
            // account's information, whose reply from a 2.9 server this client version does
            // not decode. The settings are the client's own for a KV bucket of history 1.
            let config = jetstream::stream::Config {
                name: format!("KV_{BUCKET}"),
                description: Some("smallgain job results by content key".into()),
                subjects: vec![format!("$KV.{BUCKET}.>")],
                max_messages_per_subject: 1,
                storage: jetstream::stream::StorageType::File,
                allow_rollup: true,
                deny_delete: true,
                allow_direct: true,
                discard: jetstream::stream::DiscardPolicy::New,
                num_replicas: 1,
                ..Default::default()
            };
            super::streams::open_or_create(&js, config, "create the cache bucket").await?;
            js.get_key_value(BUCKET)
                .await
                .map_err(|e| js_err("open the cache bucket")(&e))
        })?;
        Ok(KvCache { rt, store })
    }

    /// The entry under `key`, if any (`Err`: the server could not be asked).
    pub fn get(&self, key: &str) -> Result<Option<Vec<u8>>, NatsError> {
        self.rt
            .block_on(self.store.get(key))
            .map(|v| v.map(|b| b.to_vec()))
            .map_err(|e| js_err("read the cache bucket")(&e))
    }

    /// Stores `bytes` under `key`.
    pub fn put(&self, key: &str, bytes: Vec<u8>) -> Result<(), NatsError> {
        self.rt
            .block_on(self.store.put(key, bytes.into()))
            .map(|_| ())
            .map_err(|e| js_err("write the cache bucket")(&e))
    }
}
