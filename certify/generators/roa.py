"""Region-of-attraction certificates: the largest level c with V̇ < 0 on {V ≤ c} minus the equilibrium.

For a polynomial closed loop and a polynomial V (given with ``with V = …``, else xᵀPx with P solving the
linearization's Lyapunov equation AᵀP + PA = −I exactly), bisect on c with one SOS feasibility program
(built once, c a parameter): find σ = wᵀSw ⪰ 0 and Q ⪰ 0 with

    −∇V·f − ε‖x‖² − σ·(c − V) = zᵀQz.

Then back off c to a rational just below the float supremum, round S and project Q (Peyrl–Parrilo) to
exact rationals, and let the kernel check both identities and both Gram matrices exactly.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction

import sympy

from certify.dsl import CertificateRequest, System
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    ExactPoly,
    closed_loop,
    equilibrium_state,
    exact_jacobian,
    fraction_matrix,
    lyapunov_equation,
    option,
    poly_expr,
    poly_string,
    polys_of,
    request_error,
    to_poly,
)
from certify.simulate import CertifiedSet
from certify.solvers.polynomials import gram_poly, lie_derivative, monomials, poly_add, poly_mul, squared_norm
from certify.solvers.rounding import is_psd_exact, rational_gram, round_matrix
from certify.solvers.sos import SOSProgram

THEOREM = {
    "name": "Lyapunov sublevel-set estimate of the region of attraction",
    "citation": "If V is positive definite and V̇ < 0 on {V ≤ c} minus the equilibrium, the compact set "
    "{V ≤ c} is positively invariant and inside the region of attraction (H. K. Khalil, Nonlinear "
    "Systems, 3rd ed., §8.2); S-procedure with SOS multipliers (P. A. Parrilo 2000); exact rounding "
    "(H. Peyrl, P. A. Parrilo 2008)",
}

#: Relative back-off steps below the float supremum tried for an exact certificate.
BACKOFF = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1)
#: Relative width at which the bisection stops: a tenth of the first back-off, finer is wasted.
BISECTION_RTOL = 1e-5


def lyapunov_candidate(system: System, request: CertificateRequest, f: sympy.Matrix) -> ExactPoly:
    """V from the ``V`` option, else xᵀPx with AᵀP + PA = −I for the linearization A at the origin."""
    states = list(system.states)
    given = request.options.get("V")
    if isinstance(given, str):
        raise request_error(request, "option V must be an expression, not a string")
    if given is not None:
        try:
            return to_poly(given.xreplace(system.parameter_values()), states)
        except (ValueError, sympy.PolynomialError) as error:
            raise request_error(request, f"option V must be a polynomial in the states ({error})") from None
    a = exact_jacobian(f, states, {s: sympy.Integer(0) for s in states})
    if not all(e.is_Rational for e in a) or max(complex(ev).real for ev in a.eigenvals()) >= 0:
        raise GenerationFailed("the linearization at the origin is not a rational Hurwitz matrix, so it "
                               "gives no quadratic V; pass one with 'with V = …'")
    x = sympy.Matrix(states)
    return to_poly((x.T * lyapunov_equation(a) * x)[0, 0], states)


def _round_down(x: float) -> Fraction:
    """A rational ≤ x with about six significant digits (a short, readable level)."""
    scale = 10 ** max(0, 5 - math.floor(math.log10(x)))
    return Fraction(math.floor(x * scale), scale)


def _degree(p: ExactPoly) -> int:
    return max((sum(m) for m in p), default=0)


def _homogeneous_basis(n: int, degree: int) -> list[tuple[int, ...]]:
    """Monomials of degree 1 … ⌈degree/2⌉: a basis for an SOS polynomial vanishing at the origin."""
    return monomials(n, 1, max(1, math.ceil(degree / 2)))


def _positivity(v: ExactPoly, n: int, eps: Fraction) -> tuple[list, list[list[Fraction]]]:
    """An exact Gram matrix of V − ε‖x‖² (an SOS solve unless V is quadratic)."""
    target = poly_add(v, {m: -eps * c for m, c in squared_norm(n).items()})
    basis = _homogeneous_basis(n, _degree(v))
    if _degree(v) == 2:
        gram = [[Fraction(target.get(tuple(a + b for a, b in zip(basis[i], basis[j], strict=True)), 0))
                 / (1 if i == j else 2) for j in range(n)] for i in range(n)]
        if is_psd_exact(gram):
            return basis, gram
        raise GenerationFailed("V − ε‖x‖² is not positive semidefinite: lower epsilon")
    prog = SOSProgram(n)
    q = prog.sos(basis)
    prog.equal([(q, 1)], {m: float(c) for m, c in target.items()})
    sol = prog.solve()
    gram = rational_gram(sol[q], basis, target) if sol else None
    if gram is None:
        raise GenerationFailed("no exact SOS decomposition of V − ε‖x‖² was found")
    return basis, gram


def generate(system: System, request: CertificateRequest) -> Generated:
    """The largest certified level set of V for the closed loop at the origin."""
    states = list(system.states)
    n = len(states)
    x_star = equilibrium_state(system, request)
    if any(v != 0 for v in x_star.values()):
        raise request_error(request, "'region_of_attraction' needs its equilibrium at the origin "
                                     "(shift the coordinates)")
    f = closed_loop(system, request)
    fpolys = polys_of(f, states, request)
    v = lyapunov_candidate(system, request, f)
    vdot = lie_derivative(v, fpolys)
    eps = Fraction(option(request, "epsilon", Fraction(1, 10**4)))
    backend = option(request, "solver", "clarabel")
    multiplier_degree = int(option(request, "multiplier_degree", 2))
    pos_basis, pos_gram = _positivity(v, n, eps)

    start = time.perf_counter()
    sigma_basis = _homogeneous_basis(n, multiplier_degree)
    q_degree = max(_degree(vdot), multiplier_degree + _degree(v))
    q_basis = _homogeneous_basis(n, q_degree)
    prog = SOSProgram(n, backend)
    s_gram = prog.sos(sigma_basis)
    q_gram = prog.sos(q_basis)
    level = prog.parameter(1.0)
    rhs = {m: float(c) for m, c in poly_add(vdot, {m: eps * c for m, c in squared_norm(n).items()}).items()}
    v_float = {m: float(c) for m, c in v.items()}
    prog.equal([(s_gram, v_float), (s_gram, -1, level), (q_gram, -1)], rhs)

    solves = 0

    def feasible(c: float):
        nonlocal solves
        solves += 1
        level.value = c
        return prog.solve()

    lo, hi = 0.0, 1.0
    while feasible(hi) is not None and hi < 1e12:
        lo, hi = hi, 2 * hi
    while hi - lo > BISECTION_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) is not None else (lo, mid)
    if lo == 0.0:
        raise GenerationFailed(f"no positive level is feasible ({solves} SDP solves on {backend})")

    minus_norm = {m: -eps * c for m, c in squared_norm(n).items()}
    target_base = poly_add({m: -c for m, c in vdot.items()}, minus_norm)
    for backoff in BACKOFF:
        c = _round_down(lo * (1 - backoff))
        sol = feasible(float(c))
        if sol is None:
            continue
        s_exact = round_matrix(sol[s_gram], 2**24)
        if not is_psd_exact(s_exact):
            continue
        sigma = gram_poly(s_exact, sigma_basis)
        target = poly_add(target_base, poly_mul(sigma, poly_add(v, {(0,) * n: -c})))
        q_exact = rational_gram(sol[q_gram], q_basis, target, min_bits=8)
        if q_exact is not None:
            break
    else:
        raise GenerationFailed(f"float supremum {lo:.6g} found, but no exact certificate below it")
    seconds = time.perf_counter() - start

    def gram(basis, matrix):
        return {"basis": [list(m) for m in basis], "gram": fraction_matrix(matrix)}

    v_string = poly_string(v, states)
    at = request.at
    certificate = {
        "id": certificate_id(request),
        "kind": "region_of_attraction",
        "theorem": THEOREM,
        "instantiation": {"equilibrium": at, "V": v_string, "level": str(c), "epsilon": str(eps),
                          "positivity": gram(pos_basis, pos_gram),
                          "multiplier": gram(sigma_basis, s_exact),
                          "decrease": gram(q_basis, q_exact)},
        "claims": {"V": v_string, "level": str(c), "degree": _degree(v)},
        "obligations": [{"name": name, "method": "exact", "hint": {}} for name in
                        ("equilibrium", "polynomial", "V_positive", "multiplier_sos", "level_decrease")],
    }
    evidence = {"solver": backend, "float_level": lo, "certified_level": float(c), "sdp_solves": solves,
                "search_seconds": round(seconds, 3), "multiplier_degree": multiplier_degree}
    v_expr = poly_expr(v, states)
    return Generated(certificate, evidence,
                     CertifiedSet(V=v_expr, equilibrium=x_star,
                                  level=sympy.Rational(c.numerator, c.denominator),
                                  box=None))
