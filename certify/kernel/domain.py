"""Where the system as written is defined: every expression of it enclosed on every box a kind reasons about.

The exact algebra reduces quotients, so ``e2/e2`` is 1 there and an identity can hold although the written
right-hand side is undefined on the surface e2 = 0; an exogenous rate ``1/(2e1 − 1)`` is never met by an
identity at all. A kind whose claim is about a set therefore encloses each written expression (the rates
with the feedback laws substituted, Δ, the sliding variable, the outputs) on every box of its cover, and
is inconclusive (:func:`defined_on`) unless each one is proved defined at every point of the box.

The enclosure is the natural interval extension with the total functions read on the whole box: ``sign`` of
a ball around 0 is [−1, 1] (Filippov's convexification, as the theorems read it) and ``abs`` is
non-negative, so that ``sqrt(abs(s))`` and ``abs(z)^(1/2)`` are defined where s or z is 0. A quotient
needs a divisor whose enclosure excludes 0; ``log``, ``sqrt`` and a non-integer power need an argument
whose enclosure is ≥ 0 (> 0 for ``log`` and a negative power); ``tan`` a finite enclosure.
"""

from __future__ import annotations

from collections.abc import Mapping

from flint import arb, fmpq

from certify.kernel import numbers as nb
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum
from certify.kernel.numbers import PiMultiple, Value
from certify.kernel.obligations import undecided

Enclosure = tuple[Value, bool]  # the value on the box, and whether it is known to be ≥ 0 there


def _hull(lo: Value, hi: Value) -> Value:
    return lo if lo == hi else nb.to_arb(lo).union(nb.to_arb(hi))


def nonnegative_power(v: Value, e: fmpq) -> Value:
    """v^e for a quantity v ≥ 0 (e > 0) from its bounds, the lower one clipped at 0: x ↦ x^e increases on
    [0, ∞)."""
    lo, hi = nb.bounds(v)
    return _hull(nb.power(max(lo, fmpq(0)), e), nb.power(max(hi, fmpq(0)), e))


def _enclose(node: Expr, env: Mapping[str, Value]) -> Enclosure:
    nb.charge(nb.STEP)
    if isinstance(node, Num):
        return fmpq(node.value), node.value >= 0
    if isinstance(node, Name):
        if node.id == "pi" and node.id not in env:
            return PiMultiple(fmpq(1)), True
        if node.id not in env:
            raise FormatError(f"unknown name '{node.id}'")
        return env[node.id], nb.sign(env[node.id]) in (0, 1)
    if isinstance(node, Neg):
        v, _ = _enclose(node.operand, env)
        return nb.neg(v), nb.sign(v) in (0, -1)
    if isinstance(node, Sum):
        acc: Value = fmpq(0)
        for op, t in node.terms:
            v, _ = _enclose(t, env)
            acc = nb.add(acc, v if op == "+" else nb.neg(v))
        return acc, nb.sign(acc) in (0, 1)
    if isinstance(node, Prod):
        acc, positive = _enclose(node.factors[0][1], env)
        for op, f in node.factors[1:]:
            v, p = _enclose(f, env)
            acc, positive = (nb.mul(acc, v) if op == "*" else nb.div(acc, v)), positive and p
        return acc, positive
    if isinstance(node, Pow):
        b, known = _enclose(node.base, env)
        e, _ = _enclose(node.exponent, env)
        if isinstance(e, fmpq) and e.q != 1 and e > 0 and known:
            return nonnegative_power(b, e), True
        v = nb.power(b, e)
        return v, nb.sign(v) in (0, 1) or (isinstance(e, fmpq) and e.q == 1 and int(e.p) % 2 == 0)
    assert isinstance(node, Call)
    a, known = _enclose(node.arg, env)
    s = nb.sign(a)
    if node.func == "sign" and s is None:
        return arb(0, 1), False  # [−1, 1]
    if node.func == "abs" and s is None:
        lo, hi = nb.bounds(a)
        return _hull(fmpq(0), max(-lo, hi)), True
    if node.func == "sqrt" and s is None and known:
        return nonnegative_power(a, fmpq(1, 2)), True
    v = nb.apply(node.func, a)
    return v, node.func in ("abs", "sqrt", "exp") or nb.sign(v) in (0, 1)


def enclosure(expr: Expr, env: Mapping[str, Value]) -> Value:
    """A ball (or exact value) holding ``expr`` at every point of the box ``env`` binds.

    Raises
    ------
    Undecidable
        The expression may be undefined somewhere on the box.
    DomainError
        It is undefined on the whole box.
    """
    with nb.working_precision():
        return _enclose(expr, env)[0]


def defined_on(exprs: Mapping[str, Expr], env: Mapping[str, Value], where: str) -> None:
    """Raise an inconclusive outcome unless every expression (keyed by its words, e.g. ``"the rate of
    e1"``) is proved defined at every point of the box ``env``, described by ``where``."""
    for label, e in exprs.items():
        try:
            enclosure(e, env)
        except (Undecidable, DomainError) as err:
            raise undecided(f"{label} (as written) is not proved defined on {where}: {err}") from err
