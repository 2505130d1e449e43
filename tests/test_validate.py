"""Requests that cannot be answered as written are bad input, found before any work (exit 2, one line)."""

from __future__ import annotations

import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import validate

PLANT = ("system s\nstate x, y\ninput u\nder x = y\nder y = -sin(x) - y + u\n"
         "equilibrium o: x = 0, y = 0, u = 0\n")


@pytest.mark.parametrize(("request_line", "message"), [
    ("certificate lyapunov_lmi at o", "'lyapunov_lmi' is about the closed loop: give input(s) u a law"),
    ("certificate region_of_attraction at o", "give input(s) u a law (feedback u = ...)"),
    ("certificate delay_margin at o", "'delay_margin' is about the closed loop"),
])
def test_closed_loop_kinds_need_every_feedback_law(request_line: str, message: str) -> None:
    with pytest.raises(InputError) as info:
        validate(parse(PLANT + request_line + "\n", "s.sys"))
    assert message in info.value.message and (info.value.line, info.value.column) == (7, 13)


@pytest.mark.parametrize(("request_line", "missing"), [
    ("certificate lasalle at o with V = x^2 + y^2", "K, L"),
    ("certificate lyapunov_identity at o", "V"),
])
def test_required_options(request_line: str, missing: str) -> None:
    text = PLANT + "feedback u = 0\n" + request_line + "\n"
    with pytest.raises(InputError, match=f"needs the option\\(s\\) {missing}"):
        validate(parse(text, "s.sys"))


def test_an_answerable_request_passes() -> None:
    text = PLANT + "feedback u = -x\ncertificate lyapunov_lmi at o\ncertificate kalman at o\n"
    validate(parse(text, "s.sys"))
