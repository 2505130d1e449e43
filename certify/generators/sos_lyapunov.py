"""Global polynomial Lyapunov functions by sums of squares.

Search V (a free polynomial of the requested even degree, no constant or linear terms) with
V − ε‖x‖² = z₁ᵀQ₁z₁ and −∇V·f − ε‖x‖² = z₂ᵀQ₂z₂ (Q₁, Q₂ ⪰ 0) in one SDP; round V's coefficients
to rationals, compute the exact V̇, and project both Gram matrices to exact ones (Peyrl–Parrilo). If no
rounding gives exact PSD Gram matrices the generator reports failure: never a verified certificate.

On a discrete-time system x⁺ = f(x) the decrease is V − V(f(x)) − ε‖x‖² = z₂ᵀQ₂z₂ instead (V ∘ f is
linear in V's coefficients too), in z = x − x* with z⁺ = f(z + x*) − x*.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction
from functools import partial

import numpy as np
import sympy

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System
from certify.dsl.requests import number, string_option
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    check_rational_equilibrium,
    exact_jacobian,
    gram_entry,
    lyapunov_matrix,
    poly_expr,
    poly_string,
    polys_of,
    require_origin_equilibrium,
    shifted,
    where,
)
from certify.solvers.newton import reduce_basis
from certify.solvers.polynomials import (
    Polynomial,
    basis_products,
    compose,
    grlex_key,
    lie_derivative,
    monomials,
    poly_add,
    poly_scale,
    squared_norm,
)
from certify.solvers.rounding import project_to_nullspace, rational_gram, round_poly
from certify.solvers.sos import PolyMap, SOSProgram, image_map, lie_derivative_map

#: Margins Q ⪰ margin·I tried in turn on the reduced program (the first feasible one is kept).
MARGINS = (1e-3, 1e-5, 1e-7)
#: Relative sizes below which a float coefficient is taken for one forced to vanish.
THRESHOLDS = (1e-2, 1e-3, 1e-5)

#: Before any work: the equilibrium must be rational (the identities are written in x − x*).
check_request = check_rational_equilibrium

THEOREM = {
    "name": "Lyapunov direct method (global)",
    "citation": "V ≥ ε‖x‖² and V̇ ≤ −ε‖x‖² on ℝⁿ make the origin globally asymptotically stable "
    "(H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 4.2); SOS relaxation (P. A. Parrilo 2000); exact "
    "rounding (H. Peyrl, P. A. Parrilo 2008)",
}
THEOREM_DISCRETE = {
    "name": "Discrete-time Lyapunov direct method (global)",
    "citation": "V ≥ ε‖x‖² and V(f(x)) − V(x) ≤ −ε‖x‖² on ℝⁿ make the origin of x⁺ = f(x) globally "
    "asymptotically stable (R. E. Kalman, J. E. Bertram, Control system analysis and design via the second "
    "method of Lyapunov II: discrete-time systems, J. Basic Eng. 82 (1960)); SOS relaxation (P. A. Parrilo "
    "2000); exact rounding (H. Peyrl, P. A. Parrilo 2008)",
}
#: The decrease of V along the closed loop, exactly: V̇ = ∇V·f, or V(z⁺) − V(z) on a discrete-time system.
Rate = Callable[[Polynomial], dict]


def _support(p: dict[tuple[int, ...], float], threshold: float) -> set[tuple[int, ...]]:
    """The monomials whose coefficients are not negligible (relative to the largest)."""
    scale = max((abs(c) for c in p.values()), default=0.0)
    return {m for m, c in p.items() if abs(c) > threshold * scale}

Solved = tuple[dict, dict, tuple[list, np.ndarray], tuple[list, np.ndarray]]


def _solve(n: int, backend: str, fmap: PolyMap, eps: Fraction, v_monomials: list, pos_basis: list,
           dec_basis: list, margin: float) -> Solved | None:
    """One SDP: V free, V − ε‖x‖² and −V̇ − ε‖x‖² SOS over the given bases with Gram ⪰ margin·I (``fmap``
    takes V's coefficients to V̇'s, or to those of V(z⁺) − V(z))."""
    norm = {m: float(eps) * c for m, c in squared_norm(n).items()}
    prog = SOSProgram(n, backend)
    v = prog.free_poly(v_monomials)
    q_pos, q_dec = prog.sos(pos_basis, margin), prog.sos(dec_basis, margin)
    prog.equal([(v, 1), (q_pos, -1)], norm)
    prog.equal([(v, fmap, -1), (q_dec, -1)], norm)
    sol = prog.solve()
    if sol is None:
        return None
    return sol[v], fmap.apply(sol[v]), (pos_basis, sol[q_pos]), (dec_basis, sol[q_dec])


def _exact(solved: Solved, rate: Rate, eps: Fraction, v_monomials: list):
    """Round V, project it so V̇ stays producible by the decrease basis, project both Grams exactly."""
    v_float, _, (pos_basis, q_pos), (dec_basis, q_dec) = solved
    minus_norm = {m: -eps * c for m, c in squared_norm(len(pos_basis[0])).items()}
    images = [rate({m: Fraction(1)}) for m in v_monomials]
    unproducible = [set().union(*images) - set(basis_products(dec_basis)),
                    set(v_monomials) - set(basis_products(pos_basis))]
    rows = [[image.get(m, Fraction(0)) for image in images] for m in sorted(unproducible[0], key=grlex_key)]
    rows += [[Fraction(int(m == mono)) for mono in v_monomials]
             for m in sorted(unproducible[1], key=grlex_key)]
    for bits in range(8, 41, 4):
        rounded = round_poly(v_float, 2**bits)
        coefficients = project_to_nullspace([rounded.get(m, Fraction(0)) for m in v_monomials], rows)
        v_exact = {m: c for m, c in zip(v_monomials, coefficients, strict=True) if c}
        vdot = rate(v_exact)
        depth = {"min_bits": bits, "max_bits": bits + 8}  # Gram denominators near V's
        q1 = rational_gram(q_pos, pos_basis, poly_add(v_exact, minus_norm), **depth)
        q2 = rational_gram(q_dec, dec_basis, poly_add(poly_scale(vdot, -1), minus_norm), **depth)
        if q1 is not None and q2 is not None:
            return v_exact, (pos_basis, q1), (dec_basis, q2), bits
    return None



def generate(system: System, request: CertificateRequest) -> Generated:
    """A global SOS Lyapunov certificate for the polynomial closed loop at x* (searched in z = x − x*)."""
    states = list(system.states)
    n = len(states)
    loop = shifted(system, request)
    degree = int(number(system, request, "degree"))
    f = loop.f
    fpolys = polys_of(f, states, request)
    if system.discrete:  # z⁺ = f(z + x*) − x*
        fpolys = [poly_add(p, {(0,) * n: -Fraction(str(loop.x_star[s]))}) for p, s in zip(fpolys, states,
                                                                                            strict=True)]
    require_origin_equilibrium(fpolys)
    jacobian = exact_jacobian(f, states, {s: sympy.Integer(0) for s in states})
    # V − ε‖z‖² and −V̇ − ε‖z‖² SOS make V's quadratic part a strict Lyapunov function of the
    # linearization: without a Hurwitz (discrete time: Schur) linearization no SDP is worth solving.
    if system.discrete:
        schur_stable(jacobian, request)
    else:
        lyapunov_matrix(jacobian, request)
    eps = number(system, request, "epsilon")
    backend = string_option(request, "solver")
    f_degree = max(sum(m) for p in fpolys for m in p) if any(fpolys) else 1

    start = time.perf_counter()
    v_monomials = monomials(n, 2, degree)
    pos_full = monomials(n, 1, degree // 2)
    rate: Rate = partial(_difference, step=fpolys) if system.discrete else \
        partial(lie_derivative, f=fpolys)
    images = [rate({mono: Fraction(1)}) for mono in v_monomials]
    fmap = image_map(v_monomials, images) if system.discrete else \
        lie_derivative_map(v_monomials, [{m: float(c) for m, c in p.items()} for p in fpolys])
    # The support V̇ can have whatever V's coefficients are: the Newton polytope of its union.
    dec_support = set().union(*images)
    half = math.ceil(degree * f_degree / 2 if system.discrete else (degree - 1 + f_degree) / 2)
    dec_full = reduce_basis(dec_support | set(squared_norm(n)), monomials(n, 1, half))
    first = _solve(n, backend, fmap, eps, v_monomials, pos_full, dec_full, 0.0)
    if first is None:
        raise GenerationFailed(f"the SOS program for a degree-{degree} V is infeasible on {backend}")
    found = _exact(first, rate, eps, v_monomials)
    # Peyrl–Parrilo needs Gram matrices strictly inside the PSD cone. An interior-point solution sits
    # near the centre of the face it must lie on, with tiny coefficients where they are forced to
    # vanish: cut both bases to the Newton polytopes of what is left, then ask for a margin.
    for threshold in THRESHOLDS:
        if found is not None:
            break
        v_float, vdot_float = first[0], first[1]
        pos = reduce_basis(_support(v_float, threshold) | set(squared_norm(n)), pos_full)
        dec = reduce_basis(_support(vdot_float, threshold) | set(squared_norm(n)), dec_full)
        for margin in MARGINS:
            trial = _solve(n, backend, fmap, eps, v_monomials, pos, dec, margin)
            found = _exact(trial, rate, eps, v_monomials) if trial is not None else None
            if found is not None:
                break
    if found is None:
        raise GenerationFailed("the SOS solution did not round to exact PSD Gram matrices")
    v_exact, (pos_basis, q1), (dec_basis, q2), bits = found
    seconds = time.perf_counter() - start

    evidence = {"solver": backend, "search_seconds": round(seconds, 3), "rounding_bits": bits,
                "gram_min_eigenvalues": [float(np.linalg.eigvalsh(np.array(q, dtype=float)).min())
                                         for q in (q1, q2)]}
    return global_certificate(request, states, loop.x_star, loop.to_x(v_exact), eps, (pos_basis, q1),
                              (dec_basis, q2), evidence, THEOREM_DISCRETE if system.discrete else THEOREM)


def _difference(v: Polynomial, step: list) -> dict:
    """V(z⁺) − V(z) along z⁺ = step(z), exactly."""
    return poly_add(compose(v, step, len(step)), poly_scale(v, -1))


def schur_stable(a: sympy.Matrix, request: CertificateRequest) -> None:
    """Fail unless every eigenvalue of the linearization ``a`` of a discrete-time closed loop has modulus < 1
    (floating point): otherwise no V decreases along x⁺ = f(x) near x*.

    Raises
    ------
    GenerationFailed
        With the float eigenvalues.
    """
    radius = float(max(abs(np.linalg.eigvals(np.array(a.evalf(), dtype=float))), default=0.0))
    if radius >= 1:
        raise GenerationFailed(f"the linearization at {where(request)} is not Schur stable (spectral radius "
                               f"{radius:.6g} ≥ 1, in floating point): no V decreases along x⁺ = f(x) near "
                               "x*")


def global_certificate(request: CertificateRequest, states: list, x_star: dict,
                       v: dict[tuple[int, ...], Fraction], eps: Fraction, positivity: tuple[list, list],
                       decrease: tuple[list, list], evidence: dict, theorem: dict = THEOREM) -> Generated:
    """The certificate of ``theorem`` (:data:`THEOREM`, or :data:`THEOREM_DISCRETE` on a discrete-time
    system) for the request's kind (``sos_lyapunov``, or a ``region_of_attraction`` whose level set is the
    whole state space): V − ε‖x‖² and the decrease (−V̇ − ε‖x‖², or V − V(z⁺) − ε‖x‖²) given as exact
    ``(basis, Gram)`` pairs in z = x − x*, V in the user's x."""
    v_string = poly_string(v, states)

    certificate = {
        "id": certificate_id(request),
        "kind": request.kind,
        "theorem": theorem,
        "instantiation": {"equilibrium": request.at, "V": v_string, "epsilon": str(eps),
                          "positivity": gram_entry(*positivity), "decrease": gram_entry(*decrease)},
        "claims": {"V": v_string, "degree": max(sum(m) for m in v), "globally_asymptotically_stable": True},
        "obligations": [{"name": name, "method": "exact", "hint": {}}
                        for name in ("equilibrium", "polynomial", "V_positive", "V_decreasing")],
    }
    box = {s: (float(x_star[s]) - 2.0, float(x_star[s]) + 2.0) for s in states}
    return Generated(certificate, evidence,
                     CertifiedSet(V=poly_expr(v, states), equilibrium=x_star, box=box, claim="global"))
