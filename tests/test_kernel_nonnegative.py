"""The kernel's ``sos`` kind (certify/kernel/nonnegative.py) on hand-built certificates: p ≥ 0 everywhere from
an exact Gram matrix, p ≥ 0 on a box from S-procedure multipliers, and every tampering rejected at the
obligation it breaks."""

from __future__ import annotations

from typing import Any

import pytest
from helpers import assert_rejected, assert_verified, failing, lyapunov_system, tamper

from certify.kernel import system_hash, verify_document

Doc = dict[str, Any]

# x⁴ + y⁴ − 2x²y² + 1 = (x² − y²)² + 1: over z = (1, x², y²), Q = [[1, 0, 0], [0, 1, −1], [0, −1, 1]] (the
# square of x² − y² and 1), whose pivots are 1, 1, 0 with the rest of the last column 0: Q ⪰ 0.
P_GLOBAL = "x^4 + y^4 - 2*x^2*y^2 + 1"
BASIS = [[0, 0], [2, 0], [0, 2]]
GRAM = [["1", "0", "0"], ["0", "1", "-1"], ["0", "-1", "1"]]
# 1 − x² on x ∈ [−1, 1]: g = (x + 1)(1 − x) = 1 − x², σ = 1 (basis [1], S = [[1]]): p − σ·g = 0 = zᵀ0z.
BOX_SYSTEM = {"variables": ["x"], "regions": [{"name": "unit", "bounds": [["x", "-1", "1"]]}]}


def _system(variables: list[str], regions: list[Doc] | None = None) -> Doc:
    return {**lyapunov_system([], [], regions=regions), "variables": variables}


def _document(system: Doc, p: str, sos: Doc, multipliers: list[Doc] | None = None,
              region: str | None = None, degree: int = 4) -> Doc:
    theorem = "Sum of squares" if region is None else "Sum of squares with S-procedure multipliers on a box"
    cert = {"id": "sos", "kind": "sos", "name": None,
            "theorem": {"name": theorem, "citation": "Parrilo 2000"},
            "instantiation": {"p": p, "region": region, "multipliers": multipliers or [], "sos": sos},
            "claims": {"p": p, "degree": degree, "nonnegative": True, "region": region},
            "obligations": [{"name": o, "method": "exact", "hint": {}}
                            for o in ("polynomial", "multipliers", "sos")]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(system),
            "system": system, "certificates": [cert]}


def global_doc() -> Doc:
    return _document(_system(["x", "y"]), P_GLOBAL, {"basis": BASIS, "gram": GRAM})


def box_doc() -> Doc:
    system = _system(["x"], BOX_SYSTEM["regions"])
    return _document(system, "1 - x^2", {"basis": [[0]], "gram": [["0"]]},
                     [{"basis": [[0]], "gram": [["1"]]}], "unit", degree=2)


def _inst(doc: Doc) -> Doc:
    return doc["certificates"][0]["instantiation"]


def test_global_sum_of_squares_is_verified_with_its_statement() -> None:
    assert_verified(global_doc())
    cert = verify_document(global_doc()).certificates[0]
    assert cert.conclusion == "p ≥ 0 for every (x, y)"
    assert cert.statement.startswith(f"The polynomial p(x, y) = {P_GLOBAL} is ≥ 0 for every (x, y) in ℝ^2")


def test_box_by_the_s_procedure_is_verified_and_says_the_box() -> None:
    assert_verified(box_doc())
    cert = verify_document(box_doc()).certificates[0]
    assert cert.conclusion == "p ≥ 0 for every (x) in region 'unit'"
    assert "for every (x) with x in [-1, 1] (region 'unit')" in cert.statement


def test_box_certificate_without_its_multiplier_is_rejected() -> None:
    """1 − x² is negative at x = 2: no Gram matrix makes it a sum of squares, and 0 is not its Gram."""
    def drop(d: Doc) -> None:
        _inst(d)["multipliers"] = []
    assert_rejected(tamper(box_doc(), drop), "schema", "multipliers: expected 1 elements, found 0")


@pytest.mark.parametrize(("change", "step", "words"), [
    (lambda d: _inst(d)["sos"]["gram"][0].__setitem__(0, "2"), "sos", "p − zᵀQz = -1"),  # 2 ≠ 1
    # z = (1, x², y): zᵀQz = 1 + x⁴ − 2x²y + y², p − zᵀQz = y⁴ − 2x²y² + 2x²y − y²
    (lambda d: _inst(d)["sos"].__setitem__("basis", [[0, 0], [2, 0], [0, 1]]), "sos", "-2*x^2*y^2"),
    (lambda d: _inst(d).__setitem__("p", "x^4 + y^4 - 3*x^2*y^2 + 1"), "sos", "p − zᵀQz = -1*x^2*y^2 ≠ 0"),
    # Q = [[1, 0, 0], [0, 2, −1], [0, −1, 0]] gives zᵀQz = 1 + 2x⁴ − 2x²y², so p − zᵀQz = −x⁴ + y⁴: the
    # identity is checked before the Gram matrix (whose last pivot, 0 − 1/2, is negative).
    (lambda d: _inst(d)["sos"].__setitem__("gram", [["1", "0", "0"], ["0", "2", "-1"], ["0", "-1", "0"]]),
     "sos", "p − zᵀQz = -1*x^4 + 1*y^4 ≠ 0"),
    (lambda d: _inst(d).__setitem__("p", "x^4 + y^4 - 2*x^2*y^2 + sin(x)"), "polynomial", "not a polynomial"),
    (lambda d: _inst(d).__setitem__("p", "(x^4 + 1)/y"), "polynomial", "not a polynomial"),
])
def test_tampered_global_certificate_is_rejected_at_its_obligation(change: Any, step: str,
                                                                   words: str) -> None:
    assert_rejected(tamper(global_doc(), change), step, words)


def test_indefinite_gram_matrix_is_rejected_even_when_the_identity_holds() -> None:
    """Over z = (1, x², y², xy), Q = diag(1, 1, 1, −2) gives zᵀQz = 1 + x⁴ + y⁴ − 2x²y² = p exactly, but its
    last pivot is −2: the identity alone proves nothing."""
    q = [["1", "0", "0", "0"], ["0", "1", "0", "0"], ["0", "0", "1", "0"], ["0", "0", "0", "-2"]]
    def change(d: Doc) -> None:
        _inst(d)["sos"] = {"basis": [[0, 0], [2, 0], [0, 2], [1, 1]], "gram": q}
    assert_rejected(tamper(global_doc(), change), "sos", "sos.gram is not positive semidefinite", "pivot 3")


def test_indefinite_multiplier_is_rejected() -> None:
    def change(d: Doc) -> None:
        _inst(d)["multipliers"][0]["gram"] = [["-1"]]
    assert_rejected(tamper(box_doc(), change), "multipliers",
                    "multipliers[0].gram is not positive semidefinite")


@pytest.mark.parametrize(("key", "value", "words"), [
    ("p", "x^4 + y^4 + 1", "claims.p"), ("degree", 2, "claims.degree"),
    ("nonnegative", False, "claims.nonnegative"), ("region", "unit", "claims.region")])
def test_tampered_claims_are_rejected(key: str, value: object, words: str) -> None:
    def change(d: Doc) -> None:
        d["certificates"][0]["claims"][key] = value
    assert_rejected(tamper(global_doc(), change), words)


def test_the_theorem_must_match_the_region() -> None:
    def change(d: Doc) -> None:
        d["certificates"][0]["theorem"]["name"] = "Sum of squares"
    assert_rejected(tamper(box_doc(), change), "schema", "the theorem is 'Sum of squares with S-procedure")


def test_a_region_bounding_a_state_or_a_missing_region_is_a_schema_rejection() -> None:
    def missing(d: Doc) -> None:
        _inst(d)["region"] = "wide"
        d["certificates"][0]["claims"]["region"] = "wide"
    assert_rejected(tamper(box_doc(), missing), "schema", "no region 'wide'")


def test_a_kind_about_dynamics_refuses_a_system_with_only_variables() -> None:
    doc = global_doc()
    doc["certificates"][0]["kind"] = "kalman"
    doc["certificates"][0]["id"] = "kalman"
    verdict, bad = failing(doc)
    assert verdict == "rejected" and bad[0].name == "schema"
    assert "kalman is about the dynamics, but the system has no states" in bad[0].detail


def test_variables_are_not_usable_in_the_dynamics_and_need_a_key_only_when_present() -> None:
    system = {**lyapunov_system(["s"], ["x"]), "variables": ["x"]}
    doc = {**global_doc(), "system": system, "system_hash": system_hash(system)}
    assert "unknown name 'x'" in str(verify_document(doc).error)
    empty = {**lyapunov_system(["s"], ["-s"]), "variables": []}
    doc = {**global_doc(), "system": empty, "system_hash": system_hash(empty)}
    assert "expected at least one variable" in str(verify_document(doc).error)


def test_sos_needs_variables() -> None:
    system = lyapunov_system(["s"], ["-s"])
    doc = {**global_doc(), "system": system, "system_hash": system_hash(system)}
    verdict, bad = failing(doc)
    assert verdict == "rejected" and "declares none" in bad[0].detail


def test_the_region_is_read_from_the_system_not_from_the_certificate() -> None:
    """Widened to [−2, 2], g = (x + 2)(2 − x) = 4 − x²: p − σ·g = 1 − x² − (4 − x²) = −3, no zᵀ0z."""
    def widen(d: Doc) -> None:
        d["system"]["regions"][0]["bounds"] = [["x", "-2", "2"]]
    assert_rejected(tamper(box_doc(), widen), "sos", "p − Σᵢ σᵢ·(xᵢ − loᵢ)(hiᵢ − xᵢ) − zᵀQz = -3 ≠ 0")


def test_a_tampered_multiplier_basis_breaks_the_identity() -> None:
    """σ = x² over the basis [x]: p − σ·g = 1 − x² − x²(1 − x²) = 1 − 2x² + x⁴ ≠ 0 = zᵀ0z."""
    def change(d: Doc) -> None:
        _inst(d)["multipliers"][0]["basis"] = [[1]]
    assert_rejected(tamper(box_doc(), change), "sos", "1*x^4 + -2*x^2 + 1 ≠ 0")


def test_a_region_over_a_state_is_refused() -> None:
    system = {**lyapunov_system(["s"], ["-s"], regions=[{"name": "unit", "bounds": [["s", "-1", "1"]]}]),
              "variables": ["x"]}
    doc = {**box_doc(), "system": system, "system_hash": system_hash(system)}
    verdict, bad = failing(doc)
    assert verdict == "rejected" and "bounds a name that is not a variable" in bad[0].detail


def test_a_variable_named_like_a_state_is_declared_twice() -> None:
    system = {**lyapunov_system(["x"], ["-x"]), "variables": ["x"]}
    doc = {**global_doc(), "system": system, "system_hash": system_hash(system)}
    assert "'x' is declared twice" in str(verify_document(doc).error)
