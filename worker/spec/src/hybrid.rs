//! The switching controller of eq. (6.1), `ν(x, q_s) = ν_{γ(q_s, L(x), q_s')}(x)`, as an
//! executable object: given the current switching state and the label of the current state
//! `x`, it moves `A^c_s` and says which mode's controller acts. Generic over the controller
//! type `C` (a per-mode controller: polynomials per subsystem in the simulator).

use crate::dfa::Letter;
use crate::partition::{SwitchState, SwitchingAutomaton};

/// What the controller does at one step.
#[derive(Debug, PartialEq)]
pub struct Decision<'a, C> {
    /// The controller to apply now: the one of the mode `next` (or the fallback when `next`
    /// has no certified controller, e.g. `q_0s` or a final state).
    pub controller: Option<&'a C>,
    /// The switching state after reading `L(x)`.
    pub next: usize,
    /// Whether `next ∈ F_s` (the word read so far violates the specification).
    pub violated: bool,
}

/// A hybrid (switching) controller: `A^c_s` plus a controller per mode.
#[derive(Clone, Debug)]
pub struct HybridController<C> {
    automaton: SwitchingAutomaton,
    controllers: Vec<Option<C>>,
    fallback: Option<C>,
}

impl<C> HybridController<C> {
    /// `mode_controller(q, q')` gives the controller of partition set `γ(q, q', Δ(q'))` (or
    /// `None` if it has none); `fallback` acts in switching states without one.
    pub fn new(
        automaton: SwitchingAutomaton,
        mut mode_controller: impl FnMut(usize, usize) -> Option<C>,
        fallback: Option<C>,
    ) -> HybridController<C> {
        let controllers = automaton
            .states
            .iter()
            .map(|s| match *s {
                SwitchState::Mode { q, q1 } => mode_controller(q, q1),
                _ => None,
            })
            .collect();
        HybridController {
            automaton,
            controllers,
            fallback,
        }
    }

    /// The switching automaton.
    pub fn automaton(&self) -> &SwitchingAutomaton {
        &self.automaton
    }

    /// `q_0s`.
    pub fn initial(&self) -> usize {
        self.automaton.initial()
    }

    /// The controller acting in switching state `q_s` (its mode's, else the fallback).
    pub fn controller(&self, q_s: usize) -> Option<&C> {
        self.controllers
            .get(q_s)
            .and_then(Option::as_ref)
            .or(self.fallback.as_ref())
    }

    /// One step on a label: `(u-controller, next switching state)`.
    pub fn decide(&self, q_s: usize, label: Letter) -> Decision<'_, C> {
        let next = self.automaton.step(q_s, label);
        Decision {
            controller: self.controllers[next].as_ref().or(self.fallback.as_ref()),
            next,
            violated: self.automaton.is_final(next),
        }
    }

    /// One step on a state: labels `x` with `label_of` (first matching region, else
    /// [`crate::ELSE`]), then [`HybridController::decide`].
    pub fn decide_at<X: ?Sized>(
        &self,
        x: &X,
        q_s: usize,
        label_of: impl Fn(&X) -> Letter,
    ) -> Decision<'_, C> {
        self.decide(q_s, label_of(x))
    }

    /// Applies the controller: `ν(x, q_s)` and the next switching state, with
    /// `apply(controller, x)` evaluating a controller; `None` if no controller acts.
    pub fn control<X: ?Sized, U>(
        &self,
        x: &X,
        q_s: usize,
        label_of: impl Fn(&X) -> Letter,
        apply: impl Fn(&C, &X) -> U,
    ) -> (Option<U>, usize) {
        let d = self.decide_at(x, q_s, label_of);
        (d.controller.map(|c| apply(c, x)), d.next)
    }
}
