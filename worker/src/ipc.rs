//! iceoryx2 plumbing shared by coordinator and worker: configuration (one fixed file prefix),
//! port types, and sending a protocol message straight into a loaned shared-memory slice.
//!
//! iceoryx2 ports of `ipc::Service` are `!Send`; each process keeps all of them on one thread.

use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response;
use smallgain_protocol::codec::{encode_into, encoded_len};
use smallgain_protocol::names::FILE_PREFIX;
use smallgain_protocol::{Request, Response};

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

/// The file prefix in force: `SMALLGAIN_IPC_PREFIX` or the project's fixed prefix.
pub fn file_prefix() -> String {
    std::env::var(PREFIX_ENV)
        .ok()
        .filter(|p| !p.is_empty())
        .unwrap_or_else(|| FILE_PREFIX.to_string())
}

/// The iceoryx2 configuration with our file prefix; quiets iceoryx2's own logging (no config
/// file is expected) unless `IOX2_LOG_LEVEL` says otherwise.
pub fn config(prefix: &str) -> Result<Config, String> {
    set_log_level_from_env_or(LogLevel::Fatal);
    let mut c = Config::global_config().clone();
    c.global.prefix = FileName::new(prefix.as_bytes())
        .map_err(|e| format!("IPC file prefix `{prefix}` is not a valid file name: {e:?}"))?;
    Ok(c)
}

/// A service name from text.
pub fn service_name(name: &str) -> Result<ServiceName, String> {
    ServiceName::new(name).map_err(|e| format!("service name `{name}`: {e:?}"))
}

/// A node name from text.
pub fn node_name(name: &str) -> Result<NodeName, String> {
    NodeName::new(name).map_err(|e| format!("node name `{name}`: {e:?}"))
}

/// The node name of worker `index`, generation `generation`, of run `run_id`.
pub fn worker_node_name(run_id: &str, index: usize, generation: u32) -> String {
    format!("smallgain-{run_id}-w{index}-g{generation}")
}

/// Sends `req`, encoded straight into the loaned request slice.
pub fn send_request(client: &JobsClient, req: &Request) -> Result<Pending, String> {
    let n = encoded_len(req).map_err(|e| e.to_string())?;
    let mut slot = client
        .loan_slice(n)
        .map_err(|e| format!("cannot loan {n} bytes of shared memory: {e:?}"))?;
    encode_into(req, slot.payload_mut()).map_err(|e| e.to_string())?;
    slot.send()
        .map_err(|e| format!("cannot send request: {e:?}"))
}

/// Answers `active` with `resp`, encoded straight into the loaned response slice.
pub fn send_response(
    active: &iceoryx2::active_request::ActiveRequest<Svc, [u8], (), [u8], ()>,
    resp: &Response,
) -> Result<(), String> {
    let n = encoded_len(resp).map_err(|e| e.to_string())?;
    let mut slot = active
        .loan_slice(n)
        .map_err(|e| format!("cannot loan {n} bytes of shared memory: {e:?}"))?;
    encode_into(resp, slot.payload_mut()).map_err(|e| e.to_string())?;
    slot.send()
        .map_err(|e| format!("cannot send response: {e:?}"))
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
