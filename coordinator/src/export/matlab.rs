//! The MATLAB export: one function file `NAME.m` with
//! `[B, u, in_box, class_of] = NAME(x, cls)`, vectorised: `x` is one point (a vector of the
//! case's states in order) or `N` points (an `N`-by-`n` matrix, one point per row); `cls` the
//! class, **1-based** as MATLAB counts (class `k` is `report.json`'s class `k − 1`; default 1).
//! `B` (`N`-by-1) is the barrier as proved (`exp(q)` for an exponential certificate; NaN for a
//! tube), `u` (`N`-by-`m`) the controller, one column per input, `in_box` (`N`-by-1) whether
//! the point is in a tube certificate's invariant box (NaN for a barrier) and `class_of`
//! (1-by-count) the class of every subsystem (`class_of(i)`, both 1-based). Every operation is
//! elementwise (`.*`, `.^`, `./`); runs in MATLAB and Octave as it is; coefficients are
//! full-precision decimals.

use super::{render, ClassCertificate, Export, Syntax};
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

/// A MATLAB single-quoted string's body.
fn quoted(s: &str) -> String {
    s.replace('\'', "''").replace(['\n', '\r'], " ")
}

/// A row vector literal of 1-based classes, 20 per line (`...` continues a line).
fn row(values: &[usize]) -> String {
    let lines: Vec<String> = values
        .chunks(20)
        .map(|c| {
            c.iter()
                .map(|v| (v + 1).to_string())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    format!("[{}]", lines.join(" ...\n    "))
}

fn header(e: &Export, name: &str) -> String {
    let n = e.states.len();
    format!(
        "function [B, u, in_box, class_of] = {name}(x, cls)\n\
         %{}  smallgain certificate export: {}\n\
         % case {}\n\
         % x:        one point (a vector of the {n} states [{}]) or N points (N-by-{n}, one per row).\n\
         % cls:      the class, 1-based (class k is report.json's class k-1); default 1.\n\
         % B:        N-by-1, the barrier as proved (exp(q) for an exp certificate); NaN for a tube.\n\
         % u:        N-by-{}, the controller, one column per input [{}].\n\
         % in_box:   N-by-1, a tube certificate's invariant box contains x (1/0); NaN for a barrier.\n\
         % class_of: 1-by-{}, class_of(i) is the class (1-based) of subsystem i (1-based).\n\
         if nargin < 2\n    cls = 1;\nend\n\
         if size(x, 2) ~= {n} && numel(x) == {n}\n    x = reshape(x, 1, {n});\nend\n\
         if size(x, 2) ~= {n}\n    error('smallgain:dimension', 'x: expected {n} columns (the states), found %d', size(x, 2));\nend\n\
         N = size(x, 1);\n\
         class_of = {};\n\
         B = NaN(N, 1);\nin_box = NaN(N, 1);\nu = zeros(N, {});\nswitch cls",
        name.to_uppercase(),
        quoted(&e.name),
        quoted(&e.case),
        e.states.join(", "),
        e.inputs.len(),
        e.inputs.join(", "),
        e.class_of.len(),
        row(&e.class_of),
        e.inputs.len(),
    )
}

/// One class's body (after its `case` line).
fn class_body(s: &mut String, e: &Export, c: &ClassCertificate) {
    let num = |x: f64| super::number(x);
    let pow = |v: &str, n: u32| format!("{v}.^{n}");
    let xvar = |i: usize| format!("x(:, {})", i + 1);
    let zvar = |i: usize| format!("z{}", i + 1);
    let xs = Syntax {
        var: &xvar,
        pow: &pow,
        mul: ".*",
        num: &num,
    };
    let zs = xs.with_var(&zvar);
    let _ = writeln!(
        s,
        "        % form {}, {} member(s)",
        c.form.word(),
        c.members
    );
    if let Some(p) = &c.barrier {
        let syntax = if c.centring.is_empty() {
            xs
        } else {
            for (i, a) in c.centring.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "        z{} = (x(:, {}) - {}) ./ {};",
                    i + 1,
                    i + 1,
                    num(a.centre),
                    num(a.half_width)
                );
            }
            zs
        };
        let text = render(p, &e.states, &syntax);
        if c.form == super::Form::Exp {
            let _ = writeln!(s, "        q = {text};\n        B(:) = exp(q);");
        } else {
            let _ = writeln!(s, "        B(:) = {text};");
        }
    }
    for (j, u) in c.controller_text_in(&e.states, &xs).iter().enumerate() {
        let _ = writeln!(s, "        u(:, {}) = {u};", j + 1);
    }
    if let Some(t) = &c.tube {
        let cond: Vec<String> = t
            .iter()
            .enumerate()
            .map(|(i, (_, lo, hi))| {
                format!(
                    "x(:, {}) >= {} & x(:, {}) <= {}",
                    i + 1,
                    num(*lo),
                    i + 1,
                    num(*hi)
                )
            })
            .collect();
        let _ = writeln!(s, "        in_box(:) = {};", cond.join(" & "));
    }
}

/// The MATLAB text of function `name`.
pub fn write(e: &Export, name: &str) -> String {
    let mut s = header(e, name);
    s.push('\n');
    for (k, c) in e.classes.iter().enumerate() {
        let _ = writeln!(s, "    case {}", k + 1);
        match c {
            Ok(c) => class_body(&mut s, e, c),
            Err((_, why)) => {
                let _ = writeln!(
                    s,
                    "        error('smallgain:noCertificate', '%s', 'class {}: {}');",
                    k + 1,
                    quoted(why)
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "    otherwise\n        error('smallgain:class', 'no class %d (classes are 1..{})', cls);\nend\nend",
        e.classes.len()
    );
    s
}
