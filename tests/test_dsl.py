"""Tests of the system-file language: the shipped systems, the expression language, the printer, errors.

Expected values are derived by hand (or independently in the test, e.g. Euler–Lagrange for the arm),
never copied from the parser's own output.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys

import pytest
import sympy
from helpers import ROOT, SYSTEMS

from certify.dsl import MAX_FILE_BYTES, parse, to_kernel
from certify.dsl import load as load_file
from certify.errors import InputError


def R(name: str) -> sympy.Symbol:
    """A real symbol, as the DSL makes for states, inputs and parameters."""
    return sympy.Symbol(name, real=True)


def load(name: str):
    return load_file(SYSTEMS / f"{name}.sys")


def error(text: str, filename: str = "bad.sys") -> InputError:
    """The InputError that parsing ``text`` raises."""
    with pytest.raises(InputError) as info:
        parse(text, filename)
    return info.value


def at(exc: InputError) -> tuple[str | None, int | None, int | None]:
    return exc.file, exc.line, exc.column


def lets(body: str, header: str = "state x, y\ninput u\n") -> dict:
    """The ``let`` values of a small system around ``body``."""
    text = f"system t\n{header}{body}\nder x = 0\nder y = 0\n"
    return parse(text, "t.sys").lets


# ------------------------------------------------------------------ the shipped systems


def test_double_integrator_dynamics_and_canonical():
    system = load("double_integrator")
    q, v, u = R("q"), R("v"), R("u")
    assert system.states == [q, v] and system.inputs == [u]
    assert system.f() == sympy.Matrix([v, u])
    assert system.is_linear()
    assert system.canonical() == {
        "name": "double_integrator",
        "parameters": [],
        "states": ["q", "v"],
        "inputs": ["u"],
        "outputs": [["y", "q"]],
        "dynamics": [["q", "v"], ["v", "u"]],
        "fast": [],
        "perturbation": None,
        "equilibria": [{"name": "origin", "state": [["q", "0"], ["v", "0"]], "input": [["u", "0"]]}],
        "feedback": [],
        "regions": [],
    }
    [request] = system.certificates
    assert (request.kind, request.at, request.options) == ("kalman", None, {})
    assert system.title and system.source.startswith("seed 000")


def test_uncontrollable_pair_matrices():
    system = load("uncontrollable")
    f = system.f()
    assert f.jacobian(system.states) == sympy.Matrix([[1, 0], [0, 2]])
    assert f.jacobian(system.inputs) == sympy.Matrix([1, 0])
    assert system.is_linear() and system.certificates[0].at is None


def test_crane_matches_the_matlab_dyn():
    system = load("crane")
    names = "a da b db l dl alpha dalpha beta dbeta".split()
    a, da, b, db, ell, dl, al, dal, be, dbe = (R(n) for n in names)
    u1, u2, u3 = R("u1"), R("u2"), R("u3")
    g0 = R("g0")
    assert system.states == [R(n) for n in names] and system.inputs == [u1, u2, u3]
    assert system.parameter_values() == {g0: sympy.Rational(9813, 1000)}
    # The MATLAB appendix, with x -> a, vx -> da, y -> b, vy -> db, a -> alpha, b -> beta.
    sin, cos = sympy.sin, sympy.cos
    expected = [
        da, u1, db, u2, dl, u3, dal,
        (2*dal*dbe*sin(be)*ell - 2*dl*dal*cos(be) - sin(al)*g0 - cos(al)*u2) / (ell*cos(be)),
        dbe,
        (-cos(al)*sin(be)*g0 - sin(be)*cos(be)*dal**2*ell - 2*dl*dbe + sin(be)*sin(al)*u2 - cos(be)*u1) / ell,
    ]
    assert [sympy.simplify(f - e) for f, e in zip(system.dynamics, expected, strict=True)] == [0] * 10
    assert system.outputs == [("y1", a + ell*sin(be)), ("y2", b + ell*cos(be)*sin(al)),
                              ("y3", -ell*cos(be)*cos(al))]
    state, inputs = system.equilibrium_point("hanging")
    assert state == {s: (5 if s == ell else 0) for s in system.states}
    assert inputs == {u1: 0, u2: 0, u3: 0}
    at_rest = system.f().subs(system.parameter_values()).subs({**state, **inputs})
    assert at_rest == sympy.zeros(10, 1)
    assert not system.is_linear()
    assert [(c.kind, c.at) for c in system.certificates] == [("kalman", "hanging"), ("relative_degree", None),
                                                             ("linearizing_law", "hanging"),
                                                             ("model_following", "hanging"),
                                                             ("model_following", "hanging")]


def _arm_symbols():
    t1, t2, t3, t4, u1, u2 = (R(n) for n in ("theta1", "theta2", "theta3", "theta4", "u1", "u2"))
    m1, m2, l1, lc1, lc2, i1, i2, g = (R(n) for n in ("m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g"))
    return t1, t2, t3, t4, u1, u2, m1, m2, l1, lc1, lc2, i1, i2, g


def test_arm_is_inverse_mass_matrix_times_torque_minus_coriolis_and_gravity():
    system = load("two_link_arm")
    t1, t2, t3, t4, u1, u2, m1, m2, l1, lc1, lc2, i1, i2, g = _arm_symbols()
    cos = sympy.cos
    h11 = m1*lc1**2 + i1 + m2*(l1**2 + lc2**2 + 2*l1*lc2*cos(t3)) + i2
    h33 = m2*lc2**2 + i2
    h13 = m2*l1*lc2*cos(t3) + m2*lc2**2 + i2
    h = m2*l1*lc2*sympy.sin(t3)
    gravity = sympy.Matrix([m1*lc1*g*cos(t1) + m2*g*(lc2*cos(t1 + t3) + l1*cos(t1)), m2*lc2*g*cos(t1 + t3)])
    coriolis = sympy.Matrix([-h*t4**2 - 2*h*t2*t4, h*t2**2])  # from the computed-torque law of MODELS.md
    mass = sympy.Matrix([[h11, h13], [h13, h33]])
    accel = mass.inv() * (sympy.Matrix([u1, u2]) - coriolis - gravity)
    f = system.f()
    assert (f[0], f[2]) == (t2, t4)
    assert sympy.simplify(f[1] - accel[0]) == 0 and sympy.simplify(f[3] - accel[1]) == 0


def test_arm_agrees_with_euler_lagrange():
    """An independent derivation: the Lagrangian of two rigid links, theta1 from the horizontal.

    The DSL's accelerations, put into d/dt dL/dq' - dL/dq = tau, must leave a zero residual.
    """
    system = load("two_link_arm")
    t1, t2, t3, t4, u1, u2, m1, m2, l1, lc1, lc2, i1, i2, g = _arm_symbols()
    f = system.f()
    q, dq, ddq = [t1, t3], [t2, t4], [f[1], f[3]]
    sin, cos = sympy.sin, sympy.cos
    p1 = sympy.Matrix([lc1*cos(t1), lc1*sin(t1)])
    p2 = sympy.Matrix([l1*cos(t1) + lc2*cos(t1 + t3), l1*sin(t1) + lc2*sin(t1 + t3)])
    v1, v2 = p1.jacobian(q) * sympy.Matrix(dq), p2.jacobian(q) * sympy.Matrix(dq)
    kinetic = sympy.trigsimp((m1*v1.dot(v1) + i1*t2**2 + m2*v2.dot(v2) + i2*(t2 + t4)**2) / 2)
    lagrangian = kinetic - m1*g*p1[1] - m2*g*p2[1]
    for qi, dqi, tau in zip(q, dq, [u1, u2], strict=True):
        momentum = sympy.diff(lagrangian, dqi)
        ddt = sum(sympy.diff(momentum, a) * b for a, b in zip(q + dq, dq + ddq, strict=True))
        assert sympy.simplify(sympy.cancel(ddt - sympy.diff(lagrangian, qi) - tau)) == 0


def test_arm_parameters_and_rest_equilibrium():
    system = load("two_link_arm")
    t1 = R("theta1")
    assert {p.name: p.value for p in system.parameters} == {
        "m1": 1, "m2": 1, "l1": 1, "l2": 1, "lc1": sympy.Rational(1, 2), "lc2": sympy.Rational(1, 2),
        "I1": sympy.Rational(1, 12), "I2": sympy.Rational(1, 12), "g": sympy.Rational(981, 100)}
    assert "not print" in system.text  # the comment that g is our choice
    state, inputs = system.equilibrium_point("rest")
    assert state[t1] == -sympy.pi / 2 and all(v == 0 for s, v in state.items() if s != t1)
    assert set(inputs.values()) == {0}
    # By hand: cos(-pi/2) = 0, so G1 = G3 = 0 there, and with zero rates and torques f = 0.
    assert system.f().subs(system.parameter_values()).subs({**state, **inputs}) == sympy.zeros(4, 1)
    assert [(c.kind, c.at) for c in system.certificates] == [("kalman", "rest")]
    assert [name for name, _ in system.outputs] == ["y1", "y2", "y3", "y4"]
    assert not system.is_linear()


@pytest.mark.parametrize("name", ["double_integrator", "uncontrollable", "crane", "two_link_arm"])
def test_canonical_strings_reparse_to_the_same_dynamics(name):
    system = load(name)
    canonical = system.canonical()
    header = "system r\n" + "".join(f"parameter {p} = {e}\n" for p, e in canonical["parameters"])
    header += f"state {', '.join(canonical['states'])}\ninput {', '.join(canonical['inputs'])}\n"
    again = parse(header + "".join(f"der {s} = {e}\n" for s, e in canonical["dynamics"]), "r.sys")
    assert again.dynamics == system.dynamics
    assert again.parameter_values() == system.parameter_values()


def test_canonical_is_identical_across_processes():
    code = ("import json, sys\nfrom certify.dsl import load\n"
            "print(json.dumps([load(p).canonical() for p in sys.argv[1:]], sort_keys=True))\n")
    paths = [str(SYSTEMS / f"{n}.sys") for n in ("crane", "two_link_arm")]
    outputs = set()
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed,
               "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
        proc = subprocess.run([sys.executable, "-c", code, *paths], capture_output=True, text=True,
                              env=env, cwd=ROOT, timeout=300, check=True)
        outputs.add(proc.stdout)
    assert len(outputs) == 1 and json.loads(outputs.pop())[0]["name"] == "crane"


# ------------------------------------------------------------------ the expression language


def test_numbers_are_exact():
    values = {p.name: p.value for p in parse(
        "system t\nparameter a = 9.81\nparameter b = 1e-3\nparameter c = 2.5E2\nparameter d = .5\n"
        "parameter e = 12\nstate x\nder x = 0\n", "t.sys").parameters}
    assert values == {"a": sympy.Rational(981, 100), "b": sympy.Rational(1, 1000), "c": 250,
                      "d": sympy.Rational(1, 2), "e": 12}
    assert all(isinstance(v, sympy.Rational) for v in values.values())


def test_parameters_depend_on_earlier_parameters():
    system = parse("system t\nparameter g = 981/100\nparameter l = 2\nparameter w = sqrt(g/l)\n"
                   "state x\nder x = -w*x\n", "t.sys")
    w = system.parameters[2]
    assert w.expr == sympy.sqrt(R("g") / R("l"))
    assert w.value == sympy.sqrt(sympy.Rational(981, 200))
    assert system.dynamics == [-R("w") * R("x")]
    assert system.canonical()["parameters"][2] == ["w", "sqrt(g/l)"]


def test_precedence_and_associativity():
    x, y, z = R("x"), R("y"), R("z")
    v = lets("let a = -x^2\nlet b = 2^-1\nlet c = 2^3^2\nlet d = x - y - z\nlet e = x/y/z\n"
             "let f = -x*y\nlet g = (x + y)*z\nlet h = x^-y\n", header="parameter z = 5\nstate x, y\n")
    assert v["a"] == -(x**2)
    assert v["b"] == sympy.Rational(1, 2)
    assert v["c"] == 512
    assert v["d"] == x - y - z
    assert v["e"] == x / (y * z)
    assert v["f"] == -(x * y)
    assert v["g"] == (x + y) * z
    assert v["h"] == x ** (-y)


def test_jacobian_matches_hand_derivative():
    x, y = R("x"), R("y")
    v = lets("let J = jacobian([x^2*y, sin(x)], [x, y])\nlet j = jacobian(x*y^3, [x, y])\n")
    assert v["J"] == sympy.Matrix([[2*x*y, x**2], [sympy.cos(x), 0]])
    assert v["j"] == sympy.Matrix([[y**3, 3*x*y**2]])


def test_inverse_times_matrix_is_identity():
    v = lets("let M = [[a, b], [c, d]]\nlet P = inverse(M)*M\nlet D = det(M)\n",
             header="parameter a = 2\nparameter b = 3\nparameter c = 5\nparameter d = 7\nstate x, y\n")
    a, b, c, d = (R(n) for n in "abcd")
    assert sympy.simplify(v["P"]) == sympy.eye(2)
    assert v["D"] == a*d - b*c


def test_matrix_operations():
    x, y, u = R("x"), R("y"), R("u")
    v = lets("let M = [[1, 2], [3, 4]]\nlet T = transpose(M)\nlet I = identity(2)\nlet Z = zeros(2, 3)\n"
             "let D = diag(x, 2)\nlet s = M[0][1] + M[1, 0]\nlet r = M[1]\nlet w = [x, y][1]\n"
             "let q = transpose([x, y])*M*[x, y]\nlet S = 2*M - M/2 + I\nlet b = [[0], [1]]*u\n")
    assert v["T"] == sympy.Matrix([[1, 3], [2, 4]])
    assert v["I"] == sympy.eye(2) and v["Z"] == sympy.zeros(2, 3)
    assert v["D"] == sympy.Matrix([[x, 0], [0, 2]])
    assert v["s"] == 5
    assert v["r"] == sympy.Matrix([3, 4])
    assert v["w"] == y
    assert sympy.expand(v["q"]) == x**2 + 5*x*y + 4*y**2  # a 1x1 product is a scalar
    assert v["S"] == sympy.Matrix([[sympy.Rational(5, 2), 3], [sympy.Rational(9, 2), 7]])
    assert v["b"] == sympy.Matrix([0, u])


def test_all_statements():
    text = """\
system full   # trailing comment
title "Full example"
source "hand-written"
parameter k1 = 1
parameter k2 = 2
state q, v
input u
output y = [q,
            v]              # continues inside brackets
let A = [[0, 1], [0, 0]]
der [q, v] = A*[q, v] + [0, 1]*u
feedback u = -k1*q - k2*v
equilibrium origin: q = 0,
                    v = 0, u = 0
region box: q in [-1, 1], v in [-1/2, 1/2]
certificate kalman
certificate lyapunov_lmi at origin with delta = 1/100, degree = 2, solver = "clarabel", P = identity(2)
simulate step: from q = 1, v = 0 for 10 with u = 0
simulate free: from q = 0, v = 1 for 5/2
"""
    system = parse(text, "full.sys")
    q, v, u, k1, k2 = (R(n) for n in ("q", "v", "u", "k1", "k2"))
    assert (system.name, system.title, system.source) == ("full", "Full example", "hand-written")
    assert system.outputs == [("y1", q), ("y2", v)]
    assert system.dynamics == [v, u]
    assert system.feedback == {"u": -k1*q - k2*v}
    assert system.equilibria["origin"].state == {"q": 0, "v": 0}
    assert system.regions["box"].bounds == {"q": (-1, 1), "v": (sympy.Rational(-1, 2), sympy.Rational(1, 2))}
    lmi = system.certificates[1]
    assert (lmi.kind, lmi.at) == ("lyapunov_lmi", "origin")
    assert lmi.options == {"delta": sympy.Rational(1, 100), "degree": 2, "solver": "clarabel",
                           "P": sympy.eye(2)}
    assert (lmi.loc.line, lmi.loc.column) == (17, 13)
    step, free = system.scenarios
    assert (step.name, step.initial, step.horizon, step.inputs) == ("step", {"q": 1, "v": 0}, 10, {"u": 0})
    assert (free.horizon, free.inputs) == (sympy.Rational(5, 2), {})
    assert system.text == text and system.file == "full.sys"


@pytest.mark.parametrize(("dynamics", "linear"), [
    ("der x = a*x + u/a\nder y = sqrt(a)*x - sin(a)*y", True),
    ("der x = x + b - 1\nder y = 0", True),       # b = 1: the constant term vanishes
    ("der x = x*y\nder y = 0", False),
    ("der x = x + 1\nder y = 0", False),
    ("der x = sin(x)\nder y = 0", False),
    ("der x = abs(x)\nder y = 1/x", False),
])
def test_is_linear(dynamics, linear):
    text = f"system t\nparameter a = 2\nparameter b = 1\nstate x, y\ninput u\n{dynamics}\n"
    assert parse(text, "t.sys").is_linear() is linear


def test_crlf_and_no_final_newline():
    system = parse("system t\r\nstate x\r\n# comment\r\n\r\nder x = -x", "t.sys")
    assert system.dynamics == [-R("x")]


# ------------------------------------------------------------------ the printer


@pytest.mark.parametrize("make", [
    lambda x, y, a: x - sympy.Rational(3, 4),
    lambda x, y, a: -3 * x / 4,
    lambda x, y, a: sympy.sqrt(2) / 2,
    lambda x, y, a: sympy.sqrt(x + 1) * sympy.pi,
    lambda x, y, a: 1 / x,
    lambda x, y, a: x ** -2,
    lambda x, y, a: x / (4 * y),
    lambda x, y, a: -1 / (x + y),
    lambda x, y, a: x ** sympy.Rational(3, 2),
    lambda x, y, a: x ** sympy.Rational(-3, 2),
    lambda x, y, a: x ** sympy.Rational(1, 3),
    lambda x, y, a: (-2) ** x,
    lambda x, y, a: sympy.Rational(2, 3) ** x,
    lambda x, y, a: x ** (-a),
    lambda x, y, a: x ** (y ** a),
    lambda x, y, a: (x ** a) ** y,
    lambda x, y, a: -x ** 2 + 3,
    lambda x, y, a: sympy.sin(x) ** 2 + sympy.cos(x + y) * sympy.exp(-x),
    lambda x, y, a: sympy.tan(a * x) - sympy.log(y) + sympy.Abs(x) * sympy.sign(y),
    lambda x, y, a: sympy.Rational(981, 100) * a,
    lambda x, y, a: sympy.Rational(-7, 3),
    lambda x, y, a: sympy.E * x,
    lambda x, y, a: (x + 1) ** 3 / (y - 2) ** 2,
    lambda x, y, a: x ** (a - 1) * y ** (-sympy.Rational(1, 2)),
])
def test_printer_output_reparses_to_the_same_expression(make):
    x, y, a = R("x"), R("y"), R("a")
    expr = make(x, y, a)
    text = to_kernel(expr)
    assert "." not in text and "**" not in text
    header = "system t\nparameter a = 3\nstate x, y\nder x = 0\nder y = 0\n"
    system = parse(f"{header}output o = {text}\n", "t.sys")
    assert system.outputs == [("o", expr)], text


def test_printer_forms():
    x, y = R("x"), R("y")
    assert to_kernel(sympy.Rational(981, 100)) == "981/100"
    assert to_kernel(sympy.sqrt(x)) == "sqrt(x)"
    assert to_kernel(1 / x) == "1/x"
    assert to_kernel(x - y) in ("x - y", "-y + x")
    assert to_kernel((x + y) ** 2) == "(x + y)^2"
    assert to_kernel(sympy.pi / 2) == "pi/2"


@pytest.mark.parametrize("bad", [sympy.Float("0.5"), sympy.asin(R("x")), sympy.I, sympy.zoo, sympy.oo,
                                 sympy.Matrix([1]), sympy.Function("f")(R("x")), sympy.Symbol("x y")])
def test_printer_rejects_what_the_grammar_cannot_say(bad):
    with pytest.raises(ValueError):
        to_kernel(bad)


# ------------------------------------------------------------------ errors, with positions


def test_syntax_error_unclosed_parenthesis():
    exc = error("system s\nstate x\nder x = (x +\n")
    assert at(exc) == ("bad.sys", 3, 9) and "'(' is never closed" in exc.message
    assert str(exc) == "bad.sys:3:9: '(' is never closed"


def test_syntax_error_unexpected_token():
    exc = error("system s\nstate x\nder x = 1 2\n")
    assert at(exc) == ("bad.sys", 3, 11)
    assert exc.message.startswith("unexpected '2'; expected one of: ") and "'+'" in exc.message


def test_syntax_error_unexpected_end_of_line():
    exc = error("system s\nstate x\nder x = x +\n")
    assert at(exc) == ("bad.sys", 3, 12)
    assert exc.message.startswith("unexpected end of line; expected one of:") and "a number" in exc.message


def test_syntax_error_unexpected_character():
    exc = error("system s\nstate x\nder x = x $ 2\n")
    assert at(exc) == ("bad.sys", 3, 11) and exc.message.startswith("unexpected character '$'")


def test_syntax_error_statement_keyword():
    exc = error("system s\nx = 3\n")
    assert at(exc) == ("bad.sys", 2, 1) and "a statement starts with a keyword" in exc.message
    exc = error("system s\nfoo x\n")
    assert at(exc) == ("bad.sys", 2, 1) and "unexpected 'foo'" in exc.message and "'state'" in exc.message


def test_syntax_error_double_star_is_not_power():
    exc = error("system s\nstate x\nder x = x**2\n")
    assert at(exc) == ("bad.sys", 3, 10) and exc.message == "unexpected '**': use ^ for powers, as in x^2"


def test_unknown_name():
    exc = error("system s\nstate x\nder x = y\n")
    assert at(exc) == ("bad.sys", 3, 9) and exc.message.startswith("unknown name 'y'")


def test_unknown_name_suggests_a_close_one():
    exc = error("system s\nstate theta1\nder theta1 = -thetal\n")
    assert at(exc) == ("bad.sys", 3, 15) and "did you mean 'theta1'?" in exc.message


def test_duplicate_name():
    exc = error("system s\nstate x, x\nder x = x\n")
    assert at(exc) == ("bad.sys", 2, 10)
    assert exc.message == "duplicate name 'x': already declared as a state at line 2"


def test_duplicate_across_kinds_and_duplicate_der():
    exc = error("system s\nparameter k = 1\nstate x\ninput k\nder x = x\n")
    assert at(exc) == ("bad.sys", 4, 7) and "already declared as a parameter at line 2" in exc.message
    exc = error("system s\nstate x\nder x = x\nder x = -x\n")
    assert at(exc) == ("bad.sys", 4, 5) and "duplicate 'der' for state 'x' (first at line 3)" in exc.message


def test_vector_output_components_are_declared_names():
    exc = error("system s\nstate x\nder x = x\noutput y = [x, 2*x]\ninput y2\n")
    assert at(exc) == ("bad.sys", 5, 7)
    assert "duplicate name 'y2': already declared as an output" in exc.message
    exc = error("system s\nstate y1\nder y1 = y1\noutput y = [y1, y1]\n")
    assert at(exc) == ("bad.sys", 4, 8) and "duplicate name 'y1': already declared as a state" in exc.message


def test_dimension_error_matrix_product():
    exc = error("system s\nstate x\nlet M = [[1, 2], [3, 4]]\nder x = M*[x, x, x]\n")
    assert at(exc) == ("bad.sys", 4, 10)
    assert exc.message == ("cannot multiply a 2x2 matrix by a vector of length 3: "
                           "inner dimensions 2 and 3 differ")


def test_dimension_error_der_vector_length():
    exc = error("system s\nstate x, y\nder [x, y] = [x, y, x]\n")
    assert at(exc) == ("bad.sys", 3, 14)
    assert exc.message == "der of 2 states needs a vector of length 2, not a vector of length 3"


def test_dimension_error_matrix_plus_vector():
    exc = error("system s\nstate x, y\nlet M = identity(2)\nder [x, y] = M + [x, y]\n")
    assert at(exc) == ("bad.sys", 4, 16)
    assert exc.message == "cannot add a 2x2 matrix and a vector of length 2"


def test_dimension_error_scalar_der_given_a_vector():
    exc = error("system s\nstate x\nder x = [x, x]\n")
    assert at(exc) == ("bad.sys", 3, 9) and "must be a scalar, not a vector of length 2" in exc.message


def test_parameter_dividing_by_zero():
    exc = error("system s\nparameter a = 1/(2-2)\nstate x\nder x = a*x\n")
    assert at(exc) == ("bad.sys", 2, 16) and exc.message == "division by zero"


def test_parameter_without_finite_value():
    exc = error("system s\nparameter b = 1\nparameter a = 1/(b - 1)\nstate x\nder x = a*x\n")
    assert at(exc) == ("bad.sys", 3, 15)
    assert exc.message == "parameter 'a' has no finite value (division by zero?)"
    exc = error("system s\nparameter a = log(0)\nstate x\nder x = a*x\n")
    assert at(exc) == ("bad.sys", 2, 15) and "log is undefined here" in exc.message


def test_parameter_may_not_use_a_state():
    exc = error("system s\nstate x\nparameter a = 2*x\nder x = a\n")
    assert at(exc) == ("bad.sys", 3, 17)
    assert exc.message == "parameter 'a' may use only parameters; 'x' is a state"


def test_equilibrium_missing_a_state():
    exc = error("system s\nstate x, y\ninput u\nder x = y\nder y = u\nequilibrium rest: x = 0, u = 0\n")
    assert at(exc) == ("bad.sys", 6, 13)
    assert exc.message == "equilibrium 'rest' gives no value for state 'y'"


def test_equilibrium_value_may_not_use_a_state():
    exc = error("system s\nstate x\nder x = x\nequilibrium e: x = x\n")
    assert at(exc) == ("bad.sys", 4, 20) and "may use only parameters; 'x' is a state" in exc.message


@pytest.mark.parametrize(("expr", "column", "message"), [
    ("sqrt(-1)", 9, "sqrt is not real here"),
    ("(-8)^(1/3)", 13, "a negative number to a fractional power is not real"),
    ("0^-1", 10, "undefined power"),
    ("tan(pi/2)", 9, "tan is undefined here"),
    ("x/0", 10, "division by zero"),
    ("inverse([[1, 2], [2, 4]])[0][0]", 17, "inverse of a singular matrix"),
])
def test_undefined_values(expr, column, message):
    exc = error(f"system s\nstate x\nder x = {expr}\n")
    assert at(exc) == ("bad.sys", 3, column) and exc.message.startswith(message)


def test_unknown_certificate_kind():
    exc = error("system s\nstate x\nder x = -x\ncertificate magic\n")
    assert at(exc) == ("bad.sys", 4, 13)
    assert exc.message.startswith("unknown certificate kind 'magic' (known kinds: kalman,")


def test_certificate_at_unknown_equilibrium():
    exc = error("system s\nstate x\nder x = -x\ncertificate kalman at nowhere\n")
    assert at(exc) == ("bad.sys", 4, 23) and "unknown equilibrium 'nowhere'" in exc.message


def test_state_without_der():
    exc = error("system s\nstate x, y\nder x = y\n")
    assert at(exc) == ("bad.sys", 2, 10) and exc.message == "state 'y' has no 'der y = ...' equation"


def test_missing_system_line():
    exc = error("state x\nder x = x\n")
    assert at(exc) == ("bad.sys", 1, 1) and "missing 'system NAME' line" in exc.message


def test_reserved_word_as_name():
    exc = error("system s\nstate sin\n")
    assert at(exc) == ("bad.sys", 2, 7) and "'sin' is a reserved word" in exc.message


def test_index_out_of_range():
    exc = error("system s\nstate x\nder x = [x, x][2]\n")
    assert at(exc) == ("bad.sys", 3, 16) and exc.message == "index 2 is out of range for a vector of length 2"


def test_file_too_large():
    text = "system s\nstate x\nder x = x\n" + "#" * MAX_FILE_BYTES
    exc = error(text)
    assert at(exc) == ("bad.sys", 1, 1) and exc.message.startswith("file too large")


def test_file_too_large_on_disk(tmp_path):
    path = tmp_path / "big.sys"
    path.write_text("system s\n" + "# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    with pytest.raises(InputError) as info:
        load_file(path)
    assert at(info.value) == (str(path), 1, 1) and "file too large" in info.value.message


def test_too_many_states():
    names = ", ".join(f"x{k}" for k in range(201))
    exc = error(f"system s\nstate {names}\n")
    column = len("state ") + len(", ".join(f"x{k}" for k in range(200))) + len(", ") + 1
    assert at(exc) == ("bad.sys", 2, column) and exc.message == "too many states: at most 200 are allowed"


def test_too_many_inputs():
    names = ", ".join(f"u{k}" for k in range(51))
    exc = error(f"system s\nstate x\ninput {names}\n")
    assert exc.line == 3 and exc.message == "too many inputs: at most 50 are allowed"


def test_matrix_too_large():
    exc = error("system s\nstate x\nlet M = identity(201)\nder x = x\n")
    assert at(exc) == ("bad.sys", 3, 18) and "between 1 and 200" in exc.message


def test_missing_file(tmp_path):
    path = tmp_path / "nope.sys"
    with pytest.raises(InputError) as info:
        load_file(path)
    assert at(info.value) == (str(path), None, None)
    assert str(info.value) == f"{path}: no such file"


def test_not_utf8(tmp_path):
    path = tmp_path / "latin.sys"
    path.write_bytes(b"system s\n# caf\xe9\n")
    with pytest.raises(InputError) as info:
        load_file(path)
    assert at(info.value) == (str(path), 2, 6) and info.value.message == "not valid UTF-8 text"


def test_deep_nesting_is_an_error_not_a_crash():
    exc = error("system s\nstate x\nder x = " + "(" * 101 + "x" + ")" * 101 + "\n")
    assert exc.line == 3 and "nested too deeply" in exc.message
    exc = error("system s\nstate x\nder x = " + "-" * 5000 + "x\n")
    assert at(exc) == ("bad.sys", 3, 1) and "nested too deeply" in exc.message


def test_huge_numbers_are_refused():
    exc = error("system s\nparameter a = 1e100000\nstate x\nder x = x\n")
    assert at(exc) == ("bad.sys", 2, 15) and exc.message.startswith("number too large")
    exc = error("system s\nparameter a = 2^2^2^2^2^2\nstate x\nder x = x\n")
    assert exc.line == 2 and "power too large" in exc.message


# ------------------------------------------------------------------ user text is never executed


def test_python_code_is_a_syntax_error_and_never_runs(monkeypatch):
    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a) or 0)
    exc = error('system s\nstate x\nder x = __import__("os").system("x")\n')
    assert at(exc) == ("bad.sys", 3, 20) and exc.message.startswith("unexpected '\"os\"'")
    exc = error("system s\nstate x\nder x = eval(x)\n")
    assert at(exc) == ("bad.sys", 3, 9) and exc.message.startswith("unknown function 'eval'")
    exc = error("system s\nstate x\nder x = os\n")
    assert exc.message.startswith("unknown name 'os'")
    assert calls == []


def test_dsl_sources_never_evaluate_text():
    # Calls, read with ast: a message's words such as "S(x) ≻ 0" are not a call of sympy.S.
    banned = {"eval", "exec", "sympify", "parse_expr", "S"}
    for path in (ROOT / "certify" / "dsl").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), path.name)):
            if isinstance(node, ast.Call):
                called = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", "")
                assert called not in banned, (path.name, node.lineno, called)
            if isinstance(node, ast.ImportFrom | ast.Import):
                assert not {a.name for a in node.names} & banned, (path.name, node.lineno)
