"""``certify reproduce``: recompute the published results of the source documents, number by number.

Each :class:`Claim` is a number a seed prints (transcribed here as the claim to test, never as an
expected value) and a way to recompute it from kernel-verified certificates. The verdict is
``reproduced`` when the recomputed value is certified and equal to the published one, ``differs``
when it is certified and different, and ``not_reproduced`` when certify could not certify it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import fmpq, fmpq_mat

from certify.dsl import parse
from certify.pipeline import check
from certify.results import VERIFIED, CertificateResult

SEED_000, SEED_001 = "seed 000", "seed 001"

#: The systems the claims are recomputed on: the two linear examples of seed 000 §2.5 as the seed states
#: them (A, B), and Example 1 of seed 001 (24)–(26) with its classical computation-delay loop (28).
SYSTEMS = {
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
    "Example 1": """
system seed001_example1
source "seed 001, Example 1 (24)-(26): the control law computed online by the Newton flow"
perturbation eps
state x
fast u
der x = u + (1 + u^4)*x
der u = -(u + (2 + u^4)*x)/(1 + 4*u^3*x)
equilibrium origin: x = 0, u = 0
certificate singular_perturbation at origin
""",
    "Example 1, delay model (28)": """
system seed001_delay
source "seed 001, (28): the linearized loop of Example 1 with the exact control law delayed by T"
state x
input u
der x = x + u
feedback u = -2*x
certificate delay_margin
""",
}


@dataclass(frozen=True)
class Claim:
    """A published number and how certify recomputes it from a verified certificate.

    ``evaluate`` returns the recomputed value as text, the verdict (``reproduced`` or ``differs``) and
    a note saying why when they differ.
    """

    source: str
    example: str
    quantity: str
    published: str
    evaluate: Callable[[CertificateResult], tuple[str, str, str]]


def equal(recompute: Callable[[CertificateResult], str], published: str) -> Callable[
        [CertificateResult], tuple[str, str, str]]:
    """An exact claim: reproduced when the recomputed text is the published one."""
    def evaluate(cert: CertificateResult) -> tuple[str, str, str]:
        value = recompute(cert)
        return value, "reproduced" if value == published else "differs", ""
    return evaluate


def within(key: str, published: Fraction, slack: Fraction, why: str) -> Callable[
        [CertificateResult], tuple[str, str, str]]:
    """A published number: reproduced when it lies in the certified enclosure ``claims[key]`` (an
    interval of rationals) widened by ``slack`` (0 for an exact value, half a unit of the last printed
    digit for a decimal); ``why`` explains a difference (derived by hand, see the tests)."""
    def evaluate(cert: CertificateResult) -> tuple[str, str, str]:
        claim = cert.claims[key]
        if claim == "inf":
            return "+inf", "differs", why
        lo, hi = (Fraction(x) for x in claim)
        shown = _outward(lo, hi)
        ok = lo - slack <= published <= hi + slack
        return shown, "reproduced" if ok else "differs", "" if ok else why
    return evaluate


def _outward(lo: Fraction, hi: Fraction, digits: int = 8) -> str:
    """``[lo, hi]`` in decimals rounded outward, so that the text still encloses the value."""
    def text(units: int) -> str:
        sign, units = "-" if units < 0 else "", abs(units)
        return f"{sign}{units // 10**digits}.{units % 10**digits:0{digits}d}"
    return f"[{text(math.floor(lo * 10**digits))}, {text(math.ceil(hi * 10**digits))}]"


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


def _rank(c: CertificateResult) -> str:
    return str(c.claims["rank"])


def _controllable(c: CertificateResult) -> str:
    return "yes" if c.claims["controllable"] else "no"


CLAIMS = [
    Claim(SEED_000, "Ex. 2.10", "controllability matrix C = [B AB]", "[[0, 1], [1, 0]]",
          equal(lambda c: _show(_controllability(c)), "[[0, 1], [1, 0]]")),
    Claim(SEED_000, "Ex. 2.10", "det(C)", "-1", equal(lambda c: str(_controllability(c).det()), "-1")),
    Claim(SEED_000, "Ex. 2.10", "rank(C)", "2", equal(_rank, "2")),
    Claim(SEED_000, "Ex. 2.10", "controllable", "yes", equal(_controllable, "yes")),
    Claim(SEED_000, "Ex. 2.11", "controllability matrix C = [B AB]", "[[1, 1], [0, 0]]",
          equal(lambda c: _show(_controllability(c)), "[[1, 1], [0, 0]]")),
    Claim(SEED_000, "Ex. 2.11", "rank(C)", "1", equal(_rank, "1")),
    Claim(SEED_000, "Ex. 2.11", "controllable", "no", equal(_controllable, "no")),
    Claim(SEED_000, "Ex. 2.11", "uncontrollable mode (x2(t) = e^{2t} x2(0))", "2",
          equal(lambda c: ", ".join(c.claims["uncontrollable_modes"]) or "none", "2")),
    Claim(SEED_001, "Example 1", "ε* of the linearization (§4.3.1: stable for ε < 1)", "1",
          within("eps_star", Fraction(1), Fraction(0),
                 "the first positive root of the linearization's Hurwitz conditions is not 1")),
    Claim(SEED_001, "Example 1, delay model (28)", "critical delay T* (Nyquist: T > ln 2 ≈ 0.7)",
          "ln 2 ≈ 0.693", within("delay_margin", Fraction(693147, 10**6), Fraction(1, 2000),
                                 "s − 1 + 2e^{−sT} has its imaginary-axis crossing at |jω − 1| = 2, so "
                                 "ω = √3 and ωT = π/3: T* = π/(3√3) ≈ 0.6046 < ln 2 ≈ 0.693, so the loop "
                                 "is already unstable for delays between the two")),
]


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
        cert = certificates[claim.example]
        if cert.verdict != VERIFIED:
            recomputed, verdict, note = f"({cert.verdict})", "not_reproduced", "the kernel did not verify it"
        else:
            recomputed, verdict, note = claim.evaluate(cert)
        rows.append({"source": f"{claim.source}, {claim.example}", "quantity": claim.quantity,
                     "published": claim.published, "recomputed": recomputed, "verdict": verdict,
                     "note": note})
    return rows
