"""The point a certificate names, and the obligation that it is an equilibrium: f(x*, u*) = 0 exactly, or
for a discrete-time system x⁺ = f(x, u) a fixed point, f(x*, u*) = x* exactly.

Shared by every kind whose statement says "equilibrium": the word is a claim, so the kernel checks it on the
system as written (a rate undefined at the point is rejected, not read as 0).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial

from flint import arb, fmpq

from certify.kernel import numbers as nb
from certify.kernel.algebra import Algebra, Quo
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.expr import Expr, Name, Sum, degree, names
from certify.kernel.numbers import Value, show
from certify.kernel.obligations import reject, vanish
from certify.kernel.schema import System


def point(system: System, equilibrium: str | None) -> dict[str, Value]:
    """Parameters, then states and inputs bound to the equilibrium (the origin when ``None``)."""
    env = evaluate_parameters(system.parameters)
    if equilibrium is not None and equilibrium not in system.equilibria:
        raise FormatError(f"the system has no equilibrium '{equilibrium}'")
    xs, us = system.equilibria[equilibrium] if equilibrium is not None else ((), ())
    values = [evaluate(e, env) for e in xs + us] or [fmpq(0)] * (len(system.states) + len(system.inputs))
    env.update(zip(system.states + system.inputs, values, strict=True))
    return env


def exactly(alg: Algebra, at: Sequence[Value], v: Value, q: Callable[[], Quo]) -> Value:
    """A ball ``v`` replaced by the exact value at the point ``at`` (one value per variable of ``alg``) of
    the quotient ``q()`` when, with the variables set and reduced to normal form, no atom is left (e.g.
    −sin q + sin q at q = 1/2)."""
    if not isinstance(v, arb):
        return v
    try:
        num, den = q()
        images = list(alg.gens[:2 * alg.k]) + [alg.const(x) for x in at] + [alg.gens[-1]]
        bits = max(alg.bits(x) for x in images[2 * alg.k:-1])  # compose raises x* to powers ≤ the degree
        nb.charge(sum(len(p) * (alg.words + p.total_degree() * bits // 64) for p in (num, den)))
        num, den = (alg.nf(p.compose(*images)) for p in (num, den))
    except Undecidable:
        return v
    if num.is_zero() or (num.is_constant() and den.is_constant() and not den.is_zero()):
        return fmpq(0) if num.is_zero() else num.leading_coefficient() / den.leading_coefficient()
    return v


def at_rest(system: System, equilibrium: str | None, rates: Sequence[Expr],
            labels: Sequence[str] | None = None, affine: Sequence[str] = ()) -> tuple[str, str]:
    """The one check of f(x*) = 0: raise unless every rate (as written, with its feedback laws substituted if
    it has any; ``labels`` names them, f_x by default) is (syntactically) affine in the names ``affine``
    (for a claim about the system itself) and exactly 0 at the equilibrium, the inputs without a law at their
    declared values (a ball made exact by :func:`exactly` where atoms cancel); the method and the words. On a
    discrete-time system the first n rates are next states, and f − x is what must be 0 (a fixed point)."""
    labels = labels or [f"f_{x}" for x in system.states]
    n, fixed = len(system.states), " − x*" if system.discrete else ""
    if system.discrete:
        rates = [*(Sum((("+", f), ("-", Name(x)))) for f, x in zip(rates[:n], system.states, strict=True)),
                 *rates[n:]]
        labels = [*(f"{label} − {x}" for label, x in zip(labels[:n], system.states, strict=True)),
                  *labels[n:]]
    for label, f in zip(labels, rates, strict=True):
        if affine and degree(f, frozenset(affine)) > 1:
            raise reject(f"{label} is not (syntactically) affine in {', '.join(affine)}, as a claim about "
                         "the system itself (equilibrium null, a theorem for linear systems) needs: name the "
                         "equilibrium for its linearization")
    env = point(system, equilibrium)
    where = "the origin" if equilibrium is None else f"equilibrium '{equilibrium}'"
    values = [evaluate(f, env) for f in rates]
    if any(isinstance(v, arb) for v in values):
        used = set().union(*(names(f) for f in rates))  # an input at an irrational u* the rates do not use
        variables = [*system.states, *(u for u in system.inputs if u in env and u in used)]
        try:
            alg = Algebra(variables, {p: env[p] for p, _ in system.parameters}, rates)
            values = [exactly(alg, [env[x] for x in variables], v, partial(alg.convert, f))
                      for v, f in zip(values, rates, strict=True)]
        except Undecidable:
            pass
    method = vanish(labels, values, where)
    at = ", ".join(f"{x} = {show(env[x])}" for x in system.states + system.inputs if x in env)
    return method, f"f(x*, u*){fixed} = 0 at {where} ({at})"
