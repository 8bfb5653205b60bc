//! `Case.run`, `Report.verify` and reading a report back: `smallgain run` and `smallgain
//! verify` through their library functions (`smallgain::commands`), with the worker processes
//! started from the interpreter (the pool's worker program) and the host's progress observer.
//! The options are the library's typed ones (`smallgain::options`), built here from what
//! Python passes: no command line is parsed.

use crate::case::summary;
use crate::{command_error, guard, CaseError};
use pyo3::prelude::*;
use serde::Deserialize;
use serde_json::json;
use smallgain::options::{
    positive_seconds, ExecutorChoice, RunOptions as Options, RuntimeOptions, VerifyAgainst,
};
use smallgain::pipeline::Host;
use smallgain::report::load::{class_of, load_report as load, representative};
use smallgain::runtime::WorkerProgram;
use smallgain_barrier::forms::parse_forms;
use smallgain_barrier::SynthesisOutcome;
use smallgain_model::ControllerMethod;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What `Case.run` passes (as JSON): the `smallgain run` flags.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RunOptions {
    /// `--out`.
    out: PathBuf,
    /// `--workers`.
    workers: Option<usize>,
    /// `--in-process`.
    in_process: bool,
    /// `--cache`.
    cache: Option<PathBuf>,
    /// `--method`.
    method: Option<String>,
    /// `--gain-rounds`.
    gain_rounds: Option<usize>,
    /// `--plots`.
    plots: bool,
    /// `--job-timeout`.
    job_timeout: Option<f64>,
    /// The worker program and its leading arguments (the interpreter, `-c`, the entry line).
    worker_program: Option<Vec<String>>,
    /// `--forms`.
    forms: Option<String>,
}

/// `method`'s value (as `--method` spells it, any case).
fn method(m: &str) -> PyResult<ControllerMethod> {
    Ok(match m.to_ascii_lowercase().as_str() {
        "search" | "sos" => ControllerMethod::Search,
        "fixed" => ControllerMethod::Fixed,
        "relaxation" => ControllerMethod::Relaxation,
        "cegis" => ControllerMethod::Cegis,
        _ => {
            return Err(CaseError::new_err(format!(
                "method: expected one of search, fixed, relaxation, cegis, found `{m}`"
            )))
        }
    })
}

/// Where the jobs run: in-process, or `workers` worker processes (at least 1).
fn executor(o: &RunOptions) -> PyResult<ExecutorChoice> {
    if o.in_process {
        return Ok(ExecutorChoice::InProcess);
    }
    o.workers
        .map(|w| {
            NonZeroUsize::new(w).ok_or_else(|| CaseError::new_err("workers: expected at least 1"))
        })
        .transpose()
        .map(ExecutorChoice::Workers)
}

fn run_args(case: &Path, o: RunOptions, progress: Option<Py<PyAny>>) -> PyResult<Options> {
    let method = o.method.as_deref().map(method).transpose()?;
    let forms = o
        .forms
        .as_deref()
        .map(|l| parse_forms(l).map_err(|e| CaseError::new_err(format!("forms: {e}"))))
        .transpose()?;
    let executor = executor(&o)?;
    let job_timeout = match o.job_timeout {
        Some(t) => positive_seconds(t).ok_or_else(|| {
            CaseError::new_err("job_timeout: expected a positive number of seconds")
        })?,
        None => smallgain::options::DEFAULT_JOB_TIMEOUT,
    };
    let worker_program = match o.worker_program {
        Some(mut v) if !v.is_empty() => {
            let program = PathBuf::from(v.remove(0));
            Some(WorkerProgram {
                program,
                args: v.into_iter().map(Into::into).collect(),
            })
        }
        _ => None,
    };
    let progress = progress.map(|cb| {
        Arc::new(move |done: usize, total: usize| {
            Python::attach(|py| {
                if let Err(e) = cb.call1(py, (done, total)) {
                    e.print(py);
                }
            })
        }) as Arc<dyn Fn(usize, usize) + Send + Sync>
    });
    let mut options = Options::new(Some(case.to_path_buf()), o.out);
    options.method = method;
    options.forms = forms;
    options.gain_rounds = o
        .gain_rounds
        .unwrap_or(smallgain::gain_loop::DEFAULT_ROUNDS);
    options.plots = o.plots;
    options.runtime = RuntimeOptions {
        executor,
        cache: o.cache.map(smallgain::options::CacheChoice::Dir),
        job_timeout,
        host: Host {
            worker_program,
            progress,
        },
        ..RuntimeOptions::default()
    };
    Ok(options)
}

/// `smallgain run CASE` with the options (JSON, see `RunOptions`); `progress(done, total)` is
/// called as jobs finish. Returns the run's exit code (its `Outcome`) and the report's path.
/// Bad input raises `CaseError`.
#[pyfunction]
#[pyo3(signature = (case_path, options, progress=None))]
pub(crate) fn run_case(
    py: Python<'_>,
    case_path: PathBuf,
    options: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<(u8, String)> {
    let o: RunOptions = serde_json::from_str(options)
        .map_err(|e| CaseError::new_err(format!("run options: {e}")))?;
    let args = run_args(&case_path, o, progress)?;
    let file = args.out.join("report.json");
    let outcome =
        py.detach(|| guard(|| smallgain::commands::run::run(&args).map_err(command_error)))?;
    Ok((outcome.code(), file.display().to_string()))
}

/// `smallgain verify REPORT [--case CASE | --embedded-case]`: re-proves the report from
/// scratch. Returns the exit code (0 all holds, 4 a check failed or the case is another one, 2
/// the report does not read, 6 the case file it names cannot be read).
#[pyfunction]
#[pyo3(signature = (path, case=None, embedded_case=false))]
pub(crate) fn verify_report(
    py: Python<'_>,
    path: PathBuf,
    case: Option<PathBuf>,
    embedded_case: bool,
) -> PyResult<u8> {
    py.detach(|| {
        guard(|| {
            let against = match (case, embedded_case) {
                (Some(c), false) => VerifyAgainst::File(c),
                (None, true) => VerifyAgainst::Embedded,
                (None, false) => VerifyAgainst::NamedFile,
                (Some(_), true) => {
                    return Err(CaseError::new_err(
                        "case and embedded_case: give one of them, not both",
                    ))
                }
            };
            smallgain::commands::verify::verify_report(&path, &against)
                .map(|o| o.code())
                .map_err(command_error)
        })
    })
}

/// Reads a report back as `smallgain simulate` does (the typed schema, its case, the classes
/// recomputed and compared). Returns JSON: the case summary, the kind, the bound, and per
/// class its members and certificate (texts and numbers) or why it has none. A report that
/// does not read raises `CaseError`.
#[pyfunction]
pub(crate) fn load_report(path: PathBuf) -> PyResult<String> {
    guard(|| {
        let l = load(&path).map_err(|e| CaseError::new_err(e.to_string()))?;
        let classes: Vec<serde_json::Value> = l
            .classes
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let mut v = json!({
                    "key": c.key,
                    "representative": c.representative,
                    "members": c.members,
                });
                if let Some(r) = l.reports.get(k) {
                    v["outcome"] = outcome_json(&r.outcome);
                }
                v
            })
            .collect();
        let kind = if l.case.spec.is_some() {
            "spec"
        } else {
            "safety"
        };
        Ok(json!({
            "kind": kind,
            "case": summary(&l.case),
            "lower_bound": l.report.lower_bound(),
            "classes": classes,
            "class_of": class_of(&l.classes, l.case.network.count),
            "representative": representative(&l),
        })
        .to_string())
    })
}

fn outcome_json(o: &SynthesisOutcome) -> serde_json::Value {
    // What the form is: a polynomial barrier (`barrier`, `η`, `β`, `α`, gain), the exponential
    // barrier `B = exp(q)` (`exponent` q, `η` and `β = 1` of B), or a tube (its box, radius and
    // tail; no barrier).
    let cert = |c: &smallgain_barrier::Certificate| {
        use smallgain_barrier::CertificateMethod as M;
        let mut v = json!({
            "form": c.method.to_string(),
            "subsystem": c.subsystem,
            "controller": c.controller_text,
            "bound": c.bound.value,
        });
        let extra = match c.method {
            M::Sos | M::Cegis => json!({
                "barrier": c.barrier_text, "eta": c.eta, "beta": c.beta, "alpha": c.alpha,
                "gain": c.gain,
            }),
            M::Exp => {
                json!({"exponent": c.barrier_text, "eta": c.eta, "beta": 1.0, "gain": c.gain})
            }
            M::Tube => match &c.tube {
                Some(t) => json!({"tube": t.tube, "radius": t.radius, "tail": t.tail}),
                None => json!({}),
            },
            M::Grid => match &c.grid {
                Some(g) => json!({
                    "states": g.states, "cuts": g.cuts, "horizon": g.horizon,
                    "log10_b": g.log10_b, "log10_bound": g.log10_bound,
                }),
                None => json!({}),
            },
        };
        if let (Some(o), Some(e)) = (v.as_object_mut(), extra.as_object()) {
            o.extend(e.clone());
        }
        v
    };
    match o {
        SynthesisOutcome::Verified { certificate } => {
            json!({"status": "verified", "certificate": cert(certificate)})
        }
        SynthesisOutcome::Unverified {
            certificate,
            reason,
        } => json!({"status": "unverified", "reason": reason, "certificate": cert(certificate)}),
        SynthesisOutcome::NoCertificate { reason } => {
            json!({"status": "no_certificate", "reason": reason})
        }
    }
}
