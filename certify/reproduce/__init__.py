"""``certify reproduce``: recompute the published results of the source documents, number by number.

:mod:`certify.reproduce.claim` says what a claim is and how each kind of claim is evaluated; one module
per seed section lists its claims (:mod:`~certify.reproduce.seed_000` and
:mod:`~certify.reproduce.seed_000_nonlinear`, :mod:`~certify.reproduce.seed_001`,
:mod:`~certify.reproduce.crane` and :mod:`~certify.reproduce.sliding` for seed 002), and the systems some
of them recompute their claims on (``SYSTEMS``). :func:`reproduce_all` checks those systems and evaluates
every claim.
"""

from __future__ import annotations

from typing import Any

from certify.dsl import parse
from certify.pipeline import check
from certify.reproduce import crane, seed_000, seed_000_nonlinear, seed_001, sliding
from certify.results import VERIFIED, CertificateResult

#: The systems the claims are recomputed on, by the claims' ``example``.
SYSTEMS = {**seed_000.SYSTEMS, **seed_000_nonlinear.SYSTEMS, **seed_001.SYSTEMS}
CLAIMS = [*seed_000.CLAIMS, *seed_000_nonlinear.CLAIMS, *seed_001.CLAIMS, *crane.CLAIMS, *sliding.CLAIMS]


def reproduce_all(progress: Any = None) -> list[dict[str, str]]:
    """Recompute every claim; returns the ``claims`` list of ``certify reproduce --json``."""
    certificates: dict[str, CertificateResult] = {}
    task = progress.add_task("recomputing", total=len(SYSTEMS)) if progress else None
    for example, text in SYSTEMS.items():
        result = check(parse(text, f"<{example}>"), samples=0)
        certificates[example] = result.certificates[0]
        if progress:
            progress.advance(task)
    rows = []
    for claim in CLAIMS:
        cert = certificates.get(claim.example)
        if cert is not None and cert.verdict != VERIFIED:
            recomputed, verdict, note = f"({cert.verdict})", "not_reproduced", "the kernel did not verify it"
        else:
            recomputed, verdict, note = claim.evaluate(cert)
        rows.append({"source": f"{claim.source}, {claim.example}", "quantity": claim.quantity,
                     "published": claim.published, "recomputed": recomputed, "verdict": verdict,
                     "note": note})
    return rows
