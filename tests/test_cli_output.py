"""What ``certify`` prints by default (issue 18.9): one unbroken line per item, a summary line of counts
per verdict, details under ``--verbose``, and table columns named by the ``--json`` keys.

``reproduce`` is run in this process on a list of three made-up claims (two reproduced, one differing)
so that every count is known beforehand; once for real, its last line must count its claims.
"""

from __future__ import annotations

import json
import re

import pytest
from helpers import ROOT, run_here

from certify import cli

CLAIMS = [
    {"source": "seed 000, Ex. 2.10", "quantity": "det(C)", "published": "-1", "recomputed": "-1",
     "verdict": "reproduced", "note": ""},
    {"source": "seed 000, Ex. 2.10", "quantity": "rank(C)", "published": "2", "recomputed": "2",
     "verdict": "reproduced", "note": "a remark shown under --verbose only"},
    {"source": "seed 001, Example 1", "quantity": "T*", "published": "0.693", "recomputed": "0.6046",
     "verdict": "differs", "note": "the crossing is at ω = √3 " + " ".join(["and so on"] * 30)},
]


@pytest.fixture
def claims(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, str]]:
    monkeypatch.setattr("certify.reproduce.reproduce_all", lambda progress=None: CLAIMS)
    return CLAIMS


def test_reproduce_prints_a_line_per_claim_and_the_counts(claims, capsys):
    assert cli.main(["reproduce"]) == 1  # one differs
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4  # the long note is not broken over lines
    assert lines[-1] == "3 claims: 2 reproduced, 1 differs"
    assert lines[0].startswith("reproduced") and "det(C): published -1, recomputed -1" in lines[0]
    assert "under --verbose only" not in lines[1]  # a reproduced row's note waits for --verbose
    assert lines[2].startswith("differs") and lines[2].endswith(CLAIMS[2]["note"])


def test_reproduce_verbose_table_is_named_by_the_json_keys(claims, capsys):
    assert cli.main(["reproduce", "--verbose"]) == 1
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if "source" in line)
    assert re.findall(r"[a-z]+", header) == list(CLAIMS[0])  # source ... verdict, note (not "why")
    assert "remark" in out  # a reproduced row's note too
    assert out.splitlines()[-1] == "3 claims: 2 reproduced, 1 differs"


def test_reproduce_json_is_unchanged_by_the_lines(claims, capsys):
    assert cli.main(["reproduce", "--json"]) == 1
    assert json.loads(capsys.readouterr().out) == {"claims": CLAIMS}


def test_the_check_table_is_named_by_the_json_keys(tmp_path, capfd):
    options = ("--verbose", "--no-reports", "--samples", "0", "--proofs", str(tmp_path))
    proc = run_here(capfd, "check", "systems/double_integrator.sys", *options, "--json", cwd=ROOT)
    certificate, = json.loads(proc.stdout)["systems"][0]["certificates"]  # --json wins over --verbose
    proc = run_here(capfd, "check", "systems/double_integrator.sys", *options, cwd=ROOT)
    header = next(line for line in proc.stdout.splitlines() if "headline" in line)
    columns = re.findall(r"[a-z]+", header)
    assert columns == ["id", "headline", "verdict", "claims"] and set(columns) <= set(certificate)


@pytest.mark.parametrize(("labels", "line"), [
    (["verified"], "1 system: 1 verified"),
    (["rejected", "verified", "inconclusive", "verified"],
     "4 systems: 2 verified, 1 rejected, 1 inconclusive"),
    (["verified", "not verified, as expected"], "2 systems: 1 verified, 1 not verified, as expected"),
])
def test_the_summary_counts_per_verdict(labels, line):
    assert cli.tally("system", labels) == line


def test_the_summary_says_what_else_went_wrong():
    assert cli.tally("system", ["verified"], ["1 contradicted by simulation"]) == \
        "1 system: 1 verified, 1 contradicted by simulation"


def test_reproduce_for_real_ends_with_its_counts(capfd):
    proc = run_here(capfd, "reproduce", cwd=ROOT)
    lines = proc.stdout.splitlines()
    counts = re.fullmatch(r"(\d+) claims: (\d+) reproduced, (\d+) differs, (\d+) not_reproduced", lines[-1])
    assert counts, lines[-1]
    total, *each = (int(n) for n in counts.groups())
    assert total == len(lines) - 1 == sum(each)
    verdicts = [line.split()[0] for line in lines[:-1]]
    assert [verdicts.count(v) for v in ("reproduced", "differs", "not_reproduced")] == each
    assert proc.returncode == (0 if each[0] == total else 1)
