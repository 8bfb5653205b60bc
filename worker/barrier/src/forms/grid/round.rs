//! Directed rounding in natural-log space: every function returns a bound on the proved side
//! (`_up`: at or above the exact value, `_down`: at or below).
//!
//! What this relies on: IEEE-754 round-to-nearest for `+ − ×` (the error of one operation is
//! recovered exactly by TwoSum / FMA and the result moved one ulp when it fell on the wrong
//! side), and libm's `exp`, `log` and `erfc` (the FreeBSD msun ports in the `libm` crate, each
//! documented below 1 ulp) within a relative [`LIBM_REL`] = 2⁻⁴⁰ (≈ 9·10⁻¹³, thousands of
//! ulps) plus one subnormal ulp of absolute error. Far tails never underflow: a probability is
//! carried as its logarithm, and below `Q(x)` for `x ≥` [`MILLS_FROM`] the Gaussian tail is the
//! closed-form Mills bound `Q(x) ≤ φ(x)/x`, evaluated in log space.

/// The relative error allowed to each libm result.
pub const LIBM_REL: f64 = 9.094947017729282e-13; // 2^-40

/// Above this argument the upper Gaussian tail is the Mills bound (in log space).
pub const MILLS_FROM: f64 = 20.0;

/// `e^-60` rounded up (8.75651076269652e-27 to 15 digits; above it by a relative 1e-14).
const E_MINUS_60_UP: f64 = 8.756_510_762_696_6e-27;

/// `ln √(2π)` rounded down.
const LN_SQRT_2PI_DOWN: f64 = 0.918_938_533_204_672_7;

/// `a + b` rounded up (TwoSum: the exact error decides whether the rounded sum is below).
pub fn add_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return s;
    }
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    if err > 0.0 {
        s.next_up()
    } else {
        s
    }
}

/// `a + b` rounded down.
pub fn add_down(a: f64, b: f64) -> f64 {
    -add_up(-a, -b)
}

/// `a − b` rounded up.
pub fn sub_up(a: f64, b: f64) -> f64 {
    add_up(a, -b)
}

/// `a − b` rounded down.
pub fn sub_down(a: f64, b: f64) -> f64 {
    add_down(a, -b)
}

/// `a · b` rounded up (FMA gives the exact error).
pub fn mul_up(a: f64, b: f64) -> f64 {
    let p = a * b;
    if !p.is_finite() {
        return p;
    }
    if a.mul_add(b, -p) > 0.0 {
        p.next_up()
    } else {
        p
    }
}

/// `a · b` rounded down.
pub fn mul_down(a: f64, b: f64) -> f64 {
    -mul_up(-a, b)
}

/// An upper bound of `ln x` (`x ≥ 0`; `ln 0 = −∞`).
pub fn ln_up(x: f64) -> f64 {
    if x <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if x == 1.0 {
        return 0.0;
    }
    let r = libm::log(x);
    (r + r.abs() * LIBM_REL).next_up()
}

/// A lower bound of `ln x`.
pub fn ln_down(x: f64) -> f64 {
    if x <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if x == 1.0 {
        return 0.0;
    }
    let r = libm::log(x);
    (r - r.abs() * LIBM_REL).next_down()
}

/// An upper bound of `e^x`, never 0 (a result in the subnormal range gains an absolute ulp).
pub fn exp_up(x: f64) -> f64 {
    if x == f64::NEG_INFINITY {
        return 0.0;
    }
    if x == 0.0 {
        return 1.0;
    }
    let r = libm::exp(x);
    (r * (1.0 + 2.0 * LIBM_REL)).next_up().next_up()
}

/// A lower bound of `e^x` (≥ 0).
pub fn exp_down(x: f64) -> f64 {
    if x == 0.0 {
        return 1.0;
    }
    let r = libm::exp(x);
    ((r * (1.0 - 2.0 * LIBM_REL)).next_down().next_down()).max(0.0)
}

/// An upper bound of `ln Σ e^{l_i}` (`−∞` for no terms or all `−∞`).
pub fn ln_sum_exp_up(terms: &[f64]) -> f64 {
    let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if m == f64::INFINITY {
        return m;
    }
    let mut s = 0.0;
    // Terms more than 60 below the largest are counted, each bounded by e^-60 (no exp).
    let mut small = 0u32;
    for &l in terms {
        if l == f64::NEG_INFINITY {
            continue;
        }
        let d = sub_up(l, m);
        if d < -60.0 {
            small += 1;
            continue;
        }
        s = add_up(s, exp_up(d));
    }
    if small > 0 {
        s = add_up(s, mul_up(f64::from(small), E_MINUS_60_UP));
    }
    add_up(m, ln_up(s))
}

/// `x/√2` rounded down (`x ≥ 0`): `FRAC_1_SQRT_2` and the product are each within half an ulp.
fn over_sqrt2_down(x: f64) -> f64 {
    (x * std::f64::consts::FRAC_1_SQRT_2) * (1.0 - 4.0 * f64::EPSILON)
}

/// `x/√2` rounded up (`x ≥ 0`).
fn over_sqrt2_up(x: f64) -> f64 {
    (x * std::f64::consts::FRAC_1_SQRT_2) * (1.0 + 4.0 * f64::EPSILON)
}

/// An upper bound of the standard normal upper tail `Q(x) = P(Z > x)`, in `[0, 1]`.
pub fn q_up(x: f64) -> f64 {
    if x.is_nan() {
        return 1.0;
    }
    if x <= 0.0 {
        return sub_up(1.0, q_down(-x)).min(1.0);
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    // erfc is decreasing: an argument rounded down gives an upper value.
    let e = libm::erfc(over_sqrt2_down(x));
    ((e * 0.5) * (1.0 + LIBM_REL)).next_up().next_up().min(1.0)
}

/// A lower bound of `Q(x)`, in `[0, 1]`.
pub fn q_down(x: f64) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    if x < 0.0 {
        return sub_down(1.0, q_up(-x)).max(0.0);
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    let e = libm::erfc(over_sqrt2_up(x));
    ((e * 0.5) * (1.0 - LIBM_REL)).next_down().max(0.0)
}

/// An upper bound of `ln Q(x)`: libm's `erfc` below [`MILLS_FROM`], the Mills bound
/// `ln Q(x) ≤ −x²/2 − ln x − ln √(2π)` above (exact for `x > 0`, within `ln(1 + 1/x²)` of
/// the truth).
pub fn ln_q_up(x: f64) -> f64 {
    if x < MILLS_FROM {
        return ln_up(q_up(x));
    }
    if x == f64::INFINITY {
        return f64::NEG_INFINITY;
    }
    let half_sq = mul_down(x, x) * 0.5;
    let t = sub_up(-half_sq, ln_down(x));
    sub_up(t, LN_SQRT_2PI_DOWN)
}

/// An upper bound of `ln (Φ(β) − Φ(α))` for `α ≤ β` (the mass of `[α, β]` under a standard
/// normal); `α = −∞` and `β = +∞` allowed.
pub fn ln_normal_mass_up(alpha: f64, beta: f64) -> f64 {
    if alpha.is_nan() || beta.is_nan() {
        return 0.0;
    }
    if alpha >= beta {
        return f64::NEG_INFINITY;
    }
    if alpha >= 0.0 {
        return ln_upper_tail_mass_up(alpha, beta);
    }
    if beta <= 0.0 {
        return ln_upper_tail_mass_up(-beta, -alpha);
    }
    // Straddles 0: 1 − Q(β) − Q(−α).
    let m = sub_up(sub_up(1.0, q_down(beta)), q_down(-alpha));
    ln_up(m.clamp(0.0, 1.0))
}

/// `ln (Q(a) − Q(b))` rounded up, `0 ≤ a < b`.
fn ln_upper_tail_mass_up(a: f64, b: f64) -> f64 {
    if a < MILLS_FROM {
        let m = sub_up(q_up(a), q_down(b));
        return ln_up(m.clamp(0.0, 1.0));
    }
    // Deep in the tail Q(b) is dropped (it is below Q(a)·e^{−a(b−a)}).
    ln_q_up(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directed_sums_bracket_the_exact_value() {
        let (a, b) = (0.1, 0.2);
        assert!(add_up(a, b) >= add_down(a, b));
        assert_eq!(add_up(1.0, 2.0), 3.0);
        // 1 + 2^-60 is not representable: the upper sum moves up, the lower stays.
        let t = 2f64.powi(-60);
        assert_eq!(add_down(1.0, t), 1.0);
        assert_eq!(add_up(1.0, t), 1.0f64.next_up());
        assert_eq!(mul_up(3.0, 1.0 / 3.0).max(1.0), mul_up(3.0, 1.0 / 3.0));
    }

    #[test]
    fn the_gaussian_tail_is_bracketed_and_continues_in_log_space() {
        // Q(1) = 0.15865525393145705 (to 17 digits).
        let q1 = 0.158_655_253_931_457_05;
        assert!(q_down(1.0) <= q1 && q1 <= q_up(1.0));
        assert!(q_up(1.0) / q1 - 1.0 < 1e-11);
        // Q(25) = 3.0567e-138: the log-space bound is above and close.
        let ln_q25 = (3.056_696_706_382_87e-138f64).ln();
        assert!(ln_q_up(25.0) >= ln_q25 && ln_q_up(25.0) - ln_q25 < 2e-3);
        // Q(40) underflows nowhere: ln Q(40) ≈ −804.6.
        let l = ln_q_up(40.0);
        assert!(l.is_finite() && l > -805.0 && l < -804.0, "{l}");
        // Just below and above the switch the two branches agree to the Mills factor.
        assert!((ln_q_up(19.999) - ln_q_up(20.0)).abs() < 0.03);
    }

    #[test]
    fn masses_and_sums_in_log_space() {
        // Mass of [−1, 1] = 0.6826894921370859.
        let m = ln_normal_mass_up(-1.0, 1.0).exp();
        assert!(
            (0.682_689_492_137_085_9..0.682_689_492_14).contains(&m),
            "{m}"
        );
        assert_eq!(ln_normal_mass_up(2.0, 1.0), f64::NEG_INFINITY);
        let s = ln_sum_exp_up(&[-1000.0, -1000.0]);
        assert!(s >= -1000.0 + 2f64.ln() && s < -1000.0 + 2f64.ln() + 1e-9);
        assert_eq!(ln_sum_exp_up(&[]), f64::NEG_INFINITY);
        assert!(exp_up(-800.0) > 0.0);
        assert!(E_MINUS_60_UP >= libm::exp(-60.0) * (1.0 + 1e-15));
        // Terms far below the largest are bounded, not dropped.
        let t = ln_sum_exp_up(&[0.0, -61.0, -70.0]);
        assert!(
            t >= (1.0 + (-61f64).exp() + (-70f64).exp()).ln() && t < 1e-15,
            "{t}"
        );
    }
}
