"""delay_margin certificates written by hand: crossings and delay margins derived in closed form in the
comments, each certificate verified, each tampering rejected at the obligation that fails."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

from flint import fmpq, fmpq_mat
from helpers import failing_obligation, inst, tamper

from certify.kernel import system_hash, verify_document
from certify.kernel.delay import crossing_polynomial, quasi_polynomial

Doc = dict[str, Any]
ORDER = ["equilibrium", "linearization", "stable_without_delay", "crossings", "delay_margin"]

# The scalar loop of seed 001: ẋ = x + u, u = −2x(t − T), i.e. 1/(s − 1 + 2e^{−sT}). By hand: p = s − 1,
# q = 2; |jω − 1|² = ω² + 1 = 4 gives ω = √3, e^{−jωT} = −p/q = (1 − j√3)/2 = e^{−jπ/3}, so ωT = π/3 and
# T* = π/(3√3) ≈ 0.6046. F(w) = (w + 1) − 4 = w − 3.
SCALAR_STAR = math.pi / (3 * math.sqrt(3))


def system(states: list[str], dynamics: list[str], law: str, inputs: tuple[str, ...] = ("u",),
           equilibria: list[Doc] | None = None) -> Doc:
    return {"name": "s", "parameters": [], "states": states, "inputs": list(inputs), "outputs": [],
            "dynamics": [[x, f] for x, f in zip(states, dynamics, strict=True)], "fast": [],
            "perturbation": None, "equilibria": equilibria or [], "feedback": [[inputs[0], law]],
            "regions": []}


def document(sys: Doc, a: list[list[str]], b: list[list[str]], k: list[list[str]],
             crossings: list[list[str]], margin: list[str] | None, equilibrium: str | None = None) -> Doc:
    cert = {"id": "delay_margin" + (f"@{equilibrium}" if equilibrium else ""), "kind": "delay_margin",
            "name": None,
            "theorem": {"name": "Delay margin by imaginary-axis crossings", "citation": "WM 1987"},
            "instantiation": {"equilibrium": equilibrium, "A": a, "B": b, "K": k, "crossings": crossings,
                              "delay_margin": margin},
            "claims": {"delay_margin": "inf" if margin is None else margin},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in ORDER]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def verdicts(doc: Doc) -> tuple[str, dict[str, tuple[str, str]], str]:
    v = verify_document(doc)
    assert v.error is None, v.error
    c = v.certificates[0]
    return c.verdict, {o.name: (o.verdict, o.detail) for o in c.obligations}, c.statement


def bracket(t: float, lo: float, hi: float) -> list[str]:
    """[t + lo, t + hi] as exact decimals (12 digits)."""
    return [str(Fraction(round((t + d) * 10**12), 10**12)) for d in (lo, hi)]


SCALAR = system(["x"], ["x + u"], "-2*x")


def scalar(margin: list[str] | None, crossings: list[list[str]] | None = None) -> Doc:
    return document(SCALAR, [["1"]], [["1"]], [["-2"]], [["2", "4"]] if crossings is None else crossings,
                    margin)


def test_scalar_loop_margin_matches_the_closed_form() -> None:
    overall, obs, statement = verdicts(scalar(["6045/10000", "6047/10000"]))
    assert overall == "verified", obs
    assert statement.startswith("For every delay T in [0, 0.6045)") and "ω ≈ 1.73205" in statement
    # the kernel's enclosure is far tighter than 1e-12 around π/(3√3) …
    overall, obs, _ = verdicts(scalar(bracket(SCALAR_STAR, -1e-12, 1e-12)))
    assert overall == "verified", obs
    # … and a bracket just beside it, excluding the closed form, is rejected
    name, detail = failing_obligation(scalar(bracket(SCALAR_STAR, 2e-12, 4e-12)))
    assert name == "delay_margin" and "outside the claimed" in detail
    name, _ = failing_obligation(scalar(bracket(SCALAR_STAR, -4e-12, -2e-12)))
    assert name == "delay_margin"


def test_polynomials_by_hand() -> None:
    p, q = quasi_polynomial(fmpq_mat([[1]]), fmpq_mat([[1]]), fmpq_mat([[-2]]))
    assert p.coeffs() == [-1, 1] and q.coeffs() == [2]
    assert crossing_polynomial(p, q).coeffs() == [-3, 1]


def test_tampered_crossings_rejected() -> None:
    margin = ["6045/10000", "6047/10000"]
    name, detail = failing_obligation(scalar(margin, [["4", "5"]]))
    assert name == "crossings" and "holds 0 roots" in detail
    name, detail = failing_obligation(scalar(margin, [["2", "4"], ["4", "5"]]))
    assert name == "crossings" and "crossings[1]" in detail
    name, detail = failing_obligation(scalar(margin, []))
    assert name == "crossings" and "1 positive root(s), but 0" in detail
    name, detail = failing_obligation(scalar(margin, [["1", "4"], ["2", "3"]]))
    assert name == "crossings" and "begins before" in detail
    assert verdicts(scalar(margin, [["0", "100"]]))[0] == "verified"  # any isolating interval will do


def test_tampered_margins_rejected() -> None:
    name, _ = failing_obligation(scalar(["1/2", "6/10"]))
    assert name == "delay_margin"
    name, detail = failing_obligation(scalar(None))  # +∞ with a crossing
    assert name == "delay_margin" and "exactly when there is no crossing" in detail
    doc = tamper(scalar(["6045/10000", "6047/10000"]),
                 lambda d: d["certificates"][0]["claims"].update(delay_margin="inf"))
    assert failing_obligation(doc)[0] == "claims"
    doc = tamper(scalar(["6045/10000", "6047/10000"]), lambda d: inst(d).update(K=[["-3"]]))
    name, detail = failing_obligation(doc)
    assert name == "linearization" and "K[0][0] = -2" in detail


def test_delay_independent_stability() -> None:
    # ẋ = −2x + u, u = −x(t − T): p = s + 2, q = 1, |jω + 2|² = ω² + 4 > 1 for every ω: no crossing
    sys = system(["x"], ["-2*x + u"], "-x")
    overall, obs, statement = verdicts(document(sys, [["-2"]], [["1"]], [["-1"]], [], None))
    assert overall == "verified", obs
    assert "every delay T ≥ 0" in statement
    name, detail = failing_obligation(document(sys, [["-2"]], [["1"]], [["-1"]], [], ["1", "2"]))
    assert name == "delay_margin"


def test_second_order_margin_matches_the_closed_form() -> None:
    # ẋ1 = x2, ẋ2 = −x2 + u, u = −x1(t − T): p = s(s + 1), q = 1. |jω(jω + 1)|² = ω⁴ + ω² = 1 gives
    # w = ω² = (√5 − 1)/2; e^{jωT} = −q/p, θ = π + arg(q/p) = π − (π/2 + atan ω), so T* = (π/2 − atan ω)/ω.
    sys = system(["x1", "x2"], ["x2", "-x2 + u"], "-x1")
    omega = math.sqrt((math.sqrt(5) - 1) / 2)
    star = (math.pi / 2 - math.atan(omega)) / omega
    doc = document(sys, [["0", "1"], ["0", "-1"]], [["0"], ["1"]], [["-1", "0"]], [["1/2", "7/10"]],
                   bracket(star, -1e-12, 1e-12))
    overall, obs, statement = verdicts(doc)
    assert overall == "verified", obs
    assert f"ω ≈ {omega:.6g}"[:10] in statement
    p, q = quasi_polynomial(fmpq_mat([[0, 1], [0, -1]]), fmpq_mat([[0], [1]]), fmpq_mat([[-1, 0]]))
    assert crossing_polynomial(p, q).coeffs() == [-1, 1, 1]  # w² + w − 1
    assert fmpq(1, 2) < fmpq(618, 1000) < fmpq(7, 10)


def test_unstable_without_delay_and_schema() -> None:
    # u = −x/2: p + q = s − 1/2 is not Hurwitz
    sys = system(["x"], ["x + u"], "-x/2")
    name, detail = failing_obligation(document(sys, [["1"]], [["1"]], [["-1/2"]], [], None))
    assert name == "stable_without_delay" and "not stable without delay" in detail
    two = system(["x"], ["x + u + v"], "-2*x", inputs=("u", "v"))
    assert failing_obligation(document(two, [["1"]], [["1", "1"]], [["-2"]], [], None))[0] == "schema"
    bad = tamper(scalar(["6045/10000", "6047/10000"]), lambda d: inst(d).update(crossings=[["3", "2"]]))
    assert failing_obligation(bad)[0] == "schema"
    # an equilibrium away from the origin, with the law's value u* = k(x*) checked
    eq = [{"name": "one", "state": [["x", "1"]], "input": [["u", "-1"]]}]
    moved = system(["x"], ["x + u"], "1 - 2*x", equilibria=eq)
    doc = document(moved, [["1"]], [["1"]], [["-2"]], [["2", "4"]], ["6045/10000", "6047/10000"], "one")
    assert verdicts(doc)[0] == "verified"
    wrong = tamper(doc, lambda d: d["system"]["feedback"][0].__setitem__(1, "2 - 2*x"))
    name, detail = failing_obligation(wrong)
    assert name == "equilibrium" and "k(x*) − u*" in detail


def test_refused_on_a_singularly_perturbed_system() -> None:
    sys = dict(SCALAR, states=["x", "z"], dynamics=[["x", "x + u"], ["z", "-z"]], fast=["z"],
               perturbation="eps")
    doc = document(sys, [["1", "0"], ["0", "-1"]], [["1"], ["0"]], [["-2", "0"]], [["2", "4"]],
                   ["6045/10000", "6047/10000"])
    name, detail = failing_obligation(doc)
    assert name == "schema" and "singularly perturbed" in detail
