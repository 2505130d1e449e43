"""certify: machine-checked certificates for control systems.

>>> import certify
>>> system = certify.load("systems/double_integrator.sys")
>>> result = certify.check(system, samples=0)    # generators find, the kernel checks
>>> result.verdict
'verified'
>>> result.certificates[0].values["rank"]
2
>>> written = certify.write(result, proofs="proofs", reports=None)
>>> str(written.proof)
'proofs/double_integrator.cert.json'

The public API is ``load``, ``check`` and ``write``, ``from_control`` and ``to_control`` (python-control
``StateSpace`` in and out, :mod:`certify.interop`), the result types ``CheckResult`` and
``CertificateResult`` (claims as the certificate's text in ``.claims``, as Python values —
``Fraction``, ``int``, ``bool``, :class:`Interval` — in ``.values``), and ``__version__``.
Heavy modules (sympy, numpy) are imported on first use, so that ``import certify``, ``certify
verify`` and ``import certify.kernel`` load only the standard library and python-flint.
"""

from __future__ import annotations

import typing as _typing

from certify.version import __version__

if _typing.TYPE_CHECKING:  # for type checkers only: at run time the names below load on first use
    import os

    from certify.dsl import System
    from certify.interop import from_control, to_control
    from certify.pipeline import Written
    from certify.results import CertificateResult, CheckResult, Interval

#: Names imported from ``certify.results`` (standard library only) and ``certify.interop`` on first use.
_RESULTS = ("CheckResult", "CertificateResult", "Interval")
_INTEROP = ("from_control", "to_control")


def load(path: str | os.PathLike[str]) -> System:
    """Parse a system file.

    Parameters
    ----------
    path : str or PathLike
        A system file (docs/dsl.md).

    Raises
    ------
    certify.errors.InputError
        For bad input, as ``file:line:col: message``.
    """
    from certify.dsl import load as _load

    return _load(path)


def check(system: System, samples: int = 48) -> CheckResult:
    """Generate and kernel-check every certificate the system asks for; nothing is written.

    Parameters
    ----------
    system : System
        From :func:`load`.
    samples : int
        Initial conditions simulated per certified set as a double-check (0: no simulation).
    """
    from certify.pipeline import check as _check

    return _check(system, samples=samples)


def write(result: CheckResult, proofs: str | os.PathLike[str] = "proofs",
          reports: str | os.PathLike[str] | None = "reports") -> Written:
    """Write what ``certify check`` writes: ``proofs/NAME.cert.json``, then the HTML and PDF reports.

    Parameters
    ----------
    result : CheckResult
        From :func:`check`.
    proofs : str or PathLike
        Folder of the certificate file.
    reports : str or PathLike or None
        Folder of the reports; None writes the certificate only.

    Returns
    -------
    certify.pipeline.Written
        ``.proof`` (the certificate's path), ``.reports`` (paths) and ``.report_error`` (None, or why the
        reports could not be written: the certificate is written first and kept).
    """
    from pathlib import Path

    from certify.pipeline import write_outputs

    return write_outputs(result, Path(proofs), None if reports is None else Path(reports))


def __getattr__(name: str) -> _typing.Any:
    if name in _RESULTS:
        from certify import results

        return getattr(results, name)
    if name in _INTEROP:
        from certify import interop

        return getattr(interop, name)
    raise AttributeError(f"module 'certify' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API only (not ``annotations`` or the submodules loaded so far)."""
    return sorted(__all__)


__all__ = ["CertificateResult", "CheckResult", "Interval", "__version__", "check", "from_control", "load",
           "to_control", "write"]
