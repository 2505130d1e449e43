"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated``; :data:`GENERATORS` maps a certificate
kind, as written after ``certificate`` in a system file, to its generator.
"""

from __future__ import annotations

from collections.abc import Callable

from certify.dsl import CertificateRequest, System
from certify.generators import identity, interval, kalman, lmi, roa, sos_lyapunov
from certify.generators.base import Generated, GenerationFailed

Generator = Callable[[System, CertificateRequest], Generated]

GENERATORS: dict[str, Generator] = {
    "kalman": kalman.generate,
    "lyapunov_lmi": lmi.generate,
    "sos_lyapunov": sos_lyapunov.generate,
    "region_of_attraction": roa.generate,
    "lyapunov_identity": identity.generate,
    "lasalle": identity.generate,
    "interval_lyapunov": interval.generate,
}

__all__ = ["GENERATORS", "GenerationFailed", "Generated", "Generator"]
