"""The certified clearance tube from the DSL to the CLI: the computed-torque arm's tube verifies, with d just
below the least clearance sampled by hand (the error dynamics' closed form, not the generator's expm or
fcl); a bad reference into the table is not verified and its scenario collides; fixed bodies give the hand
distance; bad options are one error line."""

from __future__ import annotations

import itertools
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, SYSTEMS, document, run_here

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import GENERATORS, validate
from certify.kernel.verify import verify_document

ARM = SYSTEMS / "arm_computed_torque.sys"
BAD = SYSTEMS / "expected_failures" / "arm_reference_in_table.sys"


def _tube(path: Path) -> dict:
    doc = json.loads(path.read_text(encoding="utf-8"))
    return next(c for c in doc["certificates"] if c["kind"] == "clearance_tube")


def _arm_clearance(starts: list[np.ndarray]) -> float:
    """The least clearance of the arm's links (capsules of radius 1/20, unit links) from the wall
    [2, 2.2] × [−2, 2] and the table [−2, 2] × [−1.8, −1.6], sampled: each joint's error obeys
    e'' + 2e' + e = 0, so e(t) = (e0 + (e0' + e0)·t)·e^(−t), toward (1/2, π/2)."""
    t, s = np.linspace(0, 10, 20001), np.linspace(0, 1, 401)
    least = np.inf
    for x0 in starts:
        th = []
        for angle, rate, target in ((x0[0], x0[1], 0.5), (x0[2], x0[3], np.pi / 2)):
            e0 = angle - target
            th.append(target + (e0 + (rate + e0) * t) * np.exp(-t))
        elbow = np.stack([np.cos(th[0]), np.sin(th[0])], -1)
        tip = elbow + np.stack([np.cos(th[0] + th[1]), np.sin(th[0] + th[1])], -1)
        for a, b in ((0 * elbow, elbow), (elbow, tip)):
            p = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
            for lo, hi in (((2.0, -2.0), (2.2, 2.0)), ((-2.0, -1.8), (2.0, -1.6))):
                gap = np.maximum(0, np.maximum(np.array(lo) - p, p - np.array(hi)))
                least = min(least, float(np.sqrt((gap**2).sum(-1)).min()) - 0.05)
    return least


def test_the_arms_committed_tube_is_just_below_the_sampled_clearance() -> None:
    c = _tube(ROOT / "proofs" / "arm_computed_torque.cert.json")
    d = float(Fraction(c["claims"]["clearance"]))
    box = [(float(Fraction(lo)), float(Fraction(hi))) for lo, hi in c["instantiation"]["start"].values()]
    assert box == [(-1.02, -0.98), (-0.02, 0.02), (0.48, 0.52), (-0.02, 0.02)]
    vertices = [np.array(v) for v in itertools.product(*box)]
    sampled = _arm_clearance(vertices)
    nominal = _arm_clearance([np.array([-1.0, 0.0, 0.5, 0.0])])
    assert 0.13 < nominal < 0.135  # the scenario's clearance of the wall, as the system file says
    assert d <= sampled < d + 0.002, (d, sampled)


def test_check_verifies_the_arms_tube(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    out = run_here(capfd, "check", str(ARM), "--proofs", str(tmp_path), "--no-reports", "--samples", "0",
                   "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    verdict = verify_document(json.loads((tmp_path / "arm_computed_torque.cert.json").read_text()))
    (tube,) = [c for c in verdict.certificates if c.kind == "clearance_tube"]
    assert tube.verdict == "verified" and [o.name for o in tube.obligations] == [
        "equilibrium", "closed_loop", "lyapunov", "cover", "tail", "claims"]
    assert "from every start in X0" in tube.conclusion


def test_a_reference_in_the_table_is_not_verified_and_collides(tmp_path: Path,
                                                               capfd: pytest.CaptureFixture[str]) -> None:
    out = run_here(capfd, "check", "--expect-failure", str(BAD), "--proofs", str(tmp_path), "--no-reports",
                   cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr  # not verified, as expected
    assert "not verified (as expected)" in out.stdout
    assert "collision" in out.stdout and "'link2' touches obstacle 'table'" in out.stdout
    assert "clearance_tube@target: not proved (inconclusive)" in out.stdout
    assert "fcl finds a contact" in out.stdout


FIXED = """system fixed
state x
der x = -x
simulate s: from x = 1 for 5
body ball: sphere at [1, 0, 0] radius 1/10
obstacle block: box at [3, 0, 0] size [2, 2, 2]
certificate clearance_tube with {options}
"""


def test_fixed_bodies_give_the_hand_distance() -> None:
    # the sphere at (1, 0, 0) of radius 1/10 and the box [2, 4] × [−1, 1]²: 2 − 1 − 1/10 = 9/10 always
    system = parse(FIXED.format(options='start = "s", width = [1/10]'), "fixed.sys")
    validate(system)
    cert = GENERATORS["clearance_tube"](system, system.certificates[0]).certificate
    (c,) = verify_document(document(system, cert)).certificates
    assert c.verdict == "verified"
    d = Fraction(cert["claims"]["clearance"])
    assert Fraction(9, 10) - Fraction(1, 1000) <= d < Fraction(9, 10)


@pytest.mark.parametrize(("options", "message"), [
    ('start = "t", width = [1/10]', 'start = "t" names no \'simulate\' line (the scenarios: \'s\')'),
    ('start = "s", width = [1/10, 1/10]', "width has 2 half-widths: it needs one, or one per state (1)"),
])
def test_bad_options_are_one_error_line(options: str, message: str) -> None:
    system = parse(FIXED.format(options=options), "fixed.sys")
    with pytest.raises(InputError) as e:
        validate(system)
    assert message in str(e.value) and e.value.line == 7


def test_the_cranes_load_tube_is_just_below_the_sampled_clearance() -> None:
    # each coordinate's chain y'''' = −K(y − y_ref) integrated by scipy from the 8 vertices of the start box
    # (the derivatives start at 0); the load (radius 1/4) is nearest the wall's face x = 3 or the floor's
    # top z = −6, whose boxes span its other coordinates
    from scipy.integrate import solve_ivp

    c = _tube(ROOT / "proofs" / "crane_tube.cert.json")
    d = float(Fraction(c["claims"]["clearance"]))
    k = [0.1, 0.793301, 33083 / 12500, 3.91067]

    def chain(_t: float, e: np.ndarray) -> np.ndarray:
        return np.array([e[1], e[2], e[3], -float(np.dot(k, e))])

    least = np.inf
    for x0, z0 in itertools.product((-0.1, 0.1), (-5.1, -4.9)):
        t = np.linspace(0, 40, 8001)
        ex = solve_ivp(chain, (0, 40), [x0 - 2.5, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-12).y[0]
        ez = solve_ivp(chain, (0, 40), [z0 + 5, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-12).y[0]
        least = min(least, float(np.min(np.minimum(3 - (2.5 + ex), (-5 + ez) + 6))) - 0.25)
    assert 0.21 < least < 0.215  # 3 − 2.5 − 1/4 less the overshoot, 0.035 m at t = 20 from x0 = 0
    assert d <= least < d + 0.002, (d, least)
