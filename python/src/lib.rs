//! `smallgain._native`: the Python extension behind `import smallgain` (the pure-Python package
//! in `python/smallgain/` wraps it). Every function calls the same library code as the
//! `smallgain` command line (`smallgain::commands`, `smallgain::pipeline`, the case reader,
//! the report loader, the simulator); nothing runs the binary. Structured answers cross as JSON
//! text (the report's own schema) or numpy arrays.
//!
//! Errors become the package's exceptions: located input errors (FILE:LINE:COL) `CaseError`,
//! a failed re-check `Unverified`, no certificate `NoCertificate`, anything else `Error`; a
//! Rust panic is caught at the boundary and becomes `InternalError`, never a crash of the
//! interpreter.

// Feature pins (python/Cargo.toml): dependencies for their features only.
use bitflags as _;
use num_rational as _;
use zerocopy as _;

mod arrays;
mod case;
mod run;

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    smallgain,
    Error,
    PyException,
    "Base class of smallgain's errors."
);
pyo3::create_exception!(
    smallgain,
    CaseError,
    Error,
    "Rejected input: a case or report that does not read; the message locates it (FILE:LINE:COL)."
);
pyo3::create_exception!(
    smallgain,
    NoCertificate,
    Error,
    "No certificate was found (the bound is the trivial one)."
);
pyo3::create_exception!(
    smallgain,
    Unverified,
    Error,
    "A certificate or a report failed verification, or simulation contradicts a certified bound."
);
pyo3::create_exception!(
    smallgain,
    InternalError,
    Error,
    "A bug in smallgain (a panic caught at the Python boundary, or an internal failure)."
);

/// Runs `f`, turning a panic into `InternalError` (the interpreter keeps running).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            Err(InternalError::new_err(format!("internal error: {what}")))
        }
    }
}

/// An `anyhow` error of a command: located bad input is `CaseError`, the rest `Error`.
pub(crate) fn command_error(e: anyhow::Error) -> PyErr {
    if e.is::<smallgain::case_input::BadInput>() {
        CaseError::new_err(e.to_string())
    } else {
        Error::new_err(format!("{e:#}"))
    }
}

/// The worker process's entry point when the host is the Python interpreter: `argv` is
/// `["worker", "--run-id", …]`, the arguments the pool gives its worker program. Returns the
/// worker's exit code.
#[pyfunction]
fn _worker_main(py: Python<'_>, argv: Vec<String>) -> PyResult<u8> {
    let mut words = argv.into_iter();
    if words.next().as_deref() != Some("worker") {
        return Err(CaseError::new_err("expected the `worker` subcommand"));
    }
    let args = smallgain::runtime::worker_main::WorkerArgs::parse(words)
        .map_err(|e| CaseError::new_err(e.to_string()))?;
    py.detach(|| {
        guard(|| {
            let code = smallgain::commands::worker::worker(args)
                .map_err(|e| Error::new_err(e.to_string()))?;
            Ok(exit_code_number(code))
        })
    })
}

/// The number behind an `ExitCode` (the standard library shows it only through comparison).
fn exit_code_number(code: std::process::ExitCode) -> u8 {
    (0..=u8::MAX)
        .find(|&c| std::process::ExitCode::from(c) == code)
        .unwrap_or(1)
}

/// Panics inside [`guard`], for the test that a panic becomes `InternalError` and the
/// interpreter goes on.
#[pyfunction]
fn _panic_for_tests() -> PyResult<()> {
    guard(|| panic!("a deliberate panic"))
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("CaseError", py.get_type::<CaseError>())?;
    m.add("NoCertificate", py.get_type::<NoCertificate>())?;
    m.add("Unverified", py.get_type::<Unverified>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(_worker_main, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(case::parse_case, m)?)?;
    m.add_function(wrap_pyfunction!(case::check_case, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_case, m)?)?;
    m.add_function(wrap_pyfunction!(run::verify_report, m)?)?;
    m.add_function(wrap_pyfunction!(run::load_report, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::eval_expr, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::simulate, m)?)?;
    Ok(())
}
