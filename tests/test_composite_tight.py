"""Tight singular-perturbation levels (issue 21): the certified level against the best that the same ν allows,
computed here by another route (a closed form on a linear system; numpy samples and scipy's L-BFGS-B on the
arm's faces, with A(θ) written out by hand), and the kernel's rejection of a level or a constant pushed past
what its covers prove."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import numpy as np
import pytest
from flint import fmpq
from helpers import PROOFS, assert_not_verified, assert_verified, claims, inst, tamper
from scipy.optimize import minimize

from certify.dsl import parse
from certify.kernel import composite
from certify.kernel.errors import Undecidable
from certify.kernel.obligations import Outcome
from certify.kernel.schema import read_system
from certify.pipeline import check

# ẋ = −2x + z, εż = −(z − x): the slow manifold z = h(x) = x, q = z − x, V = x², d = 1/2. On the face z = 1,
# ν = x²/2 + (1 − x)²/2 is least at x = 1/2, where it is 1/4 (by hand); {x²/2 ≤ c} lies inside |x| < 1 for
# c < 1/2, so the best level is 1/4, and the manifold's bound w²/(g²P⁻¹/(1 − d) + r²/d) with w = 1, g = 1,
# r = |(∇_z q)⁻¹| = 1 is 1/(2 + 2) = 1/4 exactly: no cover of the face proves ν > 1/4.
LINEAR = """system lin
perturbation eps
state x
fast z
der x = -2*x + z
der z = -(z - x)
equilibrium origin: x = 0, z = 0
region box: x in [-1, 1], z in [-1, 1]
certificate singular_perturbation_lyapunov at origin with region = "box", V = x^2, manifold = [x],
    weight = 1/2
"""
BEST_LINEAR = Fraction(1, 4)


@pytest.fixture(scope="module")
def linear():
    """The singular_perturbation_lyapunov certificate of LINEAR, alone in its document."""
    doc = json.loads(json.dumps(check(parse(LINEAR), samples=0).document))
    cert = next(c for c in doc["certificates"] if c["kind"] == "singular_perturbation_lyapunov")
    return {**doc, "certificates": [cert]}


def test_the_linear_level_is_within_one_percent_of_the_hand_best(linear) -> None:
    assert_verified(linear)
    level = Fraction(linear["certificates"][0]["claims"]["level"])
    assert Fraction(99, 100) * BEST_LINEAR <= level < BEST_LINEAR


def test_the_manifold_bound_is_the_hand_minimum_and_never_proves_the_minimum_itself(linear) -> None:
    st = composite.instantiate(linear["certificates"][0], read_system(linear["system"]), "certificate")
    face = [(fmpq(-1, 2), fmpq(7, 10)), (fmpq(1), fmpq(1))]  # any x-range: the bound is the least over all x
    assert composite.manifold_bound(st, 0, face) == fmpq(1, 4)
    # the level raised to the minimum (1/4) or 1 % above the certified one: not verified, by the faces
    certified = Fraction(linear["certificates"][0]["claims"]["level"])
    doc = linear
    for level in ("1/4", str(certified * Fraction(101, 100))):
        bad = tamper(doc, lambda d, v=level: (inst(d).update(level=v), claims(d).update(level=v)))
        assert assert_not_verified(bad, "level_in_region") in ("rejected", "inconclusive")


# ---- the arm (systems/arm_ik.sys, l1 = l2 = 1): its committed certificates ---------------------------
P0 = np.array([[1.5, 0.5], [0.5, 0.5]])
P = np.block([[P0, np.zeros((2, 2))], [np.zeros((2, 2)), P0]])
STAR = np.array([0.0, 0.0, math.pi / 2, 0.0])
#: The regions' half-widths around the reference (angles, rates): core and core2.
HALF = {"core": np.array([0.1, 0.1, 0.1, 0.1]), "core2": np.array([0.1, 0.2, 0.1, 0.2])}


def measurement(t: np.ndarray) -> np.ndarray:
    """A(θ) = (end-effector position and velocity) for l1 = l2 = 1, θ as rows (4, n)."""
    t1, t2, t3, t4 = t
    return np.array([np.cos(t1) + np.cos(t1 + t3), -t2 * np.sin(t1) - (t2 + t4) * np.sin(t1 + t3),
                     np.sin(t1) + np.sin(t1 + t3), t2 * np.cos(t1) + (t2 + t4) * np.cos(t1 + t3)])


def nu(x: np.ndarray, d: float) -> np.ndarray:
    """ν = (1 − d)V(θ) + d|A(θ̂) − A(θ)|² for points (8, n): θ then θ̂."""
    p = x[:4] - STAR[:, None]
    q = measurement(x[4:]) - measurement(x[:4])
    return (1 - d) * np.einsum("in,ij,jn->n", p, P, p) + d * np.sum(q**2, axis=0)


def face_minima(c: float, d: float, half: np.ndarray, stop_below: bool) -> float:
    """The least ν found (seeded samples, then L-BFGS-B from the three lowest) on the faces θ̂_k = bound,
    with θ in the range of {(1 − d)V ≤ c} and θ̂ in the region; with ``stop_below``, as soon as one ≤ c."""
    reach = np.sqrt(c * np.diag(np.linalg.inv(P)) / (1 - d))
    lows, highs = np.concatenate([STAR - reach, STAR - half]), np.concatenate([STAR + reach, STAR + half])
    rng, least = np.random.default_rng(1), math.inf
    for k in range(4, 8):
        for end in (lows[k], highs[k]):
            lo, hi = lows.copy(), highs.copy()
            lo[k] = hi[k] = end
            pts = lo[:, None] + rng.random((8, 4000)) * (hi - lo)[:, None]
            values = nu(pts, d)
            for start in pts[:, np.argsort(values)[:3]].T:
                found = minimize(lambda v: float(nu(v[:, None], d)[0]), start, method="L-BFGS-B",
                                 bounds=list(zip(lo, hi, strict=True)))
                least = min(least, found.fun, float(values.min()))
            if stop_below and least <= c:
                return least
    return least


def fits(c: float, d: float, half: np.ndarray) -> bool:
    return bool(np.all(np.sqrt(c * np.diag(np.linalg.inv(P)) / (1 - d)) < half))


@pytest.fixture(scope="module")
def arm():
    doc = json.loads((PROOFS / "arm_ik.cert.json").read_text(encoding="utf-8"))
    return doc, {c["instantiation"]["region"]: c for c in doc["certificates"]
                 if c["kind"] == "singular_perturbation_lyapunov"}


@pytest.mark.parametrize("region", ["core", "core2"])
def test_arm_levels_are_at_least_0_8_of_the_sampled_best(arm, region: str) -> None:
    cert = arm[1][region]
    c, d = float(Fraction(cert["claims"]["level"])), float(Fraction(cert["claims"]["weight"]))
    # sound: at the certified level the set fits and ν > c on every face, as far as sampling finds
    assert fits(c, d, HALF[region]) and face_minima(c, d, HALF[region], stop_below=False) > c
    # tight: at c/0.8 the set leaves the region or ν ≤ c/0.8 is found on a face, so the best is below it
    high = c / 0.8
    assert not fits(high, d, HALF[region]) or face_minima(high, d, HALF[region], stop_below=True) <= high


def test_arm_level_one_percent_above_and_beta1_one_percent_below_are_not_verified(arm) -> None:
    doc = {**arm[0], "certificates": [arm[1]["core"]]}
    assert_verified(doc)
    level = str(Fraction(arm[1]["core"]["claims"]["level"]) * Fraction(101, 100))
    raised = tamper(doc, lambda d: (inst(d).update(level=level), claims(d).update(level=level)))
    assert assert_not_verified(raised, "level_in_region") in ("rejected", "inconclusive")
    beta1 = str(Fraction(arm[1]["core"]["claims"]["beta1"]) * Fraction(99, 100))
    lowered = tamper(doc, lambda d: (inst(d)["constants"].update(beta1=beta1), claims(d).update(beta1=beta1)))
    assert assert_not_verified(lowered, "constants") in ("rejected", "inconclusive")


# ---- the arm's β1 and γ against their sampled best ----------------------------------------------------
# The closed loop written out by hand (plants/two_link_arm.plant, m = l = 1, lc = 1/2, I = 1/12, g = 9.81):
# M(θ)θ̈ + C(θ, θ̇) + G(θ) = u(θ̂), u the computed-torque law at the estimate, so f(θ, θ̂) − f(θ, θ) =
# (0, M(θ)⁻¹(u(θ̂) − u(θ))) in the rows of θ2, θ4. With q = A(θ̂) − A(θ), p = θ − θ*, the theorem's
# interconnection bounds read 2pᵀPΔf ≤ β1·|p|·|q| and ∇_x W·Δf = −2qᵀ∇A(θ)·Δf ≤ γ·|q|²; the kernel proves
# them through a matrix R with Δf = R·q (‖2PR‖ ≤ β1, U + Uᵀ ⪯ γI for U = ∇_x q·R), so any certified β1 is at
# least sup |2PΔf|/|q| and any certified γ at least sup −2qᵀ∇A(θ)Δf/|q|² over pairs (θ, θ̂) of the region.
GRAVITY = 9.81


def torque(t: np.ndarray) -> np.ndarray:
    """u(θ) of the computed-torque law (k1 = k3 = −1, k2 = k4 = −2, reference (0, π/2)), θ as rows (4, n)."""
    t1, t2, t3, t4 = t
    h11, h13, h33, h = 5 / 3 + np.cos(t3), 1 / 3 + np.cos(t3) / 2, 1 / 3, np.sin(t3) / 2
    g1 = GRAVITY * (1.5 * np.cos(t1) + 0.5 * np.cos(t1 + t3))
    g3 = GRAVITY / 2 * np.cos(t1 + t3)
    v1, v3 = -t1 - 2 * t2, -(t3 - math.pi / 2) - 2 * t4
    return np.array([-h * t4**2 - 2 * h * t2 * t4 + g1 + h11 * v1 + h13 * v3,
                     h * t2**2 + g3 + h13 * v1 + h33 * v3])


def interconnection(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ratios |2PΔf|/|q| and −2qᵀ∇A(θ)Δf/|q|² at pairs x (8, n): θ then θ̂ (∇A·Δf by central
    differences of A along Δf)."""
    t, th = x[:4], x[4:]
    h11, h13 = 5 / 3 + np.cos(t[2]), 1 / 3 + np.cos(t[2]) / 2
    du = torque(th) - torque(t)
    det = h11 / 3 - h13**2  # M⁻¹ = [[H33, −H13], [−H13, H11]]/det
    df = np.zeros_like(t)
    df[1], df[3] = (du[0] / 3 - h13 * du[1]) / det, (-h13 * du[0] + h11 * du[1]) / det
    q = measurement(th) - measurement(t)
    step = 1e-6
    grad_a_df = (measurement(t + step * df) - measurement(t - step * df)) / (2 * step)
    qq = np.maximum(np.sum(q**2, axis=0), 1e-300)
    return np.linalg.norm(2 * P @ df, axis=0) / np.sqrt(qq), -2 * np.sum(q * grad_a_df, axis=0) / qq


def sampled_interconnection(half: np.ndarray) -> dict[str, float]:
    """The largest of each ratio found: seeded pairs over the region (θ and θ̂ in the same box), half of them
    near the diagonal θ̂ = θ (where the ratios tend to the Jacobians' values), then L-BFGS-B from the best."""
    lo, hi = np.tile(STAR - half, 2), np.tile(STAR + half, 2)
    rng = np.random.default_rng(7)
    far = lo[:, None] + rng.random((8, 8000)) * (hi - lo)[:, None]
    near = far.copy()
    near[4:] = np.clip(far[:4] + 1e-3 * rng.standard_normal((4, 8000)), lo[4:, None], hi[4:, None])
    pts = np.hstack([far, near])
    out = {}
    for key, ratio in zip(("beta1", "gamma"), interconnection(pts), strict=True):
        best = float(ratio.max())
        for start in pts[:, np.argsort(-ratio)[:4]].T:
            found = minimize(lambda v, k=key: -float(interconnection(v[:, None])[k == "gamma"][0]), start,
                             method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)))
            best = max(best, -float(found.fun))
        out[key] = best
    return out


@pytest.fixture(scope="module")
def sampled_arm():
    return {region: sampled_interconnection(half) for region, half in HALF.items()}


@pytest.mark.parametrize("region", ["core", "core2"])
@pytest.mark.parametrize("key", ["beta1", "gamma"])
def test_arm_beta1_and_gamma_are_sound(arm, sampled_arm, region: str, key: str) -> None:
    certified, sampled = float(Fraction(arm[1][region]["claims"][key])), sampled_arm[region][key]
    # by hand at θ̂ → θ = θ*: Δf ≈ M⁻¹∇u·δ, q ≈ ∇A·δ, the Jacobians' ratio is about 24 (β1) and 18 (γ)
    assert (20 < sampled < 30) if key == "beta1" else (15 < sampled < 25)
    assert sampled <= certified, (certified, sampled)


@pytest.mark.parametrize("region", ["core", "core2"])
def test_arm_beta1_and_gamma_within_1_25_of_their_sampled_best(arm, sampled_arm, region: str) -> None:
    # 1.5× to 2.4× with R's first-order model on 32 uniform boxes; the models of Q⁻¹, R = D·Q⁻¹ and
    # U = ∇_x q·R with their second-order terms bounded pair by pair, on a cover cut where the models'
    # remainders are widest, bring both within 1.25×
    for key in ("beta1", "gamma"):
        certified, sampled = float(Fraction(arm[1][region]["claims"][key])), sampled_arm[region][key]
        assert certified <= 1.25 * sampled, (key, certified, sampled)


@pytest.mark.parametrize("far", [False, True])
def test_on_a_small_box_the_leaf_check_refuses_bounds_below_the_ratios_sampled_there(arm, far: bool) -> None:
    # θ near θ* and θ̂ 0.001 from it (the Jacobians' ratios), or θ̂ 0.2 from θ (the secant's): a bound 1 %
    # below the largest ratio sampled on the box is not proved (the kernel's model of R holds every R
    # there). Near the diagonal one 20 % above is (the model is tight on small boxes); far from it the
    # kernel bounds ‖2PR‖ over every direction of z − h, where the ratio sees only the one direction there,
    # so no upper bound is asserted
    st = composite.instantiate(arm[1]["core"], read_system(arm[0]["system"]), "certificate")
    lows = np.array([-0.1, -0.1, 1.47, -0.1, 0.095 if far else -0.099, 0.095 if far else -0.099,
                     1.665 if far else 1.471, 0.095 if far else -0.099])
    box = [(fmpq(int(round(lo * 1000)), 1000), fmpq(int(round(lo * 1000)) + 5, 1000)) for lo in lows]
    pts = lows[:, None] + np.random.default_rng(3).random((8, 4000)) * 0.005
    mats = composite.leaf_matrices(st, box)
    for key, ratio in zip(("beta1", "gamma"), interconnection(pts), strict=True):
        for factor, proved in ((0.99, False), *(() if far else ((1.2, True),))):
            bound = Fraction(float(ratio.max()) * factor).limit_denominator(10**6)
            k = {**st.d["constants"], key: fmpq(bound.numerator, bound.denominator)}
            try:
                composite.bounds_hold(k, mats, "", (key,))
                assert proved, (key, bound)
            except (Outcome, Undecidable):
                assert not proved, (key, bound)


def test_arm_gamma_one_percent_below_is_not_verified(arm) -> None:
    doc = {**arm[0], "certificates": [arm[1]["core"]]}
    gamma = str(Fraction(arm[1]["core"]["claims"]["gamma"]) * Fraction(99, 100))
    lowered = tamper(doc, lambda d: (inst(d)["constants"].update(gamma=gamma), claims(d).update(gamma=gamma)))
    assert assert_not_verified(lowered, "constants") in ("rejected", "inconclusive")


def test_the_manifold_bound_needs_an_affine_manifold() -> None:
    # slow_manifold_trig.sys declares z = h(x) = 2·sin(x): ∇h = 2·cos(x) is not constant, so no bound (None)
    doc = json.loads((PROOFS / "slow_manifold_trig.cert.json").read_text(encoding="utf-8"))
    cert = next(c for c in doc["certificates"] if c["kind"] == "singular_perturbation_lyapunov")
    assert cert["instantiation"]["manifold"] == ["2*sin(x)"]
    st = composite.instantiate(cert, read_system(doc["system"]), "certificate")
    assert composite.manifold_bound(st, 0, [(fmpq(-1, 10), fmpq(1, 10)), (fmpq(2), fmpq(2))]) is None
