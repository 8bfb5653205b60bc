//! Where the room reference program's time goes: `cargo run --release -p smallgain-sos --example room_timing`.
#[path = "../tests/common/room.rs"]
mod room;
use smallgain_sos::{solver, SolverOptions};
use std::time::Instant;

fn main() {
    let n = 200;
    let methods = ["qdldl", "faer"];
    for m in methods {
        let opts = SolverOptions {
            direct_solve_method: m.to_string(),
            ..Default::default()
        };
        let (mut tb, mut tc, mut ts, mut tp) = (0.0, 0.0, 0.0, 0.0);
        let mut iters = 0;
        for _ in 0..n {
            let t0 = Instant::now();
            let r = room::build();
            let t1 = Instant::now();
            let cp = r.prog.to_conic();
            let t2 = Instant::now();
            let raw = solver::clarabel::solve(&cp, &opts).expect("solve");
            let t3 = Instant::now();
            if tb == 0.0 {
                eprintln!("clarabel solve_time {:.3} ms", raw.solve_seconds * 1e3);
            }
            let sol = r.prog.solve(&opts).expect("solve");
            let chk = sol.check;
            let t4 = Instant::now();
            assert!(chk.passes(&Default::default()));
            iters = raw.iterations;
            tb += (t1 - t0).as_secs_f64();
            tc += (t2 - t1).as_secs_f64();
            ts += (t3 - t2).as_secs_f64();
            tp += (t4 - t3).as_secs_f64();
        }
        let k = 1e3 / n as f64;
        println!("{m}: build {:.3} ms, compile {:.3} ms, solve {:.3} ms ({iters} it), postcheck {:.3} ms; vars {} rows {}",
            tb * k, tc * k, ts * k, tp * k, room::build().prog.num_vars(), room::build().prog.to_conic().m());
    }
}
