//! The worker process (`smallgain worker`, hidden; spawned by the coordinator): pins itself to
//! its core, opens its run's services, answers requests one at a time until told to stop, and
//! exits when the coordinator dies. It knows the protocol and `SubsystemJob::solve`, nothing
//! else.

use crate::fault::{self, Faults};
use crate::ipc::{self, IpcError, JobsFactory, JobsServer, Svc};
use crate::payload::{decode_job, encode_report};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use iceoryx2::waitset::{WaitSet, WaitSetRunResult};
use smallgain_protocol::codec::decode;
use smallgain_protocol::limits::{MAX_REQUEST_BYTES, MAX_RESPONSE_BYTES};
use smallgain_protocol::names;
use smallgain_protocol::{
    JobRequest, JobResponse, JobStatus, Request, Response, Timings, WorkerHello,
};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// A request being answered.
type ActiveJob = ActiveRequest<Svc, [u8], (), [u8], ()>;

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
/// iceoryx2's own errors are kept as their `Debug` text (what they print).
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    /// The run id given on the command line is not a valid service-name component.
    #[error("worker: run id `{0}` is not valid")]
    InvalidRunId(String),
    /// A name, a loan or a send of the shared plumbing failed.
    #[error("worker {index}: {source}")]
    Ipc {
        /// The worker's index.
        index: usize,
        /// What failed.
        source: IpcError,
    },
    /// The worker's iceoryx2 node could not be created.
    #[error("worker {index}: cannot create node: {reason}")]
    Node {
        /// The worker's index.
        index: usize,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A service the coordinator created could not be opened.
    #[error("worker {index}: cannot open the {service} service: {reason}")]
    OpenService {
        /// The worker's index.
        index: usize,
        /// `jobs`, `wake` or `done`.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A port (server, listener, notifier) or the wait set could not be created or attached.
    #[error("worker {index}: cannot {what}: {reason}")]
    Port {
        /// The worker's index.
        index: usize,
        /// What was being done (`create server`, `attach listener`, …).
        what: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Receiving a request failed.
    #[error("worker {index}: receive failed: {reason}")]
    Receive {
        /// The worker's index.
        index: usize,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Waiting for a request failed.
    #[error("worker {index}: wait failed: {reason}")]
    Wait {
        /// The worker's index.
        index: usize,
        /// iceoryx2's reason.
        reason: String,
    },
}

/// The worker's iceoryx2 ports, all on this thread (they are `!Send`).
struct Ports {
    server: JobsServer,
    listener: Listener<Svc>,
    notifier: Notifier<Svc>,
    waitset: WaitSet<Svc>,
    // Keep the services and the node alive while the ports are in use.
    _jobs: JobsFactory,
    _wake: EventFactory<Svc>,
    _done: EventFactory<Svc>,
    _node: Node<Svc>,
}

impl Ports {
    /// Creates the worker's node and opens the services the coordinator created for it.
    fn open(args: &WorkerArgs) -> Result<Ports, WorkerError> {
        let index = args.index;
        let ipc = |source| WorkerError::Ipc { index, source };
        let open = |service: &'static str| {
            move |x: &dyn std::fmt::Debug| WorkerError::OpenService {
                index,
                service,
                reason: format!("{x:?}"),
            }
        };
        let port = |what: &'static str| {
            move |x: &dyn std::fmt::Debug| WorkerError::Port {
                index,
                what,
                reason: format!("{x:?}"),
            }
        };
        let config = ipc::config(&args.ipc_prefix).map_err(ipc)?;
        let node_name = ipc::worker_node_name(&args.run_id, index, args.generation);
        let node = NodeBuilder::new()
            .name(&ipc::node_name(&node_name).map_err(ipc)?)
            .config(&config)
            .create::<Svc>()
            .map_err(|x| WorkerError::Node {
                index,
                reason: format!("{x:?}"),
            })?;
        let jobs_name = names::jobs_service(&args.run_id, index, args.generation);
        let jobs = node
            .service_builder(&ipc::service_name(&jobs_name).map_err(ipc)?)
            .request_response::<[u8], [u8]>()
            .open()
            .map_err(|x| open("jobs")(&x))?;
        let server: JobsServer = jobs
            .server_builder()
            .initial_max_slice_len(64 << 10)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|x| port("create server")(&x))?;
        let wake_name = names::wake_service(&args.run_id, index, args.generation);
        let wake = node
            .service_builder(&ipc::service_name(&wake_name).map_err(ipc)?)
            .event()
            .open()
            .map_err(|x| open("wake")(&x))?;
        let listener = wake
            .listener_builder()
            .create()
            .map_err(|x| port("create listener")(&x))?;
        let done = node
            .service_builder(&ipc::service_name(&names::done_service(&args.run_id)).map_err(ipc)?)
            .event()
            .open()
            .map_err(|x| open("done")(&x))?;
        let notifier = done
            .notifier_builder()
            .create()
            .map_err(|x| port("create notifier")(&x))?;
        let waitset = WaitSetBuilder::new()
            .create::<Svc>()
            .map_err(|x| port("create wait set")(&x))?;
        Ok(Ports {
            server,
            listener,
            notifier,
            waitset,
            _jobs: jobs,
            _wake: wake,
            _done: done,
            _node: node,
        })
    }
}

/// What the serving loop keeps between requests.
struct Serving<'a> {
    args: &'a WorkerArgs,
    core: Option<u32>,
    faults: Faults,
    pid: u32,
    jobs_done: u64,
    free_since_ns: u64,
}

/// What to do after one request.
enum Next {
    /// Keep serving.
    Continue,
    /// Exit with this code.
    Exit(ExitCode),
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
    // The coordinator re-proves every answer, sampled minima included.
    smallgain_barrier::verify::leave_sampling_to_the_receiver();
    let faults = Faults::from_env();
    let index = args.index;
    let ports = Ports::open(&args)?;
    let _guard = ports
        .waitset
        .attach_notification(&ports.listener)
        .map_err(|x| WorkerError::Port {
            index,
            what: "attach listener",
            reason: format!("{x:?}"),
        })?;
    // Tell the coordinator the server is up (it then sends Hello).
    let _ = ports.notifier.notify();

    let mut serving = Serving {
        args: &args,
        core,
        faults,
        pid: std::process::id(),
        jobs_done: 0,
        free_since_ns: ipc::monotonic_ns(),
    };
    loop {
        loop {
            let active = match ports.server.receive() {
                Ok(Some(a)) => a,
                Ok(None) => break,
                Err(x) => {
                    return Err(WorkerError::Receive {
                        index,
                        reason: format!("{x:?}"),
                    })
                }
            };
            if let Next::Exit(code) = serving.answer(active, &ports.notifier)? {
                return Ok(code);
            }
        }
        if !parent_alive(args.parent) {
            return Ok(ExitCode::SUCCESS);
        }
        match ports
            .waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, IDLE_CHECK)
        {
            Ok(WaitSetRunResult::TerminationRequest) | Ok(WaitSetRunResult::Interrupt) => {
                return Ok(ExitCode::SUCCESS)
            }
            Ok(_) => {}
            Err(x) => {
                return Err(WorkerError::Wait {
                    index,
                    reason: format!("{x:?}"),
                })
            }
        }
        let _ = ports.listener.try_wait(|_| {});
    }
}

impl Serving<'_> {
    /// Decodes one request and answers it (the request is released before the coordinator is
    /// notified).
    fn answer(&mut self, active: ActiveJob, notifier: &Notifier<Svc>) -> Result<Next, WorkerError> {
        let index = self.args.index;
        let ipc = |source| WorkerError::Ipc { index, source };
        let received_ns = ipc::monotonic_ns();
        let t0 = Instant::now();
        let request: Request = match decode(active.payload(), MAX_REQUEST_BYTES) {
            Ok(r) => r,
            Err(x) => {
                eprintln!("worker {index}: refusing a request: {x}");
                return Ok(Next::Exit(ExitCode::from(EXIT_REFUSED)));
            }
        };
        let response = match request {
            Request::Shutdown => return Ok(Next::Exit(ExitCode::SUCCESS)),
            Request::Hello { run_id, index: to } => {
                if run_id != self.args.run_id || to as usize != index {
                    eprintln!(
                        "worker {index} of run {}: refusing a hello for worker {to} of run {run_id}",
                        self.args.run_id
                    );
                    return Ok(Next::Exit(ExitCode::from(EXIT_REFUSED)));
                }
                Response::Hello(WorkerHello {
                    index: index as u32,
                    pid: self.pid,
                    core: self.core,
                })
            }
            Request::Ping {
                correlation_id,
                reply_bytes,
                ..
            } => Response::Heartbeat {
                correlation_id,
                jobs_done: self.jobs_done,
                padding: vec![0; (reply_bytes as usize).min(MAX_RESPONSE_BYTES / 2)],
            },
            Request::Job(job) => {
                let mut timings = Timings {
                    free_since_ns: self.free_since_ns,
                    received_ns,
                    ..Timings::default()
                };
                match run_job(&job, &self.faults, t0, &mut timings) {
                    JobAnswer::Respond(content_key, status, payload) => {
                        self.jobs_done += 1;
                        timings.responded_ns = ipc::monotonic_ns();
                        Response::Result(JobResponse {
                            job_id: job.job_id,
                            attempt: job.attempt,
                            correlation_id: job.correlation_id,
                            content_key,
                            status,
                            payload,
                            timings,
                        })
                    }
                    JobAnswer::Garbage => {
                        send_garbage(&active).map_err(ipc)?;
                        let _ = notifier.notify();
                        self.free_since_ns = ipc::monotonic_ns();
                        return Ok(Next::Continue);
                    }
                }
            }
        };
        ipc::send_response(&active, &response).map_err(ipc)?;
        drop(active);
        let _ = notifier.notify();
        self.free_since_ns = ipc::monotonic_ns();
        Ok(Next::Continue)
    }
}

/// Answers bytes that are no message (fault injection).
fn send_garbage(active: &ActiveJob) -> Result<(), IpcError> {
    const GARBAGE: &[u8] = b"this is no reply";
    let mut slot = active
        .loan_slice(GARBAGE.len())
        .map_err(|x| IpcError::Loan {
            size: GARBAGE.len(),
            reason: format!("{x:?}"),
        })?;
    slot.payload_mut().copy_from_slice(GARBAGE);
    slot.send().map_err(|x| IpcError::SendResponse {
        reason: format!("{x:?}"),
    })
}

/// What the worker answers a job: the key of the job it decoded (not the request's copy), the
/// status and the payload; or garbage (fault injection).
enum JobAnswer {
    Respond(String, JobStatus, Vec<u8>),
    Garbage,
}

/// How often a running job reports its progress.
const PROGRESS_EVERY: Duration = Duration::from_secs(3);

fn run_job(job: &JobRequest, faults: &Faults, t0: Instant, timings: &mut Timings) -> JobAnswer {
    let decoded = decode_job(&job.payload);
    timings.decode_seconds = t0.elapsed().as_secs_f64();
    let sj = match decoded {
        Ok(j) => j,
        Err(e) => {
            let reason = e.to_string();
            let key = job.content_key.clone();
            return JobAnswer::Respond(key, JobStatus::Rejected { reason }, Vec::new());
        }
    };
    let key = sj.content_key();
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
    // A long job says how far it is (SDP solves, CEGIS rounds) on stderr, every few seconds.
    smallgain_barrier::progress::set_observer(Some(smallgain_barrier::progress::stderr_observer(
        format!("worker: subsystem {subsystem}"),
        PROGRESS_EVERY,
    )));
    let solved = if faults.forge == Some(subsystem) {
        eprintln!(
            "worker: SMALLGAIN_FAULT_FORGE_SUBSYSTEM={subsystem}: solving noise-free dynamics"
        );
        fault::forge_job(&sj).solve()
    } else if faults.decline == Some(subsystem) {
        eprintln!("worker: SMALLGAIN_FAULT_DECLINE_SUBSYSTEM={subsystem}: no certificate");
        Ok(fault::decline(subsystem))
    } else {
        sj.solve()
    };
    let solved = solved.map(|mut r| {
        if faults.forge_bound == Some(subsystem) {
            eprintln!(
                "worker: SMALLGAIN_FAULT_FORGE_BOUND_SUBSYSTEM={subsystem}: lowering the bound"
            );
            fault::forge_bound(&mut r);
        }
        r
    });
    timings.solve_seconds = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let answer = match solved {
        Ok(report) => match encode_report(&report) {
            Ok(bytes) => JobAnswer::Respond(key, JobStatus::Solved, bytes),
            Err(e) => {
                let reason = e.to_string();
                JobAnswer::Respond(key, JobStatus::Rejected { reason }, Vec::new())
            }
        },
        Err(err) => JobAnswer::Respond(
            key,
            JobStatus::Rejected {
                reason: err.to_string(),
            },
            Vec::new(),
        ),
    };
    timings.encode_seconds = t2.elapsed().as_secs_f64();
    answer
}
