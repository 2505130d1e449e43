"""Seed 002 §3.3 rows of ``certify reproduce`` (certify.reproduce.crane): each verdict against a hand
derivation, and the exact checks shown to fail on a model or a formula that is wrong."""

from __future__ import annotations

import json
from fractions import Fraction

import sympy
from helpers import PROOFS, SYSTEMS

from certify.reproduce import crane

PROOF = PROOFS / "crane.cert.json"


def test_the_printed_rope_direction_is_not_along_the_rope():
    shown, verdict, note = crane.rope_direction_row()
    assert verdict == "differs"
    # Hand: r_t − r_l = (−l Sβ, −l CβSα, l CβCα), so Q = (−Sβ, −CβSα, CβCα); the printed (Sβ, CβSα, CβCα)
    # has Qᵀ ∂y/∂α = CβSα·l CβCα + CβCα·l CβSα = 2 l Sα Cα Cβ², which is 3√3/8 at α = β = π/6, l = 1.
    assert "-sin(beta)" in shown and "-sin(alpha)*cos(beta)" in shown
    assert "3*sqrt(3)/8" in note


def test_the_jacobian_is_the_model_s_and_a_wrong_entry_is_caught(tmp_path, monkeypatch):
    assert crane.jacobian_row()[1] == "reproduced"
    # the same output with a wrong sign in y2: the printed J_l no longer matches it
    text = (SYSTEMS / "crane.sys").read_text().replace("b + l*cos(beta)*sin(alpha)",
                                                       "b - l*cos(beta)*sin(alpha)")
    (tmp_path / "crane.sys").write_text(text)
    assert crane.jacobian_row(tmp_path / "crane.sys")[1] == "differs"


def test_the_model_obeys_newton_euler_and_a_tampered_model_does_not(tmp_path):
    assert crane.newton_euler_row()[1] == "reproduced"
    # a wrong Coriolis coefficient in beta'' (3 instead of 2): J_lᵀ(ÿ − g) is no longer 0
    text = (SYSTEMS / "crane.sys").read_text().replace("- 2*dl*dbeta", "- 3*dl*dbeta")
    assert text != (SYSTEMS / "crane.sys").read_text()
    (tmp_path / "crane.sys").write_text(text)
    assert crane.newton_euler_row(tmp_path / "crane.sys")[1] == "differs"


def test_one_integrator_is_not_enough_and_two_give_4_4_4():
    shown, verdict, _ = crane.one_integrator_row()
    # Hand: with u3 from ÿ3 = ν and ν' = w3, y3''' = w3, and u1, u2 cancel out of every ÿ_i (the rows of the
    # rank-1 decoupling matrix are proportional), so every y_i''' has w3 only: r = (3, 3, 3), a singular
    # decoupling matrix, 9 < 11 states.
    assert verdict == "reproduced" and "r = (3, 3, 3)" in shown and "u1, u2" in shown
    assert crane.extended_row()[:2] == ("[4, 4, 4]", "reproduced")
    assert crane.relative_degree_row()[:2] == ("[2, 2, 2]", "reproduced")


def test_psi_depends_on_u1_and_u2_as_the_script_s_own_function_does():
    shown, verdict, _ = crane.psi_row()
    cert = next(c for c in json.loads(PROOF.read_text())["certificates"] if c["kind"] == "linearizing_law")
    names = {n: sympy.Symbol(n) for n in ("alpha", "beta", "dalpha", "dbeta", "l", "nu", "u1", "u2")}
    u1, u2, beta = names["u1"], names["u2"], names["beta"]
    law = sympy.sympify(cert["instantiation"]["extension"]["law"].replace("^", "**"), locals=names)
    # ∂ψ/∂u1 = −sin(beta)·cos(alpha)·cos(beta)/(cos(alpha)·cos(beta)) = −sin(beta) ≢ 0 (and likewise u2)
    assert sympy.simplify(sympy.diff(law, u1) + sympy.sin(beta)) == 0
    assert sympy.diff(law, u2) != 0
    assert verdict == "differs" and shown == "ψ(x, ν, u1, u2)"


def test_high_gain_rates_scale_by_one_over_epsilon():
    shown, verdict, _ = crane.high_gain_row()
    assert verdict == "reproduced" and "ratio 2.5" in shown


def test_the_printed_scaling_matrix_differs_and_the_kernel_s_holds():
    shown, verdict, note = crane.scaling_row()
    assert verdict == "differs" and "5 entries for a chain of 4" in note
    # Hand: with D' = diag(ε^n, …, ε) = ε·D (D the kernel's), D'⁻¹AD' = A/ε, K̃D' = K/ε and D'⁻¹B = B/ε, so
    # ε·D'⁻¹(A − BK̃)D' − (A − BK) = BK·(1 − 1/ε): zero but in the last row, which is k_j·(1 − 1/ε).
    eps, k = Fraction(2, 5), [Fraction(1, 10), Fraction(3), Fraction(1, 7), Fraction(2)]
    residual = crane._printed_scaling(eps, 4, k)
    assert residual[:3] == [[0] * 4] * 3 and residual[3] == [kj * (1 - 1 / eps) for kj in k]


def test_the_time_scaled_loop_and_the_peaking_follow_from_the_certificate():
    assert crane.time_scaled_row()[1] == "reproduced"
    shown, verdict, _ = crane.peaking_row()
    cert = next(c for c in json.loads(PROOF.read_text())["certificates"] if c["kind"] == "model_following")
    gain, eps = cert["instantiation"]["gain"][0], sympy.Rational(cert["instantiation"]["epsilon"])
    # Hand: the worst vertex of |e_1(0)| ≤ 10 gives the high-gain input 10·k_1/ε⁴ at t = 0
    start = 10 * sympy.Rational(gain[0]) / eps ** 4
    assert verdict == "reproduced" and f"{float(start):.4g}" in shown
