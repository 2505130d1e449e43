"""Observability certificates: the Kalman rank test on the dual pair (Aᵀ, Cᵀ), with the unobservable modes.

Facts known without certify: ranks and modes by hand (in the comments), and the rank of the stacked
observability matrix [C; CA; …; CA^(n−1)] computed by sympy, a second method beside the kernel's dual test.
"""

from __future__ import annotations

import copy
import json
import random
from typing import Any

import pytest
import sympy

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import validate
from certify.kernel import verify_document
from certify.pipeline import check

OSCILLATORS = """system oscillators
state x1, v1, x2, v2
input u
der x1 = v1
der v1 = -x1 + u
der x2 = v2
der v2 = -x2 + u
output y = x1
equilibrium origin: x1 = 0, v1 = 0, x2 = 0, v2 = 0, u = 0
certificate observability
certificate observability at origin with outputs = [x1, x2 + v2]
"""


@pytest.fixture(scope="module")
def oscillators() -> Any:
    return check(parse(OSCILLATORS, "oscillators.sys"), samples=0)


def test_one_oscillator_measured_leaves_the_other_unobservable(oscillators: Any) -> None:
    # y = x1 sees only (x1, v1): O = [C; CA; CA²; CA³] has rows e1, e2, −e1, −e2, rank 2; the unseen
    # oscillator x2'' = −x2 has the modes ±i, and n − rank = 2 of them: the list is complete
    first, _ = oscillators.certificates
    assert first.verdict == "verified"
    assert first.claims["rank"] == 2 and first.claims["observable"] is False
    assert sorted(first.claims["unobservable_modes"]) == ["-i", "i"] and first.claims["modes_complete"]
    assert "with outputs x1 is not observable (rank 2 of 4); its unobservable modes are" in first.statement


def test_measuring_both_makes_it_observable(oscillators: Any) -> None:
    # y = (x1, x2 + v2): C = [[1, 0, 0, 0], [0, 0, 1, 1]], CA adds e2 and (−1, 0, 0, 1)·…: rank 4 by hand
    _, both = oscillators.certificates
    assert both.verdict == "verified" and both.claims["rank"] == 4 and both.claims["observable"] is True
    assert both.claims["unobservable_modes"] == []


def _stacked_rank(a: sympy.Matrix, c: sympy.Matrix) -> int:
    return sympy.Matrix.vstack(*(c * a**k for k in range(a.rows))).rank()


def test_rank_agrees_with_the_stacked_observability_matrix() -> None:
    rng = random.Random(7)
    for trial in range(6):
        n = rng.choice((2, 3))
        a = sympy.Matrix(n, n, lambda i, j: rng.choice((0, 0, 1, -1, 2)))
        c = sympy.Matrix(1, n, lambda i, j: rng.choice((0, 1)))
        if not any(c):
            c[0, 0] = 1
        states = [f"x{i}" for i in range(n)]
        der = "\n".join(f"der {x} = " + " + ".join(f"({a[i, j]})*{states[j]}" for j in range(n))
                        for i, x in enumerate(states))
        out = " + ".join(f"({c[0, j]})*{states[j]}" for j in range(n))
        text = (f"system r{trial}\nstate {', '.join(states)}\n{der}\noutput y = {out}\n"
                "certificate observability\n")
        [cert] = check(parse(text, "r.sys"), samples=0).certificates
        assert cert.verdict == "verified", cert.obligations
        assert cert.claims["rank"] == _stacked_rank(a, c), (a, c)
        # each named rational mode λ is an eigenvalue with an eigenvector v, Cv = 0 (PBH), checked here
        for lam in cert.claims["unobservable_modes"]:
            if "i" not in lam and "root" not in lam and "sqrt" not in lam:
                pbh = sympy.Matrix.vstack(a - sympy.Rational(lam) * sympy.eye(n), c)
                assert pbh.rank() < n, (a, c, lam)


@pytest.fixture(scope="module")
def document(oscillators: Any) -> dict[str, Any]:
    return json.loads(json.dumps(oscillators.document))  # as the file holds it


def _failing(doc: dict[str, Any]) -> Any:
    c = verify_document(doc).certificates[0]
    return c, next((o for o in c.obligations if o.verdict != "verified"), None)


@pytest.mark.parametrize("change, step, words", [
    (lambda c: c["instantiation"]["C"][0].__setitem__(1, "1"), "linearization", "C[0][1]"),
    (lambda c: c["instantiation"].__setitem__("outputs", ["x2"]), "linearization", "C[0]"),
    (lambda c: c["claims"].update(observable=True), "claims", "claims.observable"),
    (lambda c: c["claims"].update(unobservable_modes=["1", "-1"]), "claims", "claims.unobservable_modes"),
    (lambda c: next(o for o in c["obligations"] if o["name"] == "unobservable_modes")["hint"].update(
        quotient=[["0", "1"], ["1", "0"]]), "unobservable_modes", "ĀW"),
    (lambda c: next(o for o in c["obligations"] if o["name"] == "rank_upper_bound")["hint"].update(
        left_null_vectors=[["1", "0", "0", "0"], ["0", "0", "0", "1"]]), "rank_upper_bound", "left null"),
])
def test_tampering_is_rejected_at_its_step(document: dict[str, Any], change: Any, step: str,
                                           words: str) -> None:
    doc = copy.deepcopy(document)
    change(doc["certificates"][0])
    c, bad = _failing(doc)
    assert c.verdict == "rejected" and bad is not None and bad.name == step, c.obligations
    assert words in bad.detail, bad.detail


def test_nonlinear_output_needs_an_equilibrium() -> None:
    text = "system s\nstate x, v\nder x = v\nder v = -x\noutput y = x^2\ncertificate observability\n"
    with pytest.raises(InputError, match=r"^s\.sys:6:.*nonlinear outputs needs 'at EQUILIBRIUM'"):
        validate(parse(text, "s.sys"))


def test_no_outputs_is_bad_input_on_the_certificate_line() -> None:
    text = "system s\nstate x\nder x = -x\ncertificate observability\n"
    with pytest.raises(InputError, match=r"^s\.sys:4:.*'observability' needs outputs"):
        validate(parse(text, "s.sys"))


def test_kernel_rejects_a_nonlinear_output_claimed_about_the_system_itself(document: dict[str, Any]) -> None:
    doc = copy.deepcopy(document)
    doc["certificates"] = [doc["certificates"][0]]
    doc["certificates"][0]["instantiation"]["outputs"] = ["x1^2"]
    c, bad = _failing(doc)
    assert c.verdict == "rejected" and bad is not None and bad.name == "equilibrium"
    assert "output 0 is not (syntactically) affine" in bad.detail


def test_dual_pairs_of_small_systems() -> None:
    # a chain x1' = x2, x2' = 0 seen through x1 is observable (O = I); through x2 it is not: x1 is never
    # seen, its mode 0 is unobservable
    for out, rank, modes in (("x1", 2, []), ("x2", 1, ["0"])):
        text = (f"system c\nstate x1, x2\nder x1 = x2\nder x2 = 0*x1\noutput y = {out}\n"
                "certificate observability\n")
        [cert] = check(parse(text, "c.sys"), samples=0).certificates
        assert cert.verdict == "verified" and cert.claims["rank"] == rank
        assert cert.claims["unobservable_modes"] == modes
