//! Initial states: every subsystem uniformly in the initial region (the task's `initial`
//! region is a product set, quantifier `all`), intersected with the state set `X`. A union
//! of boxes is sampled box by box in proportion to volume; inequalities by rejection.

use super::monitor::CompiledSet;
use super::SimulateError;
use rand::Rng;
use smallgain_model::{Case, Quantifier};

/// Most draws tried for one subsystem before the initial set is declared too thin to sample.
const MAX_TRIES: usize = 100_000;

/// Samples initial network states.
#[derive(Clone, Debug)]
pub struct InitialSampler {
    dim: usize,
    /// Per box, the interval of every state (`dim` entries) and the box's weight.
    boxes: Vec<(Vec<(f64, f64)>, f64)>,
    region: CompiledSet,
    state_set: CompiledSet,
    parameters: Vec<Vec<f64>>,
}

impl InitialSampler {
    /// The sampler for `case.safety.initial`.
    ///
    /// # Errors
    /// An `any` initial region (not a product set), an undefined region, or a state that
    /// neither the region nor the state set bounds.
    pub fn from_case(
        case: &Case,
        parameter_names: &[String],
        parameters: Vec<Vec<f64>>,
    ) -> Result<InitialSampler, SimulateError> {
        let name = &case.safety.initial;
        let states = &case.subsystem.states;
        let r = case
            .regions
            .iter()
            .find(|r| &r.name == name)
            .ok_or_else(|| {
                SimulateError::Model(format!("initial region `{name}` is not defined"))
            })?;
        if r.quantifier == Quantifier::Any && case.network.count > 1 {
            return Err(SimulateError::Model(format!(
                "initial region `{name}` has quantifier `any`; only product (`all`) initial \
                 sets can be sampled"
            )));
        }
        let x_box = |v: &str| {
            let ivs: Vec<_> = case
                .subsystem
                .state_set
                .boxes
                .iter()
                .filter_map(|b| b.get(v))
                .collect();
            (!ivs.is_empty()).then(|| {
                (
                    ivs.iter().map(|i| i.lo).fold(f64::INFINITY, f64::min),
                    ivs.iter().map(|i| i.hi).fold(f64::NEG_INFINITY, f64::max),
                )
            })
        };
        let mut boxes = Vec::new();
        let region_boxes: Vec<_> = if r.set.boxes.is_empty() {
            vec![Default::default()]
        } else {
            r.set.boxes.clone()
        };
        for b in &region_boxes {
            let ivs = states
                .iter()
                .map(|v| {
                    b.get(v)
                        .map(|i| (i.lo, i.hi))
                        .or_else(|| x_box(v))
                        .ok_or_else(|| {
                            SimulateError::Model(format!(
                                "initial region `{name}`: state `{v}` is bounded neither by the \
                             region nor by the state set"
                            ))
                        })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let vol: f64 = ivs.iter().map(|(a, b)| b - a).product();
            boxes.push((ivs, vol));
        }
        let total: f64 = boxes.iter().map(|b| b.1).sum();
        let n = boxes.len() as f64;
        for b in &mut boxes {
            // Degenerate (zero-volume) boxes everywhere: equal weights.
            b.1 = if total > 0.0 { b.1 / total } else { 1.0 / n };
        }
        Ok(InitialSampler {
            dim: states.len(),
            boxes,
            region: CompiledSet::new(&r.set, states, parameter_names, &format!("region {name}"))?,
            state_set: CompiledSet::new(
                &case.subsystem.state_set,
                states,
                parameter_names,
                "state set",
            )?,
            parameters,
        })
    }

    /// Draws every subsystem's initial state into `x` (subsystem-major).
    ///
    /// # Errors
    /// No admissible point found in [`MAX_TRIES`] draws for some subsystem.
    pub fn sample<R: Rng>(&self, rng: &mut R, x: &mut [f64]) -> Result<(), SimulateError> {
        for (i, xi) in x.chunks_exact_mut(self.dim).enumerate() {
            let p = &self.parameters[i];
            let mut ok = false;
            for _ in 0..MAX_TRIES {
                let mut t: f64 = rng.gen();
                let mut chosen = &self.boxes[self.boxes.len() - 1].0;
                for (b, w) in &self.boxes {
                    if t < *w {
                        chosen = b;
                        break;
                    }
                    t -= w;
                }
                for (v, &(lo, hi)) in xi.iter_mut().zip(chosen) {
                    *v = crate::uniform_in(rng, lo, hi);
                }
                if self.region.contains(xi, p) && self.state_set.contains(xi, p) {
                    ok = true;
                    break;
                }
            }
            if !ok {
                return Err(SimulateError::Model(format!(
                    "no initial state of subsystem {i} found in {MAX_TRIES} uniform draws: the \
                     initial region (within the state set) is empty or too thin"
                )));
            }
        }
        Ok(())
    }
}
