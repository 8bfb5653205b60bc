"""smallgain from Python: compositional barrier certificates for networks of stochastic control
systems.

The functions here call the same library code as the ``smallgain`` command line (a PyO3
extension, ``smallgain._native``); nothing runs the binary.

    >>> import smallgain
    >>> case = smallgain.load("examples/room.toml")
    >>> report = case.run(workers=2)
    >>> report.lower_bound, report.certificate(0).barrier_text

Errors are Python exceptions: :class:`CaseError` (rejected input, with FILE:LINE:COL),
:class:`NoCertificate`, :class:`Unverified`, all subclasses of :class:`Error`.
"""

from ._native import (  # noqa: F401
    CaseError,
    Error,
    InternalError,
    NoCertificate,
    Unverified,
    __version__,
)
from ._case import Case, load, to_toml  # noqa: F401
from ._report import Certificate, Report, Simulation  # noqa: F401

__all__ = [
    "Case",
    "CaseError",
    "Certificate",
    "Error",
    "InternalError",
    "NoCertificate",
    "Report",
    "Simulation",
    "Unverified",
    "load",
    "to_toml",
]
