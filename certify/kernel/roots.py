"""Real roots of a univariate rational polynomial, counted exactly by Sturm's theorem.

The generators isolate roots (numerically, then rounded to rationals); the kernel only counts: the number of
distinct real roots of p in (lo, hi] is V(lo) − V(hi), V(t) the sign variations of p's Sturm chain at t
(lo < hi, p(lo) ≠ 0; ``None`` stands for −∞ at ``lo`` and +∞ at ``hi``). A bound such as ε* is then
certified by an isolating interval: p(a), p(b) of opposite signs and exactly one root in (a, b].

Roots in the open left half-plane are decided by the Hurwitz criterion: a real polynomial
a₀sᴺ + a₁sᴺ⁻¹ + … + a_N with a₀ > 0 has all its roots in Re s < 0 iff its Hurwitz determinants
Δ₁, …, Δ_N are all > 0 (Gantmacher, The Theory of Matrices, vol. 2, ch. XV, §6).
"""

from __future__ import annotations

from collections.abc import Sequence

from flint import fmpq, fmpq_mat, fmpq_poly

from certify.kernel import numbers as nb
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.linalg import charge_elimination

MAX_DEGREE = 64  # Sturm chains of larger degree grow coefficients beyond what a check should build


def _charge(p: fmpq_poly) -> None:
    bits = max((c.height_bits() for c in p.coeffs()), default=0)
    if bits > nb.MAX_BITS:
        raise Undecidable(f"a Sturm chain coefficient of more than {nb.MAX_BITS} bits")
    nb.charge(nb.STEP + (p.degree() + 1) * (bits // 16 + 1))


def sturm_chain(p: fmpq_poly) -> list[fmpq_poly]:
    """p, p′, then the negated remainders until 0 (each made monic up to sign, which keeps signs)."""
    if p.degree() < 0:
        raise FormatError("the zero polynomial has no isolated roots")
    if p.degree() > MAX_DEGREE:
        raise Undecidable(f"a polynomial of degree {p.degree()} > {MAX_DEGREE}")
    chain = [p, p.derivative()]
    while chain[-1].degree() > 0:
        r = -(chain[-2] % chain[-1])
        if r.degree() < 0:  # chain[-1] is gcd(p, p′): p has a repeated root, and the count stays right
            break
        r = r * (1 / abs(r.coeffs()[-1]))  # a positive factor: signs, hence variations, are unchanged
        _charge(r)
        chain.append(r)
    return [q for q in chain if q.degree() >= 0]


def _signs_at(chain: list[fmpq_poly], t: fmpq | None, upper: bool) -> list[int | None]:
    if t is None:  # ±∞: the sign of the leading coefficient, times (−1)^degree at −∞
        return [nb.sign(q.coeffs()[-1] * (1 if upper or q.degree() % 2 == 0 else -1)) for q in chain]
    return [nb.sign(q(t)) for q in chain]


def _variations(signs: list[int | None]) -> int:
    nonzero = [s for s in signs if s != 0]
    return sum(1 for a, b in zip(nonzero, nonzero[1:], strict=False) if a != b)


def count_roots(p: fmpq_poly, lo: fmpq | None, hi: fmpq | None) -> int:
    """The number of distinct real roots of ``p`` in (lo, hi] (``None``: −∞ for lo, +∞ for hi).

    Raises
    ------
    FormatError
        If lo ≥ hi, p is 0, or p(lo) = 0 (Sturm's count needs a non-root at the left end).
    """
    if lo is not None and hi is not None and not lo < hi:
        raise FormatError(f"an empty interval ({lo}, {hi}]")
    if lo is not None and p(lo) == 0:
        raise FormatError(f"the left end {lo} is a root")
    chain = sturm_chain(p)
    return _variations(_signs_at(chain, lo, False)) - _variations(_signs_at(chain, hi, True))


def positive_part(p: fmpq_poly) -> fmpq_poly:
    """p divided by the largest power of t that divides it: the same sign and the same roots on t > 0, and
    not 0 at t = 0 (unless p is 0)."""
    nb.charge(nb.STEP * (p.degree() + 1))
    while not p.is_zero() and p(0) == 0:
        p = p // fmpq_poly([0, 1])
    return p


def interpolate(points: Sequence[tuple[fmpq, fmpq]]) -> fmpq_poly:
    """The polynomial of degree < len(points) through ``points`` (distinct abscissae), by Newton's
    divided differences."""
    xs, table, n = [x for x, _ in points], [y for _, y in points], len(points)
    nb.charge(nb.STEP * n * n)
    for k in range(1, n):
        table[k:] = [(table[i] - table[i - 1]) / (xs[i] - xs[i - k]) for i in range(k, n)]
    out = fmpq_poly([0])
    for k in reversed(range(n)):
        out = out * fmpq_poly([-xs[k], 1]) + table[k]
    return out


def hurwitz_determinants(coeffs: Sequence[fmpq]) -> list[fmpq]:
    """Δ₁, …, Δ_N of a₀sᴺ + … + a_N given as ``[a₀, …, a_N]``: the leading principal minors of the
    Hurwitz matrix H_ij = a_{2j−i} (1-based; a_k = 0 outside 0 ≤ k ≤ N)."""
    a, out = dict(enumerate(coeffs)), []
    for k in range(1, len(coeffs)):
        h = fmpq_mat(k, k, [a.get(2 * j - i, fmpq(0)) for i in range(1, k + 1) for j in range(1, k + 1)])
        charge_elimination(h)
        out.append(h.det())
    return out


def hurwitz_failure(p: fmpq_poly) -> tuple[int, fmpq] | None:
    """``None`` when every root of ``p`` (degree ≥ 1) has Re s < 0; else the first Hurwitz determinant
    that is not > 0, as (k, Δ_k) (for ±p, whichever has a positive leading coefficient)."""
    coeffs = p.coeffs()[::-1]
    sign = 1 if coeffs[0] > 0 else -1
    for k, d in enumerate(hurwitz_determinants([c * sign for c in coeffs]), 1):
        if not d > 0:
            return k, d
    return None
