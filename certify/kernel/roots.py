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
from typing import cast

from flint import acb, fmpq, fmpq_mat, fmpq_poly, fmpz, fmpz_poly

from certify.kernel import numbers as nb
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.linalg import charge_elimination

MAX_DEGREE = 64  # Sturm chains of larger degree grow coefficients beyond what a check should build
MAX_RADICAL_BITS = 128  # √n is simplified (square factors taken out) only for n up to this size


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


def _integral(p: fmpq_poly) -> fmpz_poly:
    """``p`` times its coefficients' common denominator."""
    return fmpz_poly([int(c * p.denom()) for c in p.coeffs()])


def written(p: fmpq_poly) -> str:
    """``p`` in s, scaled to integer coefficients, highest power first: ``s^3 - 2``, ``2*s^2 - s + 1``."""
    q, out = _integral(p), ""
    for k in range(q.degree(), -1, -1):
        c = int(q[k])
        if c:
            power = "" if k == 0 else "s" if k == 1 else f"s^{k}"
            size = str(abs(c)) if abs(c) != 1 or not power else ""
            term = f"{size}*{power}" if size and power else size or power
            out += (" - " if c < 0 else " + ") + term if out else ("-" if c < 0 else "") + term
    return out


def _radical(r: fmpq) -> str:
    """√r for a rational r > 0, exactly: ``2``, ``sqrt(2)``, ``3*sqrt(5)/7`` (√(p/q) = √(pq)/q)."""
    n, c, f = r.p * r.q, fmpz(1), fmpz(1)
    if n.bit_length() <= MAX_RADICAL_BITS:
        for prime, e in n.factor():
            c, f = c * prime ** (e // 2), f * prime ** (e % 2)
    else:
        f = n
    scale = fmpq(c, r.q)
    if f == 1:
        return str(scale)
    root = f"sqrt({f})" if scale.p == 1 else f"{scale.p}*sqrt({f})"
    return root if scale.q == 1 else f"{root}/{scale.q}"


def _quadratic(q: fmpz_poly) -> list[str]:
    """The two roots of an irreducible a·s² + b·s + c in closed form: −b/2a ± √Δ/2a, Δ = b² − 4ac."""
    a, b, c = (fmpq(q[k]) for k in (2, 1, 0))
    centre, disc = -b / (2 * a), (b * b - 4 * a * c) / (4 * a * a)
    part = _radical(abs(disc))
    if disc < 0:
        part = "i" if part == "1" else f"i*{part}" if "sqrt" in part else f"{part}*i"
    if centre == 0:
        return [part, f"-{part}"]
    return [f"{centre} + {part}", f"{centre} - {part}"]


def _approximately(z: acb) -> str:
    """A root's label for a reader: 7 significant digits of its enclosure, ``-0.6299605 + 1.091124i``."""
    re, im = z.real.str(7, radius=False), z.imag.str(7, radius=False)
    if im == "0":
        return re
    return f"{re} {'-' if im.startswith('-') else '+'} {im.lstrip('-')}i"


def algebraic_names(p: fmpq_poly) -> list[str]:
    """The roots of ``p`` (degree ≥ 1), each once per multiplicity, named exactly: rationals as ``-2/3``, the
    roots of an irreducible quadratic in closed form (``i``, ``-1/2 + i*sqrt(3)/2``, ``sqrt(2)``), others as
    ``root of s^3 - 2 ≈ 1.259921``: the irreducible factor, exact, and 7 digits of flint's isolating enclosure
    of the root, to tell its roots apart for a reader."""
    _charge(p)
    names = []
    for factor, multiplicity in p.factor()[1]:
        q = _integral(factor)
        if q.degree() == 1:
            roots = [str(fmpq(-q[0], q[1]))]
        elif q.degree() == 2:
            roots = _quadratic(q)
        else:
            with nb.working_precision():
                enclosures = cast("list[tuple[acb, int]]", q.complex_roots())  # flint's stub: list[acb]
            roots = [f"root of {written(factor)} ≈ {_approximately(z)}" for z, _ in enclosures]
        names += roots * multiplicity
    return names
