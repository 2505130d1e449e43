"""python-control interoperability (issue 25): a StateSpace in, a linearization out. python-control is
the second method: its ctrb/obsv ranks (numpy's SVD) beside the kernel's exact ranks, on matrices with
small integer entries where the float rank is reliable."""

from __future__ import annotations

import random

import control  # an optional dependency of certify, pinned in requirements-dev.lock (never skipped)
import numpy as np
import pytest
from helpers import ROOT

import certify


def test_round_trip_keeps_every_matrix() -> None:
    plant = control.ss([[0, 1], [-2, -0.3]], [[0], [1.5]], [[1, 0], [0.1, 2]], [[0], [0.25]])
    back = certify.to_control(certify.from_control(plant))
    for name in "ABCD":  # 0.1 is read as 1/10, whose nearest double is 0.1 again: equal as doubles
        assert np.array_equal(getattr(back, name), getattr(plant, name)), name


def test_ranks_agree_with_ctrb_and_obsv() -> None:
    rng = random.Random(3)
    for _ in range(8):
        n = rng.choice((2, 3, 4))
        a = np.array([[rng.choice((0, 0, 1, -1, 2)) for _ in range(n)] for _ in range(n)], dtype=float)
        b = np.array([[rng.choice((0, 1))] for _ in range(n)], dtype=float)
        c = np.array([[rng.choice((0, 1)) for _ in range(n)]], dtype=float)
        result = certify.check(certify.from_control(control.ss(a, b, c, 0)), samples=0)
        kalman, observability = result.certificates
        assert kalman.verdict == observability.verdict == "verified"
        assert kalman.claims["rank"] == np.linalg.matrix_rank(control.ctrb(a, b))
        assert observability.claims["rank"] == np.linalg.matrix_rank(control.obsv(a, c))


def test_an_lqr_gain_is_certified_on_the_closed_loop() -> None:
    # the double integrator under control.lqr's gain (Q = I, R = 1): the closed loop A − BK is Hurwitz, and
    # the kernel proves it for K as python-control computed it (each entry's shortest decimal)
    plant = control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]])
    k, _, poles = control.lqr(plant, np.eye(2), np.eye(1))
    assert all(p.real < 0 for p in poles)
    result = certify.check(certify.from_control(plant, gain=k), samples=0)
    assert [c.id for c in result.certificates] == ["kalman", "observability", "lyapunov_lmi"]
    assert result.verdict == "verified"


def test_linearization_of_a_system_file() -> None:
    # systems/pendulum.sys: θ' = w, w' = −(g/l)·sin θ − b·w with g/l = 1, b = 1: at 'down' (θ = 0) the
    # Jacobian is [[0, 1], [−cos 0, −1]]
    plant = certify.to_control(certify.load(ROOT / "systems" / "pendulum.sys"), at="down")
    assert np.array(plant.A).tolist() == [[0.0, 1.0], [-1.0, -1.0]]
    assert plant.state_labels == ["th", "w"]


def test_the_module_example_runs() -> None:
    import doctest

    import certify.interop

    assert doctest.testmod(certify.interop).failed == 0


def test_a_gain_of_the_wrong_shape_is_refused() -> None:
    with pytest.raises(ValueError, match="gain must be 1 × 2"):
        certify.from_control(control.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]]), gain=[[1, 2, 3]])
