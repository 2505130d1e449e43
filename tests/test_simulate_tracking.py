"""The simulation double-check of a model_following certificate on the nonlinear crane (issue 20), against
independent facts: the kernel-text → sympy converter against hand-written sympy; on the nominal crane the
chains are exact, so the plant follows the model (ξ − ξ* ≈ 0), the model-following input is the linear
model's −K·e^((A−BK)t)·e0 (scipy's expm, a second route) and stays below M, the high-gain start is the hand
value 10·k_1/ε⁴ and its end error the linear chains' ‖e^((A−BK_ε)T)·e0‖; the four vertices with the load
10 m above its set point need a rope length ≤ 0 and are skipped; no counterexample, while a tampered claim
(M halved) gives one; the pipeline's double check runs it and keeps its plots."""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import scipy.linalg
import sympy
from helpers import SYSTEMS

from certify.dsl import from_kernel

EPS = Fraction(2, 5)  # systems/crane.sys: epsilon = 2/5
K1 = Fraction(1, 10)  # the LQR gain's first entry per chain (Q = [1/100, ...], R = 1: k_1 = √(1/100)/1)
VERTICES = 8  # initial_error = [10, 0, 0, 0] per chain: 2³ vertices


@pytest.fixture(scope="module")
def crane() -> tuple[Any, Any]:
    """The crane's system and its model_following TrackingClaim, generated once (a few seconds)."""
    from certify.dsl import load
    from certify.generators import GENERATORS, validate

    system = load(SYSTEMS / "crane.sys")
    validate(system)
    request = next(r for r in system.certificates if r.kind == "model_following")
    generated = GENERATORS["model_following"](system, request)
    assert generated.tracking is not None
    return system, generated.tracking


@pytest.fixture(scope="module")
def evidence(crane: tuple[Any, Any]) -> Any:
    from certify.simulate import tracking_check

    system, claim = crane
    return tracking_check(system, claim, samples=VERTICES + 2)


def _row(sim: Any, plant: str, loop: str) -> dict[str, Any]:
    return next(r for r in sim.evidence["controllers"] if r["plant"] == plant and r["loop"] == loop)


def test_from_kernel_against_hand_sympy() -> None:
    x, y, z = sympy.symbols("x y z")
    names = {"x": x, "y": y, "z": z}
    cases = {
        "-x^2 + 3/4*sin(y)": -x**2 + sympy.Rational(3, 4) * sympy.sin(y),
        "(x - y)/(z*x) - -z": (x - y) / (z * x) + z,
        "2^-1*x - y/2/z": x / 2 - y / (2 * z),
        "sqrt(abs(x))*exp(-pi) + cos(z)^3": sympy.sqrt(sympy.Abs(x)) * sympy.exp(-sympy.pi) + sympy.cos(z)**3,
        "(-1)*(9813/1000*sin(x)^2 + y)/(cos(x)*cos(z))":
            -(sympy.Rational(9813, 1000) * sympy.sin(x)**2 + y) / (sympy.cos(x) * sympy.cos(z)),
        "sign(x - 1)*tan(y) + log(z)": sympy.sign(x - 1) * sympy.tan(y) + sympy.log(z),
    }
    for text, hand in cases.items():
        assert sympy.simplify(from_kernel(text, names) - hand) == 0, text
    with pytest.raises(ValueError, match="unknown name 'w'"):
        from_kernel("x + w", names)


def test_claim_is_the_crane_extended(crane: tuple[Any, Any]) -> None:
    _, claim = crane
    assert [s.name for s in claim.states][-2:] == ["nu", "dnu"] and len(claim.states) == 12
    assert [u.name for u in claim.inputs] == ["u1", "u2", "w3"]
    assert claim.set_point == (0,) * 8 + (-5, 0, 0, 0)  # the load 5 m below the trolley
    assert claim.mismatch == {"g0": sympy.Rational(9813, 1000) * sympy.Rational(102, 100)}
    assert claim.peak_high_gain_start == (sympy.Rational(625, 16),) * 3


def test_nominal_crane_follows_the_model(crane: tuple[Any, Any], evidence: Any) -> None:
    system, claim = crane
    sim = evidence.evidence
    assert not evidence.contradicts and sim["counterexamples"] == []
    # the vertices with e_3(0) = +10 put the load 5 m above the trolley: l = −5 solves ξ(x) = ξ_set + e0
    vertex_skips = [w for w in sim["warnings"] if "skipped" in w and "has l of the other sign" in w]
    assert len(vertex_skips) >= VERTICES // 2
    mf = _row(evidence, "nominal", "model_following")
    assert mf["runs"] == sim["samples"] > 0
    assert mf["max_loop_error"] < 1e-6  # the chains are exact: the plant stays on the model
    assert all(v <= m for v, m in zip(mf["max_abs_v"], claim.peak_model_following, strict=True))
    # the model's input −K·e^((A−BK)t)·e0 from a vertex |e0| = 10 per chain, by scipy's expm
    k = np.array([float(x) for x in claim.gain[0][:4]])
    a = np.diag(np.ones(3), 1)
    a[3] -= k
    ts = np.linspace(0.0, sim["horizon"], 2001)
    model = max(abs(k @ scipy.linalg.expm(a * t) @ np.array([10.0, 0, 0, 0])) for t in ts)
    assert mf["max_abs_v"] == pytest.approx([model] * 3, rel=1e-6)


def test_nominal_high_gain_starts_at_h(crane: tuple[Any, Any], evidence: Any) -> None:
    _, claim = crane
    hand = float(10 * K1 / EPS**4)
    assert hand == 39.0625
    sim = evidence.evidence
    assert sim["high_gain_start_at_vertices"] == pytest.approx([hand] * 3, rel=1e-9)
    hg = _row(evidence, "nominal", "high_gain")
    assert hg["max_abs_v"] == pytest.approx([hand] * 3, rel=1e-9)  # the peak is the start
    assert all(v <= h for v, h in zip(hg["max_abs_v"], claim.peak_high_gain, strict=True))
    # the linear chains under K_ε from a vertex: ‖e^((A−BK_ε)T)·e0‖ over three equal chains
    k_eps = np.array([float(x) for x in claim.high_gain[0][:4]])
    a = np.diag(np.ones(3), 1)
    a[3] -= k_eps
    end = np.sqrt(3) * np.linalg.norm(scipy.linalg.expm(a * sim["horizon"]) @ np.array([10.0, 0, 0, 0]))
    assert hg["max_end_tracking_error"] == pytest.approx(end, rel=1e-3, abs=1e-7)


def test_mismatch_is_observed_only(evidence: Any) -> None:
    mf = _row(evidence, "mismatch", "model_following")
    assert 1e-4 < mf["max_loop_error"]  # 2 % more gravity: the plant leaves the model, without a verdict
    hg = _row(evidence, "mismatch", "high_gain")
    assert hg["max_input_energy"] > 10 * mf["max_input_energy"]  # the peaking metric


def test_halved_peak_is_a_counterexample(crane: tuple[Any, Any]) -> None:
    from certify.simulate import tracking_check

    system, claim = crane
    halved = tuple(m / 2 for m in claim.peak_model_following)
    tampered = dataclasses.replace(claim, peak_model_following=halved)
    sim = tracking_check(system, tampered, samples=1)
    assert sim.contradicts
    assert "M_1" in sim.evidence["counterexamples"][0]["reason"]


def test_deterministic_and_drawn(crane: tuple[Any, Any], evidence: Any) -> None:
    from certify.simulate import tracking_check

    system, claim = crane
    again = tracking_check(system, claim, samples=VERTICES + 2)
    assert {k: v for k, v in again.evidence.items() if k != "seconds"} == \
        {k: v for k, v in evidence.evidence.items() if k != "seconds"}
    titles = [p["title"] for p in evidence.plots]
    assert len(titles) == 2 and "peaking" in titles[0] and "envelope" in titles[1]
    assert all(p["svg"].startswith("<?xml") for p in evidence.plots)


def test_pipeline_double_check(crane: tuple[Any, Any]) -> None:
    from certify.generators.base import Generated
    from certify.pipeline import _double_check
    from certify.results import VERIFIED, CertificateResult

    system, claim = crane

    def result() -> CertificateResult:
        return CertificateResult(id="model_following@hanging", kind="model_following", theorem="",
                                 citation="", verdict=VERIFIED, claims={}, obligations=[], instantiation={},
                                 evidence={})

    off = result()
    _double_check(system, Generated({}, tracking=claim), off, 0)
    assert off.evidence["simulation"] == {"skipped": "simulation turned off (samples = 0)"}
    on = result()
    _double_check(system, Generated({"id": "model_following@hanging"}, tracking=claim), on, 1)
    # the set point's two plots, then one per track of the unnamed certificate (the nominal five)
    assert on.evidence["simulation"]["claim"] == "model_following" and len(on.plots) == 2 + 5
    assert [k for k in on.evidence["simulation"] if k.startswith("track ")] == [
        "track set_point", "track polynomial", "track circle_run", "track figure_eight",
        "track figure_eight_3d"]
    assert not on.contradicted


@pytest.mark.parametrize(("start", "sign", "crosses"), [(1.0, 1.0, True), (-1.0, -1.0, False)])
def test_steps_stop_where_a_guard_changes_sign(start: float, sign: float, crosses: bool) -> None:
    """ẋ = −1 from x(0) = 1 crosses the guard x = 0 at t = 1 (hand solution x = 1 − t): the run stops in
    the step that contains t = 1 and names the guard; from x(0) = −1 (guard negative at the start, as at
    its equilibrium) x only moves away from 0, and the run reaches the horizon."""
    from types import SimpleNamespace

    from certify.simulate.tracking import steps

    model = SimpleNamespace(n=1, guards=lambda x: [x], guard_sign=np.array([sign]), guard_text=["x"])
    times, pieces, note = steps(model, lambda t, y: -np.ones(1), np.array([start]), 2.0)  # type: ignore[arg-type]
    assert len(pieces) == len(times) - 1
    if crosses:
        assert note.startswith("left the law's domain (x changed sign) in (")
        t_old, t_new = (float(s) for s in note.split("in (")[-1].rstrip("]").split(", "))
        assert t_old < 1.0 <= t_new and times[-1] == pytest.approx(t_old, rel=1e-5)  # printed to 6 digits
    else:
        assert note == "" and times[-1] == 2.0
