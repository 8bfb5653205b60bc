//! The sympy export: a Python file that defines, per class, the barrier `B` (a sympy
//! expression in the state symbols, its coefficients exact rationals of the printed decimals,
//! the centring applied exactly), the controller `u` and, for a tube certificate, the invariant
//! `box`. Load it with `exec(open(FILE).read())` or import it; `certificates[k]` is class `k`
//! (0-based, as in `report.json`), `class_of[i]` the class of subsystem `i`, and `B`, `u` are
//! class 0's. For an exponential certificate `B` is `sympy.exp(q)` and `q` is given beside it.

use super::{render, Export, Form, Syntax};
use std::fmt::Write as _;

/// A Python string literal.
fn py_str(s: &str) -> String {
    format!("{:?}", s)
}

/// An exact rational of a printed `f64`.
fn rational(x: f64) -> String {
    format!("sympy.Rational({:?})", super::number(x))
}

/// The sympy text.
pub fn write(e: &Export) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# smallgain export (sympy): {}\n# case {}\n# Exact: every coefficient is the rational \
         value of the report's full-precision decimal.\nimport sympy\n",
        e.name, e.case
    );
    for (k, x) in e.states.iter().enumerate() {
        let _ = writeln!(s, "x{k} = sympy.Symbol({}, real=True)", py_str(x));
    }
    let syms: Vec<String> = (0..e.states.len()).map(|k| format!("x{k}")).collect();
    let _ = writeln!(s, "states = [{}]", syms.join(", "));
    let _ = writeln!(
        s,
        "inputs = [{}]\n# class_of[i]: the class of subsystem i\nclass_of = [{}]\ncertificates = {{}}\n",
        e.inputs
            .iter()
            .map(|i| py_str(i))
            .collect::<Vec<_>>()
            .join(", "),
        e.class_of
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let pow = |v: &str, n: u32| format!("{v}**{n}");
    let num = |x: f64| rational(x);
    let xvar = |i: usize| format!("x{i}");
    for (k, c) in e.classes.iter().enumerate() {
        let c = match c {
            Ok(c) => c,
            Err((_, why)) => {
                let _ = writeln!(
                    s,
                    "certificates[{k}] = {{'form': 'none', 'missing': {}}}\n",
                    py_str(why)
                );
                continue;
            }
        };
        let _ = writeln!(
            s,
            "# class {k}: form {}, {} member(s)",
            c.form.word(),
            c.members
        );
        for (i, a) in c.centring.iter().enumerate() {
            let _ = writeln!(
                s,
                "z{k}_{i} = (x{i} - {}) / {}",
                rational(a.centre),
                rational(a.half_width)
            );
        }
        let zvar = |i: usize| {
            if c.centring.is_empty() {
                format!("x{i}")
            } else {
                format!("z{k}_{i}")
            }
        };
        let zsyntax = Syntax {
            var: &zvar,
            pow: &pow,
            mul: "*",
            num: &num,
        };
        let xsyntax = zsyntax.with_var(&xvar);
        let q = match &c.barrier {
            Some(p) if c.form == Form::Exp => render(p, &e.states, &zsyntax),
            _ => "None".into(),
        };
        let b = match &c.barrier {
            Some(_) if c.form == Form::Exp => "sympy.exp(_q)".into(),
            Some(p) => render(p, &e.states, &zsyntax),
            None => "None".into(),
        };
        let _ = writeln!(s, "_q = {q}");
        let u = c.controller_text_in(&e.states, &xsyntax);
        let bx = match &c.tube {
            Some(t) => format!(
                "{{{}}}",
                t.iter()
                    .map(|(n, lo, hi)| format!(
                        "{}: ({}, {})",
                        py_str(n),
                        rational(*lo),
                        rational(*hi)
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => "None".into(),
        };
        let (eta, beta) = if c.form == Form::Tube {
            ("None".to_string(), "None".to_string())
        } else {
            (rational(c.eta_beta.0), rational(c.eta_beta.1))
        };
        let _ = writeln!(
            s,
            "certificates[{k}] = {{'form': {}, 'B': {b}, 'q': _q, 'u': [{}], 'box': {bx}, 'eta': {eta}, 'beta': {beta}}}\n",
            py_str(c.form.word()),
            u.join(", ")
        );
    }
    s.push_str(
        "_first = certificates.get(0, {})\nB = _first.get('B')\nu = _first.get('u')\nbox = _first.get('box')\n",
    );
    s
}
