"""singular_perturbation_lyapunov end to end: system file → generator → kernel. The expected constants, p*,
ε*, ε_d and levels are derived by hand (tests/test_kernel_composite.py has the derivations), never taken
from the generator; ν̇ evaluated directly along the vector field is the second method."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest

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
