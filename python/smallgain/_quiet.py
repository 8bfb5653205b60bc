"""A quiet library: what the Rust library and its worker processes print while a call runs
(the CLI's summary on stdout, warnings and notes on stderr) becomes records of the
``smallgain`` logger instead of text on the terminal.

The file descriptors 1 and 2 are pointed at pipes for the duration of the call (the library
writes to them directly, and worker processes inherit them); a reader thread turns each line
into a record: ``warning:``, ``error`` and ``SOUNDNESS ALARM`` lines at WARNING, everything
else at INFO. A record is emitted as it arrives unless a handler of the ``smallgain`` logger
writes to one of the captured descriptors (``logging.basicConfig()`` in a script writes to
stderr, fd 2): then the records wait until the descriptors are restored, so that a record never
comes back through the pipe.
"""

import contextlib
import logging
import os
import sys
import threading

log = logging.getLogger("smallgain")

_WARNING_PREFIXES = ("warning", "error", "soundness alarm")


def level_of(line):
    """The logging level of one captured line."""
    return logging.WARNING if line.lstrip().lower().startswith(_WARNING_PREFIXES) else logging.INFO


def _handlers(logger):
    """The handlers a record of ``logger`` reaches (logging's last resort when there is none)."""
    out = []
    while logger is not None:
        out.extend(logger.handlers)
        if not logger.propagate:
            break
        logger = logger.parent
    if not out and logging.lastResort is not None:
        out.append(logging.lastResort)
    return out


def _writes_to(fds):
    """Whether a handler of the ``smallgain`` logger writes to one of ``fds``."""
    for h in _handlers(log):
        stream = getattr(h, "stream", None)
        if h is logging.lastResort:
            stream = sys.stderr
        try:
            if stream is not None and stream.fileno() in fds:
                return True
        except (AttributeError, OSError, ValueError):
            continue
    return False


class _Reader(threading.Thread):
    """Reads one pipe to its end, line by line, into records (or into ``held``)."""

    def __init__(self, fd, name, live, lines):
        super().__init__(name=f"smallgain-{name}", daemon=True)
        self.fd, self.live, self.lines = fd, live, lines
        self.held = []

    def run(self):
        with os.fdopen(self.fd, "rb") as f:
            for raw in f:
                line = raw.decode("utf-8", "replace").rstrip("\n")
                if not line.strip():
                    continue
                self.lines.append(line)
                if self.live:
                    log.log(level_of(line), "%s", line)
                else:
                    self.held.append(line)


class Capture:
    """What :func:`captured` yields: ``lines`` (every captured line, complete after the block)
    and ``stderr``, a text stream to the terminal's stderr for a progress bar (``sys.stderr``
    itself when it is not a captured descriptor, as in Jupyter)."""

    def __init__(self):
        self.lines = []
        self.stderr = sys.stderr
        self._own = None


def _fileno(stream):
    try:
        return stream.fileno()
    except (AttributeError, OSError, ValueError):
        return None


@contextlib.contextmanager
def captured(enabled=True):
    """Within the block, fd 1 and fd 2 go to the ``smallgain`` logger; yields a
    :class:`Capture`. ``enabled=False`` captures nothing (the CLI's output on the terminal, as
    ``smallgain run`` prints it)."""
    cap = Capture()
    if not enabled:
        yield cap
        return
    for s in (sys.stdout, sys.stderr):
        try:
            s.flush()
        except (AttributeError, OSError, ValueError):
            pass
    live = not _writes_to({1, 2})
    saved, readers = {}, []
    try:
        for fd, name in ((1, "stdout"), (2, "stderr")):
            r, w = os.pipe()
            saved[fd] = os.dup(fd)
            os.dup2(w, fd)
            os.close(w)
            reader = _Reader(r, name, live, cap.lines)
            reader.start()
            readers.append(reader)
        if _fileno(sys.stderr) in (1, 2):
            cap._own = os.fdopen(os.dup(saved[2]), "w", buffering=1, encoding="utf-8",
                                 errors="replace")
            cap.stderr = cap._own
        yield cap
    finally:
        if cap._own is not None:
            cap._own.close()
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        # A worker process that outlives the call keeps its end of the pipe open: do not wait
        # for it (its later lines are still logged).
        for reader in readers:
            reader.join(timeout=5.0)
        for reader in readers:
            reader.live = True
            held, reader.held = reader.held, []
            for line in held:
                log.log(level_of(line), "%s", line)
