//! The whole network as one discrete-time stochastic system: every subsystem's dynamics
//! compiled once, its own parameters, its internal inputs bound to its in-neighbours'
//! outputs (`w_i = (h(x_j))_{j ∈ in_neighbours(i)}`, eq. (2.3) of the paper), and the model's
//! noise. [`ClosedLoop::step`] advances the network by one step under a [`Controller`].

use super::compiled::{Compiled, FlatPoly};
use super::controller::Controller;
use super::noise::NoiseSampler;
use super::SimulateError;
use rand::Rng;
use smallgain_model::in_neighbours;
use smallgain_model::{Case, Interval, Unconnected};

/// The network, compiled for simulation.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// Number of subsystems.
    pub count: usize,
    /// State names of one subsystem.
    pub states: Vec<String>,
    /// External input names of one subsystem.
    pub inputs: Vec<String>,
    n_w: usize,
    n_noise: usize,
    /// Parameter names, in slot order.
    pub parameter_names: Vec<String>,
    /// Per subsystem, its parameter values (`parameter_names` order).
    pub parameters: Vec<Vec<f64>>,
    dynamics: Vec<Rhs>,
    outputs: Vec<Compiled>,
    neighbours: Vec<Vec<usize>>,
    noise: Vec<NoiseSampler>,
    uncertain: Vec<Interval>,
    unfed: Unfed,
    /// Internal input `k` is the sum over the in-neighbours of output `k` (a `[simulation]`
    /// model), not one group of outputs per neighbour.
    sum_inputs: bool,
    adversary: Option<super::adversary::Adversary>,
}

/// What the internal inputs that no in-neighbour feeds take (a boundary room's missing
/// neighbour): the template's `unconnected`, as in the certificate's job.
#[derive(Clone, Debug)]
enum Unfed {
    /// Every subsystem is fully fed.
    None,
    /// A fixed value.
    Value(f64),
    /// Uniform in `W` (per internal input `(lo, hi)`), drawn at every step.
    Free(Vec<(f64, f64)>),
}

/// One state's right-hand side: flat per-subsystem polynomial when the dynamics are
/// polynomial (always, for a case that can be certified), else the compiled tree.
#[derive(Clone, Debug)]
enum Rhs {
    Flat(FlatPoly),
    Tree(Compiled),
}

/// Reusable buffers of one simulating thread.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    slots: Vec<f64>,
    outputs: Vec<f64>,
    u: Vec<f64>,
}

impl ClosedLoop {
    /// Compiles `case`'s network. Slot layout of one subsystem's value array:
    /// states, inputs, internal inputs, noise, uncertain parameters, parameters.
    ///
    /// # Errors
    /// A network the topology cannot build, internal inputs that do not match the
    /// in-neighbours' outputs, a noise distribution that cannot be sampled.
    pub fn from_case(case: &Case) -> Result<ClosedLoop, SimulateError> {
        Self::build(case, false)
    }

    /// The true closed loop of the case's `[simulation]` section (its dynamics; its internal
    /// inputs, when given, each the sum of one output over the in-neighbours), or the
    /// certified model when the case has none. The controllers and monitors are the same.
    ///
    /// # Errors
    /// As [`ClosedLoop::from_case`].
    pub fn from_case_real(case: &Case) -> Result<ClosedLoop, SimulateError> {
        let Some(sim) = &case.simulation else {
            return Self::build(case, false);
        };
        let mut real = case.clone();
        let t = &mut real.subsystem;
        t.dynamics = sim.dynamics.clone();
        t.dynamics_text = sim.dynamics_text.clone();
        let sum = !sim.internal_inputs.is_empty();
        if sum {
            t.internal_inputs = sim.internal_inputs.clone();
            t.outputs = sim.outputs.clone();
            t.outputs_text = sim.outputs_text.clone();
        }
        Self::build(&real, sum)
    }

    fn build(case: &Case, sum_inputs: bool) -> Result<ClosedLoop, SimulateError> {
        let t = &case.subsystem;
        let n = case.network.count;
        let neighbours =
            in_neighbours(&case.network).map_err(|e| SimulateError::Model(e.to_string()))?;
        let n_out = t.outputs.len();
        let unfed = unfed_of(case)?;
        for (i, nb) in neighbours.iter().enumerate() {
            let fed = nb.len() * n_out;
            let ok = match unfed {
                _ if sum_inputs => true,
                Unfed::None => fed == t.internal_inputs.len(),
                _ => fed <= t.internal_inputs.len(),
            };
            if !ok {
                return Err(SimulateError::Model(format!(
                    "subsystem {i} has {} in-neighbour(s) × {n_out} output(s), but the \
                     subsystem declares {} internal input(s)",
                    nb.len(),
                    t.internal_inputs.len()
                )));
            }
        }
        let parameter_names: Vec<String> = t.parameters.keys().cloned().collect();
        let mut names: Vec<&str> = Vec::new();
        names.extend(t.states.iter().map(String::as_str));
        names.extend(t.inputs.iter().map(String::as_str));
        names.extend(t.internal_inputs.iter().map(String::as_str));
        names.extend(t.noise.iter().map(|n| n.0.as_str()));
        names.extend(t.uncertain.iter().map(|n| n.0.as_str()));
        names.extend(parameter_names.iter().map(String::as_str));
        let slot = |s: &str| names.iter().position(|x| *x == s);
        let compile = |e, what: &str, text: &String| {
            Compiled::new(e, &slot)
                .map_err(|err| SimulateError::Model(format!("{what} `{text}`: {err}")))
        };
        let all_params: Vec<_> = (0..n).map(|i| case.parameters_for(i)).collect();
        let dynamic_names = &names[..names.len() - parameter_names.len()];
        let dynamics = t
            .dynamics
            .iter()
            .zip(&t.dynamics_text)
            .map(
                |(e, s)| match FlatPoly::new(e, dynamic_names, &all_params) {
                    Some(f) => Ok(Rhs::Flat(f)),
                    None => compile(e, "dynamics", s).map(Rhs::Tree),
                },
            )
            .collect::<Result<Vec<_>, _>>()?;
        let outputs = t
            .outputs
            .iter()
            .zip(&t.outputs_text)
            .map(|(e, s)| compile(e, "output", s))
            .collect::<Result<Vec<_>, _>>()?;
        let noise = t
            .noise
            .iter()
            .map(|(name, d)| NoiseSampler::new(name, d))
            .collect::<Result<Vec<_>, _>>()?;
        let parameters = all_params
            .iter()
            .map(|p| parameter_names.iter().map(|k| p[k]).collect())
            .collect();
        Ok(ClosedLoop {
            count: n,
            states: t.states.clone(),
            inputs: t.inputs.clone(),
            n_w: t.internal_inputs.len(),
            n_noise: t.noise.len(),
            parameter_names,
            parameters,
            dynamics,
            outputs,
            neighbours,
            noise,
            uncertain: t.uncertain.iter().map(|u| u.1).collect(),
            unfed: if sum_inputs { Unfed::None } else { unfed },
            sum_inputs,
            adversary: None,
        })
    }

    /// The same network without randomness: every noise variable at its mean, every uncertain
    /// parameter at its midpoint, unfed internal inputs of `unconnected = "free"` at the
    /// middle of `W`.
    pub fn nominal(&self) -> ClosedLoop {
        let mut n = self.clone();
        n.noise = self
            .noise
            .iter()
            .map(|s| NoiseSampler::Normal {
                mean: s.moments().0,
                std: 0.0,
            })
            .collect();
        for iv in n.uncertain.iter_mut() {
            let m = 0.5 * (iv.lo + iv.hi);
            *iv = Interval { lo: m, hi: m };
        }
        if let Unfed::Free(w) = &mut n.unfed {
            for r in w.iter_mut() {
                let m = 0.5 * (r.0 + r.1);
                *r = (m, m);
            }
        }
        n
    }

    /// The adversarial stress test ([`super::adversary`]) in place of the neighbours'
    /// outputs and the uniform draws of the uncertain parameters.
    ///
    /// # Errors
    /// A class whose `W` has another number of internal inputs than the model.
    pub fn with_adversary(
        mut self,
        adversary: super::adversary::Adversary,
    ) -> Result<ClosedLoop, SimulateError> {
        if let Some(w) = adversary.w.iter().find(|w| w.len() != self.n_w) {
            return Err(SimulateError::Model(format!(
                "adversary: {} internal input range(s), the model has {}",
                w.len(),
                self.n_w
            )));
        }
        self.adversary = Some(adversary);
        Ok(self)
    }

    /// Subsystem `i`'s successor from its slot array `s`.
    fn eval_dynamics(&self, i: usize, s: &[f64], out: &mut [f64]) {
        for (k, f) in self.dynamics.iter().enumerate() {
            out[k] = match f {
                Rhs::Flat(p) => p.eval(i, s),
                Rhs::Tree(c) => c.eval(s),
            };
        }
    }

    /// States per subsystem.
    pub fn dim(&self) -> usize {
        self.states.len()
    }

    fn slots_per_subsystem(&self) -> usize {
        self.states.len()
            + self.inputs.len()
            + self.n_w
            + self.n_noise
            + self.uncertain.len()
            + self.parameter_names.len()
    }

    /// Buffers for [`ClosedLoop::step`], with the parameters already in place.
    pub fn scratch(&self) -> Scratch {
        let l = self.slots_per_subsystem();
        let p0 = l - self.parameter_names.len();
        let mut slots = vec![0.0; l * self.count];
        for (i, p) in self.parameters.iter().enumerate() {
            slots[i * l + p0..(i + 1) * l].copy_from_slice(p);
        }
        Scratch {
            slots,
            outputs: vec![0.0; self.count * self.outputs.len()],
            u: vec![0.0; self.inputs.len()],
        }
    }

    /// One step of the whole network: `next = f(x, u(x, q), w(x), noise)`, with `x` and `next`
    /// the states of all subsystems, subsystem-major (`x[i·dim + k]`). Each subsystem draws
    /// its own noise (independent across subsystems and time) and, for every uncertain
    /// parameter, a value uniform in its interval (the model allows any value at any time).
    pub fn step<C: Controller + ?Sized, R: Rng>(
        &self,
        x: &[f64],
        mode: u32,
        controller: &C,
        rng: &mut R,
        scratch: &mut Scratch,
        next: &mut [f64],
    ) {
        let d = self.dim();
        let l = self.slots_per_subsystem();
        let (nu, nw, nn, nd) = (
            self.inputs.len(),
            self.n_w,
            self.n_noise,
            self.uncertain.len(),
        );
        let q = self.outputs.len();
        // Outputs first: every subsystem's internal inputs read its neighbours' outputs.
        if q > 0 {
            for i in 0..self.count {
                let s = &mut scratch.slots[i * l..(i + 1) * l];
                for k in 0..d {
                    s[k] = x[i * d + k];
                }
                for (k, h) in self.outputs.iter().enumerate() {
                    scratch.outputs[i * q + k] = match h.as_slot() {
                        Some(j) if j < d => x[i * d + j],
                        _ => h.eval(s),
                    };
                }
            }
        }
        for i in 0..self.count {
            let xi = &x[i * d..(i + 1) * d];
            controller.input(i, xi, mode, &mut scratch.u);
            let s = &mut scratch.slots[i * l..(i + 1) * l];
            // Element loops: these slices have a handful of entries (memmove calls cost more).
            for (a, b) in s[..d].iter_mut().zip(xi) {
                *a = *b;
            }
            for (a, b) in s[d..d + nu].iter_mut().zip(&scratch.u) {
                *a = *b;
            }
            let mut at = d + nu;
            if q > 0 && self.sum_inputs {
                for k in 0..q {
                    s[at + k] = self.neighbours[i]
                        .iter()
                        .map(|&j| scratch.outputs[j * q + k])
                        .sum();
                }
                at += q;
            } else if q > 0 {
                for &j in &self.neighbours[i] {
                    for k in 0..q {
                        s[at + k] = scratch.outputs[j * q + k];
                    }
                    at += q;
                }
            }
            match &self.unfed {
                Unfed::None => {}
                Unfed::Value(v) => {
                    for a in s[at..d + nu + nw].iter_mut() {
                        *a = *v;
                    }
                }
                Unfed::Free(w) => {
                    for k in at..d + nu + nw {
                        let (lo, hi) = w[k - d - nu];
                        s[k] = crate::uniform_in(rng, lo, hi);
                    }
                }
            }
            at = d + nu + nw;
            for k in 0..nn {
                s[at + k] = self.noise[k].sample(rng);
            }
            at += nn;
            for k in 0..nd {
                let iv = self.uncertain[k];
                s[at + k] = crate::uniform_in(rng, iv.lo, iv.hi);
            }
            if let Some(adv) = &self.adversary {
                let noise_at = d + nu + nw;
                let saved: Vec<f64> = s[noise_at..noise_at + nn].to_vec();
                for k in 0..nn {
                    s[noise_at + k] = self.noise[k].moments().0;
                }
                let d_box: Vec<(f64, f64)> =
                    self.uncertain.iter().map(|iv| (iv.lo, iv.hi)).collect();
                let mut buf = vec![0.0; d];
                let eval = |s: &[f64], out: &mut [f64]| self.eval_dynamics(i, s, out);
                let at = super::adversary::Slots {
                    w: d + nu,
                    d: noise_at + nn,
                };
                adv.choose(i, s, at, &d_box, &eval, &mut buf);
                s[noise_at..noise_at + nn].copy_from_slice(&saved);
            }
            for (k, f) in self.dynamics.iter().enumerate() {
                next[i * d + k] = match f {
                    Rhs::Flat(p) => p.eval(i, s),
                    Rhs::Tree(c) => c.eval(s),
                };
            }
        }
    }
}

/// The template's `unconnected` for the simulation (`free` needs the `internal_input` box).
fn unfed_of(case: &Case) -> Result<Unfed, SimulateError> {
    let t = &case.subsystem;
    Ok(match t.unconnected {
        None => Unfed::None,
        Some(Unconnected::Value(v)) => Unfed::Value(v),
        Some(Unconnected::Free) => {
            let Some(w) = &t.internal_input_set else {
                return Err(SimulateError::Model(
                    "`unconnected = \"free\"` without an `internal_input` set: the simulation \
                     needs the box W to draw the unfed inputs from"
                        .into(),
                ));
            };
            let range = |name: &String| {
                w.bounds
                    .iter()
                    .find(|(n, _)| n == name)
                    .map(|(_, iv)| (iv.lo, iv.hi))
                    .ok_or_else(|| {
                        SimulateError::Model(format!("internal input `{name}` has no range in W"))
                    })
            };
            Unfed::Free(
                t.internal_inputs
                    .iter()
                    .map(range)
                    .collect::<Result<_, _>>()?,
            )
        }
    })
}
