"""Kalman controllability certificates for linear systems and linearizations at an equilibrium.

Untrusted: this module finds the hints (a non-zero minor, left null vectors, PBH eigenvectors) with
sympy's exact arithmetic and measures the floating-point picture with numpy; the kernel
(:mod:`certify.kernel.kalman`) checks every obligation.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy

from certify.dsl import CertificateRequest, System
from certify.errors import InputError
from certify.generators.base import Generated, certificate_id
from certify.generators.exact import integer_vector, matrix_entries, rational_string

THEOREM_LINEAR = {
    "name": "Kalman rank condition",
    "citation": "R. E. Kalman, Y. C. Ho, K. S. Narendra, Controllability of linear dynamical systems, "
    "Contrib. Differential Equations 1 (1963); seed 000, Theorem 2.5; PBH test for the uncontrollable modes",
}
THEOREM_LINEARIZED = {
    "name": "Kalman rank condition for the linearization at an equilibrium",
    "citation": "Kalman rank condition (seed 000, Theorem 2.5) applied to the Jacobian linearization; "
    "a controllable linearization implies local controllability of the nonlinear system "
    "(E. D. Sontag, Mathematical Control Theory, 2nd ed., Springer 1998, linearization principle)",
}

#: Floating-point condition number above which the evidence carries a warning.
ILL_CONDITIONED = 1e8


def linearization(system: System, equilibrium: str | None) -> tuple[sympy.Matrix, sympy.Matrix]:
    """Exact Jacobians A = ∂f/∂x and B = ∂f/∂u at the equilibrium (the origin when ``None``)."""
    f = system.f()
    values = system.parameter_values()
    if equilibrium is None:
        point = {s: sympy.Integer(0) for s in [*system.states, *system.inputs]}
    else:
        state, inputs = system.equilibrium_point(equilibrium)
        point = {**state, **inputs}
    a = f.jacobian(system.states).subs(values).subs(point)
    b = f.jacobian(system.inputs).subs(values).subs(point)
    return a.applyfunc(_exact), b.applyfunc(_exact)


def _exact(value: sympy.Expr) -> sympy.Expr:
    """Simplify a numeric entry exactly, so that zeros and rationals are recognised as such."""
    return value if value.is_Rational else sympy.simplify(value)


def controllability_matrix(a: sympy.Matrix, b: sympy.Matrix) -> sympy.Matrix:
    """C = [B, AB, …, A^{n−1}B]."""
    blocks, block = [], b
    for _ in range(a.rows):
        blocks.append(block)
        block = a * block
    return sympy.Matrix.hstack(*blocks)


def _pivots(matrix: sympy.Matrix) -> list[int]:
    return list(matrix.rref(simplify=True)[1])


def _modes(a: sympy.Matrix, b: sympy.Matrix) -> list[dict[str, Any]]:
    """Rational eigenvalues λ of A with left eigenvectors w, wᵀ(A − λI) = 0 and wᵀB = 0 (PBH)."""
    n = a.rows
    modes = []
    for lam in sorted((ev for ev in a.eigenvals() if ev.is_Rational), key=sympy.default_sort_key):
        stacked = sympy.Matrix.hstack(a - lam * sympy.eye(n), b)
        for w in stacked.T.nullspace():
            modes.append({"eigenvalue": rational_string(lam),
                          "left_eigenvector": [rational_string(x) for x in integer_vector(w)]})
    return modes


def _evidence(c: sympy.Matrix, rank: int) -> dict[str, Any]:
    """Float SVD rank and conditioning of C, with a warning when they disagree with the exact rank."""
    numeric = np.array(c.evalf(), dtype=float)
    sv = np.linalg.svd(numeric, compute_uv=False)
    float_rank = int(np.linalg.matrix_rank(numeric))
    kept = sv[:rank] if rank else sv[:1]
    condition = float(kept[0] / kept[-1]) if rank and kept[-1] > 0 else float("inf")
    warnings = []
    if float_rank != rank:
        warnings.append(f"floating-point SVD rank {float_rank} disagrees with the exact rank {rank}")
    if condition > ILL_CONDITIONED:
        warnings.append(f"controllability matrix is ill-conditioned (condition number {condition:.3g})")
    return {"float_rank": float_rank, "singular_values": [float(s) for s in sv],
            "condition_number": condition, "warnings": warnings}


def generate(system: System, request: CertificateRequest) -> Generated:
    """Build the Kalman certificate requested for ``system``.

    Raises
    ------
    InputError
        If the request names an unknown equilibrium, or asks for the origin of a nonlinear system.
    """
    if request.at is not None and request.at not in system.equilibria:
        raise InputError(f"unknown equilibrium '{request.at}'", request.loc.file, request.loc.line,
                         request.loc.column)
    if request.at is None and not system.is_linear():
        raise InputError("'certificate kalman' on a nonlinear system needs 'at EQUILIBRIUM'",
                         request.loc.file, request.loc.line, request.loc.column)
    a, b = linearization(system, request.at)
    n = a.rows
    c = controllability_matrix(a, b)
    cols = _pivots(c)
    rows = _pivots(c.T)
    rank = len(cols)
    obligations: list[dict[str, Any]] = [
        {"name": "equilibrium", "method": "exact", "hint": {}},
        {"name": "linearization", "method": "exact", "hint": {}},
        {"name": "rank_lower_bound", "method": "exact" if all(e.is_Rational for e in c) else "rigorous",
         "hint": {"rows": rows, "cols": cols}},
    ]
    modes: list[dict[str, Any]] = []
    if rank < n:
        null = [[rational_string(x) for x in integer_vector(w)] for w in c.T.nullspace()]
        modes = _modes(a, b)
        obligations.append({"name": "rank_upper_bound", "method": "exact",
                            "hint": {"left_null_vectors": null}})
        obligations.append({"name": "uncontrollable_modes", "method": "exact", "hint": {"modes": modes}})
    at = request.at
    certificate = {
        "id": certificate_id(request),
        "kind": "kalman",
        "theorem": THEOREM_LINEARIZED if at else THEOREM_LINEAR,
        "instantiation": {"equilibrium": at, "A": matrix_entries(a), "B": matrix_entries(b)},
        "claims": {"n": n, "rank": rank, "controllable": rank == n,
                   "uncontrollable_modes": [m["eigenvalue"] for m in modes],
                   "modes_complete": len(modes) == n - rank},
        "obligations": obligations,
    }
    return Generated(certificate, _evidence(c, rank))
