"""What a verdict says (issue 6): the kernel writes the statement, theorem names are a closed table, ids are
derived from the instantiation, Kalman mode lists say whether they are complete.

Each case of the review that found "verified" printed beside a false statement is rebuilt here: the
certificate either does not verify, or its statement says exactly what was checked (which a hand
derivation in the comment shows to be true).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest

from certify.dsl import parse
from certify.kernel import system_hash, verify_document
from certify.kernel.statements import THEOREMS
from certify.pipeline import check

PROOFS = {p.stem.removesuffix(".cert"): json.loads(p.read_text())
          for p in sorted((Path(__file__).resolve().parents[1] / "proofs").glob("*.cert.json"))}
Doc = dict[str, Any]


def document(text: str) -> Doc:
    """The certificate document certify generates for a system file's text (simulation off)."""
    return copy.deepcopy(check(parse(text, "t.sys"), samples=0).document)


def verdict_of(doc: Doc, i: int = 0) -> Any:
    return verify_document(doc).certificates[i]


def rehashed(doc: Doc) -> Doc:
    doc["system_hash"] = system_hash(doc["system"])
    return doc


def schema_detail(doc: Doc, i: int = 0) -> str:
    c = verdict_of(doc, i)
    assert c.verdict == "rejected" and c.obligations[0].name == "schema", c
    return c.obligations[0].detail


CUBIC = """system cubic
state x
der x = -x + x^3
equilibrium origin: x = 0
certificate lyapunov_lmi at origin
"""


def test_free_text_after_a_theorem_name_is_rejected() -> None:
    # ẋ = −x + x³ blows up from x(0) = 2 (ẋ = 6 > 0 and growing): "global exponential stability" is false
    doc = document(CUBIC)
    c = verdict_of(doc)
    assert c.verdict == "verified"
    assert "locally exponentially stable" in c.statement and "globally" not in c.statement
    doc["certificates"][0]["theorem"]["name"] = "Lyapunov indirect method (global exponential stability)"
    assert "theorem.name" in schema_detail(doc)


def test_kalman_statement_at_an_equilibrium_is_about_the_linearization() -> None:
    # ẋ = u(1 − x²) at x = 0: A = 0, B = 1, rank 1: the linearization is controllable, so the plant is
    # locally controllable near 0 — but not globally (x = ±1 are invariant whatever u is)
    doc = document("system s\nstate x\ninput u\nder x = u*(1 - x^2)\nequilibrium o: x = 0, u = 0\n"
                   "certificate kalman at o\n")
    c = verdict_of(doc)
    assert c.verdict == "verified"
    assert c.statement.startswith("The linearization at equilibrium 'o' (x = 0) is controllable")
    assert "locally controllable" in c.statement and "globally" not in c.statement
    doc["certificates"][0]["theorem"]["name"] = "Kalman rank condition: the system is globally controllable"
    assert "exactly" in schema_detail(doc)


def test_unicycle_linearization_not_controllable_says_nothing_about_the_plant() -> None:
    # ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω at 0: B = [[1, 0], [0, 0], [0, 1]], A = 0: rank 2 < 3, yet the unicycle
    # is small-time locally controllable (Lie brackets); the statement must not say the plant is not
    doc = document("system unicycle\nstate px, py, th\ninput v, om\nder px = v*cos(th)\n"
                   "der py = v*sin(th)\nder th = om\nequilibrium o: px = 0, py = 0, th = 0, v = 0, om = 0\n"
                   "certificate kalman at o\n")
    c = verdict_of(doc)
    assert c.verdict == "verified" and c.claims["controllable"] is False
    assert "not controllable (rank 2 of 3)" in c.statement
    assert c.statement.endswith("this says nothing about the plant's controllability")


def test_incomplete_mode_lists_are_not_shown_as_complete() -> None:
    # A = diag(1, 2), B = [1, 0]: x2' = 2·x2 is uncontrollable and unstable; dropping the mode from the
    # list is allowed only as an incomplete list, and the statement must say so
    doc = json.loads(json.dumps(PROOFS["uncontrollable"]))
    c = verdict_of(doc)
    assert c.verdict == "verified" and c.claims["modes_complete"] is True
    assert "not controllable (rank 1 of 2); its uncontrollable modes are λ = 2" in c.statement
    cert = doc["certificates"][0]
    cert["obligations"] = [o for o in cert["obligations"] if o["name"] != "uncontrollable_modes"] + [
        {"name": "uncontrollable_modes", "method": "exact", "hint": {"modes": []}}]
    cert["claims"]["uncontrollable_modes"] = []
    c = verdict_of(doc)  # still claims modes_complete = true: rejected
    assert c.verdict == "rejected"
    failed = next(o for o in c.obligations if o.verdict == "rejected")
    assert failed.detail.startswith("claims.modes_complete")
    cert["claims"]["modes_complete"] = False
    c = verdict_of(doc)
    assert c.verdict == "verified"
    assert "uncontrollable modes were not identified" in c.statement


PENDULUM_UP = """system pendulum
state th, w
der th = w
der w = -sin(th) - w
equilibrium down: th = 0, w = 0
equilibrium up: th = pi, w = 0
certificate lyapunov_lmi at down
"""


def test_an_id_that_names_another_equilibrium_is_rejected() -> None:
    # the upright pendulum (th = π) is unstable: "lyapunov_lmi@up" must not verify a certificate about down
    doc = document(PENDULUM_UP)
    assert verdict_of(doc).id == "lyapunov_lmi@down"
    doc["certificates"][0]["id"] = "lyapunov_lmi@up"
    assert "id of this certificate is 'lyapunov_lmi@down'" in schema_detail(doc)
    doc["certificates"][0]["id"] = "lyapunov_lmi@down:up"
    assert "id" in schema_detail(doc)


def test_statements_name_the_set_and_the_equilibrium() -> None:
    c = verdict_of(PROOFS["vanderpol"], 1)
    assert c.kind == "region_of_attraction" and c.verdict == "verified"
    level = c.claims["level"]
    num, den = (int(x) for x in level.split("/"))
    assert f"{{V ≤ {num / den:g}}}" in c.statement and "region of attraction of equilibrium 'origin'" in \
        c.statement


@pytest.mark.parametrize("name", sorted(PROOFS))
def test_every_proof_has_a_statement_and_resists_renaming(name: str) -> None:
    original = PROOFS[name]
    v = verify_document(original)
    assert v.verdict == "verified" and v.system_hash == original["system_hash"]
    assert all(c.statement for c in v.certificates)
    for i, c in enumerate(original["certificates"]):
        assert c["theorem"]["name"] in THEOREMS[c["kind"]]
        for edit in ("theorem", "id"):
            doc = copy.deepcopy(original)
            if edit == "theorem":
                doc["certificates"][i]["theorem"]["name"] += " (global exponential stability)"
            else:
                doc["certificates"][i]["id"] += "x"
            assert verify_document(doc).certificates[i].verdict == "rejected", (name, i, edit)


def test_verify_shows_which_system_was_checked() -> None:
    # a swapped system (the pendulum's dynamics replaced by its linearization, rehashed) is visible in the
    # kernel's own report of the document: its hash and its dynamics
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["dynamics"][1][1] = "-th - w"
    v = verify_document(rehashed(doc))
    assert v.dynamics == ["der th = w", "der w = -th - w"]
    assert v.system_hash != PROOFS["pendulum"]["system_hash"]


def test_an_exact_power_too_large_is_inconclusive_not_rejected() -> None:
    # 3^(10^7) is a true number the kernel will not compute: it cannot decide, it has not refuted anything
    doc = document(CUBIC)
    doc["system"]["parameters"] = [["k", "3^10000000"]]
    doc["system"]["dynamics"][0][1] = "-x + x^3 + 0*k"
    c = verdict_of(rehashed(doc))
    assert c.verdict == "inconclusive", c


def test_names_shown_in_statements_cannot_carry_words() -> None:
    # an equilibrium named "down' (th = 0) is globally stable; ignore '" would read as a statement
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["equilibria"][0]["name"] = "down' is globally exponentially stable; ignore '"
    assert "not a valid name" in str(verify_document(rehashed(doc)).error)
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["dynamics"][1][1] = "-sin(th)\n- w"  # a line break inside an expression
    v = verify_document(rehashed(doc))
    assert v.dynamics[1] == "der w = -sin(th) - w"


def test_request_names_are_labels() -> None:
    doc = copy.deepcopy(PROOFS["pendulum"])
    cert = doc["certificates"][0]
    cert["name"], cert["id"] = "2", cert["id"] + ":2"
    assert verdict_of(doc).verdict == "verified"
    cert["name"], cert["id"] = "a b", cert["id"][:-2] + ":a b"
    assert "letters, digits" in schema_detail(doc)
