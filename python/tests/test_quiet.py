"""A quiet library (issue #30 item 8): a run prints nothing on stdout or stderr; what the CLI
would print is in the `smallgain` logger; progress is a callable or a tqdm bar; a report is a
pandas table and an HTML display with the certificate plot inline."""

import logging
import os
import sys

import pytest

import smallgain
from smallgain import _quiet
from conftest import EXAMPLES, room_tables


def small_room():
    tables = room_tables(4)
    name = tables.pop("name")
    return smallgain.Case(name, **tables)


def test_a_run_prints_nothing_and_logs_the_summary(tmp_path, capfd, caplog):
    caplog.set_level(logging.DEBUG, logger="smallgain")
    seen = []
    report = small_room().run(workers=1, out=tmp_path, progress=lambda d, t: seen.append((d, t)))
    out, err = capfd.readouterr()
    assert out == "" and err == "", (out, err)
    assert report.outcome == "verified"
    messages = [r.getMessage() for r in caplog.records if r.name == "smallgain"]
    # The CLI's summary lines, as records (the report's path is one of them).
    assert any("report:" in m and str(tmp_path) in m for m in messages), messages
    assert any(m.startswith("jobs ") for m in messages)
    # The callable saw every job finish.
    assert seen and seen[-1][0] == seen[-1][1] >= 1


def test_verbose_prints_the_cli_output(tmp_path, capfd):
    small_room().run(in_process=True, out=tmp_path, verbose=True)
    out, _ = capfd.readouterr()
    assert "report:" in out


def test_a_warning_reaches_logging_at_warning_level(tmp_path, capfd, caplog):
    """What the library writes on fd 1 is an INFO record, a `warning:` line on fd 2 a WARNING
    record, and nothing reaches the terminal."""
    caplog.set_level(logging.INFO, logger="smallgain")
    with _quiet.captured() as cap:
        os.write(1, b"  summary line\n")
        os.write(2, b"warning: something to know\n")
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert sorted(cap.lines) == ["  summary line", "warning: something to know"]
    levels = {r.getMessage(): r.levelno for r in caplog.records}
    assert levels["warning: something to know"] == logging.WARNING
    assert levels["  summary line"] == logging.INFO


def test_progress_true_without_tqdm_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "tqdm", None)
    with pytest.raises(ImportError, match="pip install tqdm"):
        small_room().run(in_process=True, out=tmp_path, progress=True)
    with pytest.raises(TypeError, match="progress"):
        small_room().run(in_process=True, out=tmp_path, progress="yes")


def test_to_pandas_is_the_per_class_table(room_run, monkeypatch):
    pd = pytest.importorskip("pandas")
    _, report = room_run
    df = report.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.index) == [c["index"] for c in report.classes]
    row = df.loc[0]
    assert row["members"] == 50 and row["status"] == "verified" and row["form"] == "sos"
    assert row["bound"] == report.classes[0]["bound"]
    b = report.data["classes"][0]["breakdown"]
    assert row["eta_over_beta"] == b["eta_over_beta"] and row["drift_term"] == b["drift_term"]
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        report.to_pandas()


def test_html_display_has_the_certificate_plot_inline(room_run):
    _, report = room_run
    h = report._repr_html_()
    assert h.count("<svg") == 1 and "</svg>" in h
    assert "B(T)" in h and "P(satisfy)" in h


def test_load_run_is_quiet_on_the_example_file(tmp_path, capfd):
    report = smallgain.load(EXAMPLES / "infeasible.toml").run(in_process=True, out=tmp_path)
    out, _ = capfd.readouterr()
    assert out == ""
    assert report.outcome == "no certificate"
