"""Scenario evidence for ``newton`` lines: which root of the residual an estimate ended at.

The system is small enough to solve by hand: x' = 1 − x, so x(T) = 1 − (1 − x0)e^(−T), and the fast state
z follows the Newton flow of h = z² − x², whose roots are z = ±x. The flow ε ż = −(z² − x²)/(2z) never
crosses z = 0 (near it ż has the sign of x²/z, away from 0), so a start z0 < 0 ends at the wrong root
−x(T) and z0 > 0 at the true one, x(T). h(x, z = x) ≡ 0, so z estimates x one-to-one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from certify.dsl import parse
from certify.report.simulation import newton_note
from certify.simulate import scenario_plots
from certify.simulate.newton import continued_root

WRONG_ROOT = """system wrong_root
perturbation eps
state x
fast z
der x = 1 - x
newton z: z^2 - x^2
equilibrium one: x = 1, z = 1
simulate right: from x = 1/2, z = 1/4 for 20 with eps = 1/100
simulate wrong: from x = 1/2, z = -1/4 for 20 with eps = 1/100
"""
X_T = 1 - 0.5 * math.exp(-20)  # x(20) from x(0) = 1/2


@pytest.fixture(scope="module")
def evidence() -> dict[str, dict]:
    plots = scenario_plots(parse(WRONG_ROOT, "wrong_root.sys"))
    return {name: plot["evidence"] for name, plot in zip(("right", "wrong"), plots, strict=True)}


def test_z_is_found_to_estimate_x():
    (block,) = parse(WRONG_ROOT, "wrong_root.sys").newton
    assert [s.name for s in block.estimates] == ["x"]


def test_a_start_below_zero_ends_at_the_wrong_root(evidence):
    (report,) = evidence["wrong"]["newton"]
    assert report["outcome"] == "another root"
    assert report["residual"] < 1e-6
    assert report["root"] == pytest.approx([-X_T], abs=1e-6)
    assert report["root_error"] == pytest.approx(2 * X_T, abs=1e-6)  # |−x − x|
    assert report["estimate_error"] == pytest.approx(2 * X_T, abs=1e-6)
    assert "another root of h" in report["note"] and "wrong solution" in report["note"]
    assert newton_note(evidence["wrong"]) == report["note"]


def test_a_start_above_zero_ends_at_the_plants_state(evidence):
    (report,) = evidence["right"]["newton"]
    assert report["outcome"] == "true root"
    assert report["root"] == pytest.approx([X_T], abs=1e-6)
    assert report["estimate_error"] < 1e-6
    assert "converging to the plant's state" in report["note"]


def test_the_continued_flow_keeps_the_branch_it_starts_on():
    # h(z) = z^2 - 4: from z0 = -0.3 the path h(z(s)) = (1 - s)h(z0) stays negative and ends at -2.
    def h(z: np.ndarray) -> np.ndarray:
        return z**2 - 4

    def jac(z: np.ndarray) -> np.ndarray:
        return np.array([[2 * z[0]]])

    assert continued_root(h, jac, np.array([-0.3])) == pytest.approx([-2.0], abs=1e-12)
    assert continued_root(h, jac, np.array([0.3])) == pytest.approx([2.0], abs=1e-12)
    # z^2 + 1 has no real root: the flow runs into the singular point z = 0 or misses, never a root.
    assert continued_root(lambda z: z**2 + 1, jac, np.array([0.5])) is None


def test_a_system_without_newton_lines_has_no_such_evidence():
    text = WRONG_ROOT.replace("newton z: z^2 - x^2", "der z = -z")
    assert all("newton" not in plot["evidence"] for plot in scenario_plots(parse(text, "s.sys")))
