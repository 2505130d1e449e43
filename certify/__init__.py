"""certify: machine-checked certificates for control systems.

>>> import certify
>>> system = certify.load("systems/double_integrator.sys")
>>> result = certify.check(system)       # generators find, the kernel checks
>>> result.verdict
'verified'

Heavy modules (sympy, numpy) are imported on first use, so that ``certify verify`` and
``import certify.kernel`` load only the standard library and python-flint.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__version__ = "0.1.0"

if TYPE_CHECKING:
    from certify.dsl import System
    from certify.results import CheckResult


def load(path: str) -> System:
    """Parse a system file; bad input raises :class:`certify.errors.InputError`."""
    from certify.dsl import load as _load

    return _load(path)


def check(system: System) -> CheckResult:
    """Generate and kernel-check every certificate the system asks for (nothing is written)."""
    from certify.pipeline import check as _check

    return _check(system)


__all__ = ["__version__", "check", "load"]
