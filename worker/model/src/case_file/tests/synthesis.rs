//! `[synthesis]`.

use super::*;

#[test]
fn synthesis_options() {
    let line = line_of(BASE, "barrier_degree");
    check(
        &edit("barrier_degree = 2", "barrier_degree = 3"),
        line,
        "synthesis.barrier_degree",
        &["odd barrier degree 3"],
    );
    check(
        &edit("barrier_degree = 2", "barrier_degree = 0"),
        line,
        "synthesis.barrier_degree",
        &["from 2"],
    );
    check(
        &edit("barrier_degree = 2", "gain_budget = 1.0"),
        line,
        "synthesis.gain_budget",
        &["outside (0, 1)"],
    );
    check(
        &edit("barrier_degree = 2", "gain_budget = 0"),
        line,
        "synthesis.gain_budget",
        &["outside (0, 1)"],
    );
    check(
        &edit("barrier_degree = 2", "margin = -1e-3"),
        line,
        "synthesis.margin",
        &["negative margin"],
    );
    check(
        &edit("barrier_degree = 2", "multiplier_degree = 3"),
        line,
        "synthesis.multiplier_degree",
        &["odd multiplier degree"],
    );
    check(
        &edit("barrier_degree = 2", "method = \"fixd\""),
        line,
        "synthesis.method",
        &["unknown method", "did you mean `fixed`?"],
    );
    check(
        &edit("barrier_degree = 2", "method = \"fixed\""),
        line_of(BASE, "[synthesis]"),
        "synthesis.controller",
        &["method `fixed` needs a controller"],
    );
    let c = ok(&edit(
        "barrier_degree = 2",
        "barrier_degree = 4\ncontroller_degree = 2\nmethod = \"fixed\"\ncontroller = { u = \"-a*x^2 + b\" }\ngain_budget = 0.5\nmargin = 0\nmultiplier_degree = 2",
    ));
    let s = &c.synthesis;
    assert_eq!(
        (s.barrier_degree, s.controller_degree, s.method),
        (4, 2, ControllerMethod::Fixed)
    );
    assert_eq!(
        (s.gain_budget, s.margin, s.multiplier_degree),
        (0.5, 0.0, Some(2))
    );
    assert_eq!(s.controller.as_ref().map(Vec::len), Some(1));
    assert_eq!(s.grid_cells, None);
}

/// `grid_cells`: the grid form's cells per axis, from 2, at most 20 000 cells in all.
#[test]
fn grid_cells() {
    let line = line_of(BASE, "barrier_degree");
    check(
        &edit("barrier_degree = 2", "grid_cells = 1"),
        line,
        "synthesis.grid_cells",
        &["from 2"],
    );
    check(
        &edit("barrier_degree = 2", "grid_cells = 20001"),
        line,
        "synthesis.grid_cells",
        &["20001^1 cells", "at most 20000 per axis"],
    );
    check(
        &edit("barrier_degree = 2", "grid_cells = 1.5"),
        line,
        "synthesis.grid_cells",
        &["grid cells per axis"],
    );
    let c = ok(&edit("barrier_degree = 2", "grid_cells = 600"));
    assert_eq!(c.synthesis.grid_cells, Some(600));
}

/// The controller: one polynomial in the states per input, none with `relaxation`.
#[test]
fn controller_entries() {
    let line = line_of(BASE, "barrier_degree");
    check(
        &edit("barrier_degree = 2", "controller = { x = \"1\" }"),
        line,
        "synthesis.controller.x",
        &["`x` is a state, not an external input", "inputs: `u`"],
    );
    check(
        &edit("barrier_degree = 2", "controller = { }"),
        line,
        "synthesis.controller.u",
        &["missing the controller of input `u`"],
    );
    check(
        &edit("barrier_degree = 2", "controller = { u = \"-x + w1\" }"),
        line,
        "synthesis.controller.u",
        &["`w1` is an internal input"],
    );
    check(
        &edit("barrier_degree = 2", "controller = { u = \"-x^2\" }"),
        line,
        "synthesis.controller.u",
        &["degree 2", "`controller_degree` is 1"],
    );
    check(
        &edit("barrier_degree = 2", "controller = { u = \"1/x\" }"),
        line,
        "synthesis.controller.u",
        &["division by an expression that depends on a variable"],
    );
    check(
        &edit(
            "barrier_degree = 2",
            "method = \"relaxation\"\ncontroller = { u = \"-x\" }",
        ),
        line + 1,
        "synthesis.controller",
        &["does not use a controller"],
    );
}
