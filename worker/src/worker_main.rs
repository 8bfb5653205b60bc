//! The worker process (`smallgain worker`, hidden; spawned by the coordinator): pins itself to
//! its core, opens its run's services, answers requests one at a time until told to stop, and
//! exits when the coordinator dies. It knows the protocol and `SubsystemJob::solve`, nothing
//! else.

use crate::fault::Faults;
use crate::ipc::{self, JobsServer, Svc};
use crate::payload::{decode_job, encode_report};
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use smallgain_protocol::codec::decode;
use smallgain_protocol::limits::{MAX_REQUEST_BYTES, MAX_RESPONSE_BYTES};
use smallgain_protocol::names;
use smallgain_protocol::{
    JobRequest, JobResponse, JobStatus, Request, Response, Timings, WorkerHello,
};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// How often an idle worker checks that its coordinator is still alive.
const IDLE_CHECK: Duration = Duration::from_millis(500);

/// The worker's command line.
#[derive(Debug, Clone)]
pub struct WorkerArgs {
    /// Run id (part of every service name).
    pub run_id: String,
    /// Worker slot.
    pub index: usize,
    /// Generation of the slot (counted up at each replacement).
    pub generation: u32,
    /// Core to pin to.
    pub core: Option<usize>,
    /// The coordinator's pid: the worker exits when its parent is no longer this process.
    pub parent: u32,
    /// iceoryx2 file prefix.
    pub ipc_prefix: String,
}

/// Exit code of a worker that refused what it was sent.
const EXIT_REFUSED: u8 = 3;

fn parent_alive(parent: u32) -> bool {
    // SAFETY: getppid has no preconditions.
    unsafe { libc::getppid() as u32 == parent }
}

/// Asks the kernel to SIGKILL this process when its parent dies (the parent may die between
/// fork and this call, hence the check after it).
fn die_with_parent(parent: u32) -> bool {
    // SAFETY: prctl(PR_SET_PDEATHSIG) only sets a flag of this process.
    unsafe {
        libc::prctl(
            libc::PR_SET_PDEATHSIG,
            libc::SIGKILL as libc::c_ulong,
            0,
            0,
            0,
        )
    };
    parent_alive(parent)
}

/// Pins this process to `core` (constructed directly: `core_affinity::get_core_ids()` lists only
/// the inherited mask).
fn pin(core: Option<usize>) -> Option<u32> {
    let id = core?;
    core_affinity::set_for_current(core_affinity::CoreId { id }).then_some(id as u32)
}

/// Why a worker process could not serve (its exit code is then 1; the coordinator replaces it).
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    /// The run id given on the command line is not a valid service-name component.
    #[error("worker: run id `{0}` is not valid")]
    InvalidRunId(String),
    /// Shared-memory set-up or transport failed.
    #[error("worker {index}: {reason}")]
    Ipc {
        /// The worker's index.
        index: usize,
        /// What failed.
        reason: String,
    },
}

/// `smallgain worker`: serve jobs until told to stop or the coordinator disappears.
pub fn main(args: WorkerArgs) -> Result<ExitCode, WorkerError> {
    if !die_with_parent(args.parent) {
        return Ok(ExitCode::SUCCESS);
    }
    if !names::valid_run_id(&args.run_id) {
        return Err(WorkerError::InvalidRunId(args.run_id.clone()));
    }
    let core = pin(args.core);
    let faults = Faults::from_env();
    let e = |reason: String| WorkerError::Ipc {
        index: args.index,
        reason,
    };
    let config = ipc::config(&args.ipc_prefix).map_err(e)?;
    let node = NodeBuilder::new()
        .name(
            &ipc::node_name(&ipc::worker_node_name(
                &args.run_id,
                args.index,
                args.generation,
            ))
            .map_err(e)?,
        )
        .config(&config)
        .create::<Svc>()
        .map_err(|x| e(format!("cannot create node: {x:?}")))?;
    let jobs = node
        .service_builder(
            &ipc::service_name(&names::jobs_service(
                &args.run_id,
                args.index,
                args.generation,
            ))
            .map_err(e)?,
        )
        .request_response::<[u8], [u8]>()
        .open()
        .map_err(|x| e(format!("cannot open the jobs service: {x:?}")))?;
    let server: JobsServer = jobs
        .server_builder()
        .initial_max_slice_len(64 << 10)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(|x| e(format!("cannot create server: {x:?}")))?;
    let wake = node
        .service_builder(
            &ipc::service_name(&names::wake_service(
                &args.run_id,
                args.index,
                args.generation,
            ))
            .map_err(e)?,
        )
        .event()
        .open()
        .map_err(|x| e(format!("cannot open the wake service: {x:?}")))?;
    let listener = wake
        .listener_builder()
        .create()
        .map_err(|x| e(format!("cannot create listener: {x:?}")))?;
    let done = node
        .service_builder(&ipc::service_name(&names::done_service(&args.run_id)).map_err(e)?)
        .event()
        .open()
        .map_err(|x| e(format!("cannot open the done service: {x:?}")))?;
    let notifier = done
        .notifier_builder()
        .create()
        .map_err(|x| e(format!("cannot create notifier: {x:?}")))?;
    let waitset = WaitSetBuilder::new()
        .create::<Svc>()
        .map_err(|x| e(format!("cannot create wait set: {x:?}")))?;
    let _guard = waitset
        .attach_notification(&listener)
        .map_err(|x| e(format!("cannot attach listener: {x:?}")))?;
    // Tell the coordinator the server is up (it then sends Hello).
    let _ = notifier.notify();

    let pid = std::process::id();
    let mut jobs_done: u64 = 0;
    let mut free_since_ns = ipc::monotonic_ns();
    loop {
        loop {
            let active = match server.receive() {
                Ok(Some(a)) => a,
                Ok(None) => break,
                Err(x) => return Err(e(format!("receive failed: {x:?}"))),
            };
            let received_ns = ipc::monotonic_ns();
            let t0 = Instant::now();
            let request: Request = match decode(active.payload(), MAX_REQUEST_BYTES) {
                Ok(r) => r,
                Err(x) => {
                    eprintln!("worker {}: refusing a request: {x}", args.index);
                    return Ok(ExitCode::from(EXIT_REFUSED));
                }
            };
            let response = match request {
                Request::Shutdown => return Ok(ExitCode::SUCCESS),
                Request::Hello { run_id, index } => {
                    if run_id != args.run_id || index as usize != args.index {
                        eprintln!(
                            "worker {} of run {}: refusing a hello for worker {index} of run {run_id}",
                            args.index, args.run_id
                        );
                        return Ok(ExitCode::from(EXIT_REFUSED));
                    }
                    Response::Hello(WorkerHello {
                        index: args.index as u32,
                        pid,
                        core,
                    })
                }
                Request::Ping {
                    correlation_id,
                    reply_bytes,
                    ..
                } => Response::Heartbeat {
                    correlation_id,
                    jobs_done,
                    padding: vec![0; (reply_bytes as usize).min(MAX_RESPONSE_BYTES / 2)],
                },
                Request::Job(job) => {
                    let mut timings = Timings {
                        free_since_ns,
                        received_ns,
                        ..Timings::default()
                    };
                    match run_job(&job, &faults, t0, &mut timings) {
                        JobAnswer::Respond(status, payload) => {
                            jobs_done += 1;
                            timings.responded_ns = ipc::monotonic_ns();
                            Response::Result(JobResponse {
                                job_id: job.job_id,
                                attempt: job.attempt,
                                correlation_id: job.correlation_id,
                                status,
                                payload,
                                timings,
                            })
                        }
                        JobAnswer::Garbage => {
                            let mut slot = active
                                .loan_slice(16)
                                .map_err(|x| e(format!("cannot loan: {x:?}")))?;
                            slot.payload_mut().copy_from_slice(b"this is no reply");
                            slot.send().map_err(|x| e(format!("cannot send: {x:?}")))?;
                            let _ = notifier.notify();
                            free_since_ns = ipc::monotonic_ns();
                            continue;
                        }
                    }
                }
            };
            ipc::send_response(&active, &response).map_err(e)?;
            drop(active);
            let _ = notifier.notify();
            free_since_ns = ipc::monotonic_ns();
        }
        if !parent_alive(args.parent) {
            return Ok(ExitCode::SUCCESS);
        }
        match waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, IDLE_CHECK)
        {
            Ok(WaitSetRunResult::TerminationRequest) | Ok(WaitSetRunResult::Interrupt) => {
                return Ok(ExitCode::SUCCESS)
            }
            Ok(_) => {}
            Err(x) => return Err(e(format!("wait failed: {x:?}"))),
        }
        let _ = listener.try_wait(|_| {});
    }
}

enum JobAnswer {
    Respond(JobStatus, Vec<u8>),
    Garbage,
}

fn run_job(job: &JobRequest, faults: &Faults, t0: Instant, timings: &mut Timings) -> JobAnswer {
    let decoded = decode_job(&job.payload);
    timings.decode_seconds = t0.elapsed().as_secs_f64();
    let sj = match decoded {
        Ok(j) => j,
        Err(reason) => return JobAnswer::Respond(JobStatus::Rejected { reason }, Vec::new()),
    };
    let subsystem = sj.subsystem;
    if faults.delay_ms > 0 {
        std::thread::sleep(Duration::from_millis(faults.delay_ms));
    }
    if faults.crash == Some(subsystem) {
        eprintln!("worker: SMALLGAIN_FAULT_CRASH_SUBSYSTEM={subsystem}: aborting");
        std::process::abort();
    }
    if faults.hang == Some(subsystem) {
        eprintln!("worker: SMALLGAIN_FAULT_HANG_SUBSYSTEM={subsystem}: hanging");
        loop {
            std::thread::sleep(Duration::from_secs(3600));
        }
    }
    if faults.garbage == Some(subsystem) {
        return JobAnswer::Garbage;
    }
    let t1 = Instant::now();
    let solved = sj.solve();
    timings.solve_seconds = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let answer = match solved {
        Ok(report) => match encode_report(&report) {
            Ok(bytes) => JobAnswer::Respond(JobStatus::Solved, bytes),
            Err(reason) => JobAnswer::Respond(JobStatus::Rejected { reason }, Vec::new()),
        },
        Err(err) => JobAnswer::Respond(
            JobStatus::Rejected {
                reason: err.to_string(),
            },
            Vec::new(),
        ),
    };
    timings.encode_seconds = t2.elapsed().as_secs_f64();
    answer
}
