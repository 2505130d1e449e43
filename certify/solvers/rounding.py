"""Exact rounding of float certificates: Peyrl–Parrilo rounding and projection, exact PSD tests.

H. Peyrl, P. A. Parrilo, "Computing sum of squares decompositions with rational coefficients",
Theoretical Computer Science 409 (2008) 269–281. Untrusted like the rest of :mod:`certify.solvers`
(the kernel re-checks both the identity and Q ⪰ 0); the identity is nevertheless checked here exactly,
so a rounding bug surfaces in the generator rather than as a rejected certificate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np
from flint import fmpq

from certify.solvers.polynomials import Monomial, Polynomial, basis_products, grlex_key

FractionMatrix = list[list[Fraction]]


def _round(x: float, denominator: int) -> Fraction:
    if not math.isfinite(x):
        raise ValueError(f"cannot round {x} to a rational")
    return Fraction(round(x * denominator), denominator)


def round_matrix(p: np.ndarray, denominator: int) -> FractionMatrix:
    """Round the symmetric part (P + Pᵀ)/2 entrywise to the nearest multiple of 1/denominator."""
    p = np.asarray(p, dtype=float)
    sym = 0.5 * (p + p.T)
    n = sym.shape[0]
    out = [[Fraction(0)] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            out[i][j] = out[j][i] = _round(float(sym[i, j]), denominator)
    return out


def round_poly(p: Polynomial, denominator: int) -> dict[Monomial, Fraction]:
    """Round each coefficient to the nearest multiple of 1/denominator (zeros dropped)."""
    out = {m: _round(float(c), denominator) for m, c in p.items()}
    return {m: c for m, c in out.items() if c != 0}


def project_gram(
    q: np.ndarray, basis: Sequence[Monomial], target: Polynomial, denominator: int
) -> FractionMatrix:
    """Round Q to 1/denominator, then project it (Frobenius) onto {Q symmetric : zᵀQz = target}.

    For each monomial m with S_m = {(i, j) : z_i z_j = m}, every Q_ij in S_m gets
    (p_m − Σ_{S_m} Q_ij)/|S_m|; the S_m partition the entries, so this is the orthogonal projection
    and it keeps Q symmetric. ``target`` must be exact (Fraction or int coefficients).

    Raises
    ------
    ValueError
        If a monomial of ``target`` is no product z_i z_j, or a coefficient is a float.
    """
    if any(isinstance(c, float) for c in target.values()):
        raise ValueError("the target polynomial must have exact coefficients")
    groups = basis_products(basis)
    missing = sorted(set(target) - set(groups), key=grlex_key)
    if missing:
        raise ValueError(f"target monomials {missing} are not products of the basis")
    r = round_matrix(q, denominator)
    for m, pairs in groups.items():
        correction = (Fraction(target.get(m, 0)) - sum(r[i][j] for i, j in pairs)) / len(pairs)
        if correction:
            for i, j in pairs:
                r[i][j] += correction
    for m, pairs in groups.items():  # exact check of the identity zᵀRz = target
        if sum(r[i][j] for i, j in pairs) != target.get(m, 0):
            raise RuntimeError(f"projection failed at monomial {m}")
    return r


def is_psd_exact(q: Sequence[Sequence[Fraction | int]], strict: bool = False) -> bool:
    """Whether the symmetric rational matrix ``q`` is PSD (PD when ``strict``), by exact LDLᵀ.

    Symmetric elimination without pivoting: a negative pivot refutes; a zero pivot is allowed (not
    when ``strict``) only if the rest of its row is zero, and the Schur complements stay PSD.
    """
    n = len(q)
    a = [[fmpq(x.numerator, x.denominator) for x in map(Fraction, row)] for row in q]
    if any(a[i][j] != a[j][i] for i in range(n) for j in range(i)):
        return False
    for k in range(n):
        d = a[k][k]
        if d < 0 or (d == 0 and strict):
            return False
        if d == 0:
            if any(a[k][j] != 0 for j in range(k + 1, n)):
                return False
            continue
        for i in range(k + 1, n):
            if a[k][i] == 0:
                continue
            f = a[k][i] / d
            for j in range(i, n):
                a[i][j] -= f * a[k][j]
                a[j][i] = a[i][j]
    return True


def rational_gram(
    q: np.ndarray,
    basis: Sequence[Monomial],
    target: Polynomial,
    min_bits: int = 1,
    max_bits: int = 48,
) -> FractionMatrix | None:
    """The first exact PSD Gram from :func:`project_gram` with denominator 2^k, k = min_bits, …, max_bits.

    ``None`` when none of them is PSD (the float Gram was too close to the boundary, or p is no SOS).
    """
    for bits in range(min_bits, max_bits + 1):
        r = project_gram(q, basis, target, 2**bits)
        if is_psd_exact(r):
            return r
    return None


def project_to_nullspace(values: Sequence[Fraction], rows: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """The exact orthogonal projection of ``values`` onto {v : R v = 0} (R given by its rows).

    Used to make rounded coefficients of a free polynomial satisfy the linear conditions an SOS
    decomposition imposes exactly (e.g. coefficients of monomials no basis product can produce).
    """
    if not rows:
        return list(values)
    from flint import fmpq_mat

    r = fmpq_mat([[fmpq(x.numerator, x.denominator) for x in map(Fraction, row)] for row in rows])
    rref, rank = r.rref()
    r = fmpq_mat([[rref[i, j] for j in range(r.ncols())] for i in range(rank)])
    v = fmpq_mat([[fmpq(x.numerator, x.denominator)] for x in map(Fraction, values)])
    correction = r.transpose() * (r * r.transpose()).solve(r * v)
    out = v - correction
    return [Fraction(int(out[i, 0].p), int(out[i, 0].q)) for i in range(out.nrows())]
