"""Monomial basis reduction for p = zᵀQz: half the Newton polytope, then diagonal consistency.

Only the support of p is used, so this also serves polynomials whose coefficients are decision
variables (pass every monomial that may have a non-zero coefficient). Untrusted: dropping a needed
monomial only makes the SOS search fail; it cannot make a wrong certificate pass the kernel.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
from scipy.optimize import linprog

from certify.solvers.polynomials import Monomial, monomial_product, monomials


def half_newton_polytope(
    support: Iterable[Monomial], candidates: Sequence[Monomial] | None = None
) -> list[Monomial]:
    """The monomials m (of ``candidates``) with 2m in the convex hull of ``support``.

    Without ``candidates``, every monomial inside the halved degree and per-variable exponent bounds
    of ``support`` is tried, in graded lexicographic order. Each hull test is a small feasibility LP
    (λ ≥ 0, Σλ = 1, Σ λ_s s = 2m), robust for polytopes that are not full-dimensional (homogeneous p).
    """
    points = np.array(sorted(set(support)), dtype=float)
    if points.size == 0:
        return []
    nvars = points.shape[1]
    if candidates is None:
        degrees = points.sum(axis=1)
        lo, hi = np.ceil(points.min(axis=0) / 2), np.floor(points.max(axis=0) / 2)
        candidates = [
            m
            for m in monomials(nvars, int(np.ceil(degrees.min() / 2)), int(degrees.max() // 2))
            if np.all(lo <= m) and np.all(np.array(m) <= hi)
        ]
    a_eq = np.vstack([points.T, np.ones(len(points))])
    keep = []
    for m in candidates:
        b_eq = np.append(2 * np.array(m, dtype=float), 1.0)
        lp = linprog(np.zeros(len(points)), A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
        if lp.status == 0:
            keep.append(m)
    return keep


def prune_diagonal(basis: Sequence[Monomial], support: Iterable[Monomial]) -> list[Monomial]:
    """Drop, until none is left, each m whose square 2m is neither in ``support`` nor z_i z_j (i ≠ j).

    Such an x^(2m) gets its coefficient from Q_mm alone, so Q_mm = 0 and (Q ⪰ 0) row m vanishes.
    """
    supp = set(support)
    basis = list(basis)
    while True:
        cross = {monomial_product(a, b) for i, a in enumerate(basis) for b in basis[i + 1 :]}
        kept = [m for m in basis if monomial_product(m, m) in supp or monomial_product(m, m) in cross]
        if len(kept) == len(basis):
            return kept
        basis = kept


def reduce_basis(
    support: Iterable[Monomial], candidates: Sequence[Monomial] | None = None
) -> list[Monomial]:
    """:func:`half_newton_polytope` followed by :func:`prune_diagonal`."""
    supp = set(support)
    return prune_diagonal(half_newton_polytope(supp, candidates), supp)
