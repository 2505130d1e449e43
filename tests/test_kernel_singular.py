"""singular_perturbation certificates written by hand: the Hurwitz conditions and ε* derived in the
comments, each certificate verified, each tampering rejected (or inconclusive) at the obligation that fails;
numpy's eigenvalues of A(ε) as a second method."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from flint import fmpq, fmpq_mat, fmpq_poly
from helpers import failing_obligation, inst, tamper
from helpers import singular_system as system

from certify.kernel import system_hash, verify_document
from certify.kernel.roots import hurwitz_determinants, hurwitz_failure, interpolate, positive_part
from certify.kernel.singular import hurwitz_conditions

Doc = dict[str, Any]
ORDER = ["equilibrium", "linearization", "A22_invertible", "A22_hurwitz", "reduced_hurwitz", "eps_star"]


def document(sys: Doc, blocks: dict[str, list[list[Any]]], bracket: tuple[str, str, str] | None,
             equilibrium: str | None = None) -> Doc:
    eps_star = None if bracket is None else {"interval": list(bracket[:2]), "condition": bracket[2]}
    cert = {"id": "singular_perturbation" + (f"@{equilibrium}" if equilibrium else ""),
            "kind": "singular_perturbation", "name": None,
            "theorem": {"name": "Linear singular perturbation theorem", "citation": "Kokotović et al. 1986"},
            "instantiation": {"equilibrium": equilibrium, **blocks, "eps_star": eps_star},
            "claims": {"eps_star": "inf" if bracket is None else list(bracket[:2])},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in ORDER]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def verdicts(doc: Doc) -> tuple[str, dict[str, tuple[str, str]]]:
    v = verify_document(doc)
    assert v.error is None, v.error
    c = v.certificates[0]
    return c.verdict, {o.name: (o.verdict, o.detail) for o in c.obligations}


# Example 1 of seed 001 at the origin (x = u = 0), by hand: f = u + (1 + u⁴)x has ∂f/∂x = 1 + u⁴ = 1 and
# ∂f/∂u = 4u³x + 1 = 1; g = −(u + (2 + u⁴)x)/(1 + 4u³x) has, since its numerator h vanishes at the origin,
# ∂g = −∂h/(1 + 4u³x) = −(2 + u⁴, 1 + 4u³x) = (−2, −1). So ẋ = x + u, εu̇ = −2x − u:
# det([[s − 1, −1], [2, εs + 1]]) = εs² + (1 − ε)s + 1, Δ₁ = 1 − ε, Δ₂ = Δ₁·1: Hurwitz iff ε < 1, ε* = 1.
EXAMPLE_1 = system(["x", "u"], ["u"], ["u + (1 + u^4)*x", "-(u + (2 + u^4)*x)/(1 + 4*u^3*x)"],
                   [{"name": "origin", "state": [["x", "0"], ["u", "0"]], "input": []}])
EXAMPLE_1_BLOCKS = {"A11": [["1"]], "A12": [["1"]], "A21": [["-2"]], "A22": [["-1"]]}

# ẋ = 2x + z, εż = −3x − z: A22 = −1, A0 = 2 − 1·(−1)⁻¹·(−3) = −1, both Hurwitz;
# det([[s − 2, −1], [3, εs + 1]]) = εs² + (1 − 2ε)s + 1: Δ₁ = 1 − 2ε, Δ₂ = Δ₁, ε* = 1/2.
HALF = system(["x", "z"], ["z"], ["2*x + z", "-3*x - z"])
HALF_BLOCKS = {"A11": [["2"]], "A12": [["1"]], "A21": [["-3"]], "A22": [["-1"]]}

# Two fast states: ẋ = −x + z1, εż1 = z2, εż2 = −4x − z1 − z2. A22 = [[0, 1], [−1, −1]] (s² + s + 1),
# A22⁻¹ = [[−1, −1], [1, 0]], A0 = −1 − [1, 0]·A22⁻¹·[0; −4] = −1 − 4 = −5. By cofactors,
# det([[s + 1, −1, 0], [0, εs, −1], [4, 1, εs + 1]]) = (s + 1)(ε²s² + εs + 1) + 4
#   = ε²s³ + (ε² + ε)s² + (ε + 1)s + 5:  Δ₁ = ε(ε + 1), Δ₂ = a₁a₂ − a₀a₃ = ε(ε + 1)² − 5ε² = ε(ε² − 3ε + 1),
# Δ₃ = 5Δ₂. Without their factors ε: ε + 1, ε² − 3ε + 1, 5(ε² − 3ε + 1); ε* = (3 − √5)/2 ≈ 0.381966.
GOLDEN = system(["x", "z1", "z2"], ["z1", "z2"], ["-x + z1", "z2", "-4*x - z1 - z2"])
GOLDEN_BLOCKS = {"A11": [["-1"]], "A12": [["1", "0"]], "A21": [["0"], ["-4"]],
                 "A22": [["0", "1"], ["-1", "-1"]]}
GOLDEN_STAR = (3 - math.sqrt(5)) / 2


def full_matrix(blocks: dict[str, list[list[Any]]], eps: float) -> np.ndarray:
    """A(ε) = [[A11, A12], [A21/ε, A22/ε]] in floating point."""
    f = {k: np.array([[float(fmpq(*map(int, e.split("/")))) if "/" in e else float(e) for e in row]
                      for row in m]) for k, m in blocks.items()}
    return np.block([[f["A11"], f["A12"]], [f["A21"] / eps, f["A22"] / eps]])


def test_example_1_at_the_origin_is_verified_with_eps_star_1() -> None:
    doc = document(EXAMPLE_1, EXAMPLE_1_BLOCKS, ("999/1000", "1", "Delta_1"), "origin")
    v = verify_document(doc).certificates[0]
    assert v.verdict == "verified", [o.detail for o in v.obligations]
    assert "ε* ∈ [0.999, 1]" in v.statement and "locally exponentially stable" in v.statement
    assert "Δ_1 ≤ 0" in v.statement
    assert v.conclusion == "'origin' locally exponentially stable for every ε in (0, 0.999]"


def test_half_bracket_verified_and_tampered_brackets_rejected_at_eps_star() -> None:
    doc = document(HALF, HALF_BLOCKS, ("49/100", "51/100", "Delta_1"))
    v = verify_document(doc).certificates[0]
    assert v.verdict == "verified", [o.detail for o in v.obligations]
    assert "globally exponentially stable" in v.statement and "ε* ∈ [0.49, 0.51]" in v.statement
    # a above ε* = 1/2: Δ₁ = 1 − 2ε has its root in (0, a]
    name, detail = failing_obligation(
        tamper(doc, lambda d: inst(d)["eps_star"].update(interval=["51/100", "52/100"])))
    assert name == "eps_star" and "root(s) in (0, 51/100]" in detail
    # b below ε*: Δ₁(b) > 0 does not show instability
    name, detail = failing_obligation(
        tamper(doc, lambda d: inst(d)["eps_star"].update(interval=["48/100", "49/100"])))
    assert name == "eps_star" and "> 0 at ε = 49/100" in detail
    # a condition that does not exist (N = 2), or is not a condition's name
    for bad in ("Delta_3", "Delta_0", "D1"):
        name, detail = failing_obligation(
            tamper(doc, lambda d, bad=bad: inst(d)["eps_star"].update(condition=bad)))
        assert name == "eps_star" and "Delta_1 … Delta_2" in detail
    # claiming ε* = +∞
    name, detail = failing_obligation(tamper(doc, lambda d: inst(d).update(eps_star=None)))
    assert name == "eps_star" and "(0, ∞)" in detail


def test_two_fast_states_golden_eps_star_and_numpy_second_method() -> None:
    lo, hi = "381966011/1000000000", "381966012/1000000000"
    assert float(fmpq(381966011, 10**9)) < GOLDEN_STAR < float(fmpq(381966012, 10**9))  # the closed form
    doc = document(GOLDEN, GOLDEN_BLOCKS, (lo, hi, "Delta_2"))
    v = verify_document(doc).certificates[0]
    assert v.verdict == "verified", [o.detail for o in v.obligations]
    # second method: the eigenvalues of A(ε) just below a and just above b
    a, b = 381966011e-9, 381966012e-9
    assert np.linalg.eigvals(full_matrix(GOLDEN_BLOCKS, a)).real.max() < 0
    assert np.linalg.eigvals(full_matrix(GOLDEN_BLOCKS, b)).real.max() > 0
    # Δ₁ = ε(ε + 1) never fails: naming it is rejected
    name, detail = failing_obligation(tamper(doc, lambda d: inst(d)["eps_star"].update(condition="Delta_1")))
    assert name == "eps_star" and "Delta_1(ε) = ε + 1" in detail
    # the ε-free forms of the hand derivation
    j = fmpq_mat(3, 3, [-1, 1, 0, 0, 0, 1, -4, -1, -1])
    c = hurwitz_conditions(j, [False, True, True])
    assert [p.coeffs() for p in c] == [[1, 1], [1, -3, 1], [5, -15, 5]]


def test_eps_star_infinite() -> None:
    # ẋ = −x + z, εż = −z: det = (s + 1)(εs + 1) = εs² + (1 + ε)s + 1, Hurwitz for every ε > 0
    sys = system(["x", "z"], ["z"], ["-x + z", "-z"])
    blocks = {"A11": [["-1"]], "A12": [["1"]], "A21": [["0"]], "A22": [["-1"]]}
    v = verify_document(document(sys, blocks, None)).certificates[0]
    assert v.verdict == "verified" and "every ε > 0" in v.statement and "ε* = +∞" in v.statement
    for eps in (1e-6, 1.0, 1e6):
        assert np.linalg.eigvals(full_matrix(blocks, eps)).real.max() < 0
    # a finite bracket cannot name a failing condition
    name, detail = failing_obligation(document(sys, blocks, ("1", "2", "Delta_1")))
    assert name == "eps_star" and "> 0 at ε = 2" in detail


def test_a22_not_hurwitz_is_rejected_with_the_reason() -> None:
    # ẋ = −x, εż = x + z: A22 = 1 (the boundary layer is unstable), A0 = −1 − 0 = −1
    sys = system(["x", "z"], ["z"], ["-x", "x + z"])
    blocks = {"A11": [["-1"]], "A12": [["0"]], "A21": [["1"]], "A22": [["1"]]}
    overall, obs = verdicts(document(sys, blocks, ("1/10", "1/5", "Delta_1")))
    assert overall == "rejected"
    assert obs["A22_hurwitz"][0] == "rejected" and "A22 is not Hurwitz" in obs["A22_hurwitz"][1]
    assert obs["reduced_hurwitz"][0] == "verified"
    # det = (s + 1)(εs − 1) = εs² + (ε − 1)s − 1: Δ₁ = ε − 1 < 0 near 0, no bracket holds
    assert obs["eps_star"][0] == "rejected"


def test_singular_a22_and_unstable_reduced_system() -> None:
    # ẋ = −x + z, εż = x: A22 = 0 is singular, so A0 is undefined
    sys = system(["x", "z"], ["z"], ["-x + z", "x"])
    blocks = {"A11": [["-1"]], "A12": [["1"]], "A21": [["1"]], "A22": [["0"]]}
    _, obs = verdicts(document(sys, blocks, ("1/10", "1/5", "Delta_1")))
    assert obs["A22_invertible"][0] == "rejected" and "det A22 = 0" in obs["A22_invertible"][1]
    assert obs["reduced_hurwitz"][0] == "inconclusive"
    # ẋ = x + z, εż = −x − z: A0 = 1 − 1 = 0 is not Hurwitz
    sys = system(["x", "z"], ["z"], ["x + z", "-x - z"])
    blocks = {"A11": [["1"]], "A12": [["1"]], "A21": [["-1"]], "A22": [["-1"]]}
    _, obs = verdicts(document(sys, blocks, ("1/10", "1/5", "Delta_1")))
    assert obs["reduced_hurwitz"][0] == "rejected" and "A0" in obs["reduced_hurwitz"][1]


def test_tampered_linearization_equilibrium_claims_and_schema() -> None:
    doc = document(HALF, HALF_BLOCKS, ("49/100", "51/100", "Delta_1"))
    name, detail = failing_obligation(tamper(doc, lambda d: inst(d).update(A21=[["-4"]])))
    assert name == "linearization" and "A21[0][0] = -3" in detail
    moved = tamper(doc, lambda d: d["system"]["dynamics"][0].__setitem__(1, "2*x + z + 1"))
    assert failing_obligation(moved)[0] == "equilibrium"
    claims = tamper(doc, lambda d: d["certificates"][0]["claims"].update(eps_star="inf"))
    assert failing_obligation(claims)[0] == "claims"
    no_fast = tamper(doc, lambda d: d["system"].update(fast=[], perturbation=None))
    assert failing_obligation(no_fast)[0] == "schema"
    reversed_bracket = tamper(doc, lambda d: inst(d)["eps_star"].update(interval=["1/2", "1/4"]))
    assert "0 < a < b" in failing_obligation(reversed_bracket)[1]
    # equilibrium null needs the closed loop affine as written
    nonlinear = tamper(doc, lambda d: d["system"]["dynamics"][0].__setitem__(1, "2*x + z + x^2"))
    assert failing_obligation(nonlinear)[0] == "equilibrium"


def test_irrational_linearization_is_inconclusive() -> None:
    sys = system(["x", "z"], ["z"], ["-x + z", "-c*z"], parameters=[["c", "sqrt(2)"]])
    blocks = {"A11": [["-1"]], "A12": [["1"]], "A21": [["0"]], "A22": [[["-14143/10000", "-14142/10000"]]]}
    overall, obs = verdicts(document(sys, blocks, None))
    assert overall == "inconclusive" and obs["linearization"][0] == "verified"
    assert obs["A22_hurwitz"][0] == "inconclusive" and "rational" in obs["A22_hurwitz"][1]


@pytest.mark.parametrize("seed", [11, 23, 112, 113, 142, 187])
def test_conditions_agree_with_eigenvalues_on_random_systems(seed: int) -> None:
    """Second method: Hurwitz ⇔ every condition > 0, against numpy's eigenvalues of A(ε) on a grid. The
    seeds give random 2 + 2 systems with A22 and A0 Hurwitz (numpy) whose ε* lies below, inside or above
    the grid."""
    j = np.random.default_rng(seed).integers(-3, 4, size=(4, 4))
    c = hurwitz_conditions(fmpq_mat(4, 4, [int(x) for x in j.flatten()]), [False, False, True, True])
    outcomes = set()
    for e in [fmpq(k, 64) for k in range(1, 257, 5)]:
        a = j * np.array([1, 1, 1 / float(e), 1 / float(e)])[:, None]
        rightmost = np.linalg.eigvals(a).real.max()
        if abs(rightmost) > 1e-6:
            assert (rightmost < 0) == all(p(e) > 0 for p in c), (seed, e)
            outcomes.add(bool(rightmost < 0))
    assert outcomes == ({True} if seed == 113 else {True, False})


def test_root_helpers_on_closed_forms() -> None:
    # (s + 1)³ = s³ + 3s² + 3s + 1: Δ₁ = 3, Δ₂ = 3·3 − 1·1 = 8, Δ₃ = 1·8
    assert hurwitz_determinants([fmpq(1), fmpq(3), fmpq(3), fmpq(1)]) == [3, 8, 8]
    assert hurwitz_failure(fmpq_poly([1, 3, 3, 1])) is None
    assert hurwitz_failure(-fmpq_poly([1, 3, 3, 1])) is None  # −p has the same roots
    # (s + 1)(s² + 1) = s³ + s² + s + 1 has roots ±j: Δ₂ = 1·1 − 1·1 = 0
    assert hurwitz_failure(fmpq_poly([1, 1, 1, 1])) == (2, 0)
    assert hurwitz_failure(fmpq_poly([1, -1, 1])) == (1, -1)  # s² − s + 1: roots in Re s > 0
    # the parabola through (1, 1), (2, 4), (3, 9); a cubic through four points
    assert interpolate([(fmpq(k), fmpq(k * k)) for k in (1, 2, 3)]) == fmpq_poly([0, 0, 1])
    cubic = fmpq_poly([fmpq(1, 2), -3, 0, 7])
    assert interpolate([(fmpq(k), cubic(fmpq(k))) for k in (-1, 0, 2, 5)]) == cubic
    assert interpolate([(fmpq(k), cubic(fmpq(k))) for k in (-1, 0, 2)]) != cubic  # too few points
    # ε²(ε − 2) without ε²
    assert positive_part(fmpq_poly([0, 0, -2, 1])) == fmpq_poly([-2, 1])
    assert positive_part(fmpq_poly([0])).is_zero()
