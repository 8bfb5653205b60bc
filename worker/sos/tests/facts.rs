//! Acceptance facts of the SOS engine: known optima, infeasibility, the room reference program.
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies

mod common;

use smallgain_poly::{AffExpr, Monomial, Poly, PolyAff, Var};
use smallgain_sos::{BasicSet, Multipliers, Outcome, SolverOptions, SosProgram, Tolerances};

fn x() -> Var {
    Var::new("x")
}
fn y() -> Var {
    Var::new("y")
}

fn quartic() -> Poly {
    let xp = Poly::var(x());
    &(&(&xp.pow(4) + &xp.pow(3).scale(2.0)) + &(&xp.pow(2).scale(3.0) + &xp.scale(2.0)))
        + &Poly::constant(1.0)
}

fn motzkin() -> Poly {
    let (xp, yp) = (Poly::var(x()), Poly::var(y()));
    &(&(&xp.pow(4) * &yp.pow(2)) + &(&xp.pow(2) * &yp.pow(4)))
        + &(&(&xp.pow(2) * &yp.pow(2)).scale(-3.0) + &Poly::constant(1.0))
}

#[test]
fn square_of_quadratic_is_sos() {
    let p = (&(&Poly::var(x()).pow(2) + &Poly::var(x())) + &Poly::constant(1.0)).pow(2);
    let mut prog = SosProgram::new();
    let r = prog.add_sos("p", &p.to_aff(), 0.0);
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert_eq!(sol.outcome(&Tolerances::default()), Outcome::Verified);
    assert_eq!(prog.sos_constraints()[r.sos].name, "p");
    assert_eq!(sol.check.sos[0].gram_size, 3);
}

#[test]
fn quartic_lower_bound_is_nine_sixteenths() {
    let mut prog = SosProgram::new();
    let gamma = prog.new_free();
    let q = &quartic().to_aff() - &PolyAff::constant(gamma.clone());
    prog.add_sos("quartic - gamma", &q, 0.0);
    prog.minimize(AffExpr::from_terms(
        0.0,
        gamma.terms().iter().map(|&(z, k)| (z, -k)),
    ));
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert!(
        sol.is_verified(),
        "{:?}",
        sol.outcome(&Tolerances::default())
    );
    let g = sol.value(&gamma);
    assert!((g - 9.0 / 16.0).abs() < 1e-6, "gamma = {g}");
}

#[test]
fn motzkin_is_not_sos() {
    let mut prog = SosProgram::new();
    prog.add_sos("motzkin", &motzkin().to_aff(), 0.0);
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert_eq!(sol.outcome(&Tolerances::default()), Outcome::Infeasible);
}

#[test]
fn motzkin_times_sum_of_squares_plus_one_is_sos() {
    let m =
        &motzkin() * &(&(&Poly::var(x()).pow(2) + &Poly::var(y()).pow(2)) + &Poly::constant(1.0));
    let mut prog = SosProgram::new();
    prog.add_sos("motzkin*(x^2+y^2+1)", &m.to_aff(), 0.0);
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert_eq!(sol.outcome(&Tolerances::default()), Outcome::Verified);
}

#[test]
fn one_minus_x_squared_on_the_unit_interval() {
    let p = (&Poly::constant(1.0) - &Poly::var(x()).pow(2)).to_aff();
    let mut prog = SosProgram::new();
    prog.add_nonneg_on(
        "1-x^2 on [-1,1]",
        &p,
        &BasicSet::boxed(&[(x(), -1.0, 1.0)]),
        Multipliers::Auto,
        0.0,
    );
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert_eq!(sol.outcome(&Tolerances::default()), Outcome::Verified);

    // …and it is false on [-2, 2]: no certificate may exist.
    let mut prog = SosProgram::new();
    prog.add_nonneg_on(
        "1-x^2 on [-2,2]",
        &p,
        &BasicSet::boxed(&[(x(), -2.0, 2.0)]),
        Multipliers::Degree(2),
        0.0,
    );
    let sol = prog.solve(&SolverOptions::default()).unwrap();
    assert_eq!(sol.outcome(&Tolerances::default()), Outcome::Infeasible);
}

#[test]
fn room_reference_program_solves_to_reference_value() {
    let room = common::room::build();
    let sol = room.prog.solve(&SolverOptions::default()).unwrap();
    let eta = sol.value(&room.eta);
    let c = sol.value(&room.c_bar);
    let obj = eta + 10.0 * c;
    assert!(
        (obj - 0.181401).abs() < 1e-4,
        "objective {obj} (eta {eta}, c {c}) status {:?}",
        sol.status
    );
    assert_eq!(
        sol.outcome(&Tolerances::default()),
        Outcome::Verified,
        "{:?}",
        sol.check
    );
    // Gram blocks as the notes describe: 10×10 and three 4×4 in sos4.
    let sos4 = sol.check.sos.iter().find(|c| c.name == "sos4").unwrap();
    assert_eq!(sos4.gram_size, 10);
    let b = room.scaling.to_user(&sol.poly(&room.b));
    assert!(b.degree() == 2);
    let _ = Monomial::var(room.t);
}
