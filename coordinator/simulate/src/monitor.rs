//! What the simulator asks of a specification monitor, and the safety monitor: the single
//! reachability element task — start in `initial`, avoid the union of the `unsafe` regions at
//! every step `k = 0, …, T_d` (`T_d` transitions, the certified event of docs/soundness.md §5),
//! regions combined over subsystems by their quantifier (`any`: one subsystem
//! in the set suffices; `all`: every subsystem at once). The DFA monitor of a `[spec]`
//! ([`crate::DfaMonitor`]) implements the same [`Monitor`] trait with its automaton state as
//! the monitor state.

use super::compiled::Compiled;
use super::SimulateError;
use smallgain_model::{Case, Quantifier, SetSpec};

/// Why a run violates the specification.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Violation {
    /// The specification's unsafe (rejecting) region was reached.
    Unsafe,
    /// A subsystem left the model's state set `X` (or its state is not finite): outside what
    /// the certificate speaks about, counted as a violation.
    OutsideStateSet,
}

/// A monitor's verdict after one observation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Not decided yet.
    Pending,
    /// Satisfied for good (an accepting sink); the run stops.
    Accepted,
    /// Violated; the run stops.
    Violated(Violation),
    /// A subsystem left the state set `X` where the certified event stops the process there
    /// ("reach the unsafe set before leaving `X`"): decided, not a violation; the run stops.
    StoppedAtExit,
}

/// Monitors one run of the network.
pub trait Monitor: Sync {
    /// The last step `K` whose observation decides the specification: the states
    /// `x(0), …, x(K)` are observed, every one of them counts, nothing after `K` is simulated.
    /// A safety task of horizon `T_d` (transitions): `K = T_d`; a DFA specification over `M`
    /// letters: `K = M − 1`.
    fn last_step(&self) -> u32;
    /// The monitor state before the first observation.
    fn start(&self) -> u32 {
        0
    }
    /// Observes the network state `x` (subsystem-major) in monitor state `state`.
    fn observe(&self, state: u32, x: &[f64]) -> (u32, Verdict);
    /// Whether a run that ends pending after the horizon satisfies the specification.
    fn pending_at_end_satisfies(&self, _state: u32) -> bool {
        true
    }
}

/// A per-subsystem set compiled for membership tests.
#[derive(Clone, Debug)]
pub struct CompiledSet {
    /// Per box: `(state index, lo, hi)`.
    boxes: Vec<Vec<(usize, f64, f64)>>,
    /// `g(x) ≥ 0` over the layout `[states, parameters]`.
    ineqs: Vec<Compiled>,
}

impl CompiledSet {
    /// Compiles `set` over the state names (its inequalities may use parameters).
    ///
    /// # Errors
    /// A box bound or inequality naming something other than a state or parameter.
    pub fn new(
        set: &SetSpec,
        states: &[String],
        parameters: &[String],
        what: &str,
    ) -> Result<CompiledSet, SimulateError> {
        let boxes = set
            .boxes
            .iter()
            .map(|b| {
                b.bounds
                    .iter()
                    .map(|(v, iv)| {
                        states
                            .iter()
                            .position(|s| s == v)
                            .map(|k| (k, iv.lo, iv.hi))
                            .ok_or_else(|| {
                                SimulateError::Model(format!("{what}: `{v}` is not a state"))
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let slot = |n: &str| {
            states.iter().position(|s| s == n).or_else(|| {
                parameters
                    .iter()
                    .position(|s| s == n)
                    .map(|k| k + states.len())
            })
        };
        let ineqs = set
            .ineqs
            .iter()
            .map(|e| {
                Compiled::new(e, &slot)
                    .map_err(|err| SimulateError::Model(format!("{what}: {err}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(CompiledSet { boxes, ineqs })
    }

    /// Whether the point `x` (one subsystem's state; `params` its parameters) is in the set.
    /// A set without boxes is everything the inequalities allow.
    pub fn contains(&self, x: &[f64], params: &[f64]) -> bool {
        let in_box = self.boxes.is_empty()
            || self
                .boxes
                .iter()
                .any(|b| b.iter().all(|&(k, lo, hi)| x[k] >= lo && x[k] <= hi));
        if !in_box {
            return false;
        }
        if self.ineqs.is_empty() {
            return true;
        }
        let mut v = Vec::with_capacity(x.len() + params.len());
        v.extend_from_slice(x);
        v.extend_from_slice(params);
        self.ineqs.iter().all(|g| g.eval(&v) >= 0.0)
    }

    /// The boxes, per box `(state index, lo, hi)`.
    pub fn boxes(&self) -> &[Vec<(usize, f64, f64)>] {
        &self.boxes
    }
}

/// The safety task's monitor.
#[derive(Clone, Debug)]
pub struct SafetyMonitor {
    dim: usize,
    horizon: u32,
    unsafe_regions: Vec<(Quantifier, CompiledSet)>,
    state_set: CompiledSet,
    parameters: Vec<Vec<f64>>,
    exit_is_violation: bool,
}

impl SafetyMonitor {
    /// Whether leaving `X` is a violation (the certified event "reach the unsafe set or leave
    /// `X`", the default) or stops the run without one ("reach the unsafe set before leaving
    /// `X`"). Either way the unsafe set is checked first at every observation.
    pub fn with_exit_violation(mut self, exit_is_violation: bool) -> SafetyMonitor {
        self.exit_is_violation = exit_is_violation;
        self
    }

    /// The monitor of `case.safety`; `parameters[i]` are subsystem `i`'s parameter values in
    /// the order `parameter_names`.
    ///
    /// # Errors
    /// An unsafe region the case does not define.
    pub fn from_case(
        case: &Case,
        parameter_names: &[String],
        parameters: Vec<Vec<f64>>,
    ) -> Result<SafetyMonitor, SimulateError> {
        let states = &case.subsystem.states;
        let unsafe_regions = case
            .safety
            .unsafe_regions
            .iter()
            .map(|name| {
                let r = case
                    .regions
                    .iter()
                    .find(|r| &r.name == name)
                    .ok_or_else(|| {
                        SimulateError::Model(format!("unsafe region `{name}` is not defined"))
                    })?;
                Ok((
                    r.quantifier,
                    CompiledSet::new(&r.set, states, parameter_names, &format!("region {name}"))?,
                ))
            })
            .collect::<Result<Vec<_>, SimulateError>>()?;
        Ok(SafetyMonitor {
            dim: states.len(),
            horizon: case.safety.horizon,
            unsafe_regions,
            state_set: CompiledSet::new(
                &case.subsystem.state_set,
                states,
                parameter_names,
                "state set",
            )?,
            parameters,
            exit_is_violation: true,
        })
    }

    fn subsystems<'a>(&'a self, x: &'a [f64]) -> impl Iterator<Item = (&'a [f64], &'a [f64])> {
        x.chunks_exact(self.dim)
            .zip(&self.parameters)
            .map(|(a, p)| (a, p.as_slice()))
    }
}

impl Monitor for SafetyMonitor {
    fn last_step(&self) -> u32 {
        self.horizon
    }

    fn observe(&self, state: u32, x: &[f64]) -> (u32, Verdict) {
        for (q, set) in &self.unsafe_regions {
            let hit = match q {
                Quantifier::Any => self.subsystems(x).any(|(xi, p)| set.contains(xi, p)),
                Quantifier::All => self.subsystems(x).all(|(xi, p)| set.contains(xi, p)),
            };
            if hit {
                return (state, Verdict::Violated(Violation::Unsafe));
            }
        }
        let outside = self
            .subsystems(x)
            .any(|(xi, p)| xi.iter().any(|v| !v.is_finite()) || !self.state_set.contains(xi, p));
        if outside {
            let v = if self.exit_is_violation {
                Verdict::Violated(Violation::OutsideStateSet)
            } else {
                Verdict::StoppedAtExit
            };
            return (state, v);
        }
        (state, Verdict::Pending)
    }
}
