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

/// Chooses `π`, `δ̄` (and `π̄`) to minimise `score(max form)` over a log-spaced grid refined
/// around its best point, for both conversions; returns the best.
pub fn best_conversion(s: SumForm, score: &dyn Fn(&MaxForm) -> f64) -> Option<MaxForm> {
    let mut best: Option<(f64, MaxForm)> = None;
    let mut consider = |m: Option<MaxForm>| {
        if let Some(m) = m {
            let v = score(&m);
            if v.is_finite() && best.as_ref().is_none_or(|b| v < b.0) {
                best = Some((v, m));
            }
        }
    };
    let pis: Vec<f64> = (1..100).map(|k| k as f64 / 100.0).collect();
    let deltas: Vec<f64> = (-40..=40).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
    for &pi in &pis {
        for &d in &deltas {
            consider(sum_to_max(s, Conversion::Direct, pi, 0.0, d));
        }
    }
    for &pi in pis.iter().step_by(4) {
        for &d in deltas.iter().step_by(4) {
            for pb in [1.01, 1.1, 1.5, 2.0, 4.0, 10.0, 100.0] {
                consider(sum_to_max(s, Conversion::Paper, pi, pb, d));
            }
        }
    }
    // Local refinement of the best point.
    if let Some((_, m)) = best {
        let (mut pi, mut d) = (m.pi, m.delta_bar);
        let mut step = (0.01, 0.1);
        for _ in 0..40 {
            let mut improved = false;
            for (dp, dd) in [(step.0, 0.0), (-step.0, 0.0), (0.0, step.1), (0.0, -step.1)] {
                let (p2, d2) = (pi + dp, d * 10f64.powf(dd));
                let cand = sum_to_max(s, m.conversion, p2, m.pi_bar.unwrap_or(0.0), d2);
                if let Some(c) = cand {
                    let v = score(&c);
                    if v < best.as_ref().map_or(f64::INFINITY, |b| b.0) {
                        best = Some((v, c));
                        pi = p2;
                        d = d2;
                        improved = true;
                    }
                }
            }
            if !improved {
                step = (step.0 / 2.0, step.1 / 2.0);
            }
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
