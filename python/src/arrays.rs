//! numpy in, numpy out: a printed polynomial (a certificate's `B` or `u`) evaluated over
//! arrays by the library's expression evaluator, and the closed-loop Monte Carlo of a safety
//! report with its trajectories as arrays and the Clopper–Pearson interval.

use crate::{guard, CaseError, Error, Unverified};
use numpy::ndarray::{Array1, Array3};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use smallgain::evidence::{controllers, summarise};
use smallgain::report::load::{load_report, representative};
use smallgain_poly::parse_expr;
use smallgain_simulate::{monte_carlo, ClosedLoop, InitialSampler, SafetyMonitor, Settings};
use std::collections::HashMap;
use std::path::PathBuf;

/// Evaluates expression `text` at every point `k`: `names[j]` has value `columns[j][k]` (all
/// columns of one length), other symbols from `constants`. An unknown symbol or a division by
/// zero raises `CaseError`.
#[pyfunction]
pub(crate) fn eval_expr<'py>(
    py: Python<'py>,
    text: &str,
    names: Vec<String>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    constants: HashMap<String, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let views: Vec<_> = columns.iter().map(|c| c.as_array()).collect();
    let out = guard(|| {
        if names.len() != views.len() {
            return Err(CaseError::new_err(format!(
                "{} names for {} columns",
                names.len(),
                views.len()
            )));
        }
        let n = views.first().map_or(1, |v| v.len());
        if views.iter().any(|v| v.len() != n) {
            return Err(CaseError::new_err("columns of different lengths"));
        }
        let e = parse_expr(text).map_err(|e| CaseError::new_err(format!("`{text}`: {e}")))?;
        (0..n)
            .map(|k| {
                let lookup = |s: &str| {
                    names
                        .iter()
                        .position(|x| x == s)
                        .map(|j| views[j][k])
                        .or_else(|| constants.get(s).copied())
                };
                e.eval(&lookup)
                    .map_err(|e| CaseError::new_err(format!("`{text}`: {e}")))
            })
            .collect::<PyResult<Vec<f64>>>()
    })?;
    Ok(Array1::from(out).into_pyarray(py))
}

/// `smallgain simulate`'s Monte Carlo on a safety report: `runs` closed-loop runs of the whole
/// network under the report's controllers (seeded by `seed` only), the first `record` runs of
/// the representative subsystem recorded. Returns a dict: `trajectories` (record, T_d + 1,
/// states), `first_violation` (T_d + 1,), the counts, `ci95` and the certified bound. A
/// report that does not read raises `CaseError`; an empirical interval entirely below the
/// certified bound (a soundness alarm) raises `Unverified`.
#[pyfunction]
#[pyo3(signature = (path, runs, seed, record=10, threads=None))]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    path: PathBuf,
    runs: u64,
    seed: u64,
    record: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    if runs == 0 {
        return Err(CaseError::new_err(
            "runs: expected a positive number of runs, found 0",
        ));
    }
    let (l, out, notes) = py.detach(|| {
        guard(|| {
            let l = load_report(&path).map_err(|e| CaseError::new_err(e.to_string()))?;
            if l.case.spec.is_some() {
                return Err(CaseError::new_err(format!(
                    "{}: a spec report; simulate it with the CLI (`smallgain simulate`)",
                    path.display()
                )));
            }
            let fail =
                |e: &dyn std::fmt::Display| CaseError::new_err(format!("{}: {e}", path.display()));
            let (ctl, notes) = controllers(&l).map_err(|e| fail(&e))?;
            let net = ClosedLoop::from_case(&l.case).map_err(|e| fail(&e))?;
            let params = net.parameters.clone();
            let mon = SafetyMonitor::from_case(&l.case, &net.parameter_names, params.clone())
                .map_err(|e| fail(&e))?;
            let init = InitialSampler::from_case(&l.case, &net.parameter_names, params)
                .map_err(|e| fail(&e))?;
            let settings = Settings {
                runs,
                seed,
                record_subsystem: representative(&l),
                record_runs: record,
                threads,
            };
            let out = monte_carlo(&net, &ctl, &mon, &init, &settings).map_err(|e| fail(&e))?;
            Ok((l, out, notes))
        })
    })?;
    let s = summarise(&l, &out, seed, notes);
    if s.soundness_alarm {
        return Err(Unverified::new_err(format!(
            "SOUNDNESS ALARM: the empirical 95% interval [{:.6}, {:.6}] lies entirely below the \
             certified lower bound {:.6}",
            s.ci95.0, s.ci95.1, s.certified_lower_bound
        )));
    }
    let steps = l.case.safety.horizon as usize + 1;
    let dim = l.case.subsystem.states.len();
    let flat: Vec<f64> = out
        .trajectories
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
    let traj = Array3::from_shape_vec((out.trajectories.len(), steps, dim), flat)
        .map_err(|e| Error::new_err(format!("trajectories: {e}")))?;
    let d = PyDict::new(py);
    d.set_item("trajectories", traj.into_pyarray(py))?;
    d.set_item(
        "first_violation",
        Array1::from(out.first_violation.clone()).into_pyarray(py),
    )?;
    d.set_item("runs", out.runs)?;
    d.set_item("satisfied", out.satisfied)?;
    d.set_item("outside_state_set", out.outside_state_set)?;
    d.set_item("empirical", s.empirical)?;
    d.set_item("ci95", s.ci95)?;
    d.set_item("certified_lower_bound", s.certified_lower_bound)?;
    d.set_item("recorded_subsystem", representative(&l))?;
    d.set_item("states", l.case.subsystem.states.clone())?;
    d.set_item("seconds", out.seconds)?;
    d.set_item("method", s.method)?;
    Ok(d)
}
