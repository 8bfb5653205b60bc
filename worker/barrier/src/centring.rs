//! The centred coordinates a polynomial certificate lives in: every state `x_k` is written as
//! `x_k = c_k + h_k·z_k` with `c_k` the centre of the box where the decrease conditions of
//! Definition 3.2 live (the decrease domain: `X \ Xu` for an `any` unsafe region, `X` for
//! `all`) and `h_k` the smallest power of two at least its half-width. On that box `|z_k| ≤ 1`,
//! so barriers of degree 10–12 keep coefficients of order one, where monomials in user units
//! reach 10⁶ and more. `h_k` is a power of two so that the maps `x ↦ z` of the sets' bounds
//! are exact in floating point wherever `x − c` is (and are rounded outward where not).
//!
//! [`centred_problem`] rewrites a problem in these coordinates (the same [`Var`] now stands for
//! `z_k`): the dynamics become `z⁺ = (f(c + h z, …) − c)/h`, the outputs, state inequalities
//! and controller `h(c + h z)`, `g(c + h z)`, `K(c + h z)`, and the boxes are mapped. The SOS
//! program is solved, the certificate printed, and the independent verification run in them.

use super::certificate::Certificate;
use super::problem::{CsbcProblem, Piece};
use serde::{Deserialize, Serialize};
use smallgain_poly::{BoxScaling, Poly, Var};

/// `x = centre + half_width·z` for one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CentredAxis {
    /// The state's name.
    pub state: String,
    /// `c`.
    pub centre: f64,
    /// `h` (a power of two).
    pub half_width: f64,
}

/// The centring of every state: the decrease domain's bounding box, half-widths rounded up to
/// powers of two. States whose box is degenerate or unbounded get `c = 0`, `h = 1`.
pub fn centring_of(p: &CsbcProblem) -> Vec<CentredAxis> {
    p.states
        .iter()
        .map(|&x| {
            let name = x.name();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for piece in &p.decrease_domain {
                if let Some(b) = piece.bounds.iter().find(|b| b.0 == name) {
                    lo = lo.min(b.1);
                    hi = hi.max(b.2);
                }
            }
            let (centre, half_width) = if lo.is_finite() && hi.is_finite() && lo < hi {
                let h = 0.5 * (hi - lo);
                (0.5 * (lo + hi), 2f64.powi(h.log2().ceil() as i32))
            } else {
                (0.0, 1.0)
            };
            CentredAxis {
                state: name,
                centre,
                half_width,
            }
        })
        .collect()
}

/// The centring as a [`BoxScaling`] (`to_unit` maps user-unit polynomials to centred ones).
pub fn scaling_of(centring: &[CentredAxis]) -> BoxScaling {
    let mut s = BoxScaling::new();
    for a in centring {
        if let Some(next) = s
            .clone()
            .with_centre(Var::new(&a.state), a.centre, a.half_width)
        {
            s = next;
        }
    }
    s
}

/// Whether `a + b` is exact in floating point (Knuth's two-sum error is zero).
fn sum_is_exact(a: f64, b: f64) -> bool {
    let s = a + b;
    let bb = s - a;
    (a - (s - bb)) + (b - bb) == 0.0
}

/// `(x − c)/h` rounded down (`up = false`) or up: exact when `x − c` is exact (`h` a power of
/// two), else moved outward by four units in the last place.
fn to_centred(x: f64, c: f64, h: f64, up: bool) -> f64 {
    if !x.is_finite() {
        return x;
    }
    let t = (x - c) / h;
    if sum_is_exact(x, -c) && (t * h == x - c) {
        return t;
    }
    let mut t = t;
    for _ in 0..4 {
        t = if up { t.next_up() } else { t.next_down() };
    }
    t
}

/// A piece in centred coordinates (outward rounded).
pub fn centred_piece(piece: &Piece, centring: &[CentredAxis]) -> Piece {
    Piece {
        bounds: piece
            .bounds
            .iter()
            .map(
                |(n, lo, hi)| match centring.iter().find(|a| &a.state == n) {
                    Some(a) => (
                        n.clone(),
                        to_centred(*lo, a.centre, a.half_width, false),
                        to_centred(*hi, a.centre, a.half_width, true),
                    ),
                    None => (n.clone(), *lo, *hi),
                },
            )
            .collect(),
    }
}

/// The problem in centred coordinates (see the module documentation). The expression
/// dynamics (`dynamics_expr`, CEGIS only) are left in user units.
pub fn centred_problem(p: &CsbcProblem, centring: &[CentredAxis]) -> CsbcProblem {
    let s = scaling_of(centring);
    let mut q = p.clone();
    q.dynamics = p
        .states
        .iter()
        .zip(&p.dynamics)
        .map(|(&x, f)| {
            let (c, h) = s.get(x).unwrap_or((0.0, 1.0));
            (&s.to_unit(f) - &Poly::constant(c)).scale(1.0 / h)
        })
        .collect();
    q.outputs = p.outputs.iter().map(|h| s.to_unit(h)).collect();
    q.state_ineqs = p.state_ineqs.iter().map(|g| s.to_unit(g)).collect();
    let map =
        |v: &[Piece]| -> Vec<Piece> { v.iter().map(|x| centred_piece(x, centring)).collect() };
    q.x_box = centred_piece(&p.x_box, centring);
    q.initial = map(&p.initial);
    q.unsafe_pieces = map(&p.unsafe_pieces);
    q.decrease_domain = map(&p.decrease_domain);
    q
}

/// A user-unit polynomial in the states (a controller) in centred coordinates.
pub fn centred_poly(k: &Poly, centring: &[CentredAxis]) -> Poly {
    scaling_of(centring).to_unit(k)
}

/// Recomputes a received certificate's centring from the problem (it is a function of the
/// problem) and its user-unit barrier from the printed centred one (the user-unit text is only
/// its rounded expansion; the centred text is what is proved). Returns whether the stored
/// centring was the problem's. A certificate without a centring is left as it is (`true`).
/// What `run`'s re-proof (which rejects on `false`) and `verify` (which reports the
/// difference as a changed claim) both do.
pub fn recompute_centring(p: &CsbcProblem, c: &mut Certificate) -> bool {
    if c.centring.is_empty() {
        return true;
    }
    let centring = centring_of(p);
    let same = c.centring == centring;
    let user = user_poly(&c.barrier_centred, &centring);
    c.barrier_text = user.to_string();
    c.barrier = user;
    c.centring = centring;
    same
}

/// A centred polynomial (a barrier) expanded in user units (rounded: for display only).
pub fn user_poly(b: &Poly, centring: &[CentredAxis]) -> Poly {
    scaling_of(centring).to_user(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_map_exactly_or_outward() {
        let a = CentredAxis {
            state: "T".into(),
            centre: 20.0,
            half_width: 4.0,
        };
        let piece = Piece {
            bounds: vec![("T".into(), 19.5, 20.1)],
        };
        let c = centred_piece(&piece, std::slice::from_ref(&a));
        assert_eq!(c.bounds[0].1, -0.125);
        // 0.1/4 is not exact: rounded outward.
        assert!(c.bounds[0].2 >= (20.1 - 20.0) / 4.0);
        assert!(c.bounds[0].2 < 0.0251);
    }
}
