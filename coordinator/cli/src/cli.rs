//! Command-line interface: the clap types only. `crate::commands` turns each into the
//! library's typed options (`smallgain::options`) and calls the library; `main` dispatches
//! and decides the exit code (`smallgain::exit`). Its doc comments are `--help` text, so some
//! fields and variants are documented by their `#[arg]` attributes only.
#![allow(missing_docs)]

use clap::{Parser, Subcommand, ValueEnum};
use smallgain_model::ControllerMethod;
use std::path::PathBuf;

/// `--method`: the controller method, overriding the case file's `[synthesis] method`.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    // Hooke-Jeeves search over the controller with the fixed-controller SDP inside (plain
    // comments here: doc comments would turn `--help` into its long form).
    #[value(alias = "sos")]
    Search,
    // The case file's controller, unchanged.
    Fixed,
    // The paper's relaxation (for comparison).
    Relaxation,
    // Counterexample-guided synthesis for dynamics that are not polynomial.
    Cegis,
}

impl From<Method> for ControllerMethod {
    fn from(m: Method) -> ControllerMethod {
        match m {
            Method::Search => ControllerMethod::Search,
            Method::Fixed => ControllerMethod::Fixed,
            Method::Relaxation => ControllerMethod::Relaxation,
            Method::Cegis => ControllerMethod::Cegis,
        }
    }
}

/// `run --classes`: how subsystems share certificates.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Classes {
    /// Subsystems with identical parameters share a certificate.
    Exact,
    /// Subsystems whose parameters lie in one box share a certificate valid on the box
    /// (exact classes where that is not sound for the case).
    Robust,
}

/// `export --to`: the file format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportTarget {
    Json,
    Matlab,
    Julia,
    Sympy,
    C,
}

/// smallgain — prove that a large network of noisy control systems satisfies a temporal
/// specification, and hand back the controller that does it.
#[derive(Parser, Debug)]
#[command(name = "smallgain", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Certify the whole network: classes of identical subsystems, per-class synthesis and
    /// verification on worker processes, the network bound; writes DIR/report.json.
    Run(RunArgs),
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Pull jobs of `run --nats` from a NATS JetStream server and solve them on local worker
    /// processes (one agent per host; stops cleanly on SIGTERM).
    Agent(AgentArgs),
    /// A worker process (spawned by `run`; not for direct use).
    #[command(hide = true)]
    Worker(WorkerArgs),
    /// Simulate the whole network under the report's controllers with the model's noise;
    /// compare the empirical probability (95% Clopper-Pearson) with the certified bound.
    /// Writes DIR/simulation.json, plots and DIR/report.md next to the report.
    Simulate(SimulateArgs),
    /// Re-check a report written by `run`: every number and flag is recomputed from the case
    /// and the printed certificates (re-parsed and re-proved) and compared. Trusts no stored
    /// verdict; exit 0 only if all holds, 4 if a claim fails or the case is another one, 6 if
    /// the case file it names cannot be read.
    Verify(VerifyArgs),
    /// Export a report's certificates and controllers for another tool: JSON, a MATLAB
    /// function, Julia DynamicPolynomials, sympy, or C (full precision).
    Export(ExportArgs),
    /// Validate a case file and print what it describes (nothing is solved).
    Check {
        /// The case file (TOML, see docs/case-format.md); default: the embedded room example.
        case: Option<PathBuf>,
    },
    /// Synthesise and verify a control sub-barrier certificate for one subsystem (or all).
    Csbc(CsbcArgs),
}

/// The hidden `smallgain worker`'s arguments (the words the pool writes:
/// `smallgain_worker::worker_args`).
#[derive(clap::Args, Debug, Clone)]
pub struct WorkerArgs {
    #[arg(long)]
    pub run_id: String,
    #[arg(long)]
    pub index: usize,
    #[arg(long, default_value_t = 0)]
    pub generation: u32,
    #[arg(long)]
    pub core: Option<usize>,
    #[arg(long)]
    pub parent: u32,
    #[arg(long)]
    pub ipc_prefix: String,
}

/// `smallgain simulate`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct SimulateArgs {
    /// The report (DIR/report.json).
    pub report: PathBuf,
    /// Number of runs.
    #[arg(long, default_value_t = 10_000)]
    pub runs: u64,
    /// Seed (results depend on it only, not on the thread count).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write DIR/tables.tex (the paper's Tables 1-2 layout, full precision).
    #[arg(long)]
    pub latex: bool,
    /// Stress test: simulate the certified model with every subsystem's internal inputs
    /// and uncertain parameters at the corner of W × D worst for its certificate, instead
    /// of its neighbours' outputs (default: the case's [simulation] model, if any).
    #[arg(long)]
    pub adversarial: bool,
}

/// `smallgain verify`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct VerifyArgs {
    /// The report (DIR/report.json).
    pub report: PathBuf,
    /// The case file to check against (default: the file the report names; its SHA-256
    /// must match the report's `case_sha256`).
    #[arg(long)]
    pub case: Option<PathBuf>,
    /// Check against the copy of the case embedded in the report (`case_source`, its hash
    /// checked) instead of a file; without it, a report whose case file cannot be read
    /// exits 6.
    #[arg(long, conflicts_with = "case")]
    pub embedded_case: bool,
}

/// `smallgain export`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct ExportArgs {
    /// The report (DIR/report.json).
    pub report: PathBuf,
    /// The target: json | matlab | julia | sympy | c.
    #[arg(long, value_enum)]
    pub to: ExportTarget,
    /// The file to write (default: DIR/certificate.{json,m,jl,py,c}).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// `smallgain csbc`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct CsbcArgs {
    /// The case file; default: the embedded room example (examples/room.toml).
    pub case: Option<PathBuf>,
    /// Subsystem index (0-based).
    #[arg(long, default_value_t = 0)]
    pub subsystem: usize,
    /// Every subsystem of the network, one after another.
    #[arg(long, conflicts_with = "subsystem")]
    pub all: bool,
    /// Override the controller method: search (alias sos) | fixed | relaxation | cegis.
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Print JSON (schema: docs/csbc-schema.md) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Certificate forms to try, comma-separated, cheapest first: tube, exp, sos, grid
    /// (`--forms sos`: the paper's method alone). Overrides `[synthesis] forms`; default: all.
    #[arg(long, value_name = "LIST")]
    pub forms: Option<String>,
}

/// `smallgain run`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// The case file; default: the embedded room network (examples/room.toml).
    pub case: Option<PathBuf>,
    /// Output directory for report.json.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Override the controller method: search (alias sos) | fixed | relaxation | cegis.
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Rounds of the small-gain loop: when the cycle condition fails, re-solve the classes
    /// on the critical cycle with a tighter gain budget (0: never).
    #[arg(long, default_value_t = smallgain::gain_loop::DEFAULT_ROUNDS)]
    pub gain_rounds: usize,
    /// Certificate forms to try, comma-separated, cheapest first: tube, exp, sos, grid (`--forms
    /// sos`: the paper's method alone). Overrides `[synthesis] forms`; default: all.
    #[arg(long, value_name = "LIST")]
    pub forms: Option<String>,
    /// How subsystems share certificates: robust (default: subsystems whose parameters lie in
    /// one box share a certificate proved for the whole box, where that is sound for the
    /// case; exact otherwise, with a note) | exact (identical parameters only).
    #[arg(long, value_enum, default_value_t = Classes::Robust)]
    pub classes: Classes,
    /// Robust classes: at most this many parameter boxes.
    #[arg(long, default_value_t = 64)]
    pub max_boxes: usize,
    #[command(flatten)]
    pub runtime: RuntimeArgs,
    /// Also write plots next to the report (the certificate B(x), trajectories of the
    /// network and of one subsystem, P(violation) versus horizon and network size, per-worker
    /// throughput).
    #[arg(long)]
    pub plots: bool,
    /// Subsystems drawn in the network trajectory plot (spread over the network).
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub plot_subsystems: usize,
    /// Also write DIR/tables.tex (the paper's Tables 1-2 layout, full precision).
    #[arg(long)]
    pub latex: bool,
    /// Exit 5 when the proved P(satisfy) is below P (overrides the case's `require = P`).
    #[arg(long, value_name = "P", value_parser = probability)]
    pub require: Option<f64>,
    /// After the run, say which condition binds and try a few changes (barrier degree,
    /// horizon, state set) on one representative class, with the bound each gives (also done,
    /// briefly, when the bound is trivial).
    #[arg(long, conflicts_with = "no_diagnose")]
    pub diagnose: bool,
    /// Never diagnose, not even when the bound is trivial (no extra solves).
    #[arg(long)]
    pub no_diagnose: bool,
    /// Time budget of the synthesis in seconds: every class gets a first, cheap pass; further
    /// passes (the exponential barrier, the degree ladder) go to the classes that dominate the
    /// bound, and none starts after the budget (running jobs finish). Overrides `[synthesis]
    /// budget`; default 60.
    #[arg(long, value_name = "SECONDS")]
    pub budget: Option<f64>,
}

/// A probability in [0, 1] (`--require`).
fn probability(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(format!("expected a probability in [0, 1], found `{s}`")),
    }
}

/// How `run` executes its jobs.
#[derive(clap::Args, Debug, Clone)]
pub struct RuntimeArgs {
    /// Worker processes (default: available cores), worker k pinned to core k.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Solve on this thread instead of worker processes (debugging).
    #[arg(long, conflicts_with = "workers")]
    pub in_process: bool,
    /// Result cache directory: results keyed by content hash survive runs (`nats`: the
    /// JetStream KV bucket of the `--nats` server, shared by every host).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Solve on agents of other hosts through this NATS JetStream server (`smallgain agent`
    /// on each host) instead of local worker processes.
    #[arg(long, value_name = "URL", conflicts_with_all = ["workers", "in_process"])]
    pub nats: Option<String>,
    /// The run's namespace on the NATS server (its streams and subjects; agents must use the
    /// same).
    #[arg(long, value_name = "NS", default_value = "smallgain")]
    pub nats_namespace: String,
    /// Wall-clock limit of one job on a worker, seconds (a worker past it is replaced).
    #[arg(long, default_value_t = 600.0)]
    pub job_timeout: f64,
    /// Tries per job before it is reported failed.
    #[arg(long, default_value_t = 3)]
    pub max_attempts: u32,
}

/// `smallgain agent`'s arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct AgentArgs {
    /// The NATS server URL(s), comma-separated (`nats://user:password@host:4222`, or the
    /// credentials in SMALLGAIN_NATS_USER / SMALLGAIN_NATS_PASSWORD).
    #[arg(long, value_name = "URL")]
    pub nats: String,
    /// The run namespace (as given to `run --nats-namespace`).
    #[arg(long, value_name = "NS", default_value = "smallgain")]
    pub namespace: String,
    /// Local worker processes (default: available cores), worker k pinned to core k.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Seconds without an ack or a progress heartbeat before the server redelivers a job
    /// (applied when the agents' consumer is created).
    #[arg(long, default_value_t = 30.0)]
    pub ack_wait: f64,
    /// Deliveries of a job before it is reported failed (applied likewise).
    #[arg(long, default_value_t = 3)]
    pub max_deliver: u32,
    /// Wall-clock limit of one job on a local worker, seconds.
    #[arg(long, default_value_t = 600.0)]
    pub job_timeout: f64,
}

/// Benchmarks.
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Throughput of 1..N worker processes on the same job set: the scaling table.
    Workers {
        /// The case file; default: the embedded room network.
        case: Option<PathBuf>,
        /// Override the controller method: search | fixed | relaxation.
        #[arg(long, value_enum)]
        method: Option<Method>,
        /// Largest worker count (default: available cores).
        #[arg(long)]
        max_workers: Option<usize>,
        /// Also time the in-process executor (the overhead baseline).
        #[arg(long)]
        in_process: bool,
    },
}
