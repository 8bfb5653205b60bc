//! Points of an interval that never overflow and never panic: the bounds may come from a
//! report (untrusted, e.g. a tube box near `±f64::MAX`) where `hi − lo` is infinite, or may be
//! inverted or not finite. `rand`'s `gen_range` panics on such ranges.

use rand::Rng;

/// A uniform draw from `[lo, hi]` as the convex combination `lo·(1 − u) + hi·u` (finite for
/// finite bounds, clamped to them); `lo` when the interval is a point, inverted or not finite
/// at one end (then the finite end, or 0).
pub fn uniform_in<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return [lo, hi].into_iter().find(|v| v.is_finite()).unwrap_or(0.0);
    }
    let u: f64 = rng.gen();
    (lo * (1.0 - u) + hi * u).clamp(lo, hi)
}

/// `(lo + hi) / 2` without overflow.
pub fn midpoint(lo: f64, hi: f64) -> f64 {
    0.5 * lo + 0.5 * hi
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn extreme_and_degenerate_intervals_give_finite_points_inside() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for (lo, hi) in [
            (-1.7e308, 1.7e308),
            (-f64::MAX, f64::MAX),
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NEG_INFINITY, 3.0),
            (f64::NAN, f64::NAN),
        ] {
            for _ in 0..100 {
                let v = uniform_in(&mut rng, lo, hi);
                assert!(v.is_finite(), "{lo} {hi}: {v}");
                if lo.is_finite() && hi.is_finite() && lo <= hi {
                    assert!(lo <= v && v <= hi, "{lo} {hi}: {v}");
                }
            }
        }
        assert_eq!(midpoint(-f64::MAX, f64::MAX), 0.0);
        assert_eq!(midpoint(f64::MAX, f64::MAX), f64::MAX);
    }
}
