//! The C export: a self-contained C99 source with, per class `k`,
//! `double smallgain_barrier_k(const double x[])` (the barrier in user units, the centring
//! applied; absent for a tube), `void smallgain_controller_k(const double x[], double u[])`
//! and, for a tube certificate, `int smallgain_in_tube_k(const double x[])`; plus dispatchers
//! `smallgain_barrier(int cls, …)` and `smallgain_controller(int cls, …)`, and the subsystem →
//! class map `smallgain_class_of(int i)` (`-1` outside `0..SMALLGAIN_SUBSYSTEMS`). An
//! exponential certificate's `smallgain_barrier_k` is `exp(q)`. `x[i]` is the case's
//! `i`-th state. Coefficients are the shortest decimals that read back as the same `double`;
//! powers are repeated products (no `pow`; libm only for an exponential barrier's `exp`, then
//! `<math.h>` is included: link with `-lm`).

use super::{render, Export, Syntax};
use std::fmt::Write as _;

fn product(v: &str, n: u32) -> String {
    vec![v; n as usize].join("*")
}

/// `smallgain_class_of(i)`: the class of subsystem `i`, from a table.
fn class_map(s: &mut String, e: &Export) {
    let rows: Vec<String> = e
        .class_of
        .chunks(20)
        .map(|c| {
            c.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    let _ = writeln!(
        s,
        "/* The class of subsystem i (0-based); -1 when i is not a subsystem. */
int smallgain_class_of(int i) {{
    static const int class_of[{}] = {{
        {}
    }};
    return i >= 0 && i < {} ? class_of[i] : -1;
}}
",
        e.class_of.len().max(1),
        if rows.is_empty() {
            "0".to_string()
        } else {
            rows.join(
                ",
        ",
            )
        },
        e.class_of.len()
    );
}

/// The C text.
pub fn write(e: &Export) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* smallgain export (C99): {} */\n/* case {} */\n/* states: {} */\n/* inputs: {} */\n",
        e.name.replace("*/", "* /"),
        e.case.replace("*/", "* /"),
        e.states
            .iter()
            .enumerate()
            .map(|(i, x)| format!("x[{i}] = {x}"))
            .collect::<Vec<_>>()
            .join(", "),
        e.inputs
            .iter()
            .enumerate()
            .map(|(i, u)| format!("u[{i}] = {u}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if e.classes
        .iter()
        .any(|c| c.as_ref().is_ok_and(|c| c.form == super::Form::Exp))
    {
        s.push_str("#include <math.h> /* exp: link with -lm */\n\n");
    }
    let _ = writeln!(
        s,
        "#define SMALLGAIN_STATES {}\n#define SMALLGAIN_INPUTS {}\n#define SMALLGAIN_CLASSES {}\n#define SMALLGAIN_SUBSYSTEMS {}\n",
        e.states.len(),
        e.inputs.len(),
        e.classes.len(),
        e.class_of.len()
    );
    class_map(&mut s, e);
    let num = |x: f64| super::number(x);
    let xvar = |i: usize| format!("x[{i}]");
    let zvar = |i: usize| format!("z{i}");
    let xs = Syntax {
        var: &xvar,
        pow: &product,
        mul: "*",
        num: &num,
    };
    let zs = xs.with_var(&zvar);
    let mut barrier = Vec::new();
    let mut controller = Vec::new();
    for (k, c) in e.classes.iter().enumerate() {
        let c = match c {
            Ok(c) => c,
            Err((_, why)) => {
                let _ = writeln!(s, "/* class {k}: {} */\n", why.replace("*/", "* /"));
                continue;
            }
        };
        let _ = writeln!(
            s,
            "/* class {k}: form {}, {} member(s) */",
            c.form.word(),
            c.members
        );
        if let Some(p) = &c.barrier {
            let _ = writeln!(s, "double smallgain_barrier_{k}(const double x[]) {{");
            if c.centring.is_empty() {
                let _ = writeln!(
                    s,
                    "    return {};\n}}\n",
                    c.barrier_expr(render(p, &e.states, &xs), "exp")
                );
            } else {
                for (i, a) in c.centring.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "    const double z{i} = (x[{i}] - {}) / {};",
                        num(a.centre),
                        num(a.half_width)
                    );
                }
                let _ = writeln!(
                    s,
                    "    return {};\n}}\n",
                    c.barrier_expr(render(p, &e.states, &zs), "exp")
                );
            }
            barrier.push(k);
        }
        let _ = writeln!(
            s,
            "void smallgain_controller_{k}(const double x[], double u[]) {{"
        );
        for (j, p) in c.controller.iter().enumerate() {
            let _ = writeln!(s, "    u[{j}] = {};", render(p, &e.states, &xs));
        }
        let _ = writeln!(s, "    (void)x;\n}}\n");
        controller.push(k);
        if let Some(t) = &c.tube {
            let _ = writeln!(
                s,
                "int smallgain_in_tube_{k}(const double x[]) {{\n    return 1"
            );
            for (i, (_, lo, hi)) in t.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "        && x[{i}] >= {} && x[{i}] <= {}",
                    num(*lo),
                    num(*hi)
                );
            }
            let _ = writeln!(s, "        ;\n}}\n");
        }
    }
    let _ = writeln!(
        s,
        "/* B(x) of class cls; NaN (0.0/0.0) when the class has no barrier. */\ndouble smallgain_barrier(int cls, const double x[]) {{\n    switch (cls) {{"
    );
    for k in &barrier {
        let _ = writeln!(s, "    case {k}: return smallgain_barrier_{k}(x);");
    }
    let _ = writeln!(
        s,
        "    default: (void)x; return 0.0 / 0.0;\n    }}\n}}\n\n/* u(x) of class cls; returns 0, or -1 when the class has no controller. */\nint smallgain_controller(int cls, const double x[], double u[]) {{\n    switch (cls) {{"
    );
    for k in &controller {
        let _ = writeln!(s, "    case {k}: smallgain_controller_{k}(x, u); return 0;");
    }
    let _ = writeln!(s, "    default: (void)x; (void)u; return -1;\n    }}\n}}");
    s
}
