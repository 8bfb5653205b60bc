//! The room reference SOS program of `../shared/notes/rust-stack.md`, written with the plain
//! SOS API (no barrier layer): one room of the paper's circular building with the paper's fixed
//! controller ν = −0.012 T + 0.8, β = 1, κ̄ = 0.99, ρ̄ ≤ α, margin 1e-6, objective η + 10 c̄,
//! degree-2 B, constant multipliers for sos1–sos3, degree-2 multipliers (degree-1 Gram bases)
//! for sos4. Every indeterminate is scaled from [1, 50] to [−1, 1].

use smallgain_poly::{
    expectation, AffExpr, BoxScaling, Distribution, Monomial, Poly, PolyAff, Var,
};
use smallgain_sos::{BasicSet, Multipliers, SetUnion, SosProgram};
use std::collections::HashMap;

/// The program and the handles a test needs.
pub struct Room {
    pub prog: SosProgram,
    pub eta: AffExpr,
    pub c_bar: AffExpr,
    pub b: PolyAff,
    pub scaling: BoxScaling,
    pub t: Var,
}

pub fn build() -> Room {
    let (eps, iota, mu, th, te) = (0.005, 0.06, 0.145, 45.0, -15.0);
    let t = Var::new("T");
    let w1 = Var::new("w1");
    let w2 = Var::new("w2");
    let s = Var::new("s");
    let (lo, hi) = (1.0, 50.0);
    let scaling = BoxScaling::new()
        .with(t, lo, hi)
        .and_then(|sc| sc.with(w1, lo, hi))
        .and_then(|sc| sc.with(w2, lo, hi))
        .expect("valid boxes");
    let unit = |x: f64| scaling.to_unit_value(t, x);

    // Dynamics in user units, then in unit coordinates: t⁺ = (f(c + h t, …) − c)/h.
    let tp = Poly::var(t);
    let nu = &tp.scale(-0.012) + &Poly::constant(0.8);
    let f = &(&(&tp.scale(1.0 - 2.0 * eps - iota)
        + &(&nu * &(&Poly::constant(th) - &tp)).scale(mu))
        + &(&Poly::var(w1) + &Poly::var(w2)).scale(eps))
        + &(&Poly::constant(iota * te) + &Poly::var(s).scale(0.1));
    let (c, h) = scaling.get(t).expect("scaled");
    let f_unit = (&scaling.to_unit(&f) - &Poly::constant(c)).scale(1.0 / h);

    let mut prog = SosProgram::new();
    let (b, _) = prog.new_sos(&[Monomial::one(), Monomial::var(t)]);
    let eta = prog.new_nonneg();
    let c_bar = prog.new_nonneg();
    let alpha = prog.new_nonneg();
    let rho = prog.new_nonneg();
    let (beta, kappa, margin) = (1.0, 0.99, 1e-6);

    let x_set = BasicSet::boxed(&[(t, -1.0, 1.0)]);
    let x0 = BasicSet::boxed(&[(t, unit(19.5), unit(20.0))]);
    let xu = SetUnion::new(vec![
        BasicSet::boxed(&[(t, unit(1.0), unit(17.0))]),
        BasicSet::boxed(&[(t, unit(23.0), unit(50.0))]),
    ]);
    let xww = BasicSet::boxed(&[(t, -1.0, 1.0), (w1, -1.0, 1.0), (w2, -1.0, 1.0)]);
    let user = |v: Var| &Poly::constant(c) + &Poly::var(v).scale(h);

    // sos1: B − α T² ≥ 0 on X.
    let sos1 = &b - &PolyAff::constant(alpha.clone()).mul_poly(&user(t).pow(2));
    prog.add_nonneg_on("sos1", &sos1, &x_set, Multipliers::Degree(0), margin);
    // sos2: η − B ≥ 0 on X0.
    let sos2 = &PolyAff::constant(eta.clone()) - &b;
    prog.add_nonneg_on("sos2", &sos2, &x0, Multipliers::Degree(0), margin);
    // sos3: B − β ≥ 0 on Xu (two pieces).
    let sos3 = &b - &Poly::constant(beta).to_aff();
    prog.add_nonneg_on_union("sos3", &sos3, &xu, Multipliers::Degree(0), margin);
    // sos4: κ̄ B + ρ̄ ‖w‖²/2 + c̄ − E[B(f)] ≥ 0 on X × W.
    let bf = b.compose(&HashMap::from([(t, f_unit)]));
    let ebf = expectation(&bf, &[(s, Distribution::StandardNormal)]).expect("moments");
    let wnorm = (&user(w1).pow(2) + &user(w2).pow(2)).scale(0.5);
    let sos4 = &(&(&b.scale(kappa) + &PolyAff::constant(rho.clone()).mul_poly(&wnorm))
        + &PolyAff::constant(c_bar.clone()))
        - &ebf;
    prog.add_nonneg_on("sos4", &sos4, &xww, Multipliers::Degree(2), margin);
    // ρ̄ ≤ α.
    let mut gap = alpha.clone();
    smallgain_poly::Coefficient::add_scaled(&mut gap, &rho, -1.0);
    prog.add_ge("rho <= alpha", gap);

    let mut obj = eta.clone();
    smallgain_poly::Coefficient::add_scaled(&mut obj, &c_bar, 10.0);
    prog.minimize(obj);
    Room {
        prog,
        eta,
        c_bar,
        b,
        scaling,
        t,
    }
}
