"""Zero-eigenvalue linearizations and a rational right-hand side in ``sos_lyapunov`` (issue 23, must-show 2).

With an eigenvalue 0 no V has V̇ ≤ −ε‖z‖² (V̇ is at least quartic along its eigenvector), so the
certificates bound V̇ ≤ −ε·Σᵢ zᵢ^(2kᵢ). Every V̇ below is derived by hand and recomputed here with sympy
alone; every committed proof is re-checked by the kernel; the tampered ones are rejected at the obligation
that fails, and an unstable system with a zero linearization never verifies.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest
import sympy
from helpers import PROOFS, assert_rejected, assert_verified, inst, only, reason, tamper

x, y, x1, x2, x3 = sympy.symbols("x y x1 x2 x3")
#: SOSTOOLS' published V for sosdemo2 (User's Guide, Section 4.2): 5.5489 x1² + 4.1068 x2² + 1.7945 x3².
A, B, C = sympy.Rational("5.5489"), sympy.Rational("4.1068"), sympy.Rational("1.7945")
V_PUBLISHED = A * x1**2 + B * x2**2 + C * x3**2
#: sosdemo2s (the guide's system (4.2)), and sosdemo2 (sosdemo2.m): the same field multiplied by x3² + 1.
F_RATIONAL = [-x1**3 - x1 * x3**2, -x2 - x1**2 * x2, -x3 + 3 * x1**2 * x3 - 3 * x3 / (x3**2 + 1)]
F_POLY = [(-x1**3 - x1 * x3**2) * (x3**2 + 1), (-x2 - x1**2 * x2) * (x3**2 + 1),
          (-x3 + 3 * x1**2 * x3) * (x3**2 + 1) - 3 * x3]


def _vdot(v: sympy.Expr, f: list[sympy.Expr], xs: list[sympy.Symbol]) -> sympy.Expr:
    return sympy.expand(sum(sympy.diff(v, s) * fi for s, fi in zip(xs, f, strict=True)))


def _doc(system: str, name: str) -> dict[str, Any]:
    """The committed proof of ``system`` with its one certificate ``name``."""
    doc = json.loads((PROOFS / f"{system}.cert.json").read_text())
    doc["certificates"] = [c for c in doc["certificates"] if c["name"] == name]
    assert len(doc["certificates"]) == 1
    return doc  # type: ignore[no-any-return]


def test_hand_derivations() -> None:
    # x' = −x³ − y², y' = xy − y³: V = x² + y² has V̇ = −2x⁴ − 2xy² + 2xy² − 2y⁴, the Jacobian at 0 is 0.
    f1 = [-x**3 - y**2, x * y - y**3]
    assert _vdot(x**2 + y**2, f1, [x, y]) == -2 * x**4 - 2 * y**4
    assert sympy.Matrix(f1).jacobian([x, y]).subs({x: 0, y: 0}) == sympy.zeros(2, 2)
    # x' = −x − 1.5x²y³, y' = −y³ + 0.5x³y²: V = x² + 3y² has V̇ = −2x² − 3x³y³ − 6y⁴ + 3x³y³.
    f2 = [-x - sympy.Rational(3, 2) * x**2 * y**3, -y**3 + sympy.Rational(1, 2) * x**3 * y**2]
    assert _vdot(x**2 + 3 * y**2, f2, [x, y]) == -2 * x**2 - 6 * y**4
    assert sympy.Matrix(f2).jacobian([x, y]).subs({x: 0, y: 0}) == sympy.diag(-1, 0)
    # sosdemo2 with the published V: −V̇ = (x3² + 1)(2A x1⁴ + (2A − 6C) x1²x3² + 2B x2²(1 + x1²) + 2C x3²)
    # + 6C x3², every term ≥ 0 since 2A − 6C = 0.3308 > 0; along x1 alone it is 2A x1⁴ (quartic), along
    # x2 alone 2B x2² (quadratic): so k = (2, 1, 1), and no single power bounds it on the whole space.
    minus = (x3**2 + 1) * (2 * A * x1**4 + (2 * A - 6 * C) * x1**2 * x3**2 + 2 * B * x2**2 * (1 + x1**2)
                           + 2 * C * x3**2) + 6 * C * x3**2
    assert sympy.expand(-_vdot(V_PUBLISHED, F_POLY, [x1, x2, x3]) - minus) == 0 and 2 * A - 6 * C > 0
    assert sympy.Matrix(F_POLY).jacobian([x1, x2, x3]).subs({x1: 0, x2: 0, x3: 0}) == sympy.diag(0, -1, -4)
    # sosdemo2s: (x3² + 1)·f is sosdemo2's f, so (x3² + 1)·V̇ is sosdemo2's V̇.
    assert all(sympy.cancel((x3**2 + 1) * r - p) == 0 for r, p in zip(F_RATIONAL, F_POLY, strict=True))
    rational = _vdot(V_PUBLISHED, F_RATIONAL, [x1, x2, x3])
    assert sympy.simplify((x3**2 + 1) * rational - _vdot(V_PUBLISHED, F_POLY, [x1, x2, x3])) == 0


@pytest.mark.parametrize(("system", "name", "v", "ks"), [
    ("sos_degenerate", "searched", None, [2, 2]),
    ("sos_degenerate", "given", x**2 + y**2, [2, 2]),
    ("sos_degenerate_mixed", "searched", None, [1, 2]),
    ("sos_degenerate_mixed", "given", x**2 + 3 * y**2, [1, 2]),
    ("sosdemo2", "searched", None, [2, 1, 1]),
    ("sosdemo2", "published", V_PUBLISHED, [2, 1, 1]),
    ("sosdemo2s", "searched", None, [2, 1, 1]),
    ("sosdemo2s", "published", V_PUBLISHED, [2, 1, 1]),
])
def test_committed_proofs_verify(system: str, name: str, v: sympy.Expr | None, ks: list[int]) -> None:
    doc = _doc(system, name)
    assert_verified(doc)
    cert = doc["certificates"][0]
    assert cert["theorem"]["name"] == "Lyapunov direct method (global, polynomial bounds)"
    # the exponents the hand derivations above need: quartic along the zero-eigenvalue direction
    assert inst(doc)["exponents"]["decrease"] == ks
    if v is not None:
        assert sympy.expand(sympy.sympify(inst(doc)["V"].replace("^", "**")) - v) == 0
    if system == "sos_degenerate_mixed" and v is None:  # V̇'s x³y³ terms cancel only for V ∝ x² + 3y²
        searched = sympy.Poly(sympy.sympify(inst(doc)["V"].replace("^", "**")), x, y)
        assert searched.coeff_monomial(y**2) == 3 * searched.coeff_monomial(x**2)
    denominator = inst(doc)["denominator"]
    assert (denominator is None) == (system != "sosdemo2s")
    if denominator is not None:  # d = x3² + 1 and d − δ a sum of squares with δ > 0
        assert sympy.expand(sympy.sympify(denominator["d"].replace("^", "**")) - (x3**2 + 1)) == 0
        assert 0 < sympy.Rational(denominator["delta"]) <= 1


def test_statement_names_the_bounds_and_the_cleared_denominator() -> None:
    from certify.kernel import verify_document

    (cert,) = verify_document(_doc("sosdemo2s", "published")).certificates
    assert "k = (2, 1, 1)" in cert.statement and "V̇ ≤ −ε·φ_k" in cert.statement, cert.statement
    assert "defined at every state" in cert.statement and "d = 1 + x3^2" in cert.statement, cert.statement


def test_a_tampered_exponent_is_rejected() -> None:
    # k = (1, 1): −V̇ − ε(x² + y²) is not −V̇ − ε(x⁴ + y⁴), so the Gram identity fails.
    doc = tamper(_doc("sos_degenerate", "given"),
                 lambda d: inst(d)["exponents"].update(decrease=[1, 1]))
    assert_rejected(doc, "V_decreasing", "ε·Σᵢ zᵢ^(2kᵢ) (k = (1, 1))", "≠ 0")
    # an honest k = 1 with V̇ = −2x⁴ − 2y⁴ exactly would need 2x⁴ + 2y⁴ − ε(x² + y²) = zᵀQz, whose
    # coefficient of x² is −ε: over a basis holding x (the only monomial whose square is x²) it is Q's
    # diagonal entry there, < 0, so Q is not ⪰ 0; the certificate written so is rejected
    eps = sympy.Rational(1, 1000)
    honest = tamper(doc, lambda d: inst(d).update(decrease={
        "basis": [[1, 0], [0, 1], [2, 0], [0, 2]],
        "gram": [[str(-eps), "0", "0", "0"], ["0", str(-eps), "0", "0"], ["0", "0", "2", "0"],
                 ["0", "0", "0", "2"]]}))
    assert_rejected(honest, "V_decreasing", "not positive semidefinite")


def test_a_tampered_denominator_certificate_is_rejected() -> None:
    doc = _doc("sosdemo2s", "published")
    # δ = 2: d − δ = x3² − 1 is no sum of squares (its Gram identity over {1, x3} fails as written)
    bad = tamper(doc, lambda d: inst(d)["denominator"].update(delta="2"))
    assert_rejected(bad, "denominator_positive", "denominator", "d − δ", "≠ 0")
    # the identity kept, but a Gram matrix that is not ⪰ 0: x3² − 1 = [1, x3]ᵀ diag(−1, 1) [1, x3]
    bad = tamper(doc, lambda d: inst(d)["denominator"].update(delta="2", sos={
        "basis": [[0, 0, 0], [0, 0, 1]], "gram": [["-1", "0"], ["0", "1"]]}))
    assert_rejected(bad, "denominator_positive", "not positive semidefinite")
    bad = tamper(doc, lambda d: inst(d)["denominator"].update(delta="0"))
    assert_rejected(bad, "denominator_positive", "delta = 0 is not > 0")
    # no denominator cleared: the rational f_cl is refused, as before
    bad = tamper(doc, lambda d: inst(d).update(denominator=None))
    assert_rejected(bad, "polynomial", "f_cl,x3 is not a polynomial")
    # a d that does not clear 1/(x3² + 1): (x3² + 2)·f_cl,x3 is no polynomial
    bad = tamper(doc, lambda d: inst(d)["denominator"].update(d="x3^2 + 2"))
    assert_rejected(bad, "polynomial", "f_cl,x3 is not a polynomial", "once multiplied by d")


def test_a_denominator_that_vanishes_is_not_cleared() -> None:
    # x' = −x³(y − 1)/(y − 1) − y² is undefined on y = 1, though the quotient cancels to a polynomial:
    # d = y² + 1 does not vanish there, and y − 1 divides no power of it
    doc = copy.deepcopy(_doc("sos_degenerate", "given"))
    doc["system"]["dynamics"][0] = ["x", "-x^3*(y - 1)/(y - 1) - y^2"]
    bad = tamper(doc, lambda d: inst(d).update(denominator={
        "d": "y^2 + 1", "delta": "1", "sos": {"basis": [[0, 1]], "gram": [["1"]]}}))
    assert_rejected(bad, "polynomial", "f_cl,x is not a polynomial")


UNSTABLE = """system cubic_unstable
state x, y
der x = x^3
der y = -y^3
equilibrium origin: x = 0, y = 0
"""


def test_unstable_with_a_zero_linearization_never_verifies() -> None:
    # x' = x³ leaves every neighbourhood of 0 (x(t) = x0/√(1 − 2x0²t) blows up): not stable
    t, x0 = sympy.symbols("t x0", positive=True)
    sol = x0 / sympy.sqrt(1 - 2 * x0**2 * t)
    assert sympy.simplify(sympy.diff(sol, t) - sol**3) == 0
    for line in ("certificate sos_lyapunov at origin",
                 "certificate sos_lyapunov at origin with V = x^2 + y^2",
                 "certificate sos_lyapunov at origin with degree = 4"):
        cert = only(UNSTABLE + line + "\n")
        assert cert.verdict != "verified", reason(cert)
    # a forged certificate: V = x² + y² has V̇ = 2x⁴ − 2y⁴; −V̇ − ε(x⁴ + y⁴) = −(2 + ε)x⁴ + (2 − ε)y⁴
    # equals zᵀQz for z = (x², y²) and Q = diag(−(2 + ε), 2 − ε), which is not ⪰ 0
    doc = tamper(_doc("sos_degenerate", "given"), lambda d: d["system"].update(
        dynamics=[["x", "x^3"], ["y", "-y^3"]]))
    bad = tamper(doc, lambda d: inst(d).update(decrease={
        "basis": [[2, 0], [0, 2]], "gram": [["-2001/1000", "0"], ["0", "1999/1000"]]}))
    assert_rejected(bad, "V_decreasing", "not positive semidefinite")


# ---- region_of_attraction with the same bounds, written by hand --------------------------------------
# x' = −x³ + x⁵, y' = −y³: the Jacobian is 0 and x = ±1 are equilibria, so the region of attraction is
# |x| < 1 (x' = −x³(1 − x²)). V = x² + y²: V̇ = −2x⁴ + 2x⁶ − 2y⁴. With σ = 2x⁴ and c = 1/2,
# −V̇ − ε(x⁴ + y⁴) − σ(c − V) = (2 − ε − 2c)x⁴ + (2 − ε)y⁴ + 2x⁴y², a diagonal Gram matrix over
# (x², y², x²y); V − ε(x² + y²) = (1 − ε)(x² + y²). At c = 1 the x⁴ entry is −ε < 0: {V ≤ 1} holds x = ±1.
EPS = sympy.Rational(1, 1000)


def _roa(level: str, x4: sympy.Rational) -> dict[str, Any]:
    def diag(*entries: sympy.Rational) -> list[list[str]]:
        return [[str(e) if i == j else "0" for j in range(len(entries))] for i, e in enumerate(entries)]

    doc = copy.deepcopy(_doc("sos_degenerate", "given"))
    doc["system"]["dynamics"] = [["x", "-x^3 + x^5"], ["y", "-y^3"]]
    doc["certificates"][0].update(kind="region_of_attraction", theorem={
        "name": "Lyapunov sublevel-set estimate of the region of attraction (polynomial bounds)",
        "citation": "Khalil, Nonlinear Systems, §8.2"},
        claims={"V": "x^2 + y^2", "level": level, "degree": 2},
        obligations=[{"name": o, "method": "exact", "hint": {}} for o in (
            "equilibrium", "polynomial", "denominator_positive", "V_positive", "multiplier_sos",
            "level_decrease")])
    inst(doc).update(level=level, multiplier={"basis": [[2, 0]], "gram": [["2"]]},
                     positivity={"basis": [[1, 0], [0, 1]], "gram": diag(1 - EPS, 1 - EPS)},
                     decrease={"basis": [[2, 0], [0, 2], [2, 1]], "gram": diag(x4, 2 - EPS, 2)})
    return tamper(doc, lambda d: None)


def test_region_of_attraction_with_quartic_bounds() -> None:
    vdot = _vdot(x**2 + y**2, [-x**3 + x**5, -y**3], [x, y])
    c = sympy.Rational(1, 2)
    target = -vdot - EPS * (x**4 + y**4) - 2 * x**4 * (c - x**2 - y**2)
    assert sympy.expand(target - ((2 - EPS - 2 * c) * x**4 + (2 - EPS) * y**4 + 2 * x**4 * y**2)) == 0
    assert_verified(_roa("1/2", 1 - EPS))
    # c = 1: the identity holds with x⁴ entry −ε, which is no Gram matrix; {V ≤ 1} contains x = 1
    assert all(-s**3 + s**5 == 0 for s in (1, -1))  # x = ±1 are equilibria, at V = 1
    assert_rejected(_roa("1", -EPS), "level_decrease", "not positive semidefinite")
    assert_rejected(_roa("1", 1 - EPS), "level_decrease", "≠ 0")


# ---- the non-strict route: −V̇ ≥ ε·φ over some states only, and an invariance identity -----------------
# The damped Duffing oscillator x' = y, y' = −x − x³ − y with its energy V = x²/2 + x⁴/4 + y²/2:
# V̇ = xy + x³y − xy − x³y − y² = −y², so V̇ ≤ −εy² (k = (0, 1)) but not negative definite. On {y = 0},
# y' = −x − x³, and with the multiplier p = −x: p·y' = x² + x⁴, so x² + x⁴ − εx² = (1 − ε)x² + x⁴ is
# a sum of squares: a solution staying in {V̇ = 0} has y' = 0, hence x = 0 (LaSalle).
LASALLE = "LaSalle invariance principle (sums of squares)"


def _lasalle(dynamics: list[list[str]], v: str, positivity: dict, decrease: dict, multipliers: list[str],
             invariance: dict) -> dict[str, Any]:
    doc = copy.deepcopy(_doc("sos_degenerate", "given"))
    doc["system"]["dynamics"] = dynamics
    cert = doc["certificates"][0]
    cert.update(theorem={"name": LASALLE, "citation": "Khalil, Nonlinear Systems, Corollary 4.2"},
                claims={"V": v, "degree": 4, "globally_asymptotically_stable": True})
    cert["obligations"].append({"name": "invariant_set", "method": "exact", "hint": {}})
    inst(doc).update(V=v, exponents={"positivity": [1, 1], "decrease": [0, 1]}, denominator=None,
                     positivity=positivity, decrease=decrease,
                     invariant_set={"multipliers": multipliers, "sos": invariance})
    return tamper(doc, lambda d: None)


def _diag(basis: list[list[int]], *entries: sympy.Rational) -> dict[str, Any]:
    return {"basis": basis, "gram": [[str(e) if i == j else "0" for j in range(len(entries))]
                                     for i, e in enumerate(entries)]}


def test_lasalle_with_sums_of_squares() -> None:
    v = x**2 / 2 + x**4 / 4 + y**2 / 2
    f = [y, -x - x**3 - y]
    assert _vdot(v, f, [x, y]) == -(y**2)
    assert sympy.expand(-x * f[1].subs(y, 0)) == x**2 + x**4
    doc = _lasalle([["x", "y"], ["y", "-x - x^3 - y"]], "x^2/2 + x^4/4 + y^2/2",
                   _diag([[1, 0], [0, 1], [2, 0]], sympy.Rational(1, 2) - EPS, sympy.Rational(1, 2) - EPS,
                         sympy.Rational(1, 4)),
                   _diag([[0, 1]], 1 - EPS), ["-x"], _diag([[1, 0], [2, 0]], 1 - EPS, 1))
    assert_verified(doc)
    # the strict theorem does not allow k = 0 (V̇ would not be negative definite)
    def strict_theorem(d: dict[str, Any]) -> None:
        cert = d["certificates"][0]
        cert["theorem"]["name"] = "Lyapunov direct method (global, polynomial bounds)"
        cert["obligations"].pop()
        del cert["instantiation"]["invariant_set"]

    strict = tamper(doc, strict_theorem)
    from certify.kernel import verify_document

    verdict = verify_document(strict)
    assert verdict.verdict != "verified" and "not in [1, 500]" in json.dumps(verdict.to_dict(),
                                                                            ensure_ascii=False)


def test_lasalle_refuses_a_line_of_equilibria() -> None:
    # x' = 0, y' = −y: every (x, 0) is an equilibrium, so the origin is not asymptotically stable, though
    # V = x² + y² has V̇ = −2y² ≤ 0. On {y = 0} every f_cl,y vanishes: p·0 − εx² = −εx² is no SOS.
    assert _vdot(x**2 + y**2, [sympy.Integer(0), -y], [x, y]) == -2 * y**2
    doc = _lasalle([["x", "0"], ["y", "-y"]], "x^2 + y^2",
                   _diag([[1, 0], [0, 1]], 1 - EPS, 1 - EPS), _diag([[0, 1]], 2 - EPS), ["1"],
                   _diag([[1, 0]], -EPS))
    assert_rejected(doc, "invariant_set", "not positive semidefinite")
    doc = tamper(doc, lambda d: inst(d)["invariant_set"].update(sos=_diag([[1, 0]], 0)))
    assert_rejected(doc, "invariant_set", "invariant_set", "≠ 0")


DUFFING = """system duffing_energy
state x, y
der x = y
der y = -x - x^3 - y
equilibrium origin: x = 0, y = 0
"""


def test_the_generator_takes_the_non_strict_route_when_the_strict_one_fails() -> None:
    # the energy has V̇ = −y² (above): no k with every kᵢ ≥ 1 works (V̇ = 0 on the x axis), k = (0, 1) does
    cert = only(DUFFING + "certificate sos_lyapunov at origin with V = x^2/2 + x^4/4 + y^2/2\n")
    assert cert.verdict == "verified", reason(cert)
    assert cert.theorem == LASALLE and "no solution but x* stays in {V̇ = 0}" in cert.statement
    assert "k = (0, 1)" in cert.statement, cert.statement
    # x' = 0, y' = −y: a line of equilibria, never asymptotically stable, whatever V
    line = UNSTABLE.replace("der x = x^3", "der x = 0").replace("der y = -y^3", "der y = -y")
    for request in ("certificate sos_lyapunov at origin with V = x^2 + y^2",
                    "certificate sos_lyapunov at origin"):
        cert = only(line + request + "\n")
        assert cert.verdict != "verified", reason(cert)
