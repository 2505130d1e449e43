"""Exact and ball matrices: ranks, minors, controllability matrices, exact LDLᵀ."""

from __future__ import annotations

import pytest
from flint import arb_mat, fmpq, fmpq_mat

from certify.kernel.errors import Undecidable
from certify.kernel.linalg import controllability, ldlt_failing_pivot, matrices, minor, rank
from certify.kernel.numbers import apply, is_zero


def test_ldlt() -> None:
    assert ldlt_failing_pivot(fmpq_mat([[2, 1], [1, 2]])) is None
    assert ldlt_failing_pivot(fmpq_mat([[1, 2], [2, 1]])) == (1, -3)
    assert ldlt_failing_pivot(fmpq_mat([[4, 2, 2], [2, 5, 3], [2, 3, 6]])) is None
    assert ldlt_failing_pivot(fmpq_mat([[4, 2, 2], [2, 1, 3], [2, 3, 6]])) == (1, 0)  # pivot exactly 0
    assert ldlt_failing_pivot(fmpq_mat([[-1, 0], [0, 1]])) == (0, -1)
    with pytest.raises(ValueError):
        ldlt_failing_pivot(fmpq_mat([[1, 2], [0, 1]]))


def test_ldlt_semidefinite_zero_pivot_rule() -> None:
    psd = fmpq_mat([[1, 1, 0], [1, 1, 0], [0, 0, 0]])  # (x + y)²: pivots 1, 0 (rest 0), 0
    assert ldlt_failing_pivot(psd, semidefinite=True) is None and ldlt_failing_pivot(psd) == (1, 0)
    # a zero pivot with a non-zero rest of its column: [[0, 1], [1, 0]] is indefinite
    assert ldlt_failing_pivot(fmpq_mat([[0, 1], [1, 0]]), semidefinite=True) == (0, 0)
    assert ldlt_failing_pivot(fmpq_mat([[1, 2], [2, 1]]), semidefinite=True) == (1, -3)


def test_ldlt_balls() -> None:
    k = apply("sqrt", fmpq(2))
    assert ldlt_failing_pivot(arb_mat([[2, k], [k, 2]])) is None  # pivots 2, 2 − 1 > 0
    assert ldlt_failing_pivot(arb_mat([[1, k], [k, 1]]))[0] == 1  # 1 − 2 < 0 for every matrix in the balls
    zero = arb_mat([[1, k], [k, 2]])  # the second pivot 2 − (√2)² is a ball around 0
    with pytest.raises(Undecidable):
        ldlt_failing_pivot(zero)


def test_rank() -> None:
    deficient = fmpq_mat([[1, 2, 3], [4, 5, 6], [7, 8, 9]])
    assert rank(deficient) == 2
    assert rank(fmpq_mat([[1, 2, 3], [4, 5, 6], [7, 8, 10]])) == 3
    assert rank(fmpq_mat([[fmpq(1, 3), fmpq(2, 3)], [1, 2]])) == 1


def test_controllability_and_minors() -> None:
    a, b = matrices([[fmpq(0), fmpq(1)], [fmpq(0), fmpq(0)]], [[fmpq(0)], [fmpq(1)]])
    assert isinstance(a, fmpq_mat)
    c = controllability(a, b, 2)
    assert c == fmpq_mat([[0, 1], [1, 0]])
    assert minor(c, [0, 1], [0, 1]) == -1 and minor(c, [0], [0]) == 0 and minor(c, [], []) == 1
    k = apply("sqrt", fmpq(2))
    a, b = matrices([[fmpq(0), fmpq(1)], [fmpq(0), fmpq(0)]], [[fmpq(0)], [k]])
    assert isinstance(a, arb_mat) and isinstance(b, arb_mat)
    det = minor(controllability(a, b, 2), [0, 1], [0, 1])
    assert is_zero(det) is False and det < -1.99 and det > -2.01
    z = minor(controllability(a, b, 2), [0], [0])
    assert is_zero(z) is True
