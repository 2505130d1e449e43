"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated`` (and may expose ``check_request``);
:data:`GENERATORS` maps a certificate kind, as written after ``certificate`` in a system file, to the
generator of the module its row in :data:`certify.dsl.kinds.KINDS` names.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from certify.dsl import CertificateRequest, System
from certify.dsl.kinds import KINDS
from certify.dsl.requests import OPTIONS, ORDINARY_KINDS, REQUIRED, check_request
from certify.generators.base import Generated, GenerationFailed
from certify.generators.closed_loop import requested_region

Generator = Callable[[System, CertificateRequest], Generated]

_MODULES = {name: importlib.import_module(f"certify.generators.{kind.generator}")
            for name, kind in KINDS.items()}
#: Each kind's generator: ``generate`` of the module its row in :data:`~certify.dsl.kinds.KINDS` names.
GENERATORS: dict[str, Generator] = {name: module.generate for name, module in _MODULES.items()}
#: Per-kind checks of a request before any work (an InputError on the certificate line): the module's
#: ``check_request``, where it has one.
CHECK_REQUEST: dict[str, Callable[[System, CertificateRequest], object]] = {
    name: module.check_request for name, module in _MODULES.items() if hasattr(module, "check_request")}


def validate(system: System) -> None:
    """Reject, before anything runs, a certificate line that cannot be answered as written.

    First the request table (:func:`certify.dsl.requests.check_request`: the kind fits the system, every
    option is known, of its type, in its range, and the required ones are there, and a kind about the
    closed loop has a law for every input), then the kind's own ``CHECK_REQUEST`` (``kalman`` has an
    input to control with and a known equilibrium, …), then, for a kind that needs a region, that it
    names a declared region bounding every state.

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line (or at the option at fault), or at the ``region`` line for
        a region that falls short.
    """
    for request in system.certificates:
        check_request(system, request)
        if request.kind in CHECK_REQUEST:
            CHECK_REQUEST[request.kind](system, request)
        if "region" in REQUIRED.get(request.kind, frozenset()):
            requested_region(system, request)


__all__ = ["GENERATORS", "OPTIONS", "ORDINARY_KINDS", "GenerationFailed", "Generated", "Generator",
           "validate"]
