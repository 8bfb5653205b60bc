//! How the regions label the state set (first match in file order, then `else`): overlaps
//! between regions and the part of the state set no region covers, per subsystem (boxes
//! only; inequalities are noted, not intersected). `smallgain check` prints this.

use super::types::{BoxSet, Case, Interval, Quantifier};

/// Where the labels overlap and what they leave uncovered.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LabelCoverage {
    /// `(earlier region, later region, a common box)`: the earlier one wins (first match).
    pub overlaps: Vec<(String, String, BoxSet)>,
    /// Boxes of the state set in no region: labelled `else`.
    pub uncovered: Vec<BoxSet>,
    /// Pairs of `any` regions, which overlap in a network of ≥ 2 subsystems whenever one
    /// subsystem is in each.
    pub any_pairs: Vec<(String, String)>,
    /// Whether some region or the state set carries inequalities (ignored here).
    pub inequalities_ignored: bool,
    /// Whether the uncovered part was abandoned at [`MAX_PIECES`] pieces (`uncovered` is then
    /// empty: many boxes in several dimensions can cut the state set into `O(boxes^dim)`
    /// pieces).
    pub uncovered_abandoned: bool,
}

/// The most pieces the uncovered part of the state set is cut into before it is abandoned.
pub const MAX_PIECES: usize = 10_000;

fn intersect(a: &BoxSet, b: &BoxSet) -> Option<BoxSet> {
    let mut out = a.clone();
    for (v, i) in &b.bounds {
        match out.bounds.iter_mut().find(|(w, _)| w == v) {
            Some((_, j)) => {
                let lo = j.lo.max(i.lo);
                let hi = j.hi.min(i.hi);
                if lo > hi {
                    return None;
                }
                *j = Interval { lo, hi };
            }
            None => out.bounds.push((v.clone(), *i)),
        }
    }
    Some(out)
}

/// Whether the closed boxes `a` and `b` have no common point (checked without allocating).
fn disjoint(a: &BoxSet, b: &BoxSet) -> bool {
    b.bounds.iter().any(|(v, i)| {
        a.bounds
            .iter()
            .find(|(w, _)| w == v)
            .is_some_and(|(_, j)| j.lo.max(i.lo) > j.hi.min(i.hi))
    })
}

/// `a \ b` as boxes (closed boxes; shared faces are kept on both sides).
fn subtract(a: &BoxSet, b: &BoxSet) -> Vec<BoxSet> {
    let Some(common) = intersect(a, b) else {
        return vec![a.clone()];
    };
    let mut out = Vec::new();
    let mut rest = a.clone();
    for (v, c) in &common.bounds {
        let Some(k) = rest.bounds.iter().position(|(w, _)| w == v) else {
            continue;
        };
        let r = rest.bounds[k].1;
        if r.lo < c.lo {
            let mut piece = rest.clone();
            piece.bounds[k].1 = Interval { lo: r.lo, hi: c.lo };
            out.push(piece);
        }
        if c.hi < r.hi {
            let mut piece = rest.clone();
            piece.bounds[k].1 = Interval { lo: c.hi, hi: r.hi };
            out.push(piece);
        }
        rest.bounds[k].1 = *c;
    }
    out
}

/// The label coverage of `case`'s regions over its state set.
pub fn label_coverage(case: &Case) -> LabelCoverage {
    let mut cov = LabelCoverage {
        inequalities_ignored: !case.subsystem.state_set.ineq_text.is_empty()
            || case.regions.iter().any(|r| !r.set.ineq_text.is_empty()),
        ..LabelCoverage::default()
    };
    for (i, a) in case.regions.iter().enumerate() {
        for b in &case.regions[i + 1..] {
            if let Some(common) = a
                .set
                .boxes
                .iter()
                .flat_map(|x| {
                    b.set
                        .boxes
                        .iter()
                        .filter(move |y| !disjoint(x, y))
                        .filter_map(move |y| intersect(x, y))
                })
                .next()
            {
                cov.overlaps.push((a.name.clone(), b.name.clone(), common));
            }
            if a.quantifier == Quantifier::Any
                && b.quantifier == Quantifier::Any
                && case.network.count > 1
            {
                cov.any_pairs.push((a.name.clone(), b.name.clone()));
            }
        }
    }
    let mut left: Vec<BoxSet> = case.subsystem.state_set.boxes.clone();
    for r in &case.regions {
        for b in &r.set.boxes {
            // Most pieces miss most boxes: only those that meet `b` are replaced (in place,
            // order kept), the others are neither copied nor moved.
            let hits: Vec<usize> = (0..left.len())
                .filter(|&k| !disjoint(&left[k], b))
                .collect();
            for &k in hits.iter().rev() {
                let pieces = subtract(&left[k], b);
                left.splice(k..=k, pieces);
            }
            left.retain(|b| b.bounds.iter().all(|(_, i)| i.lo < i.hi));
            if left.len() > MAX_PIECES {
                cov.uncovered_abandoned = true;
                return cov;
            }
        }
    }
    cov.uncovered = left;
    cov
}

/// `x ∈ [lo, hi], …` for messages.
pub fn describe(b: &BoxSet) -> String {
    b.bounds
        .iter()
        .map(|(v, i)| format!("{v} ∈ [{}, {}]", i.lo, i.hi))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case_file;

    #[test]
    fn kuramoto_regions_touch_at_pi_and_leave_gaps() {
        let text = include_str!("../../../examples/kuramoto.toml");
        let case = case_file::parse(text, "kuramoto.toml").expect("parses");
        let cov = label_coverage(&case);
        assert_eq!(cov.overlaps.len(), 1, "{:?}", cov.overlaps);
        assert_eq!(
            (cov.overlaps[0].0.as_str(), cov.overlaps[0].1.as_str()),
            ("p2", "p3")
        );
        // X^6: the gaps between the six regions.
        assert_eq!(cov.uncovered.len(), 4, "{:?}", cov.uncovered);
        assert!(cov.any_pairs.contains(&("p0".into(), "p2".into())));
    }
}
