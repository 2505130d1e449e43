"""Polynomial nonnegativity by sums of squares: ``certificate sos with p = …`` (``region = "NAME"``).

Search, in one SDP, Gram matrices Q ⪰ 0 and (on a box) Sᵢ ⪰ 0 with p = zᵀQz + Σᵢ (wᵀSᵢw)·gᵢ,
gᵢ = (xᵢ − loᵢ)(hiᵢ − xᵢ); globally z is cut to half the Newton polytope of p. Then round: each Sᵢ to an
exact PSD matrix, and Q by the Peyrl–Parrilo projection onto p − Σᵢ σᵢ·gᵢ exactly. No exact
decomposition found: the verdict is inconclusive, never a float answer — for a p that is ≥ 0 and no sum
of squares (the Motzkin polynomial), and also for some sums of squares whose Gram matrices are all
singular in an irrational direction (real zeros of p at irrational points): the projection of a rounded
float Gram matrix then misses the cone's face.
"""

from __future__ import annotations

import time
from fractions import Fraction

import numpy as np
import sympy

from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import request_error, string_option
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import gram_entry, to_poly
from certify.kernel import nonnegative
from certify.kernel.statements import SOS, SOS_BOX
from certify.solvers.newton import reduce_basis
from certify.solvers.polynomials import Monomial, gram_poly, monomials, poly_add, poly_mul, poly_scale
from certify.solvers.rounding import is_psd_exact, rational_gram, round_matrix
from certify.solvers.sos import SOSProgram

CITATION = ("a sum of squares is ≥ 0; on a box each (xᵢ − loᵢ)(hiᵢ − xᵢ) ≥ 0 (the S-procedure); SOS "
            "relaxation (P. A. Parrilo 2000); exact rounding (H. Peyrl, P. A. Parrilo 2008)")
Exact = dict[Monomial, Fraction]
Bound = tuple[int, Fraction, Fraction]


def _polynomial(system: System, request: CertificateRequest) -> Exact:
    """p with the parameters' values, exactly, in the variables (an input error otherwise)."""
    p = request.options["p"]
    others = sorted(s.name for s in p.free_symbols - set(system.variables) - set(system.parameter_values()))
    if others:
        raise request_error(request, f"p must be a polynomial in the variables, but it uses '{others[0]}'",
                            "p")
    try:
        return to_poly(p.xreplace(system.parameter_values()), list(system.variables))
    except (ValueError, sympy.PolynomialError):
        raise request_error(request, "p must be a polynomial with rational coefficients in the variables, "
                                     f"not {to_kernel(p)}", "p") from None


def _bounds(system: System, request: CertificateRequest) -> list[Bound]:
    """The bounds (index of the variable, lo, hi) of the region the request names, none without one."""
    name = request.options.get("region")
    if name is None:
        return []
    if name not in system.regions:
        raise request_error(request, f"unknown region '{name}'", "region")
    index = {v.name: i for i, v in enumerate(system.variables)}
    out = []
    for var, (lo, hi) in system.regions[name].bounds.items():
        ends = [e.xreplace(system.parameter_values()) for e in (lo, hi)]
        if var not in index or not all(isinstance(e, sympy.Rational) for e in ends):
            raise request_error(request, f"region '{name}' must bound variables only, by rational numbers "
                                         f"('{var}' is not such a bound)", "region")
        out.append((index[var], *(Fraction(int(e.p), int(e.q)) for e in ends)))
    return out


def check_request(system: System, request: CertificateRequest) -> None:
    """Before any work: no equilibrium, p is a polynomial in the variables, the region bounds variables."""
    if request.at is not None:
        raise request_error(request, "sos is about a polynomial, not an equilibrium: write it without 'at'")
    _polynomial(system, request)
    _bounds(system, request)


def _g(n: int, bound: Bound) -> Exact:
    """(x_j − lo)(hi − x_j) = −x_j² + (lo + hi)·x_j − lo·hi."""
    j, lo, hi = bound
    e = [tuple(k * (i == j) for i in range(n)) for k in (2, 1, 0)]
    return {m: c for m, c in zip(e, (Fraction(-1), lo + hi, -lo * hi), strict=True) if c}


def _solve(n: int, backend: str, p: Exact, gs: list[Exact], basis: list, sigma_basis: list) -> list | None:
    """One SDP: p = zᵀQz + Σᵢ (wᵀSᵢw)·gᵢ; the float [Q, S₁, …] or None."""
    prog = SOSProgram(n, backend)
    grams = [prog.sos(basis)] + [prog.sos(sigma_basis) for _ in gs]
    floats = [{(0,) * n: 1.0}] + [{m: float(c) for m, c in g.items()} for g in gs]
    prog.equal(list(zip(grams, floats, strict=True)), {m: float(c) for m, c in p.items()})
    sol = prog.solve()
    return None if sol is None else [sol[g] for g in grams]


def _exact(p: Exact, gs: list[Exact], basis: list, sigma_basis: list, floats: list) -> tuple | None:
    """Exact PSD multipliers (rounded) and Q (projected onto p − Σ σᵢ·gᵢ), or None."""
    for bits in range(8, 41, 4):
        sigmas = [round_matrix(s, 2**bits) for s in floats[1:]]
        if not all(is_psd_exact(s) for s in sigmas):
            continue
        target = poly_add(p, *(poly_scale(poly_mul(gram_poly(s, sigma_basis), g), -1)
                               for s, g in zip(sigmas, gs, strict=True)))
        try:
            q = rational_gram(floats[0], basis, target, min_bits=bits, max_bits=bits + 8)
        except ValueError:  # a monomial of the target that no product of the basis gives
            return None
        if q is not None:
            return q, sigmas, bits
    return None


def generate(system: System, request: CertificateRequest) -> Generated:
    """A ``sos`` certificate of p ≥ 0 everywhere, or on the region's box."""
    n, p, bounds = len(system.variables), _polynomial(system, request), _bounds(system, request)
    backend, degree = string_option(request, "solver"), max((sum(m) for m in p), default=0)
    if degree % 2 and not bounds:
        raise GenerationFailed(f"p has odd degree {degree}: it is no sum of squares (it takes negative "
                               "values)")
    half = (degree + degree % 2) // 2 if bounds else degree // 2
    gs = [_g(n, b) for b in bounds]
    sigma_basis = monomials(n, 0, max(half - 1, 0))
    basis = monomials(n, 0, max(half, 1)) if bounds else reduce_basis(set(p)) or [(0,) * n]
    start = time.perf_counter()
    floats = _solve(n, backend, p, gs, basis, sigma_basis)
    if floats is None:
        raise GenerationFailed(f"the SOS program is infeasible on {backend}: p has no sum-of-squares "
                               "certificate of this degree (which does not show p < 0 anywhere: the Motzkin "
                               "polynomial is ≥ 0 and no sum of squares)")
    found = _exact(p, gs, basis, sigma_basis, floats)
    if found is None:
        raise GenerationFailed("the SOS solution did not round to exact PSD Gram matrices")
    q, sigmas, bits = found
    seconds = time.perf_counter() - start

    region, p_text = request.options.get("region"), to_kernel(request.options["p"])
    certificate = {
        "id": certificate_id(request), "kind": request.kind,
        "theorem": {"name": SOS if region is None else SOS_BOX, "citation": CITATION},
        "instantiation": {"p": p_text, "region": region,
                          "multipliers": [gram_entry(sigma_basis, s) for s in sigmas],
                          "sos": gram_entry(basis, q)},
        "claims": {"p": p_text, "degree": degree, "nonnegative": True, "region": region},
        "obligations": [{"name": o, "method": "exact", "hint": {}} for o in nonnegative.ORDER],
    }
    evidence = {"solver": backend, "search_seconds": round(seconds, 3), "rounding_bits": bits,
                "gram_min_eigenvalues": [float(np.linalg.eigvalsh(np.array(m, dtype=float)).min())
                                         for m in (q, *sigmas)]}
    return Generated(certificate, evidence)
