//! One worker process as the coordinator sees it: spawning it (pinned to a core, with its own
//! jobs and wake services), the hello handshake, sending jobs, collecting answers, and its
//! health — exit or kill, a dead iceoryx2 node, a job past the time limit, garbage answers.
//! What becomes of its jobs when it fails is the dispatcher's business; replacing it is the
//! pool's.

use super::link::Link;
use super::unix;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::event::PortFactory as EventFactory;
use smallgain_protocol::codec::{decode, CodecError};
use smallgain_protocol::limits::MAX_RESPONSE_BYTES;
use smallgain_protocol::{names, JobResponse, Request, Response, WorkerHello};
use smallgain_worker::ipc::{self, IpcError, JobsClient, JobsFactory, Pending, Svc};
use smallgain_worker::payload::PayloadError;
use smallgain_worker::worker_main::WorkerArgs;
use std::path::PathBuf;
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// Why a worker could not be spawned.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// A service or node name was refused.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// One of the worker's services could not be created.
    #[error("worker {slot}: cannot create the {service} service: {reason}")]
    Service {
        /// Slot.
        slot: usize,
        /// `jobs` or `wake`.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A port on one of the worker's services could not be created.
    #[error("worker {slot}: cannot create the {port}: {reason}")]
    Port {
        /// Slot.
        slot: usize,
        /// `client` or `notifier`.
        port: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// The process could not be started.
    #[error("worker {slot}: cannot spawn {}: {source}", exe.display())]
    Process {
        /// Slot.
        slot: usize,
        /// The executable.
        exe: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// Why a worker is killed and replaced (written after "worker k ").
#[derive(Debug, thiserror::Error)]
pub enum WorkerFault {
    /// Receiving the hello answer failed.
    #[error("hello channel failed: {reason}")]
    HelloChannel {
        /// iceoryx2's reason.
        reason: String,
    },
    /// The hello was answered with something else.
    #[error("answered garbage to hello: {answer}")]
    HelloGarbage {
        /// What came back.
        answer: String,
    },
    /// A request could not be sent.
    #[error(transparent)]
    Send(#[from] IpcError),
    /// No hello answer within the startup limit.
    #[error("did not start within {limit:?}")]
    StartTimeout {
        /// The limit.
        limit: Duration,
    },
    /// Receiving a job's answer failed.
    #[error("response channel failed: {reason}")]
    ResponseChannel {
        /// iceoryx2's reason.
        reason: String,
    },
    /// A job was answered with bytes that are not its answer.
    #[error("answered garbage: {answer}")]
    Garbage {
        /// What came back.
        answer: String,
    },
    /// A job's answer was well formed but its result payload is not.
    #[error("answered garbage for job {job}: {source}")]
    GarbageResult {
        /// The job.
        job: usize,
        /// Why the payload was refused.
        source: PayloadError,
    },
    /// The process ended.
    #[error("exited ({0})")]
    Exited(ExitStatus),
    /// The process cannot be waited for.
    #[error("cannot be waited for: {0}")]
    Unwaitable(std::io::Error),
    /// iceoryx2 sees the worker's node as dead.
    #[error("its iceoryx2 node is dead")]
    DeadNode,
    /// The job at the head of its queue ran past the time limit.
    #[error("job {job} exceeded the time limit of {seconds:.1} s")]
    TimeLimit {
        /// The job.
        job: usize,
        /// The limit in seconds.
        seconds: f64,
    },
}

impl WorkerFault {
    fn garbage(answer: Result<Response, CodecError>, hello: bool) -> WorkerFault {
        let answer = match answer {
            Ok(r) => summary(&r),
            Err(e) => e.to_string(),
        };
        if hello {
            WorkerFault::HelloGarbage { answer }
        } else {
            WorkerFault::Garbage { answer }
        }
    }
}

/// One line on a response that was not the one expected.
pub fn summary(r: &Response) -> String {
    match r {
        Response::Hello(h) => format!("hello from worker {}", h.index),
        Response::Result(j) => format!(
            "result for job {} attempt {} correlation {}",
            j.job_id, j.attempt, j.correlation_id
        ),
        Response::Heartbeat { correlation_id, .. } => format!("heartbeat {correlation_id}"),
    }
}

/// What starts workers for one pool: the executable and where its workers meet.
pub struct Spawner {
    /// The executable whose hidden `worker` subcommand is the worker.
    pub exe: PathBuf,
    /// Arguments before `worker` (empty for the `smallgain` executable).
    pub exe_args: Vec<std::ffi::OsString>,
    /// The run id (part of every service name).
    pub run_id: String,
    /// The start of the iceoryx2 file prefix (each run appends its tag).
    pub prefix: String,
    /// The cores workers are pinned to, slot k on `cores[k mod len]`.
    pub cores: Vec<usize>,
}

/// The time limits a worker is held to.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// From spawn to the hello answer.
    pub startup: Duration,
    /// Of the job at the head of its queue.
    pub job: Duration,
}

/// A request sent and not yet answered.
pub struct InFlight {
    /// The job.
    pub job: usize,
    /// Its attempt.
    pub attempt: u32,
    /// The request's correlation id.
    pub correlation_id: u64,
    /// When it was sent (host monotonic clock, ns).
    pub sent_ns: u64,
    pending: Pending,
}

/// A job's answer, matched to its request.
pub struct Completed {
    /// The job.
    pub job: usize,
    /// When the request was sent (ns).
    pub sent_ns: u64,
    /// The answer.
    pub response: JobResponse,
    /// When the answer was received (ns).
    pub received_ns: u64,
}

/// What one look at a worker found.
pub struct Polled {
    /// Its hello answer, if it came now.
    pub hello: Option<WorkerHello>,
    /// Answers received now.
    pub completed: Vec<Completed>,
    /// Why the worker must be replaced, if it must.
    pub fault: Option<WorkerFault>,
}

/// A worker process and its ports.
pub struct WorkerHandle {
    /// Counted up at each replacement of the slot.
    pub generation: u32,
    /// Its pid.
    pub pid: u32,
    /// Failed starts of this slot in a row (before this one).
    pub start_failures: u32,
    /// Given up: killed and reaped, never replaced.
    pub retired: bool,
    ready: bool,
    child: Child,
    factory: JobsFactory,
    client: JobsClient,
    wake: Notifier<Svc>,
    // Keeps the wake service alive while the worker uses it.
    _wake_factory: EventFactory<Svc>,
    spawned: Instant,
    hello: Option<Pending>,
    in_flight: Vec<InFlight>,
    head_since: Instant,
}

impl Spawner {
    /// Creates slot `slot`'s services (generation `generation`) on the run's `link` and starts
    /// its process with the run's prefix and root directory.
    pub fn spawn(
        &self,
        link: &Link,
        slot: usize,
        generation: u32,
    ) -> Result<WorkerHandle, SpawnError> {
        let node = &link.node;
        let service = |service: &'static str| {
            move |e: &dyn std::fmt::Debug| SpawnError::Service {
                slot,
                service,
                reason: format!("{e:?}"),
            }
        };
        let port = |port: &'static str| {
            move |e: &dyn std::fmt::Debug| SpawnError::Port {
                slot,
                port,
                reason: format!("{e:?}"),
            }
        };
        let jobs_name = ipc::service_name(&names::jobs_service(&self.run_id, slot, generation))?;
        let factory = node
            .service_builder(&jobs_name)
            .request_response::<[u8], [u8]>()
            .max_active_requests_per_client(ipc::MAX_ACTIVE_REQUESTS)
            .max_clients(1)
            .max_servers(1)
            .create()
            .map_err(|e| service("jobs")(&e))?;
        let client = factory
            .client_builder()
            .initial_max_slice_len(64 << 10)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| port("client")(&e))?;
        let wake_name = ipc::service_name(&names::wake_service(&self.run_id, slot, generation))?;
        let wake_factory = node
            .service_builder(&wake_name)
            .event()
            .create()
            .map_err(|e| service("wake")(&e))?;
        let wake = wake_factory
            .notifier_builder()
            .create()
            .map_err(|e| port("notifier")(&e))?;
        let core = self.cores[slot % self.cores.len()];
        let args = WorkerArgs {
            run_id: self.run_id.clone(),
            index: slot,
            generation,
            core: Some(core),
            parent: std::process::id(),
            ipc_prefix: link.prefix().to_string(),
        };
        let child = unix::worker_command(&self.exe)
            .args(&self.exe_args)
            .arg("worker")
            .args(args.to_args())
            .env(ipc::ROOT_ENV, link.root())
            .spawn()
            .map_err(|source| SpawnError::Process {
                slot,
                exe: self.exe.clone(),
                source,
            })?;
        let now = Instant::now();
        Ok(WorkerHandle {
            generation,
            pid: child.id(),
            start_failures: 0,
            retired: false,
            ready: false,
            child,
            factory,
            client,
            wake,
            _wake_factory: wake_factory,
            spawned: now,
            hello: None,
            in_flight: Vec::new(),
            head_since: now,
        })
    }
}

impl WorkerHandle {
    /// Whether it answered its hello (and takes jobs).
    pub fn is_ready(&self) -> bool {
        self.ready
    }

    /// The client port of its jobs service.
    pub fn client(&self) -> &JobsClient {
        &self.client
    }

    /// Requests sent and not answered.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    /// Whether its jobs server is up (the process created its side of the jobs service).
    fn server_up(&self) -> bool {
        self.factory.dynamic_config().number_of_servers() > 0
    }

    /// Sends a job request (described by `sent`) and remembers it.
    pub fn send_job(&mut self, req: &Request, sent: JobSent) -> Result<(), IpcError> {
        let pending = ipc::send_request(&self.client, req)?;
        if self.in_flight.is_empty() {
            self.head_since = Instant::now();
        }
        self.in_flight.push(InFlight {
            job: sent.job,
            attempt: sent.attempt,
            correlation_id: sent.correlation_id,
            sent_ns: sent.sent_ns,
            pending,
        });
        Ok(())
    }

    /// Tells the worker a request is waiting.
    pub fn wake(&self) {
        let _ = self.wake.notify();
    }

    /// Reads the worker's answers and checks its health.
    pub fn poll(
        &mut self,
        slot: usize,
        run_id: &str,
        limits: &Limits,
        dead_nodes: &[String],
    ) -> Polled {
        let mut polled = Polled {
            hello: None,
            completed: Vec::new(),
            fault: None,
        };
        let checked = self
            .poll_hello(slot, run_id, limits)
            .map(|h| polled.hello = h)
            .and_then(|()| self.poll_results(&mut polled.completed))
            .and_then(|()| self.check_health(slot, run_id, limits, dead_nodes));
        polled.fault = checked.err();
        polled
    }

    /// The hello handshake: sends the hello once the server is up, takes its answer.
    fn poll_hello(
        &mut self,
        slot: usize,
        run_id: &str,
        limits: &Limits,
    ) -> Result<Option<WorkerHello>, WorkerFault> {
        let mut ready = None;
        if let Some(p) = &self.hello {
            let got = match p.receive() {
                Ok(Some(resp)) => Some(decode::<Response>(resp.payload(), MAX_RESPONSE_BYTES)),
                Ok(None) => None,
                Err(e) => {
                    return Err(WorkerFault::HelloChannel {
                        reason: format!("{e:?}"),
                    })
                }
            };
            match got {
                Some(Ok(Response::Hello(h))) if h.index as usize == slot && h.pid == self.pid => {
                    self.hello = None;
                    self.ready = true;
                    self.start_failures = 0;
                    ready = Some(h);
                }
                Some(other) => return Err(WorkerFault::garbage(other, true)),
                None => {}
            }
        } else if !self.ready && self.server_up() {
            let hello = Request::Hello {
                run_id: run_id.to_string(),
                index: slot as u32,
            };
            self.hello = Some(ipc::send_request(&self.client, &hello)?);
            self.wake();
        }
        if !self.ready && self.spawned.elapsed() > limits.startup {
            return Err(WorkerFault::StartTimeout {
                limit: limits.startup,
            });
        }
        Ok(ready)
    }

    /// Takes every answer that arrived, in any order; anything but the answer to a request in
    /// flight is garbage.
    fn poll_results(&mut self, completed: &mut Vec<Completed>) -> Result<(), WorkerFault> {
        let mut i = 0;
        while i < self.in_flight.len() {
            let got = match self.in_flight[i].pending.receive() {
                Ok(Some(resp)) => Some(decode::<Response>(resp.payload(), MAX_RESPONSE_BYTES)),
                Ok(None) => None,
                Err(e) => {
                    return Err(WorkerFault::ResponseChannel {
                        reason: format!("{e:?}"),
                    })
                }
            };
            match got {
                None => i += 1,
                Some(Ok(Response::Result(r)))
                    if r.job_id == self.in_flight[i].job as u64
                        && r.attempt == self.in_flight[i].attempt
                        && r.correlation_id == self.in_flight[i].correlation_id =>
                {
                    let received_ns = ipc::monotonic_ns();
                    let f = self.in_flight.remove(i);
                    if i == 0 {
                        self.head_since = Instant::now();
                    }
                    completed.push(Completed {
                        job: f.job,
                        sent_ns: f.sent_ns,
                        response: r,
                        received_ns,
                    });
                }
                Some(other) => return Err(WorkerFault::garbage(other, false)),
            }
        }
        Ok(())
    }

    /// Process and node state, and the head job's time limit.
    fn check_health(
        &mut self,
        slot: usize,
        run_id: &str,
        limits: &Limits,
        dead_nodes: &[String],
    ) -> Result<(), WorkerFault> {
        match self.child.try_wait() {
            Ok(Some(status)) => return Err(WorkerFault::Exited(status)),
            Ok(None) => {}
            Err(e) => return Err(WorkerFault::Unwaitable(e)),
        }
        let name = ipc::worker_node_name(run_id, slot, self.generation);
        if dead_nodes.contains(&name) {
            return Err(WorkerFault::DeadNode);
        }
        if let Some(head) = self.in_flight.first() {
            if self.head_since.elapsed() > limits.job {
                return Err(WorkerFault::TimeLimit {
                    job: head.job,
                    seconds: limits.job.as_secs_f64(),
                });
            }
        }
        Ok(())
    }

    /// Kills and reaps the process; returns its unanswered jobs, each with whether it was
    /// running. The worker solves its requests in order: only the head was running, the rest
    /// never started.
    pub fn kill(&mut self) -> Vec<(usize, bool)> {
        unix::kill_and_reap(&mut self.child);
        self.hello = None;
        self.in_flight
            .drain(..)
            .enumerate()
            .map(|(i, f)| (f.job, i == 0))
            .collect()
    }

    /// Sends Shutdown if the worker is idle with its server up; whether it was sent.
    fn ask_to_stop(&self) -> bool {
        if self.in_flight.is_empty()
            && (self.ready || self.server_up())
            && ipc::send_request(&self.client, &Request::Shutdown).is_ok()
        {
            self.wake();
            return true;
        }
        false
    }
}

/// What a sent job request was (for the bookkeeping of its answer).
#[derive(Clone, Copy, Debug)]
pub struct JobSent {
    /// The job.
    pub job: usize,
    /// Its attempt.
    pub attempt: u32,
    /// The request's correlation id.
    pub correlation_id: u64,
    /// When it was sent (host monotonic clock, ns).
    pub sent_ns: u64,
}

/// Stops every worker: a Shutdown request to idle ones, SIGTERM to busy ones, SIGKILL to
/// whatever is still alive after a grace period; reaps them all.
pub fn shutdown(workers: &mut [WorkerHandle]) {
    // A worker still starting is not killed half-way through creating its iceoryx2 node (that
    // would leave files no dead-node cleanup recognises): wait until its server is up (or it
    // exited), then it gets Shutdown like an idle one.
    let settle = Instant::now() + Duration::from_secs(2);
    while Instant::now() < settle
        && workers.iter_mut().any(|w| {
            !w.ready && !w.retired && !w.server_up() && matches!(w.child.try_wait(), Ok(None))
        })
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    for w in workers.iter_mut() {
        // A retired worker was killed and reaped when it was given up: its pid may belong to
        // another process by now.
        if w.retired || w.ask_to_stop() {
            continue;
        }
        unix::terminate(w.pid);
    }
    let deadline = Instant::now() + Duration::from_secs(2);
    for w in workers.iter_mut() {
        unix::reap_by(&mut w.child, deadline);
    }
}
