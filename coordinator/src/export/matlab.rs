//! The MATLAB export: one function file `NAME.m` with
//! `[B, u, in_box] = NAME(x, cls)`: for state vector `x` (the case's states in order) and class
//! `cls` (0-based, default 0) the barrier `B` (NaN for a tube), the controller `u` (a column,
//! one entry per input) and, for a tube certificate, whether `x` is in its invariant box (NaN
//! for a barrier). Runs in MATLAB and Octave as it is; coefficients are full-precision
//! decimals.

use super::{render, Export, Syntax};
use std::fmt::Write as _;

/// A MATLAB function name from a file stem (letters, digits, `_`; starting with a letter).
pub fn function_name(stem: &str) -> String {
    let mut n: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !n.starts_with(|c: char| c.is_ascii_alphabetic()) {
        n.insert_str(0, "f_");
    }
    n.truncate(63);
    n
}

/// The MATLAB text of function `name`.
pub fn write(e: &Export, name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "function [B, u, in_box] = {name}(x, cls)\n%{}  smallgain certificate export: {}\n% case {}\n% x: states [{}]; u: inputs [{}]; cls: class (0-based, default 0).\nif nargin < 2\n    cls = 0;\nend\nB = NaN;\nin_box = NaN;\nu = [];\nswitch cls",
        name.to_uppercase(),
        e.name,
        e.case,
        e.states.join(", "),
        e.inputs.join(", ")
    );
    let num = |x: f64| super::number(x);
    let pow = |v: &str, n: u32| format!("{v}^{n}");
    let xvar = |i: usize| format!("x({})", i + 1);
    let zvar = |i: usize| format!("z{}", i + 1);
    let xs = Syntax {
        var: &xvar,
        pow: &pow,
        mul: "*",
        num: &num,
    };
    let zs = xs.with_var(&zvar);
    for (k, c) in e.classes.iter().enumerate() {
        let _ = writeln!(s, "    case {k}");
        let c = match c {
            Ok(c) => c,
            Err((_, why)) => {
                let _ = writeln!(
                    s,
                    "        error('smallgain:noCertificate', 'class {k}: {}');",
                    why.replace('\'', "''")
                );
                continue;
            }
        };
        let _ = writeln!(
            s,
            "        % form {}, {} member(s)",
            c.form.word(),
            c.members
        );
        if let Some(p) = &c.barrier {
            if c.centring.is_empty() {
                let _ = writeln!(
                    s,
                    "        B = {};",
                    c.barrier_expr(render(p, &e.states, &xs), "exp")
                );
            } else {
                for (i, a) in c.centring.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "        z{} = (x({}) - {}) / {};",
                        i + 1,
                        i + 1,
                        num(a.centre),
                        num(a.half_width)
                    );
                }
                let _ = writeln!(
                    s,
                    "        B = {};",
                    c.barrier_expr(render(p, &e.states, &zs), "exp")
                );
            }
        }
        let u = c.controller_text_in(&e.states, &xs);
        let _ = writeln!(s, "        u = [{}];", u.join("; "));
        if let Some(t) = &c.tube {
            let cond: Vec<String> = t
                .iter()
                .enumerate()
                .map(|(i, (_, lo, hi))| {
                    format!(
                        "x({}) >= {} && x({}) <= {}",
                        i + 1,
                        num(*lo),
                        i + 1,
                        num(*hi)
                    )
                })
                .collect();
            let _ = writeln!(s, "        in_box = {};", cond.join(" && "));
        }
    }
    s.push_str("    otherwise\n        error('smallgain:class', 'no class %d', cls);\nend\nend\n");
    s
}
