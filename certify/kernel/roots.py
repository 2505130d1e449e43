"""Real roots of a univariate rational polynomial, counted exactly by Sturm's theorem.

The generators isolate roots (numerically, then rounded to rationals); the kernel only counts: the number of
distinct real roots of p in (lo, hi] is V(lo) − V(hi), V(t) the sign variations of p's Sturm chain at t
(lo < hi, p(lo) ≠ 0; ``None`` stands for −∞ at ``lo`` and +∞ at ``hi``). A bound such as ε* is then
certified by an isolating interval: p(a), p(b) of opposite signs and exactly one root in (a, b].
"""

from __future__ import annotations

from flint import fmpq, fmpq_poly

from certify.kernel import numbers as nb
from certify.kernel.errors import FormatError, Undecidable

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


def _sign(x: fmpq) -> int:
    return (x > 0) - (x < 0)


def _signs_at(chain: list[fmpq_poly], t: fmpq | None, upper: bool) -> list[int]:
    if t is None:  # ±∞: the sign of the leading coefficient, times (−1)^degree at −∞
        return [_sign(q.coeffs()[-1]) * (1 if upper or q.degree() % 2 == 0 else -1) for q in chain]
    return [_sign(q(t)) for q in chain]


def _variations(signs: list[int]) -> int:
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
