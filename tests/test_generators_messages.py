"""What a generator says when it cannot answer: the true reason, in the system file's words.

Each case is built so that the reason is known independently (a hand derivation in the comment), and
the test asserts that the message states it (issue 8.5) and that nothing unsound is verified.
"""

from __future__ import annotations

import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from helpers import SYSTEMS, only, reason

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import GENERATORS, validate


def test_kalman_without_inputs_is_bad_input_on_the_certificate_line(tmp_path: Path):
    text = "system s\nstate x\nder x = -x\ncertificate kalman\n"
    with pytest.raises(InputError) as error:
        validate(parse(text, "s.sys"))
    assert str(error.value).startswith("s.sys:4:") and "kalman needs at least one input" in str(error.value)
    (tmp_path / "s.sys").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "check", "s.sys", "--no-reports",
                           "--proofs", "p", "--samples", "0"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [str(error.value)]


def test_region_missing_a_state_points_at_the_region_line():
    text = ("system s\nstate x, y\nder x = -x\nder y = -y\nregion box: x in [-1, 1]\n"
            'certificate interval_lyapunov with region = "box"\n')
    with pytest.raises(InputError, match=r"^s\.sys:5:.*must bound every state.*missing: y"):
        validate(parse(text, "s.sys"))


def test_non_polynomial_right_hand_side_is_rejected_in_the_files_notation():
    # (a rational one is cleared by its denominator: tests/test_sos_degenerate.py)
    system = parse("system s\nstate x\nder x = -x^3*sin(x)\ncertificate sos_lyapunov\n", "s.sys")
    with pytest.raises(InputError) as error:
        GENERATORS["sos_lyapunov"](system, system.certificates[0])
    message = str(error.value)
    assert message.startswith("s.sys:4:") and "der x = -x^3*sin(x)" in message and "**" not in message


STIFF = """
system stiff
state x1, x2, x3, x4, x5, x6, x7, x8
let A = [[-1000, 1, 0, 0, 0, 0, 0, 0], [0, -100, 1, 0, 0, 0, 0, 0], [0, 0, -10, 1, 0, 0, 0, 0],
         [0, 0, 0, -1, 1, 0, 0, 0], [0, 0, 0, 0, -1/2, 1, 0, 0], [0, 0, 0, 0, 0, -1/10, 1, 0],
         [0, 0, 0, 0, 0, 0, -1/100, 1], [0, 0, 0, 0, 0, 0, 0, -1/1000]]
der [x1, x2, x3, x4, x5, x6, x7, x8] = A*[x1, x2, x3, x4, x5, x6, x7, x8]
certificate lyapunov_lmi
"""


def test_too_large_a_fixed_margin_is_named_as_such():
    # A is upper triangular with a negative diagonal, so it is Hurwitz: "not Hurwitz" would be false.
    text = (SYSTEMS / "linear8.sys").read_text()
    cert = only(text.replace("lyapunov_lmi", "lyapunov_lmi with delta = 1/1000"))
    assert cert.verdict == "inconclusive"
    assert "margin is too large" in reason(cert) and "not Hurwitz" not in reason(cert)


def test_stiffer_chain_falls_back_to_the_lyapunov_equation():
    # Eigenvalues −1000 … −1/1000 (the diagonal) with couplings of 1: no LMI margin down to 1/10⁷ is
    # feasible with trace(P) = 8, the solution of AᵀP + PA = −I still is an exact certificate.
    cert = only(STIFF, "stiff.sys")
    assert cert.verdict == "verified", reason(cert)
    assert cert.evidence["P_from"] == "Lyapunov equation AᵀP + PA = −I"
    assert cert.evidence["margins_tried"] == ["1/1000", "1/100000", "1/10000000"]
    # V = xᵀPx decays no faster than the slowest mode: 0 ≤ α ≤ 1/1000.
    assert 0 <= Fraction(cert.claims["decay_rate"]) <= Fraction(1, 1000)


def test_unstable_linearization_is_named_not_hurwitz():
    cert = only("system s\nstate x, y\nder x = x + y\nder y = -y\ncertificate lyapunov_lmi\n")
    # Triangular A: eigenvalues 1 and −1.
    assert cert.verdict == "inconclusive" and "not Hurwitz (eigenvalues −1, 1" in reason(cert)


QUINTIC = """
system quintic
state x1, x2
der x1 = -x1 + x1^5
der x2 = -x2
equilibrium origin: x1 = 0, x2 = 0
certificate region_of_attraction at origin with V = x1^2 + x2^2{extra}
"""


def test_region_of_attraction_raises_the_multiplier_degree_itself():
    # Hand derivation: V̇ = −2x1²(1 − x1⁴) − 2x2² < 0 on {V < 1} minus 0 and = 0 at (±1, 0), so the
    # supremum of certified levels is 1. Its degree-6 part 2x1⁶ needs σ·V of degree 6: σ of degree 4.
    cert = only(QUINTIC.format(extra=""))
    assert cert.verdict == "verified", reason(cert)
    assert Fraction(99, 100) <= Fraction(cert.claims["level"]) <= 1
    assert cert.evidence["multiplier_degree"] == 4
    assert "multiplier degree 2" in cert.evidence["multiplier_degrees_failed"][0]


def test_a_fixed_multiplier_degree_that_cannot_work_says_why():
    cert = only(QUINTIC.format(extra=", multiplier_degree = 2"))
    assert cert.verdict == "inconclusive"
    assert "σ·V has degree 4 < 6 = deg V̇" in reason(cert) and "negative along x1" in reason(cert)


def test_v_that_is_not_a_lyapunov_function_near_the_equilibrium():
    # ẋ1 = −x1 + 3x2, ẋ2 = −x2 is stable, but for V = x1² + x2², V̇ = −2x1² + 6x1x2 − 2x2², which is
    # 2t² > 0 along x = (t, t): V̇ < 0 fails arbitrarily close to the origin.
    text = ("system s\nstate x1, x2\nder x1 = -x1 + 3*x2\nder x2 = -x2\n"
            "certificate region_of_attraction with V = x1^2 + x2^2\n")
    cert = only(text)
    assert cert.verdict == "inconclusive"
    assert "V is not a Lyapunov function near the equilibrium" in reason(cert)
    # The linearization's own V (the default) works: the system is linear, so the level is unbounded.
    assert only(text.replace(" with V = x1^2 + x2^2", "")).verdict == "verified"
