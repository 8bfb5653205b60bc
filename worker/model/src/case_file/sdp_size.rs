//! The size of the SOS program a case asks for, estimated before anything is expanded: the
//! side of the largest Gram block of Lemma 6.1's program, refused above
//! [`Limits::max_gram`](crate::limits::Limits). The estimate is an upper bound of the bases
//! the synthesis uses (full monomial bases of half the degree; the Newton polytope can only
//! make them smaller):
//!
//! - the barrier `B`: degree `barrier_degree` in the states;
//! - the decrease condition (sos4): `E[B(f(x, λ(x), w))]` has degree `barrier_degree ×
//!   deg f`, where an input counts with the controller's degree (as a variable of its own for
//!   the relaxation), in the states, internal inputs and uncertain parameters (the noise is
//!   integrated out);
//! - an explicit `multiplier_degree` `m`: multipliers of degree `m` times the degree-2 box
//!   constraints;
//! - the outputs `h` (`‖h‖²` enters sos4);
//! - an inequality of the state set or of a region, of degree `g`.

use super::toml::{Src, Tbl};
use super::R;
use crate::limits::{gram_side, Limits, MAX_GRAM_VAR};
use crate::types::{Case, ControllerMethod};
use smallgain_poly::{Expr, MulOp};

/// The degree of `e` with each symbol weighted by `weight` (`None`: not a polynomial, e.g.
/// `sin`, or a division by a variable), saturating.
fn weighted_degree(e: &Expr, weight: &dyn Fn(&str) -> u64) -> Option<u64> {
    Some(match e {
        Expr::Num(_) => 0,
        Expr::Sym { name, .. } => weight(name),
        Expr::Neg(e) => weighted_degree(e, weight)?,
        Expr::Sum { first, rest } => {
            let mut d = weighted_degree(first, weight)?;
            for (_, t) in rest {
                d = d.max(weighted_degree(t, weight)?);
            }
            d
        }
        Expr::Product { first, rest } => {
            let mut d = weighted_degree(first, weight)?;
            for (op, f, _) in rest {
                let df = weighted_degree(f, weight)?;
                match op {
                    MulOp::Mul => d = d.saturating_add(df),
                    MulOp::Div if df > 0 => return None,
                    MulOp::Div => {}
                }
            }
            d
        }
        Expr::Pow { base, exp, .. } => {
            weighted_degree(base, weight)?.saturating_mul(u64::from(*exp))
        }
        Expr::Call { args, .. } => {
            for a in args {
                if weighted_degree(a, weight)? > 0 {
                    return None;
                }
            }
            0
        }
    })
}

/// What drives the largest block, for the message and its location.
enum Driver {
    Barrier,
    Dynamics(usize),
    Multiplier,
    Outputs,
    Inequality,
}

/// The estimated largest Gram block side of `case`'s SOS program (what `check` and every
/// case-file parse compare with the `max_gram` limit, [`Limits`]): for a caller that changes a
/// parsed case (a diagnosis proposing a higher degree) and must not propose what `check`
/// would refuse.
pub fn largest_gram_block(case: &Case) -> u64 {
    largest(case, u64::MAX).0
}

/// The largest block: `(side, degree, variables, what drives it)`; with the barrier's own block
/// above `max_gram`, that block (it is named first).
fn largest(case: &Case, max_gram: u64) -> (u64, u64, u64, Driver) {
    let sub = &case.subsystem;
    let syn = &case.synthesis;
    let relax = syn.method == ControllerMethod::Relaxation;
    let states = |n: &str| u64::from(sub.states.iter().any(|s| s == n));
    let controller_degree = syn
        .controller
        .iter()
        .flatten()
        .filter_map(|c| weighted_degree(c, &states))
        .fold(u64::from(syn.controller_degree), u64::max);
    let input_weight = if relax { 1 } else { controller_degree };
    let weight = |n: &str| {
        if sub.inputs.iter().any(|s| s == n) {
            input_weight
        } else {
            u64::from(
                sub.states.iter().any(|s| s == n)
                    || sub.internal_inputs.iter().any(|s| s == n)
                    || sub.uncertain.iter().any(|(s, _)| s == n),
            )
        }
    };
    let nx = sub.states.len() as u64;
    let nv = nx
        + sub.internal_inputs.len() as u64
        + sub.uncertain.len() as u64
        + if relax { sub.inputs.len() as u64 } else { 0 };
    let d = u64::from(syn.barrier_degree);
    let mut worst = (gram_side(nx, d), d, nx, Driver::Barrier);
    // The barrier's own block is named first when it alone is too large.
    let barrier_too_large = worst.0 > max_gram;
    let mut consider = |side: u64, degree: u64, vars: u64, why: Driver| {
        if side > worst.0 && !barrier_too_large {
            worst = (side, degree, vars, why);
        }
    };
    for (k, f) in sub.dynamics.iter().enumerate() {
        if let Some(df) = weighted_degree(f, &weight) {
            let deg = d.saturating_mul(df.max(1)).max(2);
            consider(gram_side(nv, deg), deg, nv, Driver::Dynamics(k));
        }
    }
    if let Some(m) = syn.multiplier_degree {
        let deg = u64::from(m) + 2;
        consider(gram_side(nv, deg), deg, nv, Driver::Multiplier);
    }
    for h in &sub.outputs {
        if let Some(dh) = weighted_degree(h, &states) {
            let deg = dh.saturating_mul(2);
            consider(gram_side(nv, deg), deg, nv, Driver::Outputs);
        }
    }
    let region_ineqs = case.regions.iter().flat_map(|r| &r.set.ineqs);
    for g in sub.state_set.ineqs.iter().chain(region_ineqs) {
        if let Some(dg) = weighted_degree(g, &states) {
            consider(gram_side(nx, dg), dg, nx, Driver::Inequality);
        }
    }
    worst
}

/// Refuses a case whose estimated largest Gram block is above the limit.
pub(super) fn sdp_fits(src: &Src, root: &Tbl, case: &Case, limits: &Limits) -> R<()> {
    let (side, degree, vars, why) = largest(case, limits.max_gram);
    if side <= limits.max_gram {
        return Ok(());
    }
    let sub = &case.subsystem;
    let d = u64::from(case.synthesis.barrier_degree);
    let nx = sub.states.len() as u64;
    let get = |path: &[&str]| -> Option<(usize, String)> {
        let mut t = root.get(path[0])?.table(src, "").ok()?;
        for (i, k) in path[1..].iter().enumerate() {
            let v = t.get(k)?;
            if i + 2 == path.len() {
                return Some((v.at, v.key.clone()));
            }
            t = v.table(src, "").ok()?;
        }
        Some((t.at, t.key.clone()))
    };
    let (place, what) = match why {
        Driver::Barrier => (
            get(&["synthesis", "barrier_degree"]),
            format!("the barrier of degree {d} in {nx} state(s)"),
        ),
        Driver::Dynamics(k) => (
            get(&["subsystem", "dynamics", sub.states[k].as_str()]),
            format!(
                "the decrease condition: the barrier of degree {d} composed with these dynamics \
                 has degree {degree} in {vars} variable(s)"
            ),
        ),
        Driver::Multiplier => (
            get(&["synthesis", "multiplier_degree"]),
            format!(
                "SOS multipliers of degree {} in {vars} variable(s)",
                degree - 2
            ),
        ),
        Driver::Outputs => (
            get(&["subsystem", "outputs"]),
            format!("the squared norm of the outputs has degree {degree} in {vars} variable(s)"),
        ),
        Driver::Inequality => (
            get(&["subsystem", "sets", "state"]),
            format!("a set inequality of degree {degree} in {nx} state(s)"),
        ),
    };
    let (at, key) = place
        .or_else(|| get(&["synthesis"]))
        .unwrap_or((root.at, String::new()));
    Err(src.err(
        at,
        &key,
        format!(
            "{what}; that needs a Gram block of side {} (C({vars} + {h}, {vars}) monomials), \
             above the limit of {}; expected lower degrees (or fewer variables), or raise the limit \
             with the environment variable {MAX_GRAM_VAR}=<side>",
            if side == u64::MAX {
                "more than 1.8e19".to_string()
            } else {
                side.to_string()
            },
            limits.max_gram,
            h = degree.div_ceil(2),
        ),
    ))
}
