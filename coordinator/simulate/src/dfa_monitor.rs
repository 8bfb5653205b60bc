//! The monitor of a DFA specification over a horizon `M`: the network's labels
//! `L(x(0)), …, L(x(M − 1))` are fed to the complement `A^c`; the run violates the
//! specification as soon as a non-empty prefix is accepted by `A^c` (the event whose
//! probability Theorem 5.6 bounds: an accepting run of `A^c` of length at most `M`), or when a
//! subsystem leaves the state set `X` (outside what the certificates speak about). A state of
//! `A^c` from which no accepting state is reachable satisfies the specification for good.

use super::labels::NetworkLabeller;
use super::monitor::{CompiledSet, Monitor, Verdict, Violation};
use super::SimulateError;
use smallgain_model::Case;
use smallgain_spec::Dfa;

/// Monitors the complement DFA of a specification.
#[derive(Clone, Debug)]
pub struct DfaMonitor {
    complement: Dfa,
    /// Per state of `A^c`: whether an accepting state is reachable from it.
    can_violate: Vec<bool>,
    labeller: NetworkLabeller,
    horizon: u32,
    dim: usize,
    state_set: CompiledSet,
    parameters: Vec<Vec<f64>>,
}

impl DfaMonitor {
    /// The monitor of `complement` (`A^c`) over `horizon` observations, with `case`'s state
    /// set and labels.
    ///
    /// # Errors
    /// A state set or region that does not compile, or a label outside `A^c`'s alphabet.
    pub fn new(
        case: &Case,
        complement: Dfa,
        horizon: u32,
        parameter_names: &[String],
        parameters: Vec<Vec<f64>>,
    ) -> Result<DfaMonitor, SimulateError> {
        let labeller =
            NetworkLabeller::new(case, &complement, parameter_names, parameters.clone())?;
        let n = complement.len();
        let mut can_violate = complement.accepting.clone();
        loop {
            let mut changed = false;
            for q in 0..n {
                if !can_violate[q] && complement.successors(q).iter().any(|&r| can_violate[r]) {
                    can_violate[q] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Ok(DfaMonitor {
            can_violate,
            labeller,
            horizon,
            dim: case.subsystem.states.len(),
            state_set: CompiledSet::new(
                &case.subsystem.state_set,
                &case.subsystem.states,
                parameter_names,
                "state set",
            )?,
            parameters,
            complement,
        })
    }
}

impl Monitor for DfaMonitor {
    /// `M` letters `L(x(0)), …, L(x(M − 1))`: the last observed state is `x(M − 1)`.
    fn last_step(&self) -> u32 {
        self.horizon.saturating_sub(1)
    }

    fn start(&self) -> u32 {
        self.complement.initial as u32
    }

    fn observe(&self, state: u32, x: &[f64]) -> (u32, Verdict) {
        let next = self.complement.step(state as usize, self.labeller.label(x));
        if self.complement.accepting[next] {
            return (next as u32, Verdict::Violated(Violation::Unsafe));
        }
        let outside = x
            .chunks_exact(self.dim)
            .zip(&self.parameters)
            .any(|(xi, p)| xi.iter().any(|v| !v.is_finite()) || !self.state_set.contains(xi, p));
        if outside {
            return (next as u32, Verdict::Violated(Violation::OutsideStateSet));
        }
        if !self.can_violate[next] {
            return (next as u32, Verdict::Accepted);
        }
        (next as u32, Verdict::Pending)
    }
}
