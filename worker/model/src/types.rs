//! Validated model types. Every name refers to a declared symbol; every interval is finite with
//! `lo ≤ hi`; every expression parses. [`case_file`](super::case_file) guarantees this.

use serde::{Deserialize, Serialize};
use smallgain_poly::{Distribution, Expr};
use std::collections::BTreeMap;

/// A closed interval `[lo, hi]`, finite, `lo ≤ hi`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// An axis-aligned box: one interval per named variable (in declaration order).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoxSet {
    /// `(variable, interval)` pairs.
    pub bounds: Vec<(String, Interval)>,
}

impl BoxSet {
    /// The interval of `var`, if bounded here.
    pub fn get(&self, var: &str) -> Option<Interval> {
        self.bounds.iter().find(|b| b.0 == var).map(|b| b.1)
    }
}

/// A set of states (or inputs): a finite union of boxes, optionally intersected with
/// polynomial inequalities `g(x) ≥ 0`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SetSpec {
    /// The boxes (a union; one box for a plain box).
    pub boxes: Vec<BoxSet>,
    /// Extra inequalities `g(x) ≥ 0` (text, parsed), intersected with every box.
    #[serde(skip)]
    pub ineqs: Vec<Expr>,
    /// The inequalities' source text (for reports and serialisation).
    pub ineq_text: Vec<String>,
}

/// How a region over the whole network is built from per-subsystem boxes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantifier {
    /// Every subsystem is in its set (the paper's product sets `X^l = [a, b]^N`).
    All,
    /// At least one subsystem is in its set (what "some room leaves [17, 23]" means).
    Any,
}

/// A region (atomic proposition) over subsystem states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Proposition name (e.g. `p0`).
    pub name: String,
    /// `all` or `any`.
    pub quantifier: Quantifier,
    /// The per-subsystem set.
    pub set: SetSpec,
}

/// A single reachability task: start in `initial`, never reach any of `unsafe_regions` within
/// `horizon` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Safety {
    /// Initial region name.
    pub initial: String,
    /// Unsafe region names (their union is avoided).
    pub unsafe_regions: Vec<String>,
    /// Horizon `T_d` in steps.
    pub horizon: u32,
}

/// A temporal specification over the regions (the `[spec]` section): the DFA `A` of the
/// property over the alphabet "region names in file order, then `else`" (Remark 4.3), its
/// horizon `M` and the initial labels whose bounds are reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpecTask {
    /// Where the DFA came from (`ltlf = "…"`, `hoa = "file"`, `mona = "file"`, `inline`).
    pub source: String,
    /// The property's DFA `A` (not its complement).
    pub dfa: smallgain_spec::Dfa,
    /// The horizon `M` (the paper's `T_d`): the word `L(x(0)), …, L(x(M−1))` is judged.
    pub horizon: u32,
    /// Initial labels `p` whose bound `P{L(x_M) ⊨ A | x(0) ∈ L⁻¹(p)}` is reported.
    pub initial: Vec<String>,
}

/// How one parameter varies across subsystems.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Draw {
    /// Nominal value times a factor drawn uniformly from `[a, b]`.
    ScaleUniform(f64, f64),
    /// A value drawn uniformly from `[a, b]`.
    Uniform(f64, f64),
    /// Explicit values, subsystem `i` takes `list[i % len]`.
    List(Vec<f64>),
}

/// Heterogeneous parameters across subsystems.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Heterogeneity {
    /// Seed of the draws (results are reproducible).
    pub seed: u64,
    /// Per-parameter draw.
    pub draws: BTreeMap<String, Draw>,
}

/// How the controller is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerMethod {
    /// The controller given in the case file, unchanged.
    Fixed,
    /// Search over the polynomial controller's coefficients with the fixed-controller SDP
    /// inside (default).
    Search,
    /// The paper's relaxation (ν an indeterminate on U, `−Σ(ν − λ(x))` in sos4): for comparison.
    Relaxation,
    /// Counter-example guided synthesis (paper, Section 6.2) with the case's controller fixed:
    /// dynamics may use `sin`/`cos`/`exp`; verified by interval branch and bound on the
    /// expression trees.
    Cegis,
}

impl ControllerMethod {
    /// The method's name as the case file and `--method` spell it.
    pub fn name(self) -> &'static str {
        match self {
            ControllerMethod::Fixed => "fixed",
            ControllerMethod::Search => "search",
            ControllerMethod::Relaxation => "relaxation",
            ControllerMethod::Cegis => "cegis",
        }
    }
}

impl std::fmt::Display for ControllerMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Synthesis options for one subsystem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthesisOptions {
    /// Degree of the barrier `B` (even).
    pub barrier_degree: u32,
    /// Degree of the polynomial controller.
    pub controller_degree: u32,
    /// How the controller is obtained.
    pub method: ControllerMethod,
    /// A controller `u_k(x)` per external input (required for `fixed`, the start of `search`).
    #[serde(skip)]
    pub controller: Option<Vec<Expr>>,
    /// The controller's source text.
    pub controller_text: Option<Vec<String>>,
    /// Gain budget γ: the max-form gain ρ/α of the certificate must stay ≤ γ (below 1 so
    /// the small-gain cycle can close).
    pub gain_budget: f64,
    /// Margin ε on every SOS condition.
    pub margin: f64,
    /// Degree of the SOS multipliers of sos4 (`None`: automatic).
    pub multiplier_degree: Option<u32>,
    /// Certificate forms to try (`tube`, `exp`, `sos`; empty: all).
    #[serde(default)]
    pub forms: Vec<String>,
    /// `run`'s time budget in seconds (`[synthesis] budget`; `None`: `run`'s default). How
    /// long the run may search, not what it proves: left out of every job (and its key).
    #[serde(default)]
    pub budget: Option<f64>,
    /// The grid form's first grid: cells per axis (`[synthesis] grid_cells`; `None`: the
    /// form's default, 200 for one state, 48 for two, 14 for three).
    #[serde(default)]
    pub grid_cells: Option<u32>,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            barrier_degree: 2,
            controller_degree: 1,
            method: ControllerMethod::Search,
            controller: None,
            controller_text: None,
            gain_budget: 0.99,
            margin: 1e-6,
            multiplier_degree: None,
            forms: Vec::new(),
            budget: None,
            grid_cells: None,
        }
    }
}

/// A subsystem template: what every subsystem of the network looks like (parameters may vary
/// per subsystem through [`Heterogeneity`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SubsystemTemplate {
    /// State names `x`.
    pub states: Vec<String>,
    /// External (controlled) input names `u`.
    pub inputs: Vec<String>,
    /// Internal input names `w` (bound to neighbours' outputs).
    pub internal_inputs: Vec<String>,
    /// Noise variables and their distributions (independent, i.i.d. over time).
    pub noise: Vec<(String, Distribution)>,
    /// Named parameters and their nominal values.
    pub parameters: BTreeMap<String, f64>,
    /// Uncertain parameters: any value in the interval, at any time (bounded in the
    /// S-procedure like an input).
    pub uncertain: Vec<(String, Interval)>,
    /// `x_k⁺ = f_k(x, u, w, noise)` per state, in `states` order.
    #[serde(skip)]
    pub dynamics: Vec<Expr>,
    /// Source text of the dynamics.
    pub dynamics_text: Vec<String>,
    /// Internal output map `h(x)` (what a neighbour receives), one expression per component.
    #[serde(skip)]
    pub outputs: Vec<Expr>,
    /// Source text of the outputs.
    pub outputs_text: Vec<String>,
    /// State set `X`.
    pub state_set: SetSpec,
    /// External input set `U` (a box).
    pub input_set: BoxSet,
    /// Internal input set `W` (a box); `None`: derived from the outputs over `X`.
    pub internal_input_set: Option<BoxSet>,
    /// What the internal inputs of a subsystem with fewer in-neighbours than the template has
    /// input groups take (a grid's boundary, a star's leaves). `None`: every subsystem must
    /// have exactly as many in-neighbours as groups.
    #[serde(default)]
    pub unconnected: Option<Unconnected>,
}

/// The value of an internal input that no neighbour feeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unconnected {
    /// A fixed value (e.g. the outdoor temperature beyond a boundary wall).
    Value(f64),
    /// Any value in the internal input set `W`, at any time (conservative).
    Free,
}

/// How subsystems are connected: subsystem `i`'s internal inputs are bound, in order, to the
/// outputs of its in-neighbours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Topology {
    /// `i` receives from `i−1` and `i+1` (mod N).
    Ring,
    /// Everyone receives from everyone else.
    Complete,
    /// `rows × cols` grid, 4-neighbour.
    Grid2d {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// Node 0 is the hub; leaves receive from the hub, the hub from every leaf.
    Star,
    /// A line: `i` receives from `i−1` and `i+1` (the two ends from their one neighbour).
    Path,
    /// A directed line (a platoon): `i` receives from `i−1`; node 0 from nobody.
    Chain,
    /// `rows × cols` grid, 4-neighbour, wrapping around at the edges (rows, cols ≥ 3).
    Torus {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// Explicit directed edges `(from, to)`: `to` receives `from`'s output.
    Edges(Vec<(usize, usize)>),
}

/// The network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Network {
    /// Number of subsystems.
    pub count: usize,
    /// Topology.
    pub topology: Topology,
}

/// A whole case file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Case name.
    pub name: String,
    /// The subsystem template.
    pub subsystem: SubsystemTemplate,
    /// The network (`count = 1`, ring, for a single subsystem).
    pub network: Network,
    /// Per-subsystem parameter variation.
    pub heterogeneity: Heterogeneity,
    /// Regions, in file order (labels are assigned by first match).
    pub regions: Vec<Region>,
    /// The safety task (with a `[spec]` and no `[safety]`: the spec's first partition set).
    pub safety: Safety,
    /// The specification, if the case has a `[spec]` section.
    #[serde(default)]
    pub spec: Option<SpecTask>,
    /// Synthesis options.
    pub synthesis: SynthesisOptions,
    /// The true closed-loop model `simulate` runs (`[simulation]`; `None`: the certified one).
    #[serde(default)]
    pub simulation: Option<SimulationModel>,
    /// The least acceptable proved lower bound (`[safety] require = P` or `[spec] require =
    /// P`): `run` exits with its own code when the proved bound is below it.
    #[serde(default)]
    pub require: Option<f64>,
    /// Every file the case file read (coupling matrices, HOA and MONA automata), in the order
    /// read: the name as written in the case and the SHA-256 of the bytes read. Filled by the
    /// case-file reader; not part of a job (the job carries what was read from them).
    #[serde(skip)]
    pub files: Vec<CaseFile>,
}

/// A file a case read: its name as written in the case file (relative to the case file's
/// folder) and the SHA-256 of its bytes (lowercase hex). A report records them
/// (`case_files`), and `verify` recomputes them.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// The name as written in the case file.
    pub name: String,
    /// SHA-256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

/// The true closed loop for simulation (`[simulation]`): its own internal inputs, each the sum
/// over the in-neighbours of one output, and its own dynamics (one per state).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SimulationModel {
    /// Internal inputs of the true model (`internal_inputs[k] = Σ_j outputs[k](x_j)` over the
    /// in-neighbours `j`); empty: the template's are bound as in the certified model.
    pub internal_inputs: Vec<String>,
    /// Each neighbour's contribution, one per internal input.
    #[serde(skip)]
    pub outputs: Vec<Expr>,
    /// Their source text.
    pub outputs_text: Vec<String>,
    /// `x⁺`, one per state, in the order of the states.
    #[serde(skip)]
    pub dynamics: Vec<Expr>,
    /// Their source text.
    pub dynamics_text: Vec<String>,
}

/// An expression of a case that crossed a process boundary does not parse back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} `{text}`: {source}")]
pub struct RestoreError {
    /// Which expression (`dynamics`, `output`, `controller`, …).
    pub what: &'static str,
    /// Its text.
    pub text: String,
    /// Why it does not parse.
    pub source: smallgain_poly::ParseError,
}

impl Case {
    /// Re-parses the expression trees from their source text. Serialisation keeps only the
    /// text (the trees carry source spans), so a case that crossed a process boundary calls this
    /// before use. Idempotent.
    pub fn restore_expressions(&mut self) -> Result<(), RestoreError> {
        fn parse_all(texts: &[String], what: &'static str) -> Result<Vec<Expr>, RestoreError> {
            texts
                .iter()
                .map(|t| {
                    smallgain_poly::parse_expr(t).map_err(|source| RestoreError {
                        what,
                        text: t.clone(),
                        source,
                    })
                })
                .collect()
        }
        let t = &mut self.subsystem;
        t.dynamics = parse_all(&t.dynamics_text, "dynamics")?;
        t.outputs = parse_all(&t.outputs_text, "output")?;
        t.state_set.ineqs = parse_all(&t.state_set.ineq_text, "state-set inequality")?;
        for r in &mut self.regions {
            r.set.ineqs = parse_all(&r.set.ineq_text, "region inequality")?;
        }
        if let Some(s) = &mut self.simulation {
            s.outputs = parse_all(&s.outputs_text, "simulation output")?;
            s.dynamics = parse_all(&s.dynamics_text, "simulation dynamics")?;
        }
        self.synthesis.controller = match &self.synthesis.controller_text {
            Some(texts) => Some(parse_all(texts, "controller")?),
            None => None,
        };
        Ok(())
    }
}

impl std::fmt::Display for Quantifier {
    /// The case file's spelling (`all`, `any`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Quantifier::All => "all",
            Quantifier::Any => "any",
        })
    }
}

impl std::fmt::Display for Topology {
    /// A short description (an explicit edge list is summarised by its size).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Topology::Ring => write!(f, "ring"),
            Topology::Complete => write!(f, "complete"),
            Topology::Star => write!(f, "star"),
            Topology::Grid2d { rows, cols } => write!(f, "{rows} x {cols} grid"),
            Topology::Path => write!(f, "path"),
            Topology::Chain => write!(f, "chain"),
            Topology::Torus { rows, cols } => write!(f, "{rows} x {cols} periodic grid"),
            Topology::Edges(e) => write!(f, "{} explicit edges", e.len()),
        }
    }
}
