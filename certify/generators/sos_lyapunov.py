"""Global polynomial Lyapunov functions by sums of squares.

Search V (a free polynomial of the requested even degree, no constant or linear terms; or the ``V`` the
request gives) with V − ε·φ_m = z₁ᵀQ₁z₁ and −d·∇V·f − ε·φ_k·d = z₂ᵀQ₂z₂ (Q₁, Q₂ ⪰ 0) in one SDP, where
φ_k(z) = Σᵢ zᵢ^(2kᵢ) and d is the common denominator of a rational f (1 for a polynomial one, else
d − δ = z₀ᵀQ₀z₀ too); round V's coefficients to rationals, compute the exact V̇, and project every Gram
matrix to an exact one (Peyrl–Parrilo). k = 1 (φ = ‖z‖²) is tried first when the linearization is
Hurwitz; with an eigenvalue on the imaginary axis V̇ is at least quartic along its eigenvectors, so kᵢ = 2,
3 on the states they involve (then on every state) are tried next; last, the non-strict route (LaSalle):
kᵢ = 0 on one state, so V̇ ≤ −ε·φ_k ≤ 0, with multipliers p such that Σᵢ pᵢ·(d·fᵢ) − ε·Σⱼ zⱼ^(2mⱼ) is a
sum of squares where zᵢ = 0 for kᵢ ≥ 1 (no other solution stays in {V̇ = 0}). If no rounding gives exact
PSD Gram matrices the generator reports failure: never a verified certificate.

On a discrete-time system x⁺ = f(x) (a polynomial map) the decrease is V − V(f(x)) − ε‖x‖² = z₂ᵀQ₂z₂
instead (V ∘ f is linear in V's coefficients too), in z = x − x* with z⁺ = f(z + x*) − x*, with k = 1.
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
from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import number, request_error, string_option
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    Shifted,
    check_rational_equilibrium,
    exact_jacobian,
    given_v,
    gram_entry,
    lyapunov_matrix,
    poly_expr,
    poly_string,
    polys_of,
    require_origin_equilibrium,
    shifted,
    to_poly,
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
    poly_mul,
    poly_scale,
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
#: The theorem of a certificate with higher-degree bounds or a cleared denominator.
THEOREM_BOUNDS = {
    "name": "Lyapunov direct method (global, polynomial bounds)",
    "citation": "V ≥ ε·Σᵢ zᵢ^(2mᵢ) (positive definite, radially unbounded) and V̇ ≤ −ε·Σᵢ zᵢ^(2kᵢ) (negative "
    "definite) on ℝⁿ make the origin globally asymptotically stable (H. K. Khalil, Nonlinear Systems, 3rd "
    "ed., Theorem 4.2); a rational f cleared by d ≥ δ > 0 (S. Prajna, A. Papachristodoulou, P. A. Parrilo, "
    "SOSTOOLS User's Guide, Section 4.2); SOS relaxation (P. A. Parrilo 2000); exact rounding (H. Peyrl, "
    "P. A. Parrilo 2008)",
}
#: The theorem of a certificate whose V̇ ≤ −ε·φ_k leaves some states out (kᵢ = 0), with an invariance identity.
THEOREM_LASALLE = {
    "name": "LaSalle invariance principle (sums of squares)",
    "citation": "V ≥ ε·Σᵢ zᵢ^(2mᵢ) radially unbounded, V̇ ≤ −ε·Σᵢ zᵢ^(2kᵢ) ≤ 0, and no solution but the "
    "origin staying in {V̇ = 0} (Σᵢ pᵢ·fᵢ − ε·Σⱼ zⱼ^(2mⱼ) a sum of squares where zᵢ = 0 for kᵢ ≥ 1) make it "
    "globally asymptotically stable (H. K. Khalil, Nonlinear Systems, 3rd ed., Corollary 4.2, "
    "Barbashin–Krasovskii); SOS relaxation (P. A. Parrilo 2000); exact rounding (H. Peyrl, P. A. Parrilo "
    "2008)",
}
THEOREM_DISCRETE = {
    "name": "Discrete-time Lyapunov direct method (global)",
    "citation": "V ≥ ε‖x‖² and V(f(x)) − V(x) ≤ −ε‖x‖² on ℝⁿ make the origin of x⁺ = f(x) globally "
    "asymptotically stable (R. E. Kalman, J. E. Bertram, Control system analysis and design via the second "
    "method of Lyapunov II: discrete-time systems, J. Basic Eng. 82 (1960)); SOS relaxation (P. A. Parrilo "
    "2000); exact rounding (H. Peyrl, P. A. Parrilo 2008)",
}
#: The decrease of V along the closed loop, exactly: V̇ = ∇V·f (d·V̇ for a cleared f), or V(z⁺) − V(z) on a
#: discrete-time system.
Rate = Callable[[Polynomial], dict]
#: The same, in floating point, as a linear map of V's coefficients over the given monomials.
RateMap = Callable[[list], PolyMap]
#: The largest degree of an invariance multiplier pᵢ.
MAX_MULTIPLIER_DEGREE = 3
#: The largest kᵢ tried in φ_k (V̇ of a degree-2 V for cubic dynamics is quartic: k = 2).
MAX_EXPONENT = 3
#: Real parts within this of 0 count as on the imaginary axis.
AXIS_TOLERANCE = 1e-9


def _support(p: dict[tuple[int, ...], float], threshold: float) -> set[tuple[int, ...]]:
    """The monomials whose coefficients are not negligible (relative to the largest)."""
    scale = max((abs(c) for c in p.values()), default=0.0)
    return {m for m, c in p.items() if abs(c) > threshold * scale}

Solved = tuple[dict, dict, tuple[list, np.ndarray], tuple[list, np.ndarray]]
#: The exact right-hand sides ε·φ_m and ε·φ_k·d of V − q₁ = ε·φ_m and −d·V̇ − q₂ = ε·φ_k·d.
Bounds = tuple[dict, dict]


def _floats(p: dict) -> dict:
    return {m: float(c) for m, c in p.items()}


def _phi(exponents: tuple[int, ...], eps: Fraction) -> dict[tuple[int, ...], Fraction]:
    """ε·φ(z) = ε·Σᵢ zᵢ^(2kᵢ) over the states with kᵢ ≥ 1."""
    n = len(exponents)
    return {tuple(2 * k if j == i else 0 for j in range(n)): eps for i, k in enumerate(exponents) if k}


def _solve(n: int, backend: str, fmap: PolyMap, rhs: Bounds, v_monomials: list, pos_basis: list,
           dec_basis: list, margin: float) -> Solved | None:
    """One SDP: V free, V − ε·φ_m and −d·V̇ − ε·φ_k·d (or V − V(z⁺) − ε‖z‖²) SOS over the given bases with
    Gram ⪰ margin·I (``fmap`` takes V's coefficients to those of the rate)."""
    prog = SOSProgram(n, backend)
    v = prog.free_poly(v_monomials)
    q_pos, q_dec = prog.sos(pos_basis, margin), prog.sos(dec_basis, margin)
    prog.equal([(v, 1), (q_pos, -1)], _floats(rhs[0]))
    prog.equal([(v, fmap, -1), (q_dec, -1)], _floats(rhs[1]))
    sol = prog.solve()
    if sol is None:
        return None
    return sol[v], fmap.apply(sol[v]), (pos_basis, sol[q_pos]), (dec_basis, sol[q_dec])


def _exact(solved: Solved, rate: Rate, rhs: Bounds, v_monomials: list):
    """Round V, project it so V̇ stays producible by the decrease basis, project both Grams exactly."""
    v_float, _, (pos_basis, q_pos), (dec_basis, q_dec) = solved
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
        q1 = rational_gram(q_pos, pos_basis, poly_add(v_exact, poly_scale(rhs[0], -1)), **depth)
        q2 = rational_gram(q_dec, dec_basis, poly_add(poly_scale(vdot, -1), poly_scale(rhs[1], -1)), **depth)
        if q1 is not None and q2 is not None:
            return v_exact, (pos_basis, q1), (dec_basis, q2), bits
    return None


def _search(n: int, backend: str, rate: Rate, rate_map: RateMap, rhs: Bounds, degree: int, half: int):
    """A searched V of ``degree`` with both identities for ``rhs`` exact, or None (the decrease's Gram basis
    of degree at most ``half``)."""
    v_monomials = monomials(n, 2, degree)
    pos_full = monomials(n, 1, degree // 2)
    fmap = rate_map(v_monomials)
    # The support V̇ can have whatever V's coefficients are: the Newton polytope of its union.
    dec_support = {m for mono in v_monomials for m in rate({mono: Fraction(1)})}
    dec_full = reduce_basis(dec_support | set(rhs[1]), monomials(n, 1, half))
    first = _solve(n, backend, fmap, rhs, v_monomials, pos_full, dec_full, 0.0)
    if first is None:
        return None
    found = _exact(first, rate, rhs, v_monomials)
    # Peyrl–Parrilo needs Gram matrices strictly inside the PSD cone. An interior-point solution sits
    # near the centre of the face it must lie on, with tiny coefficients where they are forced to
    # vanish: cut both bases to the Newton polytopes of what is left, then ask for a margin.
    for threshold in THRESHOLDS:
        if found is not None:
            break
        v_float, vdot_float = first[0], first[1]
        pos = reduce_basis(_support(v_float, threshold) | set(rhs[0]), pos_full)
        dec = reduce_basis(_support(vdot_float, threshold) | set(rhs[1]), dec_full)
        for margin in MARGINS:
            trial = _solve(n, backend, fmap, rhs, v_monomials, pos, dec, margin)
            found = _exact(trial, rate, rhs, v_monomials) if trial is not None else None
            if found is not None:
                break
    return found


def _fixed_gram(target: dict, n: int, backend: str) -> tuple[list, list[list[Fraction]]] | None:
    """An exact (basis, Gram matrix) of the fixed polynomial ``target`` over its half Newton polytope, or
    None: one SOS solve per margin (0 first) and a Peyrl–Parrilo projection."""
    degree = max((sum(m) for m in target), default=0)
    if degree % 2:
        return None
    basis = reduce_basis(set(target), monomials(n, 0, degree // 2)) or [(0,) * n]
    for margin in (0.0, *MARGINS):
        prog = SOSProgram(n, backend)
        q = prog.sos(basis, margin)
        prog.equal([(q, 1)], _floats(target))
        sol = prog.solve()
        gram = rational_gram(sol[q], basis, target) if sol is not None else None
        if gram is not None:
            return basis, gram
    return None


def _given(v: dict, n: int, backend: str, rate: Rate, rhs: Bounds):
    """The request's V (in z) with both identities for ``rhs`` exact, or None."""
    positivity = _fixed_gram(poly_add(v, poly_scale(rhs[0], -1)), n, backend)
    vdot = rate(v)
    decrease = None if positivity is None else \
        _fixed_gram(poly_add(poly_scale(vdot, -1), poly_scale(rhs[1], -1)), n, backend)
    return None if decrease is None else (v, positivity, decrease, None)


def _cleared(request: CertificateRequest, loop: Shifted) -> tuple[dict, list]:
    """d, the common denominator of f_cl in z (1 for a polynomial f_cl, else positive at z = 0), and d·f_cl,
    as exact polynomials."""
    states = loop.states
    d = sympy.Poly(1, *states)
    for fi in loop.f:
        den = sympy.Poly(sympy.fraction(sympy.together(fi))[1], *states)
        d = d if den.is_ground else d.lcm(den.monic())  # a constant denominator is a coefficient's
    d = d.as_expr()
    try:
        d_poly = to_poly(d, states)
    except (ValueError, sympy.PolynomialError):
        raise request_error(request, f"'{request.kind}' needs dynamics whose common denominator is a "
                                     f"polynomial with rational coefficients, not {to_kernel(d)}") from None
    at_zero = d_poly.get((0,) * len(states), Fraction(0))
    if at_zero == 0:
        raise GenerationFailed(f"the common denominator {to_kernel(d)} of f_cl vanishes at x*")
    if at_zero < 0:
        d, d_poly = -d, poly_scale(d_poly, -1)
    return d_poly, polys_of(sympy.Matrix([sympy.cancel(d * fi) for fi in loop.f]), states, request)


def _exponent_candidates(jacobian: np.ndarray, top: int) -> list[tuple[int, ...]]:
    """The exponents k of φ_k tried in turn: 1 everywhere when the linearization is Hurwitz; then for
    K = 2, …, ``top``: K on the states that the eigenvectors of the eigenvalues on the imaginary axis
    involve (1 elsewhere), then K everywhere."""
    n = len(jacobian)
    values, vectors = np.linalg.eig(jacobian)
    axis = np.flatnonzero(np.abs(values.real) <= AXIS_TOLERANCE)
    involved = {i for j in axis for i in range(n) if abs(vectors[i, j]) > AXIS_TOLERANCE}
    out = [] if len(axis) else [(1,) * n]
    for big in range(2, top + 1):
        for ks in (tuple(big if i in involved else 1 for i in range(n)), (big,) * n):
            if ks not in out:
                out.append(ks)
    return out


def _invariance(fpolys: list, ks: tuple[int, ...], ms: tuple[int, ...], eps: Fraction, backend: str):
    """Multipliers p (one per state i with kᵢ ≥ 1, in the other states) and an exact Gram matrix of
    Σᵢ pᵢ·(d·fᵢ) − ε·Σⱼ zⱼ^(2mⱼ) (j with kⱼ = 0) where zᵢ = 0 for kᵢ ≥ 1, or None."""
    n, w = len(ks), [i for i, k in enumerate(ks) if k]
    restricted = [{m: c for m, c in fpolys[i].items() if not any(m[j] for j in w)} for i in w]
    phi = _phi(tuple(0 if k else m for k, m in zip(ks, ms, strict=True)), eps)
    top = max((sum(m) for g in restricted for m in g), default=0)
    if not w or not phi or not top:
        return None
    others = [m for m in monomials(n, 0, MAX_MULTIPLIER_DEGREE) if not any(m[j] for j in w)]
    basis = [m for m in monomials(n, 1, (MAX_MULTIPLIER_DEGREE + top + 1) // 2) if not any(m[j] for j in w)]
    prog = SOSProgram(n, backend)
    ps, q = [prog.free_poly(others) for _ in w], prog.sos(basis)
    prog.equal([(p, _floats(g)) for p, g in zip(ps, restricted, strict=True)] + [(q, -1)], _floats(phi))
    sol = prog.solve()
    for bits in range(8, 41, 8) if sol is not None else ():
        exact = [{m: c for m, c in round_poly(sol[p], 2**bits).items() if c} for p in ps]
        products = (poly_mul(p, g) for p, g in zip(exact, restricted, strict=True))
        target = poly_add(*products, poly_scale(phi, -1))
        gram = rational_gram(sol[q], basis, target, min_bits=bits, max_bits=bits + 8)
        if gram is not None:
            return exact, (basis, gram)
    return None


def _positivity_exponents(v: dict, n: int) -> tuple[int, ...]:
    """m for V ≥ ε·φ_m: half the lowest power of zᵢ alone in V (1 when there is none)."""
    return tuple(min((m[i] // 2 for m in v if m[i] and sum(m) == m[i]), default=1) or 1 for i in range(n))


def generate(system: System, request: CertificateRequest) -> Generated:
    """A global SOS Lyapunov certificate for the polynomial (or cleared rational) closed loop at x*
    (searched in z = x − x*, or the request's V checked)."""
    states = list(system.states)
    n = len(states)
    loop = shifted(system, request)
    d, fpolys = _cleared(request, loop)
    one = {(0,) * n: Fraction(1)}
    if system.discrete and d != one:
        raise GenerationFailed("a discrete-time map with a denominator is not supported: V(f(x)) must be a "
                               "polynomial")
    if system.discrete:  # z⁺ = f(z + x*) − x*
        fpolys = [poly_add(p, {(0,) * n: -Fraction(str(loop.x_star[s]))})
                  for p, s in zip(fpolys, states, strict=True)]
    require_origin_equilibrium(fpolys)
    jacobian = exact_jacobian(loop.f, states, {s: sympy.Integer(0) for s in states})
    a = np.array(jacobian.evalf(), dtype=float)
    if system.discrete:
        schur_stable(jacobian, request)
    elif np.any(np.linalg.eigvals(a).real > AXIS_TOLERANCE):
        lyapunov_matrix(jacobian, request)  # fails, naming the eigenvalue: x* is unstable
    eps = number(system, request, "epsilon")
    backend = string_option(request, "solver")
    given = given_v(system, request, loop)
    degree = max(sum(m) for m in given) if given else int(number(system, request, "degree"))
    f_degree = max(sum(m) for p in fpolys for m in p) if any(fpolys) else 1
    ms = _positivity_exponents(given, n) if given and not system.discrete else (1,) * n
    if system.discrete:  # the discrete-time theorem has k = 1 only
        rate: Rate = partial(_difference, step=fpolys)
        half = math.ceil(degree * f_degree / 2)
        candidates = [(1,) * n]

        def rate_map(v_monomials: list) -> PolyMap:
            return image_map(v_monomials, [rate({m: Fraction(1)}) for m in v_monomials])
    else:
        rate = partial(lie_derivative, f=fpolys)
        half = math.ceil((degree - 1 + f_degree) / 2)
        candidates = _exponent_candidates(a, min(MAX_EXPONENT, (degree - 1 + f_degree) // 2))
        # then the non-strict route: V̇ ≤ −ε·φ_k ≤ 0 leaving one state out, and LaSalle's invariance identity
        candidates += [tuple(int(j != i) for j in range(n)) for i in range(n)] if n > 1 else []

        def rate_map(v_monomials: list) -> PolyMap:
            return lie_derivative_map(v_monomials, [_floats(p) for p in fpolys])

    start = time.perf_counter()
    found, invariance, tried = None, None, []
    for ks in candidates:
        tried.append(list(ks))
        rhs = (_phi(ms, eps), poly_mul(_phi(ks, eps), d))
        found = _given(given, n, backend, rate, rhs) if given else \
            _search(n, backend, rate, rate_map, rhs, degree, half)
        if found is not None and 0 in ks:
            invariance = _invariance(fpolys, ks, ms, eps, backend)
            found = found if invariance is not None else None
        if found is not None:
            break
    if found is None:
        what = "the given V" if given else f"a degree-{degree} V"
        raise GenerationFailed(f"no exact SOS certificate for {what} on {backend} with V̇ ≤ −ε·Σᵢ zᵢ^(2kᵢ) "
                               f"for k in {[tuple(k) for k in tried]}")
    v_exact, (pos_basis, q1), (dec_basis, q2), bits = found
    seconds = time.perf_counter() - start

    evidence = {"solver": backend, "search_seconds": round(seconds, 3), "rounding_bits": bits,
                "exponents_tried": tried,
                "gram_min_eigenvalues": [float(np.linalg.eigvalsh(np.array(q, dtype=float)).min())
                                         for q in (q1, q2)]}
    bounds = None
    if d != {(0,) * n: 1} or set(ms) != {1} or set(ks) != {1}:
        cleared = None if d == {(0,) * n: 1} else _denominator(d, n, backend, loop)
        bounds = {"exponents": {"positivity": list(ms), "decrease": list(ks)}, "denominator": cleared}
    if invariance is not None:
        ps, gram = invariance
        bounds["invariant_set"] = {"multipliers": [poly_string(loop.to_x(p), states) for p in ps],
                                   "sos": gram_entry(*gram)}
    return global_certificate(request, states, loop.x_star, loop.to_x(v_exact), eps, (pos_basis, q1),
                              (dec_basis, q2), evidence, bounds,
                              THEOREM_DISCRETE if system.discrete else THEOREM)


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


def _denominator(d: dict, n: int, backend: str, loop: Shifted) -> dict:
    """The ``denominator`` entry: d (in x), δ = d(x*)/2 and an exact Gram matrix of d − δ."""
    delta = d[(0,) * n] / 2
    found = _fixed_gram(poly_add(d, {(0,) * n: -delta}), n, backend)
    if found is None:
        raise GenerationFailed(f"d − {delta} did not round to an exact sum of squares for d = "
                               f"{poly_string(loop.to_x(d), loop.states)}: d > 0 is not proved")
    return {"d": poly_string(loop.to_x(d), loop.states), "delta": str(delta), "sos": gram_entry(*found)}


def global_certificate(request: CertificateRequest, states: list, x_star: dict,
                       v: dict[tuple[int, ...], Fraction], eps: Fraction, positivity: tuple[list, list],
                       decrease: tuple[list, list], evidence: dict, bounds: dict | None = None,
                       theorem: dict = THEOREM) -> Generated:
    """The certificate of ``theorem`` (:data:`THEOREM`, or :data:`THEOREM_DISCRETE` on a discrete-time
    system) for the request's kind (``sos_lyapunov``, or a ``region_of_attraction`` whose level set is the
    whole state space): V − ε‖x‖² and the decrease (−V̇ − ε‖x‖², or V − V(z⁺) − ε‖x‖²) given as exact
    ``(basis, Gram)`` pairs in z = x − x*, V in the user's x; with ``bounds`` (its ``exponents`` and
    ``denominator`` entries) the certificate of :data:`THEOREM_BOUNDS`, and with an ``invariant_set`` entry
    too (``sos_lyapunov`` only) that of :data:`THEOREM_LASALLE`."""
    v_string = poly_string(v, states)
    extra = {} if bounds is None else bounds
    lasalle = "invariant_set" in extra
    obligations = ("equilibrium", "polynomial") + ("denominator_positive",) * (bounds is not None) + \
        ("V_positive", "V_decreasing") + ("invariant_set",) * lasalle
    certificate = {
        "id": certificate_id(request),
        "kind": request.kind,
        "theorem": theorem if bounds is None else THEOREM_LASALLE if lasalle else THEOREM_BOUNDS,
        "instantiation": {"equilibrium": request.at, "V": v_string, "epsilon": str(eps), **extra,
                          "positivity": gram_entry(*positivity), "decrease": gram_entry(*decrease)},
        "claims": {"V": v_string, "degree": max(sum(m) for m in v), "globally_asymptotically_stable": True},
        "obligations": [{"name": name, "method": "exact", "hint": {}} for name in obligations],
    }
    box = {s: (float(x_star[s]) - 2.0, float(x_star[s]) + 2.0) for s in states}
    return Generated(certificate, evidence,
                     CertifiedSet(V=poly_expr(v, states), equilibrium=x_star, box=box, claim="global"))
