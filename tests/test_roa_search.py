"""Searched Lyapunov functions for the region of attraction (``region_of_attraction`` with ``degree``).

The reference is independent of certify: the time-reversed Van der Pol oscillator's region of attraction
is the inside of its unstable limit cycle, computed here by integrating backwards in time with scipy (the
cycle is stable in reverse time) and measured with the shoelace formula. The certified areas are computed
here too, from each proof's V and c alone, by scanning every ray outward for the first sign change of
V − c and refining it with Brent's method.
"""

from __future__ import annotations

import copy
import json
import math
import time
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
import sympy
from helpers import PROOFS, SYSTEMS, assert_rejected, document, run_here
from matplotlib.path import Path as Polygon
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import certify
from certify.generators import roa, roa_search
from certify.kernel import verify_document
from certify.report.basin import annotate

DOC = json.loads((PROOFS / "vanderpol_deg6.cert.json").read_text())
X1, X2 = sympy.symbols("x1 x2")


def vanderpol(t: float, x: np.ndarray) -> list[float]:
    """The system of the file: der x1 = −x2, der x2 = x1 + (x1² − 1)·x2 (written out by hand)."""
    return [-x[1], x[0] + (x[0] ** 2 - 1) * x[1]]


@pytest.fixture(scope="module")
def cycle() -> np.ndarray:
    """One period of the limit cycle, from (1, 1) integrated backwards for 60 time units, as a closed
    polygon (rows (x1, x2))."""
    sol = solve_ivp(vanderpol, (0, -60), [1.0, 1.0], rtol=1e-11, atol=1e-12, dense_output=True)
    t = np.linspace(-40, -60, 200_001)
    x = sol.sol(t)
    up = np.nonzero((x[1][:-1] < 0) & (x[1][1:] >= 0) & (x[0][:-1] < 0))[0]  # x2 crosses 0 upwards, x1 < 0
    return sol.sol(np.linspace(t[up[0]], t[up[1]], 20_001)).T


def shoelace(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * abs(float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1])))


def certificate(name: str) -> dict:
    return next(c for c in DOC["certificates"] if c["name"] == name)


def boundary(name: str, rays: int = 1440) -> np.ndarray:
    """Points of {V = c} on equally spaced rays: the first r with V(r·u) = c, bracketed by a scan."""
    inst = certificate(name)["instantiation"]
    v = sympy.lambdify((X1, X2), sympy.sympify(inst["V"].replace("^", "**")))
    c = float(Fraction(inst["level"]))
    out = []
    for theta in np.linspace(0, 2 * np.pi, rays, endpoint=False):
        u = np.array([np.cos(theta), np.sin(theta)])
        g = lambda r, u=u: v(*(r * u)) - c  # noqa: E731
        r = 0.01
        while g(r) < 0:
            r += 0.01
        out.append(brentq(g, r - 0.01, r, xtol=1e-12) * u)
    return np.array(out)


def area(name: str) -> float:
    points = boundary(name)
    return shoelace(np.vstack([points, points[:1]]))


def test_the_limit_cycle_encloses_the_published_area(cycle):
    # ≈ 13.7 for the Van der Pol limit cycle with μ = 1 (its period ≈ 6.663, checked here too)
    assert abs(shoelace(cycle) - 13.72) < 0.01


def test_every_degree_verifies_and_claims_its_degree():
    verdict = verify_document(DOC)
    assert verdict.verdict == "verified", verdict.to_dict()
    assert [certificate(n)["claims"]["degree"] for n in ("deg2", "deg4", "deg6")] == [2, 4, 6]


def test_areas_grow_with_the_degree_and_degree_6_covers_90_percent_of_the_basin(cycle):
    areas = [area(n) for n in ("deg2", "deg4", "deg6")]
    basin = shoelace(cycle)
    assert areas[0] < areas[1] < areas[2]
    assert areas[2] >= 0.9 * basin, (areas, basin)
    # the quadratic V of the linearization certifies an ellipse of area ≈ 6.5 (systems/vanderpol.sys);
    # searching among quadratics does no worse
    assert areas[0] > 6.4


@pytest.mark.parametrize("name", ["deg2", "deg4", "deg6"])
def test_each_certified_set_lies_inside_the_limit_cycle(cycle, name):
    assert Polygon(cycle).contains_points(boundary(name, 360)).all()


@pytest.mark.parametrize("name", ["deg2", "deg4", "deg6"])
def test_each_certificate_rechecks_from_the_proof_alone_in_under_5_s(name):
    doc = {**DOC, "certificates": [certificate(name)]}
    start = time.perf_counter()
    assert verify_document(doc).verdict == "verified"
    assert time.perf_counter() - start < 5


def test_the_degree_6_level_raised_by_1_percent_is_rejected_at_level_decrease():
    doc = copy.deepcopy({**DOC, "certificates": [certificate("deg6")]})
    cert = doc["certificates"][0]
    raised = str(Fraction(cert["instantiation"]["level"]) * Fraction(101, 100))
    cert["instantiation"]["level"] = cert["claims"]["level"] = raised
    assert_rejected(doc, "level_decrease", "−∇V·f_cl − ε‖x‖² − σ·(c − V)")


@pytest.mark.parametrize(("option", "message"), [
    ("degree = 3", "option degree must be a positive even whole number degree with 2 ≤ degree ≤ 8"),
    ("degree = 100", "option degree must be a positive even whole number degree with 2 ≤ degree ≤ 8"),
    ("V = x1^4 + x2^4 + x1^2 + x2^2, degree = 2", "option degree = 2 is below the degree 4 of the given V"),
])
def test_a_bad_degree_is_one_line_at_its_position_and_exit_2(tmp_path, option, message, capfd):
    text = (SYSTEMS / "vanderpol_deg6.sys").read_text().replace("degree = 2 as deg2", f"{option} as deg2")
    path = tmp_path / "bad.sys"
    path.write_text(text)
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "as deg2" in s)
    proc = run_here(capfd, "check", str(path), "--proofs", str(tmp_path / "p"), "--no-reports", cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr
    assert lines[0].startswith(f"{path}:{line}:") and message in lines[0], lines[0]
    assert not (tmp_path / "p").exists()


def degree_4_request() -> tuple[certify.dsl.System, certify.dsl.CertificateRequest]:
    text = (SYSTEMS / "vanderpol_deg6.sys").read_text()
    system = certify.dsl.parse(text, "vanderpol_deg6")
    return system, next(r for r in system.certificates if r.name == "deg4")


def test_the_search_records_its_history_and_certifies_its_best_iterate():
    system, request = degree_4_request()
    g = roa.generate(system, request)
    search = g.evidence["search"]
    areas = [it["area"] for it in search["iterates"]]
    assert len(areas) >= 3 and areas[search["certified_iterate"]] == max(areas) > 1.5 * areas[0]
    # degree 2's iterates come first; each degree's run grows until it stagnates, and degree 4 starts
    # from degree 2's largest V (sized afresh with a degree-4 σ, to the alternation's 1 % bisection width)
    drops = [i for i in range(1, len(areas) - 1) if areas[i] <= areas[i - 1]]
    assert len(drops) == 1 and areas[drops[0]] >= 0.98 * max(areas[:drops[0]]), areas


def test_iterates_that_do_not_round_fall_back_to_the_warm_start(monkeypatch):
    # every rounded iterate made indefinite (−V): none passes, and the exact quadratic warm start is used
    monkeypatch.setattr(roa, "_rounded", lambda v: {m: -Fraction(x) for m, x in v.items()})
    system, request = degree_4_request()
    g = roa.generate(system, request)
    search = g.evidence["search"]
    assert search["certified_iterate"] == 0 and len(search["failed_iterates"]) == len(search["iterates"]) - 1
    assert g.certificate["claims"]["degree"] == 2
    assert verify_document(document(system, {**g.certificate, "name": "deg4"})).verdict == "verified"


def test_the_report_states_both_areas_and_plots_every_level_set(cycle):
    system = certify.load(str(SYSTEMS / "vanderpol_deg6.sys"))
    certs = [SimpleNamespace(id=c["id"], kind=c["kind"], verdict="verified", instantiation=c["instantiation"],
                             claims=c["claims"]) for c in DOC["certificates"]]
    evidence, plots = annotate(system, certs)  # type: ignore[arg-type]
    for name in ("deg2", "deg4", "deg6"):
        entry = evidence[f"region_of_attraction@origin:{name}"]
        assert abs(entry["certified_area"] - area(name)) < 1e-3
        assert abs(entry["basin_area"] - shoelace(cycle)) < 1e-3
        assert "simulation evidence" in entry["basin_area_method"]
    assert list(plots) == ["region_of_attraction@origin:deg6"]
    svg = plots["region_of_attraction@origin:deg6"][0]["svg"]
    assert svg.count("V of degree") == 3 and "basin boundary (simulated)" in svg


#: Topcu, Packard and Seiler (Automatica 44, 2008), the 3-state example (after Hahn), written out by hand.
HAHN3 = """system hahn3
state x1, x2, x3
der x1 = -x2
der x2 = -x3
der x3 = -915/1000*x1 + (1 - 915/1000*x1^2)*x2 - x3
equilibrium origin: x1 = 0, x2 = 0, x3 = 0
certificate region_of_attraction at origin with degree = 2 as deg2
certificate region_of_attraction at origin with degree = 4 as deg4
"""


def monte_carlo_volume(v_text: str, level: str, half_width: float = 6.0,
                       samples: int = 1_000_000) -> tuple[float, float]:
    """The volume of {V ≤ c} in 3-D and its standard error: uniform points of the cube [−w, w]³ (fixed
    seed), the fraction with V ≤ c times the cube's volume; none may lie near the cube's faces."""
    x = np.random.default_rng(1).uniform(-half_width, half_width, (samples, 3))
    v = sympy.lambdify(sympy.symbols("x1 x2 x3"), sympy.sympify(v_text.replace("^", "**")), "numpy")
    inside = v(*x.T) <= float(Fraction(level))
    assert not (abs(x[inside]) > 0.9 * half_width).any(), "the level set reaches the sampled cube's faces"
    p, cube = inside.mean(), (2 * half_width) ** 3
    return p * cube, math.sqrt(p * (1 - p) / samples) * cube


def test_on_the_3_state_example_degree_4_certifies_no_less_than_degree_2(monkeypatch):
    # two iterations per degree keep it short; degree 4 goes on from degree 2's largest iterate
    monkeypatch.setattr(roa_search, "MAX_ITERATIONS", 2)
    system = certify.dsl.parse(HAHN3, "hahn3")
    certs = {r.name: {**roa.generate(system, r).certificate, "name": r.name} for r in system.certificates}
    assert all(verify_document(document(system, c)).verdict == "verified" for c in certs.values())
    (v2, e2), (v4, e4) = (monte_carlo_volume(c["claims"]["V"], c["claims"]["level"]) for c in certs.values())
    # the linearization's quadratic V sized alone certifies about 0.21 (64 rays); the search far more
    assert v2 > 0.4
    assert v4 >= v2 - 3 * math.hypot(e2, e4), (v2, e2, v4, e4)


class FailingLevels:
    """A stand-in for roa_search.LevelProgram: its Clarabel solves succeed only below ``works_below``,
    its SCS solves always; it records the (backend, level) of every solve."""

    def __init__(self, works_below: float) -> None:
        self.works_below, self.prog, self.asked = works_below, SimpleNamespace(backend="clarabel"), []

    def feasible(self, c: float) -> object | None:
        self.asked.append((self.prog.backend, c))
        return "solution" if self.prog.backend == "scs" or c < self.works_below else None


def test_multipliers_are_backed_off_below_a_failing_supremum_then_taken_from_scs():
    m = roa_search.MARGIN
    program = FailingLevels(works_below=1 - 1.5 * m)  # fails at c·(1 − m), works at c·(1 − m)²
    assert roa_search._level_below(program, 1.0, "scs") == (pytest.approx((1 - m) ** 2), "solution")
    program = FailingLevels(works_below=0.0)
    assert roa_search._level_below(program, 1.0, "scs") == (pytest.approx(1 - m), "solution")
    assert [b for b, _ in program.asked] == ["clarabel"] * roa_search.BACKOFFS + ["scs"]
    assert roa_search._level_below(FailingLevels(works_below=0.0), 1.0, None)[1] is None
