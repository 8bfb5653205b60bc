//! The grid form: a time-varying, piecewise-constant barrier `B_k(cell)` for a subsystem with
//! few states (1–3) — the worst-case dynamic programme itself, proved with outward rounding.
//!
//! The decrease domain's bounding box (`CsbcProblem::x_box`) is cut into cells. A cell that
//! meets `Xu`, is not inside one piece of the decrease domain (or of `X`'s inequalities) or on
//! which `u(x) ∈ U` is not proved is *fixed*: `B_k = 1` at every step. Outside the grid the
//! value is 1 as well (leaving `X` is a violation, event (i) of docs/soundness.md §1). On the
//! other (*free*) cells `B_{T_d} ≥ 0` and, for `k < T_d`,
//!
//! `B_k(cell) ≥ sup_{x ∈ cell, w ∈ W, d ∈ D} E[min(B_{k+1}(x⁺), 1)]`,
//!
//! with the right-hand side bounded from the successor mean's enclosure over the cell
//! ([`bellman`]). Then `P(reach Xu or leave X by T_d | x_0) ≤ B_0(cell(x_0))` (backward
//! induction on the stopped process, docs/soundness.md §9), and the subsystem's bound is
//! `ϰ = max` of `B_0` over the cells meeting `X0`.
//!
//! The certificate ([`GridCertificate`]) is the cuts, the controller and the table of
//! `log10 B_k(cell)`; [`check`] re-proves every cell's inequality from it and [`synthesize`]
//! is the backward DP followed by [`check`] of its own output.

pub mod bellman;
pub mod cells;
pub mod certificate;
pub mod model;
pub mod refine;
pub mod round;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod twin;

use crate::problem::CsbcProblem;
use bellman::{expected_up, transition, Targets, Transition};
use cells::{ordered, CellKind, Grid, Sets};
use inari::Interval;
use model::{closed_loop, ClosedLoop};
use round::{add_up, exp_up};
use serde::{Deserialize, Serialize};
use smallgain_poly::{point, Poly};

/// The version of [`GridCertificate`]'s layout.
pub const GRID_VERSION: u32 = 1;

/// The stored `log10 B` of a value 0 (`10^(−10³⁰⁰)`: every use rounds it up to the smallest
/// subnormal or more).
pub const LOG10_ZERO: f64 = -1e300;

/// A proved grid certificate for one subsystem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridCertificate {
    /// [`GRID_VERSION`].
    pub version: u32,
    /// The states, in the order of `cuts`.
    pub states: Vec<String>,
    /// Per state, the strictly increasing cut points of its axis.
    pub cuts: Vec<Vec<f64>>,
    /// The closed loop's controller, one text per input (full precision).
    pub controller_text: Vec<String>,
    /// `T_d`: the table has `T_d + 1` steps.
    pub horizon: u32,
    /// `log10 B_k(cell)` for `k = 0 … T_d`, cells flattened row-major (last state fastest).
    pub log10_b: Vec<Vec<f64>>,
    /// `log10 ϰ` (at or above the proved value).
    pub log10_bound: f64,
    /// `ϰ`, rounded up (never 0 for a positive `ϰ`).
    pub bound: f64,
}

/// The proved table as the in-memory [`crate::Certificate`] and the readers (report, csbc,
/// exports) hold it: the same struct as the boundary type [`GridCertificate`], named apart so
/// that only this folder names the form's boundary type (tests/architecture.rs).
pub type GridTable = GridCertificate;

/// What [`check`] proved.
#[derive(Clone, Debug, PartialEq)]
pub struct GridProof {
    /// `ϰ` rounded up: the subsystem's bound on `P(reach Xu or leave X within T_d)`.
    pub bound: f64,
    /// `log10 ϰ` rounded up (meaningful where `ϰ` is below `f64`'s range).
    pub log10_bound: f64,
    /// Cells of the grid.
    pub cells: usize,
    /// Cells whose value is the DP's (the others are fixed at 1).
    pub free_cells: usize,
    /// Bellman inequalities proved (`free_cells · T_d`).
    pub inequalities: usize,
}

/// Why the grid form does not apply, or a certificate is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// The problem is outside what the form handles.
    #[error("grid form: {0}")]
    NotApplicable(String),
    /// The grid would be larger than the settings allow.
    #[error("grid form: {0}")]
    TooLarge(String),
    /// A field of the certificate is malformed (with its JSON path).
    #[error("grid form: {0}")]
    Malformed(String),
    /// A step of the table has the wrong number of cells (or the table the wrong number of steps).
    #[error("grid form: certificate.log10_b{at}: {found} entries, expected {expected}")]
    Shape {
        /// `""` for the table, `"[k]"` for step `k`.
        at: String,
        /// Entries expected.
        expected: usize,
        /// Entries found.
        found: usize,
    },
    /// A cell's inequality fails.
    #[error(
        "grid form: certificate.log10_b[{step}][{flat}] (cell {cell:?}, {cell_box}): log10 B = \
         {claimed}, but the {what} needs at least {required}"
    )]
    Inequality {
        /// The step `k`.
        step: usize,
        /// The flat cell index.
        flat: usize,
        /// The cell's multi-index (per state).
        cell: Vec<usize>,
        /// The cell as `state ∈ [lo, hi]` per state.
        cell_box: String,
        /// The stored `log10 B_k(cell)`.
        claimed: f64,
        /// The `log10` the inequality requires (rounded up).
        required: f64,
        /// Which condition (`Bellman inequality`, `fixed value 1`).
        what: String,
    },
    /// The stated bound is below the proved one.
    #[error("grid form: certificate.{field}: {claimed} is below the proved {proved}")]
    Bound {
        /// `bound` or `log10_bound`.
        field: String,
        /// The stored value.
        claimed: f64,
        /// The proved value.
        proved: f64,
    },
}

/// Settings of the grid form's synthesis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSettings {
    /// Cells per axis (one entry per state); empty: [`GridSettings::default_cells`].
    pub cells: Vec<usize>,
    /// The largest number of cells (of the first grid and of every refined one).
    pub max_cells: usize,
    /// Rounds of adaptive refinement ([`refine::refine`]); 0: the first grid only.
    pub refine_rounds: u32,
    /// The cells refinement may grow the grid to, as a multiple of the first grid's; `None`:
    /// [`GridSettings::default_growth`].
    pub refine_growth: Option<f64>,
    /// The jump of `log10 B_k` between neighbouring free cells above which refinement halves
    /// their intervals.
    pub refine_threshold: f64,
}

impl Default for GridSettings {
    fn default() -> Self {
        GridSettings {
            cells: Vec::new(),
            max_cells: 20_000,
            refine_rounds: 1,
            refine_growth: None,
            refine_threshold: 1e-3,
        }
    }
}

impl GridSettings {
    /// Cells per axis of the first grid when none are given: 200 (refined to about 1000),
    /// 48 × 48 or 14 × 14 × 14.
    pub fn default_cells(states: usize) -> Vec<usize> {
        let n = match states {
            1 => 200,
            2 => 48,
            _ => 14,
        };
        vec![n; states]
    }
}

impl GridSettings {
    /// How far refinement may grow the grid by default: 5× for one state (the Bellman step is
    /// quadratic in the cells, so 200 refined to 1000 costs what 1000 uniform cells cost once,
    /// spent where the table jumps); none for more states (48² cells are already slow).
    pub fn default_growth(states: usize) -> f64 {
        if states == 1 {
            5.0
        } else {
            1.0
        }
    }

    /// The settings with `cells` per axis for the first grid (`None`: the defaults).
    pub fn with_cells(cells: Option<u32>, states: usize) -> GridSettings {
        GridSettings {
            cells: cells.map_or_else(Vec::new, |n| vec![n as usize; states]),
            ..GridSettings::default()
        }
    }
}

/// `log10 B` stored → an upper bound of `ln min(B, 1)`.
fn read_up(s: f64) -> f64 {
    (point(s) * Interval::LN_10).sup().min(0.0)
}

/// `log10 B` stored → a lower bound of `ln B`.
fn read_down(s: f64) -> f64 {
    (point(s) * Interval::LN_10).inf()
}

/// An upper bound `ln b` → the `log10` stored: above `ln b / ln 10` by a relative 2⁻⁴⁵, so that
/// [`read_down`] of it is at or above `ln b`.
fn store(l: f64) -> f64 {
    if l == f64::NEG_INFINITY {
        return LOG10_ZERO;
    }
    let s = (point(l) / Interval::LN_10).sup();
    add_up(s, s.abs() * 2.842_170_943_040_401e-14).clamp(LOG10_ZERO, 0.0)
}

/// The problem's grid, kinds and transitions: what synthesis and [`check`] both read.
struct Layout {
    grid: Grid,
    kinds: Vec<CellKind>,
    transitions: Vec<Option<Transition>>,
}

fn layout(p: &CsbcProblem, cl: &ClosedLoop, grid: Grid) -> Result<Layout, GridError> {
    let sets = Sets::new(p, cl)?;
    let n = grid.len();
    let mut kinds = Vec::with_capacity(n);
    let mut transitions = Vec::with_capacity(n);
    for c in 0..n {
        let cell = grid.cell(c);
        let kind = sets.kind(cl, &cell);
        kinds.push(kind);
        transitions.push(
            (kind == CellKind::Free)
                .then(|| transition(&grid, cl, &sets.ranges(&cl.states, &cell))),
        );
    }
    Ok(Layout {
        grid,
        kinds,
        transitions,
    })
}

/// The Bellman right-hand sides of step `k` from the stored step `k + 1` (`ln`, rounded up;
/// `None` for a fixed cell).
fn bellman_step(lay: &Layout, next: &[f64]) -> Vec<Option<f64>> {
    let targets = Targets::new(&lay.grid, next.iter().map(|&s| read_up(s)).collect());
    let mut buf = Vec::new();
    lay.transitions
        .iter()
        .map(|t| t.as_ref().map(|t| expected_up(t, &targets, &mut buf)))
        .collect()
}

/// `ln ϰ` rounded up from step 0: the largest value of a cell meeting `X0` (0 when `X0` is not
/// inside the grid's box). Along an axis where `X0` has width, a cell counts when its interior
/// meets `X0`'s: every point of `X0` lies in such a (closed) cell, whose inequality covers it.
pub(crate) fn ln_kappa(p: &CsbcProblem, grid: &Grid, step0: &[f64]) -> f64 {
    let mut k = f64::NEG_INFINITY;
    for x0 in &p.initial {
        let Some(b) = ordered(x0, &p.states) else {
            return 0.0;
        };
        if !grid.covers(&b) {
            return 0.0;
        }
        for c in grid.cells_meeting_interior(&b) {
            k = k.max(read_up(step0[c]));
        }
    }
    k
}

/// The box the grid covers: the hull of the free cells of a uniform grid over `xb` (with
/// `per_axis` cells), widened by one of those cells on every side (within `xb`) and joined
/// with `X0`'s boxes; `xb` when no cell is free. Outside the grid the value is 1, so any box is
/// sound: this one spends the cells where the value is not fixed at 1.
fn focus(
    p: &CsbcProblem,
    cl: &ClosedLoop,
    xb: &[(f64, f64)],
    per_axis: &[usize],
) -> Result<Vec<(f64, f64)>, GridError> {
    let sets = Sets::new(p, cl)?;
    let coarse = Grid::uniform(xb, per_axis);
    let mut hull: Option<Vec<(f64, f64)>> = None;
    for c in 0..coarse.len() {
        let cell = coarse.cell(c);
        if sets.kind(cl, &cell) != CellKind::Free {
            continue;
        }
        let h = hull.get_or_insert_with(|| cell.clone());
        for (a, b) in h.iter_mut().zip(&cell) {
            *a = (a.0.min(b.0), a.1.max(b.1));
        }
    }
    let Some(mut hull) = hull else {
        return Ok(xb.to_vec());
    };
    for (j, ((a, b), &n)) in hull.iter_mut().zip(xb).zip(per_axis).enumerate() {
        let w = (b.1 - b.0) / n as f64;
        *a = ((a.0 - w).max(b.0), (a.1 + w).min(b.1));
        for x0 in &p.initial {
            if let Some(o) = ordered(x0, &p.states) {
                *a = (a.0.min(o[j].0), a.1.max(o[j].1));
            }
        }
    }
    Ok(hull)
}

/// The backward dynamic programme on `lay`'s grid, rounded up: `log10 B_k` per step.
fn solve_table(lay: &Layout, horizon: usize) -> Vec<Vec<f64>> {
    let mut table = vec![Vec::new(); horizon + 1];
    table[horizon] = lay
        .kinds
        .iter()
        .map(|k| {
            if *k == CellKind::Free {
                LOG10_ZERO
            } else {
                0.0
            }
        })
        .collect();
    for k in (0..horizon).rev() {
        table[k] = bellman_step(lay, &table[k + 1])
            .into_iter()
            .map(|e| e.map_or(0.0, store))
            .collect();
    }
    table
}

/// The backward dynamic programme on a grid over the free part of `X`'s bounding box
/// ([`focus`]), its cuts snapped to the sets' boundaries and adaptively refined
/// ([`refine`]), rounded up, then [`check`] of its own output.
pub fn synthesize(
    p: &CsbcProblem,
    controller: &[Poly],
    st: &GridSettings,
) -> Result<GridCertificate, GridError> {
    synthesize_proved(p, controller, st).map(|(c, _)| c)
}

/// Per state, `(lo, hi)`.
type Bounds = Vec<(f64, f64)>;

/// The first grid's cells per axis and `X`'s bounding box, both checked.
fn first_cells(p: &CsbcProblem, st: &GridSettings) -> Result<(Vec<usize>, Bounds), GridError> {
    let states = p.states.len();
    let per_axis = if st.cells.is_empty() {
        GridSettings::default_cells(states)
    } else {
        st.cells.clone()
    };
    let xb = ordered(&p.x_box, &p.states)
        .filter(|b| {
            b.iter()
                .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && lo < hi)
        })
        .ok_or_else(|| GridError::NotApplicable("X's bounding box is not bounded".into()))?;
    if per_axis.len() != states || per_axis.contains(&0) {
        return Err(GridError::NotApplicable(format!(
            "cells per axis {per_axis:?} for {states} states"
        )));
    }
    let total = per_axis.iter().fold(1usize, |a, &n| a.saturating_mul(n));
    if total > st.max_cells {
        return Err(GridError::TooLarge(format!(
            "{total} cells, at most {} allowed",
            st.max_cells
        )));
    }
    Ok((per_axis, xb))
}

/// [`synthesize`], with what [`check`] proved of its output.
pub fn synthesize_proved(
    p: &CsbcProblem,
    controller: &[Poly],
    st: &GridSettings,
) -> Result<(GridCertificate, GridProof), GridError> {
    let cl = closed_loop(p, controller)?;
    let states = p.states.len();
    if !(1..=3).contains(&states) {
        return Err(GridError::NotApplicable(format!(
            "{states} states (the grid form takes 1 to 3)"
        )));
    }
    let (per_axis, xb) = first_cells(p, st)?;
    let bx = focus(p, &cl, &xb, &per_axis)?;
    let first = refine::snapped(&bx, &per_axis, &refine::set_breaks(p, &bx));
    let growth = st
        .refine_growth
        .unwrap_or_else(|| GridSettings::default_growth(states));
    let budget = ((first.len() as f64 * growth.max(1.0)) as usize).min(st.max_cells);
    let mut lay = layout(p, &cl, first)?;
    let mut table = solve_table(&lay, p.horizon as usize);
    for _ in 0..st.refine_rounds {
        let Some(g) = refine::refine(&lay.grid, &lay.kinds, &table, st.refine_threshold, budget)
        else {
            break;
        };
        lay = layout(p, &cl, g)?;
        table = solve_table(&lay, p.horizon as usize);
    }
    let lk = ln_kappa(p, &lay.grid, &table[0]);
    let cert = GridCertificate {
        version: GRID_VERSION,
        states: p.states.iter().map(|v| v.name()).collect(),
        cuts: lay.grid.cuts.clone(),
        controller_text: controller.iter().map(|u| u.to_string()).collect(),
        horizon: p.horizon,
        log10_b: table,
        log10_bound: store(lk),
        bound: exp_up(lk).min(1.0),
    };
    let proof = check(p, controller, &cert)?;
    Ok((cert, proof))
}

/// Checks what a certificate claims about itself before any maths: version, states,
/// controller and table shape.
fn check_shape(
    p: &CsbcProblem,
    controller: &[Poly],
    c: &GridCertificate,
) -> Result<Grid, GridError> {
    let bad = |s: String| Err(GridError::Malformed(s));
    if c.version != GRID_VERSION {
        return bad(format!(
            "certificate.version: {} (this build reads version {GRID_VERSION})",
            c.version
        ));
    }
    let states: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    let found: Vec<&str> = c.states.iter().map(String::as_str).collect();
    super::same_names("certificate.states", "", &found, &states).map_err(GridError::Malformed)?;
    let texts: Vec<String> = controller.iter().map(|u| u.to_string()).collect();
    if c.controller_text != texts {
        return bad(format!(
            "certificate.controller_text: {:?} is not the controller proved ({texts:?})",
            c.controller_text
        ));
    }
    if c.horizon != p.horizon {
        return bad(format!(
            "certificate.horizon: {} where the problem's is {}",
            c.horizon, p.horizon
        ));
    }
    let grid = Grid::new(c.cuts.clone(), states.len())?;
    let steps = p.horizon as usize + 1;
    if c.log10_b.len() != steps {
        return Err(GridError::Shape {
            at: String::new(),
            expected: steps,
            found: c.log10_b.len(),
        });
    }
    for (k, row) in c.log10_b.iter().enumerate() {
        if row.len() != grid.len() {
            return Err(GridError::Shape {
                at: format!("[{k}]"),
                expected: grid.len(),
                found: row.len(),
            });
        }
        if let Some(i) = row.iter().position(|s| !s.is_finite()) {
            return bad(format!(
                "certificate.log10_b[{k}][{i}]: not a finite number"
            ));
        }
    }
    Ok(grid)
}

/// Re-proves a grid certificate: every fixed cell at 1 at every step, every free cell's
/// Bellman inequality at every step `k < T_d` (recomputed with this module's own interval
/// arithmetic), and the stated bound at or above `ϰ`.
pub fn check(
    p: &CsbcProblem,
    controller: &[Poly],
    c: &GridCertificate,
) -> Result<GridProof, GridError> {
    let grid = check_shape(p, controller, c)?;
    let cl = closed_loop(p, controller)?;
    let lay = layout(p, &cl, grid)?;
    let fail = |step: usize, flat: usize, required: f64, what: &str| {
        let cell_box = lay
            .grid
            .cell(flat)
            .iter()
            .zip(&p.states)
            .map(|((lo, hi), v)| format!("{} ∈ [{lo}, {hi}]", v.name()))
            .collect::<Vec<_>>()
            .join(", ");
        GridError::Inequality {
            step,
            flat,
            cell: lay.grid.index(flat),
            cell_box,
            claimed: c.log10_b[step][flat],
            required,
            what: what.to_string(),
        }
    };
    for (k, row) in c.log10_b.iter().enumerate() {
        for (i, kind) in lay.kinds.iter().enumerate() {
            if *kind != CellKind::Free && row[i] < 0.0 {
                return Err(fail(k, i, 0.0, &format!("fixed value 1 ({kind:?} cell)")));
            }
        }
    }
    let mut inequalities = 0;
    for k in 0..p.horizon as usize {
        for (i, e) in bellman_step(&lay, &c.log10_b[k + 1])
            .into_iter()
            .enumerate()
        {
            let Some(e) = e else { continue };
            inequalities += 1;
            if read_down(c.log10_b[k][i]) < e {
                return Err(fail(k, i, store(e), "Bellman inequality"));
            }
        }
    }
    let lk = ln_kappa(p, &lay.grid, &c.log10_b[0]);
    let (bound, log10_bound) = (exp_up(lk).min(1.0), store(lk));
    if c.bound < bound {
        return Err(GridError::Bound {
            field: "bound".into(),
            claimed: c.bound,
            proved: bound,
        });
    }
    if c.log10_bound < log10_bound {
        return Err(GridError::Bound {
            field: "log10_bound".into(),
            claimed: c.log10_bound,
            proved: log10_bound,
        });
    }
    Ok(GridProof {
        bound,
        log10_bound,
        cells: lay.grid.len(),
        free_cells: lay.kinds.iter().filter(|k| **k == CellKind::Free).count(),
        inequalities,
    })
}
