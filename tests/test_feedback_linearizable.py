"""The feedback_linearizable generator decides yes/no on systems whose answer is known independently: a yes
by an output of relative degree n found by sympy (Lie derivatives along f0 and g, not brackets), a no by
the Kalman rank of a linear system, or by the hand argument that no output can have relative degree n."""

from __future__ import annotations

import json
from typing import Any

import pytest
import sympy

from certify.document import build_document
from certify.dsl import parse
from certify.errors import InputError
from certify.generators import feedback_linearizable
from certify.kernel.verify import verify_document

SYSTEMS = {
    "khalil": "parameter a = 2\nstate x1, x2\ninput u\nder x1 = a*sin(x2)\nder x2 = -x1^2 + u\n",
    "joint": "parameter a = 1\nparameter b = 2\nparameter c = 3\nparameter d = 4\nstate x1, x2, x3, x4\n"
             "input u\nder x1 = x2\nder x2 = -a*sin(x1) - b*(x1 - x3)\nder x3 = x4\n"
             "der x4 = c*(x1 - x3) + d*u\n",
    "noninv": "state x1, x2, x3\ninput u\nder x1 = x2 + x3^2\nder x2 = x3\nder x3 = u\n",
    "rank": "state x1, x2, x3\ninput u\nder x1 = x2\nder x2 = u\nder x3 = -x3\n",
    "linear": "state x1, x2, x3\ninput u\nder x1 = x2\nder x2 = x3\nder x3 = -x1 - 2*x2 - 3*x3 + u\n",
    # ẋ1 = x3 − x2², ẋ2 = x3, ẋ3 = u is linearizable with h = x1 − x2 (L_f h = x3 − x2² − x3 = −x2²,
    # L_f² h = −2x2x3, L_g L_f² h = −2x2): the states alone are not outputs of relative degree 3 there.
    "shifted": "state x1, x2, x3\ninput u\nder x1 = x3 - x2^2\nder x2 = x3\nder x3 = u\n",
}


def _generated(name: str, extra: str = "") -> tuple[Any, dict[str, Any], Any]:
    system = parse(f"system {name}\n{SYSTEMS[name]}{extra}certificate feedback_linearizable"
                   f"{' at e' if extra else ''}\n", f"{name}.sys")
    cert = feedback_linearizable.generate(system, system.certificates[0]).certificate
    doc = build_document(system.canonical(), [cert])
    (verdict,) = verify_document(json.loads(json.dumps(doc))).certificates
    assert verdict.verdict == "verified", [o.detail for o in verdict.obligations]
    return system, cert, verdict


def _fields(system: Any) -> tuple[list[sympy.Symbol], sympy.Matrix, sympy.Matrix]:
    values, u = system.parameter_values(), system.inputs[0]
    f = sympy.Matrix([e.xreplace(values) for e in system.dynamics])
    return list(system.states), f.subs(u, 0), f.diff(u)


def _relative_degree_n(system: Any, h: sympy.Expr, point: dict[str, str]) -> bool:
    """L_g L_f0^k h ≡ 0 for k < n − 1 and L_g L_f0^(n−1) h ≠ 0 at the point, by sympy."""
    x, f0, g = _fields(system)

    def lie(v: sympy.Expr, field: sympy.Matrix) -> sympy.Expr:
        return sum((sympy.diff(v, xi) * fi for xi, fi in zip(x, field, strict=True)), sympy.Integer(0))
    for _ in range(len(x) - 1):
        if sympy.simplify(lie(h, g)) != 0:
            return False
        h = lie(h, f0)
    at = {xi: sympy.Rational(point[xi.name]) for xi in x}
    return bool(sympy.simplify(lie(h, g).subs(at)) != 0)


@pytest.mark.parametrize("name", ["khalil", "joint", "linear", "shifted"])
def test_a_system_with_an_output_of_relative_degree_n_is_a_yes(name):
    system, cert, verdict = _generated(name)
    inst = cert["instantiation"]
    assert cert["claims"] == {"linearizable": "yes"} and verdict.conclusion == "feedback linearizable near x°"
    assert inst["output"] is not None
    h = sympy.sympify(inst["output"], locals={x.name: x for x in system.states})
    assert _relative_degree_n(system, h, inst["point"])


def test_the_non_involutive_system_is_a_no_with_its_witness():
    system, cert, verdict = _generated("noninv")
    assert cert["claims"] == {"linearizable": "no"}
    assert verdict.conclusion == "not feedback linearizable near x°"
    x, f0, g = _fields(system)
    # Independently: an output of relative degree 3 needs L_g h = ∂h/∂x3 ≡ 0, so h = h(x1, x2), and then
    # L_g L_f h = 2x3·∂h/∂x1 + ∂h/∂x2 ≡ 0, forcing ∇h = 0: there is none.
    h = sympy.Function("h")(x[0], x[1])
    lgl = sympy.diff(sum(sympy.diff(h, xi) * fi for xi, fi in zip(x, f0, strict=True)), x[2])
    assert sympy.expand(lgl - (2 * x[2] * sympy.diff(h, x[0]) + sympy.diff(h, x[1]))) == 0
    # The witness by another route: [a, b]φ = L_a L_b φ − L_b L_a φ on the coordinate functions φ = x_i.
    def lie(v: sympy.Expr, field: sympy.Matrix) -> sympy.Expr:
        return sum((sympy.diff(v, xi) * fi for xi, fi in zip(x, field, strict=True)), sympy.Integer(0))
    adg = sympy.Matrix([lie(lie(xi, g), f0) - lie(lie(xi, f0), g) for xi in x])  # [f0, g] x_i
    witness = [lie(lie(xi, adg), g) - lie(lie(xi, g), adg) for xi in x]  # [g, ad_f0 g] x_i
    w = cert["instantiation"]["witness"]
    assert (w["i"], w["j"]) == (0, 1)
    assert [sympy.simplify(sympy.sympify(e) - v) for e, v in zip(w["bracket"], witness, strict=True)] == \
        [0, 0, 0]


@pytest.mark.parametrize(("name", "answer"), [("rank", "no"), ("linear", "yes")])
def test_a_linear_system_is_linearizable_iff_it_is_controllable(name, answer):
    system, cert, _ = _generated(name)
    x, f0, g = _fields(system)
    a, b = f0.jacobian(x), g
    kalman = sympy.Matrix.hstack(*[a ** k * b for k in range(len(x))])
    assert (kalman.rank() == len(x)) == (answer == "yes")
    assert cert["claims"]["linearizable"] == answer
    if answer == "no":
        assert cert["instantiation"]["determinant"] == "0" and cert["instantiation"]["witness"] is None


def test_the_at_equilibrium_is_the_point_and_is_named():
    _, cert, verdict = _generated("khalil", "equilibrium e: x1 = 0, x2 = 0, u = 0\n")
    assert cert["id"] == "feedback_linearizable@e"
    assert cert["instantiation"]["point"] == {"x1": "0", "x2": "0"}
    assert "x° = (x1 = 0, x2 = 0), equilibrium 'e'" in verdict.statement


def test_two_inputs_are_refused_at_the_certificate_line():
    text = "system s\nstate x, y\ninput u, v\nder x = u\nder y = v\ncertificate feedback_linearizable\n"
    system = parse(text, "s.sys")
    with pytest.raises(InputError, match="exactly one input"):
        feedback_linearizable.generate(system, system.certificates[0])
