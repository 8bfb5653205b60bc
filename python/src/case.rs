//! Reading and checking a case from Python: the case-file reader of the CLI
//! (`smallgain_model::case_file`), its located errors as `CaseError`, and a JSON summary of
//! what the case describes (what `smallgain check` prints, as data).

use crate::{guard, CaseError};
use pyo3::prelude::*;
use serde_json::{json, Value};
use smallgain_barrier::{ProblemError, SubsystemJob, SynthesisSettings};
use smallgain_model::{case_file, BoxSet, Case, Quantifier};

/// A box as `{variable: [lo, hi]}`.
fn box_json(b: &BoxSet) -> Value {
    b.bounds
        .iter()
        .map(|(v, i)| (v.clone(), json!([i.lo, i.hi])))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// What the case describes, as JSON data.
pub(crate) fn summary(case: &Case) -> Value {
    let t = &case.subsystem;
    let regions: Vec<Value> = case
        .regions
        .iter()
        .map(|r| {
            json!({
                "name": r.name,
                "quantifier": match r.quantifier { Quantifier::All => "all", Quantifier::Any => "any" },
                "boxes": r.set.boxes.iter().map(box_json).collect::<Vec<_>>(),
            })
        })
        .collect();
    let task = match &case.spec {
        Some(sp) => json!({"kind": "spec", "source": sp.source, "horizon": sp.horizon,
                           "initial": sp.initial}),
        None => json!({"kind": "safety", "initial": case.safety.initial,
                       "unsafe": case.safety.unsafe_regions, "horizon": case.safety.horizon}),
    };
    json!({
        "name": case.name,
        "count": case.network.count,
        "topology": case.network.topology.to_string(),
        "states": t.states,
        "inputs": t.inputs,
        "internal_inputs": t.internal_inputs,
        "parameters": t.parameters,
        "noise": t.noise.iter().map(|n| n.0.clone()).collect::<Vec<_>>(),
        "dynamics": t.dynamics_text,
        "state_set": t.state_set.boxes.iter().map(box_json).collect::<Vec<_>>(),
        "input_set": box_json(&t.input_set),
        "regions": regions,
        "task": task,
    })
}

/// Parses case text (`name` is the file name its errors show).
pub(crate) fn parse(text: &str, name: &str) -> PyResult<Case> {
    case_file::parse(text, name).map_err(|e| CaseError::new_err(e.to_string()))
}

/// Parses and validates case text; returns its summary as JSON text. Raises `CaseError` with
/// the location of what is wrong.
#[pyfunction]
pub(crate) fn parse_case(text: &str, name: &str) -> PyResult<String> {
    guard(|| Ok(summary(&parse(text, name)?).to_string()))
}

/// `smallgain check` as data: the summary, plus every subsystem's problem built (as the CLI's
/// `check` does: polynomiality unless CEGIS, the sets). Notes (an infeasible subsystem) are
/// returned under `notes`; a problem that cannot be built raises `CaseError`.
#[pyfunction]
pub(crate) fn check_case(text: &str, name: &str) -> PyResult<String> {
    guard(|| {
        let case = parse(text, name)?;
        let st = SynthesisSettings {
            method: case.synthesis.method,
            ..SynthesisSettings::default()
        };
        let mut notes = Vec::new();
        for i in 0..case.network.count.min(1000) {
            if let Err(e) = SubsystemJob::from_case(&case, i, &st).problem() {
                if let ProblemError::Infeasible(why) = &e {
                    notes.push(format!("subsystem {i}: {why}"));
                    break;
                }
                return Err(CaseError::new_err(format!("{name}: subsystem {i}: {e}")));
            }
        }
        let mut s = summary(&case);
        s["notes"] = json!(notes);
        Ok(s.to_string())
    })
}
