//! Symbols and expressions: declarations, roles, dynamics entries.

use super::*;

#[test]
fn undeclared_symbol_in_dynamics_is_named_and_located() {
    let text = edit("a*x + u", "a*x + u + zeta");
    let line = line_of(BASE, "x = \"a*x");
    let e = check(
        &text,
        line,
        "subsystem.dynamics.x",
        &["undeclared symbol `zeta`", "states `x`"],
    );
    // Column of `zeta` inside the string on that line: `x = "` is 5 characters.
    let in_expr = "a*x + u + ".len();
    assert_eq!(e.column(), Some(5 + in_expr + 1));
    // A syntax error inside the expression points at the offending character.
    let e = check(
        &edit("a*x + u", "a*x + * u"),
        line,
        "subsystem.dynamics.x",
        &["cannot parse"],
    );
    assert_eq!(e.column(), Some(5 + "a*x + ".len() + 1));
    // With an escape in the string the position inside cannot be mapped: the column
    // within the expression is named instead.
    let e = check(
        &edit("a*x + u", "a\\u002Ax + zeta"),
        line,
        "subsystem.dynamics.x",
        &["`zeta`", "column 7 of the expression"],
    );
    assert_eq!(e.column(), Some(5));
}

#[test]
fn symbol_roles() {
    check(
        &edit("inputs = [\"u\"]", "inputs = [\"u\", \"a\"]"),
        line_of(BASE, "parameters"),
        "subsystem.parameters.a",
        &["`a` is already declared as an external input (line 9)"],
    );
    check(
        &edit("inputs = [\"u\"]", "inputs = [\"u\", \"x\"]"),
        line_of(BASE, "inputs"),
        "subsystem.inputs[1]",
        &["`x` is already declared as a state (line 8)"],
    );
    check(
        &edit("states = [\"x\"]", "states = [\"x\", \"x\"]"),
        8,
        "subsystem.states[1]",
        &["declared twice"],
    );
    check(
        &edit("states = [\"x\"]", "states = [\"2x\"]"),
        8,
        "subsystem.states[0]",
        &["invalid name"],
    );
    check(
        &edit("states = [\"x\"]", "states = [\"sin\"]"),
        8,
        "subsystem.states[0]",
        &["reserved name"],
    );
    // Outputs may use only states and parameters.
    check(
        &edit("outputs = [\"x\"]", "outputs = [\"x + u\"]"),
        line_of(BASE, "outputs"),
        "subsystem.outputs[0]",
        &["`u` is an external input", "only states and parameters"],
    );
}

#[test]
fn dynamics_entries() {
    let line = line_of(BASE, "x = \"a*x");
    check(
        &edit(
            "x = \"a*x + u + 0.1*(w1 + w2) + s\"",
            "x = \"a*x\"\nu = \"x\"",
        ),
        line + 1,
        "subsystem.dynamics.u",
        &["`u` is an external input, not a state"],
    );
    check(
        &edit("x = \"a*x + u + 0.1*(w1 + w2) + s\"", "y = \"x\""),
        line,
        "subsystem.dynamics.y",
        &["`y` is not a state"],
    );
    let two = edit("states = [\"x\"]", "states = [\"x\", \"y\"]")
        .replace(
            "state = { x = [0, 10] }",
            "state = { x = [0, 10], y = [0, 1] }",
        )
        .replace("[4, 5] }", "[4, 5], y = [0, 1] }")
        .replace("[0, 1] }, quantifier", "[0, 1], y = [0, 1] }, quantifier");
    check(
        &two,
        line_of(&two, "[subsystem.dynamics]"),
        "subsystem.dynamics.y",
        &["missing the dynamics of state `y`"],
    );
    check(
        &edit("a*x + u", "a*x + (u"),
        line,
        "subsystem.dynamics.x",
        &["`)`"],
    );
    check(
        &edit("\"a*x + u + 0.1*(w1 + w2) + s\"", "3"),
        line,
        "subsystem.dynamics.x",
        &["expected the dynamics as a string"],
    );
}
