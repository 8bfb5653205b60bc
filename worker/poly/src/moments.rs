//! Exact expectation over independent noise variables, from their raw moments.

use crate::{Coefficient, Monomial, Polynomial, Var};
use serde::{Deserialize, Serialize};

/// Distribution of one scalar noise variable, described by what its raw moments `E[s^k]` are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Distribution {
    /// Standard normal `N(0, 1)`: `E[s^k] = (k-1)!!` for even `k`, `0` for odd.
    StandardNormal,
    /// Normal `N(mean, std²)`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
    },
    /// Uniform on `[a, b]`: `E[s^k] = (b^{k+1} − a^{k+1}) / ((k+1)(b − a))`.
    Uniform {
        /// Lower end.
        a: f64,
        /// Upper end (> a).
        b: f64,
    },
    /// User-given raw moments `E[s^1], E[s^2], …` (`E[s^0] = 1` implied).
    RawMoments(Vec<f64>),
    /// Exponential with rate `λ` (density `λe^{−λs}` on `s ≥ 0`, mean `1/λ`):
    /// `E[s^k] = k!/λ^k`.
    Exponential {
        /// The rate `λ` (> 0).
        rate: f64,
    },
    /// Laplace with location `mean` and scale `b` (density `e^{−|s−mean|/b}/(2b)`, variance
    /// `2b²`): `E[(mean + bL)^k]` with `E[L^j] = j!` for even `j`, `0` for odd.
    Laplace {
        /// Location.
        mean: f64,
        /// Scale `b` (> 0).
        scale: f64,
    },
}

impl std::fmt::Display for Distribution {
    /// The case-file spelling (`normal`, `{ exponential = 2 }`, …).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Distribution::StandardNormal => f.write_str("normal"),
            Distribution::Normal { mean, std } => write!(f, "{{ normal = [{mean}, {std}] }}"),
            Distribution::Uniform { a, b } => write!(f, "{{ uniform = [{a}, {b}] }}"),
            Distribution::RawMoments(m) => {
                let m: Vec<String> = m.iter().map(f64::to_string).collect();
                write!(f, "{{ moments = [{}] }}", m.join(", "))
            }
            Distribution::Exponential { rate } => write!(f, "{{ exponential = {rate} }}"),
            Distribution::Laplace { mean, scale } => {
                write!(f, "{{ laplace = [{mean}, {scale}] }}")
            }
        }
    }
}

/// A moment that cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MomentError {
    /// The polynomial needs a moment beyond the ones the user listed.
    #[error(
        "noise variable `{var}` needs its raw moment of order {order}, but only {given} were given"
    )]
    MissingMoment {
        /// Noise variable.
        var: String,
        /// Order needed.
        order: u32,
        /// Number of moments given.
        given: usize,
    },
    /// Invalid distribution parameters.
    #[error("noise variable `{var}`: {reason}")]
    InvalidDistribution {
        /// Noise variable.
        var: String,
        /// What is wrong.
        reason: String,
    },
}

impl Distribution {
    /// Checks the parameters (finite, `std ≥ 0`, `a < b`).
    pub fn validate(&self, var: Var) -> Result<(), MomentError> {
        let bad = |reason: &str| MomentError::InvalidDistribution {
            var: var.name(),
            reason: reason.to_string(),
        };
        match self {
            Distribution::StandardNormal => Ok(()),
            Distribution::Normal { mean, std } => {
                if !mean.is_finite() || !std.is_finite() || *std < 0.0 {
                    Err(bad("normal needs a finite mean and a finite std ≥ 0"))
                } else {
                    Ok(())
                }
            }
            Distribution::Uniform { a, b } => {
                if !a.is_finite() || !b.is_finite() || a >= b {
                    Err(bad("uniform needs finite a < b"))
                } else {
                    Ok(())
                }
            }
            Distribution::RawMoments(m) => {
                if m.iter().any(|x| !x.is_finite()) {
                    Err(bad("raw moments must be finite"))
                } else {
                    Ok(())
                }
            }
            Distribution::Exponential { rate } => {
                if !rate.is_finite() || *rate <= 0.0 {
                    Err(bad("exponential needs a finite rate > 0"))
                } else {
                    Ok(())
                }
            }
            Distribution::Laplace { mean, scale } => {
                if !mean.is_finite() || !scale.is_finite() || *scale <= 0.0 {
                    Err(bad("laplace needs a finite mean and a finite scale > 0"))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The raw moment `E[s^k]`.
    pub fn moment(&self, k: u32, var: Var) -> Result<f64, MomentError> {
        self.validate(var)?;
        if k == 0 {
            return Ok(1.0);
        }
        Ok(match self {
            Distribution::StandardNormal => std_normal_moment(k),
            // E[(m + σZ)^k] = Σ_j C(k,j) m^{k-j} σ^j E[Z^j]
            Distribution::Normal { mean, std } => shifted(k, *mean, *std, std_normal_moment),
            Distribution::Exponential { rate } => (1..=k).fold(1.0, |acc, j| acc * j as f64 / rate),
            Distribution::Laplace { mean, scale } => shifted(k, *mean, *scale, |j| {
                if j % 2 == 1 {
                    0.0
                } else {
                    (1..=j).fold(1.0, |acc, i| acc * i as f64)
                }
            }),
            Distribution::Uniform { a, b } => {
                (b.powi(k as i32 + 1) - a.powi(k as i32 + 1)) / ((k as f64 + 1.0) * (b - a))
            }
            Distribution::RawMoments(m) => {
                *m.get(k as usize - 1).ok_or(MomentError::MissingMoment {
                    var: var.name(),
                    order: k,
                    given: m.len(),
                })?
            }
        })
    }
}

/// `E[(m + σL)^k] = Σ_j C(k,j) m^{k-j} σ^j E[L^j]` for a standardised law with moments `base`.
fn shifted(k: u32, m: f64, sigma: f64, base: impl Fn(u32) -> f64) -> f64 {
    let mut s = 0.0;
    let mut binom = 1.0;
    for j in 0..=k {
        if j > 0 {
            binom = binom * (k - j + 1) as f64 / j as f64;
        }
        s += binom * m.powi((k - j) as i32) * sigma.powi(j as i32) * base(j);
    }
    s
}

fn std_normal_moment(k: u32) -> f64 {
    if k % 2 == 1 {
        return 0.0;
    }
    // (k-1)!!
    let mut r = 1.0;
    let mut j = k as i64 - 1;
    while j > 1 {
        r *= j as f64;
        j -= 2;
    }
    r
}

/// `E[p]` over independent noise variables: each monomial `m · Π s_j^{k_j}` becomes
/// `m · Π E[s_j^{k_j}]`. Exact; the other variables stay symbolic.
pub fn expectation<C: Coefficient>(
    p: &Polynomial<C>,
    noise: &[(Var, Distribution)],
) -> Result<Polynomial<C>, MomentError> {
    let mut out = Polynomial::<C>::zero();
    for (m, c) in p.terms() {
        let mut factor = 1.0;
        let mut rest: Vec<(Var, u32)> = Vec::with_capacity(m.pairs().len());
        for &(v, e) in m.pairs() {
            match noise.iter().find(|(nv, _)| *nv == v) {
                Some((_, d)) => factor *= d.moment(e, v)?,
                None => rest.push((v, e)),
            }
        }
        if factor != 0.0 {
            out.add_term(Monomial::from_pairs(rest), c, factor);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Poly;

    #[test]
    fn normal_moments() {
        let s = Var::new("mom_s");
        let d = Distribution::StandardNormal;
        let got: Vec<f64> = (0..7).map(|k| d.moment(k, s).unwrap()).collect();
        assert_eq!(got, vec![1.0, 0.0, 1.0, 0.0, 3.0, 0.0, 15.0]);
        let n = Distribution::Normal {
            mean: 2.0,
            std: 3.0,
        };
        assert!((n.moment(2, s).unwrap() - 13.0).abs() < 1e-12);
        assert!((n.moment(3, s).unwrap() - (8.0 + 3.0 * 2.0 * 9.0)).abs() < 1e-12);
    }

    #[test]
    fn expectation_of_square() {
        // E[(x + 0.1 s)^2] = x^2 + 0.01
        let x = Var::new("mom_x");
        let s = Var::new("mom_s");
        let p = (&Poly::var(x) + &Poly::var(s).scale(0.1)).pow(2);
        let e = expectation(&p, &[(s, Distribution::StandardNormal)]).unwrap();
        let want = &Poly::var(x).pow(2) + &Poly::constant(0.01);
        assert!((&e - &want).max_abs_coeff() < 1e-15);
    }

    #[test]
    fn exponential_and_laplace_moments() {
        let s = Var::new("mom_e");
        let e = Distribution::Exponential { rate: 2.0 };
        let got: Vec<f64> = (0..5).map(|k| e.moment(k, s).unwrap()).collect();
        assert_eq!(got, vec![1.0, 0.5, 0.5, 0.75, 1.5]); // k!/2^k
        let l = Distribution::Laplace {
            mean: 1.0,
            scale: 0.5,
        };
        // Mean 1, variance 2b² = 0.5: E[s²] = 1.5; E[s³] = m³ + 3m·2b² = 2.5.
        assert_eq!(l.moment(1, s).unwrap(), 1.0);
        assert!((l.moment(2, s).unwrap() - 1.5).abs() < 1e-15);
        assert!((l.moment(3, s).unwrap() - 2.5).abs() < 1e-15);
        assert!(Distribution::Exponential { rate: 0.0 }
            .moment(1, s)
            .is_err());
        assert_eq!(e.to_string(), "{ exponential = 2 }");
    }

    #[test]
    fn missing_moment_is_an_error() {
        let s = Var::new("mom_s2");
        let p = Poly::var(s).pow(3);
        let err = expectation(&p, &[(s, Distribution::RawMoments(vec![0.0, 1.0]))]).unwrap_err();
        assert!(err.to_string().contains("order 3"));
    }
}
