"""Quadratic Lyapunov certificates from a linear matrix inequality (linear systems, linearizations).

Find P with P ⪰ δI and AᵀP + PA ⪯ −δI (cvxpy + Clarabel, SCS second), round P to small-denominator
rationals until both inequalities hold exactly, then claim the largest decay rate α (rounded down)
with −(AᵀP + PA + 2αP) ≻ 0. The kernel re-checks all of it by exact LDLᵀ.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import scipy.linalg
import sympy

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System
from certify.dsl.requests import number, string_option
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    closed_loop,
    eigenvalue_text,
    equilibrium_state,
    exact_jacobian,
    fraction_matrix,
    lyapunov_matrix,
    request_error,
    where,
)
from certify.generators.exact import matrix_entries, rational_string
from certify.solvers.lmi import lyapunov_lmi, max_decay_rate
from certify.solvers.rounding import FractionMatrix, is_psd_exact, round_matrix

THEOREM_LINEAR = {
    "name": "Lyapunov theorem for linear systems",
    "citation": "A is Hurwitz iff AᵀP + PA ≺ 0 has a solution P ≻ 0 (A. M. Lyapunov 1892; H. K. Khalil, "
    "Nonlinear Systems, 3rd ed., Theorem 4.6); V = xᵀPx decays at least like e^{−2αt}",
}
THEOREM_INDIRECT = {
    "name": "Lyapunov indirect method",
    "citation": "An equilibrium whose linearization A is Hurwitz is locally exponentially stable "
    "(H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 4.7)",
}

#: LMI margins δ tried in turn when the request does not fix ``delta``: a stiff spread of eigenvalues
#: (−1/1000 … −1000) leaves room only for a tiny margin with trace(P) = n.
MARGINS = (Fraction(1, 10**3), Fraction(1, 10**5), Fraction(1, 10**7))
#: Denominators tried when rounding P, smallest first (small denominators make short certificates).
DENOMINATORS = tuple(2**k for k in range(2, 41, 2))


def _fractions(m: sympy.Matrix) -> FractionMatrix:
    return [[Fraction(int(m[i, j].p), int(m[i, j].q)) for j in range(m.cols)] for i in range(m.rows)]


def decrease(a: FractionMatrix, p: FractionMatrix, alpha: Fraction) -> FractionMatrix:
    """−(AᵀP + PA + 2αP), exactly."""
    n = len(a)
    return [[-(sum(a[k][i] * p[k][j] + p[i][k] * a[k][j] for k in range(n)) + 2 * alpha * p[i][j])
             for j in range(n)] for i in range(n)]


def _round_p(p_float: np.ndarray, a: FractionMatrix | None) -> FractionMatrix:
    """The first rounding of P (smallest denominator) that keeps both inequalities exactly."""
    for denominator in DENOMINATORS:
        p = round_matrix(p_float, denominator)
        if a is None:  # irrational A: the kernel decides with intervals; keep a safe float margin
            if np.linalg.eigvalsh(np.array(p, dtype=float)).min() > 0:
                return p
        elif is_psd_exact(p, strict=True) and is_psd_exact(decrease(a, p, Fraction(0)), strict=True):
            return p
    raise GenerationFailed("no rounding of the LMI solution P keeps P ≻ 0 and AᵀP + PA ≺ 0 exactly")


def _decay_rate(a: FractionMatrix | None, a_float: np.ndarray, p: FractionMatrix) -> Fraction:
    """The largest 'round' α ≤ the float decay rate for which the exact inequality still holds."""
    rate = max_decay_rate(a_float, np.array(p, dtype=float)) * 0.999
    if not rate > 0:
        return Fraction(0)
    for digits in (1, 2, 3, 6):  # significant digits: a short number first
        scale = Fraction(10) ** (digits - 1 - math.floor(math.log10(rate)))
        alpha = Fraction(math.floor(rate * scale)) / scale
        if alpha > 0 and (a is None or is_psd_exact(decrease(a, p, alpha), strict=True)):
            return alpha
    return Fraction(0)


def _find_p(a_float: np.ndarray, a_exact: FractionMatrix | None, request: CertificateRequest,
            backend: str, delta: Fraction | None) -> tuple[FractionMatrix, str, list[str]]:
    """An exact P proving A Hurwitz, what it came from, and the LMI margins tried.

    The LMI is solved with the requested margin δ, else with each of :data:`MARGINS` in turn; if none
    is feasible but A looks Hurwitz in floats, the Lyapunov equation AᵀP + PA = −I gives P: solved exactly
    for a rational A, else by Bartels–Stewart and rounded. Every candidate is checked exactly.

    Raises
    ------
    GenerationFailed
        With the reason: A is not Hurwitz (float eigenvalues), or the margins were too large.
    """
    fixed = delta is not None
    margins = (delta,) if delta is not None else MARGINS
    tried = []
    for margin in margins:
        tried.append(str(margin))
        p_float = lyapunov_lmi(a_float, float(margin), backend)
        if p_float is not None:
            try:
                return _round_p(p_float, a_exact), f"LMI with margin {margin}", tried
            except GenerationFailed:  # a solution too close to the boundary to round: try the next
                continue
    eigenvalues = f"eigenvalues {eigenvalue_text(a_float)}"
    if np.linalg.eigvals(a_float).real.max() >= 0:
        raise GenerationFailed(f"the linearization at {where(request)} is not Hurwitz ({eigenvalues}, in "
                               "floating point): no P ≻ 0 with AᵀP + PA ≺ 0 exists")
    if fixed:
        raise GenerationFailed(f"the LMI is infeasible on {backend} with delta = {margins[0]} (or its "
                               "solution does not round to an exact certificate) although the "
                               f"{eigenvalues} all have negative real parts: the margin is too large for "
                               "this system; lower delta, or omit it to let smaller margins be tried")
    if a_exact is not None:  # exact over the rationals: no rounding to fail on a stiff A
        a = sympy.Matrix([[sympy.Rational(x.numerator, x.denominator) for x in row] for row in a_exact])
        p = lyapunov_matrix(a, request)
        return [[Fraction(int(e.p), int(e.q)) for e in row] for row in p.tolist()], \
            "Lyapunov equation AᵀP + PA = −I", tried
    p_float = scipy.linalg.solve_continuous_lyapunov(a_float.T, -np.eye(len(a_float)))
    try:
        return _round_p(p_float, a_exact), "Lyapunov equation AᵀP + PA = −I", tried
    except GenerationFailed:
        raise GenerationFailed(f"the LMI is infeasible on {backend} at every margin tried "
                               f"({', '.join(tried)}) although the {eigenvalues} all have negative real "
                               "parts: the margins were too large for this system, and the solution of "
                               "AᵀP + PA = −I did not round to an exact certificate") from None


def generate(system: System, request: CertificateRequest) -> Generated:
    """A quadratic Lyapunov certificate for the closed loop at the requested equilibrium."""
    if request.at is None and not system.is_linear():
        raise request_error(request, "'certificate lyapunov_lmi' on a nonlinear system needs "
                                     "'at EQUILIBRIUM'")
    f = closed_loop(system, request)
    states = list(system.states)
    x_star = equilibrium_state(system, request)
    a = exact_jacobian(f, states, x_star)
    a_float = np.array(a.evalf(), dtype=float)
    a_exact = _fractions(a) if all(e.is_Rational for e in a) else None
    backend = string_option(request, "solver")
    p, margin, tried = _find_p(a_float, a_exact, request, backend, number(system, request, "delta"))
    alpha = _decay_rate(a_exact, a_float, p)
    p_strings = fraction_matrix(p)
    at = request.at
    certificate = {
        "id": certificate_id(request),
        "kind": "lyapunov_lmi",
        "theorem": THEOREM_INDIRECT if at and not system.is_linear() else THEOREM_LINEAR,
        "instantiation": {"equilibrium": at, "A": matrix_entries(a), "P": p_strings,
                          "decay_rate": rational_string(alpha)},
        "claims": {"P": p_strings, "decay_rate": rational_string(alpha), "exponentially_stable": True},
        "obligations": [
            {"name": "equilibrium", "method": "exact", "hint": {}},
            {"name": "linearization", "method": "exact", "hint": {}},
            {"name": "P_positive_definite", "method": "exact", "hint": {}},
            {"name": "lyapunov_decrease", "method": "exact" if a_exact else "rigorous", "hint": {}},
        ],
    }
    eigenvalues = np.linalg.eigvals(a_float)
    evidence = {"solver": backend, "eigenvalues_real_parts": sorted(float(x) for x in eigenvalues.real),
                "P_from": margin, "margins_tried": tried,
                "float_decay_rate": max_decay_rate(a_float, np.array(p, dtype=float))}
    shift = sympy.Matrix([s - x_star[s] for s in states])
    v = (shift.T * sympy.Matrix(p) * shift)[0, 0]
    local = certificate["theorem"] is THEOREM_INDIRECT  # what the kernel's statement says: local or global
    return Generated(certificate, evidence,
                     CertifiedSet(V=v, equilibrium=x_star, claim="local" if local else "global"))
