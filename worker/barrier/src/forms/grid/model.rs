//! The closed loop as the grid form reads it: per state, the successor's mean
//! `g_k(x, u(x), w, d)` as an outward-rounded interval polynomial and the additive noise that
//! enters that state alone (`x_k⁺ = g_k + noise_k`, the noise of different states independent).

use super::GridError;
use crate::problem::CsbcProblem;
use inari::Interval;
use smallgain_poly::{point, Distribution, IntervalPoly, Monomial, Poly, Var};
use std::collections::HashMap;

/// The additive noise of one state.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisNoise {
    /// No noise: the successor is its mean.
    None,
    /// `N(μ, σ²)` (a sum of Gaussian components), `σ > 0`; `μ` and `σ` enclosed.
    Normal {
        /// The mean offset.
        mean: Interval,
        /// The standard deviation.
        std: Interval,
    },
    /// Uniform on `[lo, hi]` (one uniform component times its coefficient), enclosed ends.
    Uniform {
        /// Lower end.
        lo: Interval,
        /// Upper end.
        hi: Interval,
    },
}

impl AxisNoise {
    /// Whether the noise has a density (faces of cells are then hit with probability 0).
    pub fn is_continuous(&self) -> bool {
        !matches!(self, AxisNoise::None)
    }
}

/// The closed loop, split into mean and noise.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// The states, in the problem's order.
    pub states: Vec<Var>,
    /// Per state, `g_k(x, u(x), w, d)`.
    pub mean: Vec<IntervalPoly>,
    /// Per state, its noise.
    pub noise: Vec<AxisNoise>,
    /// The controller (to prove `u(x) ∈ U` per cell).
    pub controller: Vec<IntervalPoly>,
}

/// Splits `f_k = g_k + Σ_j c_kj·s_j` and composes the controller into `g_k`. Multiplicative
/// noise (a noise variable in a monomial with another variable, or squared), a noise variable
/// in two states' dynamics, a distribution other than normal or uniform, or a mix of uniform
/// with other components in one state: [`GridError::NotApplicable`].
pub fn closed_loop(p: &CsbcProblem, controller: &[Poly]) -> Result<ClosedLoop, GridError> {
    let na = |s: String| GridError::NotApplicable(s);
    if !p.is_polynomial() {
        return Err(na("the dynamics are not polynomial".into()));
    }
    if controller.len() != p.inputs.len() {
        return Err(na(format!(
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
    let mut used: HashMap<Var, String> = HashMap::new();
    let mut mean = Vec::new();
    let mut noise = Vec::new();
    for (x, f) in p.states.iter().zip(&p.dynamics) {
        let mut g = Poly::zero();
        let mut parts: Vec<(Var, f64)> = Vec::new();
        for (m, &c) in f.terms() {
            let hits: Vec<Var> = m
                .vars()
                .filter(|v| p.noise.iter().any(|(n, _)| n == v))
                .collect();
            if hits.is_empty() {
                g.add_term(m.clone(), &c, 1.0);
                continue;
            }
            if *m != Monomial::var(hits[0]) {
                return Err(na(format!(
                    "the noise enters the dynamics of `{}` multiplicatively (term `{}`): the \
                     grid form takes additive noise only",
                    x.name(),
                    Poly::term(m.clone(), c)
                )));
            }
            if let Some(other) = used.insert(hits[0], x.name()) {
                return Err(na(format!(
                    "the noise `{}` enters the dynamics of both `{other}` and `{}`: the grid \
                     form needs independent noise per state",
                    hits[0].name(),
                    x.name()
                )));
            }
            parts.push((hits[0], c));
        }
        mean.push(IntervalPoly::from_poly(&g).compose(&subs));
        noise.push(axis_noise(p, x, &parts)?);
    }
    Ok(ClosedLoop {
        states: p.states.clone(),
        mean,
        noise,
        controller: controller.iter().map(IntervalPoly::from_poly).collect(),
    })
}

/// The noise of one state from its components `c·s`.
fn axis_noise(p: &CsbcProblem, x: &Var, parts: &[(Var, f64)]) -> Result<AxisNoise, GridError> {
    let dist = |v: &Var| &p.noise.iter().find(|(n, _)| n == v).expect("a noise var").1;
    if parts.is_empty() {
        return Ok(AxisNoise::None);
    }
    if let [(v, c)] = parts {
        if let Distribution::Uniform { a, b } = *dist(v) {
            let (e1, e2) = (point(*c) * point(a), point(*c) * point(b));
            let (lo, hi) = if *c >= 0.0 { (e1, e2) } else { (e2, e1) };
            return Ok(AxisNoise::Uniform { lo, hi });
        }
    }
    let mut mean = point(0.0);
    let mut var = point(0.0);
    for (v, c) in parts {
        let (m, s) = match *dist(v) {
            Distribution::StandardNormal => (0.0, 1.0),
            Distribution::Normal { mean, std } => (mean, std),
            ref other => {
                return Err(GridError::NotApplicable(format!(
                    "the noise `{}` of `{}` has distribution {other}: the grid form takes \
                     normal noise (any number of components) or one uniform component per state",
                    v.name(),
                    x.name()
                )))
            }
        };
        mean += point(*c) * point(m);
        let cs = point(*c) * point(s);
        var += cs * cs;
    }
    let std = var.sqrt();
    if std.is_empty() || std.inf() <= 0.0 {
        return Err(GridError::NotApplicable(format!(
            "the noise of `{}` has standard deviation 0",
            x.name()
        )));
    }
    Ok(AxisNoise::Normal { mean, std })
}

/// `[lo, hi]` as an interval (the whole line for a reversed or NaN pair).
pub fn iv(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// `x^n` over an interval, outward rounded, with even powers non-negative.
fn ipow_tight(x: Interval, n: u32) -> Interval {
    match n {
        0 => point(1.0),
        1 => x,
        _ if n.is_multiple_of(2) && x.contains(0.0) => {
            let hi = smallgain_poly::ipow(point(x.mag()), n).sup();
            iv(0.0, hi)
        }
        _ => smallgain_poly::ipow(x, n),
    }
}

/// An enclosure of `q` over the box `at` (naive interval evaluation, term by term); a
/// variable without a range makes the enclosure the whole line.
pub fn enclose(q: &IntervalPoly, at: &HashMap<Var, Interval>) -> Interval {
    let mut sum = point(0.0);
    for (m, &c) in q.terms() {
        let mut t = c;
        for &(v, e) in m.pairs() {
            match at.get(&v) {
                Some(&r) => t *= ipow_tight(r, e),
                None => return Interval::ENTIRE,
            }
        }
        sum += t;
    }
    sum
}

/// The ranges of the internal inputs and uncertain parameters (bounded sides required).
pub fn exogenous_ranges(p: &CsbcProblem) -> Result<HashMap<Var, Interval>, GridError> {
    let mut at = HashMap::new();
    for (what, b) in [("W", &p.w_box), ("D", &p.d_box)] {
        for (v, lo, hi) in b.vars() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(GridError::NotApplicable(format!(
                    "the range of `{}` in {what} is not a bounded interval",
                    v.name()
                )));
            }
            at.insert(v, iv(lo, hi));
        }
    }
    Ok(at)
}
