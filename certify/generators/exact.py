"""Turning exact sympy numbers into certificate numbers (``"p/q"`` or ``["lo", "hi"]``)."""

from __future__ import annotations

import math
from fractions import Fraction

import sympy

#: Decimal digits used to enclose an irrational number between two rationals.
ENCLOSURE_DIGITS = 30  # well above the kernel's 128-bit balls (about 38 digits)


def rational_string(value: sympy.Rational | Fraction | int) -> str:
    """Print an exact rational as ``"p/q"`` (or ``"p"`` when it is an integer)."""
    q = Fraction(int(value.p), int(value.q)) if isinstance(value, sympy.Rational) else Fraction(value)
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


def certificate_number(value: sympy.Expr) -> str | list[str]:
    """An exact rational as ``"p/q"``; any other real number as a narrow rational interval.

    The interval is found numerically (``evalf`` with extra digits) and widened by a few units in the
    last place; it is untrusted: the kernel checks that it contains the kernel's own enclosure.

    Raises
    ------
    ValueError
        If ``value`` is not an exact real number (a float, a free symbol is left, or it is complex).
    """
    if isinstance(value, sympy.Rational):
        return rational_string(value)
    if isinstance(value, sympy.Float) or value.free_symbols or not value.is_real:
        raise ValueError(f"not a real number: {value}")
    approx = sympy.Rational(value.evalf(ENCLOSURE_DIGITS + 20))
    unit = sympy.Rational(1, 10**ENCLOSURE_DIGITS)
    lo = sympy.floor(approx / unit) * unit - unit
    hi = sympy.ceiling(approx / unit) * unit + unit
    return [rational_string(lo), rational_string(hi)]


def matrix_entries(matrix: sympy.Matrix) -> list[list[str | list[str]]]:
    """Every entry of ``matrix`` as a certificate number, row by row."""
    return [[certificate_number(matrix[i, j]) for j in range(matrix.cols)] for i in range(matrix.rows)]


def integer_vector(vector: sympy.Matrix) -> list[sympy.Rational]:
    """Scale a rational vector to coprime integers with a positive first non-zero entry."""
    entries = [sympy.Rational(v) for v in vector]
    scale = math.lcm(*[int(e.q) for e in entries])
    ints = [int(e * scale) for e in entries]
    divisor = math.gcd(*ints) or 1
    sign = next((-1 if i < 0 else 1 for i in ints if i != 0), 1)
    return [sympy.Rational(sign * i, divisor) for i in ints]


def rounded(x: float, up: bool, digits: int = 6) -> Fraction:
    """A rational with ``digits`` significant digits, rounded up or down from ``x``."""
    if x == 0:
        return Fraction(0)
    scale = Fraction(10) ** (digits - 1 - math.floor(math.log10(abs(x))))
    y = Fraction(x) * scale
    return Fraction(math.ceil(y) if up else math.floor(y)) / scale
