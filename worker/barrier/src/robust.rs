//! Robust classes: one certificate for every subsystem whose (heterogeneous) parameters lie in
//! a box. The job of a box is the representative's job with each box parameter turned into an
//! uncertain parameter ranging over the box's interval ([`box_job`]): whatever the job proves
//! for every uncertain value at every step holds in particular for each constant value in the
//! box, so the certificate is valid for every member (docs/soundness.md, §8).
//!
//! Two ways a condition is proved for every parameter value of the box:
//!
//! - **Interval parameters** (every form, no assumption): the parameters are further axes of the
//!   interval branch and bound (the tube's invariance, [`crate::forms::tube::prove_tube`], and
//!   `verify`'s re-proof).
//! - **The vertex argument** ([`vertex_argument`]): when the condition is concave in the
//!   parameters its minimum over the box is attained at a vertex, so it holds on the box iff it
//!   holds at the `2^p` vertices. For sos4 (`κ̄B(x) + c̄ + ρ̄‖w‖² − E[B(f(x, u, w, d, ς))] ≥ 0`)
//!   this holds when `f` is affine in the parameters `d` (jointly: no monomial of degree ≥ 2 in
//!   them) and `B` is convex (a constant positive semidefinite Hessian), since then `B∘f` is
//!   convex in `d` for every `(x, w, ς)`, so is its expectation, and the rest does not depend on
//!   `d`. For the tube's conditions `lo ≤ f_k ≤ hi` affinity of `f` alone suffices.

use crate::forms::tube::{prove_tube, synthesize_tube, tube_bound, TubeProof, TubeSettings};
use crate::forms::tube_certificate;
use crate::job::SubsystemJob;
use crate::problem::CsbcProblem;
use crate::synthesis::{SynthesisOutcome, SynthesisReport, SynthesisSettings};
use serde::{Deserialize, Serialize};
use smallgain_model::{Case, Interval};
use smallgain_poly::{Poly, Var};
use std::collections::{BTreeSet, HashMap};

/// The parameter box of a robust class: `(parameter, lo, hi)` per heterogeneous parameter, in
/// name order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParameterBox {
    /// The intervals.
    pub bounds: Vec<(String, f64, f64)>,
}

impl ParameterBox {
    /// The smallest box holding `points` (each a value per name of `names`).
    pub fn hull(names: &[String], points: impl IntoIterator<Item = Vec<f64>>) -> ParameterBox {
        let mut b: Vec<(String, f64, f64)> = names
            .iter()
            .map(|n| (n.clone(), f64::INFINITY, f64::NEG_INFINITY))
            .collect();
        for p in points {
            for (axis, v) in b.iter_mut().zip(p) {
                axis.1 = axis.1.min(v);
                axis.2 = axis.2.max(v);
            }
        }
        ParameterBox { bounds: b }
    }

    /// Whether `params` (a subsystem's parameter values) lie in the box: every box parameter
    /// present and inside its interval (closed).
    pub fn contains(&self, params: &std::collections::BTreeMap<String, f64>) -> bool {
        self.bounds.iter().all(|(n, lo, hi)| {
            params
                .get(n)
                .is_some_and(|v| *lo <= *v && *v <= *hi && v.is_finite())
        })
    }

    /// Whether every interval is a single point (the box is one parameter value).
    pub fn is_point(&self) -> bool {
        self.bounds.iter().all(|(_, lo, hi)| lo == hi)
    }

    /// The `2^p` vertices, each a value per axis (in axis order); a point axis contributes
    /// one value, not two.
    pub fn vertices(&self) -> Vec<Vec<f64>> {
        let mut out = vec![Vec::new()];
        for (_, lo, hi) in &self.bounds {
            let ends: &[f64] = if lo == hi { &[*lo] } else { &[*lo, *hi] };
            out = out
                .into_iter()
                .flat_map(|v: Vec<f64>| {
                    ends.iter().map(move |e| {
                        let mut w = v.clone();
                        w.push(*e);
                        w
                    })
                })
                .collect();
        }
        out
    }
}

/// Why a case's subsystems cannot share robust certificates (they are then classed exactly).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotRobust {
    /// No parameter varies across the subsystems.
    #[error("no parameter varies across the subsystems")]
    Homogeneous,
    /// A varying parameter enters more than the dynamics.
    #[error("parameter `{0}` varies and enters {1}, not only the dynamics")]
    BeyondDynamics(String, &'static str),
    /// The case's synthesis is outside what a box job handles.
    #[error("{0}")]
    Unsupported(String),
}

/// The parameters that vary across `case`'s subsystems (name order), if robust classes are
/// sound for the case: each must enter only the dynamics (not the outputs, which the
/// neighbours' internal-input box is derived from, nor the controller or any set), and the
/// form must be one whose proof covers an uncertain parameter cheaply (the tube; the SOS form
/// with extra indeterminates is the slow path and is not used for boxes).
pub fn robust_parameters(case: &Case) -> Result<Vec<String>, NotRobust> {
    let t = &case.subsystem;
    let varying: Vec<String> = case
        .heterogeneity
        .draws
        .keys()
        .filter(|k| t.parameters.contains_key(*k))
        .cloned()
        .collect();
    if varying.is_empty() || case.network.count < 2 {
        return Err(NotRobust::Homogeneous);
    }
    let mut elsewhere: Vec<(&'static str, BTreeSet<String>)> = vec![
        ("the outputs", symbols(&t.outputs)),
        ("the state set", symbols(&t.state_set.ineqs)),
    ];
    if let Some(c) = &case.synthesis.controller {
        elsewhere.push(("the controller", symbols(c)));
    }
    for r in &case.regions {
        elsewhere.push(("a region", symbols(&r.set.ineqs)));
    }
    for v in &varying {
        if let Some((what, _)) = elsewhere.iter().find(|(_, s)| s.contains(v)) {
            return Err(NotRobust::BeyondDynamics(v.clone(), what));
        }
    }
    let forms = crate::forms::selected(&case.synthesis.forms).unwrap_or_default();
    if !forms.contains(&crate::forms::Form::Tube) {
        return Err(NotRobust::Unsupported(
            "the tube form is not selected (a box certificate is a tube)".into(),
        ));
    }
    if case.synthesis.method == smallgain_model::ControllerMethod::Cegis {
        return Err(NotRobust::Unsupported("method cegis".into()));
    }
    if case.synthesis.controller.is_none() && !t.inputs.is_empty() {
        return Err(NotRobust::Unsupported(
            "no controller given (the tube needs one)".into(),
        ));
    }
    Ok(varying)
}

fn symbols(exprs: &[smallgain_poly::Expr]) -> BTreeSet<String> {
    exprs.iter().flat_map(|e| e.symbols()).collect()
}

/// The job of the box `b` with subsystem `representative` (whose in-degree every member
/// shares): the representative's job with each box parameter moved from the fixed parameters
/// to the uncertain ones, ranging over its interval, and the tube form only. A point box is the
/// representative's own job.
pub fn box_job(
    case: &Case,
    representative: usize,
    b: &ParameterBox,
    settings: &SynthesisSettings,
) -> SubsystemJob {
    let mut job = SubsystemJob::from_case(case, representative, settings);
    if b.is_point() {
        return job;
    }
    let t = &mut job.case.subsystem;
    for (name, lo, hi) in &b.bounds {
        t.parameters.remove(name);
        t.uncertain
            .push((name.clone(), Interval { lo: *lo, hi: *hi }));
    }
    job.case.synthesis.forms = vec![crate::forms::Form::Tube.name().to_string()];
    job
}

/// A box's axes: `(name, lo, hi)`.
pub type Axes = Vec<(String, f64, f64)>;

/// A member's certificate, a starting point for its box's: the controller, and for a tube its
/// invariant box and radius (an upper end for the box's bisection).
#[derive(Clone, Debug, PartialEq)]
pub struct TubeHint {
    /// The member's invariant box `R` and radius, if its certificate is a tube.
    pub tube: Option<(Axes, f64)>,
    /// The member's controller.
    pub controller: Vec<Poly>,
}

/// Bisection steps of [`solve_box`] on the radius (the bound's relative resolution is about
/// `r·Δr`: 2e-4 for the room's `r ≈ 21` over `[0, 21]`).
const BOX_BISECTIONS: u32 = 17;

/// Solves a box job with the tube form from members' certificates (`hints`), keeping the
/// smallest bound: a member's tube keeps its box `R` and controller and takes the largest
/// radius in `[0, radius]` for which invariance is proved over the whole parameter box
/// (interval parameters: the box job's uncertain axes); a member's other certificate lends its
/// controller to the tube form's full search. Without a proved hint, the full search with the
/// case's controller. The result is a verified certificate or no certificate.
pub fn solve_box(job: &SubsystemJob, hints: &[&TubeHint]) -> SynthesisReport {
    let t0 = std::time::Instant::now();
    let none = |reason: String| SynthesisReport {
        subsystem: job.subsystem,
        outcome: SynthesisOutcome::NoCertificate { reason },
        solves: 0,
        synthesis_seconds: t0.elapsed().as_secs_f64(),
        verification_seconds: 0.0,
    };
    let p = match job.problem() {
        Ok(p) => p,
        Err(e) => return none(e.to_string()),
    };
    let found = hints
        .iter()
        .filter_map(|h| {
            let t = match &h.tube {
                Some(_) => hinted_tube(&p, h),
                None => synthesize_tube(&p, &h.controller, &TubeSettings::default()).ok(),
            };
            t.map(|t| (h.controller.clone(), t))
        })
        .min_by(|a, b| a.1.bound.total_cmp(&b.1.bound));
    let found = match found {
        Some(f) => Ok(f),
        None => match job.start_controller() {
            Ok(Some(c)) => synthesize_tube(&p, &c, &TubeSettings::default())
                .map(|t| (c, t))
                .map_err(|e| e.to_string()),
            Ok(None) => Err("no controller".into()),
            Err(e) => Err(e.to_string()),
        },
    };
    match found {
        Ok((controller, t)) => SynthesisReport {
            subsystem: job.subsystem,
            outcome: SynthesisOutcome::Verified {
                certificate: Box::new(tube_certificate(&p, controller, t)),
            },
            solves: 0,
            synthesis_seconds: t0.elapsed().as_secs_f64(),
            verification_seconds: 0.0,
        },
        Err(e) => none(e),
    }
}

/// The hint's `R` and controller with the largest radius proved for `p`, if any.
fn hinted_tube(p: &CsbcProblem, h: &TubeHint) -> Option<TubeProof> {
    let (tube, radius) = h.tube.as_ref()?;
    let max_boxes = TubeSettings::default().max_boxes;
    let proved = |r: f64| {
        prove_tube(p, &h.controller, tube, r, max_boxes)
            .ok()
            .filter(|v| v.verified)
    };
    let mut ver = proved(0.0)?;
    let (mut lo, mut hi) = (0.0, *radius);
    if let Some(v) = proved(hi) {
        (lo, ver) = (hi, v);
    } else {
        // Every radius up to `r1` has the trivial bound 1 (the closed-form tail, no proof):
        // prove `r1` first, and if it fails, nothing below it is worth a proof.
        let r1 = trivial_radius(p, hi);
        if r1 > 0.0 {
            match proved(r1) {
                Some(v) => (lo, ver) = (r1, v),
                None => hi = r1,
            }
        }
        for _ in 0..BOX_BISECTIONS {
            if hi <= r1 {
                break;
            }
            let mid = 0.5 * (lo + hi);
            match proved(mid) {
                Some(v) => (lo, ver) = (mid, v),
                None => hi = mid,
            }
        }
    }
    let (draws, tail, bound) = tube_bound(p, lo).ok()?;
    Some(TubeProof {
        tube: tube.clone(),
        radius: lo,
        draws,
        tail,
        bound,
        controller_text: h.controller.iter().map(|u| u.to_string()).collect(),
        verification: ver,
    })
}

/// The largest radius in `[0, hi]` (to the bisection's resolution) whose tube bound is still
/// the trivial 1: below it no radius is worth proving. 0 when even `hi/2^k` is non-trivial.
fn trivial_radius(p: &CsbcProblem, hi: f64) -> f64 {
    let trivial = |r: f64| tube_bound(p, r).map_or(true, |(_, _, b)| b >= 1.0);
    let (mut lo, mut up) = (0.0, hi);
    if !trivial(lo) {
        return 0.0;
    }
    for _ in 0..2 * BOX_BISECTIONS {
        let mid = 0.5 * (lo + up);
        match trivial(mid) {
            true => lo = mid,
            false => up = mid,
        }
    }
    lo
}

/// Why the vertex argument does not apply.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotConvex {
    /// A dynamics component has a monomial of degree ≥ 2 in the parameters.
    #[error("the dynamics of state {state} are not affine in the parameters (monomial of degree {degree} in them)")]
    NotAffine {
        /// The state's index.
        state: usize,
        /// The monomial's degree in the parameters.
        degree: u32,
    },
    /// The barrier has degree above 2 (convexity is checked for quadratics only).
    #[error("the barrier has degree {0} (the convexity check covers degree ≤ 2)")]
    Degree(u32),
    /// The barrier's Hessian is not positive semidefinite.
    #[error("the barrier is not convex (its Hessian has a negative pivot {0:e})")]
    NotConvex(f64),
}

/// `Ok` if every component of `dynamics` is affine in `params` jointly: then each tube
/// condition `lo ≤ f_k ≤ hi` is affine in them and its minimum over a box is at a vertex.
pub fn affine_in(dynamics: &[Poly], params: &[Var]) -> Result<(), NotConvex> {
    for (state, f) in dynamics.iter().enumerate() {
        for (m, _) in f.terms() {
            let degree: u32 = params.iter().map(|v| m.exponent(*v)).sum();
            if degree > 1 {
                return Err(NotConvex::NotAffine { state, degree });
            }
        }
    }
    Ok(())
}

/// The vertex argument for sos4: `Ok` when `dynamics` are affine in `params` and `barrier` (a
/// polynomial in `states`) is convex, so that sos4's left side is concave in the parameters and
/// holds on a box iff it holds at the box's vertices. Convexity is decided for degree ≤ 2 by an
/// LDLᵀ of the constant Hessian with a relative tolerance (a negative pivot below
/// `−1e-12·max|H|` refuses; anything above degree 2 is refused).
pub fn vertex_argument(
    dynamics: &[Poly],
    barrier: &Poly,
    states: &[Var],
    params: &[Var],
) -> Result<(), NotConvex> {
    affine_in(dynamics, params)?;
    let d = barrier.degree();
    if d > 2 {
        return Err(NotConvex::Degree(d));
    }
    let n = states.len();
    let mut h = vec![vec![0.0; n]; n];
    for (i, a) in states.iter().enumerate() {
        let da = barrier.derivative(*a);
        for (j, b) in states.iter().enumerate() {
            h[i][j] = da.derivative(*b).eval(&HashMap::new()).unwrap_or(0.0);
        }
    }
    let scale = h.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let tol = 1e-12 * scale.max(f64::MIN_POSITIVE);
    // LDLᵀ with symmetric pivoting skipped: a zero pivot needs a zero row for PSD.
    for k in 0..n {
        let p = h[k][k];
        if p < -tol {
            return Err(NotConvex::NotConvex(p));
        }
        if p <= tol {
            if (k + 1..n).any(|j| h[k][j].abs() > tol) {
                return Err(NotConvex::NotConvex(p));
            }
            continue;
        }
        for i in k + 1..n {
            let (top, bottom) = h.split_at_mut(i);
            let (row_k, row_i) = (&top[k], &mut bottom[0]);
            let l = row_i[k] / p;
            for (x, y) in row_i[k + 1..].iter_mut().zip(&row_k[k + 1..]) {
                *x -= l * y;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallgain_poly::parse_poly;

    const ROOM: &str =
        "(1 - 2*eps - iota)*T + mu*(-0.012*T + 0.8)*(45 - T) + eps*(w1 + w2) + iota*(-15)";

    fn poly(text: &str) -> Poly {
        parse_poly(text, &|n| Some(Var::new(n)), &|_| None).unwrap()
    }

    fn vars(names: &[&str]) -> Vec<Var> {
        names.iter().map(|n| Var::new(n)).collect()
    }

    /// sos4's left side `κ̄B(x) + c̄ − E[B(f + σ s)]` for a quadratic `B = b2 T² + b1 T + b0`
    /// (`E[B(f + σ s)] = B(f) + b2 σ²` for a standard normal `s`) at one point.
    fn sos4(b: (f64, f64, f64), f: &Poly, at: &HashMap<Var, f64>) -> f64 {
        let (b2, b1, b0) = b;
        let bq = |t: f64| b2 * t * t + b1 * t + b0;
        let t = at[&Var::new("T")];
        let fx = f.eval(at).unwrap();
        0.99 * bq(t) + 0.05 - (bq(fx) + b2 * 0.01)
    }

    fn room_box() -> ParameterBox {
        ParameterBox {
            bounds: vec![
                ("eps".into(), 0.0045, 0.0055),
                ("iota".into(), 0.054, 0.066),
                ("mu".into(), 0.1305, 0.1595),
            ],
        }
    }

    /// The minimum of sos4's left side over the box: at the vertices, and on a dense grid.
    fn vertex_and_dense(b: (f64, f64, f64), f: &Poly, t: f64, w: f64) -> (f64, f64) {
        let bx = room_box();
        let at = |d: &[f64]| {
            let mut m: HashMap<Var, f64> = [("T", t), ("w1", w), ("w2", w)]
                .iter()
                .map(|(n, v)| (Var::new(n), *v))
                .collect();
            for ((n, _, _), v) in bx.bounds.iter().zip(d) {
                m.insert(Var::new(n), *v);
            }
            m
        };
        let vertex = bx
            .vertices()
            .iter()
            .map(|d| sos4(b, f, &at(d)))
            .fold(f64::INFINITY, f64::min);
        let k = 12;
        let mut dense = f64::INFINITY;
        for i in 0..=k {
            for j in 0..=k {
                for l in 0..=k {
                    let d: Vec<f64> = bx
                        .bounds
                        .iter()
                        .zip([i, j, l])
                        .map(|((_, lo, hi), s)| lo + (hi - lo) * s as f64 / k as f64)
                        .collect();
                    dense = dense.min(sos4(b, f, &at(&d)));
                }
            }
        }
        (vertex, dense)
    }

    #[test]
    fn vertices_bound_dense_sampling_on_a_convex_case() {
        let f = poly(ROOM);
        let (st, ps) = (vars(&["T"]), vars(&["eps", "iota", "mu"]));
        let b = (0.02, -0.8, 8.5);
        let barrier = poly("0.02*T^2 - 0.8*T + 8.5");
        assert_eq!(
            vertex_argument(std::slice::from_ref(&f), &barrier, &st, &ps),
            Ok(())
        );
        for t in [17.5, 19.0, 20.0, 21.5, 22.9] {
            for w in [17.0, 20.0, 23.0] {
                let (vertex, dense) = vertex_and_dense(b, &f, t, w);
                // The minimum over the box is attained at a vertex: no sample is lower.
                assert!(vertex <= dense + 1e-12, "T={t} w={w}: {vertex} > {dense}");
            }
        }
    }

    #[test]
    fn refuses_a_concave_barrier_where_the_vertices_would_mislead() {
        let f = poly(ROOM);
        let (st, ps) = (vars(&["T"]), vars(&["eps", "iota", "mu"]));
        let barrier = poly("-(T - 20)^2");
        assert!(matches!(
            vertex_argument(std::slice::from_ref(&f), &barrier, &st, &ps),
            Err(NotConvex::NotConvex(_))
        ));
        // And it had to: inside the box the condition is lower than at every vertex.
        let (vertex, dense) = vertex_and_dense((-1.0, 40.0, -400.0), &f, 20.0, 20.0);
        assert!(dense < vertex - 1e-3, "dense {dense}, vertices {vertex}");
    }

    #[test]
    fn refuses_dynamics_not_affine_in_the_parameters() {
        let f = poly("(1 - 2*eps - iota)*T + eps*mu*T");
        let ps = vars(&["eps", "iota", "mu"]);
        assert_eq!(
            affine_in(std::slice::from_ref(&f), &ps),
            Err(NotConvex::NotAffine {
                state: 0,
                degree: 2
            })
        );
        let barrier = poly("T^2");
        assert!(vertex_argument(&[f], &barrier, &vars(&["T"]), &ps).is_err());
        assert!(matches!(
            vertex_argument(&[poly(ROOM)], &poly("T^4"), &vars(&["T"]), &ps),
            Err(NotConvex::Degree(4))
        ));
    }

    #[test]
    fn box_hull_vertices_and_membership() {
        let names = vec!["a".to_string(), "b".to_string()];
        let b = ParameterBox::hull(&names, [vec![1.0, 5.0], vec![2.0, 5.0]]);
        assert_eq!(
            b.bounds,
            vec![("a".into(), 1.0, 2.0), ("b".into(), 5.0, 5.0)]
        );
        assert_eq!(b.vertices(), vec![vec![1.0, 5.0], vec![2.0, 5.0]]);
        let at = |a: f64| {
            [("a".to_string(), a), ("b".to_string(), 5.0)]
                .into_iter()
                .collect()
        };
        assert!(b.contains(&at(1.5)));
        assert!(!b.contains(&at(2.0 + 1e-12)));
        assert!(!b.is_point());
    }
}
