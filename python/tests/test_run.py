"""Runs from Python: the room network (50 rooms, built with the Case builder) and the Kuramoto
example, on the CLI's pipeline and worker processes; the bound equals the CLI's on the same
case."""

import json
import os

import pytest

import smallgain
from conftest import EXAMPLES, run_cli


def test_room_50_runs_on_worker_processes(room_run):
    case, report = room_run
    assert case.count == 50
    assert report.kind == "safety"
    assert report.outcome == "verified", report.classes
    assert 0.0 < report.lower_bound <= 1.0
    assert [c["status"] for c in report.classes] == ["verified"]
    assert report.classes[0]["members"] == 50
    # The jobs went to worker processes (the interpreter running the worker entry point).
    workers = report.data["workers"]
    assert workers and sum(w["jobs_done"] for w in workers) >= 1
    pids = {p for w in workers for p in w["pids"]}
    assert os.getpid() not in pids


def test_room_bound_equals_the_cli(room_run, smallgain_bin, tmp_path):
    case, report = room_run
    path = tmp_path / "room50.toml"
    path.write_text(case.text)
    out = tmp_path / "cli"
    r = run_cli(smallgain_bin, "run", path, "--out", out, "--workers", "2", "--forms", "sos")
    assert r.returncode == 0, r.stderr
    cli = json.loads((out / "report.json").read_text())
    assert cli["lower_bound"] == report.lower_bound
    assert cli["bound"]["upper_bound"] == report.data["bound"]["upper_bound"]
    # The same certificate, to the last digit (timings aside).
    assert without_timings(cli["classes"][0]["report"]["outcome"]) == without_timings(
        report.data["classes"][0]["report"]["outcome"])


def without_timings(v):
    if isinstance(v, dict):
        return {k: without_timings(x) for k, x in v.items() if "seconds" not in k}
    if isinstance(v, list):
        return [without_timings(x) for x in v]
    return v


def test_kuramoto_runs_from_python(tmp_path):
    case = smallgain.load(EXAMPLES / "kuramoto.toml")
    assert case.count == 100 and case.states == ["theta"]
    report = case.run(workers=2, out=tmp_path, progress=False)
    assert report.outcome == "verified", report.classes
    assert 0.0 < report.lower_bound <= 1.0
    cert = report.certificate(0)
    assert cert.states == ["theta"]
    u = cert.u([0.0, 3.0, 6.0])
    assert u.shape == (3,)


def test_cache_and_in_process(tmp_path):
    tables = __import__("conftest").room_tables(4)
    name = tables.pop("name")
    case = smallgain.Case(name, **tables)
    cache = tmp_path / "cache"
    first = case.run(in_process=True, cache=cache, out=tmp_path / "a", progress=False)
    again = case.run(workers=1, cache=cache, out=tmp_path / "b", progress=False)
    assert again.data["execution"]["from_cache"] == 1
    assert again.lower_bound == first.lower_bound


def test_infeasible_case_has_no_certificate(tmp_path):
    report = smallgain.load(EXAMPLES / "infeasible.toml").run(in_process=True, out=tmp_path,
                                                             progress=False)
    assert report.outcome == "no certificate"
    with pytest.raises(smallgain.NoCertificate):
        report.certificate(0)
