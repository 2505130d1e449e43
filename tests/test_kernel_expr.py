"""The kernel's expression parser, evaluation and forward-mode Jacobian."""

from __future__ import annotations

import pytest
from flint import fmpq

from certify.kernel import FormatError, PiMultiple, evaluate, jacobian_at, parse_expression
from certify.kernel.evaluate import evaluate_parameters
from certify.kernel.expr import Call, Name, Neg, Num, Pow, Prod, Sum, degree, names
from certify.kernel.numbers import bounds


def value(text: str, **env: int) -> object:
    return evaluate(text, {k: fmpq(v) for k, v in env.items()})


def test_precedence() -> None:
    assert parse_expression("-2^2") == Neg(Pow(Num(2), Num(2)))
    assert value("-2^2") == -4
    assert value("2^-1") == fmpq(1, 2)
    assert value("a/b/c", a=1, b=2, c=3) == fmpq(1, 6)
    assert value("2^3^2") == 512
    assert value("1 - 2 - 3") == -4
    assert value("2*3 + 4*5") == 26
    assert value("-(1+2)*3") == -9
    assert value("--3") == 3
    assert parse_expression("sin(x)") == Call("sin", Name("x"))
    assert isinstance(parse_expression("a+b-c"), Sum) and isinstance(parse_expression("a*b/c"), Prod)


@pytest.mark.parametrize("text, message", [
    ("1 + * 2", "unexpected '*' at column 5"),
    ("x**2", "unexpected '*' at column 3"),
    ("1.5", "unexpected character '.' at column 2"),
    ("(1 + 2", "expected ')', found end of expression at column 7"),
    ("foo(1)", "unknown function 'foo' at column 1"),
    ("2 * sin", "function 'sin' needs an argument"),
    ("1 2", "unexpected '2' at column 3"),
    ("", "unexpected end of expression at column 1"),
    ("x\u00a0+ 1", "unexpected character"),
])
def test_syntax_errors_name_the_token(text: str, message: str) -> None:
    with pytest.raises(FormatError) as e:
        parse_expression(text)
    assert message in str(e.value)


def test_limits() -> None:
    deep = "(" * 99 + "-x^2" + ")" * 99
    assert value(deep, x=3) == -9
    with pytest.raises(FormatError, match="nested deeper"):
        parse_expression("(" * 101 + "1" + ")" * 101)
    with pytest.raises(FormatError, match="nested deeper"):
        parse_expression("2^" * 101 + "1")
    flat = "+".join(["1"] * 40_000)
    assert value(flat) == 40_000
    with pytest.raises(FormatError, match="longer than"):
        parse_expression("1" + "+1" * 50_001)
    with pytest.raises(FormatError, match="digits"):
        parse_expression("9" * 1001)


def test_names_and_degree() -> None:
    e = parse_expression("k*x + sin(pi*g)/l - u")
    assert names(e) == {"k", "x", "g", "l", "u"}
    xs = frozenset({"x", "u"})
    assert degree(e, xs) == 1
    assert degree(parse_expression("x*u"), xs) == 2
    assert degree(parse_expression("1/x"), xs) == 2
    assert degree(parse_expression("sin(x)"), xs) == 2
    assert degree(parse_expression("x^2"), xs) == 2
    assert degree(parse_expression("(k+1)*(x - 2*u)/l"), xs) == 1


def test_evaluation() -> None:
    params = evaluate_parameters([("g", "981/100"), ("w", "sqrt(g*100)"), ("h", "-pi/2")])
    assert params["h"] == PiMultiple(fmpq(-1, 2))
    lo, hi = bounds(params["w"])
    assert fmpq(313209, 10**4) < lo < hi < fmpq(31321, 1000)  # √981 = 31.3209…
    assert evaluate("sin(h) + cos(2*h)", params) == -2
    with pytest.raises(FormatError, match="unknown name 'q'"):
        evaluate("q + 1", params)


def test_jacobian_exact() -> None:
    env = {"x": fmpq(2), "y": fmpq(3)}
    jac = jacobian_at(["x^3*y - x/y", "x*y", "7"], env, ["x", "y"])
    # hand derivatives: ∂x = 3x²y − 1/y, ∂y = x³ + x/y²
    assert jac[0] == [fmpq(36) - fmpq(1, 3), fmpq(8) + fmpq(2, 9)]
    assert jac[1] == [3, 2] and jac[2] == [0, 0]
    assert jac[0] != [fmpq(36), fmpq(8)]  # tampered hand derivative


def test_jacobian_pendulum_and_balls() -> None:
    env = {"g": fmpq(981, 100), "l": fmpq(1), "th": PiMultiple(fmpq(1)), "w": fmpq(0), "u": fmpq(0)}
    jac = jacobian_at(["w", "-(g/l)*sin(th) + u"], env, ["th", "w", "u"])
    assert jac == [[0, 1, 0], [fmpq(981, 100), 0, 1]]
    jac = jacobian_at(["sqrt(x)*exp(y)", "abs(x - 3)", "x^y"], {"x": fmpq(2), "y": fmpq(0)}, ["x", "y"])
    lo, hi = bounds(jac[0][0])  # 1/(2√2) ≈ 0.35355339
    assert fmpq(35355339, 10**8) < lo < hi < fmpq(35355340, 10**8)
    assert jac[1] == [-1, 0]
    assert jac[2][0] == 0  # ∂(x^y)/∂x = y·x^(y−1) = 0 at y = 0
    lo, hi = bounds(jac[2][1])  # ∂(x^y)/∂y = x^y·log x = log 2
    assert fmpq(693147, 10**6) < lo < hi < fmpq(693148, 10**6)
