"""What every generator returns, and how it says that it found nothing."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from certify.certified_sets import CertifiedSet, TrackingClaim
from certify.dsl import CertificateRequest
from certify.kernel.errors import FormatError
from certify.kernel.obligations import certificate_id as kernel_certificate_id


def certificate_id(request: CertificateRequest) -> str:
    """``KIND[@EQUILIBRIUM][:NAME]``: the id the kernel derives from the certificate (docs/formats.md)."""
    return kernel_certificate_id(request.kind, request.at, request.name)


class GenerationFailed(Exception):
    """The generator found no certificate (an infeasible SDP, a rounding that never became exact).

    The certificate's verdict is then *inconclusive*: failing to find a proof proves nothing.
    """


@dataclass
class Generated:
    """A certificate (pure data, exact numbers), the evidence found beside it, and the set it certifies.

    Attributes
    ----------
    certificate : dict
        The certificate of docs/formats.md.
    evidence : dict
        Floating-point observations (solver status, float rank, …): evidence, never proof.
    certified_set : CertifiedSet, optional
        The set whose trajectories the simulation double-check samples.
    tracking : TrackingClaim, optional
        A model-following certificate's bounds set on the plant, for the simulation double-check of
        :mod:`certify.simulate.tracking` (which integrates the plant under both loops).
    """

    certificate: dict[str, Any]
    evidence: dict[str, Any] = field(default_factory=dict)
    certified_set: CertifiedSet | None = None
    tracking: TrackingClaim | None = None


T = TypeVar("T")


def read_back(instantiate: Callable[[Mapping[str, object], Any, str], T], cert: dict[str, Any],
              canonical: Any) -> T:
    """The kernel's reading of a certificate the generator is building (``instantiate`` of its kernel module):
    its leaf checks are the generator's tests; a certificate that does not read back is a GenerationFailed."""
    try:
        return instantiate(cert, canonical, "certificate")
    except FormatError as e:
        raise GenerationFailed(f"the certificate does not read back: {e}") from None
