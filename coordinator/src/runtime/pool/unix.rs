//! Unix specifics of the pool: the cores workers are pinned to, spawning a worker in its own
//! process group, signals and reaping, and freeing dead workers' shared memory (/dev/shm) with
//! iceoryx2's dead-node cleanup.

use iceoryx2::prelude::*;
use smallgain_worker::ipc::Svc;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The cores this process may run on (its affinity mask: all online cores, or what `taskset`
/// or systemd's `CPUAffinity=` allowed). Read in the coordinator, which never pins itself, so
/// the workers it spawns get the whole allowed set, worker k on the k-th allowed core.
pub fn allowed_cores() -> Vec<usize> {
    let mut ids: Vec<usize> = core_affinity::get_core_ids()
        .unwrap_or_default()
        .into_iter()
        .map(|c| c.id)
        .collect();
    ids.sort_unstable();
    if ids.is_empty() {
        ids.push(0);
    }
    ids
}

/// The command that starts a worker process from `exe` (arguments still to add): one BLAS
/// thread, no stdin or stdout, and its own process group, so a terminal's Ctrl-C reaches the
/// coordinator only, which then stops the workers itself.
pub fn worker_command(exe: &Path) -> Command {
    let mut c = Command::new(exe);
    c.env("OPENBLAS_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .process_group(0);
    c
}

/// Asks a worker to stop (SIGTERM): it finishes nothing and exits.
pub fn terminate(pid: u32) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(pid as libc::pid_t, libc::SIGTERM) };
}

/// SIGKILLs a child and reaps it.
pub fn kill_and_reap(child: &mut Child) {
    let _ = child.kill();
    let _ = child.wait();
}

/// Waits for a child to exit until `deadline`, then SIGKILLs and reaps it.
pub fn reap_by(child: &mut Child, deadline: Instant) {
    loop {
        match child.try_wait() {
            Ok(Some(_)) | Err(_) => break,
            // A worker asked to stop exits within a millisecond or two: a 10 ms poll had every
            // run end some 20 ms after its report was written.
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(1)),
            Ok(None) => {
                kill_and_reap(child);
                break;
            }
        }
    }
}

/// Removes the shared-memory and node files of the run's dead nodes (its replaced workers).
pub fn cleanup_dead_nodes(node: &Node<Svc>) {
    let _ = node.try_cleanup_dead_nodes();
}

/// Like [`cleanup_dead_nodes`], waiting up to `timeout` for nodes that are still being torn
/// down.
pub fn cleanup_dead_nodes_within(node: &Node<Svc>, timeout: Duration) {
    let _ = node.blocking_cleanup_dead_nodes(timeout);
}
