"""sliding_mode certificates tampered with: the generated certificates of smc_dynamic (first-order law), sta
and host_r1_perturbed (super-twisting law), each changed as an attacker would (the system rehashed, the claims
kept consistent where the change is not about them) and rejected at the obligation docs/formats.md names
for it; the expected failures forced past the generator are rejected too.

Every threshold below is derived by hand in the comments or recomputed with numpy, never read off the
kernel: a constant is lowered below the value of its quantity at a point of the box, and the cover is then
bisected down to that point (``pinned``) so that the kernel's enclosure there is provably above it."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from helpers import (
    SYSTEMS,
    assert_not_verified,
    assert_rejected,
    assert_verified,
    block_bounds,
    claims,
    gain_margin,
    inst,
    made,
    matrix,
    obligation,
    q,
    sta_model,
    tamper,
)

from certify.dsl import load

Doc = dict[str, Any]


@pytest.fixture(scope="module")
def docs() -> dict[str, Doc]:
    return {"smc": made("smc_dynamic.sys")[2], "sta": made("sta.sys")[2],
            "host": made("host_r1_perturbed.sys", 7)[2]}


def coordinates(doc: Doc) -> list[str]:
    """The names of the cover's coordinates: the block states in system order, s (then ζ2)."""
    i = inst(doc)
    inside = {x for b in i["exogenous"] + i["iss"] for x in b["states"]}
    names = [x for x in doc["system"]["states"] if x in inside] + ["s"]
    return names + (["zeta2"] if i["law"] == "super_twisting" else [])


def box_of(doc: Doc) -> list[tuple[Fraction, Fraction]]:
    i, bounds = inst(doc), block_bounds(doc)
    bounds.update(s=q(i["level"]), zeta2=q(i["zeta_bound"]) if i["zeta_bound"] is not None else Fraction(0))
    return [(-bounds[x], bounds[x]) for x in coordinates(doc)]


def pinned(doc: Doc, point: dict[str, float], depth: int = 40) -> Any:
    """A cover of the certificate's box that halves the coordinates of ``point`` in turn, each time keeping
    the half that holds the point apart: its last leaf is a small box around the point."""
    names = coordinates(doc)
    dims = [names.index(x) for x in point]

    def build(box: list[tuple[Fraction, Fraction]], level: int) -> Any:
        if level == depth:
            return "bounds"
        d = dims[level % len(dims)]
        lo, hi = box[d]
        mid = (lo + hi) / 2
        if point[names[d]] <= mid:
            return [d, build(box[:d] + [(lo, mid)] + box[d + 1:], level + 1), "bounds"]
        return [d, "bounds", build(box[:d] + [(mid, hi)] + box[d + 1:], level + 1)]
    return build(box_of(doc), 0)


def bound_of(doc: Doc, state: str) -> float:
    return float(block_bounds(doc)[state])


def lowered(doc: Doc, key: str, value: float, point: dict[str, float]) -> Doc:
    """``doc`` with the constant ``key`` set to ``value`` and a cover pinned at ``point``; the other
    constants are raised to 1000 so that they are decided on every leaf (an undecided constant ends its
    leaf's check before the next one is looked at). The claims follow the constants (and the first-order
    reaching time c/(ρ − δ), when ρ > δ)."""
    def change(d: Doc) -> None:
        text = str(Fraction(value).limit_denominator(10 ** 6))
        for other in inst(d)["constants"]:
            inst(d)["constants"][other] = claims(d)[other] = text if other == key else "1000"
        rho = q(inst(d)["gains"].get("rho", 0))
        if inst(d)["law"] == "first_order" and rho > q(text):
            claims(d)["reaching_time"] = str(q(inst(d)["level"]) / (rho - q(text)))
        inst(d)["cover"] = pinned(d, point)
    return tamper(doc, change)


def test_the_generated_certificates_verify(docs):
    for doc in docs.values():
        assert_verified(doc)


# ---- partition --------------------------------------------------------------------------------------------

def add_z1_block(d: Doc) -> None:
    inst(d)["exogenous"].append({"states": ["z1"], "P": [["1"]], "level": "1", "bounds": ["1"]})


@pytest.mark.parametrize(("name", "change", "words"), [
    ("smc", lambda d: inst(d).update(sliding="om + z1 + z2 + z1^2"), "σ(x) ≡ Σ aⱼxⱼ"),
    ("sta", lambda d: inst(d).update(sliding="om + z1 + z2 + z1*e1"), "σ(x) ≡ Σ aⱼxⱼ"),
    ("smc", lambda d: inst(d).update(sliding="om + z1"), "does not depend on 'z2'"),
    ("host", lambda d: inst(d).update(integral="z", state="xi"), "does not depend on 'xi'"),
    ("sta", lambda d: inst(d).update(perturbation=inst(d)["perturbation"] + " + v/100"),
     "integral state 'v' appears in Δ"),
    ("host", lambda d: inst(d).update(perturbation=inst(d)["perturbation"] + " + xi^2/100"),
     "integral state 'xi' appears in Δ"),
    ("sta", lambda d: inst(d).update(sliding="om + z1 + z2 + v"), "depends on the integral state 'v'"),
])
def test_partition_rejects(docs, name, change, words):
    assert_rejected(tamper(docs[name], change), "partition", words)


# Each state is z_s, v or in exactly one block: read with the instantiation (a state in no block has no
# coordinate in the cover, so the later obligations could not even be evaluated).
@pytest.mark.parametrize(("name", "change", "words"), [
    ("smc", lambda d: inst(d).update(exogenous=[]), "in none: ['e1', 'e2']"),
    ("host", lambda d: inst(d).update(exogenous=[]), "in none: ['e1', 'e2']"),
    ("smc", add_z1_block, "in two places: ['z1']"),
    ("sta", add_z1_block, "in two places: ['z1']"),
    ("sta", lambda d: inst(d)["iss"][0].update(states=["z1", "z1"]), "in two places: ['z1']"),
    ("smc", lambda d: inst(d).update(state="e1"), "in two places: ['e1']"),
    ("host", lambda d: inst(d).update(integral="e1"), "in two places: ['e1']"),
])
def test_a_state_in_no_block_or_in_two_is_rejected_at_schema(docs, name, change, words):
    assert_rejected(tamper(docs[name], change), "schema", "each state must be", words)


@pytest.mark.parametrize(("name", "change", "step"), [
    # p22 = 0: P_s is not positive definite, but claims (k = c·det P_s/p22) divides by it.
    pytest.param("sta", lambda d: inst(d)["P_s"][1].__setitem__(1, "0"), "P_s"),
    pytest.param("smc", lambda d: inst(d).update(law=["first_order"]), "schema"),
])
def test_a_malformed_certificate_is_a_verdict_not_an_exception(docs, name, change, step):
    assert_rejected(tamper(docs[name], change), step)


def test_a_sliding_variable_that_the_law_does_not_use_is_not_verified(docs):
    # s = z1 + z2 (om dropped) is still linear, but sign(z1 + z2 + om) in the dynamics is not sign(s):
    # the law identity cannot be read (inconclusive), and the ISS block's ż1 = z2 = s − z1 − om ≢ A·y + B·s
    # (residual om) is rejected.
    doc = tamper(docs["smc"], lambda d: inst(d).update(sliding="z1 + z2"))
    assert assert_not_verified(doc, "sliding_identity") == "rejected"
    verdict, detail = obligation(doc, "iss")
    assert verdict == "rejected" and "ḟ_z1" in detail and "residual is 1*om" in detail, detail


# ---- the law identities -----------------------------------------------------------------------------------

def gains(**values: str) -> Any:
    return lambda d: inst(d)["gains"].update(values)


@pytest.mark.parametrize(("name", "change", "step"), [
    ("smc", gains(rho="2"), "sliding_identity"),
    ("smc", gains(rho="1/2"), "sliding_identity"),
    ("sta", gains(alpha1="4"), "sliding_identity"),
    ("sta", gains(mu="1/4"), "sliding_identity"),
    ("sta", gains(beta="2"), "sliding_identity"),
    ("host", gains(beta="1"), "sliding_identity"),
    ("sta", gains(alpha2="3"), "integral_identity"),
    ("host", gains(alpha2="1"), "integral_identity"),
    # α1/μ kept (6/(2/5) = 3/(1/5)) but α2/(2μ²) = 2/(2/25) becomes 2/(8/25): only v̇ is wrong.
    ("sta", gains(alpha1="6", mu="2/5"), "integral_identity"),
    # α2/(2μ²β) = 2/(2·(1/4)·2) = 2 both ways, but α1/μ = 1/(1/2) = 2 becomes 1/(1/4) = 4.
    ("host", gains(mu="1/4", alpha2="1/2"), "sliding_identity"),
])
def test_a_changed_gain_breaks_a_law_identity(docs, name, change, step):
    assert_rejected(tamper(docs[name], change), step, "≡")


# ---- exogenous and ISS blocks -----------------------------------------------------------------------------

def exo(**values: Any) -> Any:
    return lambda d: inst(d)["exogenous"][0].update(values)


def iss(**values: Any) -> Any:
    return lambda d: inst(d)["iss"][0].update(values)


# smc_dynamic and sta share the ISS block y = (z1, om), ẏ = A·y + B·s with A = [[−1, −1], [1, −2]] (ż1 =
# z2 = s − z1 − om, ȯm = z1 − 2·om) and B = (1, 0), and P = [[4/9, −1/18], [−1/18, 5/18]] solves
# AᵀP + PA = −I (checked below with numpy), so q = 1 is exact; det P = 20/162 − 1/324 = 39/324, so
# P⁻¹ = (324/39)·[[5/18, 1/18], [1/18, 4/9]]; PB = (4/9, −1/18), |PB|² = 16/81 + 1/324 = 65/324.
P_ISS = [[Fraction(4, 9), Fraction(-1, 18)], [Fraction(-1, 18), Fraction(5, 18)]]


def test_the_iss_block_is_the_plant_with_its_lyapunov_matrix(docs):
    for name in ("smc", "sta"):
        (block,) = inst(docs[name])["iss"]
        assert block["states"] == ["z1", "om"]
        a, p = matrix(block["A"]), matrix(block["P"])
        np.testing.assert_array_equal(a, [[-1, -1], [1, -2]])
        assert [q(x) for x in block["B"]] == [1, 0]
        assert [[q(x) for x in row] for row in block["P"]] == P_ISS
        np.testing.assert_allclose(a.T @ p + p @ a, -np.eye(2), atol=1e-15)


def iss_need(doc: Doc) -> Fraction:
    """4·λ̄·|PB|²·c²/q², the level below which the ISS block is rejected."""
    (block,) = inst(doc)["iss"]
    return 4 * q(block["lambda_max"]) * Fraction(65, 324) * q(inst(doc)["level"]) ** 2 / q(block["q"]) ** 2


def p_iss_inverse_diagonal() -> list[Fraction]:
    det = P_ISS[0][0] * P_ISS[1][1] - P_ISS[0][1] ** 2
    return [P_ISS[1][1] / det, P_ISS[0][0] / det]


def test_exogenous_block_rejects(docs):
    # P = diag(2, 1): d/dt (2e1² + e2²) = 4e1e2 − 2e2e1 = 2e1e2 ≢ 0 (and the box still holds the set).
    assert_rejected(tamper(docs["smc"], exo(P=[["2", "0"], ["0", "1"]])), "exogenous", "d/dt (eᵀPe) ≡ 0")
    assert_rejected(tamper(docs["host"], exo(P=[["1", "0"], ["0", "2"]])), "exogenous", "≡ 0")
    # P = I, r = 1: max |e1| on the disc is 1 > 99/100.
    assert_rejected(tamper(docs["sta"], exo(bounds=["99/100", "100001/100000"])), "exogenous",
                    "the bound 99/100 of e1")
    assert_rejected(tamper(docs["host"], exo(level="101/100")), "exogenous", "the bound")
    assert_rejected(tamper(docs["smc"], exo(level="0")), "exogenous", "not positive")


def test_iss_block_rejects(docs):
    smc = docs["smc"]
    assert_rejected(tamper(smc, iss(A=[["-2", "-1"], ["1", "-2"]])), "iss", "ḟ_z1")
    assert_rejected(tamper(smc, iss(A=[["-1", "-1"], ["1", "-1"]])), "iss", "ḟ_om")
    assert_rejected(tamper(docs["sta"], iss(B=["1", "1"])), "iss", "ḟ_om")
    # max |z1| on {yᵀPy ≤ r} is (r·(P⁻¹)₁₁)^(1/2); a bound 1/1000 below it is too small.
    r = q(inst(smc)["iss"][0]["level"])
    short = math.sqrt(r * p_iss_inverse_diagonal()[0]) - 1e-3
    assert_rejected(tamper(smc, iss(bounds=[str(Fraction(short).limit_denominator(10 ** 6)), "2"])), "iss",
                    "the bound")
    # r·q² > 4·λ̄·|PB|²·c² is strict: r at and below the threshold are rejected.
    for level in (iss_need(smc), iss_need(smc) * Fraction(99, 100)):
        assert_rejected(tamper(smc, iss(level=str(level))), "iss", "r·q²")
    # λmax(P) is the larger root of λ² − (13/18)λ + 39/324 (numpy); 99/100 of it is too small.
    lam = float(np.linalg.eigvalsh(np.array(P_ISS, dtype=float)).max())
    assert lam == pytest.approx((13 / 18 + math.sqrt((13 / 18) ** 2 - 4 * 39 / 324)) / 2)
    low = str(Fraction(0.99 * lam).limit_denominator(10 ** 6))
    assert_rejected(tamper(smc, iss(lambda_max=low)), "iss", "λmax(P) ≤ λ̄")
    # −(AᵀP + PA) = I, so q = 2 fails and q = 0 is not positive.
    assert_rejected(tamper(docs["sta"], iss(q="2")), "iss", "−(AᵀP + PA) ⪰ q·I")
    assert_rejected(tamper(docs["sta"], iss(q="0")), "iss", "not positive")


def test_the_iss_level_threshold_is_the_hand_formula(docs):
    # Just above the threshold, with the box widened to hold the larger set, the block verifies.
    smc = docs["smc"]
    level = iss_need(smc) * Fraction(1001, 1000)
    inverse = p_iss_inverse_diagonal()
    widened = [str(Fraction(math.sqrt(level * x) * 1.001).limit_denominator(10 ** 6)) for x in inverse]
    verdict, detail = obligation(tamper(smc, iss(level=str(level), bounds=widened)), "iss")
    assert verdict == "verified", detail


# ---- P_s --------------------------------------------------------------------------------------------------

def test_p_s_rejects(docs):
    sta = docs["sta"]
    # [[1, −1], [−1, 3]] is positive definite but A_sᵀP + PA_s has (2, 2) entry −1 + … ≠ −1.
    assert_rejected(tamper(sta, lambda d: inst(d).update(P_s=[["1", "-1"], ["-1", "3"]])), "P_s", "not −I")
    # λmax([[1, −1], [−1, 2]]) = (3 + √5)/2 = 2.618…
    assert_rejected(tamper(sta, lambda d: inst(d).update(lambda_max="13/5")), "P_s", "λmax(P_s) ≤ λ̄_s")
    # k·(P_s⁻¹)₂₂ = (1/2)·(1/1) = 1/2 > (7/10)²; host: k = 5/2, (P_s⁻¹)₂₂ = 3/5, so W̄² ≥ 3/2 > (6/5)².
    assert_rejected(tamper(sta, lambda d: inst(d).update(zeta_bound="7/10")), "P_s", "W̄")
    assert_rejected(tamper(docs["host"], lambda d: inst(d).update(zeta_bound="6/5")), "P_s", "W̄")
    assert_rejected(tamper(sta, lambda d: inst(d).update(zeta_bound="-1")), "P_s", "W̄")


# ---- bounds: each constant below a value its quantity takes at a point of the box -------------------------

def sta_value(key: str, point: dict[str, float]) -> float:
    """The quantity ``key`` of sta.sys at ``point`` (test_sliding.sta_model, sympy from docs/formats.md)."""
    coords, quantities = sta_model()
    names = ["z1", "om", "e1", "e2", "s", "zeta2"]
    values = {c: point.get(n, 0.0) for c, n in zip(coords, names, strict=True)}
    return abs(float(quantities[key].subs(values)))


def test_first_order_delta_below_the_supremum_is_rejected(docs):
    # |Δ| = |e1/2 + sin(z1)/5| reaches 1/2 + sin(b_z1)/5 at e1 = 1, z1 = b_z1 (sin increases on [0, 1]).
    smc = docs["smc"]
    b = bound_of(smc, "z1")
    supremum = 1 / 2 + math.sin(b) / 5
    assert float(q(claims(smc)["delta"])) >= supremum
    doc = lowered(smc, "delta", supremum - 1e-4, {"e1": 1.0, "z1": b})
    assert_rejected(doc, "bounds", "|Δ| ≤ delta", "fails")


def test_super_twisting_constants_below_a_value_they_must_reach_are_rejected(docs):
    sta = docs["sta"]
    b_z1, b_om, w = bound_of(sta, "z1"), bound_of(sta, "om"), float(q(inst(sta)["zeta_bound"]))
    cases = [
        # Δ at e1 = 1, z1 = b_z1, om = −b_om, s = 1 (z2 = 1 − b_z1 + b_om): all three sines positive.
        ("delta", {"e1": 1.0, "z1": b_z1, "om": -b_om, "s": 1.0}, "|Δ| ≤ delta"),
        # Σ_e ∂_eΔ·f_e = (1/2)·e2 − 0·e1 = 1/2 at e2 = 1.
        ("delta_t", {"e2": 1.0}, "|∇_eΔ·f_e| ≤ delta_t"),
        # ∂Δ/∂z1 = cos(z1)/5 = 1/5 at z1 = 0.
        ("delta_z", {"z1": 0.0}, "|∂Δ/∂z1| ≤ δ_z"),
        # R0 = (cos z1/5 − cos z2/10)·z2 − (cos z2/10)·(z1 − 2om) + e2/2 at z1 = 0, om = −b_om, s = 1, e2 = 1
        # (z2 = 1 + b_om ≈ 2.17, cos z2 < 0: every term positive, ≈ 1.19).
        ("drift", {"z1": 0.0, "om": -b_om, "s": 1.0, "e2": 1.0}, "|R0| ≤ drift"),
        # R1 = (cos z2/10)·(−3⌈s⌋^(1/2) + ζ2) = (3 + W̄)/10 at s = −1, ζ2 = W̄, z1 = om = −1/2 (z2 = 0).
        ("loop", {"s": -1.0, "zeta2": w, "z1": -0.5, "om": -0.5}, "|R1| ≤ loop"),
    ]
    hand = {"delta_t": 1 / 2, "delta_z": 1 / 5, "loop": (3 + w) / 10}
    for key, point, words in cases:
        value = sta_value(key if key != "delta_z" else "delta_z z1", point)
        if key in hand:
            assert value == pytest.approx(hand[key], rel=1e-12)
        assert float(q(claims(sta)[key])) >= value
        assert_rejected(lowered(sta, key, value - 1e-2, point), "bounds", words, "fails")


def test_host_constants_below_their_hand_values_are_rejected(docs):
    host = docs["host"]
    # Δ = e1/5 + sin(z)/10 with z = s: Σ_e ∂_eΔ·f_e = e2/5 = 1/5 at e2 = 1; ∂Δ/∂z = cos(z)/10 = 1/10 at s = 0.
    assert_rejected(lowered(host, "delta_t", 0.199, {"e2": 1.0}), "bounds", "delta_t")
    assert_rejected(lowered(host, "delta_z", 0.0999, {"s": 0.0}), "bounds", "|∂Δ/∂z| ≤ δ_z")
    # Δ = 1/5 + sin(1)/10 at e1 = 1, s = 1.
    assert_rejected(lowered(host, "delta", 0.2 + math.sin(1) / 10 - 1e-4, {"e1": 1.0, "s": 1.0}), "bounds",
                    "|Δ| ≤ delta")


def test_a_wrong_cover_label_or_shape_is_rejected_at_bounds(docs):
    assert_rejected(tamper(docs["smc"], lambda d: inst(d).update(cover="above")), "bounds")
    assert_rejected(tamper(docs["sta"], lambda d: inst(d).update(cover=[0, "bounds", "above"])), "bounds",
                    "cover[2]")
    assert_rejected(tamper(docs["host"], lambda d: inst(d).update(cover=[9, "bounds", "bounds"])), "bounds")


# ---- gain -------------------------------------------------------------------------------------------------

def mu_root(doc: Doc) -> float:
    """The μ* at which μ²R̄0 + μR̄1 = (1 − η)/ρ(M), ρ(M) = |p12| + (p12² + p22²)^(1/2) (M's eigenvalues are
    p12 ± (p12² + p22²)^(1/2))."""
    c = claims(doc)
    p = [[float(q(x)) for x in row] for row in c["P_s"]]
    limit = float(1 - q(c["eta"])) / (abs(p[0][1]) + math.hypot(p[0][1], p[1][1]))
    r0, r1 = float(q(c["drift"])), float(q(c["loop"]))
    return (-r1 + math.sqrt(r1 * r1 + 4 * r0 * limit)) / (2 * r0)


def with_mu_max(value: Fraction) -> Any:
    def change(d: Doc) -> None:
        inst(d)["mu_max"] = claims(d)["mu_max"] = str(value)
    return change


@pytest.mark.parametrize("name", ["sta", "host"])
def test_gain_rejects_mu_max_beyond_the_root(docs, name):
    doc = docs[name]
    root = mu_root(doc)
    assert float(q(claims(doc)["mu_max"])) <= root
    raised = Fraction(1.01 * root).limit_denominator(10 ** 6)
    p = [[q(x) for x in row] for row in claims(doc)["P_s"]]
    r0, r1 = float(q(claims(doc)["drift"])), float(q(claims(doc)["loop"]))
    assert gain_margin(p, q(claims(doc)["eta"]), float(raised) ** 2 * r0 + float(raised) * r1) < 0
    assert_rejected(tamper(doc, with_mu_max(raised)), "gain", "(1 − η)·I", "⪰ 0 fails")


def test_gain_rejects(docs):
    sta, smc = docs["sta"], docs["smc"]
    # μ = 1/5 of sta.sys above μ_max = 1/6 (the inequality itself holds more easily at a smaller μ_max).
    assert_rejected(tamper(sta, with_mu_max(Fraction(1, 6))), "gain", "μ ≤ μ_max", "μ = 1/5")
    for eta in ("1", "3/2", "0"):
        assert_rejected(tamper(sta, lambda d, e=eta: inst(d).update(eta=e)), "gain", "0 < η < 1")
    # δ = ρ = 1: the bounds hold (δ larger), ρ > δ does not.
    assert_rejected(lowered(smc, "delta", 1.0, {"e1": 0.0}), "gain", "ρ = 1 is not above δ = 1")


# ---- claims -----------------------------------------------------------------------------------------------

def claim(**values: Any) -> Any:
    return lambda d: claims(d).update(values)


@pytest.mark.parametrize(("name", "key", "value"), [
    ("smc", "s_max", "2"), ("smc", "delta", "1/2"), ("smc", "reaching_time", "1"),
    ("sta", "s_max", "1/2"), ("sta", "k", "1"), ("sta", "v_max", "1"), ("sta", "delta", "1"),
    ("sta", "delta_t", "1"), ("sta", "delta_z", "1"), ("sta", "drift", "2"), ("sta", "loop", "1"),
    ("sta", "mu_max", "1/5"), ("sta", "eta", "1/4"), ("host", "k", "5"),
    ("host", "P_s", [["3", "-1"], ["-1", "3"]]),
    ("sta", "P_s", [["1", "-1"], ["-1", "2"], ["0", "0"]]),
])
def test_a_changed_claim_is_rejected(docs, name, key, value):
    assert_rejected(tamper(docs[name], claim(**{key: value})), "claims", f"claims.{key}")


def test_the_super_twisting_reaching_time_is_an_upper_bound(docs):
    # T ≥ 2μ(λ̄_s·k)^(1/2)/η: sta μ = 1/5, k = 1/2, η = 1/2; host μ = 1/2, k = 5/2.
    for name, mu, k in (("sta", 0.2, 0.5), ("host", 0.5, 2.5)):
        doc = docs[name]
        t = 2 * mu * math.sqrt(float(q(inst(doc)["lambda_max"])) * k) / 0.5
        assert_rejected(tamper(doc, claim(reaching_time=str(Fraction(0.999 * t).limit_denominator(10 ** 6)))),
                        "claims.reaching_time", "below")
        assert_verified(tamper(doc, claim(reaching_time=str(math.ceil(t)))))
        assert_rejected(tamper(doc, claim(reaching_time="-1")), "claims.reaching_time")


# ---- schema -----------------------------------------------------------------------------------------------

def theorem(name: str) -> Any:
    return lambda d: d["certificates"][0]["theorem"].update(name=name)


@pytest.mark.parametrize(("name", "change", "words"), [
    ("smc", theorem("Super-twisting with gain scaling"), "instantiates"),
    ("sta", theorem("Sliding mode with a dynamic sliding variable"), "instantiates"),
    ("sta", lambda d: inst(d).update(law="second_order"), "instantiation.law"),
    ("smc", lambda d: inst(d).update(law="super_twisting"), "missing key 'P_s'"),
    ("smc", lambda d: inst(d).update(integral="z1"), "no integral state"),
    ("sta", lambda d: inst(d).update(integral="w"), "not a state"),
    ("sta", lambda d: inst(d)["gains"].update(beta="0"), "must be positive"),
    ("smc", lambda d: inst(d).update(P_s=[["1", "0"], ["0", "1"]]), "has none"),
])
def test_schema_rejects(docs, name, change, words):
    assert_rejected(tamper(docs[name], change), "schema", words)


# ---- the expected failures, forced past the generator ----------------------------------------------------

def test_sta_with_mu_4_is_rejected_at_gain(docs):
    # sta_mu_too_large.sys is sta.sys with mu = 4: the sta certificate read at μ = 4 keeps α1 = 3, α2 = 2,
    # so both identities, P_s and the bounds (μ-independent) still hold; μ = 4 > μ_max, and μ_max = 4
    # breaks the inequality (Θ̄ ≥ 16·R̄0 > 0.16 > (1/2)/(1 + √5)).
    system = load(SYSTEMS / "expected_failures" / "sta_mu_too_large.sys")

    def at_mu_4(d: Doc) -> None:
        d["system"] = system.canonical()
        inst(d)["gains"]["mu"] = "4"
    forced = tamper(docs["sta"], at_mu_4)
    assert_rejected(forced, "gain", "μ ≤ μ_max", "μ = 4")
    assert_rejected(tamper(forced, with_mu_max(Fraction(4))), "gain", "(1 − η)·I")
    # And the system does not fit the certificate at μ = 1/5: the law identities are rejected.
    assert_rejected(tamper(docs["sta"], lambda d: d.update(system=system.canonical())), "sliding_identity")


def test_smc_too_strong_with_delta_below_rho_is_rejected_at_bounds(docs):
    # smc_too_strong.sys: ρ = 1/2 and Δ = e1/2 + sin(z1)/5 + 1/5, which is 7/10 at s = z1 = om = 0, e1 = 1,
    # a point of Λ (test_sliding). A certificate with δ = 49/100 < ρ is rejected there.
    system = load(SYSTEMS / "expected_failures" / "smc_too_strong.sys")

    def forced(d: Doc) -> None:
        d["system"] = system.canonical()
        inst(d)["gains"]["rho"] = "1/2"
        inst(d)["perturbation"] = "e1/2 + sin(z1)/5 + 1/5"
    doc = lowered(tamper(docs["smc"], forced), "delta", 0.49, {"s": 0.0, "z1": 0.0, "om": 0.0, "e1": 1.0})
    assert claims(doc)["reaching_time"] == "100"  # 1/(1/2 − 49/100)
    assert_rejected(doc, "bounds", "|Δ| ≤ delta", "fails")
    # With δ = 1 above |Δ| ≤ |e1|/2 + 1/5 + 1/5 < 0.91 on the box, the bounds hold and ρ = 1/2 > δ fails.
    assert_rejected(lowered(tamper(docs["smc"], forced), "delta", 1.0, {"e1": 1.0}), "gain",
                    "ρ = 1/2 is not above δ = 1")
