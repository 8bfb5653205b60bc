//! Sets and noise: boxes of intervals (`[subsystem.sets]`, regions), unions of boxes,
//! polynomial inequalities `g(x) >= 0`, and the noise distributions of `subsystem.noise`.

use super::expression::{expression, ExprRules};
use super::symbols::{Role, Symbols, STATE_ROLES};
use super::toml::{list_owned, suggestion, truncated, Node, Src, Val};
use super::R;
use crate::limits::MAX_BOXES;
use crate::types::{BoxSet, SetSpec};
use smallgain_poly::Distribution;
use std::collections::BTreeMap;
use toml_edit::Value;

pub(super) fn distribution(src: &Src, v: &Val) -> R<Distribution> {
    let expected = "a distribution: \"normal\" (standard), { normal = [mean, std] }, \
                    { uniform = [a, b] }, { exponential = rate }, { laplace = [mean, scale] } \
                    or { moments = [m1, m2, ...] }";
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "normal" => Ok(Distribution::StandardNormal),
            other => Err(v.msg(
                src,
                format!(
                    "unknown distribution {}; expected {expected}",
                    truncated(other)
                ),
            )),
        };
    }
    if !v.is_table() {
        return Err(v.bad(src, expected));
    }
    let t = v.table(src, expected)?;
    let inner = t.one_of(
        src,
        &["normal", "uniform", "exponential", "laplace", "moments"],
        "a distribution table",
    )?;
    match inner.name.as_str() {
        "normal" => {
            let (mean, std) = inner.pair(src, "`[mean, std]` (two finite numbers)")?;
            if std < 0.0 {
                return Err(inner.msg(
                    src,
                    format!(
                        "negative standard deviation {std}; expected `[mean, std]` with std >= 0"
                    ),
                ));
            }
            Ok(Distribution::Normal { mean, std })
        }
        "uniform" => {
            let (a, b) = inner.pair(src, "`[a, b]` (two finite numbers)")?;
            if a >= b {
                return Err(inner.msg(
                    src,
                    format!(
                        "uniform on [{a}, {b}] is empty or a point; expected `[a, b]` with a < b"
                    ),
                ));
            }
            Ok(Distribution::Uniform { a, b })
        }
        "exponential" => {
            let rate = inner.num(src)?;
            if !rate.is_finite() || rate < 1.0 / crate::limits::MAX_MAGNITUDE {
                return Err(inner.msg(
                    src,
                    format!(
                        "exponential rate {rate}; expected a finite rate >= {:e} (mean 1/rate \
                         within the range of a case's numbers)",
                        1.0 / crate::limits::MAX_MAGNITUDE
                    ),
                ));
            }
            Ok(Distribution::Exponential { rate })
        }
        "laplace" => {
            let (mean, scale) = inner.pair(src, "`[mean, scale]` (two finite numbers)")?;
            if scale <= 0.0 {
                return Err(inner.msg(
                    src,
                    format!("laplace scale {scale}; expected `[mean, scale]` with scale > 0"),
                ));
            }
            Ok(Distribution::Laplace { mean, scale })
        }
        _ => {
            let expected = "a non-empty array of raw moments `[E s, E s^2, ...]`";
            let items = inner.array(src, expected)?;
            if items.is_empty() {
                return Err(inner.bad(src, expected));
            }
            // E[sᵏ] of a variable within the range: at most MAX_MAGNITUDE^k (capped at 1e300).
            let m = crate::limits::MAX_MAGNITUDE;
            let moments = items
                .iter()
                .enumerate()
                .map(|(k, v)| v.num_within(src, m.powi(k as i32 + 1).min(1e300)))
                .collect::<R<Vec<f64>>>()?;
            Ok(Distribution::RawMoments(moments))
        }
    }
}

/// A box over `vars` (every one bounded, nothing else).
pub(super) fn boxset(src: &Src, v: &Val, vars: &[String], role: Role) -> R<BoxSet> {
    let example = vars.first().map_or("x", String::as_str);
    let t = v.table(
        src,
        &format!("a box: a table of intervals such as {{ {example} = [0, 1] }}"),
    )?;
    let mut found = BTreeMap::new();
    for e in t.entries() {
        if !vars.contains(&e.name) {
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "`{}` is not {}{}; this box may bound only the {} {}",
                    e.name,
                    role.name(),
                    suggestion(
                        &e.name,
                        &vars.iter().map(String::as_str).collect::<Vec<_>>()
                    ),
                    role.plural(),
                    list_owned(vars)
                ),
            ));
        }
        found.insert(e.name.clone(), e.interval(src)?);
    }
    let mut bounds = Vec::new();
    for var in vars {
        match found.get(var) {
            Some(&i) => bounds.push((var.clone(), i)),
            None => {
                return Err(src.err(
                    t.at,
                    &t.key,
                    format!(
                        "the box does not bound {} `{var}`; expected an interval for each of the \
                         {} {}",
                        role.name(),
                        role.plural(),
                        list_owned(vars)
                    ),
                ))
            }
        }
    }
    Ok(BoxSet { bounds })
}

/// One box (a table) or a union (a non-empty array of tables).
pub(super) fn boxes(src: &Src, v: &Val, vars: &[String], role: Role) -> R<Vec<BoxSet>> {
    if v.is_table() {
        return Ok(vec![boxset(src, v, vars, role)?]);
    }
    let items = v.array(src, "a box such as { x = [0, 1] } or an array of boxes")?;
    if items.is_empty() {
        return Err(v.msg(src, "empty union of boxes; expected at least one box"));
    }
    not_too_many_boxes(src, v, items.len())?;
    items.iter().map(|b| boxset(src, b, vars, role)).collect()
}

/// Refuses a union of more than [`MAX_BOXES`] boxes.
pub(super) fn not_too_many_boxes(src: &Src, v: &Val, n: usize) -> R<()> {
    if n > MAX_BOXES {
        return Err(v.msg(
            src,
            format!(
                "a union of {n} boxes, above the limit of {MAX_BOXES} boxes in one set; expected                  fewer boxes (merge adjacent ones, or use an inequality)"
            ),
        ));
    }
    Ok(())
}

pub(super) fn inequalities(
    src: &Src,
    v: &Val,
    syms: &Symbols,
    params: &BTreeMap<String, f64>,
    set: &mut SetSpec,
) -> R<()> {
    let rules = ExprRules {
        what: "an inequality g(x) >= 0",
        allowed: &STATE_ROLES,
        polynomial_in: Some(&[Role::State]),
    };
    for e in v.array(
        src,
        "an array of polynomial strings g(x), each meaning g(x) >= 0",
    )? {
        let c = expression(src, &e, syms, params, &rules)?;
        set.ineqs.push(c.expr);
        set.ineq_text.push(c.text);
    }
    Ok(())
}
