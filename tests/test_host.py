"""host certificates (higher-order super-twisting) generated from systems/host_r1.sys and host_r2.sys: both
verify; their constants are checked against hand values (r = 1) and against a fine numpy grid of the
homogeneous unit spheres (r = 2); the r = 2 closed loop is simulated (RK4) to see W decrease at the rate d
claims; r = 1 is the super-twisting algorithm; malformed requests are one located line.

Every expected value is derived by hand in the comments or recomputed with numpy, never read off the
generator; the certificate's own constants are only what is being checked."""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import sympy
from helpers import CLAIMS, generated_document, pair, q, vector_field

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import validate
from certify.kernel import verify_document

Doc = dict[str, Any]
#: docs/formats.md, ``host``: the obligations in order, then the claims.
ORDER = ["weights", "structure", "homogeneity", "smooth", "z_sphere", "zxi_sphere", "constants", "claims"]


def constants(doc: Doc) -> dict[str, Fraction]:
    return {k: q(v) for k, v in doc["certificates"][0]["claims"].items()}


@pytest.mark.parametrize("fixture", ["host_r1", "host_r2"])
def test_both_systems_verify_with_the_obligations_in_order(fixture: str, request: pytest.FixtureRequest):
    doc = request.getfixturevalue(fixture)
    verdict = verify_document(doc)
    assert verdict.verdict == "verified", verdict.to_dict()
    obligations = verdict.certificates[0].obligations
    assert [o.name for o in obligations] == ORDER
    assert all(o.verdict == "verified" for o in obligations)


# ---- r = 1 by hand ---------------------------------------------------------------------------------------
# V1 = (|z|³)^(1/3) = |z|, V1' = sign(z), u0 = −|z|^(1/2)·sign(z), kP = kI = 2: V̇1 = sign(z)·kP·u0
# = −2|z|^(1/2) = −2·V1^(1/2), so c ≤ 2 exactly; u0² = |z| = V1 (Z2 ≥ 1), |z·sign(z)| = V1 (Z1 ≥ 1).
# On the (z, ξ) sphere max(|z|, ξ²) = 1, V = |z| + ξ²/2: |zξ|/V^(3/2) is largest at |z| = |ξ| = 1,
# (2/3)^(3/2) (on the faces x(1 + x²/2)^(−3/2) and s(s + 1/2)^(−3/2) increase on [0, 1]); at z = 0,
# |ξ| = 1, |(3/2)V^(1/2)ξ − A·z|/V = (3/2)·2^(1/2) = 3/√2, so Zξ ≥ 3/√2.


def test_r1_constants_are_the_hand_values(host_r1):
    k = constants(host_r1)
    assert sorted(k) == sorted(CLAIMS)
    assert Fraction(199, 100) <= k["c"] <= 2
    assert 1 <= k["Z2"] <= Fraction(101, 100) and 1 <= k["Z1"] <= Fraction(101, 100)
    assert float(k["Zm"]) >= (2 / 3) ** 1.5 and float(k["Zxi"]) >= 3 / 2 ** 0.5


def test_r1_constants_satisfy_the_theorems_inequalities(host_r1):
    k, ki = constants(host_r1), Fraction(2)  # host_r1.sys
    assert k["A"] * k["Zm"] <= Fraction(1, 2)
    # At z = 0, |ξ| = 1: V = 1/2, W^(2/3) = 1/2, Ẇ = −A·kI·ξ², |∂_ξW| = (3/2)V^(1/2) = 3/2^(3/2): d ≤ 2·A·kI,
    # δ*·|∂_ξW| ≤ −Ẇ − (d/2)W^(2/3) there.
    assert 0 < k["d"] <= 2 * k["A"] * ki
    assert 0 < float(k["delta_star"]) * 3 / 2 ** 1.5 <= float(k["A"] * ki - k["d"] / 4)


# ---- r = 2 on a grid of the homogeneous spheres ----------------------------------------------------------
# host_r2.sys, kP = kI = 1: I = 3z1² + 3·sign(z1)|z1|^(4/3)·z2 + |z2|³, by hand ∂1I = 6z1 + 4|z1|^(1/3)·z2,
# ∂2I = P = 3·sign(z1)|z1|^(4/3) + 3z2|z2|, V1 = I^(1/3), ∂iV1 = I^(−2/3)·∂iI/3, u0 = −3·sign(P)|P|^(1/4).
# At (z1, z2) = (1, −1): I = 1, ∂1I = 2, P = 0, so V̇1 = (2/3)·(−1) = −2/3 and V1 = 1: c ≤ 2/3 by hand.
# At z = 0, ξ = ±1: V = 1/2 and |(3/2)V^(1/2)ξ|/V = 3/√2, so Zξ ≥ 3/√2.

KP = KI = 1.0


def z_sphere(n: int = 20001) -> tuple[np.ndarray, np.ndarray]:
    """A grid of max(|z1|^(1/3), |z2|^(1/2)) = 1: the faces |z1| = 1 and |z2| = 1."""
    s, one = np.linspace(-1, 1, n), np.ones(n)
    return np.concatenate([one, -one, s, s]), np.concatenate([s, s, one, -one])


def zxi_sphere(n: int = 401) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A grid of max(|z1|^(1/3), |z2|^(1/2), |ξ|) = 1: the faces |z1| = 1, |z2| = 1 and |ξ| = 1."""
    a, b = (x.ravel() for x in np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n)))
    one = np.ones_like(a)
    return (np.concatenate([one, -one, a, a, a, a]), np.concatenate([a, a, one, -one, b, b]),
            np.concatenate([b, b, b, b, one, -one]))


def test_r2_hand_derivatives_agree_with_finite_differences():
    z1, z2 = z_sphere(2001)
    away = np.abs(z1) > 1e-2  # ∂1I holds |z1|^(1/3); off z1 = 0, V1 is smooth and central differences O(h²)
    h, v = 1e-6, pair(z1, z2)
    d1 = (pair(z1 + h, z2)["V1"] - pair(z1 - h, z2)["V1"]) / (2 * h)
    d2 = (pair(z1, z2 + h)["V1"] - pair(z1, z2 - h)["V1"]) / (2 * h)
    assert np.abs(d1 - v["g1"])[away].max() < 1e-6 and np.abs(d2 - v["g2"]).max() < 1e-6


def test_r2_z_sphere_constants_bound_the_grid(host_r2):
    k = constants(host_r2)
    z1, z2 = z_sphere()
    v = pair(z1, z2)
    assert v["I"].min() > 0
    rate = -(v["g1"] * z2 + KP * v["g2"] * v["u0"]) / np.sqrt(v["V1"])
    assert k["c"] <= Fraction(2, 3) and float(k["c"]) <= rate.min()
    assert rate.min() == pytest.approx(2 / 3)  # the grid finds the hand point (1, −1)
    assert float(k["Z2"]) >= (v["u0"] ** 2 / v["V1"]).max()
    assert float(k["Z1"]) >= (np.abs(z2 * v["g2"]) / v["V1"]).max()


def test_r2_zxi_sphere_constants_bound_the_grid(host_r2):
    k = constants(host_r2)
    z1, z2, xi = zxi_sphere()
    big_v = pair(z1, z2)["V1"] + xi ** 2 / 2
    assert float(k["Zm"]) >= (np.abs(z2 * xi) / big_v ** 1.5).max()
    zeta = np.abs(1.5 * np.sqrt(big_v) * xi - float(k["A"]) * z2) / big_v
    assert float(k["Zxi"]) >= zeta.max() >= 3 / 2 ** 0.5


def test_r2_constants_satisfy_the_theorems_inequalities(host_r2):
    k, ki = constants(host_r2), Fraction(1)
    assert k["A"] * k["Zm"] <= Fraction(1, 2)
    assert 0 < k["d"] <= 2 * k["A"] * ki  # at z = 0, |ξ| = 1, as for r = 1
    assert 0 < float(k["delta_star"]) * 3 / 2 ** 1.5 <= float(k["A"] * ki - k["d"] / 4)


def test_r2_simulated_w_decreases_at_rate_d_and_reaches_the_origin_in_time(host_r2):
    # RK4 with a fixed step (the vector field is continuous off z = 0 but not Lipschitz where P = 0),
    # from points of the (z, ξ)-sphere off S = {z = 0}. Each step is taken as two half steps; the tolerance of
    # a step is the step-doubling estimate |W(two h/2 steps) − W(one h step)|, about 15 times the local
    # error of the two half steps on smooth stretches and of the size of the error where the field is rough.
    # The rate is checked until the state enters the ball N ≤ 10⁻² (N the homogeneous norm): inside, a fixed
    # step chatters at the O(h) scale of a homogeneous loop of degree −1, and W is of order 10⁻⁶.
    k = constants(host_r2)
    a, d = float(k["A"]), float(k["d"])

    def field(x: np.ndarray) -> np.ndarray:
        v = pair(x[0], x[1])
        return np.array([x[1], KP * v["u0"] + KI * x[2], -KI * v["g2"]])

    def step(x: np.ndarray, h: float) -> np.ndarray:
        k1 = field(x)
        k2 = field(x + h / 2 * k1)
        k3 = field(x + h / 2 * k2)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + field(x + h * k3))

    def lyapunov(x: np.ndarray) -> np.ndarray:
        return (pair(x[0], x[1])["V1"] + x[2] ** 2 / 2) ** 1.5 - a * x[1] * x[2]

    def norm(x: np.ndarray) -> np.ndarray:
        return np.maximum.reduce([np.abs(x[0]) ** (1 / 3), np.abs(x[1]) ** 0.5, np.abs(x[2])])

    x = np.array([[1, 0, 0], [-1, 1, 1], [0.5, -1, 0.3], [-0.2, 0.4, 1], [1, -1, -1], [1e-3, 0, -1]]).T
    assert np.allclose(norm(x), 1)
    h, w = 2e-3, lyapunov(x)
    bound = 3 * w ** (1 / 3) / d  # Theorem 1: W reaches 0 within 3W(0)^(1/3)/d (about 130 to 230 here)
    reached = np.full(x.shape[1], np.inf)
    for n in range(1, 2251):
        full, x = step(x, h), step(step(x, h / 2), h / 2)
        w_next = lyapunov(x)
        tolerance = np.abs(w_next - lyapunov(full))
        active = np.isinf(reached)
        assert np.all(~active | (w_next - w + h * d * w_next ** (2 / 3) <= tolerance)), n * h
        reached = np.where(active & (norm(x) <= 1e-2), n * h, reached)
        w = w_next
        assert np.all(np.isinf(reached) | (norm(x) <= 2e-2))  # once in the ball, it stays near it
    assert np.all(reached < bound) and np.all(reached < 4.5)


# ---- r = 1 is the super-twisting algorithm ----------------------------------------------------------------

def test_host_r1_is_the_super_twisting_law_and_both_certificates_verify(host_r1):
    sta = generated_document("host_r1", "sliding_mode")
    assert verify_document(sta).verdict == "verified" and verify_document(host_r1).verdict == "verified"
    g = {key: q(v) for key, v in sta["certificates"][0]["instantiation"]["gains"].items()}
    k_p = k_i = Fraction(2)  # host_r1.sys
    # The STA ṡ = −(α1/μ)|s|^(1/2)sign(s) + β·v, v̇ = −(α2/(2μ²β))·sign(s) with β = kI: in v_STA = β·v = kI·ξ,
    # ż = −(α1/μ)|z|^(1/2)sign(z) + v_STA and v̇_STA = −(α2/(2μ²))·sign(z), so α1/μ = kP, α2/(2μ²) = kI².
    assert g["beta"] == k_i and g["alpha1"] / g["mu"] == k_p and g["alpha2"] / (2 * g["mu"] ** 2) == k_i ** 2
    z, xi, v = sympy.symbols("z xi v")
    f = vector_field(host_r1)
    alpha1, alpha2, mu = (sympy.Rational(g[key]) for key in ("alpha1", "alpha2", "mu"))
    sta_z = -(alpha1 / mu) * sympy.sqrt(sympy.Abs(z)) * sympy.sign(z) + v
    sta_v = -alpha2 / (2 * mu ** 2) * sympy.sign(z)
    assert sympy.expand(f["z"] - sta_z.subs(v, k_i * xi)) == 0
    assert sympy.expand(k_i * f["xi"] - sta_v) == 0


# ---- malformed requests ------------------------------------------------------------------------------------

R1 = """system s
parameter kP = 2
parameter kI = 2
state z, xi
der z = {rate}
der xi = -kI*sign(z)
certificate host with {options}
"""
OPTIONS = "inner = abs(z)^3, root = 1/3, u0 = -sqrt(abs(z))*sign(z), integral = xi, weights = [1, 1/2]"
RATE = "-kP*sqrt(abs(z))*sign(z) + kI*xi"
R2 = """system s
state z1, z2, xi
let P = 3*sign(z1)*abs(z1)^(4/3) + 3*z2*abs(z2)
der z1 = {rate}
der z2 = -3*sign(P)*abs(P)^(1/4) + xi
der xi = -(1/3)*(3*z1^2 + 3*sign(z1)*abs(z1)^(4/3)*z2 + abs(z2)^3)^(-2/3)*P
certificate host with inner = 3*z1^2 + 3*sign(z1)*abs(z1)^(4/3)*z2 + abs(z2)^3, root = 1/3, \
u0 = -3*sign(P)*abs(P)^(1/4), integral = xi, weights = [3, 2, 1]
"""


def located(text: str) -> str:
    """The one-line message of validate for ``text`` (s.sys), which must point at the certificate line."""
    with pytest.raises(InputError) as error:
        validate(parse(text, "s.sys"))
    message = str(error.value)
    line = text.splitlines().index(next(x for x in text.splitlines() if x.startswith("certificate"))) + 1
    assert re.match(rf"^s\.sys:{line}:\d+: ", message) and "\n" not in message, message
    return message


def test_the_well_formed_requests_validate():
    validate(parse(R1.format(rate=RATE, options=OPTIONS), "s.sys"))
    validate(parse(R2.format(rate="z2"), "s.sys"))


@pytest.mark.parametrize(("old", "new", "words"), [
    ("u0 = -sqrt(abs(z))*sign(z), ", "", "u0"),
    ("root = 1/3", "root = -1/3", "option root must be a positive rational"),
    ("root = 1/3", "root = sqrt(2)", "option root must be a positive rational"),
    ("root = 1/3", "root = z", "option root must be a positive rational"),
    ("[1, 1/2]", "[1]", "option weights must be a vector of 2 rationals"),
    ("[1, 1/2]", "[1, 1/2, 1/4]", "option weights must be a vector of 2 rationals"),
    ("[1, 1/2]", "[1, z]", "option weights must be a vector of 2 rationals"),
    ("u0 = -sqrt(abs(z))*sign(z)", "u0 = -abs(z)*sign(z)", "needs der z = kP*u0 + kI*xi"),
])
def test_a_malformed_host_option_is_one_located_line(old: str, new: str, words: str):
    assert old in OPTIONS
    assert words in located(R1.format(rate=RATE, options=OPTIONS.replace(old, new)))


def test_an_integral_that_is_not_a_state_is_one_located_line():
    message = located(R1.format(rate=RATE, options=OPTIONS.replace("integral = xi", "integral = w")))
    assert "w" in message


@pytest.mark.parametrize("rate", ["2*z2", "z2 + z1", "xi"])
def test_a_chain_that_is_not_z1_dot_equal_z2_is_one_located_line(rate: str):
    assert "'host' needs a chain of integrators: der z1 = z2" in located(R2.format(rate=rate))


def test_the_chain_state_named_as_integral_is_one_located_line():
    located(R1.format(rate=RATE, options=OPTIONS.replace("integral = xi", "integral = z")))


def test_a_system_with_only_the_integral_state_is_one_located_line():
    located("system s\nstate xi\nder xi = -sign(xi)\n"
            "certificate host with inner = xi^2, root = 1/2, u0 = 0, integral = xi, weights = [1]\n")


def test_an_irrational_gain_is_one_located_line():
    assert "rational kP" in located(R1.format(rate=RATE.replace("-kP*", "-pi*"), options=OPTIONS))


def test_the_ranked_cover_splits_the_leaves_the_plain_worst_first_cover_splits():
    """host's heap-ranked cover against composite's WorstFirst (a pass over every leaf per split): the same
    trees, extremes and depth after single and multi-key rounds, with many ties (values rounded to tenths)
    and leaves that cannot be evaluated (None: the worst)."""
    from flint import fmpq

    from certify.generators.composite import WorstFirst
    from certify.generators.host import _Ranked

    def values(i: int, box: Any) -> dict[str, float] | None:
        lo = [float(a) for a, _ in box]
        if lo[0] > 0.8 and lo[1] > 0.8:
            return None
        return {"c": round(np.sin(7 * lo[0] + i) + lo[1], 1), "Z": round(np.cos(5 * lo[1]) * lo[0], 1)}

    boxes = [[(fmpq(0), fmpq(1)), (fmpq(-1), fmpq(1))], [(fmpq(0), fmpq(1))] * 2]
    plain, ranked = (kind(boxes, 2, values, lower=("c",)) for kind in (WorstFirst, _Ranked))
    for keys, rounds in [(("c",), 40), (("c", "Z"), 30), (("Z",), 25)]:
        for cover in (plain, ranked):
            cover.forget()
            cover.refine(keys, rounds)
        assert ranked.trees() == plain.trees()
        assert ranked.extremes(("c", "Z")) == plain.extremes(("c", "Z"))
        assert ranked.depth == max(len(path) for _, path in plain.leaves)


def test_the_least_midpoint_value_is_the_least_over_every_leaf():
    """The pruned search for the least value at the leaves' midpoints (boxes in the order of their lower
    bounds, stopped at one whose bound reaches the least found) against the minimum over every leaf, on
    f = min((x − 0.26)², (x − 0.9)² + 0.001) + (face index), whose box values are lower bounds (each branch's
    least value on the interval): the box of the least bound, about x = 0.26, is not the one of the least
    midpoint value, about x = 0.9."""
    from flint import fmpq

    from certify.generators.host import _least_midpoint, _midpoint, _Ranked

    def least(a: float, b: float, c: float) -> float:
        return 0.0 if a <= c <= b else min((a - c) ** 2, (b - c) ** 2)

    def values(i: int, box: Any) -> dict[str, float]:
        a, b = float(box[0][0]), float(box[0][1])
        return {"c": min(least(a, b, 0.26), least(a, b, 0.9) + 0.001) + i}

    cover = _Ranked([[(fmpq(0), fmpq(1))] * 2, [(fmpq(-1), fmpq(0))] * 2], 4, values, lower=("c",))
    def every() -> float:
        return min(_midpoint(cover, i, box, "c") for (i, _), box in cover.leaves.items())

    assert _least_midpoint(cover, "c") == every() == pytest.approx(0.025 ** 2 + 0.001)  # x = 0.875
    cover.refine(("c",), 30)
    assert _least_midpoint(cover, "c") == every()


@pytest.mark.slow
def test_the_committed_host_r2_is_what_the_generator_writes(host_r2):
    """The fixture ``host_r2`` is read from the committed proof (conftest.py): the generator writes it."""
    assert generated_document("host_r2") == host_r2
