//! The NATS JetStream transport: jobs between hosts, iceoryx2 inside each host. `run --nats URL`
//! publishes one message per class job on the run's work-queue stream ([`dispatcher`]); an
//! `agent` on every host pulls them and feeds its local worker processes over the iceoryx2
//! pool ([`agent`]); results come back on a second stream and are re-proved by the pipeline
//! like any worker's (the executor is not trusted). `--cache nats` keeps results in a KV bucket
//! ([`kv`]). The engine's semantics do the fault handling: an unacked job is redelivered after
//! the ack wait, a job is given up after the max-deliver count, a re-published job is
//! de-duplicated by its message id (the job's content key), and file storage survives a server
//! restart. Stream names, subjects and configurations are in [`streams`].

pub mod agent;
pub mod dispatcher;
pub mod kv;
pub mod streams;

use std::time::Duration;

/// Why the NATS transport could not be used.
#[derive(Debug, thiserror::Error)]
pub enum NatsError {
    /// The namespace is not a valid subject token / stream name part.
    #[error("--nats-namespace `{0}`: expected 1-32 characters of A-Z a-z 0-9 _ -")]
    Namespace(String),
    /// The tokio runtime could not be built.
    #[error("cannot start the async runtime: {0}")]
    Runtime(#[source] std::io::Error),
    /// Connecting failed.
    #[error("cannot connect to NATS at {url}: {reason}")]
    Connect {
        /// The server URL (credentials removed).
        url: String,
        /// The client's reason.
        reason: String,
    },
    /// A JetStream request (stream, consumer, bucket, publish) failed.
    #[error("JetStream: cannot {action}: {reason}")]
    JetStream {
        /// What was being done.
        action: &'static str,
        /// The client's or server's reason.
        reason: String,
    },
}

/// A JetStream failure while doing `action`.
pub(crate) fn js_err(action: &'static str) -> impl Fn(&dyn std::fmt::Display) -> NatsError {
    move |e| NatsError::JetStream {
        action,
        reason: e.to_string(),
    }
}

/// Where the server is and which run's subjects to use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NatsTarget {
    /// Server URL(s), comma-separated (`nats://host:4222`; `nats://user:pass@host:4222`).
    pub url: String,
    /// The run namespace: every subject and stream of the run carries it.
    pub namespace: String,
}

impl NatsTarget {
    /// Checks the namespace.
    pub fn new(url: &str, namespace: &str) -> Result<NatsTarget, NatsError> {
        let ok = !namespace.is_empty()
            && namespace.len() <= 32
            && namespace
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(NatsError::Namespace(namespace.to_string()));
        }
        Ok(NatsTarget {
            url: url.to_string(),
            namespace: namespace.to_string(),
        })
    }

    /// The URL without user information (for messages).
    pub fn shown_url(&self) -> String {
        self.url
            .split(',')
            .map(|u| match (u.find("://"), u.rfind('@')) {
                (Some(s), Some(a)) if a > s => format!("{}{}", &u[..s + 3], &u[a + 1..]),
                _ => u.to_string(),
            })
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// A tokio runtime for the blocking callers (the pipeline and the agent loop are synchronous):
/// one worker thread keeps the connection's pings and the agent's ack heartbeats going while
/// the calling thread is busy.
pub(crate) fn runtime() -> Result<tokio::runtime::Runtime, NatsError> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .map_err(NatsError::Runtime)
}

/// The environment variables of the client's credentials (never the command line, which
/// the process list shows): the user, and the password itself or a file holding it.
pub const USER_ENV: &str = "SMALLGAIN_NATS_USER";
/// The password (see [`USER_ENV`]).
pub const PASSWORD_ENV: &str = "SMALLGAIN_NATS_PASSWORD";
/// A file holding the password (one line; for systemd `LoadCredential=`, a secrets mount).
pub const PASSWORD_FILE_ENV: &str = "SMALLGAIN_NATS_PASSWORD_FILE";
/// The largest password file read.
const MAX_PASSWORD_FILE: u64 = 4096;

/// The user and password of [`USER_ENV`] and [`PASSWORD_ENV`] / [`PASSWORD_FILE_ENV`], if a
/// user is set; a user without a password, or an unreadable password file, is an error.
pub fn credentials() -> Result<Option<(String, String)>, String> {
    let Some(user) = std::env::var(USER_ENV).ok().filter(|u| !u.is_empty()) else {
        return Ok(None);
    };
    if let Ok(p) = std::env::var(PASSWORD_ENV) {
        return Ok(Some((user, p)));
    }
    let Some(file) = std::env::var_os(PASSWORD_FILE_ENV) else {
        return Err(format!(
            "{USER_ENV} is set but neither {PASSWORD_ENV} nor {PASSWORD_FILE_ENV}"
        ));
    };
    let shown = std::path::Path::new(&file).display().to_string();
    let read = || -> std::io::Result<String> {
        use std::io::Read;
        let mut text = String::new();
        std::fs::File::open(&file)?
            .take(MAX_PASSWORD_FILE + 1)
            .read_to_string(&mut text)?;
        Ok(text)
    };
    let text = read().map_err(|e| format!("{PASSWORD_FILE_ENV}={shown}: {e}"))?;
    if text.len() as u64 > MAX_PASSWORD_FILE {
        return Err(format!(
            "{PASSWORD_FILE_ENV}={shown}: longer than {MAX_PASSWORD_FILE} bytes"
        ));
    }
    let password = text.strip_suffix('\n').unwrap_or(&text);
    let password = password.strip_suffix('\r').unwrap_or(password);
    Ok(Some((user, password.to_string())))
}

/// Connects with the credentials of [`credentials`] (the environment, kept out of the process
/// list) or of the URL (`nats://user:password@host:port`: accepted with a warning, since `ps`
/// shows it), with TLS as [`tls_options`] asks, retrying the first connection for up to
/// `wait`, and reconnecting forever afterwards.
pub(crate) async fn connect(
    target: &NatsTarget,
    name: &str,
    wait: Duration,
) -> Result<async_nats::Client, NatsError> {
    let fail = |reason: String| NatsError::Connect {
        url: target.shown_url(),
        reason,
    };
    let creds = credentials().map_err(fail)?;
    if target.shown_url() != target.url {
        eprintln!(
            "warning: nats: the URL carries credentials, which the process list shows; set {USER_ENV} and {PASSWORD_ENV} or {PASSWORD_FILE_ENV} instead"
        );
    }
    let deadline = tokio::time::Instant::now() + wait;
    loop {
        let mut opts = async_nats::ConnectOptions::new()
            .name(name)
            .max_reconnects(None)
            .connection_timeout(Duration::from_secs(2));
        if let Some((u, p)) = creds.clone() {
            opts = opts.user_and_password(u, p);
        }
        opts = tls_options(opts);
        match opts.connect(target.url.as_str()).await {
            Ok(c) => return Ok(c),
            Err(e) if tokio::time::Instant::now() < deadline => {
                let _ = e;
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            Err(e) => return Err(fail(e.to_string())),
        }
    }
}

/// TLS from the environment: `SMALLGAIN_NATS_CA` (PEM file of the CA that signed the server's
/// certificate; TLS is then required even on a `nats://` URL), `SMALLGAIN_NATS_CERT` and
/// `SMALLGAIN_NATS_KEY` (PEM client certificate and key, for a server that verifies clients).
/// A `tls://` URL asks for TLS by itself (the server's certificate then checked against the
/// system's roots unless a CA is given).
fn tls_options(mut opts: async_nats::ConnectOptions) -> async_nats::ConnectOptions {
    if let Ok(ca) = std::env::var("SMALLGAIN_NATS_CA") {
        opts = opts.require_tls(true).add_root_certificates(ca.into());
    }
    if let (Ok(cert), Ok(key)) = (
        std::env::var("SMALLGAIN_NATS_CERT"),
        std::env::var("SMALLGAIN_NATS_KEY"),
    ) {
        opts = opts
            .require_tls(true)
            .add_client_certificate(cert.into(), key.into());
    }
    opts
}

/// This host's name (`/etc/hostname`, else `HOSTNAME`, else `localhost`).
pub fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: gethostname writes at most buf.len() bytes into buf.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc == 0 {
        let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
        if let Ok(s) = std::str::from_utf8(&buf[..end]) {
            if !s.is_empty() {
                return s.to_string();
            }
        }
    }
    std::env::var("HOSTNAME").unwrap_or_else(|_| "localhost".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespaces_are_checked_and_credentials_hidden() {
        assert!(NatsTarget::new("nats://h:4222", "run-1_a").is_ok());
        assert!(NatsTarget::new("nats://h:4222", "a.b").is_err());
        assert!(NatsTarget::new("nats://h:4222", "").is_err());
        assert!(NatsTarget::new("nats://h:4222", "a*").is_err());
        let t = NatsTarget::new("nats://u:secret@h:4222,nats://k:4222", "x").expect("ok");
        assert_eq!(t.shown_url(), "nats://h:4222,nats://k:4222");
    }
}
