"""Cases: read from a file or text, or built from keyword tables, checked and run through the
same pipeline as ``smallgain run``."""

import json
import os
import re
import signal
import sys
import tempfile
import threading

from . import _native, _quiet, _toml
from ._native import CaseError, Error

# The worker processes of a run are this interpreter running the library's worker entry point
# (the pool passes the `worker --run-id …` arguments after these).
_WORKER_LINE = (
    "import sys; from smallgain._native import _worker_main; "
    "sys.exit(_worker_main(sys.argv[1:]))"
)

_LOCATION = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+)")


def _with_source_line(message, text):
    """The message, with the line of ``text`` it points at (for cases built in Python, whose
    text the user never saw)."""
    m = _LOCATION.match(message)
    if not m:
        return message
    lines = text.splitlines()
    n = int(m.group("line"))
    if 1 <= n <= len(lines):
        return f"{message}\n  | {lines[n - 1]}"
    return message


def load(path):
    """Reads and validates the case file at ``path`` (TOML, docs/case-format.md). Raises
    :class:`CaseError` with FILE:LINE:COL if it is wrong."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise CaseError(f"{path}: cannot read: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise CaseError(f"{path}: the file is not valid UTF-8 ({e.reason})") from None
    case = Case.__new__(Case)
    case._init(text, path, path)
    return case


def to_toml(**tables):
    """The case-file text of the keyword tables (what :class:`Case` builds from)."""
    return _toml.dumps(tables)


class Case:
    """A validated case: the network, the subsystem template, the sets, the task.

    ``Case(name, network=..., subsystem=..., regions=..., safety=..., synthesis=...)`` builds one
    from the case file's tables as dicts (same keys as the TOML; dynamics, outputs and
    controllers as strings)::

        smallgain.Case(
            "one room",
            network={"count": 50, "topology": "ring"},
            subsystem={"states": ["T"], "inputs": ["u"], ...,
                       "dynamics": {"T": "0.9*T + 0.1*u + 0.1*s"}},
            regions={"p0": {"box": {"T": [19.5, 20]}, "quantifier": "all"}, ...},
            safety={"initial": "p0", "unsafe": ["p1"], "horizon": 10},
        )

    :func:`load` reads a file, :meth:`from_toml` text. Every way validates with the CLI's case
    reader; errors are :class:`CaseError` with the location.
    """

    def __init__(self, name, *, network=None, subsystem=None, regions=None, safety=None,
                 spec=None, synthesis=None, heterogeneity=None):
        text = to_toml(name=name, network=network, subsystem=subsystem,
                       heterogeneity=heterogeneity, regions=regions, safety=safety, spec=spec,
                       synthesis=synthesis)
        self._init(text, "<smallgain.Case>", None)

    @classmethod
    def from_toml(cls, text, name="<string>"):
        """A case from case-file text; ``name`` is what its error messages show."""
        case = cls.__new__(cls)
        case._init(text, name, None)
        return case

    def _init(self, text, name, path):
        try:
            summary = _native.parse_case(text, name)
        except CaseError as e:
            raise CaseError(_with_source_line(str(e), text)) from None
        self.text = text
        self.source = name
        self.path = path
        self.summary = json.loads(summary)

    @property
    def name(self):
        return self.summary["name"]

    @property
    def count(self):
        """Subsystems in the network."""
        return self.summary["count"]

    @property
    def states(self):
        return list(self.summary["states"])

    def check(self):
        """What ``smallgain check`` checks (every subsystem's problem is built); returns the
        summary dict (with ``notes``). Raises :class:`CaseError`."""
        try:
            return json.loads(_native.check_case(self.text, self.source))
        except CaseError as e:
            raise CaseError(_with_source_line(str(e), self.text)) from None

    def run(self, workers=None, cache=None, progress=None, *, out=None, method=None,
            in_process=False, plots=False, gain_rounds=None, job_timeout=None, forms=None,
            verbose=False):
        """Certifies the network: ``smallgain run`` (the same pipeline, cache and worker
        processes). Returns a :class:`Report` (also written to ``out``/report.json; default a
        fresh temporary directory).

        ``workers``: worker processes (default: available cores); ``in_process=True`` solves on
        this thread instead. ``cache``: a result-cache directory. ``method``: search, fixed,
        relaxation or cegis. ``plots``: also write the CLI's plots next to the report.
        ``forms``: the certificate forms to try, e.g. ``"sos"`` for the paper's method alone or
        ``"tube,sos"`` (default: the case's ``[synthesis] forms``, else all).

        Quiet by default: nothing is printed. What ``smallgain run`` would print (the summary,
        warnings, notes) goes to the ``smallgain`` logger (warnings at WARNING, the rest at
        INFO; ``logging.basicConfig(level=logging.INFO)`` shows it), and each finished job is a
        DEBUG record. ``progress``: ``None`` (no progress), ``True`` (a tqdm bar; tqdm must be
        installed) or a callable ``progress(done, total)`` called as jobs finish.
        ``verbose=True`` prints the CLI's output on the terminal instead of logging it.
        """
        from ._report import Report

        out = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="smallgain-")
        os.makedirs(out, exist_ok=True)
        path = self.path
        if path is None:
            path = os.path.join(out, "case.toml")
            with open(path, "w", encoding="utf-8") as f:
                f.write(self.text)
        worker = None
        if not in_process:
            if not sys.executable:
                raise Error("no Python executable to start worker processes from; "
                            "use in_process=True")
            worker = [sys.executable, "-c", _WORKER_LINE]
        options = {
            "out": out,
            "workers": workers,
            "in_process": bool(in_process),
            "cache": os.fspath(cache) if cache is not None else None,
            "method": method,
            "gain_rounds": gain_rounds,
            "plots": bool(plots),
            "job_timeout": job_timeout,
            "worker_program": worker,
            "forms": forms,
        }
        observer = _Progress(progress)
        # The worker pool's signal handling takes SIGINT while it runs; give it back after.
        main = threading.current_thread() is threading.main_thread()
        old = signal.getsignal(signal.SIGINT) if main else None
        try:
            with _quiet.captured(enabled=not verbose) as cap:
                observer.file = cap.stderr
                try:
                    code, report = _native.run_case(path, json.dumps(options), observer.update)
                finally:
                    observer.close()
        finally:
            if main and old is not None:
                signal.signal(signal.SIGINT, old)
        return Report(report, exit_code=code)

    def __repr__(self):
        return f"<smallgain.Case {self.name!r}: {self.count} subsystems, from {self.source}>"


class _Progress:
    """The pipeline's (done, total) observer: a DEBUG record per finished job, and the caller's
    ``progress``: a tqdm bar (``True``) or a callable."""

    def __init__(self, progress):
        self.bar, self.call, self.file = None, None, None
        if progress is True:
            try:
                # tqdm.auto's notebook bar needs ipywidgets; without it the plain bar.
                import importlib.util

                if importlib.util.find_spec("ipywidgets") is not None:
                    from tqdm.auto import tqdm
                else:
                    from tqdm import tqdm
            except ImportError:
                raise ImportError("progress=True draws a tqdm bar: pip install tqdm (or pass "
                                  "a callable progress(done, total))") from None
            self._tqdm = tqdm
        elif callable(progress):
            self.call = progress
        elif progress not in (None, False):
            raise TypeError("progress: expected None, True (a tqdm bar) or a callable "
                            f"progress(done, total), found {progress!r}")
        self.tqdm = progress is True

    def update(self, done, total):
        _quiet.log.debug("jobs %d/%d", done, total)
        if self.call is not None:
            self.call(done, total)
        elif self.tqdm:
            if self.bar is None:
                self.bar = self._tqdm(total=total, desc="jobs", unit="job", file=self.file)
            self.bar.total = total
            self.bar.n = done
            self.bar.refresh()

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
