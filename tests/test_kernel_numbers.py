"""The kernel's value domain: exact where the value is rational (or a rational multiple of π), else balls."""

from __future__ import annotations

import pytest
from flint import arb, fmpq

from certify.kernel import DomainError, PiMultiple, Undecidable, is_zero
from certify.kernel import numbers as nb
from certify.kernel.numbers import add, apply, bounds, div, mul, power, sign, sub

PI = PiMultiple(fmpq(1))


def pi(p: int, q: int = 1) -> PiMultiple:
    return PiMultiple(fmpq(p, q))


def within(v: object, lo: str, hi: str) -> bool:
    """Whether the ball v lies inside the decimal interval [lo, hi]."""
    a, b = bounds(v)  # type: ignore[arg-type]
    return bool(fmpq(int(lo.replace(".", "")), 10 ** len(lo.split(".")[1])) <= a
                and b <= fmpq(int(hi.replace(".", "")), 10 ** len(hi.split(".")[1])))


def test_exact_trigonometry_niven() -> None:
    assert apply("sin", pi(1, 6)) == fmpq(1, 2)
    assert apply("cos", PI) == -1
    assert apply("sin", PI) == 0
    assert apply("cos", pi(-1, 2)) == 0
    assert apply("sin", pi(-1, 2)) == -1
    assert apply("cos", pi(2, 3)) == fmpq(-1, 2)
    assert apply("tan", pi(1, 4)) == 1 and apply("tan", pi(-5, 4)) == -1
    assert apply("sin", fmpq(0)) == 0 and apply("cos", fmpq(0)) == 1
    # tampered: irrational values are balls, not rationals
    s = apply("sin", pi(1, 3))
    assert isinstance(s, arb) and within(s, "0.8660254", "0.8660255") and not within(s, "0.86603", "1.0")
    assert isinstance(apply("cos", pi(1, 6)), arb)
    assert isinstance(apply("sin", fmpq(1)), arb)
    with pytest.raises(DomainError):
        apply("tan", pi(1, 2))


def test_sqrt_exp_log_abs_sign() -> None:
    assert apply("sqrt", fmpq(9, 4)) == fmpq(3, 2)
    r = apply("sqrt", fmpq(2))
    assert isinstance(r, arb) and within(r, "1.41421356", "1.41421357") and not within(r, "1.4142136", "2.0")
    with pytest.raises(DomainError):
        apply("sqrt", fmpq(-1))
    with pytest.raises(DomainError):
        apply("log", fmpq(0))
    assert apply("exp", fmpq(0)) == 1 and isinstance(apply("exp", fmpq(1)), arb)
    assert apply("log", fmpq(1)) == 0 and isinstance(apply("log", fmpq(2)), arb)
    assert apply("abs", fmpq(-3, 4)) == fmpq(3, 4) and apply("abs", pi(-1, 2)) == pi(1, 2)
    assert apply("sign", fmpq(-7)) == -1 and apply("sign", fmpq(0)) == 0 and apply("sign", pi(1, 9)) == 1
    with pytest.raises(Undecidable):
        apply("sign", sub(apply("sqrt", fmpq(2)), apply("sqrt", fmpq(2))))


def test_pi_multiples_stay_exact() -> None:
    assert div(PiMultiple(fmpq(-1)), fmpq(2)) == pi(-1, 2)
    assert add(pi(1, 2), pi(1, 2)) == PI and sub(PI, PI) == 0
    assert div(PI, pi(1, 2)) == 2 and mul(fmpq(0), PI) == 0
    assert isinstance(add(PI, fmpq(1)), arb) and within(add(PI, fmpq(1)), "4.14159265", "4.14159266")
    assert is_zero(PI) is False


def test_is_zero_and_sign() -> None:
    assert is_zero(fmpq(0)) is True and is_zero(fmpq(1, 3)) is False
    ball = sub(apply("sqrt", fmpq(2)), apply("sqrt", fmpq(2)))
    assert is_zero(ball) is None and sign(ball) is None
    assert is_zero(apply("sqrt", fmpq(2))) is False and sign(apply("sqrt", fmpq(2))) == 1
    assert is_zero(arb(0)) is True


def test_division() -> None:
    assert div(fmpq(1), fmpq(3)) == fmpq(1, 3)
    with pytest.raises(DomainError):
        div(fmpq(1), fmpq(0))
    with pytest.raises(Undecidable):
        div(fmpq(1), sub(apply("sqrt", fmpq(2)), apply("sqrt", fmpq(2))))


def test_power() -> None:
    assert power(fmpq(2), fmpq(-1)) == fmpq(1, 2) and power(fmpq(-2), fmpq(3)) == -8
    assert power(fmpq(9, 4), fmpq(1, 2)) == fmpq(3, 2) and power(fmpq(0), fmpq(1, 3)) == 0
    assert within(power(fmpq(2), fmpq(1, 3)), "1.259921", "1.259922")
    with pytest.raises(DomainError):
        power(fmpq(0), fmpq(-1))
    with pytest.raises(DomainError):
        power(fmpq(-2), fmpq(1, 3))
    with pytest.raises(Undecidable, match="too large"):  # a resource limit: undecided, not false
        power(fmpq(3), fmpq(10**9))


def test_bounds_and_intervals() -> None:
    with nb.working_precision():
        r = apply("sqrt", fmpq(2))
    lo, hi = bounds(r)
    assert lo < hi and lo * lo < 2 < hi * hi
    assert nb.contained_in(r, lo - fmpq(1, 10**30), hi + fmpq(1, 10**30)) is True
    assert nb.contained_in(r, fmpq(0), fmpq(1)) is False
    assert nb.contained_in(r, lo + (hi - lo) / 2, fmpq(2)) is None
