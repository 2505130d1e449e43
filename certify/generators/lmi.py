"""Quadratic Lyapunov certificates from a linear matrix inequality (linear systems, linearizations).

Find P with P ⪰ δI and AᵀP + PA ⪯ −δI (cvxpy + Clarabel, SCS second), round P to small-denominator
rationals until both inequalities hold exactly, then claim the largest decay rate α (rounded down)
with −(AᵀP + PA + 2αP) ≻ 0. The kernel re-checks all of it by exact LDLᵀ.

A discrete-time system x⁺ = f(x) gets the Stein inequality instead: a round contraction ρ between the
spectral radius r of A and 1, P from the Stein equation (A/ρ)ᵀP(A/ρ) − P + I = 0
(``scipy.linalg.solve_discrete_lyapunov``), rounded until P ≻ 0 and ρ²P − AᵀPA ≻ 0 hold exactly. An A with
r ≥ 1 (in floating point) is refused: no such P exists.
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

THEOREM_STEIN = {
    "name": "Discrete-time Lyapunov theorem for linear systems",
    "citation": "x⁺ = Ax is exponentially stable iff AᵀPA − P ≺ 0 has a solution P ≻ 0 (R. E. Kalman, "
    "J. E. Bertram, Control system analysis and design via the second method of Lyapunov II: discrete-time "
    "systems, J. Basic Eng. 82 (1960)); ρ²P − AᵀPA ≻ 0 gives V(x_(k+1)) ≤ ρ²V(x_k)",
}
THEOREM_STEIN_INDIRECT = {
    "name": "Discrete-time Lyapunov indirect method",
    "citation": "A fixed point of x⁺ = f(x) whose linearization A has every eigenvalue of modulus < 1 is "
    "locally exponentially stable (Kalman–Bertram 1960; H. K. Khalil, Nonlinear Systems, 3rd ed., "
    "exercise 4.55)",
}
#: Significant digits tried for the contraction ρ, and how far from the spectral radius r toward 1 it is
#: aimed first (a ρ near r makes P ill-conditioned).
RHO_DIGITS = (1, 2, 3, 6)
RHO_AIMS = (Fraction(1, 10), Fraction(1, 2), Fraction(9, 10))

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


def stein(a: FractionMatrix, p: FractionMatrix, rho: Fraction) -> FractionMatrix:
    """ρ²P − AᵀPA, exactly."""
    n = len(a)
    pa = [[sum(p[i][k] * a[k][j] for k in range(n)) for j in range(n)] for i in range(n)]
    return [[rho**2 * p[i][j] - sum(a[k][i] * pa[k][j] for k in range(n)) for j in range(n)]
            for i in range(n)]


def _contractions(radius: float) -> list[Fraction]:
    """Round ρ with r < ρ < 1, aimed at r + t(1 − r) for each t of :data:`RHO_AIMS`, shortest first."""
    out: list[Fraction] = []
    for aim in RHO_AIMS:
        target = radius + float(aim) * (1 - radius)
        for digits in RHO_DIGITS:
            rho = Fraction(math.ceil(target * 10**digits), 10**digits)
            if radius < rho < 1 and rho not in out:
                out.append(rho)
                break
    return out


def _find_stein(a_float: np.ndarray, a_exact: FractionMatrix | None, request: CertificateRequest
                ) -> tuple[FractionMatrix, Fraction]:
    """An exact P ≻ 0 and contraction ρ < 1 with ρ²P − AᵀPA ≻ 0 (:func:`stein`), or the reason there is none.

    Raises
    ------
    GenerationFailed
        If A has an eigenvalue of modulus ≥ 1 (floating point), or no rounding keeps the inequalities.
    """
    radius = float(max(abs(np.linalg.eigvals(a_float)), default=0.0))
    if radius >= 1:
        raise GenerationFailed(f"the linearization at {where(request)} is not Schur stable (eigenvalues "
                               f"{eigenvalue_text(a_float)}, spectral radius {radius:.6g} ≥ 1, in floating "
                               "point): no P ≻ 0 with AᵀPA − P ≺ 0 exists")
    for rho in _contractions(radius):
        scaled = a_float / float(rho)
        p_float = scipy.linalg.solve_discrete_lyapunov(scaled.T, np.eye(len(a_float)))
        for denominator in DENOMINATORS:
            p = round_matrix(p_float, denominator)
            if a_exact is None:  # irrational A: the kernel decides with intervals; keep a float margin
                pf = np.array(p, dtype=float)
                if min(np.linalg.eigvalsh(pf).min(),
                       np.linalg.eigvalsh(float(rho) ** 2 * pf - a_float.T @ pf @ a_float).min()) > 0:
                    return p, rho
            elif is_psd_exact(p, strict=True) and is_psd_exact(stein(a_exact, p, rho), strict=True):
                return p, rho
    raise GenerationFailed(f"no rounding of the Stein equation's P keeps P ≻ 0 and ρ²P − AᵀPA ≻ 0 exactly at "
                           f"{where(request)} (spectral radius {radius:.6g})")


def _discrete(system: System, request: CertificateRequest, a: sympy.Matrix, a_float: np.ndarray,
              a_exact: FractionMatrix | None, x_star: dict[sympy.Symbol, sympy.Expr]) -> Generated:
    """The Stein certificate of a discrete-time closed loop x⁺ = f_cl(x) (module docstring)."""
    p, rho = _find_stein(a_float, a_exact, request)
    p_strings, at = fraction_matrix(p), request.at
    local = bool(at) and not system.is_linear()
    certificate = {
        "id": certificate_id(request),
        "kind": "lyapunov_lmi",
        "theorem": THEOREM_STEIN_INDIRECT if local else THEOREM_STEIN,
        "instantiation": {"equilibrium": at, "A": matrix_entries(a), "P": p_strings,
                          "contraction": rational_string(rho)},
        "claims": {"P": p_strings, "contraction": rational_string(rho), "exponentially_stable": True},
        "obligations": [
            {"name": "equilibrium", "method": "exact", "hint": {}},
            {"name": "linearization", "method": "exact", "hint": {}},
            {"name": "P_positive_definite", "method": "exact", "hint": {}},
            {"name": "stein_decrease", "method": "exact" if a_exact else "rigorous", "hint": {}},
        ],
    }
    eigenvalues = np.linalg.eigvals(a_float)
    evidence = {"eigenvalue_moduli": sorted(float(x) for x in abs(eigenvalues)),
                "P_from": f"Stein equation (A/ρ)ᵀP(A/ρ) − P + I = 0 at ρ = {rho}"}
    shift = sympy.Matrix([s - x_star[s] for s in system.states])
    v = (shift.T * sympy.Matrix(p) * shift)[0, 0]
    return Generated(certificate, evidence,
                     CertifiedSet(V=v, equilibrium=x_star, claim="local" if local else "global"))


def generate(system: System, request: CertificateRequest) -> Generated:
    """A quadratic Lyapunov certificate for the closed loop at the requested equilibrium (a Stein
    certificate on a discrete-time system)."""
    if request.at is None and not system.is_linear():
        raise request_error(request, "'certificate lyapunov_lmi' on a nonlinear system needs "
                                     "'at EQUILIBRIUM'")
    f = closed_loop(system, request)
    states = list(system.states)
    x_star = equilibrium_state(system, request)
    a = exact_jacobian(f, states, x_star)
    a_float = np.array(a.evalf(), dtype=float)
    a_exact = _fractions(a) if all(e.is_Rational for e in a) else None
    if system.discrete:
        return _discrete(system, request, a, a_float, a_exact, x_star)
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
