//! Rigorous interval enclosures of `x^n`, `exp`, `sin`, `cos`, `tanh`, `sqrt`, `abs` and
//! `sat(x, lo, hi)`.
//!
//! This workspace builds inari without its `gmp` feature (which needs `m4` and minutes of C
//! build), so inari offers only the basic operations (`+ − × ÷`, `sqr`, …), each correctly
//! rounded outward. Everything here is built from those: argument reduction by `ln 2` or `π/2`
//! (split in three pieces, see [`Split`]), a Taylor polynomial evaluated in interval arithmetic, and a
//! rigorous bound on the Taylor remainder. The results therefore contain the exact real values;
//! they are a few ulps wider than a correctly rounded enclosure would be (`sin` and `cos` give
//! up beyond `|x| = 1e9` and return `[-1, 1]`).
//!
//! Point evaluation ([`pow_f64`], and `f64::{exp, sin, cos}` of the platform's libm, whose error is
//! below one ulp) stays inside these enclosures: [`pow_f64`] performs the same sequence of
//! rounded-to-nearest products as [`pow`] does with outward rounding, and a result within one ulp
//! of the exact value is one of the two floats around it, which an enclosure with float bounds
//! of the exact value contains.

use inari::Interval;

const ONE: Interval = inari::const_interval!(1.0, 1.0);
const TWO: Interval = inari::const_interval!(2.0, 2.0);
const UNIT: Interval = inari::const_interval!(-1.0, 1.0);

/// `[v, v]`, or the whole line when `v` is not finite (sound, never reached with finite input).
pub(crate) fn point(v: f64) -> Interval {
    Interval::try_from((v, v)).unwrap_or(Interval::ENTIRE)
}

/// `[lo, hi]`, or the whole line when the bounds do not make an interval.
fn hull(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// A constant `c = c1 + c2 + c3 + t` with `c1`, `c2` of 33 significant bits (so `k·c1` and
/// `k·c2` are exact for `|k| < 2^20`), `c3` a double and `|t| < 1e-36`: argument reduction
/// `x − k·c` then loses nothing to cancellation (Cody and Waite). The pieces were computed from
/// 400-bit values of `π` (Machin's formula) and `ln 2` (its series); they agree with fdlibm's.
struct Split(f64, f64, f64);

const HALF_PI: Split = Split(
    f64::from_bits(0x3ff921fb54400000),
    f64::from_bits(0x3dd0b4611a600000),
    f64::from_bits(0x3ba3198a2e037073),
);
const LN_2: Split = Split(
    f64::from_bits(0x3fe62e42fef00000),
    f64::from_bits(0x3dd473de6af00000),
    f64::from_bits(0x3ba3c7673007e5ed),
);
const SPLIT_TAIL: Interval = inari::const_interval!(-1e-36, 1e-36);

/// Enclosure of `a − k·c` for finite `a` and an integer-valued `k`.
fn reduce(a: f64, k: f64, c: &Split) -> Interval {
    let k = point(k);
    point(a) - k * point(c.0) - k * point(c.1) - k * point(c.2) - k * SPLIT_TAIL
}

/// `2^e` exactly, for `-1022 ≤ e ≤ 1023`.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// `x^n` by square-and-multiply in rounded-to-nearest float arithmetic (`x^0 = 1`). The
/// same sequence of operations as [`pow`], so its value lies inside [`pow`]'s enclosure.
pub(crate) fn pow_f64(x: f64, n: u32) -> f64 {
    let (mut acc, mut base, mut n) = (1.0, x, n);
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        n >>= 1;
        if n > 0 {
            base *= base;
        }
    }
    acc
}

/// Enclosure of `a^n` for a finite `a`, by the square-and-multiply of [`pow_f64`].
fn pow_point(a: f64, n: u32) -> Interval {
    let (mut acc, mut base, mut n) = (ONE, point(a), n);
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        n >>= 1;
        if n > 0 {
            base = base * base;
        }
    }
    acc
}

/// Tight enclosure of `{x^n : x ∈ x}`: for even `n` it is `[mig^n, mag^n]` (so `[-1, 1]^2` is
/// `[0, 1]`), for odd `n` the image of the endpoints. `x^0 = [1, 1]`.
pub(crate) fn pow(x: Interval, n: u32) -> Interval {
    if x.is_empty() {
        return x;
    }
    if n == 0 {
        return ONE;
    }
    let lower = |a: f64| {
        if a.is_finite() {
            pow_point(a, n).inf()
        } else if a > 0.0 || n & 1 == 0 {
            f64::MAX // a^n = +∞ is not a real number; every real value of the set is larger
        } else {
            f64::NEG_INFINITY
        }
    };
    let upper = |a: f64| {
        if a.is_finite() {
            pow_point(a, n).sup()
        } else if a > 0.0 || n & 1 == 0 {
            f64::INFINITY
        } else {
            f64::MIN
        }
    };
    if n & 1 == 1 {
        hull(lower(x.inf()), upper(x.sup()))
    } else {
        hull(lower(x.mig()).max(0.0), upper(x.mag()))
    }
}

/// An upper bound of `m^n / n!` for `m ≥ 0` (from enclosures of `m^n` and `1/n!`).
fn taylor_term_bound(m: f64, n: u32) -> f64 {
    let inv = inv_factorials();
    match inv.get(n as usize) {
        Some(f) => (pow_point(m, n) * *f).sup(),
        None => {
            let mut t = ONE;
            for j in 1..=n {
                t = t * point(m) / point(j as f64);
            }
            t.sup()
        }
    }
}

/// Enclosures of `1/k!` for `k < 32`, computed once by outward-rounded division.
fn inv_factorials() -> &'static [Interval; 32] {
    static INV: std::sync::OnceLock<[Interval; 32]> = std::sync::OnceLock::new();
    INV.get_or_init(|| {
        let mut out = [ONE; 32];
        for k in 1..32 {
            out[k] = out[k - 1] / point(k as f64);
        }
        out
    })
}

fn exp_point(a: f64) -> Interval {
    if a >= 710.0 {
        return hull(f64::MAX, f64::INFINITY);
    }
    if a <= -746.0 {
        return hull(0.0, f64::from_bits(1));
    }
    // a = k·ln2 + r with |r| ≲ 0.35; e^a = 2^k · e^r.
    let k = (a / std::f64::consts::LN_2).round();
    let r = reduce(a, k, &LN_2);
    let m = r.mag();
    if m.is_nan() || m > 0.5 {
        return hull(0.0, f64::INFINITY);
    }
    const N: u32 = 20;
    let mut s = ONE;
    for j in (1..=N).rev() {
        s = ONE + r * s / point(j as f64);
    }
    // Lagrange remainder: |R| ≤ e^m · m^{N+1}/(N+1)! ≤ 2 · m^{N+1}/(N+1)!.
    let rem = (TWO * point(taylor_term_bound(m, N + 1))).sup();
    s += hull(-rem, rem);
    let k = k as i32; // |k| ≤ 1077
    let (k1, k2) = (k / 2, k - k / 2);
    s * point(pow2(k1)) * point(pow2(k2))
}

/// `(sin r, cos r)` enclosures for `|r| ≤ 0.8`, by Taylor polynomials with remainder.
fn sin_cos_reduced(r: Interval) -> (Interval, Interval) {
    const N: usize = 12;
    let inv = inv_factorials();
    let m = r.mag();
    let r2 = r.sqr();
    // Horner in r²: sin r = r·Σ_{j≤N} (−1)^j r^{2j}/(2j+1)!, cos r = Σ_{j≤N} (−1)^j r^{2j}/(2j)!,
    // with the enclosures of 1/k! precomputed.
    let sign = |j: usize, x: Interval| if j.is_multiple_of(2) { x } else { -x };
    let mut s = sign(N, inv[2 * N + 1]);
    let mut c = sign(N, inv[2 * N]);
    for j in (0..N).rev() {
        s = s * r2 + sign(j, inv[2 * j + 1]);
        c = c * r2 + sign(j, inv[2 * j]);
    }
    let rs = taylor_term_bound(m, 2 * N as u32 + 3);
    let rc = taylor_term_bound(m, 2 * N as u32 + 2);
    (r * s + hull(-rs, rs), c + hull(-rc, rc))
}

/// Beyond this magnitude the enclosures of `sin` and `cos` give up and return `[-1, 1]`.
const TRIG_LIMIT: f64 = 1e9;

/// Enclosures of `(sin a, cos a)` for a finite `a`.
fn sin_cos_point(a: f64) -> (Interval, Interval) {
    if a.is_nan() || a.abs() > TRIG_LIMIT {
        return (UNIT, UNIT);
    }
    let k = (a / std::f64::consts::FRAC_PI_2).round();
    let r = reduce(a, k, &HALF_PI);
    if r.mag().is_nan() || r.mag() > 0.8 {
        return (UNIT, UNIT);
    }
    let (s, c) = sin_cos_reduced(r);
    let (s, c) = match (k as i64).rem_euclid(4) {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (s.intersection(UNIT), c.intersection(UNIT))
}

/// Enclosure of `e^r − 1` for `|r| ≤ 1`: the Taylor series without its constant term
/// (`r·(1 + r/2·(1 + r/3·(…)))`), so there is no cancellation near 0, plus the Lagrange
/// remainder `e^m·m^{N+1}/(N+1)! ≤ 3·m^{N+1}/(N+1)!`.
fn expm1_small(r: Interval) -> Interval {
    const N: u32 = 24;
    let m = r.mag();
    let mut t = ONE;
    for j in (2..=N).rev() {
        t = ONE + r * t / point(j as f64);
    }
    let rem = (point(3.0) * point(taylor_term_bound(m, N + 1))).sup();
    r * t + hull(-rem, rem)
}

/// Enclosure of `tanh a` for a finite `a`. For `|a| < 0.5`, `E/(E + 2)` with `E` the enclosure
/// of `e^{2a} − 1` (no cancellation near 0); beyond, `1 − 2/(e^{2a} + 1)` from the enclosure of
/// `e^{2a}` (monotone in it, so the interval form is tight up to outward rounding); beyond
/// `|a| = 20`, `|tanh a| ∈ [1 − 2e^{−40}, 1]`, and `2e^{−40} ≈ 8.5e-18` is below one ulp of 1.
fn tanh_point(a: f64) -> Interval {
    if a.is_nan() {
        return UNIT;
    }
    if a.abs() > 20.0 {
        let one_minus = 1.0 - f64::EPSILON;
        return if a > 0.0 {
            hull(one_minus, 1.0)
        } else {
            hull(-1.0, -one_minus)
        };
    }
    let t = if a.abs() < 0.5 {
        let e = expm1_small(point(2.0 * a)); // 2a is exact
        e / (e + TWO)
    } else {
        ONE - TWO / (exp_point(2.0 * a) + ONE)
    };
    t.intersection(UNIT)
}

/// Enclosure of `tanh x` over `x` (increasing: the images of the endpoints).
pub(crate) fn tanh(x: Interval) -> Interval {
    if x.is_empty() {
        return x;
    }
    let lo = if x.inf().is_finite() {
        tanh_point(x.inf()).inf()
    } else {
        -1.0
    };
    let hi = if x.sup().is_finite() {
        tanh_point(x.sup()).sup()
    } else {
        1.0
    };
    hull(lo, hi)
}

/// Enclosure of `√x` over `x`. Where `x` reaches below 0 the function is undefined for part
/// of the box, and the enclosure is the whole line (nothing can be proved there); otherwise
/// inari's correctly rounded square root.
pub(crate) fn sqrt(x: Interval) -> Interval {
    if x.is_empty() {
        return x;
    }
    if x.inf() < 0.0 {
        return Interval::ENTIRE;
    }
    x.sqrt()
}

/// Enclosure of `|x|` (exact: no rounding is involved).
pub(crate) fn abs(x: Interval) -> Interval {
    x.abs()
}

/// Enclosure of `sat(x, lo, hi) = min(max(x, lo), hi)` (exact: only comparisons).
pub(crate) fn sat(x: Interval, lo: Interval, hi: Interval) -> Interval {
    if x.is_empty() || lo.is_empty() || hi.is_empty() {
        return Interval::EMPTY;
    }
    x.max(lo).min(hi)
}

/// Enclosure of `e^x` over `x` (monotone: the images of the endpoints).
pub(crate) fn exp(x: Interval) -> Interval {
    if x.is_empty() {
        return x;
    }
    let lo = if x.inf().is_finite() {
        exp_point(x.inf()).inf()
    } else {
        0.0
    };
    let hi = if x.sup().is_finite() {
        exp_point(x.sup()).sup()
    } else {
        f64::INFINITY
    };
    hull(lo.max(0.0), hi)
}

/// Whether `(x − offset)/2π` may contain an integer, i.e. `x` may contain `offset + 2πk`.
fn may_contain_critical(x: Interval, offset: Interval) -> bool {
    let t = (x - offset) / (TWO * Interval::PI);
    t.inf().ceil() <= t.sup().floor()
}

/// Enclosure of a 2π-periodic function with values in `[-1, 1]` whose maxima are at
/// `max_at + 2πk` and minima at `max_at + π + 2πk` and which is monotone in between: the hull
/// of the endpoint values, widened to ±1 where an extremum may lie inside.
fn periodic(x: Interval, max_at: Interval, at: impl Fn(f64) -> Interval) -> Interval {
    if x.is_empty() {
        return x;
    }
    let (a, b) = (x.inf(), x.sup());
    if a.abs().max(b.abs()) > TRIG_LIMIT || b - a >= 6.0 {
        return UNIT;
    }
    let (ea, eb) = (at(a), at(b));
    let mut lo = ea.inf().min(eb.inf());
    let mut hi = ea.sup().max(eb.sup());
    if may_contain_critical(x, max_at) {
        hi = 1.0;
    }
    if may_contain_critical(x, max_at + Interval::PI) {
        lo = -1.0;
    }
    hull(lo, hi).intersection(UNIT)
}

/// Enclosure of `sin x` over `x`.
pub(crate) fn sin(x: Interval) -> Interval {
    periodic(x, Interval::FRAC_PI_2, |a| sin_cos_point(a).0)
}

/// Enclosure of `cos x` over `x`.
pub(crate) fn cos(x: Interval) -> Interval {
    periodic(x, point(0.0), |a| sin_cos_point(a).1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn iv(a: f64, b: f64) -> Interval {
        hull(a, b)
    }

    #[test]
    fn even_powers_are_tight() {
        assert_eq!(pow(iv(-1.0, 1.0), 2), iv(0.0, 1.0));
        assert_eq!(pow(iv(-2.0, 1.0), 3), iv(-8.0, 1.0));
        assert_eq!(pow(iv(-3.0, -2.0), 2), iv(4.0, 9.0));
        assert_eq!(pow(iv(-1.0, 1.0), 0), iv(1.0, 1.0));
        assert_eq!(pow(Interval::ENTIRE, 2), iv(0.0, f64::INFINITY));
        assert_eq!(pow(Interval::ENTIRE, 3), Interval::ENTIRE);
        assert!(pow(iv(1e200, 1e201), 2).sup().is_infinite());
    }

    #[test]
    fn point_functions_are_enclosed_and_tight() {
        let mut x: f64 = -40.0;
        while x <= 40.0 {
            for (f, e) in [
                (x.exp(), exp(point(x))),
                (x.sin(), sin(point(x))),
                (x.cos(), cos(point(x))),
            ] {
                assert!(e.contains(f), "{x}: {f} not in {e:?}");
                assert!(
                    e.wid() <= 16.0 * f64::EPSILON * f.abs().max(1e-300) + 1e-300,
                    "{x}: {e:?}"
                );
            }
            for n in [0, 1, 2, 3, 7, 20] {
                assert!(pow(point(x), n).contains(pow_f64(x, n)));
            }
            x += 0.0137;
        }
        assert!(exp(point(-800.0)).contains(0.0));
        assert_eq!(exp(point(800.0)).sup(), f64::INFINITY);
        assert_eq!(sin(point(1e12)), UNIT);
        let mut x: f64 = -25.0;
        while x <= 25.0 {
            for a in [x, x * 1e-6, x * 1e-9] {
                let e = tanh(point(a));
                assert!(e.contains(a.tanh()), "{a}: {} not in {e:?}", a.tanh());
                assert!(
                    e.wid() <= 16.0 * f64::EPSILON * a.tanh().abs() + 1e-300,
                    "{a}: {e:?}"
                );
            }
            if x >= 0.0 {
                assert!(sqrt(point(x)).contains(x.sqrt()));
            }
            x += 0.0137;
        }
        assert_eq!(tanh(Interval::ENTIRE), UNIT);
        assert_eq!(sqrt(iv(-1e-300, 4.0)), Interval::ENTIRE);
        assert_eq!(sqrt(iv(4.0, 9.0)), iv(2.0, 3.0));
        assert_eq!(abs(iv(-2.0, 1.0)), iv(0.0, 2.0));
        assert_eq!(sat(iv(-3.0, 0.5), point(-1.0), point(1.0)), iv(-1.0, 0.5));
        assert_eq!(sat(iv(2.0, 3.0), point(-1.0), point(1.0)), iv(1.0, 1.0));
    }

    #[test]
    fn ranges_over_intervals() {
        let pi = std::f64::consts::PI;
        let s = sin(iv(0.0, pi));
        assert!(s.contains(0.0) && s.contains(1.0) && s.inf() > -1e-15);
        let c = cos(iv(0.1, 3.0));
        assert!(
            c.sup() < 1.0 && c.inf() > -1.0 && c.contains(0.1f64.cos()) && c.contains(3.0f64.cos())
        );
        assert_eq!(cos(iv(-0.5, 7.0)), UNIT);
        let e = exp(iv(0.0, 1.0));
        assert!(e.contains(1.0) && e.contains(std::f64::consts::E) && e.wid() < 1.72);
        assert_eq!(exp(iv(f64::NEG_INFINITY, 0.0)).inf(), 0.0);
    }
}
