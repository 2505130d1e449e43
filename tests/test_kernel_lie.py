"""relative_degree certificates: the crane's load position and the single link, recomputed by sympy by
another route (differentiating y twice along the dynamics, then ∂/∂u), and tampered certificates rejected
at the obligation that fails."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
import sympy
from helpers import SYSTEMS, document

from certify.dsl import load, parse
from certify.generators import relative_degree
from certify.kernel.verify import verify_document


def _generated(system: Any) -> dict[str, Any]:
    request = next(r for r in system.certificates if r.kind == "relative_degree")
    return document(system, relative_degree.generate(system, request).certificate)


@pytest.fixture(scope="module")
def crane() -> tuple[Any, dict[str, Any]]:
    system = load(SYSTEMS / "crane.sys")
    return system, _generated(system)


@pytest.fixture(scope="module")
def link() -> tuple[Any, dict[str, Any]]:
    system = load(SYSTEMS / "single_link.sys")
    return system, _generated(system)


def _verdict(doc: dict[str, Any]) -> Any:
    (c,) = verify_document(doc).certificates
    return c


def _second_derivative_jacobian(system: Any, point: dict[str, float]) -> np.ndarray:
    """∂ÿ/∂u by sympy: ẏ = (∂y/∂x)·f(x, u), ÿ = (∂ẏ/∂x)·f(x, u) (u held constant), then ∂/∂u, at ``point``."""
    x, u = list(system.states), list(system.inputs)
    values = system.parameter_values()
    f = sympy.Matrix([e.xreplace(values) for e in system.dynamics])
    y = sympy.Matrix([e.xreplace(values) for _, e in system.outputs])
    ydot = y.jacobian(x) * f
    yddot = ydot.jacobian(x) * f
    a = yddot.jacobian(u).subs({s: 0 for s in u}).subs({s: point[s.name] for s in x})
    return np.array(a.evalf(), dtype=float)


def test_the_crane_load_has_relative_degree_2_2_2_and_a_rank_1_decoupling_matrix(crane):
    system, doc = crane
    verdict = _verdict(doc)
    assert verdict.verdict == "verified", [o.detail for o in verdict.obligations]
    claims = doc["certificates"][0]["claims"]
    assert claims == {"relative_degree": [2, 2, 2], "rank": 1}
    # Independently: ẏ does not contain u (the outputs' first derivatives are input-free) …
    x, u = list(system.states), list(system.inputs)
    f = sympy.Matrix(list(system.dynamics))
    y = sympy.Matrix([e for _, e in system.outputs])
    assert all(sympy.simplify(e) == 0 for e in (y.jacobian(x) * f).jacobian(u))
    # … and ∂ÿ/∂u has rank 1 at random states (the load is pulled along the rope only), never 2 or 3.
    rng = np.random.default_rng(1)
    for _ in range(5):
        point = {s.name: float(rng.uniform(-1, 1)) for s in x}
        point["l"] = float(rng.uniform(2, 6))
        a = _second_derivative_jacobian(system, point)
        singular = np.linalg.svd(a, compute_uv=False)
        assert singular[0] > 1e-3 and singular[1] < 1e-9 * singular[0]


def test_the_single_link_has_relative_degree_2_with_decoupling_determinant_1(link):
    _, doc = link
    assert _verdict(doc).verdict == "verified"
    inst = doc["certificates"][0]["instantiation"]
    # y = q, ẏ = w, ÿ = −(g/l) sin q + u: L_g h = 0, L_g L_f h = 1 (by hand)
    assert inst["relative_degree"] == [2] and sympy.sympify(inst["determinant"]) == 1


def _tampered(doc: dict[str, Any], **changes: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    cert = out["certificates"][0]
    for key, value in changes.items():
        if key in ("relative_degree", "rank"):
            cert["claims"][key] = value
        cert["instantiation"][key] = value
    return out


def _rejected_at(doc: dict[str, Any], name: str, words: str) -> None:
    verdict = _verdict(doc)
    assert verdict.verdict == "rejected"
    failed = [o for o in verdict.obligations if o.verdict == "rejected"]
    assert failed and failed[0].name == name and words in failed[0].detail, [o.detail for o in failed]


def test_a_relative_degree_too_small_is_rejected_because_its_row_of_a_vanishes(link):
    _rejected_at(_tampered(link[1], relative_degree=[1], determinant="0"), "lower_orders",
                 "row 1 of A")


def test_a_relative_degree_too_large_is_rejected_because_a_lower_order_does_not_vanish(link):
    _rejected_at(_tampered(link[1], relative_degree=[3]), "lower_orders", "L_g1 L_f0^1 h_1 ≡ 0 fails")


def test_a_wrong_determinant_is_rejected(link):
    _rejected_at(_tampered(link[1], determinant="2"), "determinant", "det A(x) ≡ D(x) fails")


def test_a_rank_claimed_too_low_is_rejected_by_a_non_vanishing_minor(crane):
    _rejected_at(_tampered(crane[1], rank=0), "rank_everywhere", "≡ 0 fails")


def test_a_changed_claim_is_rejected(crane):
    doc = copy.deepcopy(crane[1])
    doc["certificates"][0]["claims"]["rank"] = 2
    _rejected_at(doc, "claims", "claims.rank")


def test_a_system_not_affine_in_its_input_is_rejected():
    text = "system s\nstate x\ninput u\nder x = u^2\noutput y = x\ncertificate relative_degree\n"
    system = parse(text, "s.sys")
    cert = relative_degree.generate(system, system.certificates[0]).certificate
    cert["instantiation"]["relative_degree"] = cert["claims"]["relative_degree"] = [1]
    _rejected_at(document(system, cert), "control_affine", "∂²f_1/∂u_1∂u_1 ≡ 0 fails")
