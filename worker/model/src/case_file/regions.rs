//! The `[regions]` section (the atomic propositions: a box or union of boxes, optional
//! inequalities, and a quantifier over the subsystems) and the `[safety]` task over them.

use super::sets::{boxset, inequalities};
use super::symbols::{Role, Symbols};
use super::toml::{join, list, suggestion, truncated, Src, Tbl, Val};
use super::R;
use crate::limits::MAX_BOXES;
use crate::types::{Quantifier, Region, Safety, SetSpec, SubsystemTemplate};

pub(super) fn regions(
    src: &Src,
    t: &Tbl,
    sub: &SubsystemTemplate,
    syms: &Symbols,
) -> R<Vec<Region>> {
    let mut out = Vec::new();
    for e in t.entries() {
        if e.name == smallgain_spec::ELSE || e.name == smallgain_spec::SINK {
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "the region name `{}` is reserved (`else` labels the states in no region, \
                     `⊥` is the rejecting sink of an automaton); rename the region",
                    e.name
                ),
            ));
        }
        let rt = e.table(
            src,
            "a region: a table such as { box = { x = [0, 1] }, quantifier = \"all\" }",
        )?;
        rt.deny_unknown(src, &["box", "boxes", "inequalities", "quantifier"])?;
        let boxes_list = match (rt.get("box"), rt.get("boxes")) {
            (Some(b), None) => vec![boxset(src, &b, &sub.states, Role::State)?],
            (None, Some(bs)) => {
                let items = bs.array(src, "an array of boxes such as [{ x = [0, 1] }]")?;
                if items.is_empty() {
                    return Err(bs.msg(src, "empty union of boxes; expected at least one box"));
                }
                super::sets::not_too_many_boxes(src, &bs, items.len())?;
                items
                    .iter()
                    .map(|b| boxset(src, b, &sub.states, Role::State))
                    .collect::<R<Vec<_>>>()?
            }
            (Some(_), Some(bs)) => {
                return Err(src.err(
                    bs.key_at,
                    &bs.key,
                    "a region has either `box` or `boxes`, not both",
                ))
            }
            (None, None) => return Err(src.err(
                rt.at,
                &join(&rt.key, "box"),
                "missing the region's set; expected `box = { ... }` or `boxes = [{ ... }, ...]`",
            )),
        };
        let mut set = SetSpec {
            boxes: boxes_list,
            ..SetSpec::default()
        };
        if let Some(v) = rt.get("inequalities") {
            inequalities(src, &v, syms, &sub.parameters, &mut set)?;
        }
        let quantifier = match rt.get("quantifier") {
            None => Quantifier::All,
            Some(q) => match q.str(src, "`all` or `any`")? {
                "all" => Quantifier::All,
                "any" => Quantifier::Any,
                other => {
                    return Err(q.msg(
                        src,
                        format!(
                            "unknown quantifier {}; expected `all` (every subsystem in the set) \
                             or `any` (some subsystem in the set)",
                            truncated(other)
                        ),
                    ))
                }
            },
        };
        let total: usize = out
            .iter()
            .map(|r: &Region| r.set.boxes.len())
            .sum::<usize>()
            + set.boxes.len();
        if total > MAX_BOXES {
            return Err(e.msg(
                src,
                format!(
                    "the regions have {total} boxes in all, above the limit of {MAX_BOXES} boxes \
                     over all regions; expected fewer boxes"
                ),
            ));
        }
        out.push(Region {
            name: e.name.clone(),
            quantifier,
            set,
        });
    }
    if out.is_empty() {
        return Err(src.err(
            t.at,
            &t.key,
            "no regions; expected at least the initial and an unsafe region",
        ));
    }
    Ok(out)
}

pub(super) fn safety(src: &Src, t: &Tbl, regions: &[Region]) -> R<Safety> {
    t.deny_unknown(src, &["initial", "unsafe", "horizon", "require"])?;
    let names: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
    let region = |v: &Val| -> R<String> {
        let name = v.str(src, "a region name as a string")?;
        if !names.contains(&name) {
            return Err(v.msg(
                src,
                format!(
                    "no region named {}{}; the regions are {}",
                    truncated(name),
                    suggestion(name, &names),
                    list(&names)
                ),
            ));
        }
        Ok(name.to_string())
    };
    let initial_v = t.req(src, "initial", "the name of the initial region")?;
    let initial = region(&initial_v)?;
    let unsafe_v = t.req(src, "unsafe", "an array of unsafe region names")?;
    let mut unsafe_regions = Vec::new();
    for e in unsafe_v.array(src, "an array of unsafe region names such as [\"p1\"]")? {
        let name = region(&e)?;
        if name == initial {
            return Err(e.msg(
                src,
                format!("`{name}` is the initial region; it cannot also be unsafe"),
            ));
        }
        if unsafe_regions.contains(&name) {
            return Err(e.msg(src, format!("`{name}` is listed twice")));
        }
        unsafe_regions.push(name);
    }
    if unsafe_regions.is_empty() {
        return Err(unsafe_v.msg(src, "no unsafe regions; expected at least one region name"));
    }
    let horizon = t
        .req(src, "horizon", "the horizon in steps (a positive integer)")?
        .int_in(
            src,
            1,
            i64::from(crate::limits::MAX_HORIZON),
            &format!(
                "a positive integer horizon (steps, at most {})",
                crate::limits::MAX_HORIZON
            ),
        )? as u32;
    Ok(Safety {
        initial,
        unsafe_regions,
        horizon,
    })
}
