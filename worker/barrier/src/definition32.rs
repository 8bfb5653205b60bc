//! Definition 3.2 (control sub-barrier certificate) in its additive SOS form, Lemma 6.1's
//! sos1–sos4, listed once: every condition with its name, the set it is imposed on and the
//! expression it requires to be `≥ 0`, built from the certificate's pieces.
//!
//! - sos1 `B − α‖h‖² ≥ 0` on the decrease domain (`B ≥ 0` on `X`, and the output bound),
//! - sos2 `η − B ≥ 0` on `X0`,
//! - sos3 `B − β ≥ 0` on `Xu`,
//! - sos4 `κ̄B + ρ̄‖w‖²/p + c̄ − E[B(f(x, u, w, d, ς))] ≥ 0` on the decrease domain × `W` × `D`
//!   (the sum form of `E[B⁺] ≤ max{κB, ρ‖w‖², c}`, see [`crate::sum_to_max`]),
//! - `u ∈ U`: `K_j − lo_j ≥ 0` and `hi_j − K_j ≥ 0` on the decrease domain.
//!
//! The back-ends render this list: Lemma 6.1's SOS program ([`crate::lemma61`], unit
//! coordinates, `B` and the constants decision variables; the input conditions are proved
//! separately), the interval verification ([`crate::verify`]), and CEGIS's tapes and pointwise
//! values ([`crate::cegis::conditions`]). Each supplies the pieces through [`Pieces`].

use crate::lemma61::indexed;
use crate::problem::{CsbcProblem, Piece};

/// Which condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `B − α‖h‖² ≥ 0`.
    Sos1,
    /// `η − B ≥ 0`.
    Sos2,
    /// `B − β ≥ 0`.
    Sos3,
    /// The decrease condition.
    Sos4,
    /// `K_j − lo_j ≥ 0`.
    InputLow(usize),
    /// `hi_j − K_j ≥ 0`.
    InputHigh(usize),
}

impl Kind {
    /// Whether this is one of the input conditions `u ∈ U`.
    pub fn is_input(self) -> bool {
        matches!(self, Kind::InputLow(_) | Kind::InputHigh(_))
    }
}

/// The family of pieces a condition is imposed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// [`CsbcProblem::decrease_domain`] (`X`, or `X \ Xu` for an `any` unsafe region).
    DecreaseDomain,
    /// [`CsbcProblem::initial`] (`X0`).
    Initial,
    /// [`CsbcProblem::unsafe_pieces`] (`Xu`).
    Unsafe,
}

/// One condition on one piece.
#[derive(Clone, Debug)]
pub struct Condition {
    /// Name (`sos1`, `sos2[1]`, `u >= 0`, …: what reports show).
    pub name: String,
    /// Which condition.
    pub kind: Kind,
    /// The family of its piece.
    pub family: Family,
    /// Index of the piece in its family.
    pub piece: usize,
    /// Whether the set is the piece × `W` × `D` (sos4) rather than the piece alone.
    pub with_w_d: bool,
}

impl Condition {
    /// The piece of the condition's family.
    pub fn piece<'a>(&self, p: &'a CsbcProblem) -> &'a Piece {
        match self.family {
            Family::DecreaseDomain => &p.decrease_domain[self.piece],
            Family::Initial => &p.initial[self.piece],
            Family::Unsafe => &p.unsafe_pieces[self.piece],
        }
    }

    /// The boxes whose product is the condition's set: the piece, then `W` and `D` for sos4.
    pub fn boxes<'a>(&self, p: &'a CsbcProblem) -> Vec<&'a Piece> {
        let mut out = vec![self.piece(p)];
        if self.with_w_d {
            out.push(&p.w_box);
            out.push(&p.d_box);
        }
        out
    }
}

/// Every condition of the problem, in the order the programs, verifiers and reports use:
/// sos1, sos2, sos3, sos4 over their pieces, then per input `lo` and `hi` per piece.
pub fn conditions(p: &CsbcProblem) -> Vec<Condition> {
    let mut out = Vec::new();
    let mut family = |kind: Kind, name: &str, family: Family, n: usize, with_w_d: bool| {
        for k in 0..n {
            out.push(Condition {
                name: indexed(name, k, n),
                kind,
                family,
                piece: k,
                with_w_d,
            });
        }
    };
    let nd = p.decrease_domain.len();
    family(Kind::Sos1, "sos1", Family::DecreaseDomain, nd, false);
    family(Kind::Sos2, "sos2", Family::Initial, p.initial.len(), false);
    family(
        Kind::Sos3,
        "sos3",
        Family::Unsafe,
        p.unsafe_pieces.len(),
        false,
    );
    family(Kind::Sos4, "sos4", Family::DecreaseDomain, nd, true);
    for (j, (u, (_, lo, hi))) in p.inputs.iter().zip(&p.u_box.bounds).enumerate() {
        for k in 0..nd {
            for (kind, name) in [
                (Kind::InputLow(j), format!("{u} >= {lo}")),
                (Kind::InputHigh(j), format!("{u} <= {hi}")),
            ] {
                out.push(Condition {
                    name: indexed(&name, k, nd),
                    kind,
                    family: Family::DecreaseDomain,
                    piece: k,
                    with_w_d: false,
                });
            }
        }
    }
    out
}

/// The pieces of a certificate in one back-end's representation (polynomials with decision
/// coefficients, polynomials, tape nodes, floats at a point).
pub trait Pieces {
    /// An expression.
    type Expr;
    /// Why a piece could not be formed.
    type Error;
    /// `B`.
    fn barrier(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `η`.
    fn eta(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `β`.
    fn beta(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `α‖h‖²`.
    fn alpha_hh(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `κ̄B`.
    fn kappa_b(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `ρ̄‖w‖²/p` (`p` the number of internal inputs, at least 1).
    fn rho_ww(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `c̄`.
    fn c_bar(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `E[B(f(x, u, w, d, ς))]` (with the controller substituted where it is fixed).
    fn expected_next(&mut self) -> Result<Self::Expr, Self::Error>;
    /// `K_j`.
    fn input(&mut self, j: usize) -> Result<Self::Expr, Self::Error>;
    /// `lo_j` of `U`.
    fn input_low(&mut self, j: usize) -> Result<Self::Expr, Self::Error>;
    /// `hi_j` of `U`.
    fn input_high(&mut self, j: usize) -> Result<Self::Expr, Self::Error>;
    /// `a + b`.
    fn add(&mut self, a: Self::Expr, b: Self::Expr) -> Self::Expr;
    /// `a − b`.
    fn sub(&mut self, a: Self::Expr, b: Self::Expr) -> Self::Expr;
}

/// The expression condition `kind` requires to be `≥ 0`. The pieces are formed in the order
/// written (a tape's node order follows it).
pub fn required<P: Pieces>(kind: Kind, pc: &mut P) -> Result<P::Expr, P::Error> {
    Ok(match kind {
        Kind::Sos1 => {
            let b = pc.barrier()?;
            let ahh = pc.alpha_hh()?;
            pc.sub(b, ahh)
        }
        Kind::Sos2 => {
            let eta = pc.eta()?;
            let b = pc.barrier()?;
            pc.sub(eta, b)
        }
        Kind::Sos3 => {
            let b = pc.barrier()?;
            let beta = pc.beta()?;
            pc.sub(b, beta)
        }
        Kind::Sos4 => {
            let eb = pc.expected_next()?;
            let kb = pc.kappa_b()?;
            let rww = pc.rho_ww()?;
            let cb = pc.c_bar()?;
            let lhs = pc.add(kb, rww);
            let lhs = pc.add(lhs, cb);
            pc.sub(lhs, eb)
        }
        Kind::InputLow(j) => {
            let k = pc.input(j)?;
            let lo = pc.input_low(j)?;
            pc.sub(k, lo)
        }
        Kind::InputHigh(j) => {
            let k = pc.input(j)?;
            let hi = pc.input_high(j)?;
            pc.sub(hi, k)
        }
    })
}
