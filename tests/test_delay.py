"""delay_margin end to end: system file → generator → kernel. Expected margins come from closed forms
worked by hand and from simulating the delay equation (method of steps), never from the generator."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import delay
from certify.pipeline import check

SCALAR = """system scalar_loop
state x
input u
der x = x + u
feedback u = -2*x
equilibrium origin: x = 0, u = 0
certificate delay_margin
certificate delay_margin at origin
"""
# p = s − 1, q = 2: ω = √3 and ωT = π/3 (tests/test_kernel_delay.py)
SCALAR_STAR = math.pi / (3 * math.sqrt(3))


def only(text: str):
    result = check(parse(text), samples=0)
    return result.certificates


def margin(c) -> tuple[Fraction, Fraction]:
    lo, hi = c.claims["delay_margin"]
    return Fraction(lo), Fraction(hi)


def simulate(a: float, gain: float, delay_time: float, horizon: float = 60.0,
             steps_per_delay: int = 400) -> float:
    """max |x| over the last 5 time units of ẋ = a·x(t) − gain·x(t − T), x = 1 on [−T, 0] (explicit Euler
    on a grid that holds the delay exactly)."""
    h = delay_time / steps_per_delay
    x = [1.0] * (steps_per_delay + 1)
    for _ in range(int(horizon / h)):
        x.append(x[-1] + h * (a * x[-1] - gain * x[-1 - steps_per_delay]))
    return max(abs(v) for v in x[-int(5 / h):])


def test_scalar_loop_margin_encloses_the_closed_form_and_the_simulation_agrees() -> None:
    certs = only(SCALAR)
    assert [c.verdict for c in certs] == ["verified", "verified"]
    for c in certs:
        lo, hi = margin(c)
        assert lo <= Fraction(SCALAR_STAR) <= hi and (hi - lo) / lo < Fraction(1, 10**8)
    lo, hi = margin(certs[0])
    assert simulate(1, 2, 0.9 * float(lo)) < 1e-2  # decays below the certified margin
    assert simulate(1, 2, 1.1 * float(hi)) > 10  # grows above it
    assert "ω ≈ 1.73205" in certs[0].statement


def test_second_order_margin_encloses_the_closed_form() -> None:
    text = """system second
state x1, x2
input u
der x1 = x2
der x2 = -x2 + u
feedback u = -x1
certificate delay_margin
"""
    # p = s(s + 1), q = 1: ω² = (√5 − 1)/2, T* = (π/2 − atan ω)/ω (tests/test_kernel_delay.py)
    omega = math.sqrt((math.sqrt(5) - 1) / 2)
    (c,) = only(text)
    lo, hi = margin(c)
    assert c.verdict == "verified" and lo <= Fraction((math.pi / 2 - math.atan(omega)) / omega) <= hi


def test_nonlinear_plant_at_an_equilibrium_uses_its_linearization() -> None:
    # der x = x + u + x^3 has the same linearization at the origin as the scalar loop
    text = SCALAR.replace("der x = x + u", "der x = x + u + x^3").replace("certificate delay_margin\n", "", 1)
    (c,) = only(text)
    lo, hi = margin(c)
    assert c.verdict == "verified" and lo <= Fraction(SCALAR_STAR) <= hi


def test_delay_independent_and_unstable_loops() -> None:
    # p = s + 2, q = 1: |jω + 2| > 1, no crossing
    (c,) = only(SCALAR.replace("x + u", "-2*x + u").replace("-2*x\n", "-x\n").replace(
        "certificate delay_margin at origin\n", ""))
    assert c.verdict == "verified" and c.claims["delay_margin"] == "inf"
    assert all(simulate(-2, 1, t, horizon=200) < 1e-4 for t in (0.5, 3.0, 10.0))  # ẋ = −2x − x(t − T)
    # u = −x/2: s − 1/2 is unstable without delay
    (c,) = only(SCALAR.replace("-2*x\n", "-x/2\n").replace("certificate delay_margin at origin\n", ""))
    assert c.verdict == "inconclusive" and "not stable without delay" in c.evidence["warnings"][0]


def test_requests_that_cannot_be_answered() -> None:
    two = parse("""system two
state x
input u, v
der x = x + u + v
feedback u = -2*x
feedback v = 0
certificate delay_margin
""")
    with pytest.raises(InputError, match="exactly one input"):
        delay.generate(two, two.certificates[0])
    nonlinear = parse(SCALAR.replace("x + u", "x + u + x^3").replace("certificate delay_margin at origin\n",
                                                                      ""))
    with pytest.raises(InputError, match="needs 'at EQUILIBRIUM'"):
        delay.generate(nonlinear, nonlinear.certificates[0])
