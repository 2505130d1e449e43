"""Seed 000 §2.5, Examples 2.10 and 2.11: the Kalman rank test of two linear systems, recomputed from their
kernel-verified controllability certificates."""

from __future__ import annotations

from typing import Any

from flint import fmpq, fmpq_mat

from certify.reproduce.claim import SEED_000, Claim, equal
from certify.results import CertificateResult

#: The two linear examples of seed 000 §2.5 as the seed states them (A, B).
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
}


def _matrix(entries: list[list[Any]]) -> fmpq_mat:
    return fmpq_mat([[fmpq(*map(int, e.split("/"))) if "/" in e else fmpq(int(e)) for e in row]
                     for row in entries])


def controllability(cert: CertificateResult) -> fmpq_mat:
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
          equal(lambda c: _show(controllability(c)), "[[0, 1], [1, 0]]")),
    Claim(SEED_000, "Ex. 2.10", "det(C)", "-1", equal(lambda c: str(controllability(c).det()), "-1")),
    Claim(SEED_000, "Ex. 2.10", "rank(C)", "2", equal(_rank, "2")),
    Claim(SEED_000, "Ex. 2.10", "controllable", "yes", equal(_controllable, "yes")),
    Claim(SEED_000, "Ex. 2.11", "controllability matrix C = [B AB]", "[[1, 1], [0, 0]]",
          equal(lambda c: _show(controllability(c)), "[[1, 1], [0, 0]]")),
    Claim(SEED_000, "Ex. 2.11", "rank(C)", "1", equal(_rank, "1")),
    Claim(SEED_000, "Ex. 2.11", "controllable", "no", equal(_controllable, "no")),
    Claim(SEED_000, "Ex. 2.11", "uncontrollable mode (x2(t) = e^{2t} x2(0))", "2",
          equal(lambda c: ", ".join(c.claims["uncontrollable_modes"]) or "none", "2")),
]
