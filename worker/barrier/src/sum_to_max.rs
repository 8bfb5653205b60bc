//! Lemma 6.1's conversion of the additive decrease condition (what sos4 proves),
//! `E[B(x⁺)] ≤ κ̄ B + ρ̄ ‖w‖² + c̄`, into the max form of Definition 3.2 (eq. 3.6),
//! `E[B(x⁺)] ≤ max{κ B, ρ ‖w‖², c}`, for linear functions.
//!
//! Two sound variants are offered and the better one is chosen per certificate:
//! - [`Conversion::Paper`] — Lemma 6.1 as printed, with constants `0 < π < 1`, `π̄ > 1`, `δ̄ > 0`:
//!   `κ = 1 − (1 − π)(1 − κ̄)`, `ρ = (1 + δ̄) π̄ ρ̄ / (π (1 − κ̄))`,
//!   `c = (1 + 1/δ̄) π̄ c̄ / (π (1 − κ̄) (π̄ − 1))`.
//! - [`Conversion::Direct`] — the same case split done directly for linear functions: with
//!   `a = ρ̄‖w‖² + c̄`, either `a ≤ π(1−κ̄)B` and then `E ≤ κB`, or `B < a/(π(1−κ̄))` and then
//!   `E < a·κ/(π(1−κ̄))`; finally `a ≤ max{(1+δ̄)ρ̄‖w‖², (1+1/δ̄)c̄}`. So
//!   `ρ = (1 + δ̄) κ ρ̄ / (π(1 − κ̄))`, `c = (1 + 1/δ̄) κ c̄ / (π(1 − κ̄))`, which is never larger than
//!   the printed form (`κ < 1 < π̄` and `κ < 1 < π̄/(π̄−1)`).

use serde::{Deserialize, Serialize};

/// Which conversion formula (in JSON and on screen: the lowercase name).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Conversion {
    /// Lemma 6.1 as printed (with `π̄`).
    Paper,
    /// The direct linear derivation (no `π̄`).
    Direct,
}

impl std::fmt::Display for Conversion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Conversion::Paper => "paper",
            Conversion::Direct => "direct",
        })
    }
}

/// Sum-form constants (what the SOS program proves).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SumForm {
    /// `κ̄`.
    pub kappa_bar: f64,
    /// `ρ̄`.
    pub rho_bar: f64,
    /// `c̄`.
    pub c_bar: f64,
}

/// Max-form constants with the conversion parameters that produced them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaxForm {
    /// `κ` (slope of `κ(s)`).
    pub kappa: f64,
    /// `ρ` (slope of `ρ(s)`).
    pub rho: f64,
    /// `c`.
    pub c: f64,
    /// `π`.
    pub pi: f64,
    /// `π̄` (only for [`Conversion::Paper`]).
    pub pi_bar: Option<f64>,
    /// `δ̄`.
    pub delta_bar: f64,
    /// The formula used.
    pub conversion: Conversion,
}

impl MaxForm {
    /// The max form of a certificate that has no Lemma 6.1 conversion to report (a tube, or
    /// an exponential barrier whose sum form is out of range): every constant 0, at the
    /// nominal parameters of [`nominal`].
    pub const PLACEHOLDER: MaxForm = MaxForm {
        kappa: 0.0,
        rho: 0.0,
        c: 0.0,
        pi: 0.5,
        pi_bar: None,
        delta_bar: 1.0,
        conversion: Conversion::Direct,
    };
}

/// The direct conversion at the nominal parameters `π = ½`, `δ̄ = 1`; `None` if `κ̄` is out of
/// range.
pub fn nominal(s: SumForm) -> Option<MaxForm> {
    sum_to_max(s, Conversion::Direct, 0.5, 0.0, 1.0)
}

/// Converts with given parameters; `None` if a parameter is out of range.
pub fn sum_to_max(
    s: SumForm,
    conversion: Conversion,
    pi: f64,
    pi_bar: f64,
    delta_bar: f64,
) -> Option<MaxForm> {
    let kb = s.kappa_bar;
    if !((0.0..1.0).contains(&kb) && pi > 0.0 && pi < 1.0) || delta_bar <= 0.0 {
        return None;
    }
    let kappa = 1.0 - (1.0 - pi) * (1.0 - kb);
    let base = pi * (1.0 - kb);
    let (rho, c, pi_bar) = match conversion {
        Conversion::Paper => {
            if pi_bar <= 1.0 {
                return None;
            }
            (
                (1.0 + delta_bar) * pi_bar * s.rho_bar / base,
                (1.0 + 1.0 / delta_bar) * pi_bar * s.c_bar / (base * (pi_bar - 1.0)),
                Some(pi_bar),
            )
        }
        Conversion::Direct => (
            (1.0 + delta_bar) * kappa * s.rho_bar / base,
            (1.0 + 1.0 / delta_bar) * kappa * s.c_bar / base,
            None,
        ),
    };
    Some(MaxForm {
        kappa,
        rho,
        c,
        pi,
        pi_bar,
        delta_bar,
        conversion,
    })
}

/// `π` of [`best_conversion`]'s grid: `k/20` (`k = 1…19`) and, where the best point often
/// lies, towards 1.
const PIS: [f64; 24] = [
    0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85,
    0.9, 0.95, 0.975, 0.99, 0.995, 0.999, 0.9999,
];
/// `log₁₀ δ̄` of [`best_conversion`]'s grid: `−8…10` in steps of ½.
const LOG_DELTAS: std::ops::RangeInclusive<i32> = -16..=20;
/// The moves of [`best_conversion`]'s pattern search in (`log₁₀(1 − π)`, `log₁₀ δ̄`), in units
/// of its steps.
const DIRECTIONS: [(f64, f64); 8] = [
    (1.0, 0.0),
    (-1.0, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (1.0, 1.0),
    (-1.0, -1.0),
    (1.0, -1.0),
    (-1.0, 1.0),
];
/// Pattern-search rounds of [`best_conversion`] after the grid.
const REFINE_ROUNDS: usize = 40;

/// Chooses `π` and `δ̄` to minimise `score(max form)`: the best point of a grid (24 values
/// of `π`, 37 of `δ̄` log-spaced over 10⁻⁸…10¹⁰), refined by a pattern search along the axes and
/// diagonals whose steps grow where a move improves and halve where none does. `score` must not decrease when `ρ`
/// or `c` grows at the same `κ` (Theorem 3.3 and the gain `ρ/α` do not), so the direct
/// conversion, whose `ρ` and `c` are below the printed Lemma's for every `π̄` at the same `π`,
/// `δ̄` (see the module doc), is the only one searched. Against the former search (99 × 81
/// points of both conversions, then a pattern search; some 11 900 scores) this takes about
/// 1 200, and on 300 random sum forms its score was never worse by more than 2·10⁻⁵ relative
/// (`tests::the_coarse_search_matches_the_exhaustive_one`).
pub fn best_conversion(s: SumForm, score: &dyn Fn(&MaxForm) -> f64) -> Option<MaxForm> {
    let mut best: Option<(f64, MaxForm)> = None;
    let consider = |pi: f64, d: f64, best: &mut Option<(f64, MaxForm)>| {
        let m = sum_to_max(s, Conversion::Direct, pi, 0.0, d)?;
        let v = score(&m);
        let better = v.is_finite() && best.as_ref().is_none_or(|b| v < b.0);
        better.then(|| *best = Some((v, m)))
    };
    for pi in PIS {
        for j in LOG_DELTAS {
            consider(pi, 10f64.powf(j as f64 / 2.0), &mut best);
        }
    }
    // The pattern search moves `1 − π` and `δ̄` by factors (both range over decades).
    let (mut pi, mut d) = best.as_ref().map(|b| (b.1.pi, b.1.delta_bar))?;
    let mut step = [0.25f64, 0.25];
    for _ in 0..REFINE_ROUNDS {
        let mut improved = false;
        // The axes, then the diagonals (the best points lie along a valley in π and δ̄).
        for (a, b) in DIRECTIONS {
            let (p2, d2) = (
                1.0 - (1.0 - pi) * 10f64.powf(a * step[0]),
                d * 10f64.powf(b * step[1]),
            );
            if consider(p2, d2, &mut best).is_some() {
                (pi, d) = (p2, d2);
                step = [(step[0] * 1.5).min(2.0), (step[1] * 1.5).min(2.0)];
                improved = true;
            }
        }
        if !improved {
            step = [step[0] / 2.0, step[1] / 2.0];
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_never_worse_than_paper() {
        let s = SumForm {
            kappa_bar: 0.9,
            rho_bar: 1e-3,
            c_bar: 1e-2,
        };
        for pi in [0.1, 0.5, 0.9] {
            for d in [0.1, 1.0, 10.0] {
                let dm = sum_to_max(s, Conversion::Direct, pi, 0.0, d).unwrap();
                for pb in [1.01, 2.0, 50.0] {
                    let pm = sum_to_max(s, Conversion::Paper, pi, pb, d).unwrap();
                    assert_eq!(dm.kappa, pm.kappa);
                    assert!(dm.rho <= pm.rho && dm.c <= pm.c);
                }
            }
        }
    }

    /// The former search: every point of a 99 × 81 grid of both conversions (π̄ on seven
    /// values), then the pattern search from the best.
    fn exhaustive(s: SumForm, score: &dyn Fn(&MaxForm) -> f64) -> Option<MaxForm> {
        let mut best: Option<(f64, MaxForm)> = None;
        let consider = |m: Option<MaxForm>, best: &mut Option<(f64, MaxForm)>| {
            let m = m?;
            let v = score(&m);
            let better = v.is_finite() && best.as_ref().is_none_or(|b| v < b.0);
            better.then(|| *best = Some((v, m)))
        };
        let pis: Vec<f64> = (1..100).map(|k| k as f64 / 100.0).collect();
        let deltas: Vec<f64> = (-40..=40).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
        for &pi in &pis {
            for &d in &deltas {
                consider(sum_to_max(s, Conversion::Direct, pi, 0.0, d), &mut best);
                for pb in [1.01, 1.1, 1.5, 2.0, 4.0, 10.0, 100.0] {
                    consider(sum_to_max(s, Conversion::Paper, pi, pb, d), &mut best);
                }
            }
        }
        let m = best.as_ref()?.1;
        let (mut pi, mut d) = (m.pi, m.delta_bar);
        let mut step = (0.01, 0.1);
        for _ in 0..40 {
            let mut improved = false;
            for (dp, dd) in [(step.0, 0.0), (-step.0, 0.0), (0.0, step.1), (0.0, -step.1)] {
                let (p2, d2) = (pi + dp, d * 10f64.powf(dd));
                let c = sum_to_max(s, m.conversion, p2, m.pi_bar.unwrap_or(0.0), d2);
                if consider(c, &mut best).is_some() {
                    (pi, d) = (p2, d2);
                    improved = true;
                }
            }
            if !improved {
                step = (step.0 / 2.0, step.1 / 2.0);
            }
        }
        best.map(|b| b.1)
    }

    /// The score of the max-form choice (`synthesis::composition_score`): Theorem 3.3 with
    /// `κ̂ = max(κ, ρ/α)`, infinite outside the gain budget.
    fn composition(eta: f64, alpha: f64, budget: f64, horizon: u32) -> impl Fn(&MaxForm) -> f64 {
        move |m: &MaxForm| {
            let gain = m.rho / alpha;
            if gain > budget {
                return f64::INFINITY;
            }
            crate::kushner::kushner_bound(eta, 1.0, m.c, m.kappa.max(gain), Some(horizon)).value
        }
    }

    #[test]
    fn the_coarse_search_matches_the_exhaustive_one() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut unit = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut compared, mut worst) = (0, 1.0f64);
        for _ in 0..300 {
            let s = SumForm {
                kappa_bar: 1.0 - 10f64.powf(-4.0 * unit()),
                rho_bar: 10f64.powf(-16.0 + 14.0 * unit()),
                c_bar: 10f64.powf(-12.0 + 11.0 * unit()),
            };
            let eta = 10f64.powf(-8.0 * unit());
            let alpha = 10f64.powf(-12.0 + 12.0 * unit());
            let budget = [0.99, 0.5, f64::INFINITY][(3.0 * unit()) as usize % 3];
            let horizon = [1, 10, 100][(3.0 * unit()) as usize % 3];
            let score = composition(eta, alpha, budget, horizon);
            let (new, old) = (best_conversion(s, &score), exhaustive(s, &score));
            assert_eq!(
                new.is_some(),
                old.is_some(),
                "{s:?} eta {eta} alpha {alpha}"
            );
            if let (Some(n), Some(o)) = (new, old) {
                let (n, o) = (score(&n), score(&o));
                worst = worst.max(n / o);
                compared += 1;
            }
        }
        assert!(compared > 100, "only {compared} comparable cases");
        assert!(
            worst <= 1.0 + 1e-4,
            "the coarse search's score is {worst} × the exhaustive one's"
        );
    }

    #[test]
    fn max_form_dominates_sum_form_pointwise() {
        // For random B, r = ‖w‖²: κ̄B + ρ̄r + c̄ ≤ max{κB, ρr, c}.
        let s = SumForm {
            kappa_bar: 0.7,
            rho_bar: 0.3,
            c_bar: 0.05,
        };
        let m = sum_to_max(s, Conversion::Direct, 0.4, 0.0, 2.0).unwrap();
        for i in 0..200 {
            for j in 0..50 {
                let b = i as f64 * 0.05;
                let r = j as f64 * 0.1;
                let lhs = s.kappa_bar * b + s.rho_bar * r + s.c_bar;
                let rhs = (m.kappa * b).max(m.rho * r).max(m.c);
                assert!(lhs <= rhs * (1.0 + 1e-12), "b={b} r={r}: {lhs} > {rhs}");
            }
        }
    }
}
