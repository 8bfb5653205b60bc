//! Theorem 3.3 (eq. 3.7) and Corollary 3.4: from CBC constants to a bound on the probability of
//! reaching the unsafe set.

use serde::{Deserialize, Serialize};

/// Which case of Theorem 3.3 applied (in JSON and on screen: the lowercase name).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KushnerCase {
    /// `β ≥ c/(1 − κ̂)`: `ϰ = 1 − (1 − η/β)(1 − c/β)^T_d`.
    Martingale,
    /// `β < c/(1 − κ̂)`: `ϰ = (η/β) κ̂^T_d + c/((1 − κ̂)β) (1 − κ̂^T_d)`.
    Contractive,
    /// `c = 0`, infinite horizon (Corollary 3.4): `ϰ = η/β`.
    Supermartingale,
    /// The constants give nothing (`η ≥ β`, `κ̂ ≥ 1`, or a value above 1): the trivial bound 1.
    Trivial,
    /// Not Theorem 3.3: the tube form's bound, `T_d · m · P(|s| > r)`
    /// ([`crate::forms::tube`]).
    Tube,
    /// Not Theorem 3.3: the grid form's value `max_{X0} B_0` ([`crate::forms::grid`]).
    Grid,
}

impl std::fmt::Display for KushnerCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            KushnerCase::Martingale => "martingale",
            KushnerCase::Contractive => "contractive",
            KushnerCase::Supermartingale => "supermartingale",
            KushnerCase::Trivial => "trivial",
            KushnerCase::Tube => "tube",
            KushnerCase::Grid => "grid",
        })
    }
}

impl KushnerCase {
    /// Where the bound comes from, for messages: `Theorem 3.3 (martingale case)`, or the form
    /// whose own bound it is.
    #[must_use]
    pub fn source(self) -> String {
        match self {
            KushnerCase::Tube => "the tube form's bound".into(),
            KushnerCase::Grid => "the grid form's table".into(),
            KushnerCase::Trivial => "the trivial bound".into(),
            case => format!("Theorem 3.3, {case} case"),
        }
    }
}

/// A reachability bound with the case it came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KushnerBound {
    /// Upper bound `ϰ` on `P{sup_{0≤k<T_d} B(x(k)) ≥ β}`, clamped to `[0, 1]`.
    pub value: f64,
    /// Which formula applied.
    pub case: KushnerCase,
}

/// Theorem 3.3 for horizon `horizon` (`None`: infinite horizon, which needs `c = 0`).
/// `kappa_hat` is the slope of the linear `κ(s) ≤ κ̂ s`. The value is rigorous: at least the
/// formula's exact real value for the given `f64` constants (directed rounding, then
/// four units in the last place up, so a printed bound parsed back is still above it).
pub fn kushner_bound(
    eta: f64,
    beta: f64,
    c: f64,
    kappa_hat: f64,
    horizon: Option<u32>,
) -> KushnerBound {
    let trivial = KushnerBound {
        value: 1.0,
        case: KushnerCase::Trivial,
    };
    let finite = [eta, beta, c, kappa_hat].iter().all(|v| v.is_finite());
    if !finite
        || beta <= 0.0
        || eta < 0.0
        || c < 0.0
        || eta >= beta
        || !(0.0..1.0).contains(&kappa_hat)
    {
        return trivial;
    }
    let clamp = |v: f64, case| {
        if v.is_finite() && v < 1.0 {
            KushnerBound {
                value: v.max(0.0),
                case,
            }
        } else {
            trivial
        }
    };
    // Directed rounding by hand: every operation in round-to-nearest, then moved one unit in
    // the last place outward (`hi`/`lo`), so each `_hi` is at least and each `_lo` at most the
    // exact real value. All quantities are non-negative.
    let hi = |v: f64| v.next_up();
    let lo = |v: f64| v.next_down().max(0.0);
    let (eb_lo, eb_hi) = (lo(eta / beta), hi(eta / beta));
    let (cb_lo, cb_hi) = (lo(c / beta), hi(c / beta));
    let Some(t) = horizon else {
        return if c == 0.0 {
            clamp(up(eb_hi), KushnerCase::Supermartingale)
        } else {
            trivial
        };
    };
    // Both formulas as sums of non-negative terms (no cancellation, so tiny bounds keep their
    // relative accuracy):
    // 1 − (1 − η/β)(1 − c/β)^T = η/β + (1 − η/β)·(c/β)·Σ_{j<T} (1 − c/β)^j, and
    // (η/β)κ̂^T + c/((1 − κ̂)β)·(1 − κ̂^T) = (η/β)κ̂^T + (c/β)·Σ_{j<T} κ̂^j.
    let martingale = || {
        let s = geometric_hi(hi(1.0 - cb_lo), t);
        hi(eb_hi + hi(hi(hi(1.0 - eb_lo) * cb_hi) * s))
    };
    let contractive = || {
        // `powi` is square and multiply: at most 2·⌈log₂ T⌉ roundings of non-negative numbers.
        let roundings = 2.0 * (32 - t.leading_zeros()) as f64 + 2.0;
        let kt = hi(kappa_hat.powi(t as i32) * (1.0 + roundings * f64::EPSILON));
        hi(hi(eb_hi * kt) + hi(cb_hi * geometric_hi(kappa_hat, t)))
    };
    let (one_minus_k_lo, one_minus_k_hi) = (lo(1.0 - kappa_hat), hi(1.0 - kappa_hat));
    let threshold_hi = hi(c / one_minus_k_lo);
    let threshold_lo = lo(c / one_minus_k_hi);
    if beta >= threshold_hi {
        clamp(up(martingale()), KushnerCase::Martingale)
    } else if beta < threshold_lo {
        clamp(up(contractive()), KushnerCase::Contractive)
    } else {
        // Too close to tell in floating point: the formulas agree at the boundary, and the
        // larger of the two is an upper bound whichever case holds.
        let (m, q) = (up(martingale()), up(contractive()));
        if m >= q {
            clamp(m, KushnerCase::Martingale)
        } else {
            clamp(q, KushnerCase::Contractive)
        }
    }
}

/// An upper bound of `Σ_{j<n} r^j` for `r ≥ 0`: Horner in round-to-nearest, `2n` roundings of
/// non-negative numbers, each a relative `2⁻⁵³` at most, covered by the factor
/// `1 + (2n + 2)·2⁻⁵²` (valid far beyond any horizon, `n·2⁻⁵² ≪ 1`).
fn geometric_hi(r: f64, n: u32) -> f64 {
    let s = (0..n).fold(0.0, |acc: f64, _| acc * r + 1.0);
    (s * (1.0 + (2.0 * n as f64 + 2.0) * f64::EPSILON)).next_up()
}

/// `x` moved up by four units in the last place: a bound that is still above the exact value
/// after a decimal round trip of the printed number.
fn up(x: f64) -> f64 {
    if x.is_nan() {
        return f64::INFINITY;
    }
    (0..4).fold(x, |v, _| v.next_up())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_room_numbers() {
        // Paper §7.1: η = 0.13, β = 4.4, c = 0.0139, κ = 0.99, T_d = 10 → 0.054 (printed).
        let b = kushner_bound(0.13, 4.4, 0.0139, 0.99, Some(10));
        assert_eq!(b.case, KushnerCase::Martingale);
        let want = 1.0 - (1.0 - 0.13 / 4.4) * (1.0 - 0.0139 / 4.4_f64).powi(10);
        assert!((b.value - want).abs() < 1e-15);
        assert!((b.value - 0.0591).abs() < 1e-3, "{}", b.value);
    }

    #[test]
    fn contractive_case_and_trivial() {
        // β = 1 < c/(1 − κ̂) = 1.5: second case.
        let b = kushner_bound(0.1, 1.0, 0.15, 0.9, Some(5));
        assert_eq!(b.case, KushnerCase::Contractive);
        let kt = 0.9_f64.powi(5);
        assert!((b.value - (0.1 * kt + 0.15 / 0.1 * (1.0 - kt))).abs() < 1e-12);
    }

    #[test]
    fn tiny_bounds_are_rounded_up_and_keep_their_relative_accuracy() {
        // η/β = 1e-12, c/β = 1e-13, T = 10: 1e-12 + (1 − 1e-12)·(1 − (1 − 1e-13)^10) ≈ 2e-12,
        // where the f64 formula 1 − (1 − a)(1 − b)^T loses all but a few digits.
        let b = kushner_bound(1e-12, 1.0, 1e-13, 0.99, Some(10));
        assert_eq!(b.case, KushnerCase::Martingale);
        let exact =
            1e-12 + (1.0 - 1e-12) * 1e-13 * (0..10).map(|j| (1.0 - 1e-13f64).powi(j)).sum::<f64>();
        assert!(
            (exact..=exact * (1.0 + 1e-14)).contains(&b.value),
            "{} vs {exact}",
            b.value
        );
        // The same case with a value above 1 is reported as the trivial bound.
        assert_eq!(
            kushner_bound(0.1, 1.0, 0.5, 0.9, Some(5)).case,
            KushnerCase::Trivial
        );
        assert_eq!(
            kushner_bound(1.0, 1.0, 0.0, 0.5, Some(3)).case,
            KushnerCase::Trivial
        );
        let v = kushner_bound(0.2, 1.0, 0.0, 0.5, None).value;
        assert!((0.2..0.2 + 1e-15).contains(&v));
        assert_eq!(
            kushner_bound(0.2, 1.0, 0.01, 0.5, None).case,
            KushnerCase::Trivial
        );
    }
}
