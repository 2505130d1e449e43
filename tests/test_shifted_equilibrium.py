"""Sum-of-squares kinds at an equilibrium away from the origin: searched and checked in z = x − x*,
stated in the user's coordinates (issue 25). Facts known without certify: closed forms in the comments,
and translation invariance (the same problem written at the origin)."""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from typing import Any

import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import validate
from certify.kernel import verify_document
from certify.pipeline import check

# Drake's ShiftedCubic (systems/analysis/test/region_of_attraction_test.cc): ẋ = −(x − 2) + (x − 2)³ has
# the equilibrium 2, and ẋ < 0 exactly on 2 < x < 3 (ẋ > 0 on 1 < x < 2): the region of attraction is
# |x − 2| < 1, so the supremum level of V = (x − 2)² is 1.
SHIFTED = """system shifted_cubic
state x
der x = -(x - 2) + (x - 2)^3
equilibrium two: x = 2
certificate region_of_attraction at two with V = (x - 2)^2
"""
AT_ORIGIN = """system cubic
state z
der z = -z + z^3
equilibrium origin: z = 0
certificate region_of_attraction at origin with V = z^2
"""


@pytest.fixture(scope="module")
def shifted() -> Any:
    return check(parse(SHIFTED, "shifted.sys"), samples=8)


def test_drakes_shifted_cubic_is_certified_near_its_true_basin(shifted: Any) -> None:
    [cert] = shifted.certificates
    assert cert.verdict == "verified", cert.obligations
    level = Fraction(cert.claims["level"])
    assert Fraction(99, 100) < level < 1  # the closed-form supremum is 1
    assert cert.claims["V"] == "4 - 4*x + x^2"  # V as the user wrote it, in x: (x − 2)²
    assert "equilibrium 'two' (x = 2)" in cert.statement.lower() and not shifted.contradicted


def test_translation_gives_the_level_of_the_problem_at_the_origin(shifted: Any) -> None:
    [origin] = check(parse(AT_ORIGIN, "cubic.sys"), samples=0).certificates
    assert origin.verdict == "verified" and origin.claims["level"] == shifted.certificates[0].claims["level"]


def test_a_globally_stable_shifted_loop_gets_the_global_theorem() -> None:
    # ẋ = −(x − 1) − (x − 1)³, ẏ = −(y + 1/2): V = (x − 1)² + (y + 1/2)² has
    # V̇ = −2(x − 1)² − 2(x − 1)⁴ − 2(y + 1/2)², so a global certificate exists
    text = ("system g\nstate x, y\nder x = -(x - 1) - (x - 1)^3\nder y = -(y + 1/2)\n"
            "equilibrium p: x = 1, y = -1/2\ncertificate sos_lyapunov at p\n")
    [cert] = check(parse(text, "g.sys"), samples=8).certificates
    assert cert.verdict == "verified", cert.obligations
    assert cert.claims["globally_asymptotically_stable"] is True
    assert "equilibrium 'p' (x = 1, y = -1/2)" in cert.statement.lower()


def test_an_irrational_equilibrium_is_bad_input_before_any_work() -> None:
    text = ("system s\nstate x\nder x = -(x - sqrt(2))\nequilibrium r: x = sqrt(2)\n"
            "certificate region_of_attraction at r\n")
    with pytest.raises(InputError, match=r"^s\.sys:5:.*needs a rational equilibrium.*x = sqrt\(2\)"):
        validate(parse(text, "s.sys"))


def _first_failure(doc: dict[str, Any]) -> Any:
    c = verify_document(doc).certificates[0]
    return c, next(o for o in c.obligations if o.verdict != "verified")


def test_tampering_with_the_shift_is_rejected(shifted: Any) -> None:
    doc = json.loads(json.dumps(shifted.document))
    raised = copy.deepcopy(doc)  # V(x*) = 1: no longer zero at the equilibrium
    raised["certificates"][0]["instantiation"]["V"] = "5 - 4*x + x^2"
    c, bad = _first_failure(raised)
    assert c.verdict == "rejected" and bad.name == "polynomial" and "V(x*) = 1 ≠ 0" in bad.detail
    moved = copy.deepcopy(doc)  # the Gram identities are in z = x − x*; at x* = 0 they say nothing
    moved["certificates"][0]["instantiation"]["V"] = "x^2"
    moved["certificates"][0]["claims"]["V"] = "x^2"
    c, bad = _first_failure(moved)
    assert c.verdict == "rejected" and bad.name == "polynomial", bad
