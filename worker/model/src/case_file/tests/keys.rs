//! The located-TOML layer: unknown keys, wrong types, missing keys, intervals.

use super::*;

#[test]
fn unknown_keys_everywhere() {
    check(
        &edit("name = \"base\"", "name = \"base\"\ncolour = 1"),
        2,
        "colour",
        &["unknown key at the top level", "`subsystem`"],
    );
    check(
        &edit("count = 3", "count = 3\nsize = 3"),
        5,
        "network.size",
        &["unknown key in `network`"],
    );
    check(
        &edit("states = [\"x\"]", "states = [\"x\"]\nstate = [\"y\"]"),
        9,
        "subsystem.state",
        &["did you mean `states`?"],
    );
    check(
        &edit(
            "p0 = { box = { x = [4, 5] } }",
            "p0 = { box = { x = [4, 5] }, quantifer = \"all\" }",
        ),
        line_of(BASE, "p0 ="),
        "regions.p0.quantifer",
        &["did you mean `quantifier`?"],
    );
    check(
        &edit("barrier_degree = 2", "barrier_degree = 2\nbarier = 3"),
        line_of(BASE, "barrier_degree") + 1,
        "synthesis.barier",
        &["unknown key"],
    );
    check(
        &edit("input = { u", "inputs = { u"),
        line_of(BASE, "input = {"),
        "subsystem.sets.inputs",
        &["did you mean `input`?"],
    );
    check(
        &edit("initial = \"p0\"", "initial = \"p0\"\nstart = \"p0\""),
        line_of(BASE, "initial") + 1,
        "safety.start",
        &["unknown key"],
    );
}

#[test]
fn wrong_types_and_missing_keys() {
    check(
        &edit("count = 3", "count = \"3\""),
        4,
        "network.count",
        &["found the string \"3\""],
    );
    check(
        &edit("count = 3", "count = 3.0"),
        4,
        "network.count",
        &["found the float 3"],
    );
    check(
        &edit("states = [\"x\"]", "states = \"x\""),
        8,
        "subsystem.states",
        &["expected an array of states names"],
    );
    check(
        &edit(
            "parameters = { a = 0.5, b = 2.0 }",
            "parameters = { a = \"0.5\", b = 2.0 }",
        ),
        11,
        "subsystem.parameters.a",
        &["expected a number"],
    );
    check(
        &edit("name = \"base\"\n", ""),
        1,
        "name",
        &["missing required key"],
    );
    check(
        &edit("horizon = 5\n", ""),
        line_of(BASE, "[safety]"),
        "safety.horizon",
        &["missing required key in `safety`"],
    );
    check(
        &edit(
            "[subsystem.dynamics]\nx = \"a*x + u + 0.1*(w1 + w2) + s\"\n",
            "",
        ),
        line_of(BASE, "[subsystem]"),
        "subsystem.dynamics",
        &["missing required key"],
    );
    check(
        &edit("horizon = 5", "horizon = true"),
        line_of(BASE, "horizon"),
        "safety.horizon",
        &["found the boolean true"],
    );
}

#[test]
fn intervals() {
    let line = line_of(BASE, "state = {");
    let e = check(
        &edit("x = [0, 10]", "x = [5, 1]"),
        line,
        "subsystem.sets.state.x",
        &["empty interval [5, 1]", "lo <= hi"],
    );
    assert_eq!(e.column(), Some(15));
    check(
        &edit("x = [0, 10]", "x = [0, 1, 2]"),
        line,
        "subsystem.sets.state.x",
        &["an array of 3 element(s)"],
    );
    check(
        &edit("x = [0, 10]", "x = []"),
        line,
        "subsystem.sets.state.x",
        &["interval"],
    );
    check(
        &edit("x = [0, 10]", "x = 3"),
        line,
        "subsystem.sets.state.x",
        &["found the integer 3"],
    );
    check(
        &edit("x = [0, 10]", "x = [0, nan]"),
        line,
        "subsystem.sets.state.x[1]",
        &["a finite number", "NaN"],
    );
    check(
        &edit("x = [0, 10]", "x = [-inf, 1]"),
        line,
        "subsystem.sets.state.x[0]",
        &["a finite number"],
    );
    check(
        &edit("x = [0, 10]", "x = [0, \"1\"]"),
        line,
        "subsystem.sets.state.x[1]",
        &["a number"],
    );
    check(
        &edit(
            "p0 = { box = { x = [4, 5] } }",
            "p0 = { box = { x = [5, 4] } }",
        ),
        line_of(BASE, "p0 ="),
        "regions.p0.box.x",
        &["empty interval"],
    );
    // A point is a valid (degenerate) interval.
    ok(&edit("x = [4, 5] }", "x = [4, 4] }"));
}
