//! The Julia export: a script that, after `using DynamicPolynomials`, declares the state
//! variables with `@polyvar` and defines per class `k` the barrier `B_k` (a DynamicPolynomials
//! polynomial in the states, the centring applied; `nothing` for a tube), the controller
//! `u_k` (a vector) and, for a tube, `box_k`; `B`, `u` are class 0's. `include` it as it is.

use super::{render, Export, Syntax};
use std::fmt::Write as _;

/// The Julia text.
pub fn write(e: &Export) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# smallgain export (Julia, DynamicPolynomials): {}\n# case {}\nusing DynamicPolynomials\n",
        e.name, e.case
    );
    let _ = writeln!(s, "@polyvar {}", e.states.join(" "));
    let _ = writeln!(s, "states = [{}]", e.states.join(", "));
    let _ = writeln!(
        s,
        "inputs = [{}]\n",
        e.inputs
            .iter()
            .map(|i| format!("{i:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let num = |x: f64| super::number(x);
    let pow = |v: &str, n: u32| format!("{v}^{n}");
    let xvar = |i: usize| e.states[i].clone();
    for (k, c) in e.classes.iter().enumerate() {
        let c = match c {
            Ok(c) => c,
            Err((_, why)) => {
                let _ = writeln!(s, "# class {k}: {why}\nB_{k} = nothing\nu_{k} = nothing\n");
                continue;
            }
        };
        let _ = writeln!(
            s,
            "# class {k}: form {}, {} member(s)",
            c.form.word(),
            c.members
        );
        let zvar = |i: usize| format!("z{k}_{i}");
        let xs = Syntax {
            var: &xvar,
            pow: &pow,
            mul: "*",
            num: &num,
        };
        let zs = xs.with_var(&zvar);
        match &c.barrier {
            Some(p) if c.centring.is_empty() => {
                let _ = writeln!(
                    s,
                    "B_{k} = {}",
                    c.barrier_expr(render(p, &e.states, &xs), "exp")
                );
            }
            Some(p) => {
                for (i, a) in c.centring.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "z{k}_{i} = ({} - {}) / {}",
                        e.states[i],
                        num(a.centre),
                        num(a.half_width)
                    );
                }
                let _ = writeln!(
                    s,
                    "B_{k} = {}",
                    c.barrier_expr(render(p, &e.states, &zs), "exp")
                );
            }
            None => {
                let _ = writeln!(s, "B_{k} = nothing");
            }
        }
        let u = c.controller_text_in(&e.states, &xs);
        let _ = writeln!(s, "u_{k} = [{}]", u.join(", "));
        if let Some(t) = &c.tube {
            let b: Vec<String> = t
                .iter()
                .map(|(n, lo, hi)| format!("{n:?} => ({}, {})", num(*lo), num(*hi)))
                .collect();
            let _ = writeln!(s, "box_{k} = Dict({})", b.join(", "));
        }
        s.push('\n');
    }
    if e.classes.first().is_some_and(|c| c.is_ok()) {
        s.push_str("B = B_0\nu = u_0\n");
    }
    s
}
