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

For large ε the Newton flow is too slow to track the root and the trajectory reaches the singular manifold
1 + 4u³x = 0 (h_u = 0): there u̇ = −h/(ε h_u) is undefined, and the integration must stop and say so. The
hit is checked on the recorded states alone (1 + 4u³x positive along the run, ≈ 0 at its end), and its
time against scipy's own event location (solve_ivp with a terminal event, a second root finder).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import sympy
from scipy.integrate import solve_ivp

from certify.certified_sets import CertifiedSet
from certify.dsl import load, parse
from certify.simulate import codegen, double_check, numeric, scenario_plots

EXAMPLE_1 = Path(__file__).resolve().parents[1] / "systems" / "implicit_scalar.sys"
BOX_X, BOX_U = 0.338, 0.88
M = (2 + BOX_U**4) * (BOX_U + (1 + BOX_U**4) * BOX_X)
H0 = 0.8 + (2 + 0.8**4) * 0.3


@pytest.fixture(scope="module")
def example():
    return load(EXAMPLE_1)


def figure_3(system) -> list:
    """The scenarios of Figure 3 (from (0.3, 0.8)); the file has others, from inside the level set."""
    return [p for p in scenario_plots(system) if p["title"].startswith("scenario eps_1e_")]


def trajectory(system, epsilon: sympy.Rational, horizon: float = 10.0):
    dyn = codegen.dynamics(system, None, epsilon)
    run = numeric.integrate(dyn, np.array([0.3, 0.8]), horizon, points=4001)
    assert run.note == "" and run.singular == "" and run.t_end == horizon
    return run.t, run.X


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
    rhs, jac = codegen.dynamics(s, None, sympy.Rational(1, 1000)).functions()
    point, step = np.array([0.3, -0.2]), 1e-6
    columns = [(rhs(0.0, point + step * e) - rhs(0.0, point - step * e)) / (2 * step) for e in np.eye(2)]
    assert np.allclose(jac(0.0, point), np.array(columns).T, rtol=1e-6)
    # and the fast row is g/ε: at (0.3, -0.2), g = 0.2 - sin(0.3)
    assert rhs(0.0, point)[1] == pytest.approx((0.2 - np.sin(0.3)) * 1000)


def test_without_an_epsilon_the_integration_refuses_and_a_campaign_is_skipped(example):
    with pytest.raises(ValueError, match="singularly perturbed: a value eps > 0 is needed"):
        codegen.dynamics(example, None)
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
    plots = figure_3(example)
    assert [p["title"] for p in plots] == [
        f"scenario eps_1e_{k}: from x = 0.3, u = 0.8 for 10 with eps = {10.0 ** -k:.6g}" for k in (1, 2, 3)]


def test_scenarios_record_their_evidence_and_no_hit_below_the_critical_eps(example):
    for plot in figure_3(example):  # ε = 1/10, 1/100, 1/1000: all reach the horizon
        ev = plot["evidence"]
        assert ev["stopped"] == "" and ev["singular_manifold"] == "" and ev["t_end"] == 10.0
        assert abs(ev["final_state"]["x"]) < 1e-3 and abs(ev["final_state"]["u"]) < 1e-3
        assert ev["rhs_evaluations"] > 0


def test_the_denominators_of_the_right_hand_side_are_found_as_written(example):
    dyn = codegen.dynamics(example, None, sympy.Rational(1, 10))
    assert dyn.denominator_text == ("1 + 4*u^3*x",)
    s = parse("system d\nstate x, y\nder x = 1/(1 + y^2) + x/(x - 2)\nder y = -y/sqrt(x + 3)\n", "d.sys")
    # 1 + y² depends on the state but never vanishes: still a denominator as written, harmless
    assert set(codegen.dynamics(s).denominator_text) == {"1 + y^2", "-2 + x", "3 + x"}


@pytest.mark.parametrize("epsilon", [sympy.Rational(1, 5), sympy.Rational(3, 10)])
def test_example_1_stops_where_it_hits_the_singular_manifold(example, epsilon):
    dyn = codegen.dynamics(example, None, epsilon)
    run = numeric.integrate(dyn, np.array([0.3, 0.8]), 10.0, points=4001)
    assert run.singular == "1 + 4*u^3*x"
    assert run.note == f"hit the singular manifold 1 + 4*u^3*x = 0 at t = {run.t_end:.6g}"
    x, u = run.X
    d = 1 + 4 * u**3 * x  # recomputed from the recorded states, not by certify's code
    assert d[0] == pytest.approx(1 + 4 * 0.8**3 * 0.3) and np.all(d[:-1] > 0) and abs(d[-1]) < 1e-6
    # a second root finder: scipy's terminal event on the same denominator
    rhs, jac = dyn.functions()

    def manifold(t, y):
        return 1 + 4 * y[1] ** 3 * y[0]

    manifold.terminal = True
    sol = solve_ivp(rhs, (0, 10), [0.3, 0.8], method="LSODA", jac=jac, rtol=1e-8, atol=1e-10, events=manifold)
    assert sol.status == 1 and run.t_end == pytest.approx(sol.t_events[0][0], rel=1e-6)


def test_a_scenario_that_hits_the_manifold_says_so_in_its_title_and_evidence():
    scenario = "simulate slow: from x = 3/10, u = 4/5 for 10 with eps = 3/10\n"
    text = EXAMPLE_1.read_text().split("# Figure 3")[0] + scenario
    (plot,) = scenario_plots(parse(text, "slow.sys"))
    ev = plot["evidence"]
    assert ev["singular_manifold"] == "1 + 4*u^3*x = 0" and 0 < ev["t_end"] < 1
    assert ev["stopped"] == f"hit the singular manifold 1 + 4*u^3*x = 0 at t = {ev['t_end']:.6g}"
    assert plot["title"].endswith("; " + ev["stopped"])


def test_a_finite_time_hit_of_a_denominator_is_located():
    """ẋ = 1/(2 − x), x(0) = 0: (2 − x)² = 4 − 2t by hand, so x reaches 2 (where 2 − x = 0) at t = 2."""
    run = numeric.integrate(codegen.dynamics(parse("system a\nstate x\nder x = 1/(2 - x)\n", "a.sys")),
                            np.array([0.0]), 5.0)
    assert run.singular == "2 - x" and run.t_end == pytest.approx(2.0, abs=1e-5)
    k = run.t < 1.9
    assert np.allclose(run.X[0, k], 2 - np.sqrt(4 - 2 * run.t[k]), atol=1e-6)


def test_a_start_on_the_manifold_is_not_integrated():
    s = parse("system a\nstate x\nder x = 1/(2 - x)\n", "a.sys")
    run = numeric.integrate(codegen.dynamics(s), np.array([2.0]), 5.0)
    assert run.t_end == 0.0 and run.note == "hit the singular manifold 2 - x = 0 at t = 0"


def test_the_stiff_benchmark_agrees_with_rk45(capsys):
    """bench/stiff_sim.py (no timing asserted): certify's path and RK45 reach the same final state."""
    path = EXAMPLE_1.parents[1] / "bench" / "stiff_sim.py"
    spec = importlib.util.spec_from_file_location("stiff_sim", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--epsilon", "1/1000", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "ratio RK45 / certify" in out and "DISAGREE" not in out


def test_the_epsilon_sweep_finds_the_empirical_critical_eps_of_example_1(example):
    """Second method: Example 1 written out by hand; scipy LSODA (numeric Jacobian), event on 1 + 4u³x."""

    def hand(eps):
        def rhs(t, y):
            x, u = y
            return [u + (1 + u**4) * x, -(u + (2 + u**4) * x) / (eps * (1 + 4 * u**3 * x))]

        def manifold(t, y):
            return 1 + 4 * y[1] ** 3 * y[0]

        manifold.terminal = True
        return solve_ivp(rhs, (0, 10), [0.3, 0.8], method="LSODA", rtol=1e-8, atol=1e-10, events=manifold)

    evidence = scenario_plots(example)[0]["evidence"]["epsilon_sweep"]
    assert evidence["grid"][0] == 1e-3 and evidence["grid"][-1] == 10.0
    assert evidence["critical_epsilon"] == 0.1
    assert evidence["first_failure"]["epsilon"] == 0.2 and evidence["first_failure"]["outcome"] == "singular"
    for eps in (e for e in evidence["grid"] if e <= 0.1):
        sol = hand(eps)
        assert sol.status == 0 and np.linalg.norm(sol.y[:, -1]) < 1e-3 * np.hypot(0.3, 0.8)
    sol = hand(0.2)
    assert sol.status == 1 and sol.t_events[0][0] == pytest.approx(evidence["runs"][7]["t_end"], rel=1e-5)
    assert all(r["outcome"] == "singular" for r in evidence["runs"][7:])  # every larger ε hits it too
    # the same sweep is shared by the three scenarios (same start, horizon and inputs)
    assert all(p["evidence"]["epsilon_sweep"] == evidence for p in figure_3(example))


SLOW = """
system slow
state x
fast z
perturbation eps
der x = -x/50 + z
der z = -z
equilibrium origin: x = 0, z = 0
"""


def test_a_slow_mode_is_reported_as_observed_not_as_a_counterexample() -> None:
    """By hand: z = e^(−t/ε) and x' = −x/50 + z give, with k = 1/ε − 1/50,
    x(t) = e^(−t/50)(1 + (1 − e^(−kt))/k), so from (1, 1) the run is still at about 0.47 of its start's
    distance at t = 20 (the slow mode −1/50)."""
    from certify.report.simulation import sweep_note
    from certify.simulate.sweep import epsilon_sweep

    evidence = epsilon_sweep(parse(SLOW, "slow.sys"), np.array([1.0, 1.0]), 20.0, {})
    eps = evidence["first_failure"]["epsilon"]
    k = 1 / eps - 1 / 50
    x20 = np.exp(-20 / 50) * (1 + (1 - np.exp(-20 * k)) / k)
    ratio = np.hypot(x20, np.exp(-20 / eps)) / np.hypot(1, 1)
    assert evidence["critical_epsilon"] is None and evidence["first_failure"]["outcome"] == "not converged"
    observed = evidence["first_failure"]["observed"]
    assert f"fell to {ratio:.2g} of the start's" in observed
    assert f"e^(−{-np.log(ratio) / 20:.2g}·t)" in observed
    assert sweep_note({"epsilon_sweep": evidence}).endswith("(one start and a finite horizon: not a "
                                                             "counterexample)")
