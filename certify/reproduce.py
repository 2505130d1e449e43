"""``certify reproduce``: recompute the published results of the source documents, number by number.

Each :class:`Claim` is a number a seed prints (transcribed here as the claim to test, never as an
expected value) and a way to recompute it from kernel-verified certificates. The verdict is
``reproduced`` when the recomputed value is certified and equal to the published one, ``differs``
when it is certified and different, and ``not_reproduced`` when certify could not certify it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from flint import fmpq, fmpq_mat

from certify.dsl import parse
from certify.pipeline import check
from certify.results import VERIFIED, CertificateResult

SEED_000 = "seed 000"

#: The two linear examples of seed 000 §2.5, as the seed states them (A, B).
SEED_000_SYSTEMS = {
    "Ex. 2.10": """
system seed000_double_integrator
source "seed 000, Example 2.10"
state q, v
input u
let A = [[0, 1], [0, 0]]
let B = [[0], [1]]
der [q, v] = A*[q, v] + B*u
certificate kalman
""",
    "Ex. 2.11": """
system seed000_uncontrollable
source "seed 000, Example 2.11"
state x1, x2
input u
let A = [[1, 0], [0, 2]]
let B = [[1], [0]]
der [x1, x2] = A*[x1, x2] + B*u
certificate kalman
""",
}


@dataclass(frozen=True)
class Claim:
    """A published number and how certify recomputes it from a verified Kalman certificate."""

    source: str
    example: str
    quantity: str
    published: str
    recompute: Callable[[CertificateResult], str]


def _matrix(entries: list[list[Any]]) -> fmpq_mat:
    return fmpq_mat([[fmpq(*map(int, e.split("/"))) if "/" in e else fmpq(int(e)) for e in row]
                     for row in entries])


def _controllability(cert: CertificateResult) -> fmpq_mat:
    a = _matrix(cert.instantiation["A"])
    b = _matrix(cert.instantiation["B"])
    blocks, block = [], b
    for _ in range(a.nrows()):
        blocks.append(block)
        block = a * block
    return fmpq_mat([[blk[i, j] for blk in blocks for j in range(blk.ncols())] for i in range(a.nrows())])


def _show(matrix: fmpq_mat) -> str:
    return "[" + ", ".join("[" + ", ".join(str(matrix[i, j]) for j in range(matrix.ncols())) + "]"
                           for i in range(matrix.nrows())) + "]"


CLAIMS = [
    Claim(SEED_000, "Ex. 2.10", "controllability matrix C = [B AB]", "[[0, 1], [1, 0]]",
          lambda c: _show(_controllability(c))),
    Claim(SEED_000, "Ex. 2.10", "det(C)", "-1", lambda c: str(_controllability(c).det())),
    Claim(SEED_000, "Ex. 2.10", "rank(C)", "2", lambda c: str(c.claims["rank"])),
    Claim(SEED_000, "Ex. 2.10", "controllable", "yes", lambda c: "yes" if c.claims["controllable"] else "no"),
    Claim(SEED_000, "Ex. 2.11", "controllability matrix C = [B AB]", "[[1, 1], [0, 0]]",
          lambda c: _show(_controllability(c))),
    Claim(SEED_000, "Ex. 2.11", "rank(C)", "1", lambda c: str(c.claims["rank"])),
    Claim(SEED_000, "Ex. 2.11", "controllable", "no", lambda c: "yes" if c.claims["controllable"] else "no"),
    Claim(SEED_000, "Ex. 2.11", "uncontrollable mode (x2(t) = e^{2t} x2(0))", "2",
          lambda c: ", ".join(c.claims["uncontrollable_modes"]) or "none"),
]


def reproduce_all(progress: Any = None) -> list[dict[str, str]]:
    """Recompute every claim; returns the ``claims`` list of ``certify reproduce --json``."""
    certificates: dict[str, CertificateResult] = {}
    task = progress.add_task("recomputing", total=len(SEED_000_SYSTEMS)) if progress else None
    for example, text in SEED_000_SYSTEMS.items():
        result = check(parse(text, f"<{example}>"))
        certificates[example] = result.certificates[0]
        if progress:
            progress.advance(task)
    rows = []
    for claim in CLAIMS:
        cert = certificates[claim.example]
        if cert.verdict != VERIFIED:
            recomputed, verdict = f"({cert.verdict})", "not_reproduced"
        else:
            recomputed = claim.recompute(cert)
            verdict = "reproduced" if recomputed == claim.published else "differs"
        rows.append({"source": f"{claim.source}, {claim.example}", "quantity": claim.quantity,
                     "published": claim.published, "recomputed": recomputed, "verdict": verdict})
    return rows
