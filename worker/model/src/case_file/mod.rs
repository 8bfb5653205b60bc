//! Case-file parsing (TOML), as documented in `docs/case-format.md`.
//!
//! [`parse`] walks the TOML document by hand (through `toml_edit`, which keeps every key's
//! and value's position and the file order of tables) and validates everything it reads, so
//! that each mistake is reported as `FILE:LINE:COL: key `a.b.c`: message` at the offending
//! key or value — inside an expression string when the error is in the expression. It never
//! panics and never substitutes a default for something that is wrong.
//!
//! One submodule per section of `docs/case-format.md`: `toml` is the located-TOML layer every
//! section reads through (positions, key paths, "did you mean" suggestions), `symbols` and
//! `expression` check the names and expressions of `[subsystem]`, and `network`, `subsystem`,
//! `sets`, `heterogeneity`, `regions` (with `[safety]`), `spec` and `synthesis` read their
//! sections.

mod expression;
mod heterogeneity;
mod network;
mod regions;
mod sdp_size;
pub use sdp_size::largest_gram_block;
mod sets;
mod simulation;
mod spec;
mod subsystem;
mod symbols;
mod synthesis;
pub use synthesis::FORMS;
mod toml;

#[cfg(test)]
mod tests;

use self::toml::{join, Src, Tbl};
use super::limits::Limits;
use super::monolithic::{self, Coupling};
use super::types::{Case, Heterogeneity, Network, SynthesisOptions, Topology};
use std::path::{Path, PathBuf};
use toml_edit::Document;

/// Why a case file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file is not a valid case: where, at which key, and what is wrong (and expected);
    /// with the further errors found in the same file, each printed on a line of its own.
    #[error("{file}:{line}:{column}: {}{message}{}", key_prefix(.key), further(.also))]
    Invalid {
        /// File name as given to [`parse`] (the path for [`load`]).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// Dotted key path (`subsystem.sets.state.T`, array elements as `unsafe[1]`); empty
        /// only for TOML syntax errors and invalid UTF-8, which belong to no key.
        key: String,
        /// What is wrong, and what was expected.
        message: String,
        /// The other errors found in the file (in file order; each is an `Invalid` without
        /// further errors of its own).
        also: Vec<CaseError>,
    },
    /// An environment variable that overrides a limit holds no valid value.
    #[error("{0}")]
    Environment(#[from] crate::limits::LimitsEnvError),
    /// The file could not be read.
    #[error("{}: cannot read the case file: {source}", .path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!("key `{key}`: ")
    }
}

fn further(also: &[CaseError]) -> String {
    also.iter().map(|e| format!("\n{e}")).collect()
}

impl CaseError {
    /// Adds `more` errors found in the same file after this one (an I/O or environment error
    /// has no place for them and stays as it is).
    fn append(&mut self, more: Vec<CaseError>) {
        if let CaseError::Invalid { also, .. } = self {
            for e in more {
                match e {
                    CaseError::Invalid {
                        file,
                        line,
                        column,
                        key,
                        message,
                        also: nested,
                    } => {
                        also.push(CaseError::Invalid {
                            file,
                            line,
                            column,
                            key,
                            message,
                            also: Vec::new(),
                        });
                        also.extend(nested);
                    }
                    other => also.push(other),
                }
            }
        }
    }

    /// How many errors this is (1 plus the further ones).
    pub fn count(&self) -> usize {
        match self {
            CaseError::Invalid { also, .. } => 1 + also.len(),
            _ => 1,
        }
    }

    /// The file name (the path for an I/O error).
    pub fn file(&self) -> String {
        match self {
            CaseError::Invalid { file, .. } => file.clone(),
            CaseError::Io { path, .. } => path.display().to_string(),
            CaseError::Environment(e) => e.variable.to_string(),
        }
    }

    /// The 1-based line (`None` for an I/O error).
    pub fn line(&self) -> Option<usize> {
        match self {
            CaseError::Invalid { line, .. } => Some(*line),
            CaseError::Io { .. } | CaseError::Environment(_) => None,
        }
    }

    /// The 1-based column (`None` for an I/O error).
    pub fn column(&self) -> Option<usize> {
        match self {
            CaseError::Invalid { column, .. } => Some(*column),
            CaseError::Io { .. } | CaseError::Environment(_) => None,
        }
    }

    /// The dotted key path (`None` for an I/O error; empty for a TOML syntax error).
    pub fn key(&self) -> Option<&str> {
        match self {
            CaseError::Invalid { key, .. } => Some(key),
            CaseError::Io { .. } | CaseError::Environment(_) => None,
        }
    }

    /// What is wrong.
    pub fn message(&self) -> String {
        match self {
            CaseError::Invalid { message, .. } => message.clone(),
            CaseError::Io { source, .. } => source.to_string(),
            CaseError::Environment(e) => e.message.clone(),
        }
    }
}

/// Reads and validates the case file at `path` (errors name the path as given).
pub fn load(path: &Path) -> Result<Case, CaseError> {
    let bytes =
        crate::files::read_capped(path, crate::files::MAX_FILE_BYTES).map_err(|source| {
            CaseError::Io {
                path: path.to_path_buf(),
                source,
            }
        })?;
    let file = path.display().to_string();
    match String::from_utf8(bytes) {
        Ok(text) => parse(&text, &file),
        Err(e) => {
            let good = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(&e.as_bytes()[..good]).into_owned();
            Err(Src::new(&file, &text).err(
                good,
                "",
                "the file is not valid UTF-8 (a TOML file must be UTF-8 text)",
            ))
        }
    }
}

/// Parses and validates case-file `text`; `file_name` is used in error messages only. The
/// limits are the defaults overridden by the environment ([`Limits::from_env`]).
pub fn parse(text: &str, file_name: &str) -> Result<Case, CaseError> {
    parse_with(text, file_name, &Limits::from_env()?)
}

/// [`parse`] with explicit limits.
pub fn parse_with(text: &str, file_name: &str, limits: &Limits) -> Result<Case, CaseError> {
    let src = Src::new(file_name, text);
    let doc = Document::parse(text).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        src.err(at, "", format!("TOML syntax error: {}", e.message()))
    })?;
    let root = Tbl {
        t: doc.as_table(),
        key: String::new(),
        at: 0,
    };
    let result = build_case(&src, &root, limits).map(|mut case| {
        case.files = src.take_files();
        case
    });
    src.finish(result)
}

/// Where the deepest key of `path` present in case-file `text` is: `(line, column, dotted
/// key)`, 1-based; the top of the file if none is. For errors found after parsing (while
/// building a subsystem's problem) to be located like the parser's own.
pub fn locate(text: &str, path: &[&str]) -> (usize, usize, String) {
    let src = Src::new("", text);
    let Ok(doc) = Document::parse(text) else {
        return (1, 1, String::new());
    };
    let mut t = Tbl {
        t: doc.as_table(),
        key: String::new(),
        at: 0,
    };
    let (mut at, mut key) = (0, String::new());
    for k in path {
        let Some(v) = t.get(k) else { break };
        (at, key) = (v.at, v.key.clone());
        match v.table(&src, "") {
            Ok(next) => t = next,
            Err(_) => break,
        }
    }
    let (line, column) = src.line_col(at);
    (line, column, key)
}

type R<T> = Result<T, CaseError>;

fn build_case(src: &Src, root: &Tbl, limits: &Limits) -> R<Case> {
    root.deny_unknown(
        src,
        &[
            "name",
            "network",
            "subsystem",
            "heterogeneity",
            "regions",
            "safety",
            "spec",
            "synthesis",
            "simulation",
        ],
    )?;
    let name_v = root.req(src, "name", "the case name as a string")?;
    let name = name_v.str(src, "the case name as a string")?.to_string();
    if name.trim().is_empty() {
        return Err(name_v.msg(src, "empty case name; expected a non-empty string"));
    }

    let network::Parsed {
        network,
        coupling,
        weights,
    } = match root.get("network") {
        None => network::Parsed {
            network: Network {
                count: 1,
                topology: Topology::Ring,
            },
            coupling: None,
            weights: None,
        },
        Some(v) => network::network(src, &v.table(src, "the `[network]` table")?, limits)?,
    };

    let sub_v = root.req(src, "subsystem", "the `[subsystem]` table")?;
    let sub_t = sub_v.table(src, "the `[subsystem]` table")?;
    let (subsystem, mut syms) = subsystem::subsystem(src, &sub_t, &network)?;

    let heterogeneity = match root.get("heterogeneity") {
        None => Heterogeneity::default(),
        Some(v) => heterogeneity::heterogeneity(
            src,
            &v.table(src, "the `[heterogeneity]` table")?,
            &subsystem,
            &syms,
        )?,
    };

    let regions_v = root.req(src, "regions", "the `[regions]` table")?;
    let regions = regions::regions(
        src,
        &regions_v.table(src, "the `[regions]` table")?,
        &subsystem,
        &syms,
    )?;

    let spec = match root.get("spec") {
        None => None,
        Some(v) => Some(spec::spec_section(
            src,
            &v.table(src, "the `[spec]` table")?,
            &regions,
        )?),
    };
    let safety = match (root.get("safety"), &spec) {
        (Some(v), _) => regions::safety(src, &v.table(src, "the `[safety]` table")?, &regions)?,
        (None, Some(sp)) => spec::safety_of_spec(sp),
        (None, None) => {
            return Err(src.err(
                root.at,
                "safety",
                "missing required key at the top level; expected the `[safety]` table (or a \
                 `[spec]` table)",
            ))
        }
    };

    let synthesis = match root.get("synthesis") {
        None => SynthesisOptions::default(),
        Some(v) => synthesis::synthesis(
            src,
            &v.table(src, "the `[synthesis]` table")?,
            &subsystem,
            &syms,
        )?,
    };
    let simulation = match root.get("simulation") {
        None => None,
        Some(v) => Some(simulation::simulation(
            src,
            &v.table(src, "the `[simulation]` table")?,
            &mut syms,
            &subsystem,
        )?),
    };
    let mut case = Case {
        simulation,
        name,
        subsystem,
        network,
        heterogeneity,
        regions,
        safety,
        spec,
        synthesis,
        require: required(src, root)?,
        files: Vec::new(),
    };
    if let Some(c) = coupling {
        apply_coupling(src, root, &sub_t, &mut case, &c)?;
    }
    if let Some((w, at)) = weights {
        crate::edge_list::apply_weights(&mut case, &w)
            .map_err(|m| src.err(at, "network.topology", m.to_string()))?;
    }
    sdp_size::sdp_fits(src, root, &case, limits)?;
    Ok(case)
}

/// `require = P` in `[safety]` or `[spec]` (both read it; `[spec]`'s wins when both give it): a
/// probability in [0, 1].
fn required(src: &Src, root: &Tbl) -> R<Option<f64>> {
    let mut out = None;
    for section in ["safety", "spec"] {
        let Some(t) = root.get(section).filter(|v| v.is_table()) else {
            continue;
        };
        let t = t.table(src, "a table")?;
        if let Some(v) = t.get("require") {
            let p = v.num(src)?;
            if !(0.0..=1.0).contains(&p) {
                return Err(v.msg(
                    src,
                    format!("require = {p}: expected a probability in [0, 1] (the least acceptable proved P(satisfy))"),
                ));
            }
            out = Some(p);
        }
    }
    Ok(out)
}

/// A monolithic network (`network.coupling`): the template must leave the internal inputs and
/// outputs to the coupling, which then partitions the case into subsystems.
fn apply_coupling(src: &Src, root: &Tbl, sub_t: &Tbl, case: &mut Case, c: &Coupling) -> R<()> {
    let at = |k: &str| sub_t.get(k).map_or(sub_t.at, |v| v.at);
    for k in ["internal_inputs", "outputs"] {
        if sub_t.get(k).is_some() {
            return Err(src.err(
                at(k),
                &join(&sub_t.key, k),
                format!(
                    "a monolithic network (`network.coupling`) generates the {k}; remove `{k}`"
                ),
            ));
        }
    }
    monolithic::partition(case, c)
        .map_err(|m| src.err(root.at, "network.coupling.state", m.to_string()))
}
