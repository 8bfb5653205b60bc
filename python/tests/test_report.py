"""The report from Python: certificates as numpy callables equal to the Rust evaluation of
the printed text, simulate's documented shapes, verify (and a tampered report), sympy and the
Jupyter display."""

import json
import math

import numpy as np
import pytest

import smallgain
from smallgain import _native


def test_barrier_over_a_numpy_grid_equals_the_rust_evaluation_of_the_text(room_run):
    _, report = room_run
    cert = report.certificate(0)
    assert cert.states == ["T"] and cert.status == "verified" and cert.form == "sos"
    grid = np.linspace(1.0, 50.0, 98).reshape(7, 14)
    values = cert.B(grid)
    assert values.shape == (7, 14)
    # Point by point through the library's evaluator of the printed text...
    for x, v in zip(grid.ravel(), values.ravel()):
        one = _native.eval_expr(cert.barrier_text, ["T"], [np.array([x])], {})
        assert one.shape == (1,) and one[0] == v
    # ...and independently of it: sympy reads the same text.
    sympy = pytest.importorskip("sympy")
    B = sympy.lambdify(sympy.Symbol("T"), cert.to_sympy()["B"], "numpy")
    # (Summation order differs: agreement to rounding of the largest term.)
    np.testing.assert_allclose(B(grid), values, rtol=1e-12, atol=1e-12 * np.abs(values).max())
    # B >= 0 on the state set and B <= eta on the initial set (Definition 3.2, sampled).
    assert values.min() >= -1e-9
    assert cert.B(np.linspace(19.5, 20.0, 11)).max() <= cert.eta + 1e-9
    # By name, scalars, and the controller.
    assert cert.B(T=20.0) == cert.B(20.0)
    assert np.ndim(cert.B(20.0)) == 0
    assert cert.u(grid).shape == (7, 14)
    with pytest.raises(TypeError):
        cert.B(grid, grid)


def test_simulate_arrays_have_the_documented_shapes(room_run):
    _, report = room_run
    horizon = report.case["task"]["horizon"]
    sim = report.simulate(runs=300, seed=7)
    assert sim.trajectories.shape == (10, horizon + 1, 1)
    assert sim.trajectories.dtype == np.float64
    assert sim.steps.shape == sim.first_violation.shape == (horizon + 1,)
    assert sim.runs == 300
    # Every observed state x(0..T_d) counts, the last one too.
    assert sim.satisfied == sim.runs - int(sim.first_violation.sum())
    lo, hi = sim.ci95
    assert 0.0 <= lo <= sim.empirical <= hi <= 1.0
    assert sim.certified_lower_bound == report.lower_bound
    # Rooms start in [19.5, 20].
    assert np.all((sim.trajectories[:, 0, 0] >= 19.5) & (sim.trajectories[:, 0, 0] <= 20.0))
    few = report.simulate(runs=3, seed=7, record=5)
    assert few.trajectories.shape == (3, horizon + 1, 1)
    # Same seed, same runs.
    np.testing.assert_array_equal(few.trajectories, sim.trajectories[:3])
    with pytest.raises(smallgain.CaseError):
        report.simulate(runs=0)


def test_verify_passes_and_a_tampered_report_raises(room_run, tmp_path):
    _, report = room_run
    assert report.verify() is True
    bad_dir = tmp_path / "tampered"
    bad_dir.mkdir()
    data = json.loads(open(report.path).read())
    data["lower_bound"] = min(1.0, data["lower_bound"] + 0.05)
    (bad_dir / "report.json").write_text(json.dumps(data))
    # The failed checks are in the exception (the library prints nothing).
    with pytest.raises(smallgain.Unverified, match="FAILED"):
        smallgain.Report.open(bad_dir / "report.json").verify()
    # A certificate changed in its printed text fails its re-proof.
    data = json.loads(open(report.path).read())
    cert = data["classes"][0]["report"]["outcome"]["certificate"]
    assert cert["proof"]["form"] == "sos"
    cert["proof"]["barrier_text"] = cert["proof"]["barrier_text"] + " - 100"
    (bad_dir / "report.json").write_text(json.dumps(data))
    with pytest.raises(smallgain.Unverified):
        smallgain.Report.open(bad_dir / "report.json").verify()


def test_a_report_that_does_not_read_raises_case_error(tmp_path):
    p = tmp_path / "report.json"
    p.write_text('{"schema": "something else"}')
    with pytest.raises(smallgain.CaseError):
        smallgain.Report.open(p)


def test_jupyter_display(room_run):
    _, report = room_run
    h = report._repr_html_()
    assert "P(satisfy)" in h and "<svg" in h and "verified" in h
    md = report._repr_markdown_()
    # The proved bound is shown rounded down (never more than is proved).
    assert f"{math.floor(report.lower_bound * 1e6) / 1e6:.6f}" in md
    assert "<svg" in report.plot_barrier(0)._repr_svg_()
    sympy = pytest.importorskip("sympy")
    exprs = report.to_sympy()
    assert isinstance(exprs[0]["B"], sympy.Expr)


def test_an_exp_certificate_is_b_equals_exp_q_and_a_tube_has_no_barrier(tmp_path):
    """The exponential form's B is exp(q) (evaluation, sympy, repr), its η a level of B; a tube
    has no B, its indicator is 1 inside the invariant box and 0 outside."""
    from conftest import room_tables

    tables = room_tables(4)
    name = tables.pop("name")
    case = smallgain.Case(name, **tables)
    exp = case.run(workers=1, out=tmp_path / "exp", forms="exp").certificate(0)
    assert exp.form == "exp" and exp.beta == 1.0 and exp.barrier_text is None
    grid = np.linspace(1.0, 50.0, 40)
    q = np.array([_native.eval_expr(exp.exponent_text, ["T"], [np.array([x])], {})[0]
                  for x in grid])
    np.testing.assert_array_equal(exp.q(grid), q)
    np.testing.assert_array_equal(exp.B(grid), np.exp(q))
    # η bounds B = exp(q) on the initial set (not q).
    assert exp.B(np.linspace(19.5, 20.0, 11)).max() <= exp.eta * (1 + 1e-12)
    assert repr(exp).count(f"B = exp({exp.exponent_text})") == 1
    sympy = pytest.importorskip("sympy")
    B = sympy.lambdify(sympy.Symbol("T"), exp.to_sympy()["B"], "numpy")
    np.testing.assert_allclose(B(grid), np.exp(q), rtol=1e-12)
    tube = case.run(workers=1, out=tmp_path / "tube", forms="tube").certificate(0)
    assert tube.form == "tube" and tube.eta is None and tube.barrier_text is None
    (state, lo, hi), = tube.tube
    assert state == "T"
    with pytest.raises(TypeError):
        tube.B(20.0)
    xs = np.array([lo - 1.0, lo, 0.5 * (lo + hi), hi, hi + 1.0])
    np.testing.assert_array_equal(tube.indicator(xs), [0.0, 1.0, 1.0, 1.0, 0.0])
    np.testing.assert_array_equal(tube.evaluate(xs), tube.indicator(xs))
    assert "tube T in" in repr(tube)


def test_a_grid_certificate_evaluates_its_table_and_plots_a_step_function(tmp_path):
    """The grid form's evaluate(x) is B_0 of x's cell (1 outside the grid), read from the
    stored log10 table; a one-state grid certificate is plotted as a step function."""
    from conftest import room_tables

    tables = room_tables(4)
    name = tables.pop("name")
    case = smallgain.Case(name, **tables)
    report = case.run(workers=1, out=tmp_path / "grid", forms="grid")
    g = report.certificate(0)
    assert g.form == "grid" and g.barrier_text in (None, "0")
    (cuts,) = g.cuts
    row = g.log10_b[0]
    assert len(row) == len(cuts) - 1
    # Outside the grid (T = 10 is in Xu, beyond the grid's box) the value is 1.
    assert g.evaluate(10.0) == 1.0 and g.evaluate(cuts[0] - 1e-9) == 1.0
    # Inside: the cell's stored value, capped at 1.
    for x in [19.5, 19.75, 20.0, 21.3, cuts[-1]]:
        i = min(int(np.searchsorted(cuts, x, side="right")) - 1, len(row) - 1)
        assert g.evaluate(x) == min(10.0 ** row[i], 1.0), x
    xs = np.linspace(cuts[0], cuts[-1], 36).reshape(3, 12)
    assert g.evaluate(xs).shape == (3, 12)
    assert g.B(xs, step=len(g.log10_b) - 1).shape == (3, 12)
    # X0 = [19.5, 20]: every value there is at most the bound (the max over X0's cells).
    assert g.evaluate(np.linspace(19.5, 20.0, 51)).max() <= g.bound * (1 + 1e-12)
    sx, sy = g.step_function()
    assert len(sx) == len(sy) == 2 * len(row)
    assert sx[0] == cuts[0] and sx[-1] == cuts[-1] and sy[0] == sy[1]
    svg = report.plot_barrier(0)
    assert "step function" in svg._repr_svg_()
    assert "grid table" in repr(g)
