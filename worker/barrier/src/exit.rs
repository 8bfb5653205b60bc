//! The certified event at leaving the state set `X` (docs/soundness.md, §2 and §4).
//!
//! Definition 3.2's conditions hold on `X` only, and with unbounded noise the state can land
//! anywhere. A certificate therefore proves one of two extra obligations on the complement of
//! `X` (in the certificate's coordinates, the box of `X`):
//!
//! - (i) `B ≥ β` on `ℝⁿ \ X`: leaving `X` is then as bad as reaching `Xu`, and the bound
//!   covers the event **"reach `Xu` or leave `X`"**;
//! - (ii) `B ≥ 0` on `ℝⁿ \ X`: the process stopped at its first exit from the decrease domain
//!   is a non-negative c-martingale (Kushner's inequality needs that), and the bound covers
//!   **"reach `Xu` before leaving `X`"** (a run stopped at exit is not a violation).
//!
//! (i) is tried first (it is the stronger statement with the same `ϰ`), then (ii). The
//! complement is unbounded; it is split into the slabs `{z_k ≤ lo_k} ∪ {z_k ≥ hi_k}` of a box
//! `[−R, R]ⁿ`, proved by interval branch and bound, and the far region `‖z‖_∞ ≥ R`, proved by
//! growth: with `B = B_n + (lower degrees)`, `n` even, `B_n ≥ m > 0` proved on the faces of
//! `[−1, 1]ⁿ` and `L = Σ|coefficients of degree < n|`, for `t = ‖z‖_∞ ≥ 1`
//! `B(z) ≥ m tⁿ − L tⁿ⁻¹ = tⁿ⁻¹(m t − L)`, which is `≥ level` once `t ≥ R = max(1, (L + level)/m)`.
//!
//! A tube certificate ([`crate::forms::tube`]) proves `R_tube ⊆ X`, so leaving `X` needs a
//! noise draw beyond its radius, which its tail term already counts: event (i).
//!
//! With extra inequalities in `X` (`g(x) ≥ 0`), the proofs hold on the box of `X`, not on `X`:
//! only (ii) is certified then.

use crate::certificate::{Certificate, CertificateMethod, ConditionCheck, Verification};
use crate::problem::CsbcProblem;
use crate::verify::{check, Condition};
use serde::{Deserialize, Serialize};
use smallgain_poly::{point, IntervalPoly, Poly, Var};
use std::time::Duration;

/// The event a certificate's bound covers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CertifiedEvent {
    /// (i) "reach `Xu` or leave `X`" (`B ≥ β` proved outside `X`, or a tube inside `X`).
    ReachUnsafeOrLeaveStateSet,
    /// (ii) "reach `Xu` before leaving `X`" (`B ≥ 0` proved outside `X`): a run that leaves
    /// `X` first is stopped there and is not a violation.
    ReachUnsafeBeforeLeavingStateSet,
    /// No exit obligation proved (no verified certificate).
    #[default]
    None,
}

impl CertifiedEvent {
    /// The sentence reports print.
    pub fn describe(self) -> &'static str {
        match self {
            CertifiedEvent::ReachUnsafeOrLeaveStateSet => {
                "reach the unsafe set or leave the state set X (leaving X counts as a violation)"
            }
            CertifiedEvent::ReachUnsafeBeforeLeavingStateSet => {
                "reach the unsafe set before leaving the state set X (a run is stopped when it \
                 leaves X; that is not a violation)"
            }
            CertifiedEvent::None => "none (no certificate)",
        }
    }

    /// The network's event from its subsystems': (i) when every subsystem certifies (i) and
    /// the unsafe set is reached by one subsystem (`any`); otherwise (ii). (ii) holds for
    /// every verified certificate, since (i) implies it.
    pub fn network(per_class: impl IntoIterator<Item = CertifiedEvent>, any: bool) -> Self {
        let mut all_i = any;
        for e in per_class {
            match e {
                CertifiedEvent::ReachUnsafeOrLeaveStateSet => {}
                _ => all_i = false,
            }
        }
        if all_i {
            CertifiedEvent::ReachUnsafeOrLeaveStateSet
        } else {
            CertifiedEvent::ReachUnsafeBeforeLeavingStateSet
        }
    }
}

/// Name prefix of the (i) conditions.
const PREFIX_I: &str = "exit (i)";
/// Name prefix of the (ii) conditions.
const PREFIX_II: &str = "exit (ii)";

/// The exit conditions for barrier `b` in the coordinates of `p` (its `x_box` the box of `X`):
/// (i) with level `beta` if it is proved (and `X` is a box), else (ii) with level 0. The
/// returned checks are all proved exactly when one of the two is.
pub fn exit_checks(p: &CsbcProblem, b: &Poly, beta: f64, seconds: f64) -> Vec<ConditionCheck> {
    if p.state_ineqs.is_empty() {
        let i = level_checks(p, b, beta, PREFIX_I, seconds);
        if i.iter().all(|c| c.proved) {
            return i;
        }
    }
    level_checks(p, b, 0.0, PREFIX_II, seconds)
}

/// The event a verified certificate covers, from its method and its verification.
pub fn event_of(p: &CsbcProblem, c: &Certificate) -> CertifiedEvent {
    event_from(p, c.method, &c.verification)
}

/// [`event_of`] from the parts.
pub fn event_from(p: &CsbcProblem, method: CertificateMethod, v: &Verification) -> CertifiedEvent {
    if !v.verified {
        return CertifiedEvent::None;
    }
    let has = |prefix: &str| v.conditions.iter().any(|c| c.name.starts_with(prefix));
    match method {
        CertificateMethod::Tube if p.state_ineqs.is_empty() => {
            CertifiedEvent::ReachUnsafeOrLeaveStateSet
        }
        CertificateMethod::Tube => CertifiedEvent::ReachUnsafeBeforeLeavingStateSet,
        // Outside the grid and on cells not proved inside `X` the table's value is 1.
        CertificateMethod::Grid => CertifiedEvent::ReachUnsafeOrLeaveStateSet,
        _ if has(PREFIX_I) => CertifiedEvent::ReachUnsafeOrLeaveStateSet,
        _ if has(PREFIX_II) => CertifiedEvent::ReachUnsafeBeforeLeavingStateSet,
        _ => CertifiedEvent::None,
    }
}

fn failed(name: String) -> ConditionCheck {
    ConditionCheck {
        name,
        sampled_min: f64::NEG_INFINITY,
        proved_lower_bound: None,
        proved: false,
        witness: None,
        boxes: 0,
    }
}

/// `B ≥ level` on `ℝⁿ \ X`: the growth condition and the slabs (module documentation).
fn level_checks(
    p: &CsbcProblem,
    b: &Poly,
    level: f64,
    prefix: &str,
    seconds: f64,
) -> Vec<ConditionCheck> {
    let time = Duration::from_secs_f64(seconds);
    let what = if level > 0.0 { "B >= beta" } else { "B >= 0" };
    let axes: Vec<(Var, f64, f64)> = p.x_box.vars();
    if axes.is_empty() || axes.iter().any(|a| !a.1.is_finite() || !a.2.is_finite()) {
        return vec![failed(format!(
            "{prefix}: {what} outside X (X is not a bounded box)"
        ))];
    }
    let n = b.degree();
    let mut top = Poly::zero();
    let mut lower = 0.0f64;
    for (m, c) in b.terms() {
        if m.degree() == n {
            top = &top + &Poly::term(m.clone(), *c);
        } else {
            lower += c.abs();
        }
    }
    lower *= 1.0 + 1e-12 * (b.len() as f64 + 1.0);
    let mut out = Vec::new();
    let radius = if n == 0 {
        // A constant: the slabs of [−1, 1]ⁿ decide it, and it is the same everywhere.
        1.0
    } else {
        let (m, checks) = top_minimum(&top, &axes, n, prefix, time);
        out.extend(checks);
        let Some(m) = m else {
            out.push(failed(format!(
                "{prefix}: {what} far from X (the top-degree part of B is not positive)"
            )));
            return out;
        };
        (((lower + level) / m) * (1.0 + 1e-9)).max(1.0)
    };
    for (v, side, bound, domain) in slabs(&axes, radius) {
        let cond = Condition {
            name: format!("{prefix}: {what} where {v} {side} {bound} (R = {radius:.3e})"),
            poly: IntervalPoly::from_poly(b).sub(&IntervalPoly::constant(point(level))),
            domain,
        };
        out.push(check(&cond, time));
    }
    out
}

/// One slab of `[−R, R]ⁿ \ X`: the variable, its side (`<=`, `>=`), the bound of `X` and the box.
type Slab = (Var, &'static str, f64, Vec<(Var, f64, f64)>);

/// The slabs of `[−R, R]ⁿ` outside the box `axes` (`R` at least the box's extent), each
/// reaching `δ` into the box (covers the outward rounding of the centring).
fn slabs(axes: &[(Var, f64, f64)], radius: f64) -> Vec<Slab> {
    let mut out = Vec::new();
    let r = axes
        .iter()
        .fold(radius, |r, a| r.max(a.1.abs()).max(a.2.abs()))
        * (1.0 + 1e-12);
    for (k, &(v, lo, hi)) in axes.iter().enumerate() {
        let delta = 1e-9 * (hi - lo).abs().max(1e-300);
        for (side, bound, a, z) in [("<=", lo, -r, lo + delta), (">=", hi, hi - delta, r)] {
            if a >= z {
                continue;
            }
            let domain: Vec<(Var, f64, f64)> = axes
                .iter()
                .enumerate()
                .map(|(j, &(w, _, _))| if j == k { (v, a, z) } else { (w, -r, r) })
                .collect();
            out.push((v, side, bound, domain));
        }
    }
    out
}

/// The boxes on which `B ≥ 0` must be proved outside `X` for (ii), beyond which the growth
/// bound of `B` already gives `B ≥ 0` (`None`: `B` does not grow, or `X` is unbounded). What
/// tightening shifts `B` up on, so that the printed barrier passes (ii) with a little room.
pub fn outside_boxes(p: &CsbcProblem, b: &Poly) -> Option<Vec<Vec<(Var, f64, f64)>>> {
    let axes: Vec<(Var, f64, f64)> = p.x_box.vars();
    if axes.is_empty() || axes.iter().any(|a| !a.1.is_finite() || !a.2.is_finite()) {
        return None;
    }
    let n = b.degree();
    let radius = if n == 0 {
        1.0
    } else {
        let mut top = Poly::zero();
        let mut lower = 0.0f64;
        for (m, c) in b.terms() {
            if m.degree() == n {
                top = &top + &Poly::term(m.clone(), *c);
            } else {
                lower += c.abs();
            }
        }
        let (m, _) = top_minimum(&top, &axes, n, "", Duration::from_secs(5));
        // Twice the radius of B itself: a shifted B (larger constant) has a larger one.
        (2.0 * lower * (1.0 + 1e-9) / m?).max(2.0)
    };
    Some(slabs(&axes, radius).into_iter().map(|s| s.3).collect())
}

/// A proved `m > 0` with `top ≥ m` on the faces of `[−1, 1]ⁿ` (`top` homogeneous of degree
/// `deg`), with the face checks.
fn top_minimum(
    top: &Poly,
    axes: &[(Var, f64, f64)],
    deg: u32,
    prefix: &str,
    time: Duration,
) -> (Option<f64>, Vec<ConditionCheck>) {
    if deg % 2 == 1 {
        return (None, Vec::new());
    }
    // The sampled minimum over the faces, then `top ≥ m/2` proved on every face.
    let faces: Vec<Vec<(Var, f64, f64)>> = (0..axes.len())
        .flat_map(|k| {
            [-1.0, 1.0].into_iter().map(move |s| {
                axes.iter()
                    .enumerate()
                    .map(|(j, &(w, _, _))| if j == k { (w, s, s) } else { (w, -1.0, 1.0) })
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let sampled = faces
        .iter()
        .filter_map(|f| {
            let d = smallgain_verify::BoxDomain::new(f.clone()).ok()?;
            smallgain_verify::sample_min(top, &d, 41, true)
                .ok()
                .map(|s| s.min_value)
        })
        .fold(f64::INFINITY, f64::min);
    if !(sampled.is_finite() && sampled > 0.0) {
        return (None, Vec::new());
    }
    let m = 0.5 * sampled;
    let checks: Vec<ConditionCheck> = faces
        .into_iter()
        .enumerate()
        .map(|(i, domain)| {
            let cond = Condition {
                name: format!(
                    "{prefix}: top-degree part of B >= {m:.6e} on face {i} of the unit cube"
                ),
                poly: IntervalPoly::from_poly(top).sub(&IntervalPoly::constant(point(m))),
                domain,
            };
            check(&cond, time)
        })
        .collect();
    let ok = checks.iter().all(|c| c.proved);
    (ok.then_some(m), checks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Piece;

    fn problem_1d(lo: f64, hi: f64) -> CsbcProblem {
        let text = include_str!("../../../examples/room.toml");
        let case = smallgain_model::case_file::parse(text, "room.toml").expect("parses");
        let mut p = CsbcProblem::from_case(&case, 0).expect("problem");
        p.x_box = Piece {
            bounds: vec![("T".into(), lo, hi)],
        };
        p
    }

    #[test]
    fn growth_and_slabs_decide_the_event() {
        let x = Poly::var(Var::new("T"));
        let p = problem_1d(-1.0, 1.0);
        // 1.01 x²: ≥ 1 outside [−1, 1] and a little inside (the slabs reach 10⁻⁹ into X), so
        // (i) with β = 1.
        let c = exit_checks(&p, &x.pow(2).scale(1.01), 1.0, 5.0);
        assert!(c.iter().all(|c| c.proved), "{c:?}");
        assert!(c[0].name.starts_with(PREFIX_I));
        // x² − 0.5 x⁴ + … is not bounded below: neither.
        let bad = &x.pow(2) - &x.pow(4).scale(0.5);
        let c = exit_checks(&p, &bad, 1.0, 5.0);
        assert!(!c.iter().all(|c| c.proved));
        // 0.01 (x − 3)² + 10⁻³: > 0 everywhere but < 1 near 3: (ii).
        let dip = &(&x - &Poly::constant(3.0)).pow(2).scale(0.01) + &Poly::constant(1e-3);
        let c = exit_checks(&p, &dip, 1.0, 5.0);
        assert!(c.iter().all(|c| c.proved), "{c:?}");
        assert!(c[0].name.starts_with(PREFIX_II));
        // Negative just outside X: neither.
        let neg = &(&x - &Poly::constant(2.0)).pow(2) - &Poly::constant(0.1);
        assert!(!exit_checks(&p, &neg, 1.0, 5.0).iter().all(|c| c.proved));
        // An odd degree is never bounded below.
        assert!(!exit_checks(&p, &x.pow(3), 1.0, 5.0)
            .iter()
            .all(|c| c.proved));
    }

    #[test]
    fn network_event() {
        use CertifiedEvent::*;
        assert_eq!(
            CertifiedEvent::network([ReachUnsafeOrLeaveStateSet; 2], true),
            ReachUnsafeOrLeaveStateSet
        );
        assert_eq!(
            CertifiedEvent::network([ReachUnsafeOrLeaveStateSet; 2], false),
            ReachUnsafeBeforeLeavingStateSet
        );
        assert_eq!(
            CertifiedEvent::network(
                [ReachUnsafeOrLeaveStateSet, ReachUnsafeBeforeLeavingStateSet],
                true
            ),
            ReachUnsafeBeforeLeavingStateSet
        );
    }
}
