"""The ``newton`` line: fast states computed by the Newton flow ε ż = −(∂h/∂z)⁻¹ h(x, z).

Expected Newton steps are derived by hand below (J, its inverse, the step), never copied from the code's
output. The canonical text is checked by parsing it back as an ordinary ``der`` line, so what the kernel
reads is the same function as the hand formula.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
import sympy
from helpers import ROOT

from certify.dsl import load, parse
from certify.errors import InputError
from certify.kernel.schema import read_system

x, u, z1, z2, a, b = (sympy.Symbol(n, real=True) for n in ("x", "u", "z1", "z2", "a", "b"))

#: Example 1 of seed 001 with its control law as a newton line (six lines).
EXAMPLE_1 = """system s
perturbation eps
state x
fast u
der x = u + (1 + u^4)*x
newton u: u + (2 + u^4)*x
"""
#: h = (z1^2 - x, z1*z2 - 1): J = [[2*z1, 0], [z2, z1]], det J = 2*z1^2,
#: J^-1 = [[z1, 0], [-z2, 2*z1]]/(2*z1^2), so -J^-1 h = (-(z1^2 - x)/(2*z1),
#: -(-z2*(z1^2 - x) + 2*z1*(z1*z2 - 1))/(2*z1^2)) = (-(z1^2 - x)/(2*z1), -(z1^2*z2 + x*z2 - 2*z1)/(2*z1^2)).
TWO = """system s
perturbation eps
state x
fast z1, z2
der x = -x + z2
newton [z1, z2]: [z1^2 - x, z1*z2 - 1]
"""
HAND_TWO = [-(z1**2 - x) / (2 * z1), -(z1**2 * z2 + x * z2 - 2 * z1) / (2 * z1**2)]


def same(e1: sympy.Expr, e2: sympy.Expr) -> bool:
    return sympy.simplify(e1 - e2) == 0


def reread(system, states: list[str]) -> list[sympy.Expr]:
    """The canonical dynamics of ``states`` parsed back as ordinary ``der`` lines."""
    texts = dict(system.canonical()["dynamics"])
    names = ", ".join(s.name for s in system.states)
    text = f"system r\nstate {names}\n" + "".join(f"der {s.name} = {texts.get(s.name, '0')}\n"
                                                    for s in system.states)
    again = parse(text, "r.sys")
    return [again.dynamics[[s.name for s in again.states].index(n)] for n in states]


def test_example_1_gives_the_seeds_newton_step():
    s = parse(EXAMPLE_1, "s.sys")
    # h = u + (2 + u^4)x, dh/du = 1 + 4u^3x, so eps*u' = -(u + (2 + u^4)x)/(1 + 4u^3x).
    hand = -(u + (2 + u**4) * x) / (1 + 4 * u**3 * x)
    assert s.fast == [u]
    assert same(s.dynamics[1], hand)
    assert same(reread(s, ["u"])[0], hand)
    (block,) = s.newton
    assert block.states == (u,)
    assert same(block.residual[0], u + (2 + u**4) * x)
    assert same(block.determinant, 1 + 4 * u**3 * x)
    assert (block.loc.line, block.loc.column) == (6, 1)
    assert block.estimates is None  # h(x, u = x) = x + (2 + x^4)x is not 0


def test_example_1_file_is_the_same_system_as_its_der_form():
    s = load(ROOT / "systems" / "implicit_scalar.sys")
    assert [blk.states for blk in s.newton] == [(u,)]
    assert same(s.dynamics[1], -(u + (2 + u**4) * x) / (1 + 4 * u**3 * x))
    assert read_system(s.canonical()).fast == ("u",)


def test_a_two_dimensional_residual_gives_the_hand_derived_flow():
    s = parse(TWO, "s.sys")
    assert all(same(got, want) for got, want in zip(s.dynamics[1:], HAND_TWO, strict=True))
    assert all(same(got, want) for got, want in zip(reread(s, ["z1", "z2"]), HAND_TWO, strict=True))
    (block,) = s.newton
    assert block.states == (z1, z2)
    assert same(block.determinant, 2 * z1**2)
    assert block.estimates is None
    assert read_system(s.canonical()).fast == ("z1", "z2")


def test_the_canonical_step_keeps_the_singular_manifold_as_a_denominator():
    # Written as the cofactor formula, not cancelled: the text divides by det J.
    text = dict(parse(TWO, "s.sys").canonical()["dynamics"])["z1"]
    assert "/" in text and "z1" in text.rsplit("/", 1)[1]


def test_fast_states_estimating_slow_ones_are_found():
    # h = (z1^3 - a^3, z2 + z1 - b - a) vanishes at z = (a, b): z1, z2 estimate a, b.
    s = parse("system s\nperturbation eps\nstate a, b\nfast z1, z2\nder a = -a + z1\nder b = -b + z2\n"
              "newton [z1, z2]: [z1^3 - a^3, z2 + z1 - b - a]\n", "s.sys")
    assert s.newton[0].estimates == (a, b)
    # Paired in order, (b, a) would be needed here: not one-to-one in order, so none.
    s = parse("system s\nperturbation eps\nstate a, b\nfast z1, z2\nder a = -a\nder b = -b\n"
              "newton [z1, z2]: [z1 - b, z2 - a]\n", "s.sys")
    assert s.newton[0].estimates is None


SP = "system s\nperturbation eps\nstate x\nfast u, w\nder x = -x\n"  # five lines
MISTAKES = [
    # (file text, line, column, what the message says)
    (SP + "der w = -w\nnewton x: x\nder u = -u\n", 7, 8,
     "'x' is not a fast state: a newton line gives eps*der x, so declare it with 'fast x'"),
    (SP + "der w = -w\nnewton v: v\n", 7, 8, "unknown state 'v'"),
    (SP + "der w = -w\nnewton u: u - x\nder u = -u\n", 8, 5,
     "state 'u' has both a 'der' and a 'newton' line ('newton' at line 7)"),
    (SP + "der u = -u\nnewton [u, w]: [u - x, w]\n", 7, 9,
     "state 'u' has both a 'der' and a 'newton' line ('der' at line 6)"),
    (SP + "newton u: u - x\nnewton u: u\nder w = -w\n", 7, 8, "duplicate 'newton' for state 'u'"),
    (SP + "newton [u, w]: u - x\n", 6, 16, "newton for 2 states needs a residual of 2 entries (a vector "
                                           "of length 2), not a scalar"),
    (SP + "newton u: [u - x, u]\nder w = -w\n", 6, 11,
     "newton for 1 state needs a residual of 1 entry (a scalar), not a vector of length 2"),
    (SP + "newton [u, u]: [u, u]\n", 6, 12, "'u' is listed twice"),
    (SP + "der w = -w\nnewton u: x^2\n", 7, 11,
     "the Jacobian of the newton residual by u is singular everywhere (its determinant is identically 0)"),
    (SP + "newton [u, w]: [u + w - x, 2*u + 2*w]\n", 6, 16, "by u, w is singular everywhere"),
    # det J = 1 - (sin(x)^2 + cos(x)^2), zero only by the identity.
    (SP + "newton [u, w]: [u + w, (sin(x)^2 + cos(x)^2)*u + w]\n", 6, 16, "is singular everywhere"),
    (SP + "der w = -w\nnewton u: u/eps\n", 7, 13, "the newton residual cannot use the perturbation 'eps'"),
    (SP + "der w = -w\n", 4, 6, "state 'u' has no 'der u = ...' equation or 'newton u: h'"),
]


@pytest.mark.parametrize(("text", "line", "column", "advice"), MISTAKES, ids=[m[3][:40] for m in MISTAKES])
def test_mistakes_point_at_their_token(text, line, column, advice):
    with pytest.raises(InputError) as info:
        parse(text, "bad.sys")
    exc = info.value
    assert "\n" not in str(exc)
    assert (exc.file, exc.line, exc.column) == ("bad.sys", line, column), str(exc)
    assert advice in exc.message, str(exc)


def test_newton_is_a_reserved_word():
    with pytest.raises(InputError) as info:
        parse("system s\nstate newton\nder newton = -newton\n", "bad.sys")
    assert (info.value.line, info.value.column) == (2, 7)


def test_the_cli_says_it_in_one_line_and_exits_2(tmp_path):
    path = tmp_path / "bad.sys"
    path.write_text(SP + "newton [u, w]: [u + w - x, 2*u + 2*w]\n")
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "check", str(path), "--proofs",
                           str(tmp_path / "proofs")], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"{path}:6:16: the Jacobian of the newton residual by u, w is singular everywhere (its determinant "
        "is identically 0): the Newton step is undefined"]
    assert "Traceback" not in proc.stderr
