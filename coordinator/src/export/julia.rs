//! The Julia export: a script that, after `using DynamicPolynomials`, declares the state
//! variables with `@polyvar` and defines per class `k` (**1-based** as Julia counts: class `k`
//! is `report.json`'s class `k − 1`):
//! - `barrier_k(v)`: the barrier as proved at the state vector `v` (a number); for a
//!   polynomial certificate `B_k` is the polynomial (the centring applied), for an exponential
//!   one `q_k` is the exponent polynomial and `B_k(v) = exp(q_k(v))` a function (`exp` of a
//!   polynomial is not defined); `nothing` for a tube;
//! - `u_k` (a vector of polynomials) and `controller_k(v)` (its value);
//! - for a tube, `box_k` and `in_box_k(v)`.
//!
//! `class_of[i]` is the class of subsystem `i` (both 1-based); `barrier(k, v)`,
//! `controller(k, v)` dispatch on the class. `include` it as it is.

use super::{render, ClassCertificate, Export, Form, Syntax};
use std::fmt::Write as _;

fn class_of(e: &Export) -> String {
    let lines: Vec<String> = e
        .class_of
        .chunks(20)
        .map(|c| {
            c.iter()
                .map(|v| (v + 1).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    format!("class_of = [{}]\n", lines.join(",\n    "))
}

/// Class `k`'s (1-based) definitions.
fn class_text(s: &mut String, e: &Export, k: usize, c: &ClassCertificate) {
    let num = |x: f64| super::number(x);
    let pow = |v: &str, n: u32| format!("{v}^{n}");
    let xvar = |i: usize| e.states[i].clone();
    let zvar = |i: usize| format!("z{k}_{}", i + 1);
    let xs = Syntax {
        var: &xvar,
        pow: &pow,
        mul: "*",
        num: &num,
    };
    let zs = xs.with_var(&zvar);
    let _ = writeln!(
        s,
        "# class {k}: form {}, {} member(s)",
        c.form.word(),
        c.members
    );
    if let Some(p) = &c.barrier {
        for (i, a) in c.centring.iter().enumerate() {
            let _ = writeln!(
                s,
                "z{k}_{} = ({} - {}) / {}",
                i + 1,
                e.states[i],
                num(a.centre),
                num(a.half_width)
            );
        }
        let syntax = if c.centring.is_empty() { xs } else { zs };
        let text = render(p, &e.states, &syntax);
        if c.form == Form::Exp {
            let _ = writeln!(
                s,
                "q_{k} = {text}\n# B = exp(q): a function of the state vector\nB_{k}(v) = exp(_at(q_{k}, v))\nbarrier_{k}(v) = B_{k}(v)"
            );
        } else {
            let _ = writeln!(s, "B_{k} = {text}\nbarrier_{k}(v) = _at(B_{k}, v)");
        }
    } else {
        let _ = writeln!(s, "B_{k} = nothing\nbarrier_{k}(v) = NaN");
    }
    let u = c.controller_text_in(&e.states, &xs);
    let _ = writeln!(
        s,
        "u_{k} = [{}]\ncontroller_{k}(v) = [_at(p, v) for p in u_{k}]",
        u.join(", ")
    );
    if let Some(t) = &c.tube {
        let b: Vec<String> = t
            .iter()
            .map(|(n, lo, hi)| format!("{n:?} => ({}, {})", num(*lo), num(*hi)))
            .collect();
        let conds: Vec<String> = t
            .iter()
            .enumerate()
            .map(|(i, (_, lo, hi))| format!("{} <= v[{}] <= {}", num(*lo), i + 1, num(*hi)))
            .collect();
        let _ = writeln!(
            s,
            "box_{k} = Dict({})\nin_box_{k}(v) = {}",
            b.join(", "),
            conds.join(" && ")
        );
    }
}

/// The Julia text.
pub fn write(e: &Export) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# smallgain export (Julia, DynamicPolynomials): {}\n# case {}\n# Classes are 1-based: \
         class k is report.json's class k-1; class_of[i] is the class of subsystem i.\nusing DynamicPolynomials\n",
        e.name.replace('\n', " "),
        e.case.replace('\n', " ")
    );
    let _ = writeln!(s, "@polyvar {}", e.states.join(" "));
    let _ = writeln!(s, "states = [{}]", e.states.join(", "));
    let _ = writeln!(
        s,
        "inputs = [{}]",
        e.inputs
            .iter()
            .map(|i| format!("{i:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s.push_str(&class_of(e));
    s.push_str(
        "# A polynomial (or a constant) at the state vector v.\n_at(p, v) = p isa Number ? float(p) : float(p(states => v))\n\n",
    );
    let mut defined = Vec::new();
    for (i, c) in e.classes.iter().enumerate() {
        let k = i + 1;
        match c {
            Ok(c) => {
                class_text(&mut s, e, k, c);
                defined.push(k);
            }
            Err((_, why)) => {
                let _ = writeln!(
                    s,
                    "# class {k}: {}\nB_{k} = nothing\nu_{k} = nothing",
                    why.replace('\n', " ")
                );
            }
        }
        s.push('\n');
    }
    let dispatch = |what: &str| {
        let arms: Vec<String> = defined
            .iter()
            .map(|k| format!("k == {k} ? {what}_{k}(v)"))
            .collect();
        format!(
            "{what}(k, v) = {}error(\"class $k has no certificate\")\n",
            arms.iter().map(|a| format!("{a} : ")).collect::<String>()
        )
    };
    s.push_str(&dispatch("barrier"));
    s.push_str(&dispatch("controller"));
    s
}
