//! The exact (Clopper–Pearson) confidence interval for a binomial proportion: the bounds
//! are quantiles of Beta distributions, found by bisection on the regularised incomplete
//! beta function `I_x(a, b)` (continued fraction, Numerical Recipes §6.4).

/// The two-sided `1 − alpha` Clopper–Pearson interval for `k` successes in `n` trials:
/// `[B⁻¹(alpha/2; k, n−k+1), B⁻¹(1−alpha/2; k+1, n−k)]`, with 0 (1) at `k = 0` (`k = n`).
/// `n = 0` gives `[0, 1]`.
pub fn clopper_pearson(k: u64, n: u64, alpha: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let k = k.min(n);
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        beta_quantile(alpha / 2.0, kf, nf - kf + 1.0)
    };
    let hi = if k == n {
        1.0
    } else {
        beta_quantile(1.0 - alpha / 2.0, kf + 1.0, nf - kf)
    };
    (lo, hi)
}

/// The `p`-quantile of Beta(a, b): the `x` with `I_x(a, b) = p`, by bisection to f64
/// resolution (`I_x` is increasing in `x`).
pub fn beta_quantile(p: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if regularized_incomplete_beta(mid, a, b) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, n = 9; relative error below 1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1−x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function `I_x(a, b)`, `a, b > 0`, `x ∈ [0, 1]`.
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    // The continued fraction converges fast for x < (a+1)/(a+b+2); use the symmetry
    // I_x(a, b) = 1 − I_{1−x}(b, a) otherwise.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(x, a, b) / a
    } else {
        1.0 - front * beta_cf(1.0 - x, b, a) / b
    }
}

/// Lentz's evaluation of the continued fraction of `I_x(a, b)`.
fn beta_cf(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..10_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < TINY {
            d = TINY;
        }
        c = 1.0 + aa / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_of_integers_and_half() {
        let mut f = 1.0f64;
        for n in 1..20u32 {
            // Γ(n) = (n−1)!
            assert!((ln_gamma(n as f64) - f.ln()).abs() < 1e-12, "n = {n}");
            f *= n as f64;
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
    }

    #[test]
    fn incomplete_beta_closed_forms() {
        for &x in &[0.01f64, 0.2, 0.5, 0.77, 0.999] {
            // I_x(1, b) = 1 − (1−x)^b, I_x(a, 1) = x^a.
            for &p in &[1.0, 2.5, 10.0, 300.0] {
                let want = 1.0 - (1.0 - x).powf(p);
                assert!((regularized_incomplete_beta(x, 1.0, p) - want).abs() < 1e-13);
                let want = x.powf(p);
                assert!((regularized_incomplete_beta(x, p, 1.0) - want).abs() < 1e-13);
            }
        }
        for &a in &[0.5, 3.0, 40.0, 5000.0] {
            let v = regularized_incomplete_beta(0.5, a, a);
            // ln Γ of large arguments cancels: ~1e-16·a relative.
            assert!((v - 0.5).abs() < 1e-13 * a.max(1.0), "a = {a}: {v}");
        }
        // I_x(2, 2) = 3x² − 2x³.
        let x = 0.3;
        assert!(
            (regularized_incomplete_beta(x, 2.0, 2.0) - (3.0 * x * x - 2.0 * x * x * x)).abs()
                < 1e-14
        );
    }

    #[test]
    fn known_intervals() {
        // R: binom.test(5, 10)$conf.int = 0.1870860 0.8129140.
        let (lo, hi) = clopper_pearson(5, 10, 0.05);
        assert!((lo - 0.187_086_0).abs() < 5e-7, "{lo}");
        assert!((hi - 0.812_914_0).abs() < 5e-7, "{hi}");
        // k = 0 and k = n: closed forms 1 − (α/2)^{1/n} and (α/2)^{1/n}.
        let (lo, hi) = clopper_pearson(0, 10, 0.05);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(0.1))).abs() < 1e-12);
        let (lo, hi) = clopper_pearson(10_000, 10_000, 0.05);
        assert_eq!(hi, 1.0);
        assert!((lo - 0.025f64.powf(1e-4)).abs() < 1e-12, "{lo}");
        // k = 1: the upper end solves (1−p)^n = α/2 … for the lower end of k = n−1 by symmetry.
        let (lo1, hi1) = clopper_pearson(3, 17, 0.05);
        let (lo2, hi2) = clopper_pearson(14, 17, 0.05);
        assert!((lo1 - (1.0 - hi2)).abs() < 1e-12 && (hi1 - (1.0 - lo2)).abs() < 1e-12);
        // Coverage by definition: P(X ≥ k | p = lo) = α/2, i.e. I_lo(k, n−k+1) = α/2.
        let (lo, hi) = clopper_pearson(9_950, 10_000, 0.05);
        assert!((regularized_incomplete_beta(lo, 9_950.0, 51.0) - 0.025).abs() < 1e-9);
        assert!((regularized_incomplete_beta(hi, 9_951.0, 50.0) - 0.975).abs() < 1e-9);
        assert!(lo < 0.995 && 0.995 < hi);
        assert_eq!(clopper_pearson(0, 0, 0.05), (0.0, 1.0));
    }
}
