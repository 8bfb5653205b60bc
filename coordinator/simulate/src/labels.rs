//! The label of a network state, as the specification reads it: the first region (in file
//! order) that holds for the network — `all`: every subsystem in the region's set, `any`: at
//! least one — and [`smallgain_spec::ELSE`] when none does.

use super::monitor::CompiledSet;
use super::SimulateError;
use smallgain_model::{Case, Quantifier};
use smallgain_spec::{Dfa, Letter, ELSE};

/// Labels network states with letters of a DFA's alphabet.
#[derive(Clone, Debug)]
pub struct NetworkLabeller {
    dim: usize,
    /// Per region in file order: quantifier, compiled set, letter.
    regions: Vec<(Quantifier, CompiledSet, Letter)>,
    otherwise: Letter,
    parameters: Vec<Vec<f64>>,
}

impl NetworkLabeller {
    /// The labeller of `case`'s regions over the letters of `dfa` (region names, then
    /// `else`); `parameters[i]` are subsystem `i`'s parameter values (order `parameter_names`).
    ///
    /// # Errors
    /// A region or `else` that is not a letter of `dfa`, or a region that does not compile.
    pub fn new(
        case: &Case,
        dfa: &Dfa,
        parameter_names: &[String],
        parameters: Vec<Vec<f64>>,
    ) -> Result<NetworkLabeller, SimulateError> {
        let letter = |name: &str| {
            dfa.letter(name).ok_or_else(|| {
                SimulateError::Model(format!(
                    "label `{name}` is not a letter of the specification's alphabet"
                ))
            })
        };
        let regions = case
            .regions
            .iter()
            .map(|r| {
                Ok((
                    r.quantifier,
                    CompiledSet::new(
                        &r.set,
                        &case.subsystem.states,
                        parameter_names,
                        &format!("region {}", r.name),
                    )?,
                    letter(&r.name)?,
                ))
            })
            .collect::<Result<Vec<_>, SimulateError>>()?;
        Ok(NetworkLabeller {
            dim: case.subsystem.states.len(),
            regions,
            otherwise: letter(ELSE)?,
            parameters,
        })
    }

    /// `L(x)` of the network state `x` (subsystem-major).
    pub fn label(&self, x: &[f64]) -> Letter {
        let subsystems = || {
            x.chunks_exact(self.dim)
                .zip(&self.parameters)
                .map(|(a, p)| (a, p.as_slice()))
        };
        for (q, set, letter) in &self.regions {
            let holds = match q {
                Quantifier::Any => subsystems().any(|(xi, p)| set.contains(xi, p)),
                Quantifier::All => subsystems().all(|(xi, p)| set.contains(xi, p)),
            };
            if holds {
                return *letter;
            }
        }
        self.otherwise
    }
}
