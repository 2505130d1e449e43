"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated`` (and may expose ``check_request``);
:data:`GENERATORS` maps a certificate kind, as written after ``certificate`` in a system file, to the
generator of the module its row in :data:`certify.dsl.kinds.KINDS` names, imported on first use.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from types import ModuleType

from certify.dsl import CertificateRequest, System
from certify.dsl.kinds import KINDS
from certify.dsl.requests import OPTIONS, ORDINARY_KINDS, REQUIRED, check_request
from certify.generators.base import Generated, GenerationFailed
from certify.generators.closed_loop import requested_region

Generator = Callable[[System, CertificateRequest], Generated]


def _module(kind: str) -> ModuleType:
    """The generator module of ``kind``, imported on first use: a run imports only the solvers its
    certificates need (a ``kalman`` check loads no cvxpy, scipy or matplotlib)."""
    return importlib.import_module(f"certify.generators.{KINDS[kind].generator}")


class _Generators(Mapping[str, Generator]):
    """Each kind's generator: ``generate`` of the module its row in :data:`~certify.dsl.kinds.KINDS`
    names, the module imported when the kind is first looked up."""

    def __getitem__(self, kind: str) -> Generator:
        if kind not in KINDS:
            raise KeyError(kind)
        generate: Generator = _module(kind).generate
        return generate

    def __iter__(self) -> Iterator[str]:
        return iter(KINDS)

    def __len__(self) -> int:
        return len(KINDS)


#: Each kind's generator, its module imported on first lookup.
GENERATORS: Mapping[str, Generator] = _Generators()


def validate(system: System) -> None:
    """Reject, before anything runs, a certificate line that cannot be answered as written.

    First the request table (:func:`certify.dsl.requests.check_request`: the kind fits the system, every
    option is known, of its type, in its range, and the required ones are there, and a kind about the
    closed loop has a law for every input), then the kind's own ``check_request``, where its module has
    one (``kalman`` has an input to control with and a known equilibrium, …), then, for a kind that
    needs a region, that it names a declared region bounding every state.

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line (or at the option at fault), or at the ``region`` line for
        a region that falls short.
    """
    for request in system.certificates:
        check_request(system, request)
        own_check = getattr(_module(request.kind), "check_request", None)
        if own_check is not None:
            own_check(system, request)
        if "region" in REQUIRED.get(request.kind, frozenset()):
            requested_region(system, request)


__all__ = ["GENERATORS", "OPTIONS", "ORDINARY_KINDS", "GenerationFailed", "Generated", "Generator",
           "validate"]
