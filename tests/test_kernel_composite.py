"""singular_perturbation_lyapunov certificates written by hand: Example 1 of seed 001 with its constants, p*,
ε*, ε_d and the level of ν derived in the comments, verified; each tampering rejected (or left inconclusive,
never verified) at the obligation that fails; and systems whose error q(x*, ·) has more than one root."""

from __future__ import annotations

import itertools
import json
import math
from fractions import Fraction
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from flint import arb, arb_mat, fmpq, fmpq_mat
from helpers import (
    ROOT,
    assert_not_verified,
    assert_rejected,
    assert_verified,
    claims,
    inst,
    obligation,
    run,
    tamper,
)
from helpers import singular_system as system

from certify.kernel import Undecidable, composite, verify_document
from certify.kernel.covers import derivative
from certify.kernel.errors import DomainError
from certify.kernel.evaluate import evaluate
from certify.kernel.expr import parse_expression
from certify.kernel.numbers import to_arb
from certify.kernel.obligations import Outcome
from certify.kernel.schema import read_system, system_hash

Doc = dict[str, Any]
ORDER = ["equilibrium", "error_vanishes", "P_positive_definite", "slow_identity", "fast_identity",
         "root_unique", "constants", "composite", "level_in_region"]
THEOREM = {"name": "Singular perturbation theorem with a composite Lyapunov function",
           "citation": "Khalil, Nonlinear Systems, Theorem 11.3"}


def document(sys: Doc, equilibrium: str, blocks: Doc, constants: dict[str, str], derived: dict[str, str],
             weight: str, level: str, cover: Any = "bounds", faces: list[Any] | None = None) -> Doc:
    """A certificate of ``sys`` whose claims are the hand-derived ``derived`` (p_star, eps_star, eps_d)."""
    instantiation = {"equilibrium": equilibrium, "region": "box", "manifold": None, **blocks,
                     "constants": constants, "weight": weight, "level": level, "cover": cover,
                     "faces": faces or ["above"] * (2 * len(sys["fast"]))}
    cert = {"id": f"singular_perturbation_lyapunov@{equilibrium}", "kind": "singular_perturbation_lyapunov",
            "name": None, "theorem": THEOREM, "instantiation": instantiation,
            "claims": {**constants, **derived, "weight": weight, "level": level},
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in ORDER]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def boxed(sys: Doc, bounds: list[list[str]]) -> Doc:
    return {**sys, "regions": [{"name": "box", "bounds": bounds}]}


def adaptive(doc: Doc, label: str, box: list[tuple[Any, Any]], depth: int = 0, k: int = 0) -> Any:
    """A cover of ``box`` built by asking the kernel's own leaf check (composite.bounds_leaf for the label
    ``bounds``, composite.face_leaf for ``above`` on a face of the k-th fast state), bisecting the
    relatively widest side, as a generator would; the test's assertions never depend on its shape."""
    st = composite.instantiate(doc["certificates"][0], read_system(doc["system"]), "certificate")
    region = st.box()
    leaf = partial(composite.bounds_leaf, st) if label == "bounds" else partial(composite.face_leaf, st, k)
    try:
        leaf(label, box, "")
        return label
    except (Outcome, Undecidable):
        assert depth < 24, box
    rel = [(hi - lo) / (rhi - rlo) for (lo, hi), (rlo, rhi) in zip(box, region, strict=True)]
    d = rel.index(max(rel))
    lo, hi = box[d]
    halves = [box[:d] + [half] + box[d + 1:] for half in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi))]
    return [d, adaptive(doc, label, halves[0], depth + 1, k), adaptive(doc, label, halves[1], depth + 1, k)]


def face_covers(doc: Doc) -> list[Any]:
    """Covers, by ``adaptive``, of the 2m faces the kernel checks (a fast state at its lower, then upper
    bound; the slow states over the range of {(1 − d)V ≤ c})."""
    st = composite.instantiate(doc["certificates"][0], read_system(doc["system"]), "certificate")
    return [adaptive(doc, "above", face, k=i // 2)
            for i, face in enumerate(composite.fast_faces(st, composite.level_box(st)))]


# ---- Example 1 of seed 001 at the origin, by hand ------------------------------------------------------
# ẋ = f = u + (1 + u⁴)x, εu̇ = g = −h/(1 + 4u³x) with h = u + (2 + u⁴)x (a Newton flow for h = 0). With
# q = h, p = x, P = 1: f = h − x, so F = −1, R = 1 (slow identity); ∂q/∂u = 1 + 4u³x, so ∇_u q·g = −q and
# S = −1 (fast identity). Hence −(PF + FᵀP) = 2 = α1, ‖2PR‖ = 2 = β1, −(S + Sᵀ) = 2 = α2, and with
# ∂q/∂x = 2 + u⁴: ‖2∇_x q·F‖ = 2(2 + u⁴) and U + Uᵀ = 2(2 + u⁴), both at most K = 2(2 + 0.88⁴) = 5.19939072
# on the box |x| ≤ 0.338, |u| ≤ 0.88 (where 4|u³x| ≤ 4·0.88³·0.338 < 0.93 < 1: g is defined). Rounded up,
# β2 = γ = 26/5: p* = β1/(β1 + β2) = 2/(2 + 26/5) = 5/18, ε* = α1α2/(α1γ + β1β2) = 4/(104/5) = 5/26.
# At d = p*: k = ((1 − d)β1 + dβ2)/2 = (26/18 + 26/18)/2 = 13/9, k²/(d(1 − d)) = (169/81)/(65/324) = 52/5,
# so ε_d = 4/(52/5 + 52/5) = 5/26 = ε* (d = p* maximizes ε_d). At d = 1/2: k = (1 + 13/5)/2 = 9/5,
# k²/(1/4) = 324/25, ε_d = 4/(260/25 + 324/25) = 25/146 < 5/26.
K_EXACT = Fraction(2) * (2 + Fraction(88, 100) ** 4)
EX1 = boxed(system(["x", "u"], ["u"], ["u + (1 + u^4)*x", "-(u + (2 + u^4)*x)/(1 + 4*u^3*x)"],
                   [{"name": "origin", "state": [["x", "0"], ["u", "0"]], "input": []}]),
            [["x", "-338/1000", "338/1000"], ["u", "-88/100", "88/100"]])
EX1_BLOCKS = {"error": ["u + (2 + u^4)*x"], "P": [["1"]], "F": [["-1"]], "R": [["1"]], "S": [["-1"]]}
EX1_CONSTANTS = {"alpha1": "2", "alpha2": "2", "beta1": "2", "beta2": "26/5", "gamma": "26/5"}
EX1_DERIVED = {"p_star": "5/18", "eps_star": "5/26", "eps_d": "5/26"}
# ν = (1 − d)x² + d(u + (2 + u⁴)x)². On the face u = 0.88, with k = 2 + 0.88⁴, ν = (1 − d)x² + d(0.88 + kx)²,
# a quadratic in x whose minimum (1 − d)d·0.88²/((1 − d) + dk²) ≈ 0.0597632 (d = 5/18) is at
# x = −dk·0.88/((1 − d) + dk²) ≈ −0.2445, inside [−0.338, 0.338]; u = −0.88 is the same by the symmetry
# (x, u) → (−x, −u), and on the faces x = ±0.338, ν ≥ (1 − d)·0.338² ≈ 0.0825. A single leaf per face
# proves ν > 10⁻⁷: on u = 0.88, 0.88 + kx ≥ 0.88 − 0.338k ≈ 0.0013 > 0, so ν ≥ d·0.0013² ≈ 4.7·10⁻⁷.
D_EX1 = Fraction(5, 18)
NU_MIN = (1 - D_EX1) * D_EX1 * Fraction(88, 100) ** 2 / ((1 - D_EX1) + D_EX1 * (K_EXACT / 2) ** 2)


def example_1(level: str = "1/10000000", faces: list[Any] | None = None) -> Doc:
    return document(EX1, "origin", EX1_BLOCKS, EX1_CONSTANTS, EX1_DERIVED, "5/18", level, faces=faces)


def constants(**changed: str) -> Any:
    """A tampering: the constants changed in the instantiation and in the claims alike."""
    return lambda d: (inst(d)["constants"].update(changed), claims(d).update(changed))


def settings(**changed: str) -> Any:
    """A tampering: ``weight`` or ``level`` changed in the instantiation and in the claims alike."""
    return lambda d: (inst(d).update(changed), claims(d).update(changed))


def test_example_1_verified_with_the_hand_bounds() -> None:
    doc = example_1()
    assert_verified(doc)
    c = verify_document(doc).certificates[0]
    assert c.statement.startswith("For every ε in (0, 5/26 (≈ 0.192308)) equilibrium 'origin'")
    details = {o.name: o.detail for o in c.obligations}
    assert "ε_d = α1α2/(α1γ + ((1 − d)β1 + dβ2)²/(4d(1 − d))) = 5/26" in details["composite"]
    assert "p* = 5/18" in details["composite"] and "ε* = 5/26" in details["composite"]
    assert "det ∇_z q(x*, z) ∈ 1 ≠ 0" in details["root_unique"]
    # the same constants at d = 1/2: ε_d = 25/146, and claiming ε* there is rejected
    half = tamper(doc, lambda d: (inst(d).update(weight="1/2"),
                                  claims(d).update(weight="1/2", eps_d="25/146")))
    assert_verified(half)
    wrong = tamper(half, lambda d: claims(d).update(eps_d="5/26"))
    assert_rejected(wrong, "claims.eps_d", "claimed 5/26, but the instantiation gives 25/146")


def test_example_1_level_just_below_and_just_above_the_minimum_of_nu_on_the_faces() -> None:
    # second method for the hand minimum: ν sampled densely on the faces
    k, d = float(K_EXACT) / 2, float(D_EX1)
    x, u = np.linspace(-0.338, 0.338, 200001), np.linspace(-0.88, 0.88, 200001)
    sampled = min(float(np.min((1 - d) * x**2 + d * (s + (2 + s**4) * x) ** 2)) for s in (-0.88, 0.88))
    sampled = min(sampled, *(float(np.min((1 - d) * t**2 + d * (u + (2 + u**4) * t) ** 2))
                             for t in (-0.338, 0.338)))
    assert abs(sampled - float(NU_MIN)) < 1e-9 and 0.0597 < float(NU_MIN) < 0.0598
    assert -0.338 < -d * k * 0.88 / ((1 - d) + d * k**2) < 0.338
    # the kernel checks ν > c only where u is at a bound with x² ≤ c/(1 − d), and needs that x-range strictly
    # inside |x| ≤ 0.338: the minimiser above is in that range, and (1 − d)·0.338² > NU_MIN
    assert abs(-d * k * 0.88 / ((1 - d) + d * k**2)) < math.sqrt(float(NU_MIN) / (1 - d))
    assert (1 - d) * 0.338**2 > float(NU_MIN)
    below = example_1("59/1000")  # < NU_MIN
    faces = face_covers(below)
    doc = example_1("59/1000", faces)
    assert_verified(doc)
    # 6/100 > NU_MIN: the face leaf holding the minimizer cannot prove ν > c, whatever the cover
    above = tamper(doc, settings(level="6/100"))
    assert assert_not_verified(above, "level_in_region") in ("rejected", "inconclusive")
    # the single-leaf faces of example_1 do not reach 59/1000
    coarse = tamper(example_1(), settings(level="59/1000"))
    assert assert_not_verified(coarse, "level_in_region") == "inconclusive"
    for bad in ("0", "-1/10"):
        assert_rejected(tamper(example_1(), settings(level=bad)), "level_in_region",
                        f"level = {bad} is not > 0")


@pytest.mark.parametrize(("key", "value", "inequality"), [
    ("alpha1", "201/100", "−(PF + FᵀP) ⪰ α1·I fails"),
    ("alpha2", "201/100", "−(S + Sᵀ) ⪰ α2·I fails"),
    ("beta1", "199/100", "(2PR)ᵀ(2PR) ⪯ β1²·I fails"),
    ("beta2", "3", "(2∇_x q·F)ᵀ(2∇_x q·F) ⪯ β2²·I fails"),  # 3 < 4 = inf 2(2 + u⁴): false everywhere
    ("gamma", "3", "U + Uᵀ ⪯ γ·I (U = ∇_x q·R) fails"),
])
def test_constants_beyond_their_true_bounds_rejected(key: str, value: str, inequality: str) -> None:
    doc = tamper(example_1(), constants(**{key: value}))
    assert_rejected(doc, "constants: cover: on the box [-169/500, 169/500] × [-22/25, 22/25]", inequality)


def test_beta2_just_below_its_supremum() -> None:
    # β2 = 5.19 < K ≈ 5.19939: on the whole box 2(2 + u⁴) ranges over [4, K] ∋ 5.19, so one leaf only
    # leaves it undecided; a cover whose last leaf is u ∈ [0.88 − 1.76/2¹⁰, 0.88] = [5621/6400, 22/25],
    # where 2(2 + u⁴) ≥ 2(2 + (5621/6400)⁴) ≈ 5.19005 > 5.19, proves it false there
    assert float(K_EXACT) > 2 * (2 + (5621 / 6400) ** 4) > 5.19
    lowered = tamper(example_1(), constants(beta2="519/100"))
    assert obligation(lowered, "constants") == ("inconclusive", "constants: cover: cannot decide: pivot 0 is "
                                                "the ball [+/- 11.7], which contains 0")
    chain: Any = "bounds"
    for _ in range(10):
        chain = [1, "bounds", chain]
    path = "cover" + "[2]" * 10
    doc = tamper(lowered, lambda d: inst(d).update(cover=chain))
    assert_rejected(doc, f"constants: {path}: on the box [-169/500, 169/500] × [5621/6400, 22/25]",
                    "(2∇_x q·F)ᵀ(2∇_x q·F) ⪯ β2²·I fails")
    # the exact supremum itself is not provable from a ball enclosure touching it: never verified
    exact = tamper(example_1(), constants(beta2=str(K_EXACT), gamma=str(K_EXACT)))
    assert obligation(exact, "constants")[0] == "inconclusive"


def test_malformed_covers_and_faces() -> None:
    doc = example_1()
    assert_rejected(tamper(doc, lambda d: inst(d).update(cover="bound")), "constants",
                    "cover: unknown leaf label 'bound'")
    assert_rejected(tamper(doc, lambda d: inst(d).update(cover=[1, "bounds"])), "constants",
                    "cover: expected a leaf label or [d, left, right] with 0 ≤ d < 2")
    assert_rejected(tamper(doc, lambda d: inst(d).update(cover=[2, "bounds", "bounds"])), "constants",
                    "0 ≤ d < 2")
    assert_rejected(tamper(doc, lambda d: inst(d).update(cover="above")), "constants", "unknown leaf label")
    assert_rejected(tamper(doc, lambda d: inst(d)["faces"].__setitem__(1, "bounds")), "level_in_region",
                    "faces[1]: unknown leaf label 'bounds'")
    assert_rejected(tamper(doc, lambda d: inst(d)["faces"].pop()), "level_in_region",
                    "expected 2 elements, found 1")
    assert_rejected(tamper(doc, lambda d: inst(d)["faces"].__setitem__(1, [2, "above", "above"])),
                    "level_in_region", "faces[1]: expected a leaf label or [d, left, right] with 0 ≤ d < 2")
    assert_rejected(tamper(doc, lambda d: inst(d).pop("cover")), "schema", "missing key 'cover'")
    assert_rejected(tamper(doc, lambda d: inst(d).update(F=[["-1", "0"]])), "schema")
    assert_rejected(tamper(doc, lambda d: claims(d).pop("eps_d")), "schema")


def test_identities_and_the_equilibrium_tampered() -> None:
    doc = example_1()
    # F = −2: f − (−2x + q) = x ≠ 0
    assert_rejected(tamper(doc, lambda d: inst(d).update(F=[["-2"]])), "slow_identity",
                    "f_x ≡ (F·p + R·q)_1 fails")
    assert_rejected(tamper(doc, lambda d: inst(d).update(R=[["2"]])), "slow_identity", "fails")
    # S = −2: ∇_u q·g − S·q = −q + 2q = q ≠ 0
    assert_rejected(tamper(doc, lambda d: inst(d).update(S=[["-2"]])), "fast_identity",
                    "(∇_z q·g)_1 ≡ (S·q)_1 fails")
    # q + 1/10 is 1/10 at the origin
    assert_rejected(tamper(doc, lambda d: inst(d).update(error=["u + (2 + u^4)*x + 1/10"])),
                    "error_vanishes", "q_1 = 1/10 ≠ 0 at x*")
    for bad in ("0", "1", "-1/2", "3/2"):
        assert_rejected(tamper(doc, settings(weight=bad)), "composite", "0 < d < 1")
    assert_rejected(tamper(doc, lambda d: inst(d).update(P=[["-1"]])), "P_positive_definite",
                    "P is not positive definite")
    # the region no longer holds the equilibrium; the equilibrium moved off f = 0
    off = tamper(doc, lambda d: d["system"]["regions"][0]["bounds"][0].__setitem__(1, "1/10"))
    assert_rejected(off, "equilibrium", "lo ≤ x* fails (1/10 > 0)")
    moved = tamper(doc, lambda d: d["system"]["equilibria"][0]["state"][0].__setitem__(1, "1/10"))
    assert_rejected(moved, "equilibrium", "f_cl,x")
    assert_rejected(tamper(doc, lambda d: inst(d).update(region="nowhere")), "equilibrium",
                    "no region 'nowhere'")
    no_fast = tamper(doc, lambda d: d["system"].update(fast=[], perturbation=None))
    assert_rejected(no_fast, "schema")


def test_singular_p_rejected_without_a_crash() -> None:
    assert_rejected(tamper(example_1(), lambda d: inst(d).update(P=[["0"]])), "P_positive_definite",
                    "P is not positive definite")


@pytest.mark.parametrize("key", list(composite.CLAIMS))
def test_each_claim_altered_rejected(key: str) -> None:
    assert_rejected(tamper(example_1(), lambda d: claims(d).update({key: "7/3"})), f"claims.{key}",
                    "claimed 7/3")


def test_singular_manifold_inside_the_region_never_verified() -> None:
    # |x| ≤ 1/2, |u| ≤ 2 holds (x, u) = (−1/4, 1), where 1 + 4u³x = 0: g is undefined there. The constants
    # with β2 = γ = 2(2 + 2⁴) = 36 (the supremum) still cannot be proved
    assert 1 + 4 * 1**3 * Fraction(-1, 4) == 0
    big = tamper(example_1(), lambda d: d["system"]["regions"][0].update(
        bounds=[["x", "-1/2", "1/2"], ["u", "-2", "2"]]))
    big = tamper(big, constants(beta2="37", gamma="37"))
    assert obligation(big, "constants")[0] == "inconclusive"
    # however fine the cover, the leaf holding (−1/4, 1) is never proved: g is not defined on it
    st = composite.instantiate(big["certificates"][0], read_system(big["system"]), "certificate")
    delta = fmpq(1, 2**20)
    with pytest.raises(Outcome) as e:
        composite.bounds_leaf(st, "bounds", [(fmpq(-1, 4) - delta, fmpq(-1, 4)), (fmpq(1), 1 + delta)], "")
    assert e.value.verdict == "inconclusive" and "the rate of u (as written) is not proved defined" in \
        e.value.detail


def test_verify_command_rejects_a_tampered_file(tmp_path: Path) -> None:
    good, bad = tmp_path / "good.cert.json", tmp_path / "bad.cert.json"
    good.write_text(json.dumps(example_1()))
    bad.write_text(json.dumps(tamper(example_1(), constants(alpha1="201/100"))))
    proc = run("verify", str(good), cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = run("verify", str(bad), cwd=ROOT)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "rejected" in proc.stdout and "constants" in proc.stdout


# ẋ = −x, εż = −(z − x²), q = z − x²: f = −x (F = −1, R = 0), ∇_z q·g = −q (S = −1), ∇_x q = −2x, so
# ‖2∇_x q·F‖ = 4|x| ≤ 2 < 3 = β2 on |x| ≤ 1/2, |z| ≤ 1 (the kernel bounds the ball product, ⊆ [−4, 4]),
# U = ∇_x q·R = 0: γ = 0 is the true bound. α1 = α2 = 2, β1 = 1 (‖2PR‖ = 0). ν = x²/2 + (z − x²)²/2 is
# ≥ 1/8 on x = ±1/2 and ≥ (3/4)²/2 on z = ±1: single leaves prove ν > 1/10. With γ = 1/1000:
# p* = 1/4, ε* = 4/(2/1000 + 3) = 2000/1501, at d = 1/2 ε_d = 4/(2/1000 + 4) = 2000/2001; with γ = 0:
# ε* = 4/3, ε_d = 1.
def parabola(gamma: str, derived: dict[str, str]) -> Doc:
    sys = boxed(system(["x", "z"], ["z"], ["-x", "-(z - x^2)"],
                       [{"name": "e", "state": [["x", "0"], ["z", "0"]], "input": []}]),
                [["x", "-1/2", "1/2"], ["z", "-1", "1"]])
    blocks = {"error": ["z - x^2"], "P": [["1"]], "F": [["-1"]], "R": [["0"]], "S": [["-1"]]}
    k = {"alpha1": "2", "alpha2": "2", "beta1": "1", "beta2": "3", "gamma": gamma}
    return document(sys, "e", blocks, k, {"p_star": "1/4", **derived}, "1/2", "1/10")


def test_parabola_verified_with_a_positive_gamma() -> None:
    assert_verified(parabola("1/1000", {"eps_star": "2000/1501", "eps_d": "2000/2001"}))


def test_true_zero_gamma_is_never_rejected() -> None:
    doc = parabola("0", {"eps_star": "4/3", "eps_d": "1"})
    assert obligation(doc, "constants")[0] != "rejected"


# ---- root uniqueness ------------------------------------------------------------------------------------
# ẋ = −x, εż = −2z·q with q = z² − x − 1/4, at (x*, z*) = (0, 1/2): q(0, z) = z² − 1/4 has the roots ±1/2,
# so (0, −1/2) is a second equilibrium. F = −1, R = 0 (f = −x); ∇_z q·g = 2z·(−2zq) = −4z²·q, S = −4z².
# α1 = 2, any β1 > 0 bounds ‖2PR‖ = 0 (β1 = 1), ∇_x q = −1 gives ‖2∇_x q·F‖ = 2 = β2, U = 0 so γ = 0, and
# −(S + Sᵀ) = 8z². On z ∈ [1/4, 1] (one root, ∂q/∂z = 2z ∈ [1/2, 2]) α2 = 1/4 < 8/16 holds: p* = 1/3,
# ε* = 2·(1/4)/2 = 1/4 and at d = 1/2, k = (1/2 + 1)/2 = 3/4, ε_d = (1/2)/((9/16)/(1/4)) = 2/9. ν = x²/2 +
# q²/2 on the faces: x = ±1/10 gives ν ≥ 1/200; z = 1/4 gives q = −x − 3/16, |q| ≥ 7/80, ν ≥ (7/80)²/2 ≈
# 0.0038; z = 1 gives q = 3/4 − x ≥ 13/20: single leaves prove ν > 1/300. On z ∈ [−1, 1] both roots are in
# the box and ∂q/∂z = 2z vanishes between them.
def two_roots(z_lo: str) -> Doc:
    sys = boxed(system(["x", "z"], ["z"], ["-x", "-2*z*(z^2 - x - 1/4)"],
                       [{"name": "e", "state": [["x", "0"], ["z", "1/2"]], "input": []}]),
                [["x", "-1/10", "1/10"], ["z", z_lo, "1"]])
    blocks = {"error": ["z^2 - x - 1/4"], "P": [["1"]], "F": [["-1"]], "R": [["0"]], "S": [["-4*z^2"]]}
    k = {"alpha1": "2", "alpha2": "1/4", "beta1": "1", "beta2": "2", "gamma": "0"}
    return document(sys, "e", blocks, k, {"p_star": "1/3", "eps_star": "1/4", "eps_d": "2/9"}, "1/2", "1/300")


def test_one_root_in_the_z_range_verified_two_roots_never() -> None:
    assert_verified(two_roots("1/4"))
    doc = two_roots("-1")
    assert assert_not_verified(doc, "root_unique") == "inconclusive"
    detail = {o.name: o.detail for o in verify_document(doc).certificates[0].obligations}["root_unique"]
    assert "det ∇_z q(x*, B_z)" in detail and "is not proved ≠ 0" in detail
    # here α2 fails near z = 0 too (8z² → 0): on z ∈ [0, 1/8], 8z² ≤ 1/8 < 1/4
    cover = [1, "bounds", [1, [1, [1, "bounds", "bounds"], "bounds"], "bounds"]]
    assert_rejected(tamper(doc, lambda d: inst(d).update(cover=cover)),
                    "constants: cover[2][1][1][1]: on the box [-1/10, 1/10] × [0, 1/8]",
                    "−(S + Sᵀ) ⪰ α2·I fails")


def test_error_without_the_fast_state_rejected_at_root_unique() -> None:
    # ẋ = −x, εż = −z with q = x·z: q(0, z) = 0 for every z, ∂q/∂z = x = 0 at x*, so det ∇_z q = 0 exactly;
    # ∇_z q·g = x·(−z) = −q (S = −1), f = −x (F = −1, R = 0), ∇_x q = z: ‖2∇_x q·F‖ = 2|z| ≤ 2 < 3 = β2
    # (the ball product (−2z)(−2z) ⊆ [−4, 4] is what the kernel bounds), U = 0 ⪯ γ = 1/1000. p* = 1/4,
    # ε* = 4/(2/1000 + 3) = 2000/1501; at d = 1/2, k = (1/2 + 3/2)/2 = 1, ε_d = 4/(2/1000 + 4) = 2000/2001
    origin = [{"name": "e", "state": [["x", "0"], ["z", "0"]], "input": []}]
    sys = boxed(system(["x", "z"], ["z"], ["-x", "-z"], origin), [["x", "-1", "1"], ["z", "-1", "1"]])
    blocks = {"error": ["x*z"], "P": [["1"]], "F": [["-1"]], "R": [["0"]], "S": [["-1"]]}
    k = {"alpha1": "2", "alpha2": "2", "beta1": "1", "beta2": "3", "gamma": "1/1000"}
    doc = document(sys, "e", blocks, k, {"p_star": "1/4", "eps_star": "2000/1501", "eps_d": "2000/2001"},
                   "1/2", "1/300")
    assert_rejected(doc, "root_unique", "det ∇_z q(x*, z) = 0 on all of B_z")
    obligations = {o.name: o.verdict for o in verify_document(doc).certificates[0].obligations}
    assert obligations["constants"] == obligations["composite"] == obligations["claims"] == "verified"
    # ν = x²/2 + x²z²/2 is 0 on the face z = ±1 at x = 0: the level cannot hold either
    assert obligations["level_in_region"] != "verified"


# Two fast states whose error has two isolated roots, with every other obligation true: w = z1 + i·z2,
# p(w) = (w² + 1)(w − 1) = w³ − w² + w − 1 (roots ±i, 1), q = (Re p, Im p) = (u, v) and the Newton flow
# ż = −J⁻¹q, J = [[a, −b], [b, a]] with p'(w) = 3w² − 2w + 1 = a + ib (Cauchy–Riemann), so ∇_z q·g = −q
# exactly (S = −I). p' vanishes only at (1 ± i√2)/3, whose real part 1/3 is outside |z1| ≤ 1/10, so
# det J = |p'|² > 0 on the box and g is defined there; on z1 = 0, |p'(iz2)|² = 9z2⁴ − 2z2² + 1 ≥ 8/9. The
# box |z1| ≤ 1/10, |z2| ≤ 11/10 holds both roots z = (0, ±1) of q(x*, ·): no interval Jacobian over it is
# regular (by the mean-value theorem it would make q(x*, ·) injective). ẋ = −x: F = −1, R = 0, ∇_x q = 0,
# so α1 = α2 = 2, β1 = β2 = 1 (true values 0), γ = 0: p* = 1/2, ε* = ε_d = 4/1 = 4.
A, B = "3*z1^2 - 3*z2^2 - 2*z1 + 1", "6*z1*z2 - 2*z2"
U, V = "z1^3 - 3*z1*z2^2 - z1^2 + z2^2 + z1 - 1", "3*z1^2*z2 - z2^3 - 2*z1*z2 + z2"
DET = f"(({A})^2 + ({B})^2)"
NEWTON = boxed(system(["x", "z1", "z2"], ["z1", "z2"],
                      ["-x", f"-(({A})*({U}) + ({B})*({V}))/{DET}", f"-(({A})*({V}) - ({B})*({U}))/{DET}"],
                      [{"name": "e", "state": [["x", "0"], ["z1", "0"], ["z2", "1"]], "input": []}]),
               [["x", "-1", "1"], ["z1", "-1/10", "1/10"], ["z2", "-11/10", "11/10"]])


def test_two_isolated_roots_only_root_unique_fails() -> None:
    # second method: U + iV is p(z1 + i·z2) (complex arithmetic at a few points), and q(x*, ·) = 0 at
    # both roots (0, ±1), exactly
    for z1, z2 in ((fmpq(1, 3), fmpq(-2, 7)), (fmpq(-1, 10), fmpq(11, 10)), (fmpq(0), fmpq(1, 2))):
        w = complex(float(z1), float(z2))
        pw = (w**2 + 1) * (w - 1)
        env = {"z1": z1, "z2": z2}
        assert abs(float(evaluate(U, env)) - pw.real) + abs(float(evaluate(V, env)) - pw.imag) < 1e-12
    for root in (fmpq(1), fmpq(-1)):
        assert evaluate(U, {"z1": fmpq(0), "z2": root}) == evaluate(V, {"z1": fmpq(0), "z2": root}) == 0
    blocks = {"error": [U, V], "P": [["1"]], "F": [["-1"]], "R": [["0", "0"]],
              "S": [["-1", "0"], ["0", "-1"]]}
    k = {"alpha1": "2", "alpha2": "2", "beta1": "1", "beta2": "1", "gamma": "0"}
    doc = document(NEWTON, "e", blocks, k, {"p_star": "1/2", "eps_star": "4", "eps_d": "4"}, "1/2", "1/1000")
    box = composite.instantiate(doc["certificates"][0], read_system(NEWTON), "certificate").box()
    doc = tamper(doc, lambda d: inst(d).update(cover=adaptive(doc, "bounds", box), faces=face_covers(doc)))
    verdicts = {o.name: (o.verdict, o.detail) for o in verify_document(doc).certificates[0].obligations}
    not_verified = {n: v for n, (v, _) in verdicts.items() if v != "verified"}
    assert not_verified == {"root_unique": "inconclusive"}, verdicts
    assert verify_document(doc).certificates[0].verdict == "inconclusive"


# ---- A trigonometric slow manifold (issue 18.7): F with a removable singularity at x* -----------------
# ẋ = f = x − z, εż = g = −z + 2 sin x, slow manifold z = h(x) = 2 sin x, q = z − 2 sin x, V = x², on
# B: |x| ≤ 1/2, |z| ≤ 2. The slow identity f(x, h(x)) = x − 2 sin x ≡ F·x has only F = (x − 2 sin x)/x, which
# no ball holding 0 evaluates. On a box whose x-range holds x* = 0 the kernel encloses F by the slope of the
# reduced system, d/dx (x − 2 sin x) = 1 − 2 cos x, over the box (mean value from x*: f(0, h(0)) = 0). With
# the whole box as the one leaf, X = [−1/2, 1/2]: 1 − 2cos X ∈ [−1, 1 − 2cos(1/2)], so −2F is enclosed by
# [2(2cos(1/2) − 1), 2] ≈ [1.510330, 2]: α1 = 3/2 is proved, α1 = 21/10 (above 2, its value at x*) is false
# on the box, and α1 = 152/100 is true (the true minimum is 8 sin(1/2) − 2 ≈ 1.8354, at x = ±1/2) but not
# provable from that enclosure. R = ∂f/∂z·(∂q/∂z)⁻¹ = −1 and S = ∂q/∂z·∂g/∂z·(∂q/∂z)⁻¹ = −1 exactly: β1 = 2,
# α2 = 2. ∂q/∂x = −2cos x: 2∇_x q·F is enclosed by −4cos X·(1 − 2cos X) ⊂ [2.6, 4] and U + Uᵀ = 4cos X ≤ 4,
# so β2 = γ = 401/100 hold with room (at x* both are 4). p* = 2/(2 + 401/100) = 200/601 and
# ε* = ε_d = α1α2/(α1γ + β1β2). The level 1/10: (1 − d)x² ≤ 1/10 gives |x| ≤ 0.388 < 1/2, and on the faces
# z = ±2 there ν ≥ d(2 − 2 sin 0.388)² ≈ 0.52 > 1/10.
TRIG = boxed(system(["x", "z"], ["z"], ["x - z", "-z + 2*sin(x)"],
                    [{"name": "origin", "state": [["x", "0"], ["z", "0"]], "input": []}]),
             [["x", "-1/2", "1/2"], ["z", "-2", "2"]])
TRIG_BLOCKS = {"error": ["z - 2*sin(x)"], "manifold": ["2*sin(x)"], "P": [["1"]], "F": [["(x - 2*sin(x))/x"]],
               "R": "mean_value", "S": "mean_value"}


def trig(alpha1: str = "3/2", blocks: Doc | None = None) -> Doc:
    a1, a2, b1, b2, g = Fraction(alpha1), Fraction(2), Fraction(2), Fraction(401, 100), Fraction(401, 100)
    k = {"alpha1": alpha1, "alpha2": "2", "beta1": "2", "beta2": "401/100", "gamma": "401/100"}
    eps = str(a1 * a2 / (a1 * g + b1 * b2))
    derived = {"p_star": "200/601", "eps_star": eps, "eps_d": eps}
    doc = document(TRIG, "origin", blocks or TRIG_BLOCKS, k, derived, "200/601", "1/10")
    return tamper(doc, lambda d: inst(d).update(faces=face_covers(doc)))


def test_trig_manifold_f_enclosed_by_the_slope_on_the_box_holding_x_star() -> None:
    assert 2 * (2 * math.cos(0.5) - 1) > 1.5103 and 8 * math.sin(0.5) - 2 > 1.8354
    doc = trig()
    assert_verified(doc)
    assert claims(doc)["eps_star"] == "600/2807"  # 3/((3/2)(401/100) + 2(401/100)) = 600/(7·401)
    # false on the box (at x* itself −2F = 2 < 21/10): rejected where the enclosure is below it everywhere
    assert_rejected(trig("21/10"), "constants", "−(PF + FᵀP) ⪰ α1·I")
    # true but beyond the one leaf's enclosure: never verified, never rejected
    assert obligation(trig("152/100"), "constants")[0] == "inconclusive"


def test_trig_manifold_slope_only_with_mean_value_r_and_f_at_x_star_zero() -> None:
    # the same F with exact R = S = −1 (f = F·x + R·q and ∇_z q·g = −q hold exactly): F·p is then
    # f − R·q, not f(x, h(x)), so the slope of the reduced system does not enclose it: undecided
    exact = {**TRIG_BLOCKS, "R": [["-1"]], "S": [["-1"]]}
    assert obligation(trig(blocks=exact), "constants")[0] == "inconclusive"
    # a manifold through z = 1 at x*: f(0, h(0)) = −1 ≠ 0, so the slope would enclose f(x, h(x)) −
    # f(x*, h(x*)), not F·p; the leaf is undecided (and the certificate is rejected at error_vanishes:
    # q(x, h(x)) = −1)
    shifted = tamper(trig(), lambda d: inst(d).update(manifold=["2*sin(x) + 1"]))
    st = composite.instantiate(shifted["certificates"][0], read_system(TRIG), "certificate")
    with pytest.raises(Undecidable, match=r"f\(x\*, h\(x\*\)\) is not proved 0"):
        composite.leaf_matrices(st, st.box())
    assert_rejected(shifted, "error_vanishes")


# ---- the derivative expressions behind the first-order model of R (covers.derivative) -------------------
@pytest.mark.parametrize(("text", "by_hand"), [
    # d/dx, by hand: the product, quotient and chain rules
    ("x^3*y - 1/x", lambda x, y: 3 * x**2 * y + 1 / x**2),
    ("sin(x*y)^2", lambda x, y: 2 * math.sin(x * y) * math.cos(x * y) * y),
    ("cos(x - 2*y)/y", lambda x, y: -math.sin(x - 2 * y) / y),
    ("tan(x)*exp(x*y)", lambda x, y: (1 + math.tan(x) ** 2 + math.tan(x) * y) * math.exp(x * y)),
    ("log(2 + x)*sqrt(3 + x)", lambda x, y: math.sqrt(3 + x) / (2 + x)
     + math.log(2 + x) / (2 * math.sqrt(3 + x))),
    ("-(x/y/(x + y))", lambda x, y: -(1 / (y * (x + y)) - x / (y * (x + y) ** 2))),
])
def test_derivative_expressions_are_the_hand_derivatives(text: str, by_hand: Any) -> None:
    x, y = 0.37, 1.21
    d = derivative(parse_expression(text), "x")
    assert d is not None
    value = evaluate(d, {"x": fmpq(37, 100), "y": fmpq(121, 100)})
    assert float(to_arb(value).mid()) == pytest.approx(by_hand(x, y), rel=1e-12)
    assert derivative(parse_expression(text), "w") is None  # w does not occur: the derivative is 0


def test_derivative_expressions_refuse_abs_sign_and_variable_exponents_and_keep_log_domains() -> None:
    for text in ("abs(x)", "sign(x - 1)*x", "2^x", "x^x"):
        with pytest.raises(Undecidable):
            derivative(parse_expression(text), "x")
    # log(x)′ = 1/x is defined at x = −1, log(x) is not: the derivative expression is not evaluated there
    with pytest.raises((DomainError, Undecidable)):
        evaluate(derivative(parse_expression("log(x)"), "x"), {"x": fmpq(-1)})


# ---- the first-order matrix models of R, Q⁻¹ and U (composite._model_product, _inverse_model) -----------
def _q(v: float) -> fmpq:
    """A float as the exact dyadic rational it is."""
    return fmpq(*Fraction(float(v)).as_integer_ratio())


def _exact(values: np.ndarray) -> list[list[fmpq]]:
    return [[_q(v) for v in row] for row in values]


def _mids(m: arb_mat) -> fmpq_mat:
    """The midpoints of a ball matrix, exactly."""
    return fmpq_mat([[_q(float(m[i, j].mid())) for j in range(m.ncols())] for i in range(m.nrows())])


def _member(model: composite.Model, t: np.ndarray, rest: list[list[fmpq]]) -> fmpq_mat:
    """x₀ + Σⱼ tⱼ·xⱼ + rest exactly, for a model with exact centre and generators."""
    x0, xs, _ = model
    return sum((_mids(xj) * _q(tj) for tj, xj in zip(t, xs, strict=True)), _mids(x0)) + fmpq_mat(rest)


def _model(rng: np.random.Generator, scale: float, radius: float) -> tuple[composite.Model, np.ndarray]:
    """A random 3×3 model on three coordinates (exact centre, generators of size ``scale``, a remainder ball
    of radius ``radius``), and a random member of its remainder."""
    centre = np.eye(3) * 2 + rng.standard_normal((3, 3)) * 0.3
    gens = [rng.standard_normal((3, 3)) * scale for _ in range(3)]
    rest = arb_mat([[arb(0, radius)] * 3 for _ in range(3)])
    return (arb_mat(_exact(centre)), [arb_mat(_exact(g)) for g in gens], rest), \
        rng.uniform(-radius, radius, (3, 3)) * 0.999


def _holds(model: composite.Model, t: np.ndarray, value: fmpq_mat) -> bool:
    """Whether value − x₀ − Σⱼ tⱼ·xⱼ lies in the model's remainder, entry by entry (exact value, balls)."""
    x0, xs, rest = model
    gap = arb_mat(value) - sum((xj * arb(_q(tj)) for tj, xj in zip(t, xs, strict=True)), x0)
    return all(rest[i, j].contains(gap[i, j]) for i in range(gap.nrows()) for j in range(gap.ncols()))


@pytest.mark.parametrize("seed", range(4))
def test_the_product_and_inverse_models_hold_the_exact_product_and_inverse(seed: int) -> None:
    # X(t)·Y(t) and X(t)⁻¹, computed exactly at random t in [−1, 1]³ (and at vertices, where the
    # second-order terms are largest), minus the models' linear parts, lie in the models' remainders
    rng = np.random.default_rng(seed)
    (x, rx), (y, ry) = _model(rng, 0.2, 0.01), _model(rng, 0.2, 0.01)
    product, inverse = composite._model_product(x, y), composite._inverse_model(x[0], x[1], x[2])
    points = [*rng.uniform(-1, 1, (20, 3)), *(np.array(v) for v in itertools.product((-1, 1), repeat=3))]
    for t in points:
        xt, yt = _member(x, t, _exact(rx)), _member(y, t, _exact(ry))
        assert _holds(product, t, xt * yt)
        assert _holds(inverse, t, xt.inv())


def test_the_pairwise_second_order_term_is_needed() -> None:
    # the product of X = t1·E and Y = t1·E (E = [[0, 1], [1, 0]], E² = I) is t1²·I: with its remainder
    # dropped, the model's value at t1 = 1 (I) is not held; kept, t1² ∈ [0, 1] holds it, and not −I
    e = arb_mat([[0, 1], [1, 0]])
    zero = arb_mat(2, 2)
    x0, xs, rest = composite._model_product((zero, [e], zero), (zero, [e], zero))
    assert all(g == zero for g in xs) and x0 == zero
    assert all(rest[i, i].contains(1) and rest[i, i].contains(0) and not rest[i, i].contains(-1)
               for i in range(2))


# ---- arm_ik's tight constants (proofs/arm_ik.cert.json, region core2: β1 and γ within 1.25× of sampled) --
@pytest.mark.parametrize(("key", "factor", "step"), [("beta1", Fraction(99, 100), "constants"),
                                                     ("gamma", Fraction(99, 100), "constants"),
                                                     ("level", Fraction(101, 100), "level_in_region")])
def test_the_arm_tight_constants_and_level_nudged_past_their_proofs_are_not_verified(
        key: str, factor: Fraction, step: str) -> None:
    # the committed cover proves β1 and γ within 1.25 of their sampled best: 1 % below them is beyond what
    # its leaves prove (a leaf not proved: inconclusive at constants), as is the level 1 % above
    doc = json.loads((ROOT / "proofs" / "arm_ik.cert.json").read_text(encoding="utf-8"))
    cert = next(c for c in doc["certificates"] if c["kind"] == "singular_perturbation_lyapunov"
                and c["instantiation"]["region"] == "core2")
    doc = {**doc, "certificates": [cert]}
    if key == "beta1":  # once: as committed, it verifies
        assert_verified(doc)
    value = str(Fraction(cert["claims"][key]) * factor)

    def change(d: Doc) -> None:
        (inst(d) if key == "level" else inst(d)["constants"]).update({key: value})
        claims(d).update({key: value})

    assert assert_not_verified(tamper(doc, change), step) in ("rejected", "inconclusive")
