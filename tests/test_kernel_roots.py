"""Sturm root counting (certify.kernel.roots) against roots known in closed form and numpy's eigenvalue
method as a second route."""

from __future__ import annotations

import random

import numpy as np
import pytest
from flint import fmpq, fmpq_poly

from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.numbers import budget
from certify.kernel.roots import count_roots


def poly(*roots: fmpq | int, lead: int = 1) -> fmpq_poly:
    p = fmpq_poly([lead])
    for r in roots:
        p = p * fmpq_poly([-fmpq(r), 1])
    return p


def test_counts_closed_form_roots() -> None:
    p = poly(-2, fmpq(1, 3), 1, 5)  # roots −2, 1/3, 1, 5
    with budget():
        assert count_roots(p, None, None) == 4
        assert count_roots(p, fmpq(0), None) == 3
        assert count_roots(p, fmpq(0), fmpq(1)) == 2  # (0, 1] holds 1/3 and 1
        assert count_roots(p, fmpq(1, 3) + fmpq(1, 10**9), fmpq(1) - fmpq(1, 10**9)) == 0
        assert count_roots(p, None, fmpq(-3)) == 0
        assert count_roots(poly(3, 3, 3, lead=-2), None, None) == 1  # distinct roots, any multiplicity
        assert count_roots(fmpq_poly([1, 0, 1]), None, None) == 0  # x² + 1
        assert count_roots(fmpq_poly([7]), None, None) == 0


def test_sqrt2_is_isolated() -> None:
    p = fmpq_poly([-2, 0, 1])
    with budget():
        assert count_roots(p, fmpq(141421, 100000), fmpq(141422, 100000)) == 1
        assert count_roots(p, fmpq(141422, 100000), fmpq(2)) == 0


@pytest.mark.parametrize("seed", range(20))
def test_agrees_with_numpy_on_random_polynomials(seed: int) -> None:
    rng = random.Random(seed)
    coeffs = [rng.randint(-9, 9) for _ in range(rng.randint(2, 8))] + [rng.choice([-3, -1, 1, 2])]
    p = fmpq_poly(coeffs)
    roots = np.roots(coeffs[::-1])
    real = sorted(r.real for r in roots if abs(r.imag) < 1e-9)
    # count only where numpy's roots are well separated from the ends and from each other
    if any(abs(a - b) < 1e-6 for a, b in zip(real, real[1:], strict=False)):
        pytest.skip("a (near-)double root: numpy cannot tell")
    with budget():
        assert count_roots(p, None, None) == len(real)
        if p(fmpq(0)) != 0 and all(abs(r) > 1e-6 for r in real):
            assert count_roots(p, fmpq(0), None) == sum(r > 0 for r in real)


def test_bad_intervals_and_limits() -> None:
    with budget(), pytest.raises(FormatError, match="empty"):
        count_roots(poly(1), fmpq(2), fmpq(1))
    with budget(), pytest.raises(FormatError, match="left end"):
        count_roots(poly(1), fmpq(1), fmpq(2))
    with budget(), pytest.raises(FormatError, match="zero polynomial"):
        count_roots(fmpq_poly([]), None, None)
    with budget(), pytest.raises(Undecidable, match="degree"):
        count_roots(fmpq_poly([1] * 100), None, None)
