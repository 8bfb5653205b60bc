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
            Distribution::RawMoments(_) => {
                return Err(SimulateError::Model(format!(
                    "noise `{name}` is given by raw moments only, which do not determine a \
                     distribution to sample; use `normal` or `uniform` to simulate"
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
            NoiseSampler::Uniform { a, b } => a + (b - a) * rng.gen::<f64>(),
        }
    }

    /// Mean and variance of the draws.
    pub fn moments(&self) -> (f64, f64) {
        match *self {
            NoiseSampler::Normal { mean, std } => (mean, std * std),
            NoiseSampler::Uniform { a, b } => ((a + b) / 2.0, (b - a) * (b - a) / 12.0),
        }
    }
}
