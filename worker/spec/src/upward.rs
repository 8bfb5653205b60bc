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

/// The digits and decimal exponent of `|x|`'s exact value (`x` finite): `d₀.d₁d₂… × 10^e`,
/// at least 800 digits (an `f64` has at most 767 significant ones, so this is exact).
fn exact_digits(x: f64) -> (Vec<u8>, i32) {
    let s = format!("{:.800e}", x.abs());
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let digits = m
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .collect();
    (digits, e.parse().unwrap_or(0))
}

/// How the shortest round-trip decimal of `x` (what `{:e}` prints, and what serde_json stores)
/// compares with `x` itself (`x` finite).
fn shortest_vs_exact(x: f64) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    let s = format!("{:e}", x.abs());
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let short: Vec<u8> = m
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .collect();
    let (exact, ee) = exact_digits(x);
    // The shortest decimal with k digits is the nearest k-digit one: the truncation of the
    // exact value or the next k-digit number above it.
    let k = short.len();
    let truncation = e.parse::<i32>().ok() == Some(ee) && exact.get(..k) == Some(&short[..]);
    let magnitude = match (
        truncation,
        exact[k.min(exact.len())..].iter().any(|&d| d != 0),
    ) {
        (true, false) => Ordering::Equal,
        (true, true) => Ordering::Less,
        (false, _) => Ordering::Greater,
    };
    if x < 0.0 {
        magnitude.reverse()
    } else {
        magnitude
    }
}

/// The largest `f64` at most `x` whose shortest decimal is also at most `x`: `x` itself or
/// the float below it. A proved lower bound stored as this prints (and reads back) as a decimal
/// that is itself a lower bound.
pub fn decimal_below(x: f64) -> f64 {
    if !x.is_finite() || shortest_vs_exact(x) != std::cmp::Ordering::Greater {
        x
    } else {
        // The next float's shortest decimal lies within its rounding interval, which ends
        // at the midpoint below `x`.
        x.next_down()
    }
}

/// The smallest `f64` at least `x` whose shortest decimal is also at least `x` (for a proved
/// upper bound; see [`decimal_below`]).
pub fn decimal_above(x: f64) -> f64 {
    if !x.is_finite() || shortest_vs_exact(x) != std::cmp::Ordering::Less {
        x
    } else {
        x.next_up()
    }
}

/// `x` (finite, `≥ 0`) in scientific notation with `digits` significant digits, rounded
/// down (`up = false`) or up in decimal: `4.000e-97`. The printed number is on the given
/// side of `x`'s exact value.
pub fn scientific(x: f64, digits: usize, up: bool) -> String {
    let digits = digits.max(1);
    if x == 0.0 || !x.is_finite() {
        return format!("{x:.*e}", digits - 1);
    }
    let (exact, mut e) = exact_digits(x);
    let mut kept: Vec<u8> = exact[..digits].to_vec();
    if up && exact[digits..].iter().any(|&d| d != 0) {
        let mut i = digits;
        loop {
            if i == 0 {
                kept.insert(0, 1);
                kept.pop();
                e += 1;
                break;
            }
            i -= 1;
            if kept[i] == 9 {
                kept[i] = 0;
            } else {
                kept[i] += 1;
                break;
            }
        }
    }
    let text: String = kept.iter().map(|d| char::from(b'0' + d)).collect();
    let (head, tail) = text.split_at(1);
    let sign = if x < 0.0 { "-" } else { "" };
    if tail.is_empty() {
        format!("{sign}{head}e{e}")
    } else {
        format!("{sign}{head}.{tail}e{e}")
    }
}

/// `x` (finite, `≥ 0`) with `decimals` digits after the point, rounded down in decimal.
pub fn fixed_down(x: f64, decimals: usize) -> String {
    let s = format!("{:.1100}", x);
    match s.find('.') {
        Some(i) if decimals > 0 => s[..(i + 1 + decimals).min(s.len())].to_string(),
        Some(i) => s[..i].to_string(),
        None => s,
    }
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

    #[test]
    fn stored_decimals_are_on_the_proved_side() {
        // 1 − 2⁻⁵³ prints as 0.9999999999999999, above it: the float below is stored.
        let x = 1.0f64.next_down();
        assert_eq!(format!("{x}"), "0.9999999999999999");
        let lo = decimal_below(x);
        assert_eq!(lo, x.next_down());
        assert_eq!(format!("{lo}"), "0.9999999999999998");
        // 0.1 prints below the double: fine as a lower bound, not as an upper bound.
        assert_eq!(decimal_below(0.1), 0.1);
        assert_eq!(decimal_above(0.1), 0.1f64.next_up());
        for x in [0.0, 1.0, 0.5, 0.75, 1e-300] {
            assert_eq!(decimal_below(x), x, "{x}");
        }
        let mut x = 1e-3f64;
        for _ in 0..2000 {
            x = (x * 1.618_033_988_749_895).fract() + 1e-6;
            let (lo, hi) = (decimal_below(x), decimal_above(x));
            assert!(lo == x || lo == x.next_down(), "{x}");
            assert!(hi == x || hi == x.next_up(), "{x}");
            // Kept: its own decimal is on the proved side. Moved: the decimal of the float
            // next to `x` reads back to it, so it lies in that float's rounding interval,
            // which ends at the midpoint before `x`: on the proved side of `x` too.
            if lo == x {
                assert_ne!(shortest_vs_exact(lo), std::cmp::Ordering::Greater, "{x}");
            } else {
                assert_eq!(format!("{lo}").parse::<f64>(), Ok(lo), "{x}");
            }
            if hi == x {
                assert_ne!(shortest_vs_exact(hi), std::cmp::Ordering::Less, "{x}");
            } else {
                assert_eq!(format!("{hi}").parse::<f64>(), Ok(hi), "{x}");
            }
        }
    }

    #[test]
    fn printed_numbers_round_to_the_proved_side() {
        // The double nearest 4e-97 is above it.
        assert_eq!(scientific(4e-97, 4, false), "4.000e-97");
        assert_eq!(scientific(4e-97, 4, true), "4.001e-97");
        assert_eq!(scientific(0.1, 3, true), "1.01e-1");
        assert_eq!(scientific(0.1, 3, false), "1.00e-1");
        assert_eq!(scientific(0.25, 3, true), "2.50e-1");
        assert_eq!(scientific(9.9999999, 2, true), "1.0e1");
        assert_eq!(scientific(1.0, 1, true), "1e0");
        assert_eq!(scientific(0.0, 4, true), "0.000e0");
        assert_eq!(fixed_down(1.0f64.next_down(), 6), "0.999999");
        assert_eq!(fixed_down(0.123_457f64.next_down(), 6), "0.123456");
        assert_eq!(fixed_down(0.5, 6), "0.500000");
    }
}
