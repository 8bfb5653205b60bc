//! What the simulator asks of a controller: one polynomial feedback per class of identical
//! subsystems (the synthesised `u_i(x_i)`, [`ClassFeedback`]). The switching controller of a DFA
//! specification (`u = ν(x_i, q_s)` with the switching state `q_s` advanced on the network's
//! labels) implements the same trait: the simulator passes the switching state it gets from
//! [`Controller::next_mode`].

use super::compiled::{Compiled, FlatPoly};
use super::SimulateError;

/// A (possibly switching) feedback controller for every subsystem of the network.
pub trait Controller: Sync {
    /// The switching state at time 0, given the initial network state (subsystem-major).
    fn initial_mode(&self, _x: &[f64]) -> u32 {
        0
    }
    /// Subsystem `i`'s inputs at its state `x_i` in switching state `mode`, written to `u`.
    fn input(&self, i: usize, x_i: &[f64], mode: u32, u: &mut [f64]);
    /// The switching state after observing the network state `x` in state `mode`.
    fn next_mode(&self, mode: u32, _x: &[f64]) -> u32 {
        mode
    }
}

/// One polynomial feedback `u(x)` per class; every subsystem uses its class's.
#[derive(Clone, Debug)]
pub struct ClassFeedback {
    class_of: Vec<usize>,
    laws: Vec<Vec<Law>>,
}

/// One input's law: a flat polynomial (row = class) or, if not polynomial, the tree.
#[derive(Clone, Debug)]
enum Law {
    Flat(FlatPoly),
    Tree(Compiled),
}

impl ClassFeedback {
    /// `laws[k]` (one expression per input, over the state names `states`) for class `k`;
    /// `class_of[i]` is subsystem `i`'s class.
    ///
    /// # Errors
    /// A class index without a law, or a law naming something other than a state.
    pub fn new(
        states: &[String],
        class_of: Vec<usize>,
        laws: &[Vec<smallgain_poly::Expr>],
    ) -> Result<ClassFeedback, SimulateError> {
        if let Some((i, k)) = class_of.iter().enumerate().find(|(_, k)| **k >= laws.len()) {
            return Err(SimulateError::Model(format!(
                "subsystem {i} is in class {k}, but only {} controller(s) were given",
                laws.len()
            )));
        }
        let slot = |n: &str| states.iter().position(|s| s == n);
        let laws = laws
            .iter()
            .enumerate()
            .map(|(k, l)| {
                l.iter()
                    .map(|e| {
                        let tree = Compiled::new(e, &slot).map_err(|err| {
                            SimulateError::Model(format!("controller of class {k}: {err}"))
                        })?;
                        let names: Vec<&str> = states.iter().map(String::as_str).collect();
                        Ok(match FlatPoly::new(e, &names, &[Default::default()]) {
                            Some(f) => Law::Flat(f),
                            None => Law::Tree(tree),
                        })
                    })
                    .collect::<Result<Vec<_>, SimulateError>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ClassFeedback { class_of, laws })
    }
}

impl Controller for ClassFeedback {
    #[inline]
    fn input(&self, i: usize, x_i: &[f64], _mode: u32, u: &mut [f64]) {
        for (uk, law) in u.iter_mut().zip(&self.laws[self.class_of[i]]) {
            *uk = match law {
                Law::Flat(f) => f.eval(0, x_i),
                Law::Tree(t) => t.eval(x_i),
            };
        }
    }
}
