//! The JSON export (`smallgain-export/1`): every class's certificate as text and as terms
//! (coefficient and exponents per state), with the centring and the tube box, and the
//! subsystem → class map, for tools that read JSON. `/1` added `class_of`.

use super::{terms, Export, Form};
use serde::{Deserialize, Serialize};

/// Schema id of the JSON export.
pub const SCHEMA: &str = "smallgain-export/1";

/// The JSON export's top level.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportFile {
    /// [`SCHEMA`].
    pub schema: String,
    /// The case's name.
    pub name: String,
    /// The report's case file as shown.
    pub case: String,
    /// State names: `x[k]` is `states[k]`.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// One entry per class.
    pub classes: Vec<ClassExport>,
    /// `class_of[i]`: the class (index into `classes`) of subsystem `i`.
    pub class_of: Vec<usize>,
}

/// A polynomial: its text and its terms.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolyExport {
    /// The text as printed in the report (full precision).
    pub text: String,
    /// `(coefficient, exponent of every state)`.
    pub terms: Vec<(f64, Vec<u32>)>,
}

/// The affine map of one state into the barrier's coordinates: `z = (x − centre)/half_width`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisExport {
    /// The state.
    pub state: String,
    /// `c`.
    pub centre: f64,
    /// `h`.
    pub half_width: f64,
}

/// One class.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassExport {
    /// The class index.
    pub class: usize,
    /// `sos`, `cegis`, `tube`, `exp` (then `barrier` is the exponent `q` of `B = exp(q)`), `grid`
    /// (then `grid` is the table, `barrier` null), or
    /// `none` (no verified certificate).
    pub form: String,
    /// Why there is no certificate (`form = none`).
    pub missing: Option<String>,
    /// Members of the class.
    pub members: usize,
    /// The barrier's coordinates (empty: user units).
    pub centring: Vec<AxisExport>,
    /// The barrier in its coordinates (`null` for a tube).
    pub barrier: Option<PolyExport>,
    /// `η` and `β` (`null` for a tube).
    pub eta_beta: Option<(f64, f64)>,
    /// The controller per input, in user units.
    pub controller: Vec<PolyExport>,
    /// The tube's invariant box `(state, lo, hi)`.
    pub tube: Option<Vec<(String, f64, f64)>>,
    /// The grid form's table (`form = grid`): cuts per state and `log10 B_k(cell)` per step,
    /// as in report.json (docs/report-schema.md).
    pub grid: Option<smallgain_barrier::forms::grid::GridTable>,
}

fn poly(p: &smallgain_poly::Poly, text: &str, states: &[String]) -> PolyExport {
    PolyExport {
        text: text.to_string(),
        terms: terms(p, states)
            .into_iter()
            .map(|(c, pows)| {
                let mut e = vec![0; states.len()];
                for (k, p) in pows {
                    e[k] = p;
                }
                (c, e)
            })
            .collect(),
    }
}

/// The JSON export's structure.
pub fn file(e: &Export) -> ExportFile {
    let classes = e
        .classes
        .iter()
        .enumerate()
        .map(|(k, c)| match c {
            Ok(c) => ClassExport {
                class: k,
                form: c.form.word().into(),
                missing: None,
                members: c.members,
                centring: c
                    .centring
                    .iter()
                    .map(|a| AxisExport {
                        state: a.state.clone(),
                        centre: a.centre,
                        half_width: a.half_width,
                    })
                    .collect(),
                barrier: match (&c.barrier, &c.barrier_text) {
                    (Some(p), Some(t)) => Some(poly(p, t, &e.states)),
                    _ => None,
                },
                eta_beta: (c.form != Form::Tube && c.form != Form::Grid).then_some(c.eta_beta),
                controller: c
                    .controller
                    .iter()
                    .zip(&c.controller_text)
                    .map(|(p, t)| poly(p, t, &e.states))
                    .collect(),
                tube: c.tube.clone(),
                grid: c.grid.clone(),
            },
            Err((members, why)) => ClassExport {
                class: k,
                form: "none".into(),
                missing: Some(why.clone()),
                members: *members,
                centring: Vec::new(),
                barrier: None,
                eta_beta: None,
                controller: Vec::new(),
                tube: None,
                grid: None,
            },
        })
        .collect();
    ExportFile {
        schema: SCHEMA.into(),
        name: e.name.clone(),
        case: e.case.clone(),
        states: e.states.clone(),
        inputs: e.inputs.clone(),
        classes,
        class_of: e.class_of.clone(),
    }
}

/// The JSON text.
pub fn write(e: &Export) -> String {
    serde_json::to_string_pretty(&file(e)).unwrap_or_else(|_| "{}".into()) + "\n"
}
