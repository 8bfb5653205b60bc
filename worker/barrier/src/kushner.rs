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
}

impl std::fmt::Display for KushnerCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            KushnerCase::Martingale => "martingale",
            KushnerCase::Contractive => "contractive",
            KushnerCase::Supermartingale => "supermartingale",
            KushnerCase::Trivial => "trivial",
            KushnerCase::Tube => "tube",
        })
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
/// `kappa_hat` is the slope of the linear `κ(s) ≤ κ̂ s`.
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
    let Some(t) = horizon else {
        return if c == 0.0 {
            clamp(eta / beta, KushnerCase::Supermartingale)
        } else {
            trivial
        };
    };
    let t = t as i32;
    if beta >= c / (1.0 - kappa_hat) {
        // 1 − (1 − η/β)(1 − c/β)^T through log1p/expm1: the plain product rounds to 1 (and
        // the bound to 0) once η/β and T·c/β are below the f64 resolution near 1.
        let log_keep = (-eta / beta).ln_1p() + f64::from(t) * (-c / beta).ln_1p();
        clamp(-log_keep.exp_m1(), KushnerCase::Martingale)
    } else {
        let kt = kappa_hat.powi(t);
        clamp(
            eta / beta * kt + c / ((1.0 - kappa_hat) * beta) * (1.0 - kt),
            KushnerCase::Contractive,
        )
    }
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
        // The same case with a value above 1 is reported as the trivial bound.
        assert_eq!(
            kushner_bound(0.1, 1.0, 0.5, 0.9, Some(5)).case,
            KushnerCase::Trivial
        );
        assert_eq!(
            kushner_bound(1.0, 1.0, 0.0, 0.5, Some(3)).case,
            KushnerCase::Trivial
        );
        assert_eq!(kushner_bound(0.2, 1.0, 0.0, 0.5, None).value, 0.2);
        assert_eq!(
            kushner_bound(0.2, 1.0, 0.01, 0.5, None).case,
            KushnerCase::Trivial
        );
    }
}
