"""A simulation tests only what a certificate claims (issue 8.2): no false alarm, wrong claims caught.

Every expected value is a hand derivation stated beside it, never a number read off the code.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy

from certify.certified_sets import CertifiedSet
from certify.dsl import System, parse
from certify.simulate import double_check, sample_set


def system(text: str) -> System:
    return parse(text, "t.sys")


def at(s: System, *values: int) -> dict[sympy.Symbol, sympy.Expr]:
    return {x: sympy.Integer(v) for x, v in zip(s.states, values or [0] * len(s.states), strict=True)}


def vannelli_vidyasagar(k: int) -> System:
    """x1' = -x1 + k x1^2 x2, x2' = -x2 (Vannelli & Vidyasagar 1985 for k = 2).

    With x2 = b e^-t and z = 1/x1, z' = z - k b e^-t, so z = (z0 - kb/2) e^t + (kb/2) e^-t:
    x1 -> 0 exactly when x1(0) x2(0) < 2/k. The linearization is -I: locally exponentially stable.
    For V = x1^2 + x2^2, V' = -2 (x1^2 + x2^2) + 4k x1^3 x2.
    """
    return system(f"system vv\nstate x1, x2\nder x1 = -x1 + {k}*x1^2*x2\nder x2 = -x2\n")


# --- (a) claims that hold: no contradiction for any campaign kind -----------------------------------


def test_local_claim_is_not_tested_on_a_box() -> None:
    # k = 20000: the corners of the +-0.05 box the old campaign sampled have x1 x2 = 0.0025 > 2/k,
    # so they leave; at (-0.05, -0.05) V' = -0.01 + 80000 * 0.05^4 = 0.49 > 0: V is not monotone there.
    s = vannelli_vidyasagar(20000)
    x1, x2 = s.states
    V = x1**2 + x2**2
    box = {x1: (-0.05, 0.05), x2: (-0.05, 0.05)}
    as_global = double_check(s, CertifiedSet(V=V, equilibrium=at(s), box=box, claim="global"), samples=16)
    assert as_global.contradicts  # what the old rule reported as a BUG: the test system is not vacuous

    local = CertifiedSet(V=V, equilibrium=at(s), claim="local")
    ev = double_check(s, local, samples=16)
    assert not ev.contradicts and ev.evidence["counterexamples"] == []
    assert ev.evidence["claim"] == "local" and ev.evidence["set"].startswith("local: 16 starts within 0.001")
    assert ev.evidence["converged"] == 16 and ev.evidence["observations"] == []
    # The written rule: r = 1e-3 (|x*| = 0), and f within 1 % of its linearization at every start:
    # |k x1^2 x2| <= 2e4 * 1e-9 = 2e-5 <= 1 % of |(x1, x2)| ~ 1e-3 on the sphere (and ~r^2 inside).
    x0 = sample_set(s, local, samples=16)
    r = np.linalg.norm(x0, axis=1)
    assert r.max() == pytest.approx(1e-3) and np.all(r <= 1e-3 * (1 + 1e-12))
    assert np.all(20000 * x0[:, 0] ** 2 * np.abs(x0[:, 1]) <= 0.01 * r)


def test_local_start_radius_shrinks_until_the_linear_part_dominates() -> None:
    # x' = -x + 5000 x^2: |remainder| / |linear| = 5000 |x|, which is <= 1 % only for |x| <= 2e-6;
    # of 1e-3, ..., 1e-6 the first that qualifies is 1e-6. The region of attraction is x < 2e-4.
    s = system("system quad\nstate x\nder x = -x + 5000*x^2\n")
    cset = CertifiedSet(V=s.states[0] ** 2, equilibrium=at(s), claim="local")
    x0 = sample_set(s, cset, samples=12)
    assert np.abs(x0).max() == pytest.approx(1e-6)
    ev = double_check(s, cset, samples=12)
    assert not ev.contradicts and ev.evidence["converged"] == 12
    assert "within 1e-06 of x*" in ev.evidence["set"]


def test_sublevel_claim_on_a_system_not_monotone_over_a_box() -> None:
    # k = 2: on the circle V = rho^2, V' = -2 rho^2 + 4 rho^4 cos^3 sin < 0 iff rho^2 < 1 / (2 max cos^3 sin)
    # = 8 / (3 sqrt 3) = 1.5396 (max at theta = pi/6). So {V <= 3/2} is a true claim, and the box
    # [-2, 2]^2 is not: at (1, 1) V' = -4 + 4 = 0, at (2, 1) V' = -10 + 32 > 0.
    s = vannelli_vidyasagar(2)
    x1, x2 = s.states
    V = x1**2 + x2**2
    box = double_check(s, CertifiedSet(V=V, equilibrium=at(s), box={x1: (-2, 2), x2: (-2, 2)}), samples=16)
    assert box.contradicts
    ev = double_check(s, CertifiedSet(V=V, equilibrium=at(s), level=sympy.Rational(3, 2)), samples=16)
    assert not ev.contradicts and ev.evidence["claim"] == "sublevel"
    assert ev.evidence["converged"] == 16 and ev.evidence["left_set"] == 0
    assert ev.evidence["set"] == "V <= 3/2"


def test_lasalle_claim_does_not_require_convergence_to_x_star() -> None:
    # Damped pendulum x' = v, v' = -sin x - v with V = 2 (1 - cos x) + v^2: V' = -2 v^2 <= 0 only.
    # Starts with |x| near 4 > pi settle at x = +-2 pi, not at x* = 0: allowed by a LaSalle claim.
    s = system("system pendulum\nstate x, v\nder x = v\nder v = -sin(x) - v\n")
    x, v = s.states
    cset = CertifiedSet(V=2 * (1 - sympy.cos(x)) + v**2, equilibrium=at(s), box={x: (-4, 4), v: (-2, 2)},
                        claim="lasalle")
    ev = double_check(s, cset, samples=16, horizon=30.0)
    assert not ev.contradicts and ev.evidence["claim"] == "lasalle"
    assert ev.evidence["converged"] < 16  # some settled at +-2 pi
    assert ev.evidence["max_relative_V_increase"] <= 1e-6


@pytest.mark.parametrize("claim", ["global", "sublevel"])
def test_no_round_off_alarm_far_from_the_origin(claim: str) -> None:
    # y = x - x*, x* = (1000, -1000): y1' = y2, y2' = -2 y1 - 3 y2 (eigenvalues -1, -2), and
    # V = y1^2 + y1 y2 + y2^2 / 2 has V' = -2 y1^2 - 2 y2^2 < 0 (hand computation). V is given
    # expanded in x, whose terms are ~1e6 while V ~ 1e-6 near x*: evaluated naively, it cancels.
    s = system("system far\nstate x1, x2\nder x1 = x2 + 1000\nder x2 = -2*(x1 - 1000) - 3*(x2 + 1000)\n")
    x1, x2 = s.states
    y1, y2 = x1 - 1000, x2 + 1000
    V = sympy.expand(y1**2 + y1 * y2 + y2**2 / 2)
    small = {x1: (999.999, 1000.001), x2: (-1000.001, -999.999)}
    cset = (CertifiedSet(V=V, equilibrium=at(s, 1000, -1000), level=sympy.Rational(1, 10**6))
            if claim == "sublevel" else CertifiedSet(V=V, equilibrium=at(s, 1000, -1000), box=small))
    ev = double_check(s, cset, samples=12)
    assert not ev.contradicts and ev.evidence["converged"] == 12


def test_slow_convergence_beyond_the_horizon_is_an_observation() -> None:
    # x1' = -x1/10000, x2' = -x2 with V = x1^2 + x2^2 is a true global claim (V' = -x1^2/5000 - 2 x2^2),
    # but the horizon is capped at 200 < 1/10000's time constant: x1(200) = 0.98 x1(0). Convergence is
    # asymptotic, so not being at x* by then is recorded, not a counterexample (as for linear8.sys).
    s = system("system slow\nstate x1, x2\nder x1 = -x1/10000\nder x2 = -x2\n")
    x1, x2 = s.states
    ev = double_check(s, CertifiedSet(V=x1**2 + x2**2, equilibrium=at(s)), samples=8)
    assert ev.evidence["horizon"] == 200.0
    assert not ev.contradicts and ev.evidence["converged"] == 0
    assert len(ev.evidence["observations"]) == 8
    assert all(o["reason"].startswith("not at x* by the horizon") for o in ev.evidence["observations"])


# --- (b), (c) wrong claims are still caught ----------------------------------------------------------


def test_sublevel_claim_above_the_true_level_is_caught() -> None:
    # x' = -x + x^3, V = x^2: x -> 0 exactly for |x| < 1, so the true supremum level is 1; the
    # claimed {V <= 4} contains starts 1 < |x| <= 2, which diverge. Exactly those are counterexamples.
    s = system("system cubic\nstate x\nder x = -x + x^3\n")
    wrong = CertifiedSet(V=s.states[0] ** 2, equilibrium=at(s), level=sympy.Integer(4))
    ev = double_check(s, wrong, samples=16)
    assert ev.contradicts
    x0 = np.abs(sample_set(s, wrong, samples=16)[:, 0])
    assert {c["index"] for c in ev.evidence["counterexamples"]} == set(np.flatnonzero(x0 > 1))
    right = CertifiedSet(V=s.states[0] ** 2, equilibrium=at(s), level=sympy.Rational(99, 100))
    assert not double_check(s, right, samples=16).contradicts


def test_wrong_global_and_lasalle_claims_are_caught() -> None:
    # x1' = x1 is unstable: V = x1^2 + x2^2 grows along every start with x1 != 0.
    s = system("system saddle\nstate x1, x2\nder x1 = x1\nder x2 = -x2\n")
    x1, x2 = s.states
    ev = double_check(s, CertifiedSet(V=x1**2 + x2**2, equilibrium=at(s), claim="global"), samples=12,
                      horizon=5.0)
    assert ev.contradicts and len(ev.evidence["counterexamples"]) == 12
    # Anti-damped oscillator x' = v, v' = -x + v: V = x^2 + v^2 has V' = 2 v^2 >= 0, not <= 0.
    s = system("system anti\nstate x, v\nder x = v\nder v = -x + v\n")
    x, v = s.states
    ev = double_check(s, CertifiedSet(V=x**2 + v**2, equilibrium=at(s), claim="lasalle"), samples=12,
                      horizon=5.0)
    assert ev.contradicts


def test_a_failed_local_claim_is_an_observation_never_a_contradiction() -> None:
    # x' = x is unstable, so "locally exponentially stable" is false; still, a finite simulation
    # cannot refute a local claim at a positive radius: recorded, not a contradiction.
    s = system("system up\nstate x\nder x = x\n")
    ev = double_check(s, CertifiedSet(V=s.states[0] ** 2, equilibrium=at(s), claim="local"), samples=8,
                      horizon=5.0)
    assert not ev.contradicts and ev.evidence["counterexamples"] == []
    assert len(ev.evidence["observations"]) == 8
    assert any("an observation, not a counterexample" in w for w in ev.evidence["warnings"])


# --- the claim field, and truthful labels (issue 7.7) -------------------------------------------------


def test_claim_defaults() -> None:
    s = system("system lin\nstate x\nder x = -x\n")
    V, eq = s.states[0] ** 2, at(s)
    assert CertifiedSet(V=V, equilibrium=eq, level=sympy.Integer(1), box=None).claim == "sublevel"
    assert CertifiedSet(V=V, equilibrium=eq, level=None, box=None).claim == "global"


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"claim": "sublevel"}, "needs level"),
    ({"claim": "global", "level": sympy.Integer(1)}, "has no level"),
    ({"claim": "local", "box": {}}, "has no box"),
    ({"claim": "somewhere"}, "unknown claim"),
])
def test_inconsistent_claims_are_refused(kwargs: dict[str, object], message: str) -> None:
    x = sympy.Symbol("x")
    with pytest.raises(ValueError, match=message):
        CertifiedSet(V=x**2, equilibrium={x: sympy.Integer(0)}, **kwargs)  # type: ignore[arg-type]


def test_labels_say_which_claim_was_sampled() -> None:
    s = vannelli_vidyasagar(2)
    x1, x2 = s.states
    local = double_check(s, CertifiedSet(V=x1**2 + x2**2, equilibrium=at(s), claim="local"), samples=8)
    assert "global" not in local.evidence["set"] and "box" not in local.plots[0]["title"]
    assert "(local claim)" in local.plots[0]["title"]
    lin = system("system lin\nstate x1, x2\nder x1 = -x1\nder x2 = -x2\n")
    y1, y2 = lin.states
    glob = double_check(lin, CertifiedSet(V=y1**2 + y2**2, equilibrium=at(lin)), samples=8)
    assert glob.evidence["set"] == "global: sampled in a box x1 in [-1, 1], x2 in [-1, 1]"
    assert "sampling box (global claim)" in glob.plots[0]["title"]
