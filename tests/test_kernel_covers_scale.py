"""Large covers (issue 17.6): the fast paths of the leaf checks compute what the general code computes and
charge what it charges, refined covers keep their verdicts, and tampering deep in a large cover is still
caught. Timings live in bench/large_covers.py, not here."""

from __future__ import annotations

import copy
import itertools
import json
import random
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from typing import Any

import pytest
from flint import arb, ctx, fmpq
from helpers import PROOFS

from certify.kernel import covers, verify, verify_document
from certify.kernel import numbers as nb
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import _eval, evaluate, jacobian_at
from certify.kernel.expr import Expr, parse_expression
from certify.kernel.numbers import PiMultiple, Value


def _values() -> list[Value]:
    q = [fmpq(0), fmpq(1), fmpq(-1), fmpq(2), fmpq(1, 2), fmpq(-3, 7), fmpq(10**30 + 1, 3)]
    b = [arb(0), arb(1), arb(fmpq(1, 3)), arb(fmpq(-1, 2)).union(arb(fmpq(1, 2))),
         arb(fmpq(1, 4)).union(arb(2)), arb(-5).union(arb(fmpq(-1, 8)))]
    return [*q, *b, PiMultiple(fmpq(1)), PiMultiple(fmpq(-1, 2)), PiMultiple(fmpq(1, 6))]


def _same(x: Value, y: Value) -> bool:
    """Equal as values: the same type, and for balls the same midpoint and radius, bit for bit."""
    if isinstance(x, arb) and isinstance(y, arb):
        return bool(x.mid().man_exp() == y.mid().man_exp() and x.rad().man_exp() == y.rad().man_exp())
    return type(x) is type(y) and x == y


def _outcome(f: Callable[[], Any], units: int = 10**9) -> tuple[Any, int]:
    """f's value (or its exception's type and text) and the work it charged, at PREC, within ``units``."""
    with nb.working_precision(), nb.budget(units):
        try:
            out: Any = f()
        except (DomainError, FormatError, Undecidable) as e:
            out = (type(e).__name__, str(e))
        return out, units - (nb._Budget.left or 0)


# ---- the general code the fast paths short-cut (numbers.add and numbers.mul as they were) ----------------
def _reference_add(a: Value, b: Value) -> Value:
    if isinstance(a, fmpq) and isinstance(b, fmpq):
        nb._exact(a, b)
        return a + b
    if isinstance(a, PiMultiple) and isinstance(b, PiMultiple):
        nb._exact(a.coef, b.coef)
        return PiMultiple(a.coef + b.coef) if a.coef + b.coef != 0 else fmpq(0)
    if nb._is(a, 0) or nb._is(b, 0):
        return b if nb._is(a, 0) else a
    return nb._finite(nb.to_arb(a) + nb.to_arb(b))


def _reference_mul(a: Value, b: Value) -> Value:
    if nb._is(a, 0) or nb._is(b, 0):
        return fmpq(0)
    if nb._is(a, 1) or nb._is(b, 1):
        return b if nb._is(a, 1) else a
    x, y = (v.coef if isinstance(v, PiMultiple) else v for v in (a, b))
    if isinstance(x, fmpq) and isinstance(y, fmpq):
        nb._exact(x, y)
    if isinstance(a, fmpq) and isinstance(b, fmpq):
        return a * b
    if isinstance(a, PiMultiple) and isinstance(b, fmpq):
        return PiMultiple(a.coef * b)
    if isinstance(a, fmpq) and isinstance(b, PiMultiple):
        return PiMultiple(a * b.coef)
    return nb._finite(nb.to_arb(a) * nb.to_arb(b))


@pytest.mark.parametrize(("fast", "reference"), [(nb.add, _reference_add), (nb.mul, _reference_mul)])
def test_fast_paths_compute_and_charge_what_the_general_code_does(
        fast: Callable[[Value, Value], Value], reference: Callable[[Value, Value], Value]) -> None:
    for a, b in itertools.product(_values(), repeat=2):
        (x, spent), (y, expected) = _outcome(partial(fast, a, b)), _outcome(partial(reference, a, b))
        assert _same(x, y) and spent == expected, (a, b, x, y)
    with nb.working_precision():
        assert nb.sign(arb(fmpq(1, 3))) == 1 and nb.sign(-arb(fmpq(1, 3))) == -1
        assert nb.sign(arb(0)) == 0 and nb.sign(arb(-1).union(arb(1))) is None
        assert nb.mul(arb(2), fmpq(1)) is not None and isinstance(nb.mul(arb(2), fmpq(0)), fmpq)


def test_working_precision_restores_the_callers_precision() -> None:
    old = ctx.prec
    try:
        ctx.prec = 53
        with nb.working_precision():
            assert ctx.prec == nb.PREC
            ctx.prec = 200
            with nb.working_precision():
                assert ctx.prec == nb.PREC
            assert ctx.prec == 200
        assert ctx.prec == 53
        with pytest.raises(ZeroDivisionError), nb.working_precision():
            _ = 1 // 0
        assert ctx.prec == 53
    finally:
        ctx.prec = old


# ---- evaluate: the values alone, as the dual-number interpreter computes them -----------------------------
_NAMES, _FUNCS = ["x", "y", "z", "p", "pi", "w"], ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "sign"]


def _random_expression(rng: random.Random, depth: int) -> str:
    if depth == 0 or rng.random() < 0.25:
        return rng.choice(_NAMES) if rng.random() < 0.6 else str(rng.choice([0, 1, 2, 3, 12]))
    sub = [_random_expression(rng, depth - 1) for _ in range(3)]
    return rng.choice([
        f"({sub[0]} {rng.choice('+-')} {sub[1]} {rng.choice('+-')} {sub[2]})",
        f"({sub[0]} {rng.choice('*/')} {sub[1]} {rng.choice('*/')} {sub[2]})",
        f"-{sub[0]}", f"({sub[0]})^{rng.choice(['2', '3', '-1', '(1/2)', '(1/3)', '0', 'x'])}",
        f"{rng.choice(_FUNCS)}({sub[0]})"])


def _random_value(rng: random.Random) -> Value:
    a, b = sorted(fmpq(rng.randint(-20, 20), 8) for _ in range(2))
    values: list[Value] = [fmpq(rng.randint(-5, 5), rng.randint(1, 4)), fmpq(rng.randint(0, 1)),
                           arb(a).union(arb(b)), arb(a)]
    return rng.choice(values)


def _dual_value(e: Expr, env: dict[str, Value]) -> Value:
    return _eval(e, env, {}).value


def test_evaluate_is_the_dual_interpreter_without_derivatives() -> None:
    # same value bit for bit, same error and message, same work charged, also when the budget runs out
    # in the middle (the quotient's derivative term that the dual interpreter charges is charged too)
    rng, seen = random.Random(17), set()
    for _ in range(1500):
        e = parse_expression(_random_expression(rng, rng.randint(1, 5)))
        env = {n: _random_value(rng) for n in _NAMES if n != "pi" and (n != "w" or rng.random() < 0.5)}
        env.update({"pi": _random_value(rng)} if rng.random() < 0.2 else {})
        units = rng.choice([10**9, rng.randint(100, 6000)])
        (x, spent), (y, expected) = _outcome(partial(evaluate, e, env), units), \
            _outcome(partial(_dual_value, e, env), units)
        assert (_same(x, y) if not isinstance(x, tuple) else x == y) and spent == expected, (e, env, x, y)
        seen.add(x[0] if isinstance(x, tuple) else "value")
    assert seen == {"value", "DomainError", "FormatError", "Undecidable"}


def test_jacobian_seeds_only_its_variables() -> None:
    env: dict[str, Value] = {"x": fmpq(1, 3), "y": fmpq(2), "k": fmpq(5)}
    jac = jacobian_at(["k*x^2 + y*x", "sin(pi*y)"], env, ["x", "y"])
    assert jac[0] == [fmpq(16, 3), fmpq(1, 3)] and jac[1][0] == 0 and jac[1][1] == PiMultiple(fmpq(1))
    assert jacobian_at(["k*y"], env, ["x", "y"]) == [[fmpq(0), fmpq(5)]]
    with pytest.raises(FormatError, match="unknown name 'q'"):
        jacobian_at(["q*x"], env, ["x"])


# ---- the caches of a leaf's box: same text and balls as computed afresh ---------------------------------
def test_show_box_and_balls_of_a_box_are_those_computed_afresh() -> None:
    box: covers.Box = [(fmpq(-1), fmpq(1, 2)), (fmpq(0), fmpq(3))]
    text = covers.show_box(box)
    assert text == "[-1, 1/2] × [0, 3]" and covers.show_box(box) == text
    moved = [box[0], (fmpq(0), fmpq(5))]  # one pair shared, one new
    assert covers.show_box(moved) == "[-1, 1/2] × [0, 5]" and covers.show_box(box[:1]) == "[-1, 1/2]"
    assert covers.show_box([(arb(fmpq(1, 2)), fmpq(1))]) != covers.show_box([(fmpq(1, 2), fmpq(1))])
    with nb.working_precision():
        first = covers.balls(box)
        assert [b.mid() for b in first] == [arb(fmpq(-1, 4)), arb(fmpq(3, 2))]
        assert all(x is y for x, y in zip(covers.balls(box), first, strict=True))
        assert covers.balls(box[1:])[0] is first[1]
    old = ctx.prec
    try:
        ctx.prec = 20  # a ball is made at the precision in force
        third = covers.balls([(fmpq(1, 3), fmpq(1, 3))])[0]
        assert third.rad() > arb(2) ** -30
    finally:
        ctx.prec = old
    with nb.working_precision():
        assert covers.balls([(fmpq(1, 3), fmpq(1, 3))])[0].rad() < arb(2) ** -100
        mutable: Any = [[fmpq(0), fmpq(1)]]  # not a tuple: never cached
        assert covers.balls(mutable)[0].contains(1)
        mutable[0][1] = fmpq(4)
        assert covers.balls(mutable)[0].contains(4)


# ---- refined committed covers ---------------------------------------------------------------------------
def _refined(name: str, index: int, times: int, dim: int) -> dict[str, Any]:
    """A committed certificate alone, every leaf L of its cover split ``times`` times ([d, L, L], d the
    coordinates in turn): still true."""
    doc: dict[str, Any] = json.loads((PROOFS / name).read_text())
    doc["certificates"] = [doc["certificates"][index]]

    def split(node: Any, depth: int) -> Any:
        if not isinstance(node, str):
            return [node[0], split(node[1], depth + 1), split(node[2], depth + 1)]
        out: Any = node
        for i in range(times):
            out = [(depth + times - 1 - i) % dim, out, copy.deepcopy(out)]
        return out

    inst = doc["certificates"][0]["instantiation"]
    inst["cover"] = split(inst["cover"], 0)
    return doc


def _bounds(doc: dict[str, Any]) -> Any:
    return next(o for o in verify_document(doc).certificates[0].obligations if o.name == "bounds")


def test_a_refined_cover_keeps_its_verdict_and_its_work_is_deterministic(
        monkeypatch: pytest.MonkeyPatch) -> None:
    doc, spent = _refined("smc_dynamic.cert.json", 0, 1, 5), []  # 2048 leaves

    @contextmanager
    def counted(units: int = nb.MAX_WORK) -> Iterator[None]:
        with nb.budget(units):
            try:
                yield
            finally:
                spent.append(units - (nb._Budget.left or 0))

    monkeypatch.setattr(verify, "budget", counted)
    assert verify_document(doc).verdict == "verified" and "2048 leaf boxes" in _bounds(doc).detail
    assert len(spent) == 2 and spent[0] == spent[1] > 2048 * nb.STEP  # the same work on every run
    monkeypatch.setattr(verify, "budget", lambda: nb.budget(spent[0] // 2))  # half of it: inconclusive,
    verdict, again = _bounds(doc), _bounds(doc)  # deterministically, at the same step
    assert verdict.verdict == "inconclusive" and "budget" in verdict.detail and verdict.detail == again.detail


def _deep_leaf(tree: Any) -> tuple[Any, int, str]:
    """A leaf far down the tree, left and right in turn: its parent node, its side and its JSON path."""
    node, path = tree, "cover"
    for side in itertools.cycle((2, 1, 1, 2)):
        if isinstance(node[side], str):
            return node, side, f"{path}[{side}]"
        node, path = node[side], f"{path}[{side}]"
    raise AssertionError


def test_tampering_deep_in_a_large_cover_is_caught() -> None:
    doc = _refined("smc_dynamic.cert.json", 0, 1, 5)
    low = copy.deepcopy(doc)  # δ below max |Δ| on Λ: some leaf fails
    low["certificates"][0]["instantiation"]["constants"]["delta"] = "1/10"
    bad = _bounds(low)
    assert bad.verdict == "rejected" and bad.detail.startswith("bounds: |Δ| ≤ delta on [") and "fails" in \
        bad.detail
    for wrong in ("nothing", 7):
        tampered = copy.deepcopy(doc)
        parent, side, path = _deep_leaf(tampered["certificates"][0]["instantiation"]["cover"])
        assert path.count("[") > 10
        if wrong == 7:
            parent[0], path, words = 7, path[:path.rindex("[")], "0 ≤ d < 5"
        else:
            parent[side], words = wrong, "unknown leaf label 'nothing'"
        o = _bounds(tampered)
        assert o.verdict == "rejected" and f"{path}:" in o.detail and words in o.detail, o.detail
