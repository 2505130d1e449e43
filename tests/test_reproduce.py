"""`certify reproduce`: seed 000's examples recomputed, with a verdict per number."""

from __future__ import annotations

import json
import math
import subprocess
import sys

from certify.reproduce import CLAIMS, reproduce_all


def test_every_claim_gets_a_verdict():
    rows = reproduce_all()
    assert len(rows) == len(CLAIMS)
    assert {r["verdict"] for r in rows} <= {"reproduced", "differs", "not_reproduced"}


def test_seed_000_values_match_hand_derivations():
    rows = {(r["source"].rsplit(", ", 1)[1], r["quantity"]): r for r in reproduce_all()}
    # Hand derivations: Ex. 2.10, C = [B, AB] with B = e2, AB = e1; Ex. 2.11, B = AB = e1.
    assert rows["Ex. 2.10", "controllability matrix C = [B AB]"]["recomputed"] == "[[0, 1], [1, 0]]"
    assert rows["Ex. 2.10", "det(C)"]["recomputed"] == "-1"
    assert rows["Ex. 2.11", "controllability matrix C = [B AB]"]["recomputed"] == "[[1, 1], [0, 0]]"
    assert rows["Ex. 2.11", "rank(C)"]["recomputed"] == "1"


def test_a_wrong_published_number_is_reported_as_differing(monkeypatch):
    import certify.reproduce as reproduce

    wrong = reproduce.Claim(reproduce.SEED_000, "Ex. 2.10", "det(C)", "1",
                            reproduce.equal(lambda c: str(reproduce._controllability(c).det()), "1"))
    monkeypatch.setattr(reproduce, "CLAIMS", [wrong])
    assert reproduce.reproduce_all()[0]["verdict"] == "differs"


def test_cli_json_is_only_json():
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "reproduce", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr  # seed 001 publishes a critical delay that differs
    claims = json.loads(proc.stdout)["claims"]
    assert all(set(c) == {"source", "quantity", "published", "recomputed", "verdict", "note"} for c in claims)
    assert all(c["note"] for c in claims if c["verdict"] == "differs")


def test_seed_001_example_1_against_hand_derivations():
    rows = {r["quantity"]: r for r in reproduce_all() if r["source"].startswith("seed 001")}
    # ε*: the linearization ẋ = x + u, εu̇ = −2x − u has trace 1 − 1/ε and determinant 1/ε > 0, so it is
    # Hurwitz exactly for ε < 1: the published bound holds
    eps = next(r for q, r in rows.items() if q.startswith("ε*"))
    assert eps["verdict"] == "reproduced"
    # the delay loop s − 1 + 2e^{−sT}: |jω − 1|² = 4 at ω = √3, e^{−jωT} = (1 − j√3)/2, so T* = π/(3√3)
    delay = next(r for q, r in rows.items() if q.startswith("critical delay"))
    lo, hi = (float(x) for x in delay["recomputed"].strip("[]").split(","))
    assert lo <= math.pi / (3 * math.sqrt(3)) <= hi and hi - lo < 1e-5
    assert delay["verdict"] == "differs" and "π/(3√3)" in delay["note"]
