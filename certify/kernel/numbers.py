"""The kernel's value domain: exact rationals, exact rational multiples of π, else ``arb`` balls.

A value is an ``fmpq``, a :class:`PiMultiple` (``q·π``, so ``-pi/2`` stays exact) or a finite ``arb``
ball enclosing the real number. Operations stay exact whenever the result is provably rational (or a
rational multiple of π). A question a ball cannot settle raises :class:`Undecidable`; a provably
undefined value raises :class:`DomainError`.

Work is counted: inside :func:`budget` (one per document) every costly step calls :func:`charge` first, and is
refused (Undecidable) once the document has spent ``MAX_WORK`` units, so no input makes a check run long or
exhaust memory; an exact rational above ``MAX_BITS`` bits is refused too. Charges depend on the input only,
never on the machine (fast paths charge what general ones do); on the development container a unit lasts
20–45 ns in covers' leaf checks, about 90 in host's (docs/formats.md, Limits; bench/large_covers.py).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TypeAlias

from flint import arb, ctx, fmpq

from certify.kernel.errors import DomainError, FormatError, Undecidable

PREC = 128  # bits, for every ball computation
MAX_BITS = 1 << 20  # largest exact rational an operation may build, and largest exponent of a bound
MAX_WORK = 10**9  # work units one document may spend: a unit stands for about 10 ns of compiled arithmetic,
STEP = 100  # and an interpreted step of the kernel (one node evaluated, one entry updated) is STEP units
_ZERO = arb(0)
# cos(kπ/6) for the k (mod 12) where it is rational (Niven: only 0, ±1/2, ±1 occur at rational multiples)
_COS_SIXTHS = {0: (1, 1), 2: (1, 2), 3: (0, 1), 4: (-1, 2), 6: (-1, 1), 8: (-1, 2), 9: (0, 1), 10: (1, 2)}


@dataclass(frozen=True)
class PiMultiple:
    """The exact real number ``coef·π``, ``coef`` a non-zero ``fmpq``."""

    coef: fmpq


Value: TypeAlias = "fmpq | PiMultiple | arb"


class working_precision:  # a class, not a @contextmanager generator: it enters and leaves ten times faster
    """``with working_precision():`` sets ``flint.ctx.prec`` to :data:`PREC` for the block, then resets it."""

    def __enter__(self) -> None:
        self.old, ctx.prec = ctx.prec, PREC

    def __exit__(self, *exc: object) -> None:
        ctx.prec = self.old


class _Budget:
    left: int | None = None  # None: not in a document check; process-global, as flint's precision is


@contextmanager
def budget(units: int = MAX_WORK) -> Iterator[None]:
    """Count :func:`charge` against ``units`` for the block (the check of one document)."""
    old, _Budget.left = _Budget.left, units
    try:
        yield
    finally:
        _Budget.left = old


def charge(units: int) -> None:
    """Spend ``units`` of work; Undecidable once the current :func:`budget` is spent (and ever after)."""
    if _Budget.left is not None:
        _Budget.left -= int(units)
        if _Budget.left < 0:
            raise Undecidable(f"the document needs more work than the kernel's budget of {MAX_WORK} units")


def _exact(a: fmpq, b: fmpq) -> None:
    """Charge an exact operation on a and b, and refuse it when the result could exceed MAX_BITS."""
    bits = a.height_bits() + b.height_bits()
    charge(STEP + bits // 16)
    if bits > MAX_BITS:
        raise Undecidable(f"an exact rational of more than {MAX_BITS} bits")


def _is(v: Value, q: int | fmpq) -> bool:
    return isinstance(v, fmpq) and v == q


def _finite(x: arb) -> arb:
    if not x.is_finite():
        raise Undecidable("an enclosure is not finite at the working precision")
    return x


def to_arb(v: Value) -> arb:
    """A ball enclosing ``v`` at the current precision."""
    if type(v) is arb:
        return v
    return arb(v) if isinstance(v, fmpq) else arb.pi() * arb(v.coef) if isinstance(v, PiMultiple) else v


def show(v: Value) -> str:
    """``"3/4"``, ``"-1/2*pi"`` or the ball's text."""
    return f"{v.coef}*pi" if isinstance(v, PiMultiple) else str(v)


def sign(v: Value) -> int | None:
    """-1, 0 or 1; ``None`` when a ball contains 0 but is not exactly 0."""
    if type(v) is arb:
        return 0 if v.is_zero() else 1 if v > _ZERO else -1 if v < _ZERO else None
    v = v.coef if isinstance(v, PiMultiple) else v
    return (v > 0) - (v < 0)


def is_zero(v: Value) -> bool | None:
    """Whether ``v`` is 0; ``None`` when it cannot be decided (a ball containing 0)."""
    s = sign(v)
    return None if s is None else s == 0


def neg(a: Value) -> Value:
    """``-a``."""
    return PiMultiple(-a.coef) if isinstance(a, PiMultiple) else -a


def add(a: Value, b: Value) -> Value:
    """``a + b``."""
    if type(a) is arb and type(b) is arb:  # balls: the common case in a cover's leaf
        return _finite(a + b)
    if isinstance(a, fmpq) and isinstance(b, fmpq):
        _exact(a, b)
        return a + b
    if isinstance(a, PiMultiple) and isinstance(b, PiMultiple):
        _exact(a.coef, b.coef)
        return PiMultiple(a.coef + b.coef) if a.coef + b.coef != 0 else fmpq(0)
    if _is(a, 0) or _is(b, 0):
        return b if _is(a, 0) else a
    return _finite(to_arb(a) + to_arb(b))


def sub(a: Value, b: Value) -> Value:
    """``a - b``."""
    return add(a, neg(b))


def mul(a: Value, b: Value) -> Value:
    """``a * b``; an exact factor 0 or 1 keeps the result exact."""
    if type(a) is arb and type(b) is arb:  # balls: the common case in a cover's leaf
        return _finite(a * b)
    qa, qb = type(a) is fmpq, type(b) is fmpq
    if (qa and a == 0) or (qb and b == 0):
        return fmpq(0)
    if (qa and a == 1) or (qb and b == 1):
        return b if qa and a == 1 else a
    if isinstance(a, arb) or isinstance(b, arb):
        return _finite(to_arb(a) * to_arb(b))
    x, y = a.coef if isinstance(a, PiMultiple) else a, b.coef if isinstance(b, PiMultiple) else b
    _exact(x, y)
    if isinstance(a, PiMultiple) and isinstance(b, PiMultiple):
        return _finite(to_arb(a) * to_arb(b))
    return x * y if isinstance(a, fmpq) and isinstance(b, fmpq) else PiMultiple(x * y)


def div(a: Value, b: Value) -> Value:
    """``a / b``; DomainError for an exact 0 divisor, Undecidable for a ball containing 0."""
    z = is_zero(b)
    if z or z is None:
        raise DomainError("division by zero") if z else Undecidable("division by a ball containing 0")
    if isinstance(b, fmpq):
        return mul(a, 1 / b)
    if isinstance(a, PiMultiple) and isinstance(b, PiMultiple):
        _exact(a.coef, b.coef)
        return a.coef / b.coef
    return fmpq(0) if _is(a, 0) else _finite(to_arb(a) / to_arb(b))


def power(b: Value, e: Value) -> Value:
    """``b ^ e``: exact for rational ``b`` and integer ``e``; a non-integer power needs ``b ≥ 0``."""
    if isinstance(e, fmpq) and e.q == 1:
        k = int(e.p)
        if k in (0, 1):
            return fmpq(1) if k == 0 else b
        if _is(b, 0) and k < 0:
            raise DomainError("0 raised to a negative power")
        if isinstance(b, fmpq) and b.height_bits() * abs(k) > MAX_BITS:
            raise Undecidable("an exact power too large to compute")
        if isinstance(b, fmpq):
            charge(STEP + b.height_bits() * abs(k) // 16)
            return b**k
        x = to_arb(b)
        if k < 0 and x.contains(_ZERO):
            raise Undecidable("a negative power of a ball containing 0")
        hull = (x.lower() ** abs(k)).union(x.upper() ** abs(k))  # x^k is monotone, or |x|^k for even k
        hull = hull.union(_ZERO) if k % 2 == 0 and x.contains(_ZERO) else hull
        return _finite(hull if k > 0 else 1 / hull)
    if _is(e, fmpq(1, 2)):
        return apply("sqrt", b)
    s, se = sign(b), sign(e)
    if s is None or (s == 0 and se is None) or (s < 0 and isinstance(e, arb)):
        raise Undecidable("a real power whose base or exponent has an undecided sign")
    if s < 0 or (s == 0 and se is not None and se <= 0):
        raise DomainError("a real power of a negative number, or 0 to a non-positive power")
    return fmpq(0) if s == 0 else _finite((to_arb(e) * to_arb(b).log()).exp())


def _cos_pi(q: fmpq) -> Value:
    k = q * 6
    if k.q == 1 and int(k.p) % 12 in _COS_SIXTHS:
        return fmpq(*_COS_SIXTHS[int(k.p) % 12])
    return _finite(arb.cos_pi_fmpq(q))


def _tan_pi(q: fmpq) -> Value:
    k = q * 4
    if k.q == 1 and int(k.p) % 4 == 2:
        raise DomainError("tan at a pole")
    if k.q == 1:
        return fmpq((0, 1, 0, -1)[int(k.p) % 4])
    return _finite(arb.sin_pi_fmpq(q) / arb.cos_pi_fmpq(q))


def apply(func: str, v: Value) -> Value:
    """``func(v)`` for ``func`` in sin cos tan exp log sqrt abs sign.

    Exact results: sin, cos, tan of ``qπ`` wherever the value is rational; ``sqrt`` of a rational square;
    ``exp(0) = 1``; ``log(1) = 0``; ``abs`` and ``sign`` of exact values.
    """
    if func in ("sin", "cos", "tan"):
        q = v.coef if isinstance(v, PiMultiple) else fmpq(0) if _is(v, 0) else None
        if q is None:
            return _finite(getattr(to_arb(v), func)())
        return _cos_pi(fmpq(1, 2) - q) if func == "sin" else _cos_pi(q) if func == "cos" else _tan_pi(q)
    if func == "exp":
        return fmpq(1) if _is(v, 0) else _finite(to_arb(v).exp())
    s = sign(v)
    if func == "abs":
        return neg(v) if s == -1 else v if s is not None else abs(to_arb(v))
    if s is None:
        raise Undecidable(f"{func} of a ball containing 0")
    if func == "sign":
        return fmpq(s)
    if func not in ("log", "sqrt"):
        raise FormatError(f"unknown function '{func}'")
    if s < 0 or (s == 0 and func == "log"):
        raise DomainError(f"{func} of {'a negative number' if s < 0 else '0'}")
    if func == "log":
        return fmpq(0) if _is(v, 1) else _finite(to_arb(v).log())
    if isinstance(v, fmpq) and math.isqrt(int(v.p)) ** 2 == v.p and math.isqrt(int(v.q)) ** 2 == v.q:
        return fmpq(math.isqrt(int(v.p)), math.isqrt(int(v.q)))
    return fmpq(0) if s == 0 else _finite(to_arb(v).sqrt())


def _dyadic(x: arb) -> fmpq:
    m, e = (int(t) for t in x.man_exp())
    if abs(e) > MAX_BITS:
        raise Undecidable("an enclosure too large to bound exactly")
    return fmpq(m * 2**e) if e >= 0 else fmpq(m, 2**-e)


def bounds(v: Value) -> tuple[fmpq, fmpq]:
    """Exact rationals ``(lo, hi)`` with ``lo ≤ v ≤ hi`` (from the ball at :data:`PREC`)."""
    if isinstance(v, fmpq):
        return v, v
    with working_precision():
        x = _finite(to_arb(v))
        return _dyadic(x.lower()), _dyadic(x.upper())


def contained_in(v: Value, lo: fmpq, hi: fmpq) -> bool | None:
    """True if ``v`` is provably in ``[lo, hi]``, False if provably outside, None if undecided."""
    a, b = bounds(v)
    return True if lo <= a and b <= hi else False if b < lo or a > hi else None
