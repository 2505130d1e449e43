"""Certificate generators: untrusted code that finds certificates for the kernel to check.

Each module exposes ``generate(system, request) -> Generated``; :data:`GENERATORS` maps a certificate
kind, as written after ``certificate`` in a system file, to its generator.
"""

from __future__ import annotations

from collections.abc import Callable

from certify.dsl import CertificateRequest, System
from certify.generators import kalman
from certify.generators.kalman import Generated

Generator = Callable[[System, CertificateRequest], Generated]

GENERATORS: dict[str, Generator] = {
    "kalman": kalman.generate,
}

__all__ = ["GENERATORS", "Generated", "Generator"]
