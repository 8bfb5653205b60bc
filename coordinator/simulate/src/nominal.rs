//! The nominal closed loop from the initial set: no noise (every noise variable at its mean),
//! uncertain parameters at their midpoints, every subsystem started at the same corner (or the
//! centre) of the initial region. `check` and `run` warn when it leaves the state set `X`: the
//! certificate's event at leaving `X` (docs/soundness.md, §2) then matters to what the bound
//! means, and a simulation will see runs stopped or violated there.

use super::closed_loop::ClosedLoop;
use super::controller::ClassFeedback;
use super::monitor::CompiledSet;
use super::SimulateError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use smallgain_model::Case;
use smallgain_poly::Expr;

/// A nominal trajectory that leaves `X`.
#[derive(Clone, Debug, PartialEq)]
pub struct NominalExit {
    /// The first step at which some subsystem is outside `X`.
    pub step: u32,
    /// The start point (one subsystem's state, every subsystem started there).
    pub start: Vec<(String, f64)>,
    /// A subsystem outside `X` at that step, and its state.
    pub subsystem: usize,
    /// Its state there.
    pub state: Vec<f64>,
}

/// Simulates the nominal closed loop under `law` (one expression per input, over the states)
/// for `min(T_d, 50)` steps from the corners and the centre of the initial region's first
/// box (clipped to the box of `X`). `None`: it stays in `X` from every start point tried.
///
/// # Errors
/// A network the simulator cannot build, or a law that names something other than a state.
pub fn nominal_exit(case: &Case, law: &[Expr]) -> Result<Option<NominalExit>, SimulateError> {
    let net = ClosedLoop::from_case(case)?.nominal();
    let states = &case.subsystem.states;
    let ctl = ClassFeedback::new(states, vec![0; net.count], &[law.to_vec()])?;
    let x_set = CompiledSet::new(
        &case.subsystem.state_set,
        states,
        &net.parameter_names,
        "state set",
    )?;
    let Some(starts) = start_points(case) else {
        return Ok(None);
    };
    let d = states.len();
    let steps = case.safety.horizon.min(50);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut scratch = net.scratch();
    for start in starts {
        let mut x: Vec<f64> = start.iter().cycle().take(d * net.count).copied().collect();
        let mut next = vec![0.0; x.len()];
        for k in 1..=steps {
            net.step(&x, 0, &ctl, &mut rng, &mut scratch, &mut next);
            std::mem::swap(&mut x, &mut next);
            let out = x.chunks_exact(d).enumerate().find(|(i, xi)| {
                xi.iter().any(|v| !v.is_finite()) || !x_set.contains(xi, &net.parameters[*i])
            });
            if let Some((i, xi)) = out {
                return Ok(Some(NominalExit {
                    step: k,
                    start: states.iter().cloned().zip(start.iter().copied()).collect(),
                    subsystem: i,
                    state: xi.to_vec(),
                }));
            }
        }
    }
    Ok(None)
}

/// The corners and the centre of the initial region's first box within the box of `X` (at
/// most 2⁶ corners); `None` when a side is unbounded.
fn start_points(case: &Case) -> Option<Vec<Vec<f64>>> {
    let region = case
        .regions
        .iter()
        .find(|r| r.name == case.safety.initial)?;
    let b = region.set.boxes.first();
    let x = case.subsystem.state_set.boxes.first();
    let side = |s: &String| -> Option<(f64, f64)> {
        let get = |bs: Option<&smallgain_model::BoxSet>| {
            bs.and_then(|bs| bs.bounds.iter().find(|(n, _)| n == s))
                .map(|(_, iv)| (iv.lo, iv.hi))
        };
        let (mut lo, mut hi) = get(x).unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        if let Some((a, c)) = get(b) {
            lo = lo.max(a);
            hi = hi.min(c);
        }
        (lo.is_finite() && hi.is_finite() && lo <= hi).then_some((lo, hi))
    };
    let sides: Vec<(f64, f64)> = case
        .subsystem
        .states
        .iter()
        .map(side)
        .collect::<Option<_>>()?;
    let n = sides.len().min(6);
    let mut out = vec![sides.iter().map(|s| 0.5 * (s.0 + s.1)).collect::<Vec<_>>()];
    for mask in 0..(1u32 << n) {
        let mut p = out[0].clone();
        for (k, s) in sides.iter().enumerate().take(n) {
            p[k] = if mask & (1 << k) != 0 { s.1 } else { s.0 };
        }
        out.push(p);
    }
    Some(out)
}
