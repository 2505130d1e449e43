"""The range of a number a system file gives: :class:`Number` (an option's value, a horizon), its words.

This module needs sympy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy


def _show(q: Fraction) -> str:
    """A bound as a reader writes it: ``1000``, ``1/2``, ``10^-12``."""
    if q > 0 and q.numerator == 1 and str(q.denominator).rstrip("0") == "1" and q.denominator >= 10**4:
        return f"10^-{len(str(q.denominator)) - 1}"
    if q.denominator == 1 and q.numerator >= 10**4 and str(q.numerator).rstrip("0") == "1":
        return f"10^{len(str(q.numerator)) - 1}"
    return str(q)


def _given(value: sympy.Expr) -> str:
    """A value in a message: exact when short, else to three digits (``≈ 1.00e-300``)."""
    text = str(value)
    return text if len(text) <= 24 else "≈ " + str(sympy.N(value, 3)).replace("E", "e")


@dataclass(frozen=True)
class Number:
    """The values a number of a file may take: ``low ≤ x ≤ high`` (``<`` at an open end), and ``x ≥ floor``.

    Attributes
    ----------
    low, high : Fraction
        The ends of the range.
    floor : Fraction or None
        A least value inside an open ``low`` end (the domain is ``0 < ε < 1``, but ε = 10⁻³⁰⁰ would make
        numbers no check should build): said as ``…, at least 1/1000``.
    meaning : str
        What the number is, shown in the message.
    kind : str
        ``"rational"`` (an exact rational), ``"whole"`` (an integer), ``"even"`` (an even integer) or
        ``"real"`` (any real constant, such as ``2*pi``).
    low_open, high_open : bool
        Whether ``low`` (``high``) itself is excluded.
    symbol : str or None
        The letter the message uses (default: the option's name).
    lead : str
        Words before the range in the message (``"positive, "``).
    entries : bool
        A vector of such numbers (every entry in range), rather than one.
    """

    low: Fraction
    high: Fraction
    meaning: str
    kind: str = "rational"
    low_open: bool = False
    high_open: bool = False
    symbol: str | None = None
    lead: str = ""
    entries: bool = False
    floor: Fraction | None = None

    def describe(self, name: str) -> str:
        """``a rational number d with 0 < d < 1``: what a value must be, in words (a vector option's
        entries: ``positive rational numbers q with …``)."""
        noun = {"rational": "rational number", "whole": "whole number", "even": "even whole number",
                "real": "number"}[self.kind]
        if self.low > 0 and self.kind != "real":
            noun = "positive " + noun
        noun = f"{noun}s" if self.entries else ("an " if noun[0] in "aeiou" else "a ") + noun
        s = self.symbol or name
        low, high = ("<" if self.low_open else "≤"), ("<" if self.high_open else "≤")
        floor = "" if self.floor is None else f", at least {_show(self.floor)}"
        return f"{self.lead}{noun} {s} with {_show(self.low)} {low} {s} {high} {_show(self.high)}{floor}"

    def wanted(self, what: str, name: str) -> str:
        """``option delta must be a positive rational number δ with … (its meaning)``: the start of every
        message about a value that is not one of these numbers."""
        return f"{what} must be {self.describe(name)} ({self.meaning})"

    def problem(self, value: object, what: str, name: str) -> str | None:
        """Why ``value`` (parameters substituted) is not one of these numbers, or None.

        ``what`` names it in the message (``option bisections``, ``the horizon``).
        """
        wanted = self.wanted(what, name)
        if isinstance(value, sympy.MatrixBase) and (not self.entries or value.cols != 1):
            shape = f"a vector of length {value.rows}" if value.cols == 1 else \
                f"a {value.rows}x{value.cols} matrix"
            return f"{wanted}, not {shape}"
        if self.entries and not isinstance(value, sympy.MatrixBase):
            return f"{wanted}, not a scalar"
        values = list(value) if isinstance(value, sympy.MatrixBase) else [value]
        for v in values:
            why = self._one(v)
            if why is not None:
                return f"{wanted}, not {why}"
        return None

    def _one(self, v: object) -> str | None:
        """Why one value is not in the range (its text), or None."""
        if not isinstance(v, sympy.Expr) or not (v.is_number and v.is_real and v.is_finite):
            free = isinstance(v, sympy.Basic) and v.free_symbols
            return f"{v} (a constant of parameters and numbers is needed)" if free else f"{v}"
        if self.kind != "real" and not v.is_Rational:
            return _given(v)
        if self.kind in ("whole", "even") and not v.is_Integer:
            return _given(v)
        if self.kind == "even" and int(v) % 2:
            return _given(v)
        x = v if v.is_Rational else sympy.N(v, 30)
        low, high = sympy.Rational(self.low.numerator, self.low.denominator), \
            sympy.Rational(self.high.numerator, self.high.denominator)
        below = (x <= low if self.low_open else x < low) or (self.floor is not None and x < self.floor)
        above = x >= high if self.high_open else x > high
        return _given(v) if below or above else None
