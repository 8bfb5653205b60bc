//! The functions expressions may call (`sin`, `cos`, `exp`, `tanh`, `sqrt`, `abs`,
//! `sat(x, lo, hi)`): names, arity, point values, rigorous interval enclosures (from
//! [`crate::enclosure`]) and enclosures of their (generalized) partial derivatives for the
//! mean-value forms of the tape verifier.

use crate::enclosure;
use inari::Interval;
use std::fmt;

/// A function that may be called in expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `exp`.
    Exp,
    /// `tanh`.
    Tanh,
    /// `sqrt` (defined for arguments ≥ 0).
    Sqrt,
    /// `abs`.
    Abs,
    /// `sat(x, lo, hi) = min(max(x, lo), hi)`: `x` clipped to `[lo, hi]`.
    Sat,
}

impl Func {
    /// Every function, in the order error messages list them.
    pub const ALL: [Func; 7] = [
        Func::Sin,
        Func::Cos,
        Func::Exp,
        Func::Tanh,
        Func::Sqrt,
        Func::Abs,
        Func::Sat,
    ];

    /// The name used in text.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Exp => "exp",
            Func::Tanh => "tanh",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sat => "sat",
        }
    }

    /// How the arguments are written, for messages (`x` or `x, lo, hi`).
    pub fn signature(self) -> &'static str {
        match self {
            Func::Sat => "x, lo, hi",
            _ => "x",
        }
    }

    /// The number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Func::Sat => 3,
            _ => 1,
        }
    }

    /// The function called `name`, if any.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Value at a point (the platform's `f64` functions, accurate to within one ulp); `args`
    /// has [`Func::arity`] entries (a missing one reads as NaN). `sqrt` of a negative number
    /// is NaN.
    pub fn apply(self, args: &[f64]) -> f64 {
        let a = |i: usize| args.get(i).copied().unwrap_or(f64::NAN);
        match self {
            Func::Sin => a(0).sin(),
            Func::Cos => a(0).cos(),
            Func::Exp => a(0).exp(),
            Func::Tanh => a(0).tanh(),
            Func::Sqrt => a(0).sqrt(),
            Func::Abs => a(0).abs(),
            Func::Sat => a(0).max(a(1)).min(a(2)),
        }
    }

    /// Rigorous enclosure of the image of the box `args` (a few ulps wide on narrow
    /// arguments; `sqrt` of an interval reaching below 0 is the whole line).
    pub fn apply_interval(self, args: &[Interval]) -> Interval {
        let a = |i: usize| args.get(i).copied().unwrap_or(Interval::ENTIRE);
        match self {
            Func::Sin => enclosure::sin(a(0)),
            Func::Cos => enclosure::cos(a(0)),
            Func::Exp => enclosure::exp(a(0)),
            Func::Tanh => enclosure::tanh(a(0)),
            Func::Sqrt => enclosure::sqrt(a(0)),
            Func::Abs => enclosure::abs(a(0)),
            Func::Sat => enclosure::sat(a(0), a(1), a(2)),
        }
    }

    /// Enclosures of the partial derivatives over the box `args`, one per argument. Where
    /// the function is not differentiable (`abs` at 0, `sat` at its corners) it is the hull
    /// of the one-sided derivatives (Clarke's generalized gradient, for which the mean-value
    /// inclusion `f(y) − f(x) ∈ ∂f(box)·(y − x)` still holds, these functions being
    /// Lipschitz); `sqrt`'s is unbounded at 0.
    pub fn partials_interval(self, args: &[Interval]) -> Vec<Interval> {
        let a = |i: usize| args.get(i).copied().unwrap_or(Interval::ENTIRE);
        let one = enclosure::point(1.0);
        let zero = enclosure::point(0.0);
        let unit01 = Interval::try_from((0.0, 1.0)).unwrap_or(Interval::ENTIRE);
        // The derivative of max(x, c) in x: 1 above, 0 below, [0, 1] where they may meet.
        let step = |x: Interval, c: Interval| {
            if x.inf() > c.sup() {
                one
            } else if x.sup() < c.inf() {
                zero
            } else {
                unit01
            }
        };
        match self {
            Func::Sin => vec![enclosure::cos(a(0))],
            Func::Cos => vec![-enclosure::sin(a(0))],
            Func::Exp => vec![enclosure::exp(a(0))],
            Func::Tanh => {
                let t = enclosure::tanh(a(0));
                vec![(one - t.sqr()).intersection(unit01)]
            }
            Func::Sqrt => {
                let r = enclosure::sqrt(a(0));
                if r.inf() > 0.0 {
                    vec![one / (enclosure::point(2.0) * r)]
                } else {
                    vec![Interval::ENTIRE]
                }
            }
            Func::Abs => {
                let x = a(0);
                vec![if x.inf() > 0.0 {
                    one
                } else if x.sup() < 0.0 {
                    -one
                } else {
                    Interval::try_from((-1.0, 1.0)).unwrap_or(Interval::ENTIRE)
                }]
            }
            Func::Sat => {
                // sat = min(m, hi) with m = max(x, lo): ∂/∂x = s_hi·s_lo, ∂/∂lo = s_hi·(1 − s_lo),
                // ∂/∂hi = 1 − s_hi, where s_lo = step(x, lo) and s_hi = 1 − step(m, hi).
                let (x, lo, hi) = (a(0), a(1), a(2));
                let s_lo = step(x, lo);
                let m = x.max(lo);
                let s_hi = one - step(m, hi);
                vec![s_hi * s_lo, s_hi * (one - s_lo), one - s_hi]
            }
        }
    }
}

impl fmt::Display for Func {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
