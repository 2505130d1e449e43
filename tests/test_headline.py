"""A certificate that is not verified is headed by its first failing hypothesis, not by the statement it
would have made (issue 18.6): at a point that is not an equilibrium, the headline says so first."""

from __future__ import annotations

from pathlib import Path

import certify

OFF = """system off
state x, v
input u
der x = v
der v = u
equilibrium off: x = 0, v = 1, u = 0
certificate kalman at off
"""


def test_the_first_failing_hypothesis_heads_a_certificate(tmp_path: Path) -> None:
    path = tmp_path / "off.sys"
    path.write_text(OFF)
    result = certify.check(certify.load(str(path)), samples=0)
    (cert,) = result.certificates
    # by hand: f_x = v = 1 at (x, v) = (0, 1), so the point is not an equilibrium; the pair (A, B) would be
    # controllable (rank 2), which the old headline led with
    assert cert.verdict == "rejected"
    assert cert.headline.startswith("not proved (rejected): equilibrium: f_x = 1 ≠ 0"), cert.headline
    assert "controllable" not in cert.headline
