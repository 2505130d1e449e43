"""The system-file language: parse ``systems/*.sys`` into a typed, exact :class:`System`.

>>> from certify.dsl import parse
>>> system = parse("system s\\nstate x\\ninput u\\nder x = -x + u\\n", "s.sys")
>>> system.f()
Matrix([[u - x]])

See ``docs/dsl.md`` for the language and ``docs/formats.md`` for :meth:`System.canonical`.
"""

from __future__ import annotations

from certify.dsl.model import (
    CERTIFICATE_KINDS,
    MAX_DIMENSION,
    MAX_FILE_BYTES,
    MAX_INPUTS,
    MAX_STATES,
    CertificateRequest,
    Equilibrium,
    Location,
    Parameter,
    Region,
    Scenario,
    System,
    Written,
)
from certify.dsl.parser import load, parse
from certify.dsl.printer import to_kernel

__all__ = [
    "CERTIFICATE_KINDS",
    "MAX_DIMENSION",
    "MAX_FILE_BYTES",
    "MAX_INPUTS",
    "MAX_STATES",
    "CertificateRequest",
    "Equilibrium",
    "Location",
    "Parameter",
    "Region",
    "Scenario",
    "System",
    "Written",
    "load",
    "parse",
    "to_kernel",
]
