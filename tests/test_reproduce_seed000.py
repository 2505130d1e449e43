"""`certify reproduce`, seed 000: every row against a hand derivation or a second method written here.

Nothing below reads certify/reproduce's code for an expected value: the arm's model is written out from
``../shared/reference/MODELS.md`` (H11, H13, H33, h, G1, G3 with the file's parameters m = l = 1,
lc = 1/2, I = 1/12, g = 9.81), integrated with scipy, and the linear facts are derived by hand.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import sympy
from helpers import reproduced_rows, run_here
from scipy.integrate import solve_ivp

from certify.reproduce import CLAIMS, SYSTEMS


def _row(source: str, quantity_starts: str) -> dict[str, str]:
    (found,) = [r for r in reproduced_rows("000")
                if r["source"] == f"seed 000, {source}" and r["quantity"].startswith(quantity_starts)]
    return found


def _approx(text: str) -> list[float]:
    """The numbers printed after '≈' in a recomputed value."""
    return [float(x) for x in re.findall(r"≈ \(?(-?[0-9.]+)(?:, (-?[0-9.]+))?", text)[0] if x]


# --- the command

def test_reproduce_json_has_seed_000_rows_each_backed_by_a_certificate_or_an_exact_computation(capfd):
    claims = [c for c in json.loads(run_here(capfd, "reproduce", "--json").stdout)["claims"]
              if c["source"].startswith("seed 000")]
    assert len(claims) >= 10
    examples = {f"seed 000, {c.example}" for c in CLAIMS if c.example in SYSTEMS}
    for c in claims:
        backed = (c["source"] in examples or "verified by the kernel" in c["note"] or "exact" in c["note"])
        assert backed, c
        assert c["verdict"] in {"reproduced", "differs", "not_reproduced"}
        assert c["verdict"] == "reproduced" or c["note"], c


# --- §1–§2: Examples 2.10 (A = [[0, 1], [0, 0]], B = e2) and 2.11 (A = diag(1, 2), B = e1)

def test_solution_formula_and_cayley_hamilton_by_hand():
    # e^{At} = I + At for the nilpotent A of Ex. 2.10; diag(e^t, e^{2t}) for Ex. 2.11
    assert "[[1, t], [0, 1]]" in _row("Ex. 2.10", "Theorem 1.4")["recomputed"]
    assert "[[exp(t), 0], [0, exp(2*t)]]" in _row("Ex. 2.11", "Theorem 1.4")["recomputed"]
    # p(λ) = λ² − tr(A)λ + det(A): tr = 0, det = 0; tr = 3, det = 2
    assert "p(λ) = lambda**2," in _row("Ex. 2.10", "Lemma 2.6")["recomputed"]
    assert "p(λ) = lambda**2 - 3*lambda + 2," in _row("Ex. 2.11", "Lemma 2.6")["recomputed"]
    assert all(_row(ex, q)["verdict"] == "reproduced" for ex in ("Ex. 2.10", "Ex. 2.11")
               for q in ("Theorem 1.4", "Lemma 2.6", "Lemma 2.8"))


def test_gramians_by_hand():
    # Ex. 2.10: e^{Aτ}B = (τ, 1), so W(T) = ∫₀ᵀ [[τ², τ], [τ, 1]] dτ, det = T⁴/3 − T⁴/4 = T⁴/12 > 0
    assert "[[T**3/3, T**2/2], [T**2/2, T]]" in _row("Ex. 2.10", "Lemma 2.8")["recomputed"]
    assert "T**4/12" in _row("Ex. 2.10", "Lemma 2.8")["note"]
    # Ex. 2.11: e^{Aτ}B = (e^τ, 0), W = diag((e^{2T} − 1)/2, 0): range e1 = range C
    w = _row("Ex. 2.11", "Lemma 2.8")["recomputed"]
    assert "rank C = 1" in w and ", 0], [0, 0]]" in w


def test_steering_input_by_a_second_method():
    # W(1) = [[1/3, 1/2], [1/2, 1]], W(1)⁻¹e1 = (12, −6), u(t) = [1 − t, 1]·(12, −6) = 6 − 12t;
    # integrated by scipy from rest it must end at (1, 0)
    row = _row("Ex. 2.10", "Theorem 2.5")
    assert row["verdict"] == "reproduced" and "u(t) = 6 - 12*t" in row["recomputed"]
    sol = solve_ivp(lambda t, x: [x[1], 6 - 12 * t], (0, 1), [0, 0], rtol=1e-11, atol=1e-12)
    assert np.allclose(sol.y[:, -1], [1, 0], atol=1e-9)


def test_pole_placement_by_hand():
    # A − BK = [[0, 1], [−k1, −k2]]: s² + k2 s + k1; Ex. 2.11: [[1 − k1, −k2], [0, 2]], (s − 2)(s − 1 + k1)
    assert "k1 + k2*s + s**2" in _row("Ex. 2.10", "§6.2(1)")["recomputed"]
    fixed = _row("Ex. 2.11", "x2 cannot")
    assert "(s - 2)*(k1 + s - 1)" in fixed["recomputed"] and fixed["verdict"] == "reproduced"


# --- §3: the tracking error of Ex. 5.8 with P0 = [[3/2, 1/2], [1/2, 1/2]], V̇ = −|e|²

def test_theorem_3_12_constants_by_numpy():
    eig = np.linalg.eigvalsh([[1.5, 0.5], [0.5, 0.5]])
    c1, c2, c3 = eig[0], eig[1], 1 / eig[1]  # V̇ = −|e|² ≤ −V/λmax
    row = _row("Thm 3.12, Ex. 5.8", "(68)")
    rate = _approx(row["recomputed"].split("λ =")[1])[0]
    constant = _approx(row["recomputed"].split("c =")[-1])[0]
    assert row["verdict"] == "reproduced"
    assert rate == pytest.approx(c3 / 2, abs=1e-4) and constant == pytest.approx(math.sqrt(c2 / c1), abs=1e-4)
    assert _row("Thm 3.11, Ex. 5.8", "V ≻ 0")["verdict"] == "reproduced"


def test_theorem_3_10_step_56_by_hand():
    # V = x²/(1 + x⁴): V(±1) = 1/2 = α for ε = 1, V(2) = 4/17 ≤ 1/4 < α although |2| > ε
    row = _row("Thm 3.10, proof", "(56)")
    assert row["verdict"] == "differs" and "α = 1/2" in row["recomputed"] and "V = 4/17" in row["recomputed"]
    assert 4 / 17 <= 1 / 4 < 1 / 2


def test_table_1_exponential_row_by_simulation():
    # ẋ = −x³ from 1: x(t) = 1/√(1 + 2t), so x(100) ≈ 0.0705, far above e^{−λ·100} for λ = 0.05
    sol = solve_ivp(lambda t, x: -x**3, (0, 100), [1.0], rtol=1e-10, atol=1e-12)
    assert sol.y[0, -1] == pytest.approx(1 / math.sqrt(201), rel=1e-6) and sol.y[0, -1] > math.exp(-5)
    x = sympy.Symbol("x", positive=True)
    v = sympy.exp(-1 / x**2)
    assert sympy.simplify(sympy.diff(v, x) * (-x**3) + 2 * v) == 0
    assert _row("§6.1 Table 1, §6.2(2)", "V̇ ≤ −αV")["verdict"] == "differs"


# --- §4: the two-link arm, written out independently

G = 9.81


def mass(q3: float) -> np.ndarray:
    h11, h13, h33 = 5 / 3 + math.cos(q3), 1 / 3 + math.cos(q3) / 2, 1 / 3
    return np.array([[h11, h13], [h13, h33]])


def gravity(q1: float, q3: float) -> np.ndarray:
    return G * np.array([1.5 * math.cos(q1) + 0.5 * math.cos(q1 + q3), 0.5 * math.cos(q1 + q3)])


def coriolis(x: np.ndarray) -> np.ndarray:
    h = 0.5 * math.sin(x[2])
    return np.array([-h * (x[3] ** 2 + 2 * x[1] * x[3]), h * x[1] ** 2])


def closed_loop(kp: np.ndarray, kd: np.ndarray, qd: np.ndarray):
    def f(_: float, x: np.ndarray) -> np.ndarray:
        q, rates = x[[0, 2]], x[[1, 3]]
        tau = -kp @ (q - qd) - kd @ rates + gravity(*q)
        acc = np.linalg.solve(mass(x[2]), tau - coriolis(x) - gravity(*q))
        return np.array([x[1], acc[0], x[3], acc[1]])
    return f


def energy(x: np.ndarray, kp: np.ndarray, qd: np.ndarray) -> float:
    rates, e = x[[1, 3]], x[[0, 2]] - qd
    return 0.5 * rates @ mass(x[2]) @ rates + 0.5 * e @ kp @ e


QD = np.array([0.5, math.pi / 2])


def test_vdot_for_symmetric_gains_by_finite_differences():
    # V̇ = ∇V·f ≈ −ėᵀKd ė at random states, for gains that are not diagonal (the row: diagonal not needed)
    kp, kd = np.array([[10.0, 3.0], [3.0, 10.0]]), np.array([[4.0, 1.0], [1.0, 4.0]])
    f, rng = closed_loop(kp, kd, QD), np.random.default_rng(0)
    for x in rng.uniform(-2, 2, (20, 4)):
        grad = np.array([(energy(x + d, kp, QD) - energy(x - d, kp, QD)) / 2e-6 for d in 1e-6 * np.eye(4)])
        assert grad @ f(0, x) == pytest.approx(-x[[1, 3]] @ kd @ x[[1, 3]], abs=1e-5)
    diagonal = _row("Prop. 4.4, Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kp, Kd diagonal'")
    assert diagonal["verdict"] == "reproduced"
    assert "-4*theta2^2 - 4*theta4^2" in _row("Thm 4.5, arm_pd_gravity.sys", "(94)")["recomputed"]


def test_kd_zero_conserves_v_and_kp_zero_leaves_rest_states_fixed():
    kp, zero = 10 * np.eye(2), np.zeros((2, 2))
    x0 = np.array([0.2, 0.3, 1.0, -0.1])
    sol = solve_ivp(closed_loop(kp, zero, QD), (0, 3), x0, rtol=1e-11, atol=1e-12)
    assert energy(sol.y[:, -1], kp, QD) == pytest.approx(energy(x0, kp, QD), rel=1e-7)
    assert np.allclose(closed_loop(zero, 4 * np.eye(2), QD)(0, np.array([0.3, 0, -1.2, 0])), 0)
    assert _row("Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kd ≻ 0'")["verdict"] == "reproduced"
    assert _row("Thm 4.5, arm_pd_gravity.sys", "hypothesis 'Kp ≻ 0'")["verdict"] == "reproduced"


def test_assumptions_4_2_by_hand():
    # det M = (5/3 + c)/3 − (1/3 + c/2)² = 4/9 − c²/4, least 7/36 at c = ±1
    assert "≥ 7/36" in _row("Assumption 4.2(1), arm_pd_gravity.sys", "M(q)")["recomputed"]
    # U = g(1.5 sin q1 + 0.5 sin(q1 + q3)) has ∇U = G (central differences)
    def u(q1, q3):
        return G * (1.5 * math.sin(q1) + 0.5 * math.sin(q1 + q3))
    for q1, q3 in ((0.3, 1.1), (-2.0, 0.4)):
        grad = [(u(q1 + 1e-6, q3) - u(q1 - 1e-6, q3)) / 2e-6, (u(q1, q3 + 1e-6) - u(q1, q3 - 1e-6)) / 2e-6]
        assert np.allclose(grad, gravity(q1, q3), atol=1e-6)
    for k in (1, 2, 3):
        assert _row(f"Assumption 4.2({k}), arm_pd_gravity.sys", "")["verdict"] == "reproduced"


def test_the_minimum_of_u_is_not_needed():
    # at qd = (1/2, π/2): G1 = g(1.5 cos ½ − 0.5 sin ½), G3 = −0.5 g sin ½, not 0; and the closed loop
    # does not depend on g: with g = 0 in plant and law the same f
    row = _row("Thm 4.5, Remark 4.6(3), arm_pd_gravity.sys", "hypothesis 'qd")
    g1, g3 = _approx(row["recomputed"])
    hand = (G * (1.5 * math.cos(0.5) - 0.5 * math.sin(0.5)), -0.5 * G * math.sin(0.5))
    assert (g1, g3) == pytest.approx(hand, abs=1e-4)
    assert row["verdict"] == "differs" and "Remark 4.6(3)" in row["note"]
    # simulated from a start, the arm converges to qd though qd is no critical point of U
    sol = solve_ivp(closed_loop(10 * np.eye(2), 4 * np.eye(2), QD), (0, 40), [-1, 0, 0.5, 0], rtol=1e-9)
    assert np.allclose(sol.y[[0, 2], -1], QD, atol=1e-4)
    assert _row("Thm 4.5, arm_pd_gravity.sys", "conclusion")["recomputed"] == "globally asymptotically stable"


def test_the_potential_in_v_78_makes_vdot_positive_near_the_minimum():
    # V̇ = −ėᵀKd ė + Gᵀė; at q = (−π/2 + 1/10, 0), ė = G/100, Kd = 4I: |G|²(1/100 − 4/10⁴)
    g = gravity(-math.pi / 2 + 0.1, 0)
    row = _row("(78)–(85), arm_pd_gravity.sys", "V̇ of V")
    assert _approx(row["recomputed"])[0] == pytest.approx(g @ g * (0.01 - 0.0004), abs=1e-4)
    assert row["verdict"] == "reproduced"


# --- §5: Example 5.8, Theorem 5.7, Remark 5.9

def test_example_5_8_by_hand():
    # y = q: ẏ = w (L_g h = 0), ÿ = −(g/l) sin q + u (L_g L_f h = 1): r = 2, u = v + (g/l) sin q
    assert _row("Ex. 5.8, single_link.sys", "(120)–(124)")["recomputed"] == "r = 2, L_g L_f h = 1"
    law = _row("Ex. 5.8, single_link.sys", "(120)–(128)")["recomputed"]
    assert "L_f²h = -g*sin(q)/l" in law and "q̈ = v" in law
    # a moving reference: ë = q̈ − q̈d = −(g/l) sin q + u − q̈d = −k1 e − k2 ė under (131); by scipy, a
    # sine reference qd = sin t is tracked from an error of 1 with e(t) = (1 + t)e^{−t} (k1 = 1, k2 = 2)
    assert _row("Ex. 5.8, single_link.sys", "(129)–(131)")["verdict"] == "reproduced"
    def plant(t, x):
        u = -math.sin(t) - (x[0] - math.sin(t)) - 2 * (x[1] - math.cos(t)) + G * math.sin(x[0])
        return [x[1], -G * math.sin(x[0]) + u]
    sol = solve_ivp(plant, (0, 5), [1.0, 1.0], rtol=1e-11, atol=1e-12)
    assert sol.y[0, -1] - math.sin(5) == pytest.approx(6 * math.exp(-5), abs=1e-8)
    # k1 = 1, k2 = 2 (single_link.sys): s² + 2s + 1 has the double root −1
    assert np.allclose(np.roots([1, 2, 1]), -1)
    assert "(s + 1)**2" in _row("Ex. 5.8, single_link.sys", "(130) with")["recomputed"]
    assert "(s + 1)**4" in _row("Remark 5.9, arm_computed_torque.sys", "e''")["recomputed"]
    assert all(r["verdict"] == "reproduced" for r in reproduced_rows("000")
               if "single_link" in r["source"] or "torque" in r["source"])


def test_theorem_5_7_as_printed_against_khalil():
    # f = (x2 + x3², x3, 0), g = e3: ad_f g = −∂f/∂x3 = (−2x3, −1, 0), ad_f² g = (1, 0, 0): det ≠ 0
    # everywhere, but [g, ad_f g] = ∂(ad_f g)/∂x3 = (−2, 0, 0) is not in span{g, ad_f g}: not linearizable
    # (Khalil, Theorem 13.2)
    x1, x2, x3 = sympy.symbols("x1 x2 x3")
    x, f, g = sympy.Matrix([x1, x2, x3]), sympy.Matrix([x2 + x3**2, x3, 0]), sympy.Matrix([0, 0, 1])

    def bracket(a, b):
        return b.jacobian(x) * a - a.jacobian(x) * b
    ad1 = bracket(f, g)
    ad2 = bracket(f, ad1)
    assert sympy.Matrix.hstack(g, ad1, ad2).det() != 0
    assert sympy.Matrix.hstack(g, ad1, bracket(g, ad1)).det() != 0
    row = _row("Thm 5.7, as printed", "conditions")
    assert row["verdict"] == "differs" and "linearizable no" in row["recomputed"]
    assert _row("Remark 5.9, arm_computed_torque.sys", "relative degree")["verdict"] == "reproduced"


# --- where the certificates come from

def test_a_missing_or_tampered_proof_makes_its_rows_not_reproduced(tmp_path, monkeypatch):
    import certify.reproduce.claim as claim
    from certify.reproduce import seed_000_nonlinear as nonlinear

    monkeypatch.setattr(claim, "PROOFS_DIR", tmp_path)  # no proofs at all
    outcome = nonlinear.vdot_row()
    assert outcome[1] == "not_reproduced" and "not generated yet" in outcome[2]
    # a V̇ = −5ėᵀė the kernel did not check: the decrease identity fails, so no verified lasalle remains
    doc = json.loads((claim.SYSTEMS_DIR.parent / "proofs" / "arm_pd_gravity.cert.json").read_text())
    doc["certificates"][0]["instantiation"]["decrease"]["D"] = [["5", "0"], ["0", "5"]]
    (tmp_path / "arm_pd_gravity.cert.json").write_text(json.dumps(doc))
    for evaluate in (nonlinear.vdot_row, nonlinear.conclusion_row, nonlinear.minimum_row):
        outcome = evaluate()
        assert outcome[1] == "not_reproduced" and "no verified lasalle certificate" in outcome[2], outcome


def test_a_row_reads_a_verified_certificate_beside_a_tampered_one(tmp_path):
    from certify.reproduce.claim import PROOFS_DIR, verified

    doc = json.loads((PROOFS_DIR / "arm_computed_torque.cert.json").read_text())
    tube = next(c for c in doc["certificates"] if c["kind"] == "clearance_tube")
    tube["claims"]["clearance"] = "1"  # more than the kernel can check
    (tmp_path / "arm.cert.json").write_text(json.dumps(doc))
    assert verified(tmp_path / "arm.cert.json", "relative_degree")[0]["claims"]["relative_degree"] == [2, 2]
    assert verified(tmp_path / "arm.cert.json", "clearance_tube") == (
        None, "arm.cert.json has no verified clearance_tube certificate")
