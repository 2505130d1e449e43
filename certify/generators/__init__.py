"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated``; :data:`GENERATORS` maps a certificate
kind, as written after ``certificate`` in a system file, to its generator.
"""

from __future__ import annotations

from collections.abc import Callable

from certify.dsl import CertificateRequest, System
from certify.dsl.requests import OPTIONS, ORDINARY_KINDS, REQUIRED, check_request
from certify.generators import (
    composite,
    delay,
    feedback_linearizable,
    host,
    identity,
    interval,
    kalman,
    linearizing_law,
    lmi,
    relative_degree,
    roa,
    singular,
    sliding,
    sos_lyapunov,
)
from certify.generators.base import Generated, GenerationFailed
from certify.generators.closed_loop import requested_region

Generator = Callable[[System, CertificateRequest], Generated]

GENERATORS: dict[str, Generator] = {
    "kalman": kalman.generate,
    "lyapunov_lmi": lmi.generate,
    "sos_lyapunov": sos_lyapunov.generate,
    "region_of_attraction": roa.generate,
    "lyapunov_identity": identity.generate,
    "lasalle": identity.generate,
    "interval_lyapunov": interval.generate,
    "singular_perturbation": singular.generate,
    "delay_margin": delay.generate,
    "singular_perturbation_lyapunov": composite.generate,
    "sliding_mode": sliding.generate,
    "host": host.generate,
    "relative_degree": relative_degree.generate,
    "linearizing_law": linearizing_law.generate,
    "feedback_linearizable": feedback_linearizable.generate,
}


#: Per-kind checks of a request before any work (an InputError on the certificate line).
CHECK_REQUEST: dict[str, Callable[[System, CertificateRequest], None]] = {
    "kalman": kalman.check_request, "sliding_mode": sliding.check_request, "host": host.check_request,
    "feedback_linearizable": feedback_linearizable.check_request,
    "linearizing_law": linearizing_law.check_request}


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
