"""Evaluating kernel expressions, with forward-mode derivatives (dual numbers, no expression swell)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from flint import arb, fmpq

from certify.kernel import numbers as nb
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum, parse_expression
from certify.kernel.numbers import PiMultiple, Value, add, apply, mul, neg

Grad = tuple[Value, ...]


@dataclass(frozen=True)
class Dual:
    """A value and its partial derivatives; ``grad == ()`` means every derivative is 0."""

    value: Value
    grad: Grad = ()


def _lin(*terms: tuple[Value, Grad]) -> Grad:
    """Σ cᵢ·gᵢ over the non-empty gradients gᵢ."""
    out: list[Value] | None = None
    for c, g in terms:
        if g:
            nb.charge(nb.STEP * len(g))
            scaled = [mul(c, x) for x in g]
            out = scaled if out is None else [add(x, y) for x, y in zip(out, scaled, strict=True)]
    return () if out is None else tuple(out)


def _derivative(func: str, x: Value, fx: Value) -> Value:
    """f'(x) for a kernel function f, given fx = f(x)."""
    if func in ("sin", "cos"):
        return apply("cos", x) if func == "sin" else neg(apply("sin", x))
    if func in ("tan", "exp"):
        return add(fmpq(1), mul(fx, fx)) if func == "tan" else fx
    s = nb.sign(x)
    if func == "sqrt" and s == 0:
        raise DomainError("sqrt is not differentiable at 0")
    if func in ("log", "sqrt"):
        return nb.div(fmpq(1), x if func == "log" else mul(fmpq(2), fx))
    if s is None:
        raise Undecidable(f"{func} at a ball containing 0")
    if s == 0:
        raise DomainError(f"{func} is not differentiable at 0")
    return fmpq(s) if func == "abs" else fmpq(0)


def _name(name: str, env: Mapping[str, Value]) -> Value:
    v = env.get(name)
    if v is None and name != "pi":
        raise FormatError(f"unknown name '{name}'")
    return PiMultiple(fmpq(1)) if v is None else v


def _value(node: Expr, env: Mapping[str, Value]) -> Value:
    """``_eval(node, env, {}).value`` without dual numbers: the same operations in the same order, so the
    same value, error and work (the exact product ``_eval`` makes for a quotient's derivative is made too)."""
    nb.charge(nb.STEP)
    if isinstance(node, Name):
        return _name(node.id, env)
    if isinstance(node, Prod):
        acc = _value(node.factors[0][1], env)
        for op, f in node.factors[1:]:
            v = _value(f, env)
            if op == "*":
                acc = mul(acc, v)
            else:
                inv = nb.div(fmpq(1), v)
                acc = mul(acc, inv)
                if not isinstance(acc, arb) and not isinstance(inv, arb):  # a product of balls is free
                    mul(acc, inv)
        return acc
    if isinstance(node, Sum):
        value: Value = fmpq(0)
        for op, term in node.terms:
            v = _value(term, env)
            value = add(value, v if op == "+" else neg(v))
        return value
    if isinstance(node, Num):
        return fmpq(node.value)
    if isinstance(node, Neg):
        return neg(_value(node.operand, env))
    if isinstance(node, Pow):
        return nb.power(_value(node.base, env), _value(node.exponent, env))
    return apply(node.func, _value(node.arg, env))


def _eval(node: Expr, env: Mapping[str, Value], seeds: Mapping[str, Dual]) -> Dual:
    """The value of ``node`` and its derivatives along the variables that ``seeds`` binds."""
    nb.charge(nb.STEP)
    if isinstance(node, Num):
        return Dual(fmpq(node.value))
    if isinstance(node, Name):
        return seeds.get(node.id) or Dual(_name(node.id, env))
    if isinstance(node, Neg):
        d = _eval(node.operand, env, seeds)
        return Dual(neg(d.value), _lin((fmpq(-1), d.grad)))
    if isinstance(node, Sum):
        value: Value = fmpq(0)
        terms = []
        for op, t in node.terms:
            d = _eval(t, env, seeds)
            value = add(value, d.value if op == "+" else neg(d.value))
            terms.append((fmpq(1 if op == "+" else -1), d.grad))
        return Dual(value, _lin(*terms))
    if isinstance(node, Prod):
        acc = _eval(node.factors[0][1], env, seeds)
        for op, f in node.factors[1:]:
            d = _eval(f, env, seeds)
            if op == "*":
                acc = Dual(mul(acc.value, d.value), _lin((d.value, acc.grad), (acc.value, d.grad)))
            else:  # (a/b)' = a'/b − (a/b)·b'/b
                inv = nb.div(fmpq(1), d.value)
                q = mul(acc.value, inv)
                acc = Dual(q, _lin((inv, acc.grad), (neg(mul(q, inv)), d.grad)))
        return acc
    if isinstance(node, Pow):  # (b^e)' = e·b^(e−1)·b' + b^e·log(b)·e'
        b, e = _eval(node.base, env, seeds), _eval(node.exponent, env, seeds)
        value = nb.power(b.value, e.value)
        if b.grad and nb.sign(b.value) == 0 and not (isinstance(e.value, fmpq) and e.value.q == 1):
            raise DomainError("a non-integer power is not differentiable where its base is 0 (it is not "
                              "defined on one side)")
        db = mul(e.value, nb.power(b.value, add(e.value, fmpq(-1)))) if b.grad else fmpq(0)
        de = mul(value, apply("log", b.value)) if e.grad else fmpq(0)
        return Dual(value, _lin((db, b.grad), (de, e.grad)))
    assert isinstance(node, Call)
    a = _eval(node.arg, env, seeds)
    value = apply(node.func, a.value)
    return Dual(value, _lin((_derivative(node.func, a.value, value), a.grad)) if a.grad else ())


def _node(expr: Expr | str) -> Expr:
    return parse_expression(expr) if isinstance(expr, str) else expr


def evaluate(expr: Expr | str, env: Mapping[str, Value]) -> Value:
    """The value of ``expr`` with every name bound in ``env``, at :data:`~certify.kernel.numbers.PREC`.

    Raises
    ------
    FormatError
        A syntax error or an unbound name.
    DomainError
        The value is provably undefined (division by 0, log of 0, …).
    Undecidable
        A ball cannot settle a question the evaluation needs (e.g. division by a ball around 0).
    """
    with nb.working_precision():
        return _value(_node(expr), env)


def evaluate_parameters(parameters: Sequence[tuple[str, Expr | str]]) -> dict[str, Value]:
    """The values of ``(name, expression)`` parameters, in order (each may use the earlier ones)."""
    env: dict[str, Value] = {}
    for name, expr in parameters:
        env[name] = evaluate(expr, env)
    return env


def jacobian_at(exprs: Sequence[Expr | str], env: Mapping[str, Value],
                variables: Sequence[str]) -> list[list[Value]]:
    """∂exprᵢ/∂variablesⱼ at the point ``env`` (binding every name, ``variables`` included), in forward
    mode: one evaluation per expression carries all the partial derivatives along."""
    units = [fmpq(0), fmpq(1)]
    seeds = {name: Dual(env[name], tuple(units[i == j] for i in range(len(variables))))
             for j, name in enumerate(variables)}
    with nb.working_precision():
        grads = [_eval(_node(e), env, seeds).grad for e in exprs]
    return [list(g) if g else [fmpq(0)] * len(variables) for g in grads]
