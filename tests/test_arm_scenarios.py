"""The two-link arm as a plant: joint limits (``limit`` lines), the work cell shared through a plant file, a
scenario's parameter values (PD + gravity's set points), and the computed-torque arm following a sweep
(``systems/arm_sweep.sys``) with its clearance, against a bad reference past the elbow's limit.

The facts are computed by hand: x = t crosses 1 at t = 1, x = sin t crosses 1/2 at t = π/6, and ẋ = −k(x − r)
from 0 ends at r(1 − e^(−kT)); the elbow reference 1/2 + cos(t/2) reaches −1/4 at t = 2·acos(−3/4); the
clearance of the arm's capsules (radius 1/20) to the wall's face x = 2 and the table's top y = −1.6 follows
from the forward kinematics of the reference (both links 1 m long).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import PLANAR_CHAINS, ROOT, run_here

from certify.dsl import load, parse
from certify.errors import InputError
from certify.generators import GENERATORS
from certify.pipeline import check
from certify.results import OUT_OF_LIMITS, VERIFIED
from certify.simulate import scenario_plots, tracks

SYSTEMS = ROOT / "systems"
RAMP = """system ramp
state x
input u
der x = u
feedback u = 1
limit x in [-1, 1]
simulate short: from x = 0 for 1/2
"""
OSCILLATOR = """system oscillator
state x, v
input u
der x = v
der v = -x + u
equilibrium rest: x = 0, v = 0, u = 0
certificate kalman at rest
limit x in [-1, 1/2]
simulate swing: from x = 0, v = 1 for 3
"""


def _error(text: str) -> InputError:
    with pytest.raises(InputError) as caught:
        parse(text, "s.sys")
    return caught.value


def test_limits_are_parsed_and_are_not_in_the_canonical_system():
    system = parse(RAMP, "ramp.sys")
    assert {k: tuple(str(b) for b in v) for k, v in system.limits.items()} == {"x": ("-1", "1")}
    assert "limit" not in json.dumps(system.canonical())


@pytest.mark.parametrize(("line", "message", "column"), [
    ("limit y in [0, 1]", "unknown state 'y'", 7),
    ("limit u in [0, 1]", "'u' is an input, not a state", 7),
    ("limit x in [1, 1]", "empty limits for 'x'", 13),
    ("limit x in [0, 1], x in [0, 2]", "'x' is limited twice", 20),
])
def test_bad_limits_name_the_place(line, message, column):
    exc = _error(RAMP.replace("limit x in [-1, 1]", line))
    assert message in exc.message and (exc.line, exc.column) == (6, column), (exc.message, exc.column)


def test_a_run_inside_the_limits_passes():
    (plot,) = scenario_plots(parse(RAMP, "ramp.sys"))
    limits = plot["evidence"]["limits"]
    assert limits["verdict"] == "within" and limits["limits"] == {"x": [-1.0, 1.0]}


def test_a_ramp_crossing_its_limit_is_caught_at_t_1():
    (plot,) = scenario_plots(parse(RAMP.replace("for 1/2", "for 2"), "ramp.sys"))
    limits = plot["evidence"]["limits"]
    assert (limits["verdict"], limits["state"], limits["side"]) == ("violated", "x", "upper")
    assert limits["limit"] == 1.0
    assert limits["time"] == pytest.approx(1.0, abs=1e-6)  # x = t
    assert limits["extreme"] == pytest.approx(2.0, abs=1e-6)


def test_a_sine_crossing_its_limit_is_caught_at_pi_over_6_and_fails_the_check():
    system = parse(OSCILLATOR, "oscillator.sys")
    result = check(system, samples=8)
    limits = result.report["scenarios"][0]["evidence"]["limits"]
    assert limits["time"] == pytest.approx(math.pi / 6, abs=1e-5)  # x = sin t = 1/2
    assert limits["extreme"] == pytest.approx(1.0, abs=1e-5)
    assert result.verdict == OUT_OF_LIMITS and result.collisions == []
    assert result.out_of_limits == [limits["summary"]] and "limit violated at t = 0.523599" in result.headline


def test_a_discrete_run_is_caught_at_the_first_iterate_outside():
    # x⁺ = 2x from 1: 1, 2, 4, 8, 16, 32; 16 is the first above 10, at step 4
    text = "system doubling\nstate x\nnext x = 2*x\nlimit x in [-10, 10]\nsimulate grow: from x = 1 for 5\n"
    (plot,) = scenario_plots(parse(text, "doubling.sys"))
    limits = plot["evidence"]["limits"]
    assert (limits["time"], limits["extreme"]) == (4.0, 32.0) and "at step 4" in limits["summary"]


def test_cli_exits_1_on_a_limit_violation_and_says_so_in_json(tmp_path: Path, capfd):
    (tmp_path / "oscillator.sys").write_text(OSCILLATOR)
    proc = run_here(capfd, "check", "oscillator.sys", "--no-reports", "--json", "--samples", "8",
                    cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    (summary,) = json.loads(proc.stdout)["systems"]
    assert summary["verdict"] == "out_of_limits" and "x crosses its upper limit 0.5" in summary["headline"]
    (tmp_path / "oscillator.sys").write_text(OSCILLATOR.replace("for 3", "for 1/2"))
    assert run_here(capfd, "check", "oscillator.sys", "--no-reports", "--samples", "8",
                    cwd=tmp_path).returncode == 0


def test_a_scenario_gives_a_parameter_its_value_for_that_run():
    text = ("system lag\nparameter k = 1/2\nparameter r = 0\nstate x\nder x = -k*(x - r)\n"
            "simulate to_one: from x = 0 for 4 with r = 1\nsimulate to_zero: from x = 1 for 4\n")
    to_one, to_zero = scenario_plots(parse(text, "lag.sys"))
    assert to_one["evidence"]["final_state"]["x"] == pytest.approx(1 - math.exp(-2), rel=1e-5)
    assert to_zero["evidence"]["final_state"]["x"] == pytest.approx(math.exp(-2), rel=1e-5)
    assert to_one["title"].endswith("with r = 1")


PLANAR = PLANAR_CHAINS + """body tip: sphere at [q1, q2, 0] radius 1/10
obstacle post: sphere at [0, 3, 0] radius 1/2
reference circle: y = [2*cos(t/4), 2*sin(t/4)]
track round: follow circle from q1 = 1, v1 = 0, q2 = -1, v2 = 0 for 12 avoiding post
"""


def test_a_track_avoiding_an_obstacle_reports_its_clearance():
    # the tip follows the circle of radius 2 about the origin; the post's centre is 3 from it: clearance
    # 3 - 2 - 1/2 - 1/10 = 0.4 once on the circle (at t = 2*pi, where the circle passes under the post)
    system = parse(PLANAR, "planar.sys")
    assert system.tracks[0].avoiding == ("post",)
    claim = GENERATORS["model_following"](system, system.certificates[0]).tracking
    found = tracks.track_check(system, claim, system.tracks[0])
    high_gain = next(r for r in found["rows"] if r["controller"] == "high gain")["limits; clearance"]
    assert high_gain.startswith("clearance 0.4 at t = 6.28") and high_gain.endswith("(tip, post)")
    assert found["collisions"] == []
    # without 'avoiding', every obstacle is cleared: the same row
    every = parse(PLANAR.replace(" avoiding post", ""), "planar.sys")
    found = tracks.track_check(every, claim, every.tracks[0])
    assert next(r for r in found["rows"] if r["controller"] == "high gain")["limits; clearance"] == high_gain
    # a block on the circle (at angle 3/2, reached at t = 6): hit unless the track names only the post
    block = "obstacle block: sphere at [2*cos(3/2), 2*sin(3/2), 0] radius 1/10\n"
    for text, hit in ((PLANAR.replace(" avoiding post", ""), True), (PLANAR, False)):
        system = parse(text.replace("reference circle", block + "reference circle"), "planar.sys")
        found = tracks.track_check(system, claim, system.tracks[0])
        assert bool(found["collisions"]) == hit, found["collisions"]


@pytest.mark.parametrize(("old", "new", "message"), [
    ("avoiding post", "avoiding pots", "unknown obstacle 'pots'; did you mean 'post'?"),
    ("avoiding post", "avoiding tip", "unknown obstacle 'tip'"),
    ("avoiding post", "avoiding post avoiding post", "'avoiding' is given twice"),
    ("body tip: sphere at [q1, q2, 0] radius 1/10\n", "", "needs a 'body' line above it"),
])
def test_bad_avoiding_names_the_place(old, new, message):
    exc = _error(PLANAR.replace(old, new))
    assert message in exc.message, exc.message


def test_the_arm_systems_share_the_work_cell():
    cell = [load(SYSTEMS / f"{name}.sys") for name in ("arm_computed_torque", "arm_pd_gravity", "arm_sweep")]
    for system in cell:
        assert [Path(p).name for p, _ in system.plants] == ["two_link_arm_cell.plant", "two_link_arm.plant"]
        assert [s.name for s in system.bodies] == ["link1", "link2"]
        assert [s.name for s in system.obstacles] == ["wall", "table"]
        assert set(system.limits) == {"theta1", "theta3"}
    assert len({json.dumps(s.canonical()["geometry"], sort_keys=True) for s in cell}) == 1
    assert all("body " not in (SYSTEMS / f"{s.name}.sys").read_text() for s in cell)  # declared once


def test_pd_gravity_set_points_are_reached_within_the_limits():
    system = load(SYSTEMS / "arm_pd_gravity.sys")
    states = {p["title"].split(":")[0]: p["evidence"] for p in scenario_plots(system) if "final_state" in
              p.get("evidence", {})}
    set_points = {"to_high": (1.5, 1.0), "to_low": (-0.5, 2.0), "back_home": (0.5, math.pi / 2)}
    for name, (r1, r3) in set_points.items():
        evidence = states[f"scenario {name}"]
        end = evidence["final_state"]
        # the PD + gravity equilibrium at (r1, r3) is asymptotically stable (seed 000, Theorem 4.5)
        assert (end["theta1"], end["theta3"]) == pytest.approx((r1, r3), abs=2e-2)
        assert evidence["limits"]["verdict"] == "within"


def _clearance_by_hand(theta1: np.ndarray, theta3: np.ndarray) -> float:
    """The least clearance of the two capsules (radius 1/20) to the wall's face x = 2 and the table's top
    y = -1.6 (both wider than the arm's reach), over the joint angles given."""
    elbow = np.array([np.cos(theta1), np.sin(theta1)])
    tip = elbow + np.array([np.cos(theta1 + theta3), np.sin(theta1 + theta3)])
    points = np.stack([np.zeros_like(elbow), elbow, tip])  # each capsule's ends; x and y are linear along it
    return float(min(np.min(2 - points[:, 0]), np.min(points[:, 1] + 1.6))) - 1 / 20


@pytest.fixture(scope="module")
def sweep():
    system = load(SYSTEMS / "arm_sweep.sys")
    request = next(r for r in system.certificates if r.kind == "model_following")
    claim = GENERATORS["model_following"](system, request).tracking
    return system, tracks.track_check(system, claim, system.tracks[0])


def test_the_sweep_is_clear_within_its_limits_and_high_gain_peaks(sweep):
    system, found = sweep
    assert found["collisions"] == [] and found["out_of_limits"] == [] and found["counterexamples"] == []
    rows = {row["controller"]: row for row in found["rows"]}
    t = np.linspace(0, 4 * math.pi, 20001)
    by_hand = _clearance_by_hand(1 / 2 + 3 / 2 * np.sin(t / 2), 13 / 10 + 1 / 2 * np.cos(t / 2))
    assert by_hand == pytest.approx(0.1511, abs=1e-3)
    for label in ("MFC, model on reference", "high gain"):  # on the reference once the error has decayed
        within, clearance = rows[label]["limits; clearance"].split("; ")
        assert within == "within the limits" and clearance.endswith("(link2, wall)")
        assert float(clearance.split()[1]) == pytest.approx(by_hand, abs=2e-3)
    peak = {k: max(v["max |u_j|"]) for k, v in rows.items()}
    assert peak["high gain"] > 2 * peak["MFC, model at plant"]  # peaking: model following avoids it
    svg = found["plot"]["svg"]
    assert "end effector in the plane" in svg and "clearance of the bodies" in svg
    assert len(found["plots"]) == 2 and "the bodies at 8 times" in found["plots"][1]["title"]


def test_the_reference_past_the_elbow_limit_is_out_of_limits():
    system = load(SYSTEMS / "expected_failures" / "arm_sweep_past_limit.sys")
    result = check(system, samples=4)
    assert result.verdict == OUT_OF_LIMITS and result.collisions == []
    assert all(c.verdict == VERIFIED for c in result.certificates)
    crossing = 2 * math.acos(-3 / 4)  # 1/2 + cos(t/2) = -1/4
    times = {line.split(":")[0]: float(line.split("at t = ")[1].split(":")[0])
             for line in result.out_of_limits}
    assert set(times) == {f"track past_limit, {label}" for label in tracks.CONTROLLERS.values()}
    for label in ("MFC, model on reference", "high gain"):
        assert times[f"track past_limit, {label}"] == pytest.approx(crossing, abs=1e-3)
    assert all("theta3 crosses its lower limit -0.25" in line for line in result.out_of_limits)
