"""Simulating a singularly perturbed system ẋ = f(x, z), ε ż = g(x, z): integrated as ż = g/ε (LSODA, analytic
Jacobian) at the ε of each scenario; a campaign without an ε is skipped with its reason, never run.

Example 1 of seed 001 (docs: /work/shared/reference/MODELS.md §2) is checked against a bound derived by hand.
With h(x, u) = u + (2 + u⁴)x, the plant is ẋ = −x + h and the fast state runs the Newton flow ε u̇ = −h/h_u, so

    e = x − 0.3·e^{−t}:  ė = −e + h,  e(0) = 0   ⇒  e(t) = ∫₀ᵗ e^{−(t−s)} h(s) ds;
    dh/dt = h_x ẋ + h_u u̇ = h_x ẋ − h/ε          ⇒  |h(t)| ≤ |h(0)| e^{−t/ε} + ε·M,

with M a bound of |h_x ẋ| = (2 + u⁴)|u + (1 + u⁴)x| along the trajectory. While it stays in the seed's box
|x| ≤ 0.338, |u| ≤ 0.88: M ≤ (2 + 0.88⁴)(0.88 + (1 + 0.88⁴)·0.338) < 3.8. Hence, for every t,

    |x(t) − 0.3·e^{−t}| ≤ |h(0)|·ε/(1 − ε) + ε·M    (h(0) = 0.8 + 2.4096·0.3 = 1.52288),

about 0.053 at ε = 1/100: the reduced flow ẋ = −x after a boundary layer of width O(ε). The bound is loose
(the trajectory does better) but it is a theorem about the exact solution, so a simulation that broke it
would be wrong; integration error (rtol 1e-8) is far below it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy

from certify.dsl import load, parse
from certify.simulate import CertifiedSet, double_check, numeric, scenario_plots

EXAMPLE_1 = Path(__file__).resolve().parents[1] / "systems" / "implicit_scalar.sys"
BOX_X, BOX_U = 0.338, 0.88
M = (2 + BOX_U**4) * (BOX_U + (1 + BOX_U**4) * BOX_X)
H0 = 0.8 + (2 + 0.8**4) * 0.3


@pytest.fixture(scope="module")
def example():
    return load(EXAMPLE_1)


def trajectory(system, epsilon: sympy.Rational, horizon: float = 10.0):
    dyn = numeric.dynamics(system, None, epsilon)
    t, X, note = numeric.integrate(dyn, np.array([0.3, 0.8]), horizon, points=4001)
    assert note == ""
    return t, X


@pytest.mark.parametrize("epsilon", [sympy.Rational(1, 10**k) for k in (2, 3, 6)])
def test_example_1_follows_the_reduced_flow_within_the_derived_bound(example, epsilon):
    assert M < 3.8
    t, (x, u) = trajectory(example, epsilon)
    eps = float(epsilon)
    assert np.all(np.abs(x) <= BOX_X) and np.all(np.abs(u) <= BOX_U)  # where M bounds |h_x ẋ|
    assert np.max(np.abs(x - 0.3 * np.exp(-t))) <= H0 * eps / (1 - eps) + eps * M
    h = u + (2 + u**4) * x
    assert np.all(np.abs(h) <= H0 * np.exp(-t / eps) + eps * M + 1e-9)  # u tracks the root of h(x, ·) = 0
    # converges toward (0, 0): by T = 10 both are within 1e-3 (0.3·e^{-10} ≈ 1.4e-5 on the reduced flow)
    assert abs(x[-1]) < 1e-3 and abs(u[-1]) < 1e-3


def test_the_boundary_layer_is_fast(example):
    """ε = 1/100: u starts at 0.8 and must reach the root u ≈ −2x of h(x, u) = 0 within a few ε."""
    t, (x, u) = trajectory(example, sympy.Rational(1, 100), horizon=1.0)
    k = np.searchsorted(t, 0.1)  # 10 ε
    assert u[0] == pytest.approx(0.8) and u[k] < 0  # it crossed over to the other side of 0
    assert abs(u[k] + (2 + u[k] ** 4) * x[k]) <= H0 * np.exp(-10) + 0.01 * M


def test_the_analytic_jacobian_matches_central_differences():
    s = parse("system sp\nperturbation eps\nstate x\nfast z\nder x = z + x^2\nder z = -z - sin(x)\n", "s.sys")
    rhs, jac = numeric.dynamics(s, None, sympy.Rational(1, 1000)).functions()
    point, step = np.array([0.3, -0.2]), 1e-6
    columns = [(rhs(0.0, point + step * e) - rhs(0.0, point - step * e)) / (2 * step) for e in np.eye(2)]
    assert np.allclose(jac(0.0, point), np.array(columns).T, rtol=1e-6)
    # and the fast row is g/ε: at (0.3, -0.2), g = 0.2 - sin(0.3)
    assert rhs(0.0, point)[1] == pytest.approx((0.2 - np.sin(0.3)) * 1000)


def test_without_an_epsilon_the_integration_refuses_and_a_campaign_is_skipped(example):
    with pytest.raises(ValueError, match="singularly perturbed: a value eps > 0 is needed"):
        numeric.dynamics(example, None)
    x, u = example.states
    cset = CertifiedSet(V=x**2 + (u + 2 * x) ** 2, equilibrium={x: sympy.Integer(0), u: sympy.Integer(0)},
                        claim="local")
    skipped = double_check(example, cset, samples=4)
    assert not skipped.contradicts and skipped.plots == []
    assert skipped.evidence == {"skipped": "the system is singularly perturbed (eps·der u = g): a campaign "
                                           "needs a value of eps, and none was given"}
    ran = double_check(example, cset, samples=4, epsilon=sympy.Rational(1, 100))
    # the linearization at 0 with ε = 1/100 is [[1, 1], [-200, -100]]: s² + 99 s + 100, both roots < 0
    assert ran.evidence["samples"] == 4 and ran.evidence["converged"] == 4


def test_the_scenarios_are_a_sweep_over_epsilon(example):
    plots = scenario_plots(example)
    assert [p["title"] for p in plots] == [
        f"scenario eps_1e_{k}: from x = 0.3, u = 0.8 for 10 with eps = {10.0 ** -k:.6g}" for k in (1, 2, 3)]
