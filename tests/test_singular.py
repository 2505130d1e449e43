"""singular_perturbation end to end: system file → generator → kernel. Expected ε* come from closed forms
worked by hand (tests/test_kernel_singular.py) and numpy's eigenvalues of A(ε), never from the generator."""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import singular
from certify.pipeline import check

EXAMPLE_1 = (Path(__file__).parents[1] / "systems" / "implicit_scalar.sys").read_text()
GOLDEN = """system golden
perturbation eps
state x
fast z1, z2
der x = -x + z1
der z1 = z2
der z2 = -4*x - z1 - z2
certificate singular_perturbation
"""


def certificates(text: str):
    return check(parse(text), samples=0).certificates


def bracket(c) -> tuple[Fraction, Fraction]:
    lo, hi = c.claims["eps_star"]
    return Fraction(lo), Fraction(hi)


def rightmost(a: np.ndarray, fast: list[bool], eps: float) -> float:
    return float(np.linalg.eigvals(a * np.array([1 / eps if f else 1.0 for f in fast])[:, None]).real.max())


def test_example_1_eps_star_is_1() -> None:
    # by hand (tests/test_kernel_singular.py): Δ₁ = Δ₂ = 1 − ε at the origin, so ε* = 1 exactly
    (c,) = [c for c in certificates(EXAMPLE_1) if c.kind == "singular_perturbation"]
    assert c.verdict == "verified", c.obligations
    lo, hi = bracket(c)
    assert lo < 1 == hi and 1 - lo < Fraction(1, 10**8)
    a = np.array([[1.0, 1.0], [-2.0, -1.0]])  # the linearization, by hand
    assert rightmost(a, [False, True], float(lo)) < 0 < rightmost(a, [False, True], float(hi) * (1 + 1e-6))


def test_two_fast_states_bracket_encloses_the_closed_form() -> None:
    (c,) = certificates(GOLDEN)
    assert c.verdict == "verified", c.obligations
    lo, hi = bracket(c)
    assert lo <= Fraction((3 - math.sqrt(5)) / 2) <= hi and (hi - lo) / lo < Fraction(1, 10**8)
    a = np.array([[-1.0, 1, 0], [0, 0, 1], [-4, -1, -1]])
    assert rightmost(a, [False, True, True], float(lo)) < 0 < rightmost(a, [False, True, True], float(hi))
    assert c.instantiation["eps_star"]["condition"] in ("Delta_2", "Delta_3")  # Δ₁ = ε(ε + 1) never fails


def test_eps_star_infinite_and_not_hurwitz_boundary_layer() -> None:
    text = "system inf\nperturbation eps\nstate x\nfast z\nder x = -x + z\nder z = -z\n" \
        "certificate singular_perturbation\n"
    (c,) = certificates(text)  # (s + 1)(εs + 1): Hurwitz for every ε > 0
    assert c.verdict == "verified" and c.claims["eps_star"] == "inf"
    (c,) = certificates(text.replace("der z = -z", "der z = x + z"))  # A22 = 1
    assert c.verdict == "inconclusive" and "A22" in c.evidence["warnings"][0]
    assert "not Hurwitz" in c.evidence["warnings"][0]


def test_requests_that_cannot_be_answered() -> None:
    plain = parse("system p\nstate x\nder x = -x\ncertificate singular_perturbation\n")
    with pytest.raises(InputError, match="singularly perturbed"):
        singular.generate(plain, plain.certificates[0])
    nonlinear = parse(EXAMPLE_1.replace("singular_perturbation at origin", "singular_perturbation"))
    with pytest.raises(InputError, match="needs 'at EQUILIBRIUM'"):
        singular.generate(nonlinear, nonlinear.certificates[0])
