"""feedback_linearizable certificates written by hand (the fields, brackets and determinants derived below
in comments), checked by the kernel, and tampered ones rejected at the obligation that fails."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest

from certify.document import build_document
from certify.dsl import parse
from certify.kernel.involutive import ORDER
from certify.kernel.statements import FEEDBACK_LINEARIZATION
from certify.kernel.verify import verify_document

# ẋ1 = a sin x2, ẋ2 = −x1² + u (Khalil's Example 13.? form, a = 2): g = (0, 1), ad_f g = −(∂f/∂x)g =
# (−a cos x2, 0), det[g, ad_f g] = a cos x2; h = x1: L_g h = 0, L_g L_f h = a cos x2 (relative degree 2).
KHALIL = "parameter a = 2\nstate x1, x2\ninput u\nder x1 = a*sin(x2)\nder x2 = -x1^2 + u\n" \
         "equilibrium e: x1 = 0, x2 = 0, u = 0\n"
# ẋ1 = x2²/2, ẋ2 = u: ad_f g = (−x2, 0), det G = x2, which is 0 on the rational line x2 = 0.
SQUARE = "state x1, x2\ninput u\nder x1 = x2^2/2\nder x2 = u\n"
# ẋ1 = x2 + x3², ẋ2 = x3, ẋ3 = u: g = e3, ad_f g = −∂f/∂x3 = (−2x3, −1, 0), ad_f² g = [f, ad_f g] =
# (∂ad_f g/∂x)f − (∂f/∂x)ad_f g = 0 − (−1, 0, 0) = (1, 0, 0): det G = 1 everywhere, yet
# [g, ad_f g] = ∂(ad_f g)/∂x3 = (−2, 0, 0) and det[g, ad_f g, (−2, 0, 0)] = −2 ≠ 0: span{g, ad_f g} is
# not involutive (no h(x1, x2) has L_g L_f h = 2x3·∂h/∂x1 + ∂h/∂x2 ≡ 0 unless ∇h = 0).
NONINV = "state x1, x2, x3\ninput u\nder x1 = x2 + x3^2\nder x2 = x3\nder x3 = u\n"
# ẋ1 = x2, ẋ2 = u, ẋ3 = −x3: g = e2, ad_f g = −e1, ad_f² g = (∂f/∂x)e1 = 0: det G ≡ 0.
RANK = "state x1, x2, x3\ninput u\nder x1 = x2\nder x2 = u\nder x3 = -x3\n"
# the flexible joint ẋ1 = x2, ẋ2 = −a sin x1 − b(x1 − x3), ẋ3 = x4, ẋ4 = c(x1 − x3) + d·u (a, b, c, d =
# 1, 2, 3, 4): g = d·e4, ad g = −d·e3, ad² g = d·(0, b, 0, −c), ad³ g = d·(−b, 0, c, 0); det G = b²d⁴ =
# 1024 by cofactors along the first rows; h = x1 has L_g L_f³ h = b·d = 8.
JOINT = "parameter a = 1\nparameter b = 2\nparameter c = 3\nparameter d = 4\nstate x1, x2, x3, x4\n" \
        "input u\nder x1 = x2\nder x2 = -a*sin(x1) - b*(x1 - x3)\nder x3 = x4\nder x4 = c*(x1 - x3) + d*u\n"


def _doc(body: str, linearizable: str, determinant: str, point: dict[str, str], output: str | None = None,
         witness: dict[str, Any] | None = None, equilibrium: str | None = None) -> dict[str, Any]:
    system = parse(f"system s\n{body}", "s.sys")
    inst = {"equilibrium": equilibrium, "linearizable": linearizable, "point": point,
            "determinant": determinant, "output": output, "witness": witness}
    cid = "feedback_linearizable" + (f"@{equilibrium}" if equilibrium else "")
    cert = {"id": cid, "kind": "feedback_linearizable", "name": None,
            "theorem": {"name": FEEDBACK_LINEARIZATION, "citation": "Khalil, Thm 13.2"},
            "instantiation": inst, "claims": {"linearizable": linearizable},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in ORDER]}
    doc = build_document(system.canonical(), [cert])
    return json.loads(json.dumps(doc))


def _verdict(doc: dict[str, Any]) -> Any:
    (c,) = verify_document(doc).certificates
    return c


def _verified(doc: dict[str, Any]) -> Any:
    c = _verdict(doc)
    assert c.verdict == "verified", [o.detail for o in c.obligations]
    return c


def _rejected_at(doc: dict[str, Any], name: str, words: str) -> None:
    c = _verdict(doc)
    assert c.verdict == "rejected"
    failed = [o for o in c.obligations if o.verdict == "rejected"]
    assert failed and failed[0].name == name and words in failed[0].detail, [o.detail for o in failed]


ORIGIN2, ORIGIN3 = {"x1": "0", "x2": "0"}, {"x1": "0", "x2": "0", "x3": "0"}
WITNESS = {"i": 0, "j": 1, "bracket": ["-2", "0", "0"]}


@pytest.fixture()
def khalil() -> dict[str, Any]:
    return _doc(KHALIL, "yes", "a*cos(x2)", ORIGIN2, output="x1", equilibrium="e")


@pytest.fixture()
def noninv() -> dict[str, Any]:
    return _doc(NONINV, "no", "1", ORIGIN3, witness=WITNESS)


def test_khalil_two_state_system_is_linearizable_near_its_equilibrium(khalil):
    c = _verified(khalil)
    assert c.conclusion == "feedback linearizable near x°"
    assert "equilibrium 'e'" in c.statement and "Theorem 13.2" in c.statement
    assert "D(x°) = 2 ≠ 0" in next(o.detail for o in c.obligations if o.name == "rank")


def test_the_flexible_joint_is_linearizable_with_output_x1():
    point = {"x1": "1", "x2": "0", "x3": "1/2", "x4": "0"}
    c = _verified(_doc(JOINT, "yes", "1024", point, output="x1"))
    assert "L_g L_f0^3 h(x°) = 8 ≠ 0" in next(o.detail for o in c.obligations if o.name == "output")


def test_a_full_rank_g_with_a_non_involutive_smaller_distribution_is_a_no(noninv):
    c = _verified(noninv)
    assert c.conclusion == "not feedback linearizable near x°"
    assert "= -2 ≠ 0" in next(o.detail for o in c.obligations if o.name == "involutive")


def test_the_same_system_claimed_yes_is_rejected_at_involutivity():
    # An implementation that asked whether all of G's columns (rank 3, trivially involutive) span an
    # involutive distribution would accept this: the kernel tests span{g, ad_f g}.
    _rejected_at(_doc(NONINV, "yes", "1", ORIGIN3), "involutive", "[ad^0 g, ad^1 g]] ≡ 0 fails")


def test_a_rank_deficient_system_is_a_no_everywhere():
    c = _verified(_doc(RANK, "no", "0", ORIGIN3))
    assert c.conclusion == "not feedback linearizable on any open set"


def test_a_linear_controllable_system_is_a_yes():
    # A = companion of s³ + 3s² + 2s + 1, B = e3: ad^k g = (−A)^k B, G = [e3, (0, −1, 3), (1, −3, 7)],
    # det G = 1 by cofactors down the first column.
    body = "state x1, x2, x3\ninput u\nder x1 = x2\nder x2 = x3\nder x3 = -x1 - 2*x2 - 3*x3 + u\n"
    _verified(_doc(body, "yes", "1", ORIGIN3, output="x1"))


def test_a_wrong_determinant_is_rejected(khalil):
    doc = copy.deepcopy(khalil)
    doc["certificates"][0]["instantiation"]["determinant"] = "a*sin(x2)"
    _rejected_at(doc, "determinant", "det G(x) ≡ D(x) fails")


def test_a_point_where_d_vanishes_is_rejected():
    _verified(_doc(SQUARE, "yes", "x2", {"x1": "0", "x2": "1"}, output="x1"))
    _rejected_at(_doc(SQUARE, "yes", "x2", ORIGIN2, output="x1"), "rank", "D(x°) = 0")


def test_a_wrong_witness_bracket_is_rejected(noninv):
    doc = copy.deepcopy(noninv)
    doc["certificates"][0]["instantiation"]["witness"]["bracket"] = ["2", "0", "0"]
    _rejected_at(doc, "involutive", "component 1 of [ad^0 g, ad^1 g] ≡ the witness's fails")


def test_a_witness_inside_the_distribution_is_rejected():
    # SQUARE has n = 2: no pair i < j ≤ n − 2 exists, so no bracket can witness anything.
    witness = {"i": 0, "j": 1, "bracket": ["0", "0"]}
    _rejected_at(_doc(SQUARE, "no", "x2", {"x1": "0", "x2": "1"}, witness=witness), "involutive",
                 "0 ≤ i < j ≤ n − 2 = 0")


def test_a_yes_flipped_to_no_is_rejected(khalil):
    doc = copy.deepcopy(khalil)
    cert = doc["certificates"][0]
    cert["instantiation"]["linearizable"] = cert["claims"]["linearizable"] = "no"
    _rejected_at(doc, "rank", "needs det G ≡ 0")


def test_a_no_by_rank_with_a_non_zero_determinant_is_rejected():
    _rejected_at(_doc(RANK, "no", "1", ORIGIN3), "determinant", "fails")


def test_a_no_flipped_to_yes_keeping_its_witness_is_rejected(noninv):
    doc = copy.deepcopy(noninv)
    cert = doc["certificates"][0]
    cert["instantiation"]["linearizable"] = cert["claims"]["linearizable"] = "yes"
    _rejected_at(doc, "involutive", "a 'yes' has no witness")


def test_a_claim_that_differs_from_the_instantiation_is_rejected(khalil):
    doc = copy.deepcopy(khalil)
    doc["certificates"][0]["claims"]["linearizable"] = "no"
    _rejected_at(doc, "claims", "claims.linearizable")


@pytest.mark.parametrize(("output", "words"), [("x2", "L_g L_f0^0 h ≡ 0 fails"),
                                               ("x1^2", "L_g L_f0^1 h(x°) = 0")])
def test_a_wrong_linearizing_output_is_rejected(khalil, output, words):
    # h = x2: L_g h = 1 ≢ 0; h = x1²: L_g L_f h = 2a·x1·cos x2, which is 0 at x1 = 0.
    doc = copy.deepcopy(khalil)
    doc["certificates"][0]["instantiation"]["output"] = output
    _rejected_at(doc, "output", words)


def test_two_inputs_are_rejected():
    body = "state x1, x2\ninput u, v\nder x1 = v\nder x2 = u\n"
    _rejected_at(_doc(body, "yes", "1", ORIGIN2), "schema", "one input")


def test_an_input_entering_nonlinearly_is_rejected():
    body = "state x1, x2\ninput u\nder x1 = x2\nder x2 = u^3\n"
    _rejected_at(_doc(body, "yes", "1", ORIGIN2), "control_affine", "∂²f_2/∂u_1∂u_1 ≡ 0 fails")


def test_an_unknown_equilibrium_or_answer_is_a_schema_error(khalil):
    for key, value in (("equilibrium", "nowhere"), ("linearizable", "maybe")):
        doc = copy.deepcopy(khalil)
        doc["certificates"][0]["instantiation"][key] = value
        if key == "equilibrium":
            doc["certificates"][0]["id"] = "feedback_linearizable@nowhere"
        (o,) = _verdict(doc).obligations
        assert o.name == "schema" and key in o.detail, o.detail


@pytest.mark.parametrize(("rhs", "determinant"), [
    ("1/x1 + u", "1"),                                   # x° = (0, 0) is a pole of f
    ("u + 0/(sin(2*x1) - 2*sin(x1)*cos(x1))", "1"),      # f is defined nowhere (the atoms hide it)
    ("u", "x1/x1"),                                      # D written with a removable 0/0 at x°
])
def test_expressions_undefined_at_the_point_are_rejected_at_rank(rhs, determinant):
    body = f"state x1, x2\ninput u\nder x1 = x2\nder x2 = {rhs}\n"
    _rejected_at(_doc(body, "yes", determinant, ORIGIN2), "rank", "denominator")
