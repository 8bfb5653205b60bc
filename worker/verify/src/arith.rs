//! A branch-light outward-rounded interval product for the hot loops.
//!
//! inari's product classifies both operands by sign (a dozen-way branch) to compute only the
//! two products it needs with directed rounding; over millions of boxes the mispredictions
//! dominate. Here all four endpoint products are taken in round-to-nearest and each is moved
//! outward by one ulp on the side where the exact product lies. For a finite exact product
//! `t`, its rounding `fl(t)` is a neighbour of `t`, so `t ∈ [pred fl(t), succ fl(t)]` (also
//! under overflow, where `pred(+∞) = f64::MAX`, and underflow, where the neighbours of 0 are
//! `∓2⁻¹⁰⁷⁴`); when `|fl(t)|` is large enough for the residual `t − fl(t)` to be a float, the
//! fused `fma(a, b, −fl(t))` computes it exactly and its sign says which neighbour is needed,
//! so exact products stay exact (which keeps `1 − x²` at `x = 1` exactly 0). Whenever a
//! product is NaN (`0 · ∞`) or an operand is empty, inari's exact rules take over. The result
//! is as sound as inari's and at most one ulp wider per end.

use inari::Interval;

/// The next float above `x` (`+∞` and NaN stay).
#[inline]
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The next float below `x` (`−∞` and NaN stay).
#[inline]
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// Below this magnitude a product's rounding error might not be representable (the residual
/// of `fma` could underflow), so it is not trusted to be exact.
const EXACT_RESIDUAL_MIN: f64 = 1.0e-280;

/// `[lo, hi] ∋ a·b` for non-NaN `a·b`: the rounded product, moved one ulp outward on the side
/// the exact product lies, decided by the exact residual `a·b − fl(a·b) = fma(a, b, −fl(a·b))`
/// (so exact products such as `1 · 1` stay points).
#[inline]
fn product_bounds(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    if p.is_finite() && p.abs() >= EXACT_RESIDUAL_MIN {
        let e = a.mul_add(b, -p);
        let lo = if e < 0.0 { next_down(p) } else { p };
        let hi = if e > 0.0 { next_up(p) } else { p };
        (lo, hi)
    } else if p == 0.0 && (a == 0.0 || b == 0.0) {
        (0.0, 0.0)
    } else {
        (next_down(p), next_up(p))
    }
}

/// Enclosure of `{s·t : s ∈ x, t ∈ y}`.
#[inline]
pub(crate) fn mul(x: Interval, y: Interval) -> Interval {
    if x.is_empty() || y.is_empty() {
        return x * y;
    }
    let (a, b, c, d) = (x.inf(), x.sup(), y.inf(), y.sup());
    if (a * c).is_nan() || (a * d).is_nan() || (b * c).is_nan() || (b * d).is_nan() {
        return x * y;
    }
    let (l1, h1) = product_bounds(a, c);
    let (l2, h2) = product_bounds(a, d);
    let (l3, h3) = product_bounds(b, c);
    let (l4, h4) = product_bounds(b, d);
    let lo = l1.min(l2).min(l3.min(l4));
    let hi = h1.max(h2).max(h3.max(h4));
    Interval::try_from((lo, hi)).unwrap_or_else(|_| x * y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn iv(a: f64, b: f64) -> Interval {
        Interval::try_from((a, b)).unwrap()
    }

    #[test]
    fn neighbours() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_up(-0.0), f64::from_bits(1));
        assert_eq!(next_down(0.0), -f64::from_bits(1));
        assert_eq!(next_up(f64::MAX), f64::INFINITY);
        assert_eq!(next_down(f64::INFINITY), f64::MAX);
        assert_eq!(next_up(f64::NEG_INFINITY), -f64::MAX);
        assert_eq!(next_down(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    #[test]
    fn contains_inaris_product_and_is_at_most_an_ulp_wider() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for _ in 0..20_000 {
            let mut e = || {
                let v: f64 = rng.gen_range(-10.0..10.0);
                if rng.gen_bool(0.1) {
                    0.0
                } else {
                    v
                }
            };
            let (a, b, c, d) = (e(), e(), e(), e());
            let x = iv(a.min(b), a.max(b));
            let y = iv(c.min(d), c.max(d));
            let fast = mul(x, y);
            let exact = x * y;
            assert!(exact.subset(fast), "{x:?}·{y:?}: {fast:?} ⊉ {exact:?}");
            assert!(fast.inf() >= next_down(exact.inf()) && fast.sup() <= next_up(exact.sup()));
            // With the exact residual the result is in fact inari's (both are tight).
            assert_eq!(fast, exact, "{x:?}·{y:?}");
        }
    }

    #[test]
    fn special_operands() {
        let ent = Interval::ENTIRE;
        assert_eq!(mul(iv(0.0, 0.0), ent), iv(0.0, 0.0));
        assert_eq!(
            mul(iv(0.0, 1.0), iv(1.0, f64::INFINITY)),
            iv(0.0, f64::INFINITY)
        );
        assert!(mul(Interval::EMPTY, iv(1.0, 2.0)).is_empty());
        let big = mul(iv(f64::MAX, f64::MAX), iv(2.0, 2.0));
        assert_eq!((big.inf(), big.sup()), (f64::MAX, f64::INFINITY));
        let tiny = mul(iv(1e-300, 1e-300), iv(1e-300, 1e-300));
        assert!(tiny.contains(0.0) && tiny.inf() < 0.0 && tiny.sup() > 0.0);
        assert_eq!(mul(iv(1.0, 1.0), iv(-1.0, 1.0)), iv(-1.0, 1.0));
        assert_eq!(mul(iv(0.1, 0.1), iv(0.1, 0.1)), iv(0.1, 0.1) * iv(0.1, 0.1));
        // Products near the underflow threshold are only widened, never claimed exact.
        let t = mul(iv(3e-160, 3e-160), iv(3e-160, 3e-160));
        assert!(t.inf() < t.sup() && t.contains(9e-320));
    }
}
