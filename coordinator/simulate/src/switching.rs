//! The hybrid (switching) controller of a DFA specification as a simulator [`Controller`]:
//! the simulator's mode is the switching state `q_s` of `A^c_s` after reading the label of the
//! current network state, and every subsystem applies its class's law of the partition set
//! whose controller acts in that state (eq. (6.1)). States without a certified controller use
//! the fallback; without a fallback the inputs are zero.

use super::controller::{ClassFeedback, Controller};
use super::labels::NetworkLabeller;
use smallgain_spec::HybridController;

/// `ν(x, q_s)` with the labels of [`NetworkLabeller`].
#[derive(Clone, Debug)]
pub struct SwitchingFeedback {
    hybrid: HybridController<ClassFeedback>,
    labeller: NetworkLabeller,
}

impl SwitchingFeedback {
    /// The switching controller `hybrid`, driven by the labels of `labeller`.
    pub fn new(hybrid: HybridController<ClassFeedback>, labeller: NetworkLabeller) -> Self {
        SwitchingFeedback { hybrid, labeller }
    }

    fn step(&self, q_s: usize, x: &[f64]) -> u32 {
        self.hybrid.decide(q_s, self.labeller.label(x)).next as u32
    }
}

impl Controller for SwitchingFeedback {
    fn initial_mode(&self, x: &[f64]) -> u32 {
        self.step(self.hybrid.initial(), x)
    }

    #[inline]
    fn input(&self, i: usize, x_i: &[f64], mode: u32, u: &mut [f64]) {
        match self.hybrid.controller(mode as usize) {
            Some(c) => c.input(i, x_i, 0, u),
            None => u.iter_mut().for_each(|v| *v = 0.0),
        }
    }

    fn next_mode(&self, mode: u32, x: &[f64]) -> u32 {
        self.step(mode as usize, x)
    }
}
