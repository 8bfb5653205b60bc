//! `simulate --adversarial`: a stress test of the certified model in which every subsystem's
//! internal inputs (and uncertain parameters) are not its neighbours' outputs but, at every
//! step, the corner of `W × D` that is worst for its certificate — the one that maximises the
//! class barrier `B` at the noise-free successor (for a tube, the successor's normalised
//! distance from the centre of `X`). The choice depends on the current state only, so the
//! certificate, which holds for every `w ∈ W` and `d ∈ D`, still bounds the result.

use super::compiled::Compiled;
use super::SimulateError;
use smallgain_poly::Expr;

/// How a class scores a candidate successor (larger is worse).
#[derive(Clone, Debug)]
pub enum Score {
    /// The class barrier over the states.
    Barrier(Compiled),
    /// `max_k |x_k − c_k| / h_k` (centre `c`, half-width `h` per state).
    Distance(Vec<(f64, f64)>),
}

impl Score {
    /// The barrier `b` over the state names.
    ///
    /// # Errors
    /// A barrier naming something other than a state.
    pub fn barrier(b: &Expr, states: &[String]) -> Result<Score, SimulateError> {
        let slot = |n: &str| states.iter().position(|s| s == n);
        Compiled::new(b, &slot)
            .map(Score::Barrier)
            .map_err(|e| SimulateError::Model(format!("barrier: {e}")))
    }

    fn of(&self, x: &[f64]) -> f64 {
        match self {
            Score::Barrier(b) => b.eval(x),
            Score::Distance(ch) => x
                .iter()
                .zip(ch)
                .map(|(v, (c, h))| (v - c).abs() / h.max(1e-300))
                .fold(0.0, f64::max),
        }
    }
}

/// The adversary: per class its `W` box (one range per internal input) and its score.
#[derive(Clone, Debug)]
pub struct Adversary {
    /// `class_of[i]`: subsystem `i`'s class.
    pub class_of: Vec<usize>,
    /// Per class, `(lo, hi)` per internal input.
    pub w: Vec<Vec<(f64, f64)>>,
    /// Per class, its score.
    pub score: Vec<Score>,
}

/// At most this many axes of `W × D` are varied (the rest sit at their midpoints).
const MAX_AXES: usize = 10;

impl Adversary {
    /// Sets the internal-input and uncertain slots of subsystem `i` (`s`, with `w` at `w_at`
    /// and `d` at `d_at`, the noise at `noise_at` already at its mean) to the worst corner;
    /// `eval(s, out)` writes the successor.
    pub(crate) fn choose(
        &self,
        i: usize,
        s: &mut [f64],
        at: Slots,
        d_box: &[(f64, f64)],
        eval: &dyn Fn(&[f64], &mut [f64]),
        buf: &mut [f64],
    ) {
        let k = self.class_of.get(i).copied().unwrap_or(0);
        let (Some(w), Some(score)) = (self.w.get(k), self.score.get(k)) else {
            return;
        };
        let axes: Vec<(usize, f64, f64)> = w
            .iter()
            .enumerate()
            .map(|(j, r)| (at.w + j, r.0, r.1))
            .chain(d_box.iter().enumerate().map(|(j, r)| (at.d + j, r.0, r.1)))
            .collect();
        for &(slot, lo, hi) in &axes {
            s[slot] = crate::midpoint(lo, hi);
        }
        let n = axes.len().min(MAX_AXES);
        let mut best = (f64::NEG_INFINITY, 0u32);
        for mask in 0..(1u32 << n) {
            for (j, &(slot, lo, hi)) in axes.iter().enumerate().take(n) {
                s[slot] = if mask & (1 << j) != 0 { hi } else { lo };
            }
            eval(s, buf);
            let v = score.of(buf);
            if v > best.0 || !v.is_finite() {
                best = (v, mask);
                if !v.is_finite() {
                    break;
                }
            }
        }
        for (j, &(slot, lo, hi)) in axes.iter().enumerate().take(n) {
            s[slot] = if best.1 & (1 << j) != 0 { hi } else { lo };
        }
    }
}

/// Where one subsystem's internal inputs and uncertain parameters sit in its slot array.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Slots {
    /// First internal input.
    pub w: usize,
    /// First uncertain parameter.
    pub d: usize,
}
