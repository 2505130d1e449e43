"""Linear singular-perturbation certificates: the blocks of the linearization at x* and a rational bracket
[a, b] of ε*, the supremum of the ε for which the full linearization is Hurwitz on (0, ε).

The Hurwitz determinants Δ_k(ε) are the kernel's own polynomials
(:func:`certify.kernel.singular.hurwitz_conditions`); this module only looks for their first positive
root (python-flint's complex root isolation, then rounding to decimals of relative width about 1e-9) and
names the condition that fails just above it. The kernel re-derives the polynomials and checks the
bracket by Sturm counts.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import fmpq, fmpq_mat, fmpq_poly

from certify.dsl import CertificateRequest, System
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    closed_loop,
    eigenvalue_text,
    equilibrium_state,
    exact_jacobian,
    request_error,
    where,
)
from certify.generators.exact import matrix_entries, rational_string
from certify.kernel.roots import count_roots
from certify.kernel.singular import hurwitz_conditions

THEOREM = {
    "name": "Linear singular perturbation theorem",
    "citation": "If A22 and A0 = A11 − A12·A22⁻¹·A21 are Hurwitz, ẋ = A11x + A12z, εż = A21x + A22z is "
    "exponentially stable for every small ε > 0 (P. V. Kokotović, H. K. Khalil, J. O'Reilly, Singular "
    "Perturbation Methods in Control, Academic Press 1986, ch. 2; seed 001, Theorem 1); ε* is the exact "
    "supremum, from the Hurwitz determinants of ε^m·det(sI − A(ε))",
}
OBLIGATIONS = ("equilibrium", "linearization", "A22_invertible", "A22_hurwitz", "reduced_hurwitz", "eps_star")
#: Relative width of the bracket [a, b] of ε*, in decimal digits.
DIGITS = 9


def _fmpq(x: sympy.Rational) -> fmpq:
    return fmpq(int(x.p), int(x.q))


def _require_hurwitz(label: str, m: sympy.Matrix, request: CertificateRequest) -> None:
    values = np.linalg.eigvals(np.array(m.evalf(), dtype=float))
    if values.real.max() >= 0:
        raise GenerationFailed(f"{label} at {where(request)} is not Hurwitz (eigenvalues "
                               f"{eigenvalue_text(np.array(m.evalf(), dtype=float))}, in floating point): "
                               "the linear singular-perturbation theorem does not apply")


def positive_roots(p: fmpq_poly) -> list[float]:
    """The positive real roots of ``p`` in floating point, increasing (python-flint isolates the complex
    roots of a rational polynomial and gives real ones an exactly zero imaginary part)."""
    if p.degree() <= 0:
        return []
    return sorted(float(r.real.mid()) for r, _ in p.complex_roots() if r.imag.is_zero() and r.real > 0)


def _first_positive_root(conditions: list[fmpq_poly]) -> float | None:
    """The least positive real root of any condition (``None``: there is none)."""
    roots = [r for c in conditions for r in positive_roots(c)]
    return min(roots) if roots else None


def _exact_root(conditions: list[fmpq_poly], r: float) -> Fraction | None:
    """A rational root of a condition equal to ``r`` in floating point, when there is one."""
    for c in conditions:
        for root, _ in c.roots():
            if math.isclose(float(root), r, rel_tol=1e-12):
                return Fraction(int(root.p), int(root.q))
    return None


def bracket(conditions: list[fmpq_poly]) -> tuple[Fraction, Fraction, str] | None:
    """[a, b] with every condition > 0 on (0, a] and one of them ≤ 0 at b, and that condition's name.

    Raises
    ------
    GenerationFailed
        If no such decimal bracket is found (a condition that touches 0 at an irrational ε* without
        changing sign).
    """
    r = _first_positive_root(conditions)
    if r is None:
        return None
    unit = Fraction(10) ** (math.floor(math.log10(r)) - DIGITS)
    a = (Fraction(r) / unit).__floor__() * unit - unit
    b = _exact_root(conditions, r) or ((Fraction(r) / unit).__ceil__() * unit + unit)
    fa, fb = fmpq(a.numerator, a.denominator), fmpq(b.numerator, b.denominator)
    if any(count_roots(c, fmpq(0), fa) or not c(fa) > 0 for c in conditions):
        raise GenerationFailed(f"the Hurwitz conditions are not all > 0 on (0, {a}] below the estimate "
                               f"ε* ≈ {r:.12g}")
    for k, c in enumerate(conditions, 1):
        if c(fb) <= 0:
            return a, b, f"Delta_{k}"
    raise GenerationFailed(f"no Hurwitz condition is ≤ 0 at ε = {b} just above ε* ≈ {r:.12g} (a root where a "
                           "condition touches 0 without changing sign)")


def _max_real_part(j: np.ndarray, fast: list[bool], eps: float) -> float:
    scale = np.array([1 / eps if f else 1.0 for f in fast])
    return float(np.linalg.eigvals(j * scale[:, None]).real.max())


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``singular_perturbation`` certificate at the requested equilibrium (null: a linear system)."""
    if not system.fast:
        raise request_error(request, "singular_perturbation needs a singularly perturbed system: declare "
                                     "'perturbation eps' and the fast states with 'fast z'")
    if request.at is None and not system.is_linear():
        raise request_error(request, "'certificate singular_perturbation' on a nonlinear system needs "
                                     "'at EQUILIBRIUM'")
    states = list(system.states)
    j = exact_jacobian(closed_loop(system, request), states, equilibrium_state(system, request))
    if not all(e.is_Rational for e in j):
        raise GenerationFailed(f"the linearization at {where(request)} is not rational: the kernel decides "
                               "the Hurwitz conditions exactly only for rational matrices")
    fast = [s in system.fast for s in states]
    slow_i, fast_i = [i for i, f in enumerate(fast) if not f], [i for i, f in enumerate(fast) if f]
    blocks = {"A11": j.extract(slow_i, slow_i), "A12": j.extract(slow_i, fast_i),
              "A21": j.extract(fast_i, slow_i), "A22": j.extract(fast_i, fast_i)}
    if blocks["A22"].det() == 0:
        raise GenerationFailed(f"A22 = ∂g/∂z at {where(request)} is singular: the boundary layer has no "
                               "isolated root")
    _require_hurwitz("A22", blocks["A22"], request)
    a0 = blocks["A11"] - blocks["A12"] * blocks["A22"].inv() * blocks["A21"]
    _require_hurwitz("A0 = A11 − A12·A22⁻¹·A21", a0, request)
    n = len(states)
    conditions = hurwitz_conditions(fmpq_mat(n, n, [_fmpq(e) for e in j]), fast)
    found = bracket(conditions)
    eps_star: Any = None if found is None else {"interval": [rational_string(found[0]),
                                                             rational_string(found[1])],
                                                "condition": found[2]}
    certificate = {
        "id": certificate_id(request),
        "kind": "singular_perturbation",
        "theorem": THEOREM,
        "instantiation": {"equilibrium": request.at, **{k: matrix_entries(m) for k, m in blocks.items()},
                          "eps_star": eps_star},
        "claims": {"eps_star": "inf" if eps_star is None else eps_star["interval"]},
        "obligations": [{"name": o, "method": "exact", "hint": {}} for o in OBLIGATIONS],
    }
    jf = np.array(j.evalf(), dtype=float)
    evidence: dict[str, Any] = {
        "conditions": {f"Delta_{k}": c.str(var="eps") for k, c in enumerate(conditions, 1)},
        "A22_eigenvalues": eigenvalue_text(np.array(blocks["A22"].evalf(), dtype=float)),
        "A0_eigenvalues": eigenvalue_text(np.array(a0.evalf(), dtype=float))}
    if found is not None:
        a, b = float(found[0]), float(found[1])
        evidence["max_real_part_just_below_a"] = _max_real_part(jf, fast, a * (1 - 1e-6))
        evidence["max_real_part_just_above_b"] = _max_real_part(jf, fast, b * (1 + 1e-6))
    return Generated(certificate, evidence)
