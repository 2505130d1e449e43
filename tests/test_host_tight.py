"""Tight HOST constants (issue 21): host_r2's committed c, Z1, Z2 against their extremes sampled here on the
homogeneous unit sphere (numpy, with I, P = ∂I/∂z2, u0 and ∇V1 written out by hand from systems/host_r2.sys),
d against the re-derived formula at those sampled extremes, and the kernel's rejection of a c or d pushed
1 % past what it proves."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest
from helpers import PROOFS, assert_not_verified, assert_verified, claims, inst, tamper

K_P = K_I = 1  # host_r2.sys


def sphere() -> tuple[np.ndarray, np.ndarray]:
    """Points of the unit sphere max(|z1|^(1/3), |z2|^(1/2)) = 1 (weights 3, 2): |z1| = 1 or |z2| = 1."""
    t = np.linspace(-1, 1, 100001)
    one = np.ones_like(t)
    return np.concatenate([one, -one, t, t]), np.concatenate([t, t, one, -one])


def sampled() -> dict[str, float]:
    """On the sphere, with ξ = 0: c = inf −V̇1/V1^(1/2), Z2 = sup u0²/V1, Z1 = sup |z2·∂_2V1|/V1, where
    I = 3z1² + 3·sign(z1)|z1|^(4/3)z2 + |z2|³, ∂_1I = 6z1 + 4|z1|^(1/3)z2, ∂_2I = P = 3·sign(z1)|z1|^(4/3) +
    3z2|z2|, V1 = I^(1/3), ∇V1 = I^(−2/3)∇I/3, u0 = −3·sign(P)|P|^(1/4), V̇1 = ∂_1V1·z2 + k_P·∂_2V1·u0."""
    z1, z2 = sphere()
    i = 3 * z1**2 + 3 * np.sign(z1) * np.abs(z1) ** (4 / 3) * z2 + np.abs(z2) ** 3
    p = 3 * np.sign(z1) * np.abs(z1) ** (4 / 3) + 3 * z2 * np.abs(z2)
    d1, d2 = (6 * z1 + 4 * np.abs(z1) ** (1 / 3) * z2) / (3 * i ** (2 / 3)), p / (3 * i ** (2 / 3))
    u0, v1 = -3 * np.sign(p) * np.abs(p) ** 0.25, i ** (1 / 3)
    return {"c": float(np.min(-(d1 * z2 + K_P * d2 * u0) / np.sqrt(v1))), "Z2": float(np.max(u0**2 / v1)),
            "Z1": float(np.max(np.abs(z2 * d2) / v1))}


@pytest.fixture(scope="module")
def host_r2() -> dict:
    return json.loads((PROOFS / "host_r2.cert.json").read_text(encoding="utf-8"))


def test_host_r2_c_z1_z2_are_within_the_targets_of_their_sampled_extremes(host_r2) -> None:
    k = {key: float(Fraction(v)) for key, v in host_r2["certificates"][0]["claims"].items()}
    best = sampled()
    assert 0.8 * best["c"] <= k["c"] <= best["c"]  # a c above the sampled infimum would be false
    for key in ("Z1", "Z2"):
        assert best[key] <= k[key] <= 1.25 * best[key]
    # d: the re-derived formula min(c, A·k_I)·(2/3)^(2/3), A = c/(2(k_P²Z2/(2k_I) + k_I·Z1)) (the Zm bound
    # does not bind: A·Zm < 1/2), at the sampled extremes
    a = best["c"] / (2 * (K_P**2 * best["Z2"] / (2 * K_I) + K_I * best["Z1"]))
    assert k["A"] * k["Zm"] < 0.5 and k["d"] >= 0.8 * min(best["c"], a * K_I) * (2 / 3) ** (2 / 3)


def test_host_r2_c_and_d_one_percent_up_are_not_verified(host_r2) -> None:
    assert_verified(host_r2)
    for key, step in (("c", "z_sphere"), ("d", "constants")):
        up = str(Fraction(host_r2["certificates"][0]["claims"][key]) * Fraction(101, 100))
        bad = tamper(host_r2, lambda d, key=key, up=up: (inst(d)["constants"].update({key: up}),
                                                          claims(d).update({key: up})))
        assert assert_not_verified(bad, step) in ("rejected", "inconclusive")
