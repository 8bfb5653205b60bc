//! `[subsystem.sets]` and the noise distributions.

use super::*;

#[test]
fn sets() {
    let line = line_of(BASE, "state = {");
    check(
        &edit("x = [0, 10]", "x = [0, 10], u = [0, 1]"),
        line,
        "subsystem.sets.state.u",
        &["`u` is not a state"],
    );
    let two = edit("states = [\"x\"]", "states = [\"x\", \"y\"]")
        .replace("x = \"a*x", "y = \"y\"\nx = \"a*x");
    check(
        &two,
        line_of(&two, "state = {"),
        "subsystem.sets.state",
        &["does not bound a state `y`"],
    );
    check(
        &edit("input = { u = [-1, 1] }", "input = { x = [-1, 1] }"),
        line_of(BASE, "input = {"),
        "subsystem.sets.input.x",
        &["`x` is not an external input"],
    );
    check(
        &edit("input = { u = [-1, 1] }\n", ""),
        line_of(BASE, "[subsystem.sets]"),
        "subsystem.sets.input",
        &["missing the input set"],
    );
    check(
        &edit(
            "input = { u = [-1, 1] }",
            "input = { u = [-1, 1] }\ninternal_input = { w1 = [0, 1] }",
        ),
        line_of(BASE, "input = {") + 1,
        "subsystem.sets.internal_input",
        &["does not bound an internal input `w2`"],
    );
    let union = ok(&edit(
        "state = { x = [0, 10] }",
        "state = [{ x = [0, 1] }, { x = [2, 3] }]",
    ));
    assert_eq!(union.subsystem.state_set.boxes.len(), 2);
    check(
        &edit("state = { x = [0, 10] }", "state = []"),
        line,
        "subsystem.sets.state",
        &["empty union"],
    );
    let ineq = ok(&edit(
        "state = { x = [0, 10] }",
        "state = { x = [0, 10] }\nstate_inequalities = [\"25 - x^2\"]",
    ));
    assert_eq!(ineq.subsystem.state_set.ineq_text, ["25 - x^2"]);
    check(
        &edit(
            "state = { x = [0, 10] }",
            "state = { x = [0, 10] }\nstate_inequalities = [\"1 - sin(x)\"]",
        ),
        line + 1,
        "subsystem.sets.state_inequalities[0]",
        &["`sin` is not a polynomial"],
    );
    check(
        &edit(
            "state = { x = [0, 10] }",
            "state = { x = [0, 10] }\nstate_inequalities = [\"1 - u\"]",
        ),
        line + 1,
        "subsystem.sets.state_inequalities[0]",
        &["`u` is an external input"],
    );
}
#[test]
fn noise_specs() {
    let line = line_of(BASE, "noise");
    let key = "subsystem.noise.s";
    for (spec, want) in [
        (
            "{ normal = [1, 0.5] }",
            Distribution::Normal {
                mean: 1.0,
                std: 0.5,
            },
        ),
        (
            "{ uniform = [-1, 1] }",
            Distribution::Uniform { a: -1.0, b: 1.0 },
        ),
        (
            "{ moments = [0, 1, 0, 3] }",
            Distribution::RawMoments(vec![0.0, 1.0, 0.0, 3.0]),
        ),
    ] {
        let c = ok(&edit("{ s = \"normal\" }", &format!("{{ s = {spec} }}")));
        assert_eq!(c.subsystem.noise[0].1, want);
    }
    check(
        &edit("\"normal\" }", "\"gaussian\" }"),
        line,
        key,
        &["unknown distribution"],
    );
    check(
        &edit("\"normal\" }", "{ normal = [0, -1] } }"),
        line,
        "subsystem.noise.s.normal",
        &["negative standard deviation"],
    );
    check(
        &edit("\"normal\" }", "{ uniform = [1, 1] } }"),
        line,
        "subsystem.noise.s.uniform",
        &["a < b"],
    );
    check(
        &edit("\"normal\" }", "{ moments = [] } }"),
        line,
        "subsystem.noise.s.moments",
        &["non-empty"],
    );
    check(
        &edit("\"normal\" }", "{ normal = [0] } }"),
        line,
        "subsystem.noise.s.normal",
        &["[mean, std]"],
    );
    check(
        &edit("\"normal\" }", "{ normal = [0, 1], uniform = [0, 1] } }"),
        line,
        "subsystem.noise.s.uniform",
        &["more than one key"],
    );
    check(
        &edit("\"normal\" }", "3 }"),
        line,
        key,
        &["expected a distribution"],
    );
}
