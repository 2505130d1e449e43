"""Tests of certify.simulate: evidence on true claims, counterexamples on false ones, determinism."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest
import scipy.linalg
import sympy

from certify.certified_sets import CertifiedSet, SimulationEvidence
from certify.dsl import System, parse
from certify.simulate import double_check, sample_set, scenario_plots

SVG = "{http://www.w3.org/2000/svg}"


def system(text: str) -> System:
    return parse(text, "t.sys")


def at_origin(s: System) -> dict[sympy.Symbol, sympy.Expr]:
    return {x: sympy.Integer(0) for x in s.states}


def lyapunov_V(s: System, A: np.ndarray) -> tuple[sympy.Expr, np.ndarray]:
    """V = x^T P x with A^T P + P A = -I (P rounded to rationals), and P as floats."""
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(len(A)))
    exact = sympy.Matrix(len(A), len(A), lambda i, j: sympy.Rational(P[i, j]).limit_denominator(10**9))
    x = sympy.Matrix(s.states)
    return sympy.expand((x.T * exact * x)[0]), np.array(exact.tolist(), dtype=float)


def without_seconds(ev: SimulationEvidence) -> dict[str, Any]:
    return {k: v for k, v in ev.evidence.items() if k != "seconds"}


LINEAR = """system lin
state x1, x2
der x1 = x2
der x2 = -2*x1 - 3*x2
"""

CUBIC = """system cubic
state x
der x = -x + x^3
"""


@pytest.fixture(scope="module")
def linear() -> tuple[System, CertifiedSet, np.ndarray]:
    s = system(LINEAR)
    V, P = lyapunov_V(s, np.array([[0.0, 1.0], [-2.0, -3.0]]))
    return s, CertifiedSet(V=V, equilibrium=at_origin(s), level=sympy.Rational(3, 2), box=None), P


@pytest.fixture(scope="module")
def linear_evidence(linear: tuple[System, CertifiedSet, np.ndarray]) -> SimulationEvidence:
    s, cset, _ = linear
    return double_check(s, cset, samples=24)


def test_true_linear_claim_has_no_counterexample(linear_evidence: SimulationEvidence) -> None:
    ev = linear_evidence.evidence
    assert not linear_evidence.contradicts and ev["counterexamples"] == []
    assert ev["samples"] == 24 and ev["converged"] == 24 and ev["left_set"] == 0
    assert ev["max_V_ratio"] <= 1 + 1e-9
    assert ev["max_relative_V_increase"] <= 1e-6
    assert ev["method"].startswith("LSODA")
    assert ev["horizon"] == pytest.approx(20.0)  # 20 time constants of the slowest mode, -1


def test_samples_lie_in_the_set(linear: tuple[System, CertifiedSet, np.ndarray]) -> None:
    s, cset, P = linear
    x0 = sample_set(s, cset, samples=40, seed=3)
    values = np.einsum("ki,ij,kj->k", x0, P, x0)
    assert x0.shape == (40, 2)
    assert np.all(values <= 1.5 * (1 + 1e-12))
    assert np.sum(np.isclose(values, 0.99 * 1.5, rtol=1e-9)) == 10  # a quarter on V = 0.99 c
    assert values.min() < 0.5  # the interior is sampled too


def test_false_region_of_attraction_is_contradicted() -> None:
    # x' = -x + x^3 converges exactly for |x| < 1, but {x^2 <= 2} reaches |x| = 1.414.
    s = system(CUBIC)
    cset = CertifiedSet(V=s.states[0] ** 2, equilibrium=at_origin(s), level=sympy.Integer(2), box=None)
    ev = double_check(s, cset, samples=32)
    assert ev.contradicts
    x0 = np.abs(np.array(sample_set(s, cset, samples=32)[:, 0]))
    flagged = {c["index"] for c in ev.evidence["counterexamples"]}
    assert flagged == {k for k, x in enumerate(x0) if x > 1}
    assert all(x0[k] > 1 for k in flagged) and all(x0[k] < 1 for k in set(range(32)) - flagged)
    assert ev.evidence["left_set"] == len(flagged) > 0
    for c in ev.evidence["counterexamples"]:
        assert "V increases" in c["reason"] and c["t"] >= 0 and len(c["x0"]) == 1


def test_unstable_linear_system_is_contradicted() -> None:
    s = system("system saddle\nstate x1, x2\nder x1 = x1\nder x2 = -x2\n")
    x1, x2 = s.states
    cset = CertifiedSet(V=x1**2 + x2**2, equilibrium=at_origin(s), level=sympy.Integer(1), box=None)
    ev = double_check(s, cset, samples=16, horizon=10.0)
    assert ev.contradicts
    assert len(ev.evidence["counterexamples"]) == 16  # almost every x1(0) != 0 grows
    assert ev.evidence["converged"] == 0
    assert ev.evidence["max_V_ratio"] > 1


def test_feedback_closes_the_loop() -> None:
    # Open loop x' = x + u is unstable; u = -k x with k = 2 makes it x' = -x.
    s = system("system fb\nparameter k = 2\nstate x\ninput u\nder x = x + u\nfeedback u = -k*x\n")
    cset = CertifiedSet(V=s.states[0] ** 2, equilibrium=at_origin(s), level=sympy.Integer(4), box=None)
    ev = double_check(s, cset, samples=12)
    assert not ev.contradicts and ev.evidence["converged"] == 12
    assert ev.evidence["horizon"] == pytest.approx(20.0)
    held = double_check(s, cset, samples=12, inputs={"u": sympy.Integer(0)})
    assert held.contradicts  # u held at 0: the open loop diverges


def test_global_lasalle_claim() -> None:
    # Damped oscillator: V = x^2 + v^2 has V' = -2 v^2 <= 0 only (LaSalle).
    s = system("system osc\nstate x, v\nder x = v\nder v = -x - v\n")
    x, v = s.states
    cset = CertifiedSet(V=x**2 + v**2, equilibrium=at_origin(s), level=None,
                        box={x: (-2.0, 2.0), v: (-3.0, 3.0)}, claim="lasalle")
    ev = double_check(s, cset, samples=16)
    assert not ev.contradicts
    assert ev.evidence["left_set"] == 0 and ev.evidence["converged"] == 16
    x0 = sample_set(s, cset, samples=16)
    assert np.all(np.abs(x0[:, 0]) <= 2) and np.all(np.abs(x0[:, 1]) <= 3)
    assert np.any(np.isclose(np.abs(x0), [2.0, 3.0]).any(axis=1))  # some samples on the faces


def test_nonquadratic_V_sampling_stays_in_the_set() -> None:
    s = system("system quartic\nstate x, y\nder x = -x - y^3\nder y = x - y\n")
    x, y = s.states
    V = x**2 / 2 + y**4 / 4
    cset = CertifiedSet(V=V, equilibrium=at_origin(s), level=sympy.Integer(1), box=None)
    x0 = sample_set(s, cset, samples=20, seed=5)
    values = x0[:, 0] ** 2 / 2 + x0[:, 1] ** 4 / 4
    assert np.all(values <= 1 + 1e-12) and np.sum(np.isclose(values, 0.99)) == 5
    ev = double_check(s, cset, samples=20, seed=5)  # V' = -x^2 - y^4 < 0: a true claim
    assert not ev.contradicts and ev.evidence["converged"] == 20


def test_determinism_seed_and_workers(linear: tuple[System, CertifiedSet, np.ndarray],
                                      linear_evidence: SimulationEvidence) -> None:
    s, cset, _ = linear
    again = double_check(s, cset, samples=24)
    assert without_seconds(again) == without_seconds(linear_evidence)
    assert [p["svg"] for p in again.plots] == [p["svg"] for p in linear_evidence.plots]
    pooled = double_check(s, cset, samples=24, workers=2)
    assert without_seconds(pooled) == without_seconds(linear_evidence)
    assert [p["svg"] for p in pooled.plots] == [p["svg"] for p in linear_evidence.plots]
    assert not np.array_equal(sample_set(s, cset, samples=24, seed=1), sample_set(s, cset, samples=24))


def test_counterexamples_identical_across_workers() -> None:
    s = system(CUBIC)
    cset = CertifiedSet(V=s.states[0] ** 2, equilibrium=at_origin(s), level=sympy.Integer(2), box=None)
    one = double_check(s, cset, samples=16, seed=7)
    two = double_check(s, cset, samples=16, seed=7, workers=2)
    assert one.contradicts and without_seconds(one) == without_seconds(two)


def test_stiff_system_integrates_and_converges() -> None:
    # eps = 1e-6: the fast mode is a million times faster than the slow one.
    s = system("system stiff\nparameter eps = 1/1000000\nstate x, z\n"
               "der x = -x + z\nder z = (-z + x^2)/eps\n")
    x, z = s.states
    cset = CertifiedSet(V=x**2 + z**2, equilibrium=at_origin(s), level=sympy.Rational(1, 10), box=None)
    ev = double_check(s, cset, samples=8)
    assert ev.evidence["converged"] == 8
    assert ev.evidence["horizon"] == pytest.approx(20.0)
    # An explicit method would need ~1e7 steps per trajectory here.
    assert ev.evidence["rhs_evaluations"] / 8 < 20_000


def svg_paths(svg: str) -> list[str]:
    root = ET.fromstring(svg)
    assert root.tag == SVG + "svg"
    return [p.get("d", "") for p in root.iter(SVG + "path")]


def test_plots_are_valid_deterministic_svg(linear_evidence: SimulationEvidence) -> None:
    plots = linear_evidence.plots
    assert len(plots) == 2  # the phase plane and V(t)/V(0)
    assert "phase plane" in plots[0]["title"] and "V(x(t))/V(x(0))" in plots[1]["title"]
    for plot in plots:
        assert any(d.strip() for d in svg_paths(plot["svg"]))
        assert "<script" not in plot["svg"] and "Date" not in plot["svg"]


def test_plots_per_dimension() -> None:
    s = system("system four\nstate a, b, c, d\nder a = -a + b\nder b = -b\nder c = -c + d^2\n"
               "der d = -2*d\n")
    a, b, c, d = s.states
    cset = CertifiedSet(V=a**2 + b**2 + c**2 + d**2, equilibrium=at_origin(s), level=sympy.Rational(1, 4),
                        box=None)
    ev = double_check(s, cset, samples=8)
    titles = [p["title"] for p in ev.plots]
    assert len(titles) == 3 and titles[0].startswith("a, b: slice") and titles[1].startswith("c, d: slice")
    for plot in ev.plots:
        svg_paths(plot["svg"])


def test_scenario_plots() -> None:
    s = system("""system osc
state x, v
input u
parameter k = 2
der x = v
der v = u
feedback u = -k*x - v
simulate step: from x = 1, v = 0 for 10
""")
    plots = scenario_plots(s)
    assert len(plots) == 1
    assert plots[0]["title"] == "scenario step: from x = 1, v = 0 for 10"
    assert any(d.strip() for d in svg_paths(plots[0]["svg"]))
    assert plots == scenario_plots(s)  # deterministic
    # Both state curves are drawn (matplotlib's first two line colours), each with many vertices.
    root = ET.fromstring(plots[0]["svg"])
    for colour in ("#1f77b4", "#ff7f0e"):
        curves = [p.get("d", "") for p in root.iter(SVG + "path")
                  if f"stroke: {colour}" in p.get("style", "")]
        assert curves and max(d.count("L") for d in curves) > 20, colour


def test_bad_inputs_are_reported() -> None:
    s = system(LINEAR)
    x1, x2 = s.states
    outside = CertifiedSet(V=x1**2 + x2**2 + 1, equilibrium=at_origin(s), level=sympy.Rational(1, 2),
                           box=None)
    with pytest.raises(ValueError, match="not in the set"):
        double_check(s, outside, samples=4)
    missing = CertifiedSet(V=x1**2 + x2**2, equilibrium={x1: sympy.Integer(0)}, level=sympy.Integer(1),
                           box=None)
    with pytest.raises(ValueError, match="no value for state"):
        double_check(s, missing, samples=4)
