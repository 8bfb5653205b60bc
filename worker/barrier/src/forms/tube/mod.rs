//! The tube certificate: a box `R` with `X0 ⊆ R ⊆ X \ Xu` that the closed loop maps into itself
//! for every state in `R`, internal input in `W`, uncertainty in `D` and every noise vector
//! whose Gaussian components lie within `r` standard deviations of their means (uniform
//! components over their whole support). Invariance is proved by interval branch and bound
//! (`smallgain_verify`, outward rounding): no probability enters it. The subsystem can then
//! reach `Xu` (or leave `R`) only at a step where some Gaussian component is more than `r`
//! standard deviations away, so over `T_d` transitions with `m` Gaussian components per step
//! (a union bound over the `T_d·m` draws)
//!
//! `ϰ ≤ T_d · m · P(|s| > r)`,   `P(|s| > r) = erfc(r/√2)` (rounded upwards).
//!
//! The certified event is "reach `Xu` or leave `R`" (it contains "reach `Xu`" and "leave
//! `X`"); with neighbours stopped at their first violation, the union bound over subsystems
//! (docs/soundness.md, §2 and §4) applies as for the SOS form.

pub mod certificate;

use crate::certificate::{Certificate, ConditionCheck, Verification};
use crate::problem::{CsbcProblem, Piece};
use serde::{Deserialize, Serialize};
use smallgain_model::Quantifier;
use smallgain_poly::{point, Distribution, IntervalPoly, Poly, Var};
use smallgain_verify::{prove_enclosed_at_least, BnbOptions, BoxDomain, Verdict};
use std::collections::HashMap;
use std::time::Instant;

/// A proved tube for one subsystem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TubeProof {
    /// The invariant box `R`: `(state, lo, hi)`.
    pub tube: Vec<(String, f64, f64)>,
    /// `r`: Gaussian noise components within `r` standard deviations of their means.
    pub radius: f64,
    /// `T_d · m`: the Gaussian draws of the subsystem over the horizon.
    pub draws: u64,
    /// An upper bound of `P(|s| > r)` for a standard normal `s`.
    pub tail: f64,
    /// `min(1, draws · tail)`: the subsystem's bound.
    pub bound: f64,
    /// The closed loop's controller, one text per input (full precision).
    pub controller_text: Vec<String>,
    /// The invariance (and `u ∈ U`) conditions as proved.
    pub verification: Verification,
}

/// Why the tube form does not apply to a problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TubeError {
    /// The problem is outside what the form handles.
    #[error("tube form: {0}")]
    NotApplicable(String),
    /// No box was proved invariant.
    #[error("tube form: no invariant box found ({0})")]
    NotFound(String),
    /// The tube's entries do not name exactly the subsystem's states, in their order.
    #[error("tube form: {0}")]
    Names(String),
}

/// Checks that `tube` names exactly the problem's states, in their order, each once (the
/// entries are proved against the dynamics of the state they name, and a certificate that
/// lists them otherwise is rejected with the JSON path of the first wrong entry).
pub fn check_tube_names(p: &CsbcProblem, tube: &[(String, f64, f64)]) -> Result<(), TubeError> {
    let states: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    let found: Vec<&str> = tube.iter().map(|e| e.0.as_str()).collect();
    super::same_names("certificate.proof.tube", "[0]", &found, &states).map_err(TubeError::Names)
}

/// Search settings of the tube form.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TubeSettings {
    /// Fractions `θ` of the way from `X0`'s hull to the safe piece at which boxes are tried.
    pub shrink: Vec<f64>,
    /// Largest `r` tried.
    pub radius_max: f64,
    /// Steps of the search on `r` per box: at most twice this many proofs (secant steps with
    /// bisections as the fallback).
    pub bisections: u32,
    /// Branch-and-bound budget per condition.
    pub max_boxes: usize,
}

impl Default for TubeSettings {
    fn default() -> Self {
        TubeSettings {
            shrink: vec![0.5, 0.8, 0.9, 0.95, 0.99, 0.999],
            radius_max: 38.0,
            bisections: 24,
            max_boxes: 20_000,
        }
    }
}

/// `P(|s| > r)` for a standard normal `s`, rounded upwards: `erfc` of an argument rounded down,
/// inflated by a relative `1e-12` (far above libm's error), and never below the smallest
/// positive normal number (no underflow to 0).
pub fn gaussian_two_sided_tail(r: f64) -> f64 {
    if r <= 0.0 {
        return 1.0;
    }
    let x = r / std::f64::consts::SQRT_2 * (1.0 - 4.0 * f64::EPSILON);
    (libm::erfc(x) * (1.0 + 1e-12)).clamp(f64::MIN_POSITIVE, 1.0)
}

/// An axis of a box domain: `(variable, lo, hi)`.
type Axis = (Var, f64, f64);

/// The Gaussian components per step, and each noise variable's box for radius `r`.
fn noise_boxes(p: &CsbcProblem, r: f64) -> Result<(u64, Vec<Axis>), TubeError> {
    let mut gaussian = 0;
    let mut boxes = Vec::new();
    for (v, d) in &p.noise {
        let (lo, hi) = match *d {
            Distribution::StandardNormal => {
                gaussian += 1;
                (-r, r)
            }
            Distribution::Normal { mean, std } => {
                gaussian += 1;
                // Rounded outward: the box contains every value within r·std of the mean.
                let w = point(r) * point(std);
                ((point(mean) - w).inf(), (point(mean) + w).sup())
            }
            Distribution::Uniform { a, b } => (a, b),
            ref other => {
                return Err(TubeError::NotApplicable(format!(
                    "noise `{}` has distribution {other}: the tube form needs a rigorous tail \
                     bound and takes normal or uniform noise only",
                    v.name()
                )))
            }
        };
        boxes.push((*v, lo, hi));
    }
    Ok((gaussian, boxes))
}

/// The subsystem's bound for radius `r`: `(draws, tail, min(1, draws·tail))`.
pub fn tube_bound(p: &CsbcProblem, r: f64) -> Result<(u64, f64, f64), TubeError> {
    let (m, _) = noise_boxes(p, r)?;
    let draws = u64::from(p.horizon) * m;
    let tail = if m == 0 {
        0.0
    } else {
        gaussian_two_sided_tail(r)
    };
    Ok((draws, tail, (draws as f64 * tail).min(1.0)))
}

/// Proves the tube's conditions: for each state `x_k`, `lo_k ≤ f_k(x, u(x), w, d, s) ≤ hi_k` on
/// `R × W × D × noise box(r)`, and `u(x) ∈ U` on `R`; and checks `X0 ⊆ R ⊆ X`, `R ∩ Xu = ∅`
/// (box arithmetic, exact). This is what `verify` re-runs on a printed tube.
pub fn prove_tube(
    p: &CsbcProblem,
    controller: &[Poly],
    tube: &[(String, f64, f64)],
    r: f64,
    max_boxes: usize,
) -> Result<Verification, TubeError> {
    let closed = closed_loop(p, controller)?;
    prove_tube_with(p, controller, &closed, tube, r, max_boxes)
}

/// [`prove_tube`] with the closed loop `closed` ([`closed_loop`] of `p` and `controller`)
/// formed by the caller: a search tries many boxes and radii on one controller.
fn prove_tube_with(
    p: &CsbcProblem,
    controller: &[Poly],
    closed: &[IntervalPoly],
    tube: &[(String, f64, f64)],
    r: f64,
    max_boxes: usize,
) -> Result<Verification, TubeError> {
    check_tube_names(p, tube)?;
    let t0 = Instant::now();
    let mut conditions = Vec::new();
    let set_check = |name: &str, ok: bool| ConditionCheck {
        name: name.to_string(),
        sampled_min: if ok { 0.0 } else { -1.0 },
        proved_lower_bound: ok.then_some(0.0),
        proved: ok,
        witness: None,
        boxes: 0,
    };
    let r_box = Piece {
        bounds: tube.to_vec(),
    };
    conditions.push(set_check(
        "X0 ⊆ tube",
        p.initial.iter().all(|x0| inside(x0, &r_box)),
    ));
    conditions.push(set_check("tube ⊆ X", inside(&r_box, &p.x_box)));
    conditions.push(set_check(
        "tube ∩ Xu = ∅",
        p.unsafe_pieces.iter().all(|u| disjoint(&r_box, u)),
    ));
    let (_, noise) = noise_boxes(p, r)?;
    let mut axes: Vec<Axis> = r_box.vars();
    axes.extend(p.w_box.vars());
    axes.extend(p.d_box.vars());
    axes.extend(noise);
    let domain = BoxDomain::new(axes)
        .map_err(|e| TubeError::NotApplicable(format!("domain of the tube: {e}")))?;
    let state_domain = BoxDomain::new(r_box.vars())
        .map_err(|e| TubeError::NotApplicable(format!("the tube: {e}")))?;
    let opts = BnbOptions {
        max_boxes,
        ..BnbOptions::default()
    };
    // Every condition is formed in outward-rounded interval arithmetic and proved for every
    // polynomial in its coefficient box (the closed loop's composition is not exact in f64).
    let mut prove = |name: String, q: IntervalPoly, dom: &BoxDomain| -> Result<(), TubeError> {
        let v = prove_enclosed_at_least(&q, dom, 0.0, &opts)
            .map_err(|e| TubeError::NotApplicable(format!("{name}: {e}")))?;
        conditions.push(ConditionCheck {
            name,
            sampled_min: match &v {
                Verdict::Proved {
                    min_lower_bound, ..
                } => *min_lower_bound,
                Verdict::Refuted { value, .. } => *value,
                Verdict::Undecided {
                    worst_lower_bound, ..
                } => *worst_lower_bound,
            },
            proved_lower_bound: match &v {
                Verdict::Proved {
                    min_lower_bound, ..
                } => Some(*min_lower_bound),
                _ => None,
            },
            proved: v.is_proved(),
            witness: match &v {
                Verdict::Refuted { point, .. } => Some(point.clone()),
                _ => None,
            },
            boxes: v.boxes().unwrap_or(0),
        });
        Ok(())
    };
    let constant = |c: f64| IntervalPoly::constant(point(c));
    // Each state's dynamics against the interval the tube gives that state, by name.
    for (x, f) in p.states.iter().zip(closed) {
        let Some((name, lo, hi)) = side(&r_box, &x.name()) else {
            return Err(TubeError::Names(format!(
                "certificate.proof.tube: no entry for the state `{}`",
                x.name()
            )));
        };
        prove(format!("{name}⁺ ≥ {lo}"), f.sub(&constant(*lo)), &domain)?;
        prove(format!("{name}⁺ ≤ {hi}"), constant(*hi).sub(f), &domain)?;
    }
    for ((name, lo, hi), u) in p.u_box.bounds.iter().zip(controller) {
        let u = IntervalPoly::from_poly(u);
        prove(
            format!("{name} ≥ {lo}"),
            u.sub(&constant(*lo)),
            &state_domain,
        )?;
        prove(
            format!("{name} ≤ {hi}"),
            constant(*hi).sub(&u),
            &state_domain,
        )?;
    }
    let verified = conditions.iter().all(|c| c.proved);
    Ok(Verification {
        conditions,
        verified,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `f(x, u(x), w, d, s)` per state, in the order of the states (enclosed).
fn closed_loop(p: &CsbcProblem, controller: &[Poly]) -> Result<Vec<IntervalPoly>, TubeError> {
    if p.dynamics.len() != p.states.len() {
        return Err(TubeError::NotApplicable(
            "the dynamics are not polynomial".into(),
        ));
    }
    if controller.len() != p.inputs.len() {
        return Err(TubeError::NotApplicable(format!(
            "{} controller components for {} inputs",
            controller.len(),
            p.inputs.len()
        )));
    }
    let subs: HashMap<Var, IntervalPoly> = p
        .inputs
        .iter()
        .copied()
        .zip(controller.iter().map(IntervalPoly::from_poly))
        .collect();
    Ok(p.dynamics
        .iter()
        .map(|f| IntervalPoly::from_poly(f).compose(&subs))
        .collect())
}

fn side<'a>(p: &'a Piece, name: &str) -> Option<&'a (String, f64, f64)> {
    p.bounds.iter().find(|b| b.0 == name)
}

/// `a ⊆ b` (an axis `b` does not bound is unbounded in `b`; one `a` does not bound is
/// unbounded in `a`).
fn inside(a: &Piece, b: &Piece) -> bool {
    b.bounds.iter().all(|(n, lo, hi)| match side(a, n) {
        Some((_, alo, ahi)) => lo <= alo && ahi <= hi,
        None => false,
    })
}

/// `a ∩ b = ∅` for closed boxes: some axis where they are strictly apart.
fn disjoint(a: &Piece, b: &Piece) -> bool {
    a.bounds.iter().any(|(n, alo, ahi)| match side(b, n) {
        Some((_, blo, bhi)) => ahi < blo || bhi < alo,
        None => false,
    })
}

/// Finds the tube with the smallest bound for the given controller: boxes between `X0`'s hull
/// and the safe piece containing it, and for each the largest proved `r` (bisection; the
/// invariance is monotone in `r`).
pub fn synthesize_tube(
    p: &CsbcProblem,
    controller: &[Poly],
    st: &TubeSettings,
) -> Result<TubeProof, TubeError> {
    if p.unsafe_quantifier != Quantifier::Any {
        return Err(TubeError::NotApplicable(
            "only `any` unsafe regions (the safe set is X \\ Xu)".into(),
        ));
    }
    if !p.state_ineqs.is_empty() {
        return Err(TubeError::NotApplicable(
            "the state set has inequalities (boxes only)".into(),
        ));
    }
    let names: Vec<String> = p.states.iter().map(|v| v.name()).collect();
    let hull = hull_of(&p.initial, &names)
        .ok_or_else(|| TubeError::NotApplicable("no bounded initial set".into()))?;
    let piece = p
        .decrease_domain
        .iter()
        .find(|d| inside(&hull, d))
        .ok_or_else(|| TubeError::NotApplicable("X0 is not inside one piece of X \\ Xu".into()))?;
    let closed = closed_loop(p, controller)?;
    let mut best: Option<TubeProof> = None;
    let mut last_reason = String::from("no box tried");
    for &theta in &st.shrink {
        let tube: Vec<(String, f64, f64)> = hull
            .bounds
            .iter()
            .map(|(n, lo, hi)| {
                let (_, plo, phi) = side(piece, n).cloned().unwrap_or((n.clone(), *lo, *hi));
                (n.clone(), lo - theta * (lo - plo), hi + theta * (phi - hi))
            })
            .collect();
        let states = tube.len();
        let attempt = |r: f64| -> Result<Attempt, TubeError> {
            let v = prove_tube_with(p, controller, &closed, &tube, r, st.max_boxes)?;
            Ok(Attempt {
                margin: invariance_margin(&v, states),
                verification: v,
                r,
            })
        };
        // The bound depends on `r` alone and invariance is monotone in `r`: a box not proved at
        // the best radius so far cannot beat it, so it costs one proof (at `r = 0` for the
        // first box proved).
        let first = attempt(best.as_ref().map_or(0.0, |b| b.radius))?;
        if !first.verification.verified {
            last_reason = format!("θ = {theta}: not invariant even without noise");
            continue;
        }
        let (lo, ver) = largest_radius(p, &attempt, first, st)?;
        let (draws, tail, bound) = tube_bound(p, lo)?;
        if best.as_ref().is_none_or(|b| bound < b.bound) {
            best = Some(TubeProof {
                tube,
                radius: lo,
                draws,
                tail,
                bound,
                controller_text: controller.iter().map(|u| u.to_string()).collect(),
                verification: ver,
            });
        }
    }
    best.ok_or(TubeError::NotFound(last_reason))
}

/// One proof of a tube at radius `r`, with its invariance margin.
struct Attempt {
    /// The radius tried.
    r: f64,
    /// The smallest lower bound (or refuting value) of the invariance conditions: a guide for
    /// the next radius, not a proof.
    margin: f64,
    /// The proof.
    verification: Verification,
}

/// The smallest lower bound, refuting value or undecided worst bound among the invariance
/// conditions of a tube's verification (they follow the three set checks, two per state).
fn invariance_margin(v: &Verification, states: usize) -> f64 {
    v.conditions
        .iter()
        .skip(3)
        .take(2 * states)
        .map(|c| c.sampled_min)
        .fold(f64::INFINITY, f64::min)
}

/// The largest radius in `[first.r, radius_max]` proved for one box (`first`: proved), and its
/// verification. A bracket `[lo, hi)` (proved, not proved) shrinks until the bounds at its ends
/// are [`settled`]: the next radius is where the invariance margin, interpolated linearly
/// between the ends, reaches zero, shifted a little to the side not tried last (the margin is
/// close to affine in `r` when the noise enters additively, so two proofs usually settle it);
/// a bisection instead whenever two steps did not halve the bracket. Only proofs move `lo`.
fn largest_radius(
    p: &CsbcProblem,
    attempt: &dyn Fn(f64) -> Result<Attempt, TubeError>,
    first: Attempt,
    st: &TubeSettings,
) -> Result<(f64, Verification), TubeError> {
    let top = attempt(st.radius_max)?;
    if top.verification.verified {
        return Ok((top.r, top.verification));
    }
    let (mut lo, mut hi) = (first, top);
    let mut widths = vec![hi.r - lo.r];
    let mut below = true;
    for _ in 0..2 * st.bisections {
        if settled(p, lo.r, hi.r)? {
            break;
        }
        let w = hi.r - lo.r;
        let stalled = widths.len() >= 3 && w > 0.5 * widths[widths.len() - 3];
        let slope = lo.margin - hi.margin;
        let secant = lo.r + w * lo.margin / slope;
        let next = if stalled || !(slope > 0.0 && lo.margin.is_finite() && secant.is_finite()) {
            0.5 * (lo.r + hi.r)
        } else {
            // A step small against the bound's sensitivity (d ln tail / dr ≈ r + 1/r).
            let r0 = secant.max(1e-3);
            let shift = 0.1 * BOUND_GAP / (r0 + 1.0 / r0);
            let t = if below {
                secant - shift
            } else {
                secant + shift
            };
            below = !below;
            t.clamp(lo.r + 1e-3 * w, hi.r - 1e-3 * w)
        };
        if !(next > lo.r && next < hi.r) {
            break;
        }
        let a = attempt(next)?;
        if a.verification.verified {
            lo = a;
        } else {
            hi = a;
        }
        widths.push(hi.r - lo.r);
    }
    Ok((lo.r, lo.verification))
}

/// Relative gap at which the bisection on `r` stops: the bound at the proved `lo` is within
/// this factor of the bound at the refuted `hi`, so of the bound at the largest provable `r`.
const BOUND_GAP: f64 = 1e-2;

/// Whether the bisection on `r ∈ [lo, hi)` can stop: the bounds at `lo` and `hi` differ by at
/// most [`BOUND_GAP`] (relative).
fn settled(p: &CsbcProblem, lo: f64, hi: f64) -> Result<bool, TubeError> {
    let (_, _, at_lo) = tube_bound(p, lo)?;
    let (_, _, at_hi) = tube_bound(p, hi)?;
    Ok(at_lo <= at_hi * (1.0 + BOUND_GAP))
}

fn hull_of(pieces: &[Piece], names: &[String]) -> Option<Piece> {
    let mut out = Vec::new();
    for n in names {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for pc in pieces {
            let (_, a, b) = side(pc, n)?;
            lo = lo.min(*a);
            hi = hi.max(*b);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        out.push((n.clone(), lo, hi));
    }
    Some(Piece { bounds: out })
}

/// (For a re-proof: `verify`, and `run` on a received result.) A tube certificate as the problem and its re-run proof make it: the draws, the tail and
/// the bound recomputed from the radius, the controller text the certificate's, the
/// verification the re-run one (its seconds, not a claim, kept).
pub fn recomputed_tube(
    problem: &CsbcProblem,
    mut t: TubeProof,
    controller_text: &[String],
    ver: &Verification,
) -> TubeProof {
    if let Ok((draws, tail, bound)) = tube_bound(problem, t.radius) {
        t.draws = draws;
        t.tail = tail;
        t.bound = bound;
    }
    t.controller_text = controller_text.to_vec();
    t.verification = Verification {
        seconds: t.verification.seconds,
        ..ver.clone()
    };
    t
}

/// The canonical certificate of a re-proved tube (`verify`, and `run` on a received result):
/// [`super::tube_certificate`] of [`recomputed_tube`] with the certificate's own controller.
/// Its barrier fields and constants are the placeholders every tube certificate carries.
pub fn canonical_tube(
    problem: &CsbcProblem,
    c: &Certificate,
    t: TubeProof,
    ver: &Verification,
) -> Certificate {
    super::tube_certificate(
        problem,
        c.controller.clone(),
        recomputed_tube(problem, t, &c.controller_text, ver),
    )
}

/// Writes the canonical tube's placeholders into a received certificate `c` (nothing else may
/// be stored there): the tube, the barrier fields, the constants, the sum and max forms and the
/// gain. The bound and the verification are the caller's to set.
pub fn adopt_placeholders(c: &mut Certificate, canon: Certificate) {
    c.tube = canon.tube;
    c.centring = canon.centring;
    c.barrier_centred_text = canon.barrier_centred_text;
    c.barrier_centred = canon.barrier_centred;
    c.barrier_text = canon.barrier_text;
    c.barrier = canon.barrier;
    c.eta = canon.eta;
    c.beta = canon.beta;
    c.alpha = canon.alpha;
    c.sum_form = canon.sum_form;
    c.max_form = canon.max_form;
    c.gain = canon.gain;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    fn room() -> CsbcProblem {
        let text = include_str!("../../../../../examples/room.toml");
        let c = smallgain_model::case_file::parse(text, "room.toml").expect("parses");
        CsbcProblem::from_case(&c, 0).expect("problem")
    }

    /// A fake proof at `r`: proved iff `r ≤ edge`, with the margin `margin(r)`.
    fn fake(r: f64, edge: f64, margin: f64) -> Attempt {
        Attempt {
            r,
            margin,
            verification: Verification {
                conditions: Vec::new(),
                verified: r <= edge,
                seconds: 0.0,
            },
        }
    }

    #[test]
    fn the_radius_search_settles_in_few_proofs_and_never_past_the_edge() {
        let p = room();
        let st = TubeSettings::default();
        // An affine margin (the additive-noise case): a handful of proofs. A margin that says
        // nothing (a step): the bisection fallback, still settled within the cap.
        type Margin = fn(f64, f64) -> f64;
        let cases: [(&str, Margin, usize); 2] = [
            ("affine", |r, edge| 0.3 * (edge - r), 6),
            ("step", |r, edge| if r <= edge { 1.0 } else { -1.0 }, 48),
        ];
        for edge in [0.7, 4.3, 21.2] {
            for (what, margin, most) in cases {
                let calls = Cell::new(0usize);
                let attempt = |r: f64| -> Result<Attempt, TubeError> {
                    calls.set(calls.get() + 1);
                    Ok(fake(r, edge, margin(r, edge)))
                };
                let first = fake(0.0, edge, margin(0.0, edge));
                let (r, ver) = largest_radius(&p, &attempt, first, &st).unwrap();
                assert!(ver.verified && r <= edge, "{what}, edge {edge}: r = {r}");
                let (_, _, at_r) = tube_bound(&p, r).unwrap();
                let (_, _, at_edge) = tube_bound(&p, edge).unwrap();
                assert!(
                    at_r <= at_edge * (1.0 + 1.5 * BOUND_GAP),
                    "{what}, edge {edge}: bound {at_r} against {at_edge} at the edge"
                );
                assert!(
                    calls.get() <= most,
                    "{what}, edge {edge}: {} proofs",
                    calls.get()
                );
            }
        }
    }
}
