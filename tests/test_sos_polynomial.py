"""``certificate sos with p = …`` end to end (issue 25, must-show 3): the facts are closed forms checked by
sympy, not the generator's numbers; the certificates are re-read by a second method (sympy's expansion of
zᵀQz + Σ σᵢ·gᵢ and numpy's eigenvalues)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy
from helpers import ROOT, only, run_here

from certify.dsl import parse
from certify.errors import InputError

x, y = sympy.symbols("x y", real=True)
HEAD = "system s\nvariable x, y\nregion unit: x in [-1, 1]\nregion square: x in [-1, 1], y in [-1, 1]\n"


def _sympy(text: str) -> sympy.Expr:
    return sympy.sympify(text.replace("^", "**"), locals={"x": x, "y": y})


def _second_method(line: str) -> None:
    """The generator's certificate for ``line``: zᵀQz + Σ σᵢ·(xᵢ − loᵢ)(hiᵢ − xᵢ) = p by sympy, and every
    Gram matrix ⪰ 0 by numpy (to 1e-12)."""
    from certify.generators import GENERATORS

    system = parse(HEAD + line + "\n", "s.sys")
    generated = GENERATORS["sos"](system, system.certificates[0])
    inst = json.loads(json.dumps(generated.certificate))["instantiation"]

    def form(g: dict) -> sympy.Expr:
        z = sympy.Matrix([x ** m[0] * y ** m[1] for m in g["basis"]])
        q = sympy.Matrix([[sympy.Rational(e) for e in row] for row in g["gram"]])
        assert np.linalg.eigvalsh(np.array(q, dtype=float)).min() > -1e-12
        return (z.T * q * z)[0]

    boxes = {"unit": [(x + 1) * (1 - x)], "square": [(x + 1) * (1 - x), (y + 1) * (1 - y)]}
    boxes = boxes.get(inst["region"], [])
    total = form(inst["sos"]) + sum(form(s) * g for s, g in zip(inst["multipliers"], boxes, strict=True))
    assert sympy.expand(total - _sympy(inst["p"])) == 0


def _check(line: str) -> object:
    return only(HEAD + line + "\n")


def test_shifted_square_is_verified() -> None:
    p = "x^4 + y^4 - 2*x^2*y^2 + 1"
    assert sympy.expand((x**2 - y**2) ** 2 + 1 - _sympy(p)) == 0  # the closed form: a sum of squares
    line = f"certificate sos with p = {p}"
    cert = _check(line)
    assert cert.verdict == "verified", cert.obligations  # type: ignore[attr-defined]
    assert cert.conclusion == "p ≥ 0 for every (x, y)"  # type: ignore[attr-defined]
    _second_method(line)


def test_the_sumofsquares_py_readme_example_is_verified() -> None:
    """SumOfSquares.py's README: 2x⁴ + 2x³y − x²y² + 5y⁴, which is (2x² − 3y² + xy)²/2 + (y² + 3xy)²/2
    (Parrilo 2000, Example 3.5)."""
    p = "2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4"
    closed = ((2 * x**2 - 3 * y**2 + x * y) ** 2 + (y**2 + 3 * x * y) ** 2) / 2
    assert sympy.expand(closed - _sympy(p)) == 0
    line = f"certificate sos with p = {p}"
    assert _check(line).verdict == "verified"  # type: ignore[attr-defined]
    _second_method(line)


def test_motzkin_is_inconclusive_not_rejected() -> None:
    """x⁴y² + x²y⁴ − 3x²y² + 1 ≥ 0 (AM–GM on x⁴y², x²y⁴, 1) but is no sum of squares (Motzkin 1967)."""
    cert = _check("certificate sos with p = x^4*y^2 + x^2*y^4 - 3*x^2*y^2 + 1")
    assert cert.verdict == "inconclusive", cert.obligations  # type: ignore[attr-defined]


def test_one_minus_x_squared_is_nonnegative_on_the_box_and_not_proved_globally() -> None:
    """1 − x² = 1·(x + 1)(1 − x) on [−1, 1]; at x = 2 it is −3, so no certificate of global nonnegativity
    exists."""
    line = 'certificate sos with p = 1 - x^2, region = "unit"'
    cert = _check(line)
    assert cert.verdict == "verified", cert.obligations  # type: ignore[attr-defined]
    assert "with x in [-1, 1] (region 'unit')" in cert.statement  # type: ignore[attr-defined]
    _second_method(line)
    assert _check("certificate sos with p = 1 - x^2").verdict == "inconclusive"  # type: ignore[attr-defined]


def test_xy_plus_one_on_the_square_and_a_false_claim_below_it() -> None:
    """xy + 1 = (x + y)²/2 + (1 − x²)/2 + (1 − y²)/2 ≥ 0 on [−1, 1]², with equality at (1, −1); so
    xy + 9/10 is −1/10 there: false, and not verified."""
    closed = (x + y) ** 2 / 2 + (1 - x**2) / 2 + (1 - y**2) / 2
    assert sympy.expand(closed - (x * y + 1)) == 0
    line = 'certificate sos with p = x*y + 1, region = "square"'
    assert _check(line).verdict == "verified"  # type: ignore[attr-defined]
    _second_method(line)
    false = _check('certificate sos with p = x*y + 9/10, region = "square"')
    assert false.verdict == "inconclusive"  # type: ignore[attr-defined]


def test_odd_degree_is_inconclusive_before_any_sdp() -> None:
    cert = _check("certificate sos with p = x^3 + 1")
    assert cert.verdict == "inconclusive" and "odd degree 3" in str(cert.obligations)  # type: ignore


@pytest.mark.parametrize(("text", "words"), [
    ("system s\nstate s\nder s = -s\ncertificate sos with p = s^2\n", "declares none"),
    (HEAD + "certificate kalman\n", "kalman is about the dynamics, but the system has no states"),
    (HEAD + "certificate sos with p = sin(x)\n", "p must be a polynomial with rational coefficients"),
    (HEAD + "state s\nder s = -s\ncertificate sos with p = s^2 + x^2\n", "but it uses 's'"),
    (HEAD + "state s\nder s = -s\ncertificate lyapunov_identity with V = s^2 + x^2\n",
     "option V uses the variable 'x'"),
    (HEAD + 'certificate sos with p = x^2, region = "wide"\n', "unknown region 'wide'"),
    ("system s\nvariable x\nstate s\nder s = -s\nequilibrium o: s = 0\ncertificate sos at o with p = x^2\n",
     "without 'at'"),
    (HEAD + "state s\nder s = -s\nregion r: s in [0, 1]\ncertificate sos with p = x^2, region = \"r\"\n",
     "must bound variables only"),
])
def test_bad_requests_are_input_errors(text: str, words: str) -> None:
    from certify.generators import validate

    with pytest.raises(InputError) as info:
        validate(parse(text, "s.sys"))
    assert words in str(info.value)


def test_a_variable_has_no_dynamics() -> None:
    with pytest.raises(InputError) as info:
        parse(HEAD + "state s\nder s = x\n", "s.sys")
    assert "'x' is a variable" in str(info.value)
    with pytest.raises(InputError) as info:
        parse("system s\n", "s.sys")
    assert "variable x, y" in str(info.value)


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.sys"
    path.write_text(HEAD + "certificate kalman\n")
    out = run_here(capfd, "check", str(path), "--no-reports", "--proofs", str(tmp_path), cwd=tmp_path)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{path}:5:13: "), lines


def test_systems_without_variables_keep_their_canonical_form() -> None:
    """No 'variables' key unless there are variables: every other system's hash is unchanged."""
    system = parse((ROOT / "systems" / "cubic_roa.sys").read_text(), "cubic_roa.sys")
    assert "variables" not in system.canonical()
    canonical = parse(HEAD, "s.sys").canonical()
    assert canonical["variables"] == ["x", "y"] and canonical["states"] == []
