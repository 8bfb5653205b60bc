//! Directed rounding for the probability bounds: sums and products of non-negative `f64`
//! rounded upward (and `1 − p` rounded downward), so that a printed `P(violation)` is at or
//! above the exact value of the arithmetic that forms it — the network's union bound
//! `Σ_i ϰ_i` and Theorem 5.6's sum-product. Each operation is the round-to-nearest result,
//! moved one float up only when its exact error (TwoSum for a sum, a fused multiply-add for
//! a product) says the true value lies above it: exact operations (`0 + x`, small integers
//! times a bound) stay exact.

/// Products below this magnitude may have an error a fused multiply-add cannot represent
/// (gradual underflow); they are moved up unconditionally.
const TINY: f64 = 1e-290;

/// `a + b` rounded upward.
pub fn add_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    if !s.is_finite() {
        return s;
    }
    // TwoSum (Knuth): `err` is exactly `(a + b) − s`.
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    if err > 0.0 {
        s.next_up()
    } else {
        s
    }
}

/// `a − b` rounded downward (an exact zero is `+0`, as `a − b` gives it).
pub fn sub_down(a: f64, b: f64) -> f64 {
    -add_up(-a, b) + 0.0
}

/// `a · b` rounded upward.
pub fn mul_up(a: f64, b: f64) -> f64 {
    let p = a * b;
    if a == 0.0 || b == 0.0 || !p.is_finite() {
        return p;
    }
    if p.abs() < TINY {
        return p.next_up();
    }
    // `a · b − p` is exactly representable here, so the fused result is exact.
    if a.mul_add(b, -p) > 0.0 {
        p.next_up()
    } else {
        p
    }
}

/// The sum of `terms` rounded upward (each partial sum rounded up).
pub fn sum_up(terms: impl IntoIterator<Item = f64>) -> f64 {
    terms.into_iter().fold(0.0, add_up)
}

/// The product of `factors` rounded upward (each partial product rounded up; for
/// non-negative factors).
pub fn product_up(factors: impl IntoIterator<Item = f64>) -> f64 {
    factors.into_iter().fold(1.0, mul_up)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_up_only_where_the_nearest_float_is_below() {
        // 0.1 + 0.2 rounds to nearest above the exact sum of the two doubles: kept.
        let (a, b) = (0.1f64, 0.2f64);
        assert_eq!(add_up(a, b), a + b);
        // 1 + 2⁻⁶⁰ rounds down to 1: moved up.
        let tiny = 2f64.powi(-60);
        assert_eq!(add_up(1.0, tiny), 1.0f64.next_up());
        assert_eq!(add_up(0.0, 0.25), 0.25);
        assert_eq!(sum_up([0.0; 4]), 0.0);
        // 1/3 · 3 rounds to 1 and the exact product is below 1: kept; 1/3 · 1/3 checked.
        let third = 1.0f64 / 3.0;
        assert_eq!(mul_up(third, 3.0), 1.0);
        let p = mul_up(third, third);
        assert!(p >= third * third && p <= (third * third).next_up());
        assert_eq!(mul_up(7.0, 0.125), 0.875);
        assert_eq!(mul_up(0.0, 1e-300), 0.0);
        assert!(mul_up(1e-200, 1e-200) > 0.0);
        // 1 − 2⁻⁶⁰ rounds up to 1: moved down.
        assert_eq!(sub_down(1.0, tiny), 1.0f64.next_down());
        assert_eq!(sub_down(1.0, 0.25), 0.75);
        assert!(sub_down(1.0, 1.0).is_sign_positive());
    }

    #[test]
    fn a_long_sum_is_above_the_exact_one() {
        // 10⁶ copies of 0.1 (the double, slightly above 1/10): the exact sum is above 10⁵, so
        // the upward sum must be; it is never below the plain (round-to-nearest) sum, and
        // within about one ulp per term of the exact sum.
        let x = 0.1f64;
        let up = sum_up(std::iter::repeat_n(x, 1_000_000));
        assert!(up > 1e5, "{up}");
        assert!(up - 1e5 < 1e-4, "{up}");
        let plain: f64 = std::iter::repeat_n(x, 1_000_000).sum();
        assert!(up >= plain, "{up} vs {plain}");
    }
}
