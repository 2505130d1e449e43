"""Campaigns of sliding-mode claims (claim "sliding") against hand facts; the claims are built by hand.

- Relay ṡ = −ρ sign(s) + d, d constant, |d| < ρ: RK4 is exact on a constant slope, so s = s0 − (ρ − d) t
  from s0 > 0 and s = s0 + (ρ + d) t from s0 < 0 until the band |s| ≤ ε; the certified bound is
  c/(ρ − |d|). The campaign's band is ε = 2h(ρ + |d|) (the largest |ṡ| is ρ + |d|) and its set allowance
  on V = |s| is 2·2h·|∇V·f1| = 4hρ (f jumps by 2ρ across s = 0).
- Unperturbed super-twisting ṡ = −(α1/μ)|s|^(1/2) sign(s) + v, v̇ = −(α2/(2μ²)) sign(s), w = v: with
  P_s = [[(α2+1)/α1, −1], [−1, (α1²+α2+1)/(α1α2)]] (A_sᵀP_s + P_sA_s = −I, checked here),
  V̇ = −|ζ|²/(μ|ζ1|) ≤ −V^(1/2)/(μ λmax^(1/2)), so V = 0 by 2μ sqrt(λmax V0) (η = 1). Levant's accuracy:
  |s| = O(h²), |w| = O(h).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy
from helpers import SYSTEMS

from certify.certified_sets import CertifiedSet, SimulationEvidence, SlidingClaim
from certify.dsl import System, load, parse
from certify.report.svg import clean_svg
from certify.simulate import double_check, sample_set

HALF = sympy.Rational(1, 2)


def relay(d: str = "0", extra: str = "") -> System:
    return parse(f"system relay\nparameter rho = 1\nparameter d = {d}\nstate s{extra}\n"
                 "der s = -rho*sign(s) + d\n", "r.sys")


def first_order(system: System, reaching_time: sympy.Rational, constraints: tuple = (),
                box: dict | None = None) -> CertifiedSet:
    s = system.states[0]
    claim = SlidingClaim(s=s, w=None, constraints=constraints, reaching_time=reaching_time,
                         control=-sympy.sign(s), converging=(s,))
    return CertifiedSet(V=sympy.Abs(s), equilibrium={x: sympy.Integer(0) for x in system.states},
                        level=sympy.Integer(1), box=box or {s: (-1.0, 1.0)}, sliding=claim)


def hand_reach(s0: np.ndarray, rho: float, d: float, eps: float) -> np.ndarray:
    """When |s| first is <= eps: s moves at rho - d down from s0 > 0, at rho + d up from s0 < 0."""
    rate = np.where(s0 > 0, rho - d, rho + d)
    return np.maximum(np.abs(s0) - eps, 0.0) / rate


@functools.cache
def relay_campaign(d: str) -> tuple[System, CertifiedSet, SimulationEvidence]:
    """The true claim on the relay with d: reaching time c/(rho - |d|)."""
    system = relay(d)
    cset = first_order(system, sympy.Rational(1) / (1 - sympy.Rational(d)))
    return system, cset, double_check(system, cset, samples=12)


@pytest.mark.parametrize("d", ["0", "1/2"])
def test_relay_reaches_the_band_when_the_hand_solution_does(d: str) -> None:
    system, cset, ev = relay_campaign(d)
    delta = float(sympy.Rational(d))
    bound = 1 / (1 - delta)  # c/(rho - delta), c = 1
    e = ev.evidence
    h = e["step"]
    assert not ev.contradicts and e["counterexamples"] == [] and e["left_set"] == 0 and e["reached"] == 12
    assert e["method"].startswith("fixed-step RK4")
    assert e["horizon"] == pytest.approx(bound * 1.01 + max(bound, 5))
    eps = 2 * h * (1 + delta)
    assert e["sliding_band"]["V"] == pytest.approx(eps, rel=1e-9)
    assert e["set_allowance"]["V <= 1"] == pytest.approx(4 * h * 1 + 1e-6, rel=1e-9)
    s0 = sample_set(system, cset, samples=12)[:, 0]
    assert np.abs(s0).max() <= 1
    assert np.sum(np.isclose(np.abs(s0), 0.99, rtol=1e-9)) == 3  # a quarter at 0.99 c
    assert e["max_reaching_time"] == pytest.approx(hand_reach(s0, 1.0, delta, eps).max(), abs=1.5 * h)
    assert e["max_reaching_time"] <= bound
    # it enters at |s| <= eps and then falls below (11/6) h max|s'|, where it stays (the chattering bound
    # of the module docstring): past the deadline every start is there
    assert e["max_abs_s_after_reaching"] <= eps * (1 + 1e-9)
    assert e["max_abs_s_after_deadline"] <= 11 / 6 * h * (1 + delta) * (1 + 1e-9)
    assert e["converged"] == 12


def test_a_reaching_time_too_small_is_contradicted_by_exactly_the_slow_starts() -> None:
    system = relay("1/2")
    cset = first_order(system, HALF)  # the true bound is 2: s0 = 0.9 > 0 reaches 0 at t = 1.8
    ev = double_check(system, cset, samples=12)
    e = ev.evidence
    deadline = 0.5 * 1.01 + e["step"]
    assert e["reaching_deadline"] == pytest.approx(deadline)
    s0 = sample_set(system, cset, samples=12)[:, 0]
    slow = set(np.flatnonzero(hand_reach(s0, 1.0, 0.5, e["sliding_band"]["V"]) > deadline))
    assert ev.contradicts and slow and {c["index"] for c in e["counterexamples"]} == slow
    assert all(c["reason"].startswith("s not in the sliding band") for c in e["counterexamples"])


def test_a_set_that_is_not_invariant_is_left_when_the_hand_solution_leaves_it() -> None:
    # y' = y: y = y0 e^t leaves y^2 <= 1/4 at t = ln(1/(2|y0|)); nothing in y's equation switches, so the
    # allowance is the rounding term only.
    system = relay(extra=", y\nder y = y")
    s, y = system.states
    cset = first_order(system, sympy.Integer(1), constraints=((y**2, sympy.Rational(1, 4)),),
                       box={s: (-1.0, 1.0), y: (-0.5, 0.5)})
    ev = double_check(system, cset, samples=12)
    e = ev.evidence
    assert e["set_allowance"]["y^2 <= 1/4"] == pytest.approx(0.25e-6)
    y0 = np.abs(sample_set(system, cset, samples=12)[:, 1])
    assert ev.contradicts and e["left_set"] == 12
    for c in e["counterexamples"]:
        assert c["reason"].startswith("leaves the set: y^2 <= 1/4 fails")
        assert c["t"] == pytest.approx(math.log(0.5 / y0[c["index"]]), abs=2 * e["step"])


# --- super-twisting ------------------------------------------------------------------------------------

A1, A2, MU = sympy.Integer(2), sympy.Integer(1), HALF
STA = f"""system sta
parameter alpha1 = {A1}
parameter alpha2 = {A2}
parameter mu = {MU}
state x, v
der x = -alpha1/mu*sqrt(abs(x))*sign(x) + v
der v = -alpha2/(2*mu^2)*sign(x)
"""


def sta_set(system: System, scale: float) -> tuple[CertifiedSet, sympy.Matrix, float]:
    """The unperturbed super-twisting claim on Γ = {V <= k}, k = det(P)/p22 (max |s| = c = 1), with the
    reaching time scale * 2 mu sqrt(lambda_max k); also P_s and lambda_max."""
    x, v = system.states
    P = sympy.Matrix([[(A2 + 1) / A1, -1], [-1, (A1**2 + A2 + 1) / (A1 * A2)]])
    As = sympy.Matrix([[-A1, 1], [-A2, 0]]) / 2
    assert As.T * P + P * As == -sympy.eye(2)  # the closed form solves the Lyapunov equation
    lam = max(float(ev) for ev in P.evalf().eigenvals())
    k = P.det() / P[1, 1]
    V = P[0, 0] * sympy.Abs(x) + 2 * P[0, 1] * MU * v * sympy.sqrt(sympy.Abs(x)) * sympy.sign(x) \
        + P[1, 1] * MU**2 * v**2
    w_max = float(sympy.sqrt(P[0, 0] / P[1, 1]) / MU)  # sqrt(c p11/p22)/mu, c = 1
    T = sympy.Rational(scale * 2 * float(MU) * math.sqrt(lam * float(k))).limit_denominator(10**6)
    claim = SlidingClaim(s=x, w=v, constraints=(), reaching_time=T,
                         control=-A1 / MU * sympy.sqrt(sympy.Abs(x)) * sympy.sign(x) + v, converging=(x,))
    cset = CertifiedSet(V=V, equilibrium={x: 0, v: 0}, level=k, box={x: (-1.0, 1.0), v: (-w_max, w_max)},
                        sliding=claim)
    return cset, P, lam


@pytest.fixture(scope="module")
def sta() -> System:
    return parse(STA, "sta.sys")


def test_super_twisting_reaches_zero_before_the_hand_bound(sta: System) -> None:
    cset, P, lam = sta_set(sta, 1.0)
    ev = double_check(sta, cset, samples=12)
    e = ev.evidence
    assert not ev.contradicts and e["left_set"] == 0 and e["left_band"] == 0 and e["reached"] == 12
    x0 = sample_set(sta, cset, samples=12)
    V0 = [float(cset.V.subs(dict(zip(sta.states, row, strict=True)))) for row in x0]
    assert max(V0) <= float(cset.level) * (1 + 1e-9)
    # each start reaches V = 0 by 2 mu sqrt(lambda_max V(x0)); the band V <= eps is reached earlier
    assert e["max_reaching_time"] <= max(2 * float(MU) * math.sqrt(lam * v) for v in V0)
    # the plots: (s, w) with the set's boundary, s(t), w(t), V(t), control; all admitted by the report
    assert len(ev.plots) == 5 and ev.plots[0]["title"].startswith("s, w: phase plane")
    for k, plot in enumerate(ev.plots):
        ET.fromstring(plot["svg"])
        assert clean_svg(plot["svg"], f"p{k}-") is not None


def test_super_twisting_band_shrinks_as_h_squared_and_h(sta: System) -> None:
    cset, _, _ = sta_set(sta, 1.0)
    coarse = double_check(sta, cset, samples=6, horizon=8.0).evidence  # h = 8e-4
    fine = double_check(sta, cset, samples=6, horizon=4.0).evidence  # h = 4e-4
    assert coarse["step"] == pytest.approx(2 * fine["step"])
    s_ratio = coarse["max_abs_s_after_deadline"] / fine["max_abs_s_after_deadline"]
    w_ratio = coarse["max_abs_w_after_deadline"] / fine["max_abs_w_after_deadline"]
    assert 3 <= s_ratio <= 5 and 1.5 <= w_ratio <= 2.5  # |s| = O(h^2), |w| = O(h)
    band = coarse["sliding_band"]
    assert coarse["max_abs_s_after_deadline"] <= band["abs_s"]
    assert coarse["max_abs_w_after_deadline"] <= band["abs_w"]


def test_super_twisting_reaching_time_too_small_is_contradicted(sta: System) -> None:
    cset, _, _ = sta_set(sta, 0.02)
    ev = double_check(sta, cset, samples=12)
    assert ev.contradicts
    reasons = [c["reason"] for c in ev.evidence["counterexamples"]]
    assert len(reasons) >= 6 and all(r.startswith("s and w not in the sliding band") for r in reasons)


# --- the plant of seed 002 (smc_dynamic.sys and its expected failure) ------------------------------------


def smc_set(system: System) -> CertifiedSet:
    """Theorem 3's Λ by hand: |s| <= 1, the ISS block (z1, om) with P from A^T P + P A = -I (solved
    exactly here) at twice the level 4 lambda_max(P) |PB|^2 c^2 (q = 1), the oscillator e1^2 + e2^2 <= 1;
    |Delta| <= 1/2 + 1/5 on it, so the reaching time c/(rho - delta) = 10/3 for rho = 1."""
    z1, z2, om, e1, e2 = system.states
    A = sympy.Matrix([[-1, -1], [1, -2]])
    p = sympy.symbols("p0:3")
    P = sympy.Matrix([[p[0], p[1]], [p[1], p[2]]])
    P = P.subs(sympy.solve(list(A.T * P + P * A + sympy.eye(2)), p))
    PB = P * sympy.Matrix([1, 0])
    lam = max(P.eigenvals())
    level = sympy.nsimplify(2 * 4 * sympy.ceiling(lam * 1000) / 1000 * (PB.T * PB)[0])
    y = sympy.Matrix([z1, om])
    bounds = [math.sqrt(float(level * P.inv()[i, i])) for i in range(2)]
    s = system.lets["s"].xreplace(system.parameter_values())
    constraints = (((y.T * P * y)[0], level), (e1**2 + e2**2, sympy.Integer(1)))
    claim = SlidingClaim(s=s, w=None, constraints=constraints, reaching_time=sympy.Rational(10, 3),
                         control=-sympy.sign(s), converging=(z1, om))
    reach = 1 + sum(bounds)
    box = {z1: (-bounds[0], bounds[0]), om: (-bounds[1], bounds[1]), z2: (-reach, reach), e1: (-1, 1),
           e2: (-1, 1)}
    return CertifiedSet(V=sympy.Abs(s), equilibrium={x: 0 for x in system.states}, level=sympy.Integer(1),
                        box=box, sliding=claim)


def test_smc_dynamic_claim_holds_and_smc_too_strong_is_contradicted() -> None:
    good = load(SYSTEMS / "smc_dynamic.sys")
    ev = double_check(good, smc_set(good), samples=8)
    assert not ev.contradicts and ev.evidence["reached"] == 8 and ev.evidence["left_set"] == 0
    assert ev.evidence["max_reaching_time"] <= 10 / 3
    assert len(ev.plots) == 3  # s(t), V(t), control: no w at first order
    # rho = 1/2 < sup |Delta| (Delta = e1/2 + sin(z1)/5 + 1/5 reaches 1/2 + 1/5 - sin(z1)/5 > 1/2 at e1 = 1):
    # s cannot stay at 0 once the oscillator pushes harder than rho
    bad = load(SYSTEMS / "expected_failures" / "smc_too_strong.sys")
    ev = double_check(bad, smc_set(bad), samples=8)
    assert ev.contradicts
    assert all("sliding band" in c["reason"] for c in ev.evidence["counterexamples"])


# --- bad input ---------------------------------------------------------------------------------------------


def test_a_sliding_claim_needs_its_parts() -> None:
    system = relay()
    s = system.states[0]
    claim = first_order(system, sympy.Integer(1)).sliding
    with pytest.raises(ValueError, match="a sliding claim needs level"):
        CertifiedSet(V=sympy.Abs(s), equilibrium={s: 0}, box={s: (-1, 1)}, sliding=claim)
    with pytest.raises(ValueError, match="a sliding claim needs a box"):
        CertifiedSet(V=sympy.Abs(s), equilibrium={s: 0}, level=sympy.Integer(1), sliding=claim)
    one = sympy.Integer(1)
    with pytest.raises(ValueError, match="a sublevel claim has no sliding"):
        CertifiedSet(V=sympy.Abs(s), equilibrium={s: 0}, level=one, claim="sublevel", sliding=claim)
    with pytest.raises(ValueError, match="a sliding claim needs sliding"):
        CertifiedSet(V=sympy.Abs(s), equilibrium={s: 0}, level=one, box={s: (-1, 1)}, claim="sliding")


def test_a_sign_of_another_variable_is_refused_in_one_line() -> None:
    system = parse("system two\nstate s, y\nder s = -sign(s)\nder y = -sign(y)\n", "t.sys")
    s, y = system.states
    cset = first_order(system, sympy.Integer(1), box={s: (-1, 1), y: (-1, 1)})
    with pytest.raises(ValueError, match=r"^simulate: the closed loop has sign\(y\), not a sign of the "
                                         r"sliding variable s$"):
        double_check(system, cset, samples=4)


def test_a_V_not_of_the_law_form_is_refused(sta: System) -> None:
    cset, _, _ = sta_set(sta, 1.0)
    x, v = sta.states
    wrong = CertifiedSet(V=cset.V + x**2, equilibrium=cset.equilibrium, level=cset.level, box=cset.box,
                         sliding=cset.sliding)
    with pytest.raises(ValueError, match="V is not p11"):
        double_check(sta, wrong, samples=4)


def test_equal_seeds_give_equal_evidence_and_plots() -> None:
    system, cset, one = relay_campaign("1/2")
    two = double_check(system, cset, samples=12)
    assert {k: v for k, v in one.evidence.items() if k != "seconds"} == \
        {k: v for k, v in two.evidence.items() if k != "seconds"}
    assert [p["svg"] for p in one.plots] == [p["svg"] for p in two.plots]
    assert len(sample_set(system, cset, samples=1)) == 1  # one start, none on the boundary
