"""The crane's clearance (issue 20, must-show 2): the load swinging into a wall is found with its time,
bodies and place; a clear scenario reports its minimum clearance.

Every expected number is computed here by another route: the resting load's distance to the floor by
hand (6 - 5 - 1/4), and the swing's contact time from the crane's equations of motion integrated here
with scipy (DOP853, written out below from seed 002's MATLAB `dyn`, not from the system file), the load
touching the wall's face x = 2 when its centre reaches x = 2 - 1/4. Never the sweep's own output.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT, run_here
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from certify.dsl import load
from certify.simulate.scenarios import scenario_plots

#: fcl's GJK stops at a tolerance: how far its distance may be above the true one (tests/test_geometry.py).
GJK = 2e-3
CRANE = ROOT / "systems" / "crane.sys"
SWING = ROOT / "systems" / "expected_failures" / "crane_swing_hits_wall.sys"
G0 = 9.813
ROPE = 5.0          # the hanging state's rope length: the load at (0, 0, -5)
RADIUS = 0.25       # the load's sphere
WALL_FACE = 2.0     # the wall of the expected failure: x in [2, 2.2], z in [-6, -4.6]


def evidence(path) -> dict[str, dict]:
    """The clearance evidence of every scenario of the system file ``path``, by scenario name."""
    plots = scenario_plots(load(str(path)))
    return {p["evidence"]["clearance"]["summary"].split(":")[0].removeprefix("scenario "):
            p["evidence"]["clearance"] for p in plots if "clearance" in p.get("evidence", {})}


def swing(u1: float, t_end: float):
    """The crane from the hanging state under a constant trolley acceleration u1 (u2 = u3 = 0): the dense
    solution of (a, da, beta, dbeta); with alpha = 0 and l = 5 constant, the MATLAB `dyn` reduces to
    beta'' = (-sin(beta) g0 - cos(beta) u1) / l."""
    def f(_t, z):
        _a, da, beta, dbeta = z
        return [da, u1, dbeta, (-np.sin(beta) * G0 - np.cos(beta) * u1) / ROPE]
    return solve_ivp(f, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12,
                     dense_output=True).sol


def test_the_resting_load_clears_the_floor_by_the_hand_computed_margin() -> None:
    ev = evidence(CRANE)["resting"]
    # the floor's top face at z = -6, the load's centre at z = -5, its radius 1/4
    exact = 6 - 5 - 1 / 4
    assert ev["verdict"] == "clear" and ev["contact"] is None
    assert (ev["body"], ev["obstacle"]) == ("load", "floor")
    assert exact - 1e-9 <= ev["clearance"] <= exact + GJK
    assert ev["lower_bound"] <= exact + 1e-9
    np.testing.assert_allclose(ev["place"], [0.0, 0.0, -(5 + 6 + 1 / 4) / 2], atol=1e-6)
    assert "clear: clearance 0.75" in ev["summary"]


def test_the_gentle_move_clears_the_floor_by_the_same_margin_at_the_start() -> None:
    # a swing only lifts the load (its height -l cos(beta) cos(alpha) >= -l), and it is nearest the floor
    # at rest; the wall (face x = 3) stays far: the trolley travels 0.45 m, the load less
    ev = evidence(CRANE)["gentle_move"]
    sol = swing(0.1, 3.0)
    a, _, beta, _ = sol(np.linspace(0, 3, 3001))
    assert float(np.max(a + ROPE * np.sin(beta))) < 0.5   # hand: 3 - 0.5 - 1/4 >> 0.75 to the wall
    assert ev["verdict"] == "clear" and ev["contact"] is None
    assert (ev["body"], ev["obstacle"]) == ("load", "floor")
    assert 0.75 - 1e-9 <= ev["clearance"] <= 0.75 + GJK
    assert ev["time"] == pytest.approx(0.0, abs=1e-6)


def test_the_swinging_load_hits_the_wall_at_the_independently_integrated_time() -> None:
    (ev,) = evidence(SWING).values()
    sol = swing(1.0, 3.0)

    def load_x(t: float) -> float:
        a, _, beta, _ = sol(t)
        return float(a + ROPE * np.sin(beta))

    t = brentq(lambda s: load_x(s) - (WALL_FACE - RADIUS), 1.0, 3.0, xtol=1e-12)
    a, _, beta, _ = sol(t)
    assert 2.3 < t < 2.4 and a > WALL_FACE + 0.5 and -0.25 < beta < -0.15   # the load lags, swung back
    contact = ev["contact"]
    assert ev["verdict"] == "collision" and contact is not None
    assert contact["time"] == pytest.approx(t, abs=1e-5)
    assert (contact["body"], contact["obstacle"]) == ("load", "wall")
    np.testing.assert_allclose(contact["place"], [WALL_FACE, 0.0, -ROPE * np.cos(beta)], atol=1e-3)
    # the rope reaches the wall only later: its point at the wall's top z = -4.6 lies a + 4.6 tan(beta)
    rope_at_top = brentq(lambda s: sol(s)[0] + 4.6 * np.tan(sol(s)[2]) - (WALL_FACE - 1 / 50), 1.0, 3.0)
    assert rope_at_top > t + 0.05


def test_certify_check_reports_the_collision_and_exits_1(tmp_path, capfd) -> None:
    proc = run_here(capfd, "check", str(SWING), "--proofs", str(tmp_path), "--no-reports", cwd=ROOT)
    assert proc.returncode == 1, proc.stderr
    assert ("scenario accelerate: collision at t = 2.3464" in proc.stdout
            and "body 'load' touches obstacle 'wall' at (2, 0, -4.898)" in proc.stdout)
    assert "1 system: 1 collision" in proc.stdout
    expected = run_here(capfd, "check", "--expect-failure", str(SWING), "--proofs", str(tmp_path),
                        "--no-reports", cwd=ROOT)
    assert expected.returncode == 0, expected.stderr
    assert "not verified, as expected" in expected.stdout
