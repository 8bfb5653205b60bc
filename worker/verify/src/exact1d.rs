//! Exact univariate proofs: `p(x) ≥ margin` on `[lo, hi]` decided in exact dyadic arithmetic
//! by the Bernstein sign test (the subdivision form of Descartes' rule of signs, as in
//! Vincent–Collins–Akritas root isolation).
//!
//! Every `f64` is a dyadic rational `m · 2^e`, and so is every quantity here: the
//! coefficients of `q = p − margin`, the interval ends, their differences, the Taylor shift
//! `q(lo + w t)` and its scaling. The Bernstein coefficients of a degree-`d` polynomial on
//! `[0, 1]` are `b_i = Σ_{j ≤ i} C(i, j)/C(d, j) · a_j`; multiplied by the positive `d!` they
//! become `Σ_j C(i, j) · j! (d − j)! · a_j`, integer combinations of dyadics, exact. Since `q`
//! on `[lo, hi]` is a convex combination of its Bernstein coefficients,
//!
//! - all `b_i ≥ 0` proves `q ≥ 0` (i.e. `p ≥ margin`) on the whole interval, exactly;
//! - `b_0 = q(lo)` and `b_d = q(hi)`: a negative end coefficient is an exact counterexample;
//! - otherwise the interval is split at its floating-point midpoint (so every end, and every
//!   counterexample, is an `f64`) and both halves are decided in turn.
//!
//! No rounding enters a proof: the verdict is the truth for the polynomial with the given `f64`
//! coefficients (each taken as the exact rational it is) and the given margin.

use num_bigint::{BigInt, Sign};
use std::time::{Duration, Instant};

/// An exact dyadic rational `mant · 2^exp`.
#[derive(Clone, Debug, PartialEq)]
struct Dyadic {
    mant: BigInt,
    exp: i64,
}

impl Dyadic {
    fn zero() -> Dyadic {
        Dyadic {
            mant: BigInt::from(0),
            exp: 0,
        }
    }

    /// The exact value of a finite `f64`.
    fn from_f64(v: f64) -> Dyadic {
        if v == 0.0 || !v.is_finite() {
            return Dyadic::zero();
        }
        let bits = v.to_bits();
        let sign = if bits >> 63 == 1 { -1i64 } else { 1 };
        let raw_exp = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, e) = if raw_exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), raw_exp - 1075)
        };
        Dyadic {
            mant: BigInt::from(sign) * BigInt::from(m),
            exp: e,
        }
    }

    fn sign(&self) -> Sign {
        self.mant.sign()
    }

    fn add(&self, o: &Dyadic) -> Dyadic {
        if o.mant.sign() == Sign::NoSign {
            return self.clone();
        }
        if self.mant.sign() == Sign::NoSign {
            return o.clone();
        }
        let e = self.exp.min(o.exp);
        let a = &self.mant << ((self.exp - e) as usize);
        let b = &o.mant << ((o.exp - e) as usize);
        Dyadic {
            mant: a + b,
            exp: e,
        }
    }

    fn neg(&self) -> Dyadic {
        Dyadic {
            mant: -&self.mant,
            exp: self.exp,
        }
    }

    fn mul(&self, o: &Dyadic) -> Dyadic {
        Dyadic {
            mant: &self.mant * &o.mant,
            exp: self.exp + o.exp,
        }
    }

    fn mul_int(&self, k: &BigInt) -> Dyadic {
        Dyadic {
            mant: &self.mant * k,
            exp: self.exp,
        }
    }

    /// An approximation within a relative `2^-60` or so (`±∞`/0 outside `f64`'s range).
    fn approx(&self) -> f64 {
        let bits = self.mant.bits();
        if bits == 0 {
            return 0.0;
        }
        let drop = bits.saturating_sub(62);
        let top: BigInt = &self.mant >> (drop as usize);
        let (sign, digits) = top.to_u64_digits();
        let m = digits.first().copied().unwrap_or(0) as f64;
        let m = if sign == Sign::Minus { -m } else { m };
        let e = self.exp + drop as i64;
        let e = e.clamp(-2200, 2200) as i32;
        m * 2f64.powi(e / 2) * 2f64.powi(e - e / 2)
    }

    /// A float `≤` the exact value (`−∞` when no safe one is at hand).
    fn lower_f64(&self) -> f64 {
        let a = self.approx();
        if !a.is_finite() || (a != 0.0 && a.abs() < 1e-290) {
            return if self.sign() == Sign::Minus {
                f64::NEG_INFINITY
            } else {
                0.0
            };
        }
        if a == 0.0 {
            return if self.sign() == Sign::Minus {
                f64::NEG_INFINITY
            } else {
                0.0
            };
        }
        a.next_down().next_down().next_down()
    }
}

/// The outcome of [`prove_interval`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Exact1d {
    /// `p ≥ margin` on the whole interval, exactly; `lower` is a float lower bound of `p` there
    /// (at least `margin`).
    Proved {
        /// Sub-intervals decided.
        boxes: usize,
        /// A lower bound of `p` on the interval.
        lower: f64,
    },
    /// `p(x) < margin` exactly at the float `x`; `value` is a float at most `p(x)`'s exact value
    /// and below the margin.
    Refuted {
        /// The point.
        x: f64,
        /// A float `≤ p(x)` and `< margin`.
        value: f64,
    },
    /// The budget ran out, or an interval became too narrow to split.
    Undecided {
        /// Sub-intervals decided.
        boxes: usize,
        /// The sub-interval left open.
        lo: f64,
        /// Its upper end.
        hi: f64,
    },
}

/// Budget of one exact proof.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Exact1dBudget {
    /// Most sub-intervals to decide.
    pub max_boxes: usize,
    /// Wall-clock limit.
    pub time_limit: Option<Duration>,
}

/// Decides `Σ_j coeffs[j] x^j ≥ margin` for every real `x ∈ [lo, hi]` (finite `f64`s,
/// `lo ≤ hi`; see the module documentation).
pub(crate) fn prove_interval(
    coeffs: &[f64],
    lo: f64,
    hi: f64,
    margin: f64,
    budget: Exact1dBudget,
) -> Exact1d {
    let start = Instant::now();
    let mut q: Vec<Dyadic> = coeffs.iter().map(|&c| Dyadic::from_f64(c)).collect();
    if q.is_empty() {
        q.push(Dyadic::zero());
    }
    q[0] = q[0].add(&Dyadic::from_f64(margin).neg());
    while q.len() > 1 && q.last().is_some_and(|c| c.sign() == Sign::NoSign) {
        q.pop();
    }
    let d = q.len() - 1;
    let weights = Weights::new(d);
    let mut stack = vec![(lo, hi)];
    let mut boxes = 0usize;
    let mut min_b: Option<Dyadic> = None;
    while let Some((a, b)) = stack.pop() {
        let over_time = budget.time_limit.is_some_and(|t| start.elapsed() >= t);
        if boxes >= budget.max_boxes.max(1) || over_time {
            return Exact1d::Undecided {
                boxes,
                lo: a,
                hi: b,
            };
        }
        boxes += 1;
        let bern = weights.bernstein(&shifted(&q, a, b));
        if bern.iter().all(|c| c.sign() != Sign::Minus) {
            let m = bern.iter().min_by(|x, y| cmp(x, y)).cloned();
            if let Some(m) = m {
                if min_b.as_ref().is_none_or(|o| cmp(&m, o).is_lt()) {
                    min_b = Some(m);
                }
            }
            continue;
        }
        for (end, x) in [(0, a), (d, b)] {
            if bern[end].sign() == Sign::Minus {
                // q(x) = b_end / d! < 0 exactly.
                let value = exact_value_lower(&bern[end], &weights.factorial, margin);
                return Exact1d::Refuted { x, value };
            }
        }
        let m = crate::domain::midpoint(a, b);
        if !(a < m && m < b) {
            return Exact1d::Undecided {
                boxes,
                lo: a,
                hi: b,
            };
        }
        stack.push((m, b));
        stack.push((a, m));
    }
    let lower = min_b.map_or(margin, |m| {
        let v = m.lower_f64() / weights.factorial_f64;
        let v = if v.is_finite() { v.next_down() } else { 0.0 };
        (margin + v.max(0.0)).next_down().max(margin)
    });
    Exact1d::Proved { boxes, lower }
}

/// A float at most `margin + b / d!` and below `margin` (`b < 0`).
fn exact_value_lower(b: &Dyadic, factorial: &BigInt, margin: f64) -> f64 {
    let fac = Dyadic {
        mant: factorial.clone(),
        exp: 0,
    }
    .approx();
    let v = b.lower_f64() / fac;
    let v = if v.is_finite() {
        v.next_down()
    } else {
        f64::NEG_INFINITY
    };
    (margin + v).next_down().min(margin.next_down())
}

fn cmp(x: &Dyadic, y: &Dyadic) -> std::cmp::Ordering {
    let diff = x.add(&y.neg());
    match diff.sign() {
        Sign::Minus => std::cmp::Ordering::Less,
        Sign::NoSign => std::cmp::Ordering::Equal,
        Sign::Plus => std::cmp::Ordering::Greater,
    }
}

/// The power-basis coefficients of `t ↦ q(a + (b − a) t)`, exactly.
fn shifted(q: &[Dyadic], a: f64, b: f64) -> Vec<Dyadic> {
    let a = Dyadic::from_f64(a);
    let w = Dyadic::from_f64(b).add(&a.neg());
    let mut c = q.to_vec();
    let n = c.len();
    // Taylor shift: q(x + a).
    for i in 0..n {
        for j in (i..n - 1).rev() {
            let t = c[j + 1].mul(&a);
            c[j] = c[j].add(&t);
        }
    }
    let mut wp = Dyadic {
        mant: BigInt::from(1),
        exp: 0,
    };
    for cj in c.iter_mut() {
        *cj = cj.mul(&wp);
        wp = wp.mul(&w);
    }
    c
}

/// The integer weights `C(i, j) · j! (d − j)!` of the scaled Bernstein conversion.
struct Weights {
    /// `w[i][j]` for `j ≤ i`.
    w: Vec<Vec<BigInt>>,
    factorial: BigInt,
    factorial_f64: f64,
}

impl Weights {
    fn new(d: usize) -> Weights {
        let fact: Vec<BigInt> = (0..=d).fold(vec![BigInt::from(1)], |mut f, k| {
            if k > 0 {
                let next = &f[k - 1] * BigInt::from(k);
                f.push(next);
            }
            f
        });
        let mut binom = vec![vec![BigInt::from(1)]];
        for i in 1..=d {
            let prev = &binom[i - 1];
            let mut row = vec![BigInt::from(1)];
            for j in 1..i {
                row.push(&prev[j - 1] + &prev[j]);
            }
            row.push(BigInt::from(1));
            binom.push(row);
        }
        let w = (0..=d)
            .map(|i| {
                (0..=i)
                    .map(|j| &binom[i][j] * &fact[j] * &fact[d - j])
                    .collect()
            })
            .collect();
        let factorial = fact[d].clone();
        let factorial_f64 = Dyadic {
            mant: factorial.clone(),
            exp: 0,
        }
        .approx()
            * (1.0 + 1e-15);
        Weights {
            w,
            factorial,
            factorial_f64,
        }
    }

    /// `d! · b_i` for the power-basis coefficients `a` on `[0, 1]`.
    fn bernstein(&self, a: &[Dyadic]) -> Vec<Dyadic> {
        self.w
            .iter()
            .map(|row| {
                row.iter()
                    .zip(a)
                    .fold(Dyadic::zero(), |s, (k, aj)| s.add(&aj.mul_int(k)))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn budget() -> Exact1dBudget {
        Exact1dBudget {
            max_boxes: 10_000,
            time_limit: None,
        }
    }

    fn eval(c: &[f64], x: f64) -> f64 {
        c.iter().rev().fold(0.0, |s, &k| s * x + k)
    }

    #[test]
    fn dyadics_are_exact() {
        for v in [1.0, -0.1, 3.5e-300, 1e300, 5e-324, -7.25] {
            let d = Dyadic::from_f64(v);
            assert_eq!(d.approx(), v, "{v}");
            assert!(d.lower_f64() <= v);
        }
        let s = Dyadic::from_f64(0.1).add(&Dyadic::from_f64(0.2));
        // 0.1 + 0.2 exactly is not the float 0.30000000000000004 nor 0.3.
        assert!(cmp(&s, &Dyadic::from_f64(0.1 + 0.2)).is_lt());
        assert!(cmp(&s, &Dyadic::from_f64(0.3)).is_gt());
    }

    #[test]
    fn tangent_and_touching_cases_are_exact() {
        // 1 − x² ≥ 0 on [−1, 1]: zero at both ends, proved with margin 0.
        let v = prove_interval(&[1.0, 0.0, -1.0], -1.0, 1.0, 0.0, budget());
        assert!(matches!(v, Exact1d::Proved { .. }), "{v:?}");
        // (x − 0.5)² ≥ 0 touches 0 inside: Bernstein coefficients never all ≥ 0 around a
        // double root that is not a split point... 0.5 is the first split point, so it is.
        let v = prove_interval(&[0.25, -1.0, 1.0], -1.0, 2.0, 0.0, budget());
        assert!(matches!(v, Exact1d::Proved { .. }), "{v:?}");
        // x² ≥ 0.1·0.1 (the float) fails at x = 0.1 exactly (the float product rounds up).
        match prove_interval(&[0.0, 0.0, 1.0], 0.1, 0.1, 0.1 * 0.1, budget()) {
            Exact1d::Refuted { x, value } => assert!(x == 0.1 && value < 0.1 * 0.1),
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn degree_twelve_centred_barrier_is_fast() {
        // A degree-12 polynomial tight to 1e-12 of its minimum on a narrow interval.
        let c: Vec<f64> = (0..=12)
            .map(|k| {
                if k % 2 == 0 {
                    1.0 / (k + 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let t = Instant::now();
        let v = prove_interval(&c, -0.75, 0.75, 1.0 - 1e-12, budget());
        assert!(matches!(v, Exact1d::Proved { .. }), "{v:?}");
        assert!(
            t.elapsed() < Duration::from_millis(200),
            "{:?}",
            t.elapsed()
        );
        let v = prove_interval(&c, -0.75, 0.75, 1.0 + 1e-12, budget());
        assert!(matches!(v, Exact1d::Refuted { .. }), "{v:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Against dense sampling: a proof is never contradicted by a sampled point (beyond
        /// the float evaluation's error), a refutation's point really violates, and a clear
        /// sampled violation is never proved.
        #[test]
        fn agrees_with_dense_sampling(
            c in prop::collection::vec(-2.0f64..2.0, 1..9),
            lo in -2.0f64..0.0,
            w in 0.01f64..3.0,
            offset in -0.05f64..0.05,
        ) {
            let hi = lo + w;
            let grid: Vec<f64> = (0..=400).map(|k| lo + w * k as f64 / 400.0).collect();
            let gmin = grid.iter().map(|&x| eval(&c, x)).fold(f64::INFINITY, f64::min);
            let margin = gmin + offset;
            let scale: f64 = c.iter().map(|k| k.abs()).sum::<f64>() * 8.0;
            match prove_interval(&c, lo, hi, margin, budget()) {
                Exact1d::Proved { lower, .. } => {
                    prop_assert!(lower >= margin);
                    prop_assert!(gmin >= lower - 1e-13 * scale);
                }
                Exact1d::Refuted { x, value } => {
                    prop_assert!(lo <= x && x <= hi && value < margin);
                    prop_assert!(eval(&c, x) < margin + 1e-13 * scale);
                }
                Exact1d::Undecided { .. } => prop_assert!(offset.abs() < 1e-6),
            }
        }
    }
}
