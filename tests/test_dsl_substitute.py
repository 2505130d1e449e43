"""``let NAME = expr with x = a, ...``: a let (or any expression) with states and parameters replaced.

The construct is substitution at parse time: the canonical system holds ordinary expressions, the written
replacements in place. Expected values and texts are written by hand from the file texts and the folding
rules of docs/dsl.md ("What the kernel checks"); error positions are counted by hand.
"""

from __future__ import annotations

import pytest
import sympy
from helpers import ROOT, run_here

from certify.dsl import parse
from certify.errors import InputError
from certify.kernel.schema import read_system

PLANT = ROOT / "systems" / "plants" / "two_link_arm.plant"
#: Lines 1-6; the line under test is line 7.
BASE = """system s
parameter a = 2
parameter b = 3
state x, y
input u
let f = a*sin(x) + y^2/x
"""
a, b, x, y, u = sympy.symbols("a b x y u", real=True)


def system(lets: str, ders: str = "der x = y\nder y = x\n"):
    return parse(BASE + lets + ders, "s.sys")


def dynamics(s) -> dict[str, str]:
    return dict(s.canonical()["dynamics"])


def test_replacements_are_simultaneous():
    """``with x = y, y = x`` swaps: f(y, x) = a*sin(y) + x^2/y, not f(y, y) or f(x, x)."""
    s = system("let g = f with x = y, y = x\n", "der x = g\nder y = x\n")
    assert sympy.simplify(s.lets["g"] - (a * sympy.sin(y) + x**2 / y)) == 0
    assert dynamics(s)["x"] == "a*sin(y) + x^2/y"


def test_a_parameter_replaced_by_an_expression_is_parenthesised_where_it_stands():
    s = system("let k = f with a = b + 1\n", "der x = k\nder y = x\n")
    assert sympy.simplify(s.lets["k"] - ((b + 1) * sympy.sin(x) + y**2 / x)) == 0
    assert dynamics(s)["x"] == "(b + 1)*sin(x) + y^2/x"


def test_constants_in_place_are_written_not_evaluated():
    """f at x = pi/2, y = 1: a*sin(pi/2) + 1^2/(pi/2) = a + 2/pi; the text keeps what was written."""
    s = system("let c = f with x = pi/2, y = 1\n", "der x = c*x\nder y = x\n")
    assert sympy.simplify(s.lets["c"] - (a + 2 / sympy.pi)) == 0
    assert dynamics(s)["x"] == "(a*sin(pi/2) + 1^2/(pi/2))*x"


def test_folding_is_that_of_the_written_replacement():
    """x*y at x = 0 is 0 (defined everywhere), x*log(y) at x = 0 stays 0*log(y) (undefined for y <= 0)."""
    s = system("let q = x*y with x = 0\nlet r = x*log(y) with x = 0\n", "der x = q + u\nder y = r\n")
    assert s.lets["q"] == 0 and s.lets["r"] == 0
    assert dynamics(s) == {"x": "u", "y": "0*log(y)"}


def test_substitutions_chain_and_lets_inside_are_replaced_too():
    """g = f(y, x), then g at y = 2: a*sin(2) + x^2/2 (f is inlined into g, then replaced)."""
    s = system("let g = f with x = y, y = x\nlet h = g with y = 2\nlet p = 2*f with x = b\n",
               "der x = h\nder y = p\n")
    assert sympy.simplify(s.lets["h"] - (a * sympy.sin(2) + x**2 / 2)) == 0
    assert dynamics(s) == {"x": "a*sin(2) + x^2/2", "y": "2*(a*sin(b) + y^2/b)"}


def test_matrices_are_replaced_entry_by_entry():
    s = system("let m = [[x, y], [a, 1]] with x = 2*y, a = b\n",
               "der x = m[0][0]\nder y = m[1, 0]*x + m[1][1]\n")
    assert s.lets["m"] == sympy.ImmutableMatrix([[2 * y, y], [b, 1]])
    assert dynamics(s) == {"x": "2*y", "y": "b*x + 1"}


def test_a_parameter_in_a_computed_constant_keeps_the_replacements_domain():
    """inverse([[a, 0], [0, 2]]) is computed (1/a): at a = b it is 1/b; at a = sqrt(b) it is 1/sqrt(b),
    and the text keeps sqrt(b) beside it (0*sqrt(b)), so it stays undefined for b < 0 as written."""
    s = system("let W = inverse([[a, 0], [0, 2]])\nlet V = W with a = b\nlet R = W with a = sqrt(b)\n",
               "der x = V[0][0]*x\nder y = R[0][0]*y\n")
    text = dynamics(s)
    assert text["x"] == "1/b*x"
    assert text["y"].endswith(" + 0*sqrt(b))*y")
    value = sympy.parse_expr(text["y"].replace("^", "**"), {"b": b, "y": y})
    assert sympy.simplify(value - y / sympy.sqrt(b)) == 0
    read_system(s.canonical())  # the kernel reads it


def test_the_plants_lets_at_other_arguments(tmp_path):
    """The arm's H11 at theta3 = q is the plant's formula with q for theta3, as written in the plant."""
    text = (f'system s\nuse "{PLANT}"\nparameter q = 1/3\nlet H11q = H11 with theta3 = q\n'
            "output y = H11q*theta1\n")
    s = parse(text, str(tmp_path / "s.sys"))
    assert dict(s.canonical()["outputs"])["y"] == \
        "(m1*lc1^2 + I1 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(q)) + I2)*theta1"
    # m = l = 1, lc = 1/2, I = 1/12: H11 = 5/3 + cos(theta3), here at theta3 = q = 1/3
    value = s.lets["H11q"].xreplace(s.parameter_values())
    assert sympy.simplify(value - (sympy.Rational(5, 3) + sympy.cos(sympy.Rational(1, 3)))) == 0


# ------------------------------------------------------------------------------------------- errors


@pytest.mark.parametrize(("line", "column", "message"), [
    ("let g = hh with x = 1", 9, "unknown name 'hh'"),
    ("let g = f with x = zz", 20, "unknown name 'zz'"),
    ("let g = f with z = 1", 16, "unknown state or parameter 'z'"),
    ("let g = f with u = 1", 16, "'u' is an input, not a state or a parameter"),
    ("let g = f with f = 1", 16, "'f' is a let, not a state or a parameter"),
    ("let g = f with a = x", 20,
     "parameter 'a' can be replaced only by an expression of parameters and numbers, not of a state 'x'"),
    ("let g = f with x = 1, x = 2", 23, "'x' is replaced twice"),
    ("let g = f with x = [1, 2]", 20, "'x' must be replaced by a scalar, not a vector of length 2"),
    ("let g = f with x = 0", 9,
     "let 'g' is undefined with x = 0 (division by zero or a root of a negative number?)"),
    ("let k = sqrt(x) with x = -1", 9,
     "let 'k' is undefined with x = -1 (division by zero or a root of a negative number?)"),
    ("let g = g with x = 1", 9, "let 'g' cannot use itself: a let uses only the lets above it"),
    ("let f = f with x = y", 5, "duplicate name 'f': already declared as a let at line 6"),
    ("let g = f with x = 1 with y = 2", 22,
     "a let has one 'with': list every replacement after it, as in 'with x = a, y = b'"),
    ("der x = f with x = y", 11,
     "'with' replaces names only in a let: write 'let NAME = expr with x = a' and use NAME here"),
    ("let g = f with", 15, "unexpected end of line; expected a name"),
])
def test_errors_point_at_the_fault(line, column, message):
    with pytest.raises(InputError) as info:
        parse(BASE + line + "\nder x = y\nder y = x\n", "bad.sys")
    assert (info.value.line, info.value.column) == (7, column)
    assert info.value.message == message or info.value.message.startswith(message + ";")


def test_an_error_in_a_substitution_in_a_plant_is_at_the_plants_line(tmp_path, capfd):
    (tmp_path / "p.plant").write_text("state x\nlet f = x^2\nlet g = f with x = zz\nder x = -x\n",
                                      encoding="utf-8")
    (tmp_path / "s.sys").write_text('system s\nuse "p.plant"\n', encoding="utf-8")
    proc = run_here(capfd, "check", "s.sys", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().endswith("p.plant:3:20: unknown name 'zz'")
