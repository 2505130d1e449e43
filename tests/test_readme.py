"""What the README says about the proofs is what proofs/ holds: levels, ranks, modes, printed output.

The numbers are read from the README's text and compared with proofs/*.cert.json, so regenerating
the proofs (or editing the README) cannot silently make the two disagree.
"""

from __future__ import annotations

import json
import re
from fractions import Fraction
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _system_rows() -> dict[str, str]:
    """The Systems table: system file stem → the text of its certificates column."""
    rows = re.findall(r"^\| `systems/(\w+)\.sys` \|[^|]*\|(.*)\|\s*$", README, flags=re.MULTILINE)
    assert len(rows) >= 10, "the README's Systems table was not found"
    return dict(rows)


ROWS = _system_rows()


def _certificates(name: str) -> list[dict]:
    return json.loads((ROOT / "proofs" / f"{name}.cert.json").read_text())["certificates"]


def _claims(name: str, key: str) -> list:
    return [c["claims"][key] for c in _certificates(name) if key in c["claims"]]


def _rounds_to(shown: str, exact: str) -> bool:
    """Whether the decimal ``shown`` is ``exact`` (a rational "p/q") rounded to the digits shown."""
    digits = len(shown.partition(".")[2])
    return abs(Fraction(shown) - Fraction(exact)) <= Fraction(1, 2 * 10 ** digits)


def test_every_system_has_a_row_and_a_proof():
    assert set(ROWS) == {p.stem for p in (ROOT / "systems").glob("*.sys")}
    assert all((ROOT / "proofs" / f"{name}.cert.json").is_file() for name in ROWS)


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if "rank" in text))
def test_ranks(name):
    stated = [int(r) for r in re.findall(r"rank (\d+)", ROWS[name])]
    assert stated == _claims(name, "rank")


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if "uncontrollable mode" in text))
def test_uncontrollable_modes(name):
    stated = re.search(r"uncontrollable modes? ([-\d/, ]+)", ROWS[name]).group(1)
    assert [m.strip() for m in stated.split(",")] == _claims(name, "uncontrollable_modes")[0]


@pytest.mark.parametrize("name", sorted(n for n, text in ROWS.items() if re.search(r"≤ [\d.]+\}", text)))
def test_levels(name):
    stated = re.findall(r"≤ (\d+(?:\.\d+)?)\}", ROWS[name])
    levels = _claims(name, "level")
    assert stated and len(stated) == len(levels)
    for shown, exact in zip(stated, levels, strict=True):
        assert _rounds_to(shown, exact), f"README says {shown}, proofs/{name}.cert.json has {exact}"


SLIDING = {"mu_max": r"μ_max = (\d+\.\d+)", "reaching_time": r"within (\d+\.\d+)",
           "delta": r"\\\|Δ\\\| ≤ (\d+\.\d+)", "v_max": r"\\\|v \+ Δ\\\| ≤ (\d+\.\d+)"}


@pytest.mark.parametrize("name", sorted(n for n in ROWS
                                        if "sliding_mode" in {c["kind"] for c in _certificates(n)}))
def test_sliding_mode_numbers(name):
    """μ_max, the reaching time, δ and the bound of |v + Δ| as the README states them are the claims."""
    stated = {key: re.findall(pattern, ROWS[name]) for key, pattern in SLIDING.items()}
    assert stated["reaching_time"], f"the README row of {name} gives no reaching time"
    for key, shown in stated.items():
        for value in shown:
            assert any(_rounds_to(value, exact) for exact in _claims(name, key)), (name, key, value)


HOST = {"c": r"V̇1 ≤ −(\d+\.\d+)·V1", "d": r"Ẇ ≤ −(\d+\.\d+)·W", "A": r"A = (\d+\.\d+)"}


@pytest.mark.parametrize("name", sorted(n for n in ROWS if "host" in {c["kind"] for c in _certificates(n)}))
def test_host_numbers(name):
    """c, d and A of a HOST certificate as the README states them are the claims."""
    for key, pattern in HOST.items():
        shown = re.findall(pattern, ROWS[name])
        assert shown, f"the README row of {name} gives no {key}"
        for value in shown:
            assert any(_rounds_to(value, exact) for exact in _claims(name, key)), (name, key, value)


def test_rounding_rule_catches_the_old_mistake():
    assert not _rounds_to("0.999849", "499923/500000")  # the README once had this (issue 7.7)
    assert _rounds_to("0.999846", "499923/500000") and _rounds_to("2.304", "230401/100000")


def test_quick_tour_json_matches_the_proof():
    command = re.search(r"certify check systems/(\w+)\.sys --json \| jq -c '\.systems\[0\]"
                        r"\.certificates\[(\d+)\]\.claims'\n(.*)\n", README)
    assert command, "the README's jq example was not found"
    name, index, shown = command.group(1), int(command.group(2)), command.group(3)
    assert json.loads(shown) == _certificates(name)[index]["claims"]


def test_quick_tour_table_is_what_certify_prints():
    golden = (Path(__file__).parent / "golden" / "check_uncontrollable.txt").read_text()
    tour = README.partition("## Quick tour")[2]
    assert "\n".join(line.rstrip() for line in golden.splitlines()) in tour


def test_readme_opens_with_the_two_commands():
    first_block = README.split("```")[1]
    commands = [line.split("#")[0].strip() for line in first_block.strip().splitlines()]
    assert commands == ["make demo", "make test"]
