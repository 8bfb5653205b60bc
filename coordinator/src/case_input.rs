//! The case a command works on: the case file (or the embedded room example), its text (kept
//! in report.json as `case_source`), the name it is shown under, and the synthesis settings
//! with the `--method` override.

use smallgain_barrier::forms::Form;
use smallgain_barrier::synthesis::Effort;
use smallgain_barrier::{ProblemError, SubsystemJob, SynthesisSettings};
use smallgain_model::{case_file, Case, ControllerMethod};
use std::path::Path;

/// The embedded default case: the paper's room network.
pub const EMBEDDED_ROOM: &str = include_str!("../../examples/room.toml");
/// Its display name.
pub const EMBEDDED_NAME: &str = "<embedded examples/room.toml>";

/// Rejected input: the message (file:line:column, key, what was expected) is printed as
/// `error: …` and the command exits 2 (`main` recognises it in an `anyhow::Error`).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

impl BadInput {
    /// Bad input with this message.
    pub fn new(msg: impl std::fmt::Display) -> BadInput {
        BadInput(msg.to_string())
    }
}

/// Loads the case at `path`, or the embedded room example.
pub fn load(path: Option<&Path>) -> Result<Case, BadInput> {
    match path {
        Some(p) => case_file::load(p),
        None => case_file::parse(EMBEDDED_ROOM, EMBEDDED_NAME),
    }
    .map_err(BadInput::new)
}

/// The name a case is shown under (its path, or the embedded example's name).
pub fn shown(path: Option<&Path>) -> String {
    path.map(|p| p.display().to_string())
        .unwrap_or_else(|| EMBEDDED_NAME.to_string())
}

/// A loaded case with everything a run needs to report it.
pub struct CaseInput {
    /// The case.
    pub case: Case,
    /// The classes of identical subsystems, grouped once here for the whole command.
    pub classes: Vec<smallgain_compose::Class>,
    /// Synthesis settings (the case's, with the `--method` override).
    pub settings: SynthesisSettings,
    /// The name it is shown under.
    pub shown: String,
    /// The path it was loaded from (`None`: the embedded example).
    pub path: Option<std::path::PathBuf>,
}

impl CaseInput {
    /// The case file's text, for the report's `case_source` (read again: the case was parsed
    /// from it a moment ago).
    pub fn source(&self) -> anyhow::Result<String> {
        match &self.path {
            Some(p) => smallgain_model::files::read_text(p)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display())),
            None => Ok(EMBEDDED_ROOM.to_string()),
        }
    }
}

/// The case and its synthesis settings (with an optional `--method` override).
pub fn load_with_settings(
    path: Option<&Path>,
    method: Option<ControllerMethod>,
) -> Result<CaseInput, BadInput> {
    let case = load(path)?;
    let settings = settings_for(&case, method);
    let classes = network_classes(&case, path)?;
    validate_classes(&case, &classes, &settings, path)?;
    Ok(CaseInput {
        case,
        classes,
        settings,
        shown: shown(path),
        path: path.map(Path::to_path_buf),
    })
}

/// Settings from the case file's synthesis section, with an optional method override.
pub fn settings_for(case: &Case, method: Option<ControllerMethod>) -> SynthesisSettings {
    let s = &case.synthesis;
    SynthesisSettings {
        method: method.unwrap_or(s.method),
        barrier_degree: s.barrier_degree,
        controller_degree: s.controller_degree,
        gain_budget: s.gain_budget,
        margin: s.margin,
        multiplier_degree: s.multiplier_degree,
        // The SOS form's degree ladder aims at P(violation) ≤ 1e-4 for the whole network.
        ladder_target: Some(1e-4 / case.network.count.max(1) as f64),
        ..Default::default()
    }
}

/// The settings of a class's job in a spec run or a robust grouping: the case's, with the
/// effort of a class of `members` subsystems (a safety run's exact classes follow the bound
/// instead, [`first_pass_job`] and `crate::effort`) ([`Effort::for_class`]: the worker decides from it whether the degree ladder
/// climbs and whether the default portfolio runs the exponential barrier).
pub fn class_settings(settings: &SynthesisSettings, members: usize) -> SynthesisSettings {
    SynthesisSettings {
        effort: Effort::for_class(members),
        ..settings.clone()
    }
}

/// The first pass's job of a safety run's class (`crate::effort`): the case's settings at the
/// first pass's effort, whatever the class's size; the passes after it follow the bound.
pub fn first_pass_job(
    case: &Case,
    representative: usize,
    settings: &SynthesisSettings,
) -> SubsystemJob {
    let settings = SynthesisSettings {
        effort: crate::effort::PASSES[0],
        ..settings.clone()
    };
    SubsystemJob::from_case(case, representative, &settings)
}

/// The job of a class of `members` subsystems represented by `representative`, with its
/// settings by [`class_settings`]. A form the case lists (`--forms`, `[synthesis] forms`)
/// runs at every effort.
pub fn class_job(
    case: &Case,
    representative: usize,
    members: usize,
    settings: &SynthesisSettings,
) -> SubsystemJob {
    SubsystemJob::from_case(case, representative, &class_settings(settings, members))
}

/// Builds the problem of each class's representative (at most 1000 classes: identical
/// subsystems build the same problem), so that what only the problem finds — a
/// non-polynomial expression for an SOS method, an initial region outside the state set —
/// is a located input error before anything is solved. `Ok(Some((i, why)))`: subsystem `i`
/// can have no certificate (an answer, not an input error).
pub fn validate_problems(
    case: &Case,
    settings: &SynthesisSettings,
    path: Option<&Path>,
) -> Result<Option<(usize, String)>, BadInput> {
    let classes = network_classes(case, path)?;
    validate_classes(case, &classes, settings, path)
}

/// The classes of identical subsystems (an inconsistent network is bad input).
fn network_classes(
    case: &Case,
    path: Option<&Path>,
) -> Result<Vec<smallgain_compose::Class>, BadInput> {
    smallgain_compose::classes(case)
        .map_err(|e| BadInput::new(format!("{}: network: {e}", shown(path))))
}

/// [`validate_problems`] with the classes already grouped.
fn validate_classes(
    case: &Case,
    classes: &[smallgain_compose::Class],
    settings: &SynthesisSettings,
    path: Option<&Path>,
) -> Result<Option<(usize, String)>, BadInput> {
    for i in classes.iter().take(1000).map(|c| c.representative) {
        match SubsystemJob::from_case(case, i, settings).problem() {
            Ok(_) => {}
            Err(ProblemError::Infeasible(why)) => return Ok(Some((i, why))),
            Err(e) => return Err(BadInput::new(located(path, &e, i))),
        }
    }
    Ok(None)
}

/// A problem error of subsystem `i` located like the parser's errors: at the key it is about.
fn located(path: Option<&Path>, e: &ProblemError, i: usize) -> String {
    let state = match e {
        ProblemError::NotPolynomial { what, .. } => what
            .strip_prefix("dynamics of `")
            .and_then(|w| w.strip_suffix('`'))
            .unwrap_or(""),
        _ => "",
    };
    let key: &[&str] = match e {
        ProblemError::NotPolynomial { what, .. } if what.contains("output") => {
            &["subsystem", "outputs"]
        }
        ProblemError::NotPolynomial { what, .. } if what.contains("inequality") => {
            &["subsystem", "sets"]
        }
        ProblemError::NotPolynomial { .. } => &["subsystem", "dynamics", state],
        ProblemError::UnknownRegion(_) => &["safety"],
        ProblemError::Sets(m) if m.starts_with("initial region") => &["safety", "initial"],
        ProblemError::Sets(m) if m.contains("unsafe regions") => &["safety", "unsafe"],
        ProblemError::Sets(m) if m.contains("internal input") => &["subsystem", "internal_inputs"],
        ProblemError::Sets(_) | ProblemError::Infeasible(_) => &["subsystem", "sets"],
    };
    let text = match path {
        Some(p) => smallgain_model::files::read_text(p).unwrap_or_default(),
        None => EMBEDDED_ROOM.to_string(),
    };
    let (line, column, k) = case_file::locate(&text, key);
    let k = if k.is_empty() {
        String::new()
    } else {
        format!("key `{k}`: ")
    };
    format!("{}:{line}:{column}: {k}subsystem {i}: {e}", shown(path))
}

impl CaseInput {
    /// `--forms LIST` (parsed, never empty) and `--method` as one choice (overrides the
    /// case's `[synthesis] forms`). `search` (alias `sos`), `relaxation` and `cegis` say how the polynomial
    /// barrier (the `sos` form) and its controller are synthesised: given alone they select
    /// that form (`--method sos` gets an SOS certificate, not a tube), and with `--forms` the
    /// list must contain `sos` (else the method would be ignored: an error). `fixed` (the
    /// case's controller unchanged) holds for every form (`tube` and `exp` always use the
    /// given controller) and selects none. Neither flag: the case's choice.
    pub fn restrict_forms(
        &mut self,
        method: Option<ControllerMethod>,
        list: Option<&[Form]>,
    ) -> Result<(), BadInput> {
        let sos_only = method.filter(|m| *m != ControllerMethod::Fixed);
        let forms = match (list, sos_only) {
            (Some(list), _) => list.to_vec(),
            (None, Some(_)) => vec![Form::Sos],
            (None, None) => return Ok(()),
        };
        if let (Some(m), Some(_)) = (sos_only, list) {
            if !forms.contains(&Form::Sos) {
                let names: Vec<&str> = forms.iter().map(|f| f.name()).collect();
                return Err(BadInput::new(format!(
                    "--method {}: chooses how the sos form's barrier and controller are \
                     synthesised, but --forms {} does not include sos (the method would be \
                     ignored); add sos to --forms, or drop --method",
                    method_name(m),
                    names.join(",")
                )));
            }
        }
        self.case.synthesis.forms = forms.iter().map(|f| f.name().to_string()).collect();
        Ok(())
    }
}

/// `--method`'s value as the user may have typed it.
fn method_name(m: ControllerMethod) -> &'static str {
    match m {
        ControllerMethod::Search => "search (alias sos)",
        ControllerMethod::Fixed => "fixed",
        ControllerMethod::Relaxation => "relaxation",
        ControllerMethod::Cegis => "cegis",
    }
}
