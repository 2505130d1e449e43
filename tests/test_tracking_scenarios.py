"""Reference trajectories and tracked scenarios (``reference`` and ``track`` lines, certify.simulate.tracks).

Facts asserted, each known without the code: on chains that are exact (double integrators, y'' = u), the
model-following loop started at the plant's state has ξ ≡ ξ* (loop error 0 up to the integration), the
model started on the reference gives the high-gain loop exactly (ξ* ≡ ξ_d), and the high-gain loop's
error decays like the certified envelope, which it can only do with the reference's derivatives right
(checked against the closed form of a circle's); on the crane, every controller's loop error stays under
the certificate's bound and high gain's input peaks above model following's.
"""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy
from helpers import PLANAR_CHAINS, run_here

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import GENERATORS
from certify.simulate import tracks

ROOT = Path(__file__).resolve().parent.parent

PLANAR = PLANAR_CHAINS + """reference circle: y = [2*cos(t/4), 2*sin(t/4)]
track round: follow circle from q1 = 1, v1 = 0, q2 = -1, v2 = 0 for 12 watching v1
"""


@pytest.fixture(scope="module")
def planar():
    system = parse(PLANAR, "planar.sys")
    claim = GENERATORS["model_following"](system, system.certificates[0]).tracking
    return system, claim, tracks.track_check(system, claim, system.tracks[0])


def test_reference_and_track_are_parsed():
    system = parse(PLANAR, "planar.sys")
    ref = system.references["circle"]
    assert ref.output == "y" and ref.components == ("y1", "y2")
    (track,) = system.tracks
    assert (track.reference, track.certificate, track.watching) == ("circle", "model_following@rest", ("v1",))
    assert "circle" not in str(system.canonical())  # simulation only: no proof depends on it


def test_circle_derivatives_match_the_closed_form(planar):
    system, claim, _ = planar
    tr = tracks._setup(system, claim, system.tracks[0])
    for t in (0.0, 1.3, 7.0):
        xi_d, top = tracks._reference(tr, t)
        w = 1 / 4
        np.testing.assert_allclose(xi_d, [2 * np.cos(w * t), -2 * w * np.sin(w * t),
                                          2 * np.sin(w * t), 2 * w * np.cos(w * t)], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(top, [-2 * w * w * np.cos(w * t), -2 * w * w * np.sin(w * t)], rtol=1e-12)


def test_exact_chains_model_at_the_plant_has_no_loop_error(planar):
    _, _, found = planar
    rows = {r["controller"]: r for r in found["rows"]}
    plant, desired, high = (rows[tracks.CONTROLLERS[k]] for k in ("mfc_plant", "mfc_desired", "high_gain"))
    assert plant["max loop error ‖e‖"] < 1e-6  # ξ − ξ* starts at 0 and obeys ė = (A − BK_ε)e
    # the model on the reference is the reference: the same loop as high gain
    for key in ("max ‖y − y_d‖", "final ‖y − y_d‖", "∫‖u‖² dt", "max loop error ‖e‖"):
        assert desired[key] == pytest.approx(high[key], rel=1e-5, abs=1e-7)
    # the start is ‖(1, -1) − (2, 0)‖ = √2 from the reference; high gain's error decays (only with the
    # right feedforward y_d'' does it reach 0)
    assert high["max ‖y − y_d‖"] >= np.sqrt(2) * (1 - 1e-6)
    assert high["final ‖y − y_d‖"] < 1e-3
    assert all(r["inside the bound"] == "yes" and r["hypothesis on Δ"] == "Δ = 0 (nominal plant)"
               for r in found["rows"])
    assert found["counterexamples"] == [] and found["plot"]["svg"].startswith("<?xml")


def test_an_error_above_a_tampered_bound_is_a_counterexample(planar):
    # κ = 1/1000 is no bound of the planar loops (‖e(0)‖ = √2 > κ·‖D⁻¹e(0)‖ for ε = 1/2): both loops that
    # start with an error cross it at once; the model at the plant's state starts at 0 and stays (r = 0)
    system, claim, _ = planar
    found = tracks.track_check(system, dataclasses.replace(claim, overshoot=sympy.Rational(1, 1000)),
                               system.tracks[0])
    crossed = {c["reason"].split(":")[0] for c in found["counterexamples"]}
    assert crossed == {"track round, MFC, model on reference", "track round, high gain"}
    assert all(c["t"] == 0.0 and "above the certified bound" in c["reason"] for c in found["counterexamples"])


def test_a_disturbance_on_the_chains_input_is_measured_as_matched():
    # y'' = u + d: Δ = d exactly, in the range of B; |d| ≤ 1/10 ≤ δ = 1/5
    text = PLANAR.replace("delta = 0", "delta = 1/5").replace(
        "watching v1", "with disturbance u1 = 1/10*sin(3*t)")
    system = parse(text, "planar.sys")
    claim = GENERATORS["model_following"](system, system.certificates[0]).tracking
    found = tracks.track_check(system, claim, system.tracks[0])
    for row in found["rows"]:
        assert row["hypothesis on Δ"].startswith("held: max ‖Δ‖ = 0.1 ")
        assert row["inside the bound"] == "yes"
    assert found["counterexamples"] == []


@pytest.fixture(scope="module")
def crane():
    from certify.dsl import load

    system = load(ROOT / "systems" / "crane.sys")
    out = {}
    for request in (r for r in system.certificates if r.kind == "model_following"):
        claim = GENERATORS["model_following"](system, request).tracking
        name = "model_following@hanging" + (f":{request.name}" if request.name else "")
        for track in (t for t in system.tracks if t.certificate == name):
            out[track.name] = tracks.track_check(system, claim, track)
    return system, out


def test_crane_scenarios_stay_inside_the_certified_bound_and_high_gain_peaks(crane):
    system, found = crane
    assert set(found) == {"set_point", "polynomial", "circle_run", "figure_eight", "figure_eight_3d",
                          "gravity_off", "pushed"}
    for name, result in found.items():
        rows = {r["controller"]: r for r in result["rows"]}
        assert result["counterexamples"] == [], name
        assert result["collisions"] == [], name  # every run clears the floor and the wall (every obstacle)
        for row in rows.values():
            assert row["max ‖e‖/(bound + tol.)"] <= 1 and row["inside the bound"] == "yes", (name, row)
            assert row["stopped"] == "", (name, row)
        plant, high = rows[tracks.CONTROLLERS["mfc_plant"]], rows[tracks.CONTROLLERS["high_gain"]]
        assert max(high["max |u_j|"]) > 3 * max(plant["max |u_j|"]), name  # peaking
        nominal = next(t for t in system.tracks if t.name == name)
        if not nominal.mismatch and not nominal.disturbance:
            assert plant["max loop error ‖e‖"] < 1e-6, name


#: ‖D⁻¹(ξ(x0) − ξ_d(0))‖ by hand, D = diag(ε³, ε², ε, 1) per chain at ε = 2/5, from the hanging state
#: (ξ(x0) = (0, 0, 0, 0; 0, 0, 0, 0; −5, 0, 0, 0)): the set point (2, 1, −4) is off by (2, 1, 1) in
#: position; the circle 2·(cos, sin)(t/2) starts at ξ_d(0) = (2, 0, −1/2, 0; 0, 1, 0, −1/4; −5, 0, 0, 0).
SCALED_START = {"set_point": np.sqrt(6) / 0.4 ** 3,
                "circle_run": np.hypot.reduce([2 / 0.4 ** 3, 0.5 / 0.4, 1 / 0.4 ** 2, 0.25])}


def test_crane_loop_errors_under_the_bound_from_the_proof(crane):
    # κ, σ, r as the kernel verified them (proofs/crane.cert.json); the envelope decreases, so an error
    # below its value at the horizon T is below it at every time
    system, found = crane
    proof = json.loads((ROOT / "proofs" / "crane.cert.json").read_text())
    (claims,) = [c["claims"] for c in proof["certificates"] if c["kind"] == "model_following"
                 and c["name"] is None]
    kappa, sigma, r = (float(Fraction(claims[k])) for k in ("overshoot", "decay_rate", "ultimate_bound"))
    assert r == 0
    for name, scaled in SCALED_START.items():
        horizon = float(next(t for t in system.tracks if t.name == name).horizon)
        rows = {row["controller"]: row for row in found[name]["rows"]}
        for loop in ("mfc_desired", "high_gain"):
            row = rows[tracks.CONTROLLERS[loop]]
            assert row["bound at t = 0"] == pytest.approx(kappa * scaled, rel=1e-5)
            assert row["max loop error ‖e‖"] <= kappa * np.exp(-sigma * horizon) * scaled + r
        assert rows[tracks.CONTROLLERS["mfc_plant"]]["max loop error ‖e‖"] <= r + 1e-6  # e(0) = 0


def test_crane_push_is_observed_not_certified(crane):
    _, found = crane
    for row in found["pushed"]["rows"]:
        # ψ reads the commanded inputs: the push is no mismatch the certificate bounds, δ = L = 0
        assert row["hypothesis on Δ"].startswith("did not hold"), row


def _mismatch_bound() -> tuple[float, float, float, dict]:
    """κ, σ and r of the mfc_mismatch certificate recomputed from its constants in the proof (not read from
    its claims): with L = 0, σ = λ/ε; r = γ/(σ·s); κ, checked here to be ≥ √(p_max/s²)."""
    proof = json.loads((ROOT / "proofs" / "crane.cert.json").read_text())
    (cert,) = [c for c in proof["certificates"] if c["name"] == "mfc_mismatch"]
    inst = cert["instantiation"]
    c = {k: Fraction(v) for k, v in inst["constants"].items()}
    m = {k: Fraction(inst["mismatch"][k]) for k in ("gamma", "sqrt_p_e")}
    assert Fraction(inst["perturbation"]["lipschitz"]) == 0 == Fraction(inst["perturbation"]["delta"])
    sigma = c["lambda"] / Fraction(inst["epsilon"])
    r = m["gamma"] / (sigma * m["sqrt_p_e"])
    kappa = Fraction(inst["overshoot"])
    assert kappa ** 2 * m["sqrt_p_e"] ** 2 >= c["p_max"]
    assert (Fraction(cert["claims"]["decay_rate"]), Fraction(cert["claims"]["ultimate_bound"])) == (sigma, r)
    return float(kappa), float(sigma), float(r), inst["mismatch"]


def test_crane_gravity_mismatch_stays_inside_its_certified_bound(crane):
    # must-show 4: under the plant's 3 % higher gravity, the model-following loop's error (ξ − ξ*, from 0)
    # stays below r, and high gain's (from the circle's start, SCALED_START) below its envelope; the
    # certificate covers the run because the state stayed in X, checked here too from the run's own numbers
    system, found = crane
    kappa, sigma, r, block = _mismatch_bound()
    assert 0.5 < r < 1  # a meaningful bound on the load: under a metre (the loop error is ≥ ‖y − y*‖)
    rows = {row["controller"]: row for row in found["gravity_off"]["rows"]}
    for row in rows.values():
        assert row["hypothesis on Δ"].startswith("held: the certified mismatch"), row
        assert row["inside the bound"] == "yes" and row["max |alpha|"] < 0.1 and row["max |beta|"] < 0.1
    plant, high = rows[tracks.CONTROLLERS["mfc_plant"]], rows[tracks.CONTROLLERS["high_gain"]]
    assert plant["bound at t = 0"] == pytest.approx(r, rel=1e-5)
    assert 0 < plant["max loop error ‖e‖"] <= r
    assert high["bound at t = 0"] == pytest.approx(kappa * SCALED_START["circle_run"] + r, rel=1e-5)
    assert high["max loop error ‖e‖"] <= kappa * SCALED_START["circle_run"] + r
    assert max(high["max |u_j|"]) > 3 * max(plant["max |u_j|"])  # and high gain peaks
    # the report's table sets the loops side by side: each metric a row, a column per controller
    table = {row["metric"]: row for row in found["gravity_off"]["table"]}
    assert set(table["max loop error ‖e‖"]) == {"metric", *tracks.CONTROLLERS.values()}
    assert table["max loop error ‖e‖"][tracks.CONTROLLERS["high_gain"]] == high["max loop error ‖e‖"]
    region = block["region"]
    assert float(Fraction(region["alpha"][1])) == 0.1 and block["parameter"] == "g0"
    assert Fraction(block["actual"]) == Fraction(10107, 1000)


def test_crane_mismatch_deltas_along_the_run_are_below_the_kernel_bounds(crane):
    # a second method for the kernel's bounds m: Δ = ∂ξ/∂x·(f_plant − f) by a central difference of the
    # chart along the simulated run (tracks._perturbation's ρ), per coordinate, below m_c
    system, _ = crane
    request = next(r for r in system.certificates if r.name == "mfc_mismatch")
    claim = GENERATORS["model_following"](system, request).tracking
    tr = tracks._setup(system, claim, next(t for t in system.tracks if t.name == "gravity_off"))
    run = tracks._integrate(tr, "mfc_plant")
    law = np.array([tr.model.law(*run.x[:, k], *run.v[:, k]) for k in range(run.t.size)], dtype=float).T
    step = 1e-6
    W = np.array([np.subtract(tr.plant(run.t[k], *run.x[:, k], *law[:, k]),
                              tr.model.plants["nominal"](*run.x[:, k], *law[:, k]))
                  for k in range(run.t.size)]).T
    rho = (tr.model.chart_grid(run.x + step * W) - tr.model.chart_grid(run.x - step * W)) / (2 * step)
    _, _, _, block = _mismatch_bound()
    m = np.array([float(Fraction(x)) for x in block["bounds"]])
    assert np.all(np.max(np.abs(rho), axis=1) <= m + 1e-9)
    assert np.max(np.abs(rho[1])) > 0.2 * m[1]  # the lower rows are perturbed, and m is not vacuous


def _error(text: str) -> InputError:
    with pytest.raises(InputError) as info:
        parse(text, "bad.sys")
    return info.value


CERTIFICATE = ("certificate model_following at rest with Q = [1, 1], R = 1, epsilon = 1/2, delta = 0, "
               "lipschitz = 1/100,\n    initial_error = [1, 0]")
#: case: (text replaced, by, message, line, column); PLANAR's reference is line 12, its track line 13.
BAD = {
    "unknown reference": ("follow circle", "follow circl",
                          "unknown reference 'circl'; did you mean 'circle'?", 13, 21),
    "wrong dimension": ("2*sin(t/4)]", "2*sin(t/4), 0]", "must be a vector of 2 components", 12, 23),
    "t outside a reference": ("der v2 = u2", "der v2 = u2 + t",
                              "'t' is the time of a reference trajectory", 7, 15),
    "no certificate": (CERTIFICATE, "certificate kalman at rest\n# none",
                       "needs a 'certificate model_following' line above it", 13, 7),
    "unknown certificate": ("follow circle", "follow circle using mfc",
                            "no model_following certificate named 'mfc'", 13, 34),
    "state in a reference": ("2*cos(t/4),", "2*cos(t/4)*q1,", "may use only parameters", 12, 35),
    "unknown output": ("circle: y =", "circle: z =", "unknown output 'z'", 12, 19),
    "t declared": ("system planar\n", "system planar\nparameter t = 1\n",
                   "the file declares 't' as a parameter at line 2: rename it", 13, 11),
    "disturbance of a state": ("watching v1", "with disturbance q1 = sin(t)", "'q1' is a state, not an input",
                               13, 89),
    "mismatch of a state": ("watching v1", "with mismatch q1 = 2", "'q1' is a state, not a parameter", 13,
                            86),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_dsl_errors_name_the_place(case):
    old, new, message, line, column = BAD[case]
    assert old in PLANAR
    exc = _error(PLANAR.replace(old, new))
    assert message in exc.message and (exc.line, exc.column) == (line, column), (exc.message, exc.line,
                                                                                   exc.column)


def test_cli_bad_track_is_one_line_exit_2(tmp_path, capfd):
    (tmp_path / "bad.sys").write_text(PLANAR.replace("follow circle", "follow square"))
    proc = run_here(capfd, "check", "bad.sys", "--no-reports", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("bad.sys:13:21: unknown reference 'square' (declare it with "
                                   "'reference NAME: y = ...' first)")
