//! iceoryx2 plumbing shared by coordinator and worker: configuration (a file prefix and a
//! private root directory per run), port types, and sending a protocol message straight into a
//! loaned shared-memory slice.
//!
//! Isolation: iceoryx2's node, service and socket files live under the run's root directory,
//! which the coordinator creates inside a per-user 0700 directory and hands to its workers in
//! [`ROOT_ENV`]; the shared-memory segments in /dev/shm carry the run's prefix and are 0600.
//!
//! iceoryx2 ports of `ipc::Service` are `!Send`; each process keeps all of them on one thread.

use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response;
use smallgain_protocol::codec::{encode_into, encoded_len, CodecError};
use smallgain_protocol::names::FILE_PREFIX;
use smallgain_protocol::{Request, Response};

/// Why a piece of iceoryx2 plumbing failed. iceoryx2's own errors are kept as their `Debug`
/// text (what they print), next to what was being done.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// The file prefix cannot be an iceoryx2 file name.
    #[error("IPC file prefix `{prefix}` is not a valid file name: {reason}")]
    InvalidPrefix {
        /// The prefix.
        prefix: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The iceoryx2 root directory cannot be an iceoryx2 path.
    #[error("IPC root directory `{root}` is not a valid path: {reason}")]
    InvalidRoot {
        /// The directory.
        root: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A worker was started without its run's root directory.
    #[error("{ROOT_ENV} is not set: a worker is started by `smallgain run`, which sets it")]
    NoRoot,
    /// A service name iceoryx2 refuses.
    #[error("service name `{name}`: {reason}")]
    InvalidServiceName {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A node name iceoryx2 refuses.
    #[error("node name `{name}`: {reason}")]
    InvalidNodeName {
        /// The name.
        name: String,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The message cannot be encoded.
    #[error(transparent)]
    Codec(#[from] CodecError),
    /// No shared-memory slice of the message's size could be loaned.
    #[error("cannot loan {size} bytes of shared memory: {reason}")]
    Loan {
        /// Bytes asked for.
        size: usize,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The loaned request could not be sent.
    #[error("cannot send request: {reason}")]
    SendRequest {
        /// iceoryx2's reason.
        reason: String,
    },
    /// The loaned response could not be sent.
    #[error("cannot send response: {reason}")]
    SendResponse {
        /// iceoryx2's reason.
        reason: String,
    },
}

/// The service flavour: inter-process, shared memory in /dev/shm.
pub type Svc = ipc::Service;
/// The jobs service: `[u8]` requests and responses.
pub type JobsFactory = request_response::PortFactory<Svc, [u8], (), [u8], ()>;
/// Coordinator side of a worker's jobs service.
pub type JobsClient = Client<Svc, [u8], (), [u8], ()>;
/// Worker side.
pub type JobsServer = Server<Svc, [u8], (), [u8], ()>;
/// A request waiting for its response.
pub type Pending = PendingResponse<Svc, [u8], (), [u8], ()>;

/// Requests in flight per client the service admits (the scheduler uses fewer).
pub const MAX_ACTIVE_REQUESTS: usize = 8;

/// Environment variable that replaces the fixed file prefix (test isolation: a test can then
/// see exactly the files of its own runs in /dev/shm).
pub const PREFIX_ENV: &str = "SMALLGAIN_IPC_PREFIX";

/// Environment variable through which the coordinator passes its run's iceoryx2 root directory
/// to the workers it spawns (coordinator and workers must use the same configuration).
pub const ROOT_ENV: &str = "SMALLGAIN_IPC_ROOT";

/// The file prefix in force: `SMALLGAIN_IPC_PREFIX` or the project's fixed prefix.
pub fn file_prefix() -> String {
    std::env::var(PREFIX_ENV)
        .ok()
        .filter(|p| !p.is_empty())
        .unwrap_or_else(|| FILE_PREFIX.to_string())
}

/// The iceoryx2 configuration of a worker: file prefix `prefix`, root directory from
/// [`ROOT_ENV`] (set by the coordinator that spawned it; without it the worker refuses to start
/// rather than fall back to iceoryx2's shared default directory).
pub fn config(prefix: &str) -> Result<Config, IpcError> {
    let root = std::env::var_os(ROOT_ENV)
        .filter(|r| !r.is_empty())
        .ok_or(IpcError::NoRoot)?;
    config_at(prefix, std::path::Path::new(&root))
}

/// The iceoryx2 configuration with file prefix `prefix` and every node, service and socket file
/// under directory `root`; quiets iceoryx2's own logging (no config file is expected) unless
/// `IOX2_LOG_LEVEL` says otherwise.
pub fn config_at(prefix: &str, root: &std::path::Path) -> Result<Config, IpcError> {
    set_log_level_from_env_or(LogLevel::Fatal);
    let mut c = Config::global_config().clone();
    c.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| IpcError::InvalidPrefix {
        prefix: prefix.to_string(),
        reason: format!("{e:?}"),
    })?;
    let mut text = root.as_os_str().as_encoded_bytes().to_vec();
    if !text.ends_with(b"/") {
        text.push(b'/');
    }
    let path = Path::new(&text).map_err(|e| IpcError::InvalidRoot {
        root: root.display().to_string(),
        reason: format!("{e:?}"),
    })?;
    c.global.set_root_path(&path);
    Ok(c)
}

/// A service name from text.
pub fn service_name(name: &str) -> Result<ServiceName, IpcError> {
    ServiceName::new(name).map_err(|e| IpcError::InvalidServiceName {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// A node name from text.
pub fn node_name(name: &str) -> Result<NodeName, IpcError> {
    NodeName::new(name).map_err(|e| IpcError::InvalidNodeName {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// The node name of worker `index`, generation `generation`, of run `run_id`.
pub fn worker_node_name(run_id: &str, index: usize, generation: u32) -> String {
    format!("smallgain-{run_id}-w{index}-g{generation}")
}

/// Sends `req`, encoded straight into the loaned request slice.
pub fn send_request(client: &JobsClient, req: &Request) -> Result<Pending, IpcError> {
    let n = encoded_len(req)?;
    let mut slot = client.loan_slice(n).map_err(|e| IpcError::Loan {
        size: n,
        reason: format!("{e:?}"),
    })?;
    encode_into(req, slot.payload_mut())?;
    slot.send().map_err(|e| IpcError::SendRequest {
        reason: format!("{e:?}"),
    })
}

/// Answers `active` with `resp`, encoded straight into the loaned response slice.
pub fn send_response(
    active: &iceoryx2::active_request::ActiveRequest<Svc, [u8], (), [u8], ()>,
    resp: &Response,
) -> Result<(), IpcError> {
    let n = encoded_len(resp)?;
    let mut slot = active.loan_slice(n).map_err(|e| IpcError::Loan {
        size: n,
        reason: format!("{e:?}"),
    })?;
    encode_into(resp, slot.payload_mut())?;
    slot.send().map_err(|e| IpcError::SendResponse {
        reason: format!("{e:?}"),
    })
}

/// The host's monotonic clock in nanoseconds (CLOCK_MONOTONIC: the same clock in every process
/// of the host, so coordinator and worker timestamps compare).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on
    // Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_has_the_run_prefix_and_root_directory() {
        let c = config_at("sgx_ab12_", std::path::Path::new("/tmp/smallgain-0/ab12")).expect("ok");
        assert_eq!(c.global.prefix.to_string(), "sgx_ab12_");
        assert_eq!(c.global.root_path().to_string(), "/tmp/smallgain-0/ab12/");
        let long = format!("/tmp/{}", "x".repeat(300));
        let e = config_at("sgx_", std::path::Path::new(&long)).expect_err("too long");
        assert!(matches!(e, IpcError::InvalidRoot { .. }), "{e}");
        let e = config_at("a/b", std::path::Path::new("/tmp")).expect_err("not a file name");
        assert!(matches!(e, IpcError::InvalidPrefix { .. }), "{e}");
    }
}
