"""`certify reproduce`: seed 000's examples recomputed, with a verdict per number."""

from __future__ import annotations

import json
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
                            lambda c: str(reproduce._controllability(c).det()))
    monkeypatch.setattr(reproduce, "CLAIMS", [wrong])
    assert reproduce.reproduce_all()[0]["verdict"] == "differs"


def test_cli_json_is_only_json():
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "reproduce", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    claims = json.loads(proc.stdout)["claims"]
    assert all(set(c) == {"source", "quantity", "published", "recomputed", "verdict"} for c in claims)
