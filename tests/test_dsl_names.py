"""Certificate request names: several requests of one kind at one equilibrium get distinct ids.

Rule (docs/dsl.md): ``as NAME`` names a request; among requests sharing (kind, at), the first
unnamed one keeps no name and later unnamed ones are "2", "3", ... in order; an explicit name used
twice, or an unnamed request identical to an earlier unnamed one, is an error naming the earlier line.
"""

from __future__ import annotations

import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators.base import certificate_id
from certify.pipeline import check
from certify.results import VERIFIED

# ẋ1 = x2, ẋ2 = −x1 − x2 + x1³/3: linearization A = [[0, 1], [−1, −1]] is Hurwitz; AᵀP + PA = −I
# gives P = [[3/2, 1/2], [1/2, 1]], so V = 3/2 x1² + x1 x2 + x2² is the linearization's V.
HEADER = ("system s\nstate x1, x2\nder x1 = x2\nder x2 = -x1 - x2 + x1^3/3\n"
          "equilibrium origin: x1 = 0, x2 = 0\n")


def requests(lines: str):
    return parse(HEADER + lines, "s.sys").certificates


def error(lines: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse(HEADER + lines, "s.sys")
    return info.value


def test_unnamed_requests_are_numbered_in_order_and_named_ones_keep_their_name():
    found = requests("certificate region_of_attraction at origin\n"
                     "certificate region_of_attraction at origin with V = x1^2 + x2^2\n"
                     "certificate region_of_attraction at origin with V = x1^2 + 2*x2^2 as wide\n"
                     "certificate region_of_attraction at origin with multiplier_degree = 4\n"
                     "certificate kalman\n"
                     "certificate kalman at origin\n")
    assert [r.name for r in found] == [None, "2", "wide", "3", None, None]
    assert [certificate_id(r) for r in found] == [
        "region_of_attraction@origin", "region_of_attraction@origin:2", "region_of_attraction@origin:wide",
        "region_of_attraction@origin:3", "kalman", "kalman@origin"]


def test_a_named_request_may_repeat_the_options_of_an_unnamed_one():
    found = requests("certificate kalman\ncertificate kalman as again\n")
    assert [r.name for r in found] == [None, "again"]


def test_an_explicit_name_used_twice_is_an_error_at_the_second():
    exc = error("certificate kalman as a\ncertificate kalman as b\ncertificate kalman as a\n")
    assert (exc.line, exc.column) == (8, 23)
    assert exc.message == "duplicate certificate: kalman is already named 'a' at line 6"


def test_the_same_name_at_another_equilibrium_or_kind_is_fine():
    found = requests("certificate kalman as a\ncertificate kalman at origin as a\n"
                     "certificate lyapunov_lmi at origin as a\n")
    assert len({certificate_id(r) for r in found}) == 3


def test_an_identical_unnamed_request_is_an_error_naming_the_first():
    exc = error("certificate region_of_attraction at origin with V = x1^2 + x2^2\n"
                "certificate region_of_attraction at origin\n"
                "certificate region_of_attraction at origin with V = x1^2 + x2^2\n")
    assert (exc.line, exc.column) == (8, 13)
    assert exc.message.startswith("duplicate certificate: region_of_attraction at origin with the same "
                                  "options is already requested at line 6")
    assert "as NAME" in exc.message


def test_two_region_of_attraction_requests_at_one_equilibrium_are_both_checked():
    system = parse(HEADER + "certificate region_of_attraction at origin\n"
                   "certificate region_of_attraction at origin with V = 3/2*x1^2 + x1*x2 + x2^2 as linear\n",
                   "s.sys")
    result = check(system, samples=0)
    assert {c.id: c.verdict for c in result.certificates} == {
        "region_of_attraction@origin": VERIFIED, "region_of_attraction@origin:linear": VERIFIED}
