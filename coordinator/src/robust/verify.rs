//! Robust classes as `verify` (and the report loader) read them back: the classes are the
//! report's (`class_of`, each entry's representative and `parameter_box`), not recomputed, so
//! every claim that makes them sound is checked here: the case admits robust classes, each box
//! ranges over exactly the case's varying parameters, every subsystem is in one class, every
//! member shares its representative's in-degree and lies in its class's box, and each key is
//! the box's. The certificates are then re-proved over the boxes
//! (`crate::recheck::safety`, with [`smallgain_barrier::robust::box_job`]).

use super::{applicable, box_key};
use crate::report::schema::SafetyReport;
use smallgain_barrier::robust::ParameterBox;
use smallgain_compose::Class;
use smallgain_model::Case;

/// Whether a safety report's classes are robust (boxes).
pub fn is_robust(r: &SafetyReport) -> bool {
    r.classes.iter().any(|c| c.parameter_box.is_some())
}

/// The report's robust classes and their boxes, every failed condition passed to `check`
/// (`(false, what)`). A report whose classes cannot be formed at all (no box on an entry, a
/// `class_of` of the wrong length or out of range) gives `Err` after its check.
pub fn stored_classes(
    case: &Case,
    r: &SafetyReport,
    check: &mut dyn FnMut(bool, String),
) -> Result<(Vec<Class>, Vec<ParameterBox>), String> {
    let n = case.network.count;
    let names = match applicable(case) {
        Ok(v) => v,
        Err(e) => {
            let why = format!("robust classes are not sound for this case: {e}");
            check(false, why.clone());
            return Err(why);
        }
    };
    let shape_ok = r.class_of.len() == n && r.class_of.iter().all(|&k| k < r.classes.len());
    check(
        shape_ok,
        format!(
            "class_of: {n} subsystems, each in one of the {} classes",
            r.classes.len()
        ),
    );
    if !shape_ok {
        return Err("class_of does not fit the network".into());
    }
    let mut boxes = Vec::with_capacity(r.classes.len());
    for (k, e) in r.classes.iter().enumerate() {
        match &e.parameter_box {
            Some(b) => boxes.push(b.clone()),
            None => {
                check(
                    false,
                    format!("class {k}: a robust report's class without a box"),
                );
                return Err(format!("class {k} has no parameter_box"));
            }
        }
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); r.classes.len()];
    for (i, &k) in r.class_of.iter().enumerate() {
        members[k].push(i);
    }
    let degree = smallgain_model::in_neighbours(&case.network)
        .map_err(|e| format!("network: {e}"))?
        .iter()
        .map(Vec::len)
        .collect::<Vec<_>>();
    let mut classes = Vec::with_capacity(r.classes.len());
    for (k, (e, b)) in r.classes.iter().zip(&boxes).enumerate() {
        let axes: Vec<&String> = b.bounds.iter().map(|a| &a.0).collect();
        check(
            axes.iter().copied().eq(names.iter()) && b.bounds.iter().all(|(_, lo, hi)| lo <= hi),
            format!("class {k}: the box ranges over the varying parameters {names:?}"),
        );
        let rep = e.representative;
        if rep >= n {
            check(
                false,
                format!("class {k}: representative {rep} is not a subsystem"),
            );
            return Err(format!("class {k}: representative {rep} out of range"));
        }
        let m = &members[k];
        check(
            m.binary_search(&rep).is_ok() && m.len() == e.members,
            format!(
                "class {k}: {} member(s) with representative {rep} among them",
                m.len()
            ),
        );
        let d = degree.get(rep).copied().unwrap_or(usize::MAX);
        let outside: Vec<usize> = m
            .iter()
            .copied()
            .filter(|&i| degree[i] != d || !b.contains(&case.parameters_for(i)))
            .collect();
        check(
            outside.is_empty(),
            format!(
                "class {k}: every member has in-degree {d} and lies in the box{}",
                if outside.is_empty() {
                    String::new()
                } else {
                    format!(" ({} do not, e.g. subsystem {})", outside.len(), outside[0])
                }
            ),
        );
        classes.push(Class {
            key: box_key(d, b),
            representative: rep,
            members: m.clone(),
        });
    }
    Ok((classes, boxes))
}

/// A robust report's classes as it states them (keys as stored, members from `class_of`), for
/// reading it back (`report.md`, `simulate`); `None` if `class_of` does not fit. Not a check:
/// `verify` uses [`stored_classes`].
pub fn loaded_classes(r: &SafetyReport, n: usize) -> Option<Vec<Class>> {
    if r.class_of.len() != n || r.class_of.iter().any(|&k| k >= r.classes.len()) {
        return None;
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); r.classes.len()];
    for (i, &k) in r.class_of.iter().enumerate() {
        members[k].push(i);
    }
    Some(
        r.classes
            .iter()
            .zip(members)
            .map(|(e, m)| Class {
                key: e.key.clone(),
                representative: e.representative,
                members: m,
            })
            .collect(),
    )
}
