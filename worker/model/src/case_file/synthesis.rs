//! The `[synthesis]` section: the degrees of the barrier, controller and SOS multipliers, the
//! method (`search`, `fixed`, `relaxation`, `cegis`), the gain budget, the margin, and the
//! controller — one polynomial per input — that `fixed` and `cegis` use and `search` starts from.

use super::expression::{expression, ExprRules};
use super::symbols::{Role, Symbols, STATE_ROLES};
use super::toml::{join, list_owned, suggestion, truncated, Src, Tbl, Val};
use super::R;
use crate::types::{ControllerMethod, SubsystemTemplate, SynthesisOptions};
use smallgain_poly::{Expr, MAX_DEGREE};
use std::collections::BTreeMap;

/// The `[synthesis]` table; every key is optional.
pub(super) fn synthesis(
    src: &Src,
    t: &Tbl,
    sub: &SubsystemTemplate,
    syms: &Symbols,
) -> R<SynthesisOptions> {
    t.deny_unknown(
        src,
        &[
            "barrier_degree",
            "controller_degree",
            "method",
            "controller",
            "gain_budget",
            "margin",
            "multiplier_degree",
            "forms",
            "budget",
            "grid_cells",
        ],
    )?;
    let mut o = SynthesisOptions::default();
    degrees_and_method(src, t, &mut o)?;
    budget_margin_multipliers(src, t, &mut o)?;
    controller(src, t, sub, syms, &mut o)?;
    o.forms = forms(src, t)?;
    o.grid_cells = grid_cells(src, t, sub.states.len())?;
    Ok(o)
}

/// The certificate forms the run may use (`forms = ["tube", "exp", "sos", "grid"]`; absent:
/// all). The names of `smallgain_barrier::forms::Form::ALL` (a test there keeps them equal).
pub const FORMS: [&str; 4] = ["tube", "exp", "sos", "grid"];

fn forms(src: &Src, t: &Tbl) -> R<Vec<String>> {
    let Some(v) = t.get("forms") else {
        return Ok(Vec::new());
    };
    let expected =
        "a non-empty list of certificate forms from \"tube\", \"exp\", \"sos\", \"grid\"";
    let items = v.array(src, expected)?;
    if items.is_empty() {
        return Err(v.bad(src, expected));
    }
    let mut out: Vec<String> = Vec::new();
    for it in items {
        let name = it.str(src, expected)?;
        if !FORMS.contains(&name) {
            return Err(it.msg(
                src,
                format!(
                    "unknown certificate form `{name}`; expected one of \"tube\", \"exp\", \"sos\", \"grid\""
                ),
            ));
        }
        if !out.iter().any(|f| f == name) {
            out.push(name.to_string());
        }
    }
    Ok(out)
}

/// `barrier_degree` (even), `controller_degree` and `method`.
fn degrees_and_method(src: &Src, t: &Tbl, o: &mut SynthesisOptions) -> R<()> {
    let max = i64::from(MAX_DEGREE);
    if let Some(v) = t.get("barrier_degree") {
        let d = v.int_in(
            src,
            2,
            max,
            &format!("an even barrier degree from 2 to {max}"),
        )?;
        if d % 2 != 0 {
            return Err(v.msg(
                src,
                format!("odd barrier degree {d}; expected an even degree (a barrier must be bounded below)"),
            ));
        }
        o.barrier_degree = d as u32;
    }
    if let Some(v) = t.get("controller_degree") {
        o.controller_degree =
            v.int_in(src, 0, max, &format!("a controller degree from 0 to {max}"))? as u32;
    }
    if let Some(v) = t.get("method") {
        o.method = method(src, &v)?;
    }
    Ok(())
}

/// `method`: `sos` names the default SOS method (`search`); `cegis` is the counter-example
/// guided synthesis of the paper's Section 6.2.
fn method(src: &Src, v: &Val) -> R<ControllerMethod> {
    Ok(
        match v.str(src, "`search`, `sos`, `fixed`, `relaxation` or `cegis`")? {
            "search" | "sos" => ControllerMethod::Search,
            "fixed" => ControllerMethod::Fixed,
            "relaxation" => ControllerMethod::Relaxation,
            "cegis" => ControllerMethod::Cegis,
            other => {
                return Err(v.msg(
                    src,
                    format!(
                        "unknown method {}{}; expected `search` (alias `sos`), `fixed`, `relaxation` or `cegis`",
                        truncated(other),
                        suggestion(other, &["search", "sos", "fixed", "relaxation", "cegis"])
                    ),
                ))
            }
        },
    )
}

/// The most cells the grid form's first grid may have (its cells per axis to the power of the
/// states).
pub const MAX_GRID_CELLS: u64 = 20_000;

/// `grid_cells`: the grid form's cells per axis, from 2, with at most [`MAX_GRID_CELLS`] cells.
fn grid_cells(src: &Src, t: &Tbl, states: usize) -> R<Option<u32>> {
    let Some(v) = t.get("grid_cells") else {
        return Ok(None);
    };
    let n = v.int_in(
        src,
        2,
        i64::from(u32::MAX),
        "a number of grid cells per axis from 2 (e.g. grid_cells = 400)",
    )?;
    let total = (n as u64).checked_pow(states as u32).unwrap_or(u64::MAX);
    if total > MAX_GRID_CELLS {
        return Err(v.msg(
            src,
            format!(
                "grid_cells = {n} gives {n}^{states} cells, more than the {MAX_GRID_CELLS} the grid \
                 form allows; expected at most {} per axis for {states} state(s)",
                (1..=MAX_GRID_CELLS)
                    .take_while(|k| k.checked_pow(states as u32).is_some_and(|c| c <= MAX_GRID_CELLS))
                    .last()
                    .unwrap_or(1)
            ),
        ));
    }
    Ok(Some(n as u32))
}

/// The largest `budget` a case may give (one week): a time, not a count to allocate.
pub const MAX_BUDGET_SECONDS: f64 = 604_800.0;

/// `gain_budget` in (0, 1), `budget` (seconds, positive), `margin` ≥ 0 and
/// `multiplier_degree` (even).
fn budget_margin_multipliers(src: &Src, t: &Tbl, o: &mut SynthesisOptions) -> R<()> {
    let max = i64::from(MAX_DEGREE);
    if let Some(v) = t.get("gain_budget") {
        let g = v.num(src)?;
        if !(g > 0.0 && g < 1.0) {
            return Err(v.msg(
                src,
                format!("gain budget {g} is outside (0, 1); expected 0 < gain_budget < 1"),
            ));
        }
        o.gain_budget = g;
    }
    if let Some(v) = t.get("budget") {
        let b = v.num(src)?;
        if !(b.is_finite() && b > 0.0 && b <= MAX_BUDGET_SECONDS) {
            return Err(v.msg(
                src,
                format!(
                    "time budget {b} is not a positive number of seconds up to \
                     {MAX_BUDGET_SECONDS}; expected e.g. budget = 60"
                ),
            ));
        }
        o.budget = Some(b);
    }
    if let Some(v) = t.get("margin") {
        let m = v.num(src)?;
        if m < 0.0 {
            return Err(v.msg(src, format!("negative margin {m}; expected margin >= 0")));
        }
        o.margin = m;
    }
    if let Some(v) = t.get("multiplier_degree") {
        let d = v.int_in(
            src,
            0,
            max,
            &format!("an even multiplier degree from 0 to {max}"),
        )?;
        if d % 2 != 0 {
            return Err(v.msg(
                src,
                format!("odd multiplier degree {d}; SOS multipliers have even degree"),
            ));
        }
        o.multiplier_degree = Some(d as u32);
    }
    Ok(())
}

/// `controller`: required by `fixed` and `cegis` (empty without inputs), the starting point
/// of `search`, refused by `relaxation`.
fn controller(
    src: &Src,
    t: &Tbl,
    sub: &SubsystemTemplate,
    syms: &Symbols,
    o: &mut SynthesisOptions,
) -> R<()> {
    match t.get("controller") {
        Some(v) => {
            if o.method == ControllerMethod::Relaxation {
                return Err(src.err(
                    v.key_at,
                    &v.key,
                    "method `relaxation` does not use a controller; remove `controller` or use \
                     method `search` (which starts from it) or `fixed`",
                ));
            }
            let (exprs, texts) = controller_table(src, &v, sub, syms, o)?;
            o.controller = Some(exprs);
            o.controller_text = Some(texts);
        }
        None if matches!(o.method, ControllerMethod::Fixed | ControllerMethod::Cegis)
            && sub.inputs.is_empty() =>
        {
            o.controller = Some(Vec::new());
            o.controller_text = Some(Vec::new());
        }
        None if matches!(o.method, ControllerMethod::Fixed | ControllerMethod::Cegis) => {
            return Err(src.err(
                t.at,
                &join(&t.key, "controller"),
                format!(
                    "method `{}` needs a controller; expected `controller = {{ {} = \"...\" }}` \
                     with one expression per input",
                    if o.method == ControllerMethod::Cegis {
                        "cegis"
                    } else {
                        "fixed"
                    },
                    sub.inputs[0]
                ),
            ))
        }
        None => {}
    }
    Ok(())
}

/// The controller table: one polynomial in the states per input, in `inputs` order (for
/// `search`, of degree at most `controller_degree`).
fn controller_table(
    src: &Src,
    v: &Val,
    sub: &SubsystemTemplate,
    syms: &Symbols,
    o: &SynthesisOptions,
) -> R<(Vec<Expr>, Vec<String>)> {
    let ct = v.table(
        src,
        "a table with one expression per input such as { u = \"-x\" }",
    )?;
    let rules = ExprRules {
        what: "a controller",
        allowed: &STATE_ROLES,
        polynomial_in: Some(&[Role::State]),
    };
    let mut by_input = BTreeMap::new();
    for e in ct.entries() {
        if !sub.inputs.contains(&e.name) {
            let what = match syms.role(&e.name) {
                Some(r) => format!("`{}` is {}, not an external input", e.name, r.name()),
                None => format!("`{}` is not an external input", e.name),
            };
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "{what}; a controller gives one expression per input (inputs: {})",
                    list_owned(&sub.inputs)
                ),
            ));
        }
        let c = expression(src, &e, syms, &sub.parameters, &rules)?;
        if o.method == ControllerMethod::Search {
            if let Some(d) = c.degree.filter(|&d| d > u64::from(o.controller_degree)) {
                return Err(e.msg(
                    src,
                    format!(
                        "the starting controller has degree {d} but `controller_degree` \
                         is {}; the search cannot start outside its controller space",
                        o.controller_degree
                    ),
                ));
            }
        }
        by_input.insert(e.name.clone(), c);
    }
    let mut exprs = Vec::new();
    let mut texts = Vec::new();
    for u in &sub.inputs {
        let Some(c) = by_input.remove(u) else {
            return Err(src.err(
                ct.at,
                &join(&ct.key, u),
                format!("missing the controller of input `{u}`; every input needs one"),
            ));
        };
        exprs.push(c.expr);
        texts.push(c.text);
    }
    Ok((exprs, texts))
}
