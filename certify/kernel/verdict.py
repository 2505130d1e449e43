"""Verdicts of obligations, certificates and documents.

Only the kernel constructs a ``"verified"`` verdict: its constructors below pass a private seal that
``__post_init__`` checks.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from dataclasses import fields as _fields

VERIFIED, REJECTED, INCONCLUSIVE = "verified", "rejected", "inconclusive"
_SEAL = object()


def combine(verdicts: Iterable[str]) -> str:
    """Rejected if any part is; verified only if there are parts and all are verified; else inconclusive."""
    vs = set(verdicts)
    return REJECTED if REJECTED in vs else VERIFIED if vs == {VERIFIED} else INCONCLUSIVE


class _Verdict:
    verdict: str
    _seal: object

    def __post_init__(self) -> None:
        if self.verdict not in (VERIFIED, REJECTED, INCONCLUSIVE):
            raise ValueError(f"unknown verdict '{self.verdict}'")
        if self.verdict == VERIFIED and self._seal is not _SEAL:
            raise ValueError("only the kernel constructs a verified verdict")

    def to_dict(self) -> dict[str, object]:
        """JSON form (docs/formats.md, summary; without ``evidence``)."""
        values = {f.name: getattr(self, f.name) for f in _fields(self)}  # type: ignore[arg-type]
        return {k: [y.to_dict() if isinstance(y, _Verdict) else y for y in x] if isinstance(x, list)
                else dict(x) if isinstance(x, dict) else x for k, x in values.items() if k != "_seal"}


@dataclass(frozen=True)
class ObligationVerdict(_Verdict):
    """One obligation: its name, the method used (``exact`` or ``rigorous``), the verdict and why."""

    name: str
    method: str
    verdict: str
    detail: str
    _seal: object = field(default=None, repr=False, compare=False, kw_only=True)


@dataclass(frozen=True)
class CertificateVerdict(_Verdict):
    """One certificate: verified only if every obligation is and the claims follow from them.

    ``statement`` is what the certificate says, written by the kernel from what it read and checked
    (``certify.kernel.statements``), and ``conclusion`` the same in a few words for summary lines; they
    are proved only when ``verdict`` is ``verified``.
    """

    id: str
    kind: str
    theorem: str
    verdict: str
    conclusion: str
    statement: str
    claims: dict[str, object]
    obligations: list[ObligationVerdict]
    _seal: object = field(default=None, repr=False, compare=False, kw_only=True)


@dataclass(frozen=True)
class DocumentVerdict(_Verdict):
    """A certificate document; ``error`` names the failing step when the document itself is rejected.

    ``system_hash`` and ``dynamics`` (``"der x = …"`` lines) show which system was checked, so that a
    swapped system is visible; both are empty when the document could not be read.
    """

    system: str
    verdict: str
    certificates: list[CertificateVerdict]
    error: str | None
    system_hash: str = ""
    dynamics: list[str] = field(default_factory=list)
    _seal: object = field(default=None, repr=False, compare=False, kw_only=True)


def obligation(name: str, method: str, verdict: str, detail: str) -> ObligationVerdict:
    """Kernel-side constructor of an obligation verdict."""
    return ObligationVerdict(name, method, verdict, detail, _seal=_SEAL)


def certificate(id: str, kind: str, theorem: str, words: tuple[str, str], claims: dict[str, object],
                obligations: list[ObligationVerdict]) -> CertificateVerdict:
    """Kernel-side constructor; ``words`` are the conclusion and the statement; the verdict is combined
    from the obligations."""
    verdict = combine(o.verdict for o in obligations)
    return CertificateVerdict(id, kind, theorem, verdict, *words, claims, obligations, _seal=_SEAL)


def document(system: str, certificates: list[CertificateVerdict], error: str | None = None,
             system_hash: str = "", dynamics: list[str] | None = None) -> DocumentVerdict:
    """Kernel-side constructor; rejected when ``error`` is set, else combined from the certificates."""
    verdict = REJECTED if error is not None else combine(c.verdict for c in certificates)
    return DocumentVerdict(system, verdict, certificates, error, system_hash, dynamics or [], _seal=_SEAL)
