//! `cargo bench -p smallgain-sos`: the quartic γ-maximisation and the room reference program,
//! each timed end to end (model build + compile + Clarabel solve + post-check).
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use smallgain_poly::{AffExpr, Poly, PolyAff, Var};
use smallgain_sos::{SolverOptions, SosProgram};

#[allow(dead_code)] // the bench reads only the program
#[path = "../tests/common/room.rs"]
mod room;

fn quartic_gamma() -> f64 {
    let x = Poly::var(Var::new("x"));
    let p = &(&(&x.pow(4) + &x.pow(3).scale(2.0)) + &(&x.pow(2).scale(3.0) + &x.scale(2.0)))
        + &Poly::constant(1.0);
    let mut prog = SosProgram::new();
    let gamma = prog.new_free();
    prog.add_sos("q", &(&p.to_aff() - &PolyAff::constant(gamma.clone())), 0.0);
    prog.minimize(AffExpr::from_terms(
        0.0,
        gamma.terms().iter().map(|&(z, k)| (z, -k)),
    ));
    let sol = prog.solve(&SolverOptions::default()).expect("solves");
    assert!(sol.is_verified());
    sol.value(&gamma)
}

fn room_program() -> f64 {
    let r = room::build();
    let sol = r.prog.solve(&SolverOptions::default()).expect("solves");
    assert!(sol.is_verified());
    sol.objective
}

fn benches(c: &mut Criterion) {
    c.bench_function("quartic_gamma", |b| b.iter(quartic_gamma));
    c.bench_function("room_reference_program", |b| b.iter(room_program));
}

criterion_group!(group, benches);
criterion_main!(group);
