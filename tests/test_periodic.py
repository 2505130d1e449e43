"""Angles (``angle x``): the declaration and its canonical form, its errors, the kernel's syntactic
periodicity check and the mean-value step along the circle of the ``singular_perturbation_lyapunov`` kind,
and seed 001's Table 1 rows with θ1 an angle against an independent numpy recomputation of (37) and (39)."""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np
import pytest
from flint import fmpq
from helpers import ROOT, failing, run_here, tamper
from helpers import singular_system as system

from certify.dsl.parser import parse
from certify.errors import InputError
from certify.kernel import Undecidable, composite
from certify.kernel.covers import periodic
from certify.kernel.expr import parse_expression
from certify.kernel.schema import read_system, system_hash
from certify.reproduce import reproduce_all

ARM = (ROOT / "systems" / "arm_ik.sys").read_text(encoding="utf-8")
TOY = """system toy
state x
perturbation eps
fast z
angle z
der x = -x + sin(z - x)
der z = -sin(z - x)
equilibrium origin: x = 0, z = 0
"""


def test_angle_declaration_is_canonical_and_hashed():
    toy = parse(TOY, "toy.sys")
    assert toy.canonical()["angles"] == ["z"]
    plain = parse(TOY.replace("angle z\n", ""), "toy.sys").canonical()
    assert "angles" not in plain  # a system without angles keeps its old canonical form and hash
    assert system_hash(toy.canonical()) != system_hash(plain)
    assert read_system(toy.canonical()).angles == ("z",)


@pytest.mark.parametrize(("line", "message"), [
    ("angle w", "toy.sys:5:7: unknown state 'w'"),
    ("angle z, z", "toy.sys:5:10: 'z' is declared an angle twice"),
    ("angle eps", "toy.sys:5:7: 'eps' is the perturbation, not a state"),
])
def test_angle_errors_name_the_place(line, message):
    with pytest.raises(InputError) as e:
        parse(TOY.replace("angle z", line), "toy.sys")
    assert str(e.value).startswith(message), str(e.value)


def test_kernel_schema_rejects_angles_out_of_order_or_not_states():
    canonical = parse(TOY, "toy.sys").canonical()
    for bad in (["w"], ["z", "x"], []):
        with pytest.raises(Exception, match="angles"):
            read_system({**canonical, "angles": bad})


@pytest.mark.parametrize(("text", "expected"), [
    ("sin(z)", True), ("cos(x - 2*z) + x^2", True), ("sin(z + x)*cos(-z)", True), ("x", True),
    ("sin(3*z - x)/(2 + cos(z))", True), ("exp(sin(z))", True),
    ("z", False), ("sin(z/2)", False), ("sin(z)*z", False), ("sin(z^2)", False), ("tan(z)", False),
    ("sin(pi*z)", False), ("(z - 1)*cos(z)", False), ("sin(x*z)", False),
])
def test_syntactic_periodicity(text, expected):
    # the hand classification: sin, cos of z times an integer plus terms free of z are 2π-periodic; z/2, πz,
    # xz, z² change by other amounts, and tan's period is π (accepted nowhere: the check is conservative)
    assert periodic(parse_expression(text), "z") is expected


def test_the_arm_with_its_estimate_an_angle_exits_2_naming_the_rate(tmp_path, capfd):
    (tmp_path / "plants").mkdir()
    plant = ROOT / "systems" / "plants" / "two_link_arm.plant"
    (tmp_path / "plants" / plant.name).write_text(plant.read_text(encoding="utf-8"), encoding="utf-8")
    text = ARM.replace("fast theta1h, theta2h, theta3h, theta4h\n",
                       "fast theta1h, theta2h, theta3h, theta4h\nangle theta1, theta1h\n")
    (tmp_path / "arm.sys").write_text(text, encoding="utf-8")
    proc = run_here(capfd, "check", "arm.sys", "--no-reports", "--no-cache", "--samples", "0", "--workers",
                    "1", cwd=tmp_path)
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("certificate "
                                                                             "singular_perturbation_lyapunov"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith(f"arm.sys:{line}:13: the rate of theta2 is not 2π-periodic in theta1h")


def _toy_doc(angles: bool, rate: str = "-x + sin(z - x)") -> dict:
    sys = system(["x", "z"], ["z"], [rate, "-sin(z - x)"],
                 equilibria=[{"name": "origin", "state": [["x", "0"], ["z", "0"]], "input": []}])
    sys = {**sys, "regions": [{"name": "box", "bounds": [["x", "-1", "1"], ["z", "-4", "4"]]}]}
    sys = {**sys, "angles": ["z"]} if angles else sys
    inst = {"equilibrium": "origin", "region": "box", "error": ["sin(z - x)"], "manifold": ["x"],
            "P": [["1"]], "F": [["-1"]], "R": "mean_value", "S": "mean_value",
            "constants": {"alpha1": "1", "alpha2": "1", "beta1": "4", "beta2": "4", "gamma": "4"},
            "weight": "1/2", "level": "1/100", "cover": "bounds", "faces": ["above", "above"]}
    theorem = {"name": "Singular perturbation theorem with a composite Lyapunov function",
               "citation": "Khalil, Nonlinear Systems, Theorem 11.3"}
    cert = {"id": "singular_perturbation_lyapunov@origin", "kind": "singular_perturbation_lyapunov",
            "name": None, "theorem": theorem,
            "instantiation": inst,
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in composite.ORDER],
            # p* = β1/(β1 + β2), ε* = α1α2/(α1γ + β1β2) = 1/20, and ε_d at d = 1/2: k = 2, 1/(4 + 4·4) = 1/20
            "claims": {**inst["constants"], "p_star": "1/2", "eps_star": "1/20", "eps_d": "1/20",
                       "weight": "1/2", "level": "1/100"}}
    return {"system": sys, "certificates": [cert]}


def _leaf(doc: dict, box: list[tuple[Fraction, Fraction]]) -> dict:
    st = composite.instantiate(doc["certificates"][0], read_system(doc["system"]), "certificate")
    return composite.leaf_matrices(st, [(fmpq(lo.numerator, lo.denominator),
                                         fmpq(hi.numerator, hi.denominator)) for lo, hi in box])


def test_the_mean_value_step_runs_along_the_circle_only_for_an_angle():
    # x near −3, z near 3.2: z − x ≈ 6.2 ≈ 2π − 0.08. On the line the hull of Z ∪ h(X) = [−3.01, 3.21] holds
    # points where ∂q/∂z = cos(z − x) = 0, so Q̄ may be singular; on the circle z − 2π ≈ −3.08 is 0.08 from
    # h(x) = x, cos ≈ 1 there, and S = ∇_z q·Ḡ·Q̄⁻¹ = −cos² / cos ≈ −1, so −(S + Sᵀ) ≈ 2 (by hand).
    box = [(Fraction(-301, 100), Fraction(-3)), (Fraction(32, 10), Fraction(321, 100))]
    with pytest.raises(Undecidable, match="singular"):
        _leaf(_toy_doc(False), box)
    mats = _leaf(_toy_doc(True), box)
    a2 = mats["alpha2"]
    lo, hi = float(a2[0, 0].lower()), float(a2[0, 0].upper())
    assert 1.9 < lo <= hi < 2.01, (lo, hi)


def test_a_declared_angle_the_rates_are_not_periodic_in_is_rejected_by_name():
    # (z − x)³ vanishes on the manifold z = x, so the identities hold, but it is not periodic in z
    doc = _toy_doc(True, rate="-x + sin(z - x) + (z - x)^3")
    doc = tamper({"format": "certify-certificate", "version": 2, "source": None,
                  "system_hash": system_hash(doc["system"]), **doc}, lambda d: None)
    _, bad = failing(doc)
    first = next(o for o in bad if o.verdict == "rejected")
    assert first.name == "constants"
    assert "the rate of x is not 2π-periodic in the angle z" in first.detail, first.detail


# Seed 001, Example 2: A(θ) of (51) with l1 = l2 = 1, and the regions of Table 1 (transcribed here).
REGIONS = {"region 1": (0.5, 0.3 * math.pi, 0.7 * math.pi, "0.1532493"),
           "region 2": (1.0, 0.2 * math.pi, 0.8 * math.pi, "0.0237532")}


def _a(t: np.ndarray) -> np.ndarray:
    t1, t2, t3, t4 = t
    return np.array([np.cos(t1) + np.cos(t1 + t3), -t2 * np.sin(t1) - (t2 + t4) * np.sin(t1 + t3),
                     np.sin(t1) + np.sin(t1 + t3), t2 * np.cos(t1) + (t2 + t4) * np.cos(t1 + t3)])


def _ratio(t: np.ndarray, th: np.ndarray) -> np.ndarray:
    """(37)'s 2|A(θ̂) − A(θ)|²/|θ̂ − θ|² with θ̂1 − θ1 on the circle."""
    d = th - t
    d[0] = (d[0] + np.pi) % (2 * np.pi) - np.pi
    return 2 * ((_a(th) - _a(t)) ** 2).sum(0) / (d**2).sum(0)


@functools.cache
def _rows() -> list[dict]:
    return [r for r in reproduce_all() if r["source"].startswith("seed 001, Example 2, Table 1")]


def _row(source: str, quantity: str) -> dict:
    return next(r for r in _rows() if r["source"].startswith(f"seed 001, Example 2, Table 1, {source}:")
                and r["quantity"].startswith(quantity))


@pytest.mark.parametrize("region", ["region 1", "region 2"])
def test_alpha2_on_the_circle_against_dense_sampling(region):
    r, lo3, hi3, published = REGIONS[region]
    rng = np.random.default_rng(7)
    # the local limit: 2σ²_min of a central-difference ∇A on a dense grid of (θ2, θ3, θ4) (θ1 = 0: A turns
    # with θ1, so σ(∇A) does not depend on it)
    axis = np.linspace(-r, r, 9)
    grid = [(a, b, c) for a in axis for b in np.linspace(lo3, hi3, 9) for c in axis]
    h = 1e-6

    def local(p: tuple[float, float, float]) -> float:
        t = np.array([0.0, p[0], p[1], p[2]])
        j = np.stack([(_a(t + h * e) - _a(t - h * e)) / (2 * h) for e in np.eye(4)], 1)
        return 2 * np.linalg.svd(j, compute_uv=False)[-1] ** 2
    values = [local(p) for p in grid]
    corner = local((-r, lo3, -r))
    assert min(values) == pytest.approx(corner, rel=1e-9)
    # pairs apart on the circle (θ1, θ̂1 anywhere in (−π, π), including across ±π) never go below the corner
    n = 400_000
    box = np.array([[-np.pi, np.pi], [-r, r], [lo3, hi3], [-r, r]])
    t = rng.uniform(box[:, 0:1], box[:, 1:2], (4, n))
    th = rng.uniform(box[:, 0:1], box[:, 1:2], (4, n))
    assert _ratio(t, th).min() > corner
    row = _row(region, "α2 with θ1 an angle")
    lo, hi = (float(x) for x in row["recomputed"].split("[")[1].split("]")[0].split(","))
    assert lo <= corner <= hi + 1e-9 and hi - lo < 1e-8
    # the printed value: region 1 rounds the corner's value, region 2 truncates it
    rounded = f"{corner:.7f}"
    assert (row["verdict"] == "reproduced") == (rounded == published)
    if region == "region 2":
        assert rounded != published and f"{math.floor(corner * 1e7) / 1e7:.7f}" == published
        assert "truncated, not rounded" in row["note"]


@pytest.mark.parametrize("region", ["region 1", "region 2"])
def test_beta1_on_the_circle_by_hand(region):
    # at θ = (−π + δ, 0, π/2, 0), θ̂ = (π − δ, 0, π/2, 0), rates 0 and θ̂3 = θ3: H(θ̂) = H(θ), and the
    # computed-torque law gives θ'' − θ''|_(θ̂ = θ) = (k1(θ̂1 − θ1), 0) + H⁻¹(G(θ̂) − G(θ)). G1 differs by
    # g·m2·lc2·(cos(3π/2 − δ) − cos(−π/2 + δ)) = −2·g·m2·lc2·sin δ, G3 by the same; with ∇V = (3p1, p1, 0, 0),
    # p1 = −π + δ, the product is p1·(k1(2π − 2δ) + O(δ)) ≈ 2π², over |p|·2δ ≈ 2πδ: about π/δ.
    delta = 1 / 1000
    row = _row(region, "β1 with θ1 an angle")
    bound = float(row["recomputed"].split("≥ ")[1].split(" ")[0])
    assert bound == pytest.approx(math.pi / delta, rel=0.01)
    assert row["verdict"] == "differs" and "no finite β1" in row["note"]


def test_alpha1_from_the_kernel_verified_certificate():
    # A0 = [[0, 1], [−1, −2]] per joint and P0 = [[3/2, 1/2], [1/2, 1/2]]: A0ᵀP0 + P0A0 = −I, so α1 = 1
    a0, p0 = np.array([[0, 1], [-1, -2]]), np.array([[1.5, 0.5], [0.5, 0.5]])
    assert np.allclose(a0.T @ p0 + p0 @ a0, -np.eye(2))
    for region in REGIONS:
        row = _row(region, "α1 with the seed's V")
        assert row["recomputed"].startswith("α1 = 1 (") and row["verdict"] == "differs"


def test_only_fast_angles_need_periodic_rates():
    # V and the reduced loop are not periodic in θ1 (V = 3/2·θ1² + …), but the kind never moves a slow state
    # by a turn: declaring the slow θ1 an angle is accepted, the fast θ̂1 is refused at the certificate line
    from certify.dsl.requests import check_requests

    path = ROOT / "systems" / "arm_ik.sys"
    slow = ARM.replace("fast theta1h, theta2h, theta3h, theta4h\n",
                       "fast theta1h, theta2h, theta3h, theta4h\nangle theta1\n")
    check_requests(parse(slow, str(path)))
    with pytest.raises(InputError, match="the rate of theta2 is not 2π-periodic in theta1h"):
        check_requests(parse(slow.replace("angle theta1\n", "angle theta1h\n"), str(path)))


def test_an_error_that_is_not_periodic_in_a_fast_angle_is_refused():
    # manifold = [x] makes the error z − x, which a turn of z changes by 2π; sin(z − x) does not change
    from certify.dsl.requests import check_requests

    ask = ("region box: x in [-1, 1], z in [-4, 4]\n"
           'certificate singular_perturbation_lyapunov at origin with region = "box", manifold = [x]{}\n')
    with pytest.raises(InputError) as e:
        check_requests(parse(TOY + ask.format(""), "toy.sys"))
    assert str(e.value).startswith("toy.sys:10:13: q_1 (the error) is not 2π-periodic in z"), str(e.value)
    check_requests(parse(TOY + ask.format(", error = sin(z - x)"), "toy.sys"))
