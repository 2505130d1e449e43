"""The clearance of ``simulate`` scenarios (issue 20): ``body`` and ``obstacle`` lines, the sweep along the
trajectory, and the verdict it makes.

Every expected number is computed here by another route: a clamp into a box by hand, the closed-form
motion of a constant velocity, and the computed-torque arm's exact error dynamics e'' + 2e' + e = 0
(e(t) = e(0)(1 + t)e^(-t) in each joint, from rest), never the sweep's own output.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT, run_here
from scipy.optimize import brentq

from certify.cli import main
from certify.dsl import load, parse
from certify.errors import InputError
from certify.simulate import clearance
from certify.simulate.scenarios import scenario_plots

#: fcl's GJK stops at a tolerance: how far its distance may be above the true one (tests/test_geometry.py).
GJK = 2e-3
ARM = ROOT / "systems" / "arm_computed_torque.sys"
HITS = ROOT / "systems" / "expected_failures" / "arm_hits_wall.sys"


def evidence(system) -> list[dict]:
    """The clearance evidence of every scenario of ``system``."""
    plots = scenario_plots(system)
    return [p["evidence"]["clearance"] for p in plots if "clearance" in p.get("evidence", {})]


def arm_tip(t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """The second link's tip along the arm's scenario, in closed form: θ1 from -1 to 1/2 and θ3 from 1/2
    to π/2, each error decaying as (1 + t)e^(-t), links of length 1."""
    decay = (1 + np.asarray(t)) * np.exp(-np.asarray(t))
    theta1, theta3 = 0.5 - 1.5 * decay, np.pi / 2 - (np.pi / 2 - 0.5) * decay
    return np.cos(theta1) + np.cos(theta1 + theta3), np.sin(theta1) + np.sin(theta1 + theta3)


# --- one pose and one straight line, by hand -----------------------------------------------------------

STILL = """system still
state x
der x = 0
body ball: sphere at [x, 0, 0] radius 1/4
obstacle crate: box at [3, 1, 0] size [1, 1, 1]
simulate rest: from x = 1 for 1
"""


def test_a_resting_sphere_is_the_box_distance_minus_its_radius() -> None:
    (ev,) = evidence(parse(STILL, "still.sys"))
    # the crate is [2.5, 3.5] x [0.5, 1.5] x [-0.5, 0.5]: the centre (1, 0, 0) clamps to (2.5, 0.5, 0)
    exact = float(np.hypot(2.5 - 1, 0.5 - 0)) - 0.25
    assert ev["verdict"] == "clear" and ev["contact"] is None
    assert exact - 1e-9 <= ev["clearance"] <= exact + GJK
    assert ev["lower_bound"] <= exact + 1e-9
    assert (ev["body"], ev["obstacle"]) == ("ball", "crate")
    assert ev["v_max"] == 0.0   # nothing moves


FAST = """system fast
state x
der x = 10
body ball: sphere at [x, 0, 0] radius 1/100
obstacle foil: box at [103/20, 0, 0] size [1/1000, 2, 2]
simulate shot: from x = 0 for 1
"""


def test_a_thin_wall_passed_between_two_samples_is_still_caught() -> None:
    # the foil is [5.1495, 5.1505]; the ball (radius 0.01) moves 10/32 between the sweep's first samples
    # and 10/240 between the plot's, both more than its diameter and the foil's thickness (0.001): no sample
    # of either grid is in contact
    for points in (clearance.GRID, clearance.PLOT_POINTS):
        x = 10 * np.linspace(0, 1, points)
        assert np.all(np.maximum(np.abs(x - 5.15) - 0.0005, 0) > 0.01), points
    (ev,) = evidence(parse(FAST, "fast.sys"))
    contact = ev["contact"]
    assert ev["verdict"] == "collision" and contact is not None
    assert contact["time"] == pytest.approx((5.1495 - 0.01) / 10, abs=1e-6)
    assert (contact["body"], contact["obstacle"]) == ("ball", "foil")
    np.testing.assert_allclose(contact["place"], [5.1495, 0, 0], atol=1e-5)
    assert "ball" in ev["summary"] and "foil" in ev["summary"] and ev["summary"].startswith("scenario shot:")


ROPE = """system rope
state l
der l = 1
body rope: capsule from [0, 0, 0] to [0, -l, 0] radius 1/20
obstacle floor: box at [0, -7/2, 0] size [4, 1, 4]
simulate lower: from l = 1 for 1
"""


def test_a_capsule_whose_length_follows_the_state_is_rebuilt() -> None:
    (ev,) = evidence(parse(ROPE, "rope.sys"))
    # the rope's end goes down to y = -2 at t = 1; the floor's top is at y = -3
    assert ev["verdict"] == "clear" and ev["rebuilt"] > 0
    assert 1 - 0.05 - 1e-9 <= ev["clearance"] <= 1 - 0.05 + GJK
    assert ev["time"] == pytest.approx(1.0, abs=1e-6)


# --- the arm examples -----------------------------------------------------------------------------------

def test_the_arm_clears_its_wall_by_the_closed_form_margin() -> None:
    (ev,) = evidence(load(str(ARM)))
    ts = np.linspace(0, 10, 200_001)
    x, _ = arm_tip(ts)
    k = int(np.argmax(x))
    exact = 2.0 - float(x[k]) - 1 / 20   # the wall's face at x = 2, link 2 of radius 1/20
    assert ev["verdict"] == "clear" and ev["contact"] is None
    assert (ev["body"], ev["obstacle"]) == ("link2", "wall")
    assert ev["clearance"] == pytest.approx(exact, abs=1e-3)
    assert ev["lower_bound"] <= exact + 1e-6
    assert ev["time"] == pytest.approx(float(ts[k]), abs=1e-2)
    assert "v_max" in ev["speed_rule"] and ev["v_max"] > 0


def test_the_expected_failure_arm_collides_at_the_closed_form_time() -> None:
    (ev,) = evidence(load(str(HITS)))
    # the tip (plus the radius 1/20) first reaches the wall's face x = 1.7
    t = brentq(lambda s: arm_tip(s)[0] - 1.65, 0.0, 1.1)
    contact = ev["contact"]
    assert ev["verdict"] == "collision" and contact is not None
    assert contact["time"] == pytest.approx(t, abs=1e-5)
    assert (contact["body"], contact["obstacle"]) == ("link2", "wall")
    np.testing.assert_allclose(contact["place"], [1.7, arm_tip(t)[1], 0.0], atol=1e-3)


def test_certify_check_exits_1_on_a_collision(tmp_path, capfd) -> None:
    proc = run_here(capfd, "check", str(HITS), "--proofs", str(tmp_path), "--no-reports", cwd=ROOT)
    assert proc.returncode == 1, proc.stderr
    assert "collision at t = 0.5677" in proc.stdout and "1 system: 1 collision" in proc.stdout
    expected = run_here(capfd, "check", "--expect-failure", str(HITS), "--proofs", str(tmp_path),
                        "--no-reports", cwd=ROOT)
    assert expected.returncode == 0, expected.stderr
    assert "not verified, as expected" in expected.stdout


def test_a_clearance_that_cannot_be_checked_is_not_clear(monkeypatch) -> None:
    def refuse(*args, **kwargs):
        raise ValueError("v_max = 1 is not a speed bound of the motion")
    monkeypatch.setattr(clearance, "_sweep", refuse)
    (ev,) = evidence(parse(FAST, "fast.sys"))
    assert ev["verdict"] == "unresolved" and "not a speed bound" in ev["summary"]


def test_geometry_is_in_the_canonical_system_only_when_declared() -> None:
    # without body and obstacle lines the canonical system is as before (no key: no other hash changes);
    # with them, "geometry" holds them, so a clearance certificate's hash covers the file's geometry
    text = ARM.read_text().replace("plants/two_link_arm_cell.plant", "plants/two_link_arm.plant")  # no cell
    kept = "\n".join(line for line in text.splitlines() if not line.startswith("certificate clearance_tube"))
    plain, with_geometry = parse(kept, str(ARM)), load(str(ARM))
    assert with_geometry.bodies and with_geometry.obstacles and not plain.bodies
    full = with_geometry.canonical()
    assert "geometry" not in plain.canonical() and {k: v for k, v in full.items() if k != "geometry"} == \
        plain.canonical()
    assert [b["name"] for b in full["geometry"]["bodies"]] == ["link1", "link2"]
    wall = {"name": "wall", "shape": "box", "points": [["21/10", "0", "0"]], "size": ["1/5", "4", "1"]}
    assert full["geometry"]["obstacles"][0] == wall


# --- errors -----------------------------------------------------------------------------------------------

H = "system s\nstate x, y\ninput u\nder x = y\nder y = -x + u\n"

MISTAKES = [
    ("body b: sphere at [q, 0, 0] radius 1\n", 6, 20, "unknown name 'q'"),
    ("body b: sphere at [x, u, 0] radius 1\n", 6, 23,
     "the centre of body 'b' may use only parameters and states; 'u' is an input"),
    ("body b: sphere at [x, 0, 0] radius 0\n", 6, 36, "the radius of body 'b' must be positive, not 0"),
    ("body b: capsule from [0, 0, 0] to [x, y, 0] radius -1/10\n", 6, 52,
     "the radius of body 'b' must be positive, not -1/10"),
    ("body b: sphere at [x, 0] radius 1\n", 6, 19,
     "the centre of body 'b' must be a vector [x, y, z] of 3 coordinates, not a vector of length 2"),
    ("body b: sphere at [x, 0, 0] radius 1\nobstacle b: sphere at [3, 0, 0] radius 1\n", 7, 10,
     "duplicate name 'b': already a body at line 6"),
    ("obstacle w: box at [x, 0, 0] size [1, 1, 1]\n", 6, 21,
     "the centre of obstacle 'w' may use only parameters; 'x' is a state"),
    ("obstacle w: box at [2, 0, 0] size [1, -1, 1]\n", 6, 35,
     "side y of the size of obstacle 'w' must be positive, not -1"),
    ("body b: sphere at [x, 0, 0] radius x\n", 6, 36, "the radius of body 'b' may use only parameters"),
    ("body b: cube at [x, 0, 0] size [1, 1, 1]\n", 6, 9,
     "unexpected 'cube'; expected one of: 'box', 'capsule', 'sphere'"),
    ("bdy b: sphere at [x, 0, 0] radius 1\n", 6, 1, "unknown statement 'bdy'; did you mean 'body'?"),
]


@pytest.mark.parametrize("tail, line, column, message", MISTAKES)
def test_geometry_mistakes_are_reported_at_their_place(tail, line, column, message) -> None:
    with pytest.raises(InputError) as caught:
        parse(H + tail, "s.sys")
    assert str(caught.value).startswith(f"s.sys:{line}:{column}: "), str(caught.value)
    assert message in str(caught.value)


def test_geometry_without_a_scenario_is_fine_and_a_bad_line_exits_2(tmp_path, capsys) -> None:
    system = parse(H + "body b: sphere at [x, y, 0] radius 1\nobstacle w: sphere at [3, 0, 0] radius 1\n",
                   "s.sys")
    assert [s.name for s in system.bodies] == ["b"] and not system.scenarios
    bad = tmp_path / "bad.sys"
    bad.write_text(H + "body b: sphere at [x, u, 0] radius 1\n")
    assert main(["check", str(bad), "--proofs", str(tmp_path / "proofs"), "--no-reports"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"{bad}:6:23: ")
    assert not (tmp_path / "proofs").exists()


def test_a_frame_strip_shows_the_bodies_up_to_the_contact():
    # the arm of systems/expected_failures/arm_hits_wall.sys moves in its plane z = 0: the strip is drawn
    # on (x, y), its 8 frames end at the contact the clearance check found
    system = load(ROOT / "systems" / "expected_failures" / "arm_hits_wall.sys")
    clearance, strip = scenario_plots(system)[1:3]
    contact = clearance["evidence"]["clearance"]["contact"]["time"]
    times = strip["evidence"]["frame_times"]
    assert "the bodies at 8 times" in strip["title"] and strip["svg"].startswith("<?xml")
    assert len(times) == 8 and times[0] == 0 and times[-1] == contact


def test_the_strip_is_drawn_on_the_plane_of_the_motion():
    from certify.simulate.plots import Drawn, plane

    swing = [[Drawn("sphere", [[np.sin(a), 0.0, -np.cos(a)]], [0.25])] for a in np.linspace(0, 1, 5)]
    assert plane(swing) == (0, 2)  # a pendulum in the x–z plane
    arm = [[Drawn("capsule", [[0, 0, 0], [np.cos(a), np.sin(a), 0]], [0.05])] for a in np.linspace(0, 2, 5)]
    assert plane(arm) == (0, 1)
