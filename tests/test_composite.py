"""singular_perturbation_lyapunov end to end: system file → generator → kernel. The expected constants, p*,
ε*, ε_d and levels are derived by hand (tests/test_kernel_composite.py has the derivations), never taken
from the generator; ν̇ evaluated directly along the vector field is the second method."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from certify.cli import main
from certify.dsl import parse
from certify.errors import InputError
from certify.generators import composite
from certify.kernel import verify_document
from certify.pipeline import check

EX1 = """system ex1
perturbation eps
state x
fast u
der x = u + (1 + u^4)*x
der u = -(u + (2 + u^4)*x)/(1 + 4*u^3*x)
equilibrium origin: x = 0, u = 0
region box: x in [-338/1000, 338/1000], u in [-88/100, 88/100]
certificate singular_perturbation_lyapunov at origin with region = "box", V = x^2, error = u + (2 + u^4)*x
"""
LINEAR = """system lin
perturbation eps
state x
fast z
der x = -x + z
der z = -z
equilibrium origin: x = 0, z = 0
region box: x in [-1, 1], z in [-1, 1]
certificate singular_perturbation_lyapunov at origin with region = "box", V = x^2, error = z
"""
# by hand (tests/test_kernel_composite.py): α1 = α2 = β1 = 2, β2 = γ = sup 2(2 + u⁴) = K on the box
K = 2 * (2 + Fraction(88, 100) ** 4)
EPS_STAR = 1 / K  # α1α2/(α1γ + β1β2) = 4/(4K)
P_STAR = 2 / (2 + K)


def certificate(text: str):
    (c,) = check(parse(text), samples=0).certificates
    return c


def claim(c, key: str) -> Fraction:
    return Fraction(c.claims[key])


def nu_min_on_u_face(d: Fraction) -> Fraction:
    """min over x of (1 − d)x² + d(0.88 + kx)², k = 2 + 0.88⁴: (1 − d)d·0.88²/((1 − d) + dk²)."""
    k = K / 2
    return (1 - d) * d * Fraction(88, 100) ** 2 / ((1 - d) + d * k**2)


@pytest.fixture(scope="module")
def ex1():
    c = certificate(EX1)
    assert c.verdict == "verified", c.obligations
    return c


def test_example_1_constants_and_eps_star_match_the_hand_derivation(ex1) -> None:
    for key in ("alpha1", "alpha2"):
        assert Fraction(999, 1000) * 2 <= claim(ex1, key) <= 2
    assert 2 <= claim(ex1, "beta1") <= Fraction(1001, 1000) * 2
    for key in ("beta2", "gamma"):
        assert K <= claim(ex1, key) <= Fraction(1001, 1000) * K
    assert Fraction(999, 1000) * EPS_STAR <= claim(ex1, "eps_star") <= EPS_STAR
    assert Fraction(999, 1000) * P_STAR <= claim(ex1, "p_star") <= P_STAR
    # the default weight is p*, where ε_d is largest and equals ε*
    assert claim(ex1, "weight") == claim(ex1, "p_star") and claim(ex1, "eps_d") == claim(ex1, "eps_star")
    # the level: below the minimum of ν on the faces (the faces u = ±0.88 hold it), and close to it
    m = nu_min_on_u_face(claim(ex1, "weight"))
    assert Fraction(99, 100) * m <= claim(ex1, "level") < m


def test_example_1_nu_decreases_below_eps_d_and_not_far_above(ex1) -> None:
    """Second method: ν̇ = (1 − d)·2x·f + d·2q·(∂q/∂x·f + ∂q/∂u·g/ε) on a grid of the box, g = −q/∂q/∂u."""
    d, eps_d = float(claim(ex1, "weight")), float(claim(ex1, "eps_d"))
    x, u = np.meshgrid(np.linspace(-0.338, 0.338, 301), np.linspace(-0.88, 0.88, 301))
    q = u + (2 + u**4) * x
    f, qu = u + (1 + u**4) * x, 1 + 4 * u**3 * x

    def nudot(eps: float) -> np.ndarray:
        return (1 - d) * 2 * x * f + d * 2 * q * ((2 + u**4) * f + qu * (-q / qu) / eps)

    off = (x**2 + q**2) > 1e-12
    assert np.all(nudot(0.999 * eps_d)[off] < 0)
    # at x = 0, q = u: ν̇ = 2du²(2 + u⁴ − 1/ε) > 0 once ε > 1/2: the bound on ε is not vacuous
    assert np.max(nudot(1.0)) > 0


def test_example_1_with_weight_one_half() -> None:
    # ε_d(1/2) = 4/(2K + ((2 + K)/2)²) with the hand constants (k = (1 + K/2)/2), below ε*
    c = certificate(EX1.replace('V = x^2,', 'V = x^2, weight = 1/2,'))
    assert c.verdict == "verified", c.obligations
    expected = 4 / (2 * K + ((2 + K) / 2) ** 2)
    assert claim(c, "weight") == Fraction(1, 2)
    assert Fraction(999, 1000) * expected <= claim(c, "eps_d") <= expected < EPS_STAR


def test_linear_system_every_eps_is_stable_and_the_bounds_are_large() -> None:
    # ẋ = −x + z, εż = −z, q = z: F = −1, R = 1, S = −1, ∇_x q = 0, so α1 = α2 = β1 = 2 and the true β2
    # and γ are 0: ε* = 4/(2γ + 2β2) → +∞ (the eigenvalues −1, −1/ε are negative for every ε > 0)
    c = certificate(LINEAR)
    assert c.verdict == "verified", c.obligations
    for key in ("alpha1", "alpha2"):
        assert Fraction(999, 1000) * 2 <= claim(c, key) <= 2
    assert 2 <= claim(c, "beta1") <= Fraction(1001, 1000) * 2
    assert 0 < claim(c, "beta2") <= Fraction(1, 10**6) and 0 <= claim(c, "gamma") <= Fraction(1, 10**6)
    assert claim(c, "eps_star") >= 10**6 and claim(c, "eps_d") >= 10**6
    # ν = (1 − d)x² + dz² on the faces of [−1, 1]² has the minimum min(1 − d, d)
    d = claim(c, "weight")
    assert Fraction(99, 100) * min(1 - d, d) <= claim(c, "level") < min(1 - d, d)


def test_singular_manifold_inside_the_region_is_not_certified() -> None:
    # 1 + 4u³x = 0 at (x, u) = (−1/4, 1), inside |x| ≤ 1/2, |u| ≤ 2: g is undefined there
    assert 1 + 4 * Fraction(1) ** 3 * Fraction(-1, 4) == 0
    c = certificate(EX1.replace("x in [-338/1000, 338/1000], u in [-88/100, 88/100]",
                                "x in [-1/2, 1/2], u in [-2, 2]"))
    assert c.verdict != "verified"


TWO_ROOTS = """system two
perturbation eps
state x
fast z
der x = -x
der z = -2*z*(z^2 - x - 1/4)
equilibrium e: x = 0, z = 1/2
region box: x in [-1/10, 1/10], z in [ZLO, 1]
certificate singular_perturbation_lyapunov at e with region = "box", V = x^2, error = z^2 - x - 1/4
"""


def test_error_with_two_roots_in_the_z_range_is_not_certified() -> None:
    # q(0, z) = z² − 1/4: roots ±1/2. On z ∈ [1/4, 1] one root, α2 = inf 8z² = 1/2, β2 = 2 (by hand);
    # on z ∈ [−1, 1] both, and (0, −1/2) is a second equilibrium
    c = certificate(TWO_ROOTS.replace("ZLO", "1/4"))
    assert c.verdict == "verified", c.obligations
    assert Fraction(999, 1000) / 2 <= claim(c, "alpha2") <= Fraction(1, 2)
    assert 2 <= claim(c, "beta2") <= Fraction(2002, 1000)
    assert certificate(TWO_ROOTS.replace("ZLO", "-1")).verdict != "verified"


@pytest.mark.parametrize(("change", "message"), [
    (('region = "box", ', ""), "needs region"),
    (("V = x^2,", "V = x^2, weight = 2,"), "option weight must be a rational number d with 0 < d < 1"),
    (("V = x^2,", "V = x^4,"), "V must be a quadratic form"),
    (("error = u + (2 + u^4)*x", "error = [u, x]"), "the error has 2 component(s), but there are 1 fast"),
    (("at origin ", ""), "needs 'at EQUILIBRIUM'"),
])
def test_requests_that_cannot_be_answered(change: tuple[str, str], message: str) -> None:
    system = parse(EX1.replace(*change))
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        composite.generate(system, system.certificates[0])


# A trigonometric model with an explicit slow manifold z = h(x) = x (no exact factor R exists: sin(z − x)
# over z − x is not an expression): ẋ = −x + sin(z − x), εż = −(z − x)(1 + cos(z)/10). By hand with
# V = x², q = z − x: f(x, h(x)) = −x, so F = −1 and α1 = 2 exactly; R = ∂f/∂z = cos(z − x) has sup 1 (at
# z = x), so any valid β1 ≥ 2·1; ∂g/∂z = −(1 + cos z/10) + (z − x)·sin(z)/10 is −1.1 at the origin.
TRIG = """system trig
perturbation eps
state x
fast z
der x = -x + sin(z - x)
der z = -(z - x)*(1 + cos(z)/10)
equilibrium origin: x = 0, z = 0
region box: x in [-1/2, 1/2], z in [-1/2, 1/2]
certificate singular_perturbation_lyapunov at origin with region = "box", V = x^2, error = z - x
"""


@pytest.fixture(scope="module")
def trig():
    return check(parse(TRIG), samples=0)


def test_a_trigonometric_model_is_certified_by_mean_value_enclosures(trig):
    (c,) = trig.certificates
    assert c.verdict == "verified", c.obligations
    assert c.instantiation["R"] == c.instantiation["S"] == "mean_value"
    assert c.instantiation["manifold"] == ["x"]
    k = {key: Fraction(c.claims[key]) for key in ("alpha1", "alpha2", "beta1", "beta2", "gamma")}
    assert k["alpha1"] == 2 and k["beta1"] >= 2 and 0 < k["alpha2"] <= Fraction(22, 10)
    eps = k["alpha1"] * k["alpha2"] / (k["alpha1"] * k["gamma"] + k["beta1"] * k["beta2"])
    assert Fraction(c.claims["eps_star"]) == eps


@pytest.mark.parametrize(("change", "step"), [
    (lambda i: i.update(manifold=["x + 1/10"]), "error_vanishes"),  # q(x, h(x)) = −1/10 ≢ 0
    (lambda i: i.update(manifold=None), "schema"),  # mean_value without a manifold
    (lambda i: i.update(F=[["-2"]]), "slow_identity"),  # f(x, x) = −x ≢ −2x
    (lambda i: i.update(manifold=["2*x"]), "error_vanishes"),
])
def test_tampered_mean_value_certificates_are_rejected(trig, change, step):
    doc = json.loads(json.dumps(trig.document))
    change(doc["certificates"][0]["instantiation"])
    verdict = verify_document(doc).certificates[0]
    assert verdict.verdict == "rejected"
    first = next(o for o in verdict.obligations if o.verdict == "rejected")
    assert first.name == step, first.detail


def test_mean_value_constants_beyond_their_bounds_are_never_verified(trig):
    doc = json.loads(json.dumps(trig.document))
    inst = doc["certificates"][0]["instantiation"]
    inst["constants"]["alpha2"] = "3"  # −(S + Sᵀ) ≈ 2.2 at the origin: α2 = 3 is false there
    doc["certificates"][0]["claims"]["alpha2"] = "3"
    verdict = verify_document(doc).certificates[0]
    assert verdict.verdict != "verified"
    constants = next(o for o in verdict.obligations if o.name == "constants")
    assert constants.verdict in ("rejected", "inconclusive")


# ---- Issue 18.7: a trigonometric slow manifold declared with manifold = [h(x)] ----------------------------
# ẋ = f = x − z, εż = g = −z + 2 sin x (systems/slow_manifold_trig.sys): g(x, h(x)) = 0 on z = h(x) = 2 sin x.
# The example is meaningful as the issue states it: frozen at z = 0 the slow state would grow (ẋ = x), but
# the reduced system ẋ = x − 2 sin x has the slope 1 − 2cos x = −1 at x* = 0 (exponentially stable), and
# no other equilibrium while |x| < 1.8955 (x = 2 sin x); not "any box", then. (The variants ẋ = −x + z and
# ẋ = z − 2x reduce to −x + 2 sin x, slope +1, unstable, and 2 sin x − 2x ≈ −x³/3, slope 0: α1 = 0 at x*.)
# By hand on B: |x| ≤ 1/2, |z| ≤ 2, with V = x², q = z − 2 sin x (W = q²):
#   f = (x − 2 sin x) − q, so F = 1 − 2 sin(x)/x and R = −1; g = −q, so S = −1; ∂q/∂x = −2 cos x;
#   α1 = min −2F = min 4 sin(x)/x − 2 = 8 sin(1/2) − 2 ≈ 1.835404 (sin(x)/x decreases in |x|);
#   α2 = −2S = 2; β1 = |2R| = 2;
#   β2 = max |2(∂q/∂x)F| = max 4 cos(x)(2 sin(x)/x − 1) = 4, at x = 0 (both factors decrease in |x|);
#   γ = max 2(∂q/∂x)R = max 4 cos x = 4, at x = 0;
#   p* = β1/(β1 + β2) = 1/3 and ε* = α1α2/(α1γ + β1β2) = α1/(2α1 + 4) ≈ 0.239271.
# The level: {(1 − d)x² ≤ c} must lie strictly inside |x| < 1/2, so c < (1 − d)/4, while on the faces z = ±2
# ν ≥ d(2 − 2 sin(1/2))² ≈ 1.084d > (1 − d)/4 at d ≈ 1/3: the supremum is (1 − d)/4.
# Tolerance (as for Example 1 above): certified α's at most, β's and γ at least the hand values (the safe
# side), each within 10⁻³ of them; the level within 1 % below its supremum.
A1 = 8 * math.sin(0.5) - 2
SMT_EPS = A1 / (2 * A1 + 4)
SMT = (ROOT / "systems" / "slow_manifold_trig.sys").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def smt():
    result = check(parse(SMT, "systems/slow_manifold_trig.sys"), samples=0)
    c = next(c for c in result.certificates if c.kind == "singular_perturbation_lyapunov")
    assert c.verdict == "verified", c.obligations
    return result, c


def assert_smt_constants(c, alpha1: float = A1, eps_star: float = SMT_EPS) -> None:
    k = {key: Fraction(c.claims[key]) for key in ("alpha1", "alpha2", "beta1", "beta2", "gamma")}
    assert (1 - 1e-3) * alpha1 <= k["alpha1"] <= alpha1
    assert k["alpha2"] == 2 and k["beta1"] == 2
    for key in ("beta2", "gamma"):
        assert 4 <= k[key] <= 4 * (1 + 1e-3)
    assert (1 - 1e-3) * eps_star <= claim(c, "eps_star") <= eps_star
    assert (1 - 1e-3) / 3 <= claim(c, "p_star") <= Fraction(1, 3)
    d = claim(c, "weight")
    assert d == claim(c, "p_star") and claim(c, "eps_d") == claim(c, "eps_star")
    assert Fraction(99, 100) * (1 - d) / 4 <= claim(c, "level") < (1 - d) / 4


def test_trigonometric_slow_manifold_verified_with_the_hand_constants(smt) -> None:
    result, c = smt
    assert c.instantiation["manifold"] == ["2*sin(x)"] and c.instantiation["error"] == ["z - 2*sin(x)"]
    assert c.instantiation["R"] == c.instantiation["S"] == "mean_value"
    assert_smt_constants(c)
    # the linearization's characteristic polynomial s² + (1/ε − 1)s + 1/ε: Hurwitz exactly when ε < 1
    (lin,) = (c for c in result.certificates if c.kind == "singular_perturbation")
    assert lin.verdict == "verified" and Fraction(lin.claims["eps_star"][1]) == 1
    # the committed proof is this document, and the kernel alone verifies it
    committed = json.loads((ROOT / "proofs" / "slow_manifold_trig.cert.json").read_text(encoding="utf-8"))
    assert committed["certificates"] == json.loads(json.dumps(result.document))["certificates"]
    assert verify_document(committed).verdict == "verified"


def test_trigonometric_slow_manifold_nu_decreases_below_eps_d(smt) -> None:
    """Second method: ν̇ = (1 − d)·2x·f + d·2q·(∂q/∂x·f + g/ε) on a grid of the box."""
    _, c = smt
    d, eps_d = float(claim(c, "weight")), float(claim(c, "eps_d"))
    x, z = np.meshgrid(np.linspace(-0.5, 0.5, 301), np.linspace(-2, 2, 301))
    f, g, q = x - z, -z + 2 * np.sin(x), z - 2 * np.sin(x)

    def nudot(eps: float) -> np.ndarray:
        return (1 - d) * 2 * x * f + d * 2 * q * (-2 * np.cos(x) * f + g / eps)

    off = (x**2 + q**2) > 1e-12
    assert np.all(nudot(0.999 * eps_d)[off] < 0)
    # on the manifold (q = 0) ν̇ = (1 − d)·2x(x − 2 sin x) < 0, for every ε; off it, for ε = 2 (> 1, where
    # the linearization is unstable) ν̇ > 0 somewhere: the bound on ε is not vacuous
    assert np.max(nudot(2.0)) > 0


def test_an_error_not_of_the_form_z_minus_h_with_a_manifold() -> None:
    # q = 2 sin x − z = −(z − h): W and ν are the same; f = F·x + q (R = +1), ∇_z q·g = −g = −q (S = −1),
    # ∂q/∂x = 2 cos x: the same constants by hand. Without the manifold such an error was refused.
    text = SMT.replace("manifold = [2*sin(x)]", "manifold = [2*sin(x)], error = 2*sin(x) - z")
    (c,) = (c for c in check(parse(text), samples=0).certificates
            if c.kind == "singular_perturbation_lyapunov")
    assert c.verdict == "verified", c.obligations
    assert c.instantiation["manifold"] == ["2*sin(x)"] and c.instantiation["error"] == ["-z + 2*sin(x)"]
    assert_smt_constants(c)


RATIONAL = """system rat
perturbation eps
state x
fast z
der x = -x + z
der z = -(z - x^2)
equilibrium origin: x = 0, z = 0
region box: x in [-1/2, 1/2], z in [-1, 1]
certificate singular_perturbation_lyapunov at origin with region = "box", V = x^2, manifold = [x^2]
"""


def test_a_manifold_of_a_rational_model_gives_exact_factors() -> None:
    # q = z − x²: f = −x + z = (x − 1)x + q, so F = x − 1, R = 1; g = −q, S = −1; ∂q/∂x = −2x. On |x| ≤ 1/2:
    # α1 = min 2(1 − x) = 1, α2 = 2, β1 = 2, β2 = max 4|x||x − 1| = 3 and γ = max −4x = 2 (at x = −1/2)
    c = certificate(RATIONAL)
    assert c.verdict == "verified", c.obligations
    assert c.instantiation["manifold"] == ["x^2"] and c.instantiation["R"] == [["1"]]
    hand = {"alpha1": 1, "alpha2": 2, "beta1": 2, "beta2": 3, "gamma": 2}
    for key, v in hand.items():
        got = claim(c, key)
        assert ((1 - Fraction(1, 1000)) * v <= got <= v) if key.startswith("alpha") else \
            (v <= got <= (1 + Fraction(1, 1000)) * v), (key, got)


@pytest.mark.parametrize(("option", "message"), [
    ("manifold = [2*sin(x), x]", "option manifold has 2 component(s), but there are 1 fast state(s) (z)"),
    ("manifold = [z]", "it uses z (a fast state)"),
    ("manifold = [[2*sin(x), 0]]", "must be a vector [h_1, …] of expressions, not a 1x2 matrix"),
    # g(x, sin x) = sin x: not 0 (at x = −1/2 + 1/7 = −5/14, sin(−5/14) ≈ −0.350)
    ("manifold = [sin(x)]", "option manifold is not the slow manifold z = h(x): the rate g of z"),
    ("manifold = [2*sin(x)], error = z - sin(x)", "option error must vanish on the declared manifold"),
])
def test_a_bad_manifold_exits_2_at_its_value(option: str, message: str, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    text = SMT.replace("manifold = [2*sin(x)]", option)
    path = tmp_path / "bad.sys"
    path.write_text(text, encoding="utf-8")
    code = main(["check", str(path), "--proofs", str(tmp_path / "p"), "--reports", str(tmp_path / "r"),
                 "--samples", "0"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1, err
    name = "error" if "error must" in message else "manifold"
    line = next(i for i, row in enumerate(text.splitlines(), 1) if option in row)
    column = text.splitlines()[line - 1].index(f"{name} = ") + len(f"{name} = ") + 1
    assert err.startswith(f"{path}:{line}:{column}: "), err
    assert message in err, err
