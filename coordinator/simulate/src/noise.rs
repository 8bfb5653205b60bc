//! Drawing the model's noise variables.

use super::SimulateError;
use rand::Rng;
use rand_distr::{Distribution as _, StandardNormal};
use smallgain_poly::Distribution;

/// Draws one noise variable.
#[derive(Clone, Debug)]
pub enum NoiseSampler {
    /// `mean + std·Z`, `Z ~ N(0, 1)`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
    },
    /// Uniform on `[a, b)`.
    Uniform {
        /// Lower end.
        a: f64,
        /// Upper end.
        b: f64,
    },
    /// Exponential with rate `λ`: `−ln(1 − U)/λ`.
    Exponential {
        /// Rate.
        rate: f64,
    },
    /// Laplace: `mean − b·sign(V)·ln(1 − 2|V|)`, `V` uniform on `(−½, ½)`.
    Laplace {
        /// Location.
        mean: f64,
        /// Scale.
        scale: f64,
    },
}

impl NoiseSampler {
    /// The sampler of `d`.
    ///
    /// # Errors
    /// A distribution given only by its raw moments (it does not determine the law).
    pub fn new(name: &str, d: &Distribution) -> Result<NoiseSampler, SimulateError> {
        Ok(match d {
            Distribution::StandardNormal => NoiseSampler::Normal {
                mean: 0.0,
                std: 1.0,
            },
            Distribution::Normal { mean, std } => NoiseSampler::Normal {
                mean: *mean,
                std: *std,
            },
            Distribution::Uniform { a, b } => NoiseSampler::Uniform { a: *a, b: *b },
            Distribution::Exponential { rate } => NoiseSampler::Exponential { rate: *rate },
            Distribution::Laplace { mean, scale } => NoiseSampler::Laplace {
                mean: *mean,
                scale: *scale,
            },
            Distribution::RawMoments(_) => {
                return Err(SimulateError::Model(format!(
                    "noise `{name}` is given by raw moments only, which do not determine a \
                     distribution to sample; use a named distribution (normal, uniform, exponential, laplace) to simulate"
                )))
            }
        })
    }

    /// One draw.
    #[inline]
    pub fn sample<R: Rng>(&self, rng: &mut R) -> f64 {
        match *self {
            NoiseSampler::Normal { mean, std } => {
                let z: f64 = StandardNormal.sample(rng);
                mean + std * z
            }
            NoiseSampler::Uniform { a, b } => crate::uniform_in(rng, a, b),
            // 1 − U ∈ (0, 1]: the logarithm is finite.
            NoiseSampler::Exponential { rate } => -(1.0 - rng.gen::<f64>()).ln() / rate,
            NoiseSampler::Laplace { mean, scale } => {
                let v = rng.gen::<f64>() - 0.5; // [−½, ½)
                let e = -(1.0 - 2.0 * v.abs()).max(f64::MIN_POSITIVE).ln();
                mean + scale * e * v.signum()
            }
        }
    }

    /// Mean and variance of the draws.
    pub fn moments(&self) -> (f64, f64) {
        match *self {
            NoiseSampler::Normal { mean, std } => (mean, std * std),
            NoiseSampler::Uniform { a, b } => ((a + b) / 2.0, (b - a) * (b - a) / 12.0),
            NoiseSampler::Exponential { rate } => (1.0 / rate, 1.0 / (rate * rate)),
            NoiseSampler::Laplace { mean, scale } => (mean, 2.0 * scale * scale),
        }
    }
}
