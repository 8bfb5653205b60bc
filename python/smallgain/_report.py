"""Reports: read back with the CLI's typed loader, certificates as numpy-vectorised callables,
re-verification, Monte Carlo as arrays, sympy, and Jupyter display."""

import html
import json
import logging
import os

import numpy as np

from . import _native, _quiet, _svg
from ._native import CaseError, NoCertificate, Unverified

OUTCOMES = {0: "verified", 1: "failed", 2: "bad input", 3: "no certificate",
            4: "unverified", 5: "below required", 130: "interrupted"}


def _evaluate(text, states, constants, xs, kw):
    """``text`` at the broadcast of the state arrays ``xs`` (positional, in ``states`` order,
    or by name in ``kw``)."""
    if kw:
        if xs:
            raise TypeError("give the states either by position or by name, not both")
        missing = [s for s in states if s not in kw]
        if missing:
            raise TypeError(f"missing state(s) {missing}")
        xs = [kw[s] for s in states]
    if len(xs) == 1 and len(states) > 1:
        a = np.asarray(xs[0], dtype=float)
        if a.shape[-1:] != (len(states),):
            raise ValueError(f"expected {len(states)} state arrays or one array of shape "
                             f"(..., {len(states)})")
        xs = [a[..., j] for j in range(len(states))]
    if len(xs) != len(states):
        raise TypeError(f"expected {len(states)} state argument(s) ({', '.join(states)}), "
                        f"got {len(xs)}")
    arrays = np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in xs])
    shape = arrays[0].shape if arrays else ()
    cols = [np.ascontiguousarray(a.ravel()) for a in arrays]
    return _native.eval_expr(text, list(states), cols, dict(constants)).reshape(shape)[()]


class Certificate:
    """One class's certificate, as its form (``form``) means it, with the controller ``u``, all
    vectorised over numpy arrays (one argument per state, broadcast) and evaluated from the exact
    printed text by the library's evaluator.

    - ``sos``, ``cegis``: ``B`` is the printed polynomial ``barrier_text``; ``eta``, ``beta``,
      ``alpha``, ``gain`` its constants.
    - ``exp``: ``B(x) = exp(q(x))`` with ``q`` the printed ``exponent_text``; ``eta`` and
      ``beta`` (1) are levels of ``B``, not of ``q``.
    - ``tube``: no barrier. ``tube`` is the invariant box ``[(state, lo, hi), ...]``,
      ``indicator(x)`` is 1 inside it and 0 outside (what the tube proves: the state stays
      inside with probability at least ``1 - bound``); ``B`` raises ``TypeError``.

    - ``grid``: a time-varying, piecewise-constant barrier: ``cuts`` (per state the cut points
      of the axis) and ``log10_b`` (per step ``k`` the stored ``log10 B_k`` of every cell,
      row-major, last state fastest). ``B(x, step=k)`` is ``min(B_k(cell(x)), 1)``, 1 outside
      the grid (``step`` defaults to 0); a point on a face shared by two cells reads the cell
      above it (both values are proved for it).

    ``evaluate(x)`` is ``B`` for a barrier (``B_0`` for a grid) and the indicator for a tube."""

    def __init__(self, klass, entry, states, inputs, constants):
        c = entry["certificate"]
        self.klass = klass
        self.status = entry["status"]
        self.reason = entry.get("reason")
        self.form = c["form"]
        self.subsystem = c["subsystem"]
        self.states = list(states)
        self.inputs = list(inputs)
        self.controller_text = list(c["controller"])
        self.bound = c["bound"]
        self.barrier_text = c.get("barrier")
        self.exponent_text = c.get("exponent")
        self.eta, self.beta = c.get("eta"), c.get("beta")
        self.alpha, self.gain = c.get("alpha"), c.get("gain")
        self.tube = [tuple(t) for t in c["tube"]] if "tube" in c else None
        self.radius, self.tail = c.get("radius"), c.get("tail")
        self.cuts = [list(a) for a in c["cuts"]] if "cuts" in c else None
        self.log10_b = c.get("log10_b")
        self.log10_bound = c.get("log10_bound")
        self._constants = constants

    def B(self, *xs, **kw):
        """B(x) at the points (arrays broadcast together); the result has their shape. For an
        exponential certificate ``exp(q(x))``; a tube has no barrier (``TypeError``)."""
        if self.form == "tube":
            raise TypeError("a tube certificate has no barrier B: use indicator() (1 inside "
                            "the invariant box, 0 outside)")
        if self.form == "exp":
            return np.exp(self.q(*xs, **kw))
        if self.form == "grid":
            return self._grid_value(xs, kw)
        return _evaluate(self.barrier_text, self.states, self._constants, xs, kw)

    def _grid_value(self, xs, kw):
        """``min(B_k(cell(x)), 1)`` of a grid certificate, 1 outside the grid."""
        kw = dict(kw)
        step = int(kw.pop("step", 0))
        row = np.minimum(np.power(10.0, np.asarray(self.log10_b[step], dtype=float)), 1.0)
        at = [np.asarray(_evaluate(s, self.states, self._constants, xs, kw), dtype=float)
              for s in self.states]
        shape = np.broadcast(*at).shape
        at = [np.broadcast_to(a, shape) for a in at]
        flat = np.zeros(shape, dtype=np.int64)
        outside = np.zeros(shape, dtype=bool)
        for a, cuts in zip(at, self.cuts):
            cuts = np.asarray(cuts, dtype=float)
            n = len(cuts) - 1
            i = np.clip(np.searchsorted(cuts, a, side="right") - 1, 0, n - 1)
            outside |= (a < cuts[0]) | (a > cuts[-1]) | np.isnan(a)
            flat = flat * n + i
        return np.where(outside, 1.0, row[flat])[()]

    def step_function(self, step=0, floor=-300.0):
        """A one-state grid certificate's ``log10 min(B_k, 1)`` as a step function: the
        arrays ``(x, y)`` with two points per cell (its ends), values below ``floor`` at it."""
        if self.form != "grid" or len(self.cuts) != 1:
            raise TypeError("a step function is drawn for a one-state grid certificate")
        c = np.asarray(self.cuts[0], dtype=float)
        v = np.clip(np.minimum(np.asarray(self.log10_b[step], dtype=float), 0.0), floor, 0.0)
        return np.repeat(c, 2)[1:-1], np.repeat(v, 2)

    def q(self, *xs, **kw):
        """The exponent ``q(x)`` of an exponential certificate (``B = exp(q)``)."""
        if self.form != "exp":
            raise TypeError(f"a {self.form} certificate has no exponent q")
        return _evaluate(self.exponent_text, self.states, self._constants, xs, kw)

    def indicator(self, *xs, **kw):
        """For a tube: 1.0 where every state is inside the invariant box, else 0.0."""
        if self.form != "tube":
            raise TypeError(f"a {self.form} certificate has no tube")
        at = {s: np.asarray(_evaluate(s, self.states, self._constants, xs, kw))
              for s in self.states}
        inside = np.ones(np.shape(at[self.states[0]]), dtype=bool)
        for name, lo, hi in self.tube:
            inside &= (at[name] >= lo) & (at[name] <= hi)
        return inside.astype(float)[()]

    def evaluate(self, *xs, **kw):
        """What the form means at the points: ``B`` for a barrier (for a grid ``B_0`` of the
        point's cell, 1 outside the grid), the indicator for a tube."""
        if self.form == "tube":
            return self.indicator(*xs, **kw)
        return self.B(*xs, **kw)

    def u(self, *xs, **kw):
        """The controller at the points: the broadcast shape for one input, else an array with
        a leading axis over the inputs."""
        vals = [_evaluate(t, self.states, self._constants, xs, kw) for t in self.controller_text]
        return vals[0] if len(vals) == 1 else np.stack(vals)

    def to_sympy(self):
        """``{"B": expr, "u": [expr, ...]}`` as sympy expressions (needs sympy); for an
        exponential certificate ``B`` is ``sympy.exp(q)`` (and ``"q"`` is given beside it), a
        tube has ``"tube"`` (its box) instead of ``B``."""
        import sympy

        names = {s: sympy.Symbol(s) for s in self.states + list(self._constants)}
        conv = lambda t: sympy.sympify(t, locals=names, convert_xor=True)  # noqa: E731
        out = {"u": [conv(t) for t in self.controller_text]}
        if self.form == "exp":
            out["q"] = conv(self.exponent_text)
            out["B"] = sympy.exp(out["q"], evaluate=False)  # not split into a float constant that overflows
        elif self.form == "tube":
            out["tube"] = list(self.tube)
        else:
            out["B"] = conv(self.barrier_text)
        return out

    def __repr__(self):
        if self.form == "exp":
            what = f"B = exp({self.exponent_text})"
        elif self.form == "tube":
            box = ", ".join(f"{s} in [{lo}, {hi}]" for s, lo, hi in self.tube)
            what = f"tube {box}"
        elif self.form == "grid":
            dims = " x ".join(str(len(c) - 1) for c in self.cuts)
            what = f"grid table B_k(cell), {dims} cells, {len(self.log10_b)} steps"
        else:
            what = f"B = {self.barrier_text}"
        return (f"<smallgain.Certificate class {self.klass} ({self.form}, {self.status}): "
                f"{what}; u = {self.controller_text}>")


class Simulation:
    """Monte Carlo of the closed-loop network (``Report.simulate``).

    Shapes (``T_d`` the horizon, ``n`` the subsystem's states, ``R = min(record, runs)``):
    ``trajectories`` (R, T_d + 1, n), the recorded subsystem's states x(0..T_d) in runs
    0..R-1; ``steps`` (T_d + 1,) = 0..T_d; ``first_violation`` (T_d + 1,), runs whose first
    violation was at step k. Scalars: ``runs``, ``satisfied``, ``empirical``, ``ci95`` (the
    95 % Clopper–Pearson interval of P(satisfy)) and ``certified_lower_bound``.
    """

    def __init__(self, d):
        self.trajectories = d["trajectories"]
        self.first_violation = d["first_violation"]
        self.steps = np.arange(self.first_violation.shape[0])
        self.runs = d["runs"]
        self.satisfied = d["satisfied"]
        self.outside_state_set = d["outside_state_set"]
        self.empirical = d["empirical"]
        self.ci95 = tuple(d["ci95"])
        self.certified_lower_bound = d["certified_lower_bound"]
        self.recorded_subsystem = d["recorded_subsystem"]
        self.states = list(d["states"])
        self.seconds = d["seconds"]
        self.method = list(d["method"])

    def __repr__(self):
        lo, hi = self.ci95
        return (f"<smallgain.Simulation {self.runs} runs: P(satisfy) = {self.empirical:.6f}, "
                f"95% CI [{lo:.6f}, {hi:.6f}], certified >= {self.certified_lower_bound:.6f}>")


class Report:
    """A run's ``report.json``, read back with the CLI's loader (schema checked, classes
    recomputed from the stored case)."""

    def __init__(self, path, exit_code=None):
        self.path = os.fspath(path)
        info = json.loads(_native.load_report(self.path))
        with open(self.path, encoding="utf-8") as f:
            self.data = json.load(f)
        self.kind = info["kind"]
        self.case = info["case"]
        self.lower_bound = info["lower_bound"]
        self.class_of = info["class_of"]
        self.representative = info["representative"]
        self._classes = info["classes"]
        self.exit_code = exit_code
        self.outcome = OUTCOMES.get(exit_code) if exit_code is not None else None

    @classmethod
    def open(cls, path):
        """Reads ``path`` (a report.json). Raises :class:`CaseError` if it does not read."""
        return cls(path)

    @property
    def classes(self):
        """One dict per class of identical subsystems: key, members, representative, status
        (verified, unverified, no_certificate), subsystem bound, reason."""
        out = []
        for k, c in enumerate(self._classes):
            o = c.get("outcome", {})
            cert = o.get("certificate") or {}
            out.append({"index": k, "key": c["key"], "members": len(c["members"]),
                        "representative": c["representative"], "status": o.get("status"),
                        "bound": cert.get("bound", 1.0) if o.get("status") == "verified"
                        else 1.0, "reason": o.get("reason")})
        return out

    def certificate(self, i=0, *, subsystem=None, allow_unverified=False):
        """Class ``i``'s certificate (or the class of ``subsystem``). Raises
        :class:`NoCertificate` if it has none, :class:`Unverified` if its certificate failed
        verification (unless ``allow_unverified``)."""
        if self.kind != "safety":
            raise CaseError(f"{self.path}: a spec report; its certificates are per partition "
                            "set (read report.json's spec section)")
        if subsystem is not None:
            i = self.class_of[subsystem]
        entry = self._classes[i].get("outcome", {})
        status = entry.get("status")
        if status == "no_certificate":
            raise NoCertificate(f"class {i}: no certificate: {entry.get('reason')}")
        if status == "unverified" and not allow_unverified:
            raise Unverified(f"class {i}: the certificate failed verification: "
                             f"{entry.get('reason')}")
        c = self.case
        return Certificate(i, entry, c["states"], c["inputs"], c["parameters"])

    def verify(self, case=None, *, embedded_case=False):
        """``smallgain verify`` (``--case`` when ``case`` is a path, ``--embedded-case`` when
        ``embedded_case``): re-proves every certificate and bound from scratch. Returns True;
        raises :class:`Unverified` if a check fails, :class:`CaseError` if the report does not
        read or the case file it names cannot be read."""
        case = os.fspath(case) if case is not None else None
        with _quiet.captured() as cap:
            code = _native.verify_report(self.path, case, bool(embedded_case))
        if code == 0:
            return True
        why = _failures(cap.lines)
        if code == 2:
            raise CaseError(f"{self.path}: the report does not read{why}")
        if code == 6:
            raise CaseError(f"{self.path}: the case file the report names cannot be read "
                            f"(pass case=PATH, or embedded_case=True){why}")
        raise Unverified(f"{self.path}: verification failed (exit {code}){why}")

    def simulate(self, runs=1000, seed=0, *, record=10, threads=None):
        """Monte Carlo of the whole network under the report's controllers (``smallgain
        simulate``'s experiment): a :class:`Simulation` with numpy arrays and the
        Clopper–Pearson interval."""
        with _quiet.captured():
            return Simulation(_native.simulate(self.path, int(runs), int(seed), int(record),
                                               threads))

    def to_pandas(self):
        """The per-class table as a ``pandas.DataFrame``, one row per class of identical
        subsystems (indexed by ``class``): members, representative, status, the certificate's
        form and degrees, the subsystem bound ϰ and its breakdown (``eta_over_beta`` = η/β,
        ``drift_term`` = ϰ − η/β, ``tail_term`` of a tube), and the reason when it has no
        certificate. Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Report.to_pandas needs pandas: pip install pandas") from None
        stored = self.data.get("classes", [])
        rows = []
        for c in self.classes:
            b = (stored[c["index"]].get("breakdown") or {}) if c["index"] < len(stored) else {}
            rows.append({"class": c["index"], "members": c["members"],
                         "representative": c["representative"], "status": c["status"],
                         "form": b.get("form"), "barrier_degree": b.get("barrier_degree"),
                         "controller_degree": b.get("controller_degree"), "bound": c["bound"],
                         "eta_over_beta": b.get("eta_over_beta"),
                         "drift_term": b.get("drift_term"), "tail_term": b.get("tail_term"),
                         "reason": c["reason"], "key": c["key"]})
        return pd.DataFrame(rows).set_index("class")

    def to_sympy(self):
        """Per class with a certificate: ``{"B": expr, "u": [...]}`` (sympy)."""
        out = []
        for k, c in enumerate(self.classes):
            out.append(self.certificate(k).to_sympy() if c["status"] == "verified" else None)
        return out

    # --- plots and display -------------------------------------------------------------

    def _bands(self):
        task = self.case["task"]
        st = self.case["states"][0]
        bands = []
        for r in self.case["regions"]:
            colour = "#2ca02c" if r["name"] == task.get("initial") else (
                "#d62728" if r["name"] in task.get("unsafe", []) else "#999999")
            for b in r["boxes"]:
                if st in b:
                    bands.append((b[st][0], b[st][1], colour, r["name"]))
        return bands

    def plot_barrier(self, i=0, points=300):
        """B(x) of class ``i`` over the state set (first state; others at their centre), the
        regions shaded (initial green, unsafe red) and the level β: an inline SVG."""
        cert = self.certificate(i, allow_unverified=True)
        box = self.case["state_set"][0]
        st = cert.states
        x = np.linspace(box[st[0]][0], box[st[0]][1], points)
        args = [x] + [np.full_like(x, 0.5 * (box[s][0] + box[s][1])) for s in st[1:]]
        if cert.form == "tube":
            return _svg.plot([(x, cert.indicator(*args), f"1 inside the tube ({st[0]})")],
                             self._bands(), title=f"class {i}: the tube with the sets",
                             xlabel=st[0], ylabel="indicator")
        if cert.form == "grid" and len(st) == 1:
            sx, sy = cert.step_function()
            return _svg.plot([(sx, sy, f"log10 B_0({st[0]}) per cell")], self._bands(),
                             title=f"class {i}: the grid's B_0 (a step function) with the sets",
                             xlabel=st[0], ylabel="log10 B_0")
        beta = np.full_like(x, cert.beta)
        label = f"B({st[0]}) = exp(q)" if cert.form == "exp" else f"B({st[0]})"
        return _svg.plot([(x, cert.B(*args), label), (x, beta, "β")], self._bands(),
                         title=f"class {i}: B with the sets", xlabel=st[0], ylabel="B")

    def plot_trajectories(self, sim=None):
        """The recorded runs of ``sim`` (default: a 10-run simulation) with the sets."""
        sim = sim or self.simulate(runs=10)
        series = [(sim.steps, sim.trajectories[r, :, 0], "runs" if r == 0 else "")
                  for r in range(sim.trajectories.shape[0])]
        hb = [(lo, hi, c, n) for lo, hi, c, n in self._bands()]
        return _svg.plot(series, hbands=hb, title=f"subsystem {sim.recorded_subsystem}",
                         xlabel="step k", ylabel=sim.states[0])

    def summary_rows(self):
        c = self.case
        task = c["task"]
        rows = [("case", c["name"]), ("network", f"{c['count']} subsystems ({c['topology']})"),
                ("classes", str(len(self._classes)))]
        if task["kind"] == "safety":
            rows.append(("task", f"from {task['initial']} avoid {', '.join(task['unsafe'])} "
                                 f"for {task['horizon']} steps"))
        else:
            rows.append(("task", f"{task['source']} over {task['horizon']} steps"))
        rows.append(("PROVED", _shown_lower(self.lower_bound,
                                            self.data.get("bound", {}).get("upper_bound"))))
        if self.outcome:
            rows.append(("outcome", self.outcome))
        rows.append(("report", self.path))
        return rows

    def _repr_markdown_(self):
        lines = ["| | |", "|---|---|"]
        lines += [f"| {k} | {v} |" for k, v in self.summary_rows()]
        if self.kind == "safety":
            lines += ["", "| class | members | status | subsystem bound |", "|---|---|---|---|"]
            lines += [f"| {c['index']} | {c['members']} | {c['status']} | {c['bound']:.3e} |"
                      for c in self.classes]
        return "\n".join(lines)

    def _repr_html_(self):
        e = html.escape
        rows = "".join(f"<tr><th style='text-align:left'>{e(k)}</th><td>{e(str(v))}</td></tr>"
                       for k, v in self.summary_rows())
        parts = [f"<table>{rows}</table>"]
        if self.kind == "safety":
            cls = "".join(f"<tr><td>{c['index']}</td><td>{c['members']}</td>"
                          f"<td>{e(str(c['status']))}</td><td>{c['bound']:.3e}</td></tr>"
                          for c in self.classes)
            parts.append("<table><tr><th>class</th><th>members</th><th>status</th>"
                         f"<th>subsystem bound</th></tr>{cls}</table>")
            first = next((c["index"] for c in self.classes if c["status"] != "no_certificate"),
                         None)
            if first is not None:
                parts.append(self.plot_barrier(first).text)
        return "\n".join(parts)

    def __repr__(self):
        return (f"<smallgain.Report {self.case['name']!r}: P(satisfy) >= {self.lower_bound:.6f}"
                f", {len(self._classes)} class(es), {self.path}>")


def _failures(lines):
    """The captured output's lines worth an exception message (warnings and failed checks)."""
    keep = [ln for ln in lines if _quiet.level_of(ln) >= logging.WARNING or "FAILED" in ln]
    return (":\n  " + "\n  ".join(keep[:20])) if keep else " (see the smallgain logger)"


def _shown_lower(lower, upper):
    """The proved bound without claiming more than is proved (as the CLI prints it): six
    decimals rounded down, or ``1 - upper`` where six decimals would round to 1."""
    import math
    if upper is not None and 0.0 < upper < 1e-6:
        return f"P(satisfy) ≥ 1 - {upper:.3e}"
    return f"P(satisfy) ≥ {math.floor(lower * 1e6) / 1e6:.6f}"
