//! `cargo bench -p smallgain-barrier --bench csbc`: the CSBC programs, timed end to end.
//! - `room_fixed_sdp`: one Lemma 6.1 program (paper controller, κ̄ = 0.99): build + solve +
//!   post-check;
//! - `room_synthesis`: the whole default synthesis (controller search and κ̄), no verification;
//! - `kuramoto_deg8_sdp`: one Lemma 6.1 program with a degree-8 barrier.
#![allow(unused_crate_dependencies)] // a test or bench target uses only some of the package's dependencies
#![allow(missing_docs)] // criterion's macros generate undocumented items

use criterion::{criterion_group, criterion_main, Criterion};
use smallgain_barrier::lemma61::{self, ControllerForm, Lemma61Params};
use smallgain_barrier::{synthesize, CsbcProblem, SynthesisSettings};
use smallgain_model::case_file;
use smallgain_poly::{Poly, Var};
use smallgain_sos::SolverOptions;
use std::path::Path;

fn problem(file: &str) -> CsbcProblem {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let case = case_file::load(&root.join("examples").join(file)).expect("example parses");
    CsbcProblem::from_case(&case, 0).expect("problem")
}

fn one_sdp(p: &CsbcProblem, k: &Poly, degree: u32, opts: &SolverOptions) -> f64 {
    let prm = Lemma61Params {
        kappa_bar: 0.99,
        gamma_sum: 0.99 * 0.01 / 4.0,
        c_weight: p.horizon as f64,
        rho_weight: 0.0,
        barrier_degree: degree,
        multiplier_degree: None,
        margin: 1e-6,
        seed: None,
    };
    let lp = lemma61::build(p, &ControllerForm::Fixed(vec![k.clone()]), &prm);
    let sol = lp.prog.solve(opts).expect("solves");
    assert!(sol.is_verified());
    sol.objective
}

fn benches(c: &mut Criterion) {
    let opts = SolverOptions::default();
    let room = problem("room.toml");
    let t = Poly::var(Var::new("T"));
    let k_room = &t.scale(-0.012) + &Poly::constant(0.8);
    c.bench_function("room_fixed_sdp", |b| {
        b.iter(|| one_sdp(&room, &k_room, 2, &opts))
    });

    let settings = SynthesisSettings {
        verify: false,
        ..Default::default()
    };
    let mut g = c.benchmark_group("slow");
    g.sample_size(10);
    g.bench_function("room_synthesis", |b| {
        b.iter(|| synthesize(&room, &settings, Some(vec![k_room.clone()])))
    });
    let kur = problem("kuramoto-deg8.toml");
    let th = Poly::var(Var::new("theta"));
    let k_kur = &th.scale(-2.0) + &Poly::constant(3.1);
    g.bench_function("kuramoto_deg8_sdp", |b| {
        b.iter(|| one_sdp(&kur, &k_kur, 8, &opts))
    });
    let faer = SolverOptions {
        direct_solve_method: "faer".into(),
        ..Default::default()
    };
    g.bench_function("kuramoto_deg8_sdp_faer", |b| {
        b.iter(|| one_sdp(&kur, &k_kur, 8, &faer))
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
