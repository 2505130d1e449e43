"""Kalman controllability certificates for linear systems and linearizations at an equilibrium.

Untrusted: this module finds the hints (a non-zero minor, left null vectors W, the map Ā with WA = ĀW) with
sympy's exact arithmetic and measures the floating-point picture with numpy; the kernel
(:mod:`certify.kernel.kalman`) checks every obligation.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy
from flint import fmpq, fmpq_poly

from certify.dsl import CertificateRequest, System
from certify.dsl.printer import to_kernel
from certify.generators.base import Generated, certificate_id
from certify.generators.closed_loop import request_error
from certify.generators.exact import integer_vector, matrix_entries
from certify.generators.relative_degree import outputs
from certify.kernel.roots import algebraic_names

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

THEOREM_OBSERVABLE = {
    "name": "Kalman rank condition for observability",
    "citation": "R. E. Kalman, On the general theory of control systems, Proc. 1st IFAC Congress (1960): "
    "(A, C) is observable iff rank [C; CA; …; CA^(n−1)] = n, i.e. (Aᵀ, Cᵀ) is controllable (duality); PBH "
    "test for the unobservable modes",
}
THEOREM_OBSERVABLE_LINEARIZED = {
    "name": "Kalman rank condition for observability of the linearization at an equilibrium",
    "citation": "Kalman rank condition for observability (duality with seed 000, Theorem 2.5) applied to the "
    "Jacobian linearization (A, C) = (∂f/∂x, ∂h/∂x) at the equilibrium",
}

THEOREM_DISCRETE = {
    "name": "Kalman rank condition for discrete-time systems",
    "citation": "R. E. Kalman, Y. C. Ho, K. S. Narendra, Controllability of linear dynamical systems, "
    "Contrib. Differential Equations 1 (1963); R. E. Kalman, J. E. Bertram, Control system analysis and "
    "design via the second method of Lyapunov II: discrete-time systems, J. Basic Eng. 82 (1960): "
    "x⁺ = Ax + Bu reaches every state from every state within n steps iff rank [B AB … A^(n−1)B] = n; "
    "PBH test for the unreachable modes",
}
THEOREM_DISCRETE_LINEARIZED = {
    "name": "Kalman rank condition for the linearization of a discrete-time system at a fixed point",
    "citation": "Kalman rank condition for discrete-time systems applied to the Jacobian linearization at a "
    "fixed point f(x*, u*) = x*; a reachable linearization implies local controllability of the nonlinear "
    "map (E. D. Sontag, Mathematical Control Theory, 2nd ed., Springer 1998, linearization principle)",
}
THEOREM_OBSERVABLE_DISCRETE = {
    "name": "Kalman rank condition for observability of discrete-time systems",
    "citation": "R. E. Kalman, On the general theory of control systems, Proc. 1st IFAC Congress (1960): "
    "x⁺ = Ax + Bu, y = Cx determines x_0 from y_0, …, y_(n−1) iff rank [C; CA; …; CA^(n−1)] = n (duality "
    "with reachability); PBH test for the unobservable modes",
}
THEOREM_OBSERVABLE_DISCRETE_LINEARIZED = {
    "name": "Kalman rank condition for observability of the linearization of a discrete-time system at a "
    "fixed point",
    "citation": "Kalman rank condition for observability of discrete-time systems applied to the Jacobian "
    "linearization (A, C) = (∂f/∂x, ∂h/∂x) at the fixed point f(x*, u*) = x*",
}
#: The theorems of each kind, (linear system, linearization), by time domain (discrete: True).
THEOREMS = {("kalman", False): (THEOREM_LINEAR, THEOREM_LINEARIZED),
            ("kalman", True): (THEOREM_DISCRETE, THEOREM_DISCRETE_LINEARIZED),
            ("observability", False): (THEOREM_OBSERVABLE, THEOREM_OBSERVABLE_LINEARIZED),
            ("observability", True): (THEOREM_OBSERVABLE_DISCRETE, THEOREM_OBSERVABLE_DISCRETE_LINEARIZED)}

#: Floating-point condition number above which the evidence carries a warning.
ILL_CONDITIONED = 1e8


def _point(system: System, equilibrium: str | None) -> dict[sympy.Symbol, sympy.Expr]:
    if equilibrium is None:
        return {s: sympy.Integer(0) for s in [*system.states, *system.inputs]}
    state, inputs = system.equilibrium_point(equilibrium)
    return {**state, **inputs}


def jacobian_at(exprs: sympy.Matrix, variables: list[sympy.Symbol], system: System,
              equilibrium: str | None) -> sympy.Matrix:
    """∂exprs/∂variables at the equilibrium (the origin when ``None``), exact."""
    if not variables or not exprs.rows:  # no inputs (B is n × 0), or no outputs
        return sympy.zeros(exprs.rows, len(variables))
    at = exprs.jacobian(variables).subs(system.parameter_values()).subs(_point(system, equilibrium))
    return at.applyfunc(_exact)


def linearization(system: System, equilibrium: str | None) -> tuple[sympy.Matrix, sympy.Matrix]:
    """Exact Jacobians A = ∂f/∂x and B = ∂f/∂u at the equilibrium (the origin when ``None``)."""
    f = system.f()
    a, b = (jacobian_at(f, v, system, equilibrium) for v in (system.states, system.inputs))
    return a, b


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


def _quotient(a: sympy.Matrix, w: sympy.Matrix) -> sympy.Matrix:
    """Ā with WA = ĀW: the map A induces on the row span of W (A-invariant when WC = 0), (WAWᵀ)(WWᵀ)⁻¹."""
    return (w * a * w.T) * (w * w.T).inv()


def _mode_names(quotient: sympy.Matrix) -> list[str]:
    """The eigenvalues of Ā as the kernel names them (:func:`certify.kernel.roots.algebraic_names`)."""
    coeffs = quotient.charpoly().all_coeffs()[::-1]
    return algebraic_names(fmpq_poly([fmpq(int(c.p), int(c.q)) for c in coeffs]))


def _evidence(c: sympy.Matrix, rank: int) -> dict[str, Any]:
    """Float SVD rank and conditioning of C, with a warning when they disagree with the exact rank.

    C (n × nm) has n singular values σ₁ ≥ … ≥ σₙ. Its condition number σ₁/σₙ is infinite when the exact
    rank r is below n, so it is then reported as such, beside σ₁/σ_r: the conditioning of the r
    non-zero singular values, i.e. of the controllable part.
    """
    numeric = np.array(c.evalf(), dtype=float)
    sv = np.linalg.svd(numeric, compute_uv=False)
    n = c.rows
    float_rank = int(np.linalg.matrix_rank(numeric))
    nonzero = float(sv[0] / sv[rank - 1]) if rank and sv[rank - 1] > 0 else None  # None: σ_r is 0 in floats
    evidence: dict[str, Any] = {"float_rank": float_rank, "singular_values": [float(s) for s in sv]}
    warnings = []
    if float_rank != rank:
        warnings.append(f"floating-point SVD rank {float_rank} disagrees with the exact rank {rank}")
    if rank == n:
        evidence["condition_number"] = nonzero
    else:
        evidence["condition_number"] = f"infinite (exact rank {rank} < {n})"
        if rank:
            evidence["condition_number_over_nonzero_singular_values"] = nonzero
    if nonzero is not None and nonzero > ILL_CONDITIONED:
        warnings.append(f"the rank test's matrix is ill-conditioned (σ₁/σ_{rank} = {nonzero:.3g})")
    evidence["warnings"] = warnings
    return evidence


def check_request(system: System, request: CertificateRequest) -> None:
    """Reject a Kalman request that cannot be answered (checked before anything runs).

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line: the system has no input, the request names an unknown
        equilibrium, or it asks for the origin of a nonlinear system.
    """
    if request.kind == "observability":
        hs = outputs(system, request)
        variables = [*system.states, *system.inputs]
        linear = all(h.is_polynomial(*variables) and sympy.Poly(h, *variables).total_degree() <= 1
                     for h in hs)
        if request.at is None and not linear:
            raise request_error(request, "'certificate observability' with nonlinear outputs needs "
                                         "'at EQUILIBRIUM'")
    elif not system.inputs:
        raise request_error(request, "kalman needs at least one input (declare it with 'input u'): "
                                     "controllability is about what the inputs can steer")
    if request.at is not None and request.at not in system.equilibria:
        raise request_error(request, f"unknown equilibrium '{request.at}'")
    if request.at is None and not system.is_linear():
        raise request_error(request, f"'certificate {request.kind}' on a nonlinear system needs "
                                     "'at EQUILIBRIUM'")


def generate(system: System, request: CertificateRequest) -> Generated:
    """Build the Kalman certificate requested for ``system`` (see :func:`check_request`): controllability of
    (A, B), or for ``observability`` that of (Aᵀ, Cᵀ) with C = ∂h/∂x of the outputs."""
    check_request(system, request)
    a, b = linearization(system, request.at)
    n, at, observe = a.rows, request.at, request.kind == "observability"
    if observe:
        hs = outputs(system, request)
        out = jacobian_at(sympy.Matrix(hs), system.states, system, at)
        c = controllability_matrix(a.T, out.T)
        word = "observable"
        instantiation = {"equilibrium": at, "outputs": [to_kernel(h) for h in hs], "A": matrix_entries(a),
                         "C": matrix_entries(out)}
        a = a.T
    else:
        c = controllability_matrix(a, b)
        word = "controllable"
        instantiation = {"equilibrium": at, "A": matrix_entries(a), "B": matrix_entries(b)}
    cols = _pivots(c)
    rows = _pivots(c.T)
    rank = len(cols)
    obligations: list[dict[str, Any]] = [
        {"name": "equilibrium", "method": "exact", "hint": {}},
        {"name": "linearization", "method": "exact", "hint": {}},
        {"name": "rank_lower_bound", "method": "exact" if all(e.is_Rational for e in c) else "rigorous",
         "hint": {"rows": rows, "cols": cols}},
    ]
    modes: list[str] = []
    if rank < n:
        null = sympy.Matrix([list(integer_vector(w)) for w in c.T.nullspace()])
        quotient = _quotient(a, null)
        modes = _mode_names(quotient)
        obligations.append({"name": "rank_upper_bound", "method": "exact",
                            "hint": {"left_null_vectors": matrix_entries(null)}})
        obligations.append({"name": f"un{word}_modes", "method": "exact",
                            "hint": {"quotient": matrix_entries(quotient)}})
    certificate = {
        "id": certificate_id(request),
        "kind": request.kind,
        "theorem": THEOREMS[request.kind, system.discrete][at is not None],
        "instantiation": instantiation,
        "claims": {"n": n, "rank": rank, word: rank == n, f"un{word}_modes": modes,
                   "modes_complete": len(modes) == n - rank},
        "obligations": obligations,
    }
    return Generated(certificate, _evidence(c, rank))
