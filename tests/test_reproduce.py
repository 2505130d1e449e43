"""`certify reproduce`: the seeds' published numbers recomputed, with a verdict per number."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from fractions import Fraction

import pytest

from certify.reproduce import CLAIMS, Printed, follows, reproduce_all

SEED_001_ROWS = [r for r in reproduce_all() if r["source"].startswith("seed 001")]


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
    assert all(c["note"] for c in claims if c["verdict"] != "reproduced")
    assert {"differs", "not_reproduced"} <= {c["verdict"] for c in claims}


def test_seed_001_example_1_against_hand_derivations():
    sources = {"seed 001, Example 1", "seed 001, Example 1, delay model (28)"}
    rows = {r["quantity"]: r for r in SEED_001_ROWS if r["source"] in sources}
    # ε*: the linearization ẋ = x + u, εu̇ = −2x − u has trace 1 − 1/ε and determinant 1/ε > 0, so it is
    # Hurwitz exactly for ε < 1: the published bound holds
    eps = next(r for q, r in rows.items() if q.startswith("ε*"))
    assert eps["verdict"] == "reproduced"
    # the delay loop s − 1 + 2e^{−sT}: |jω − 1|² = 4 at ω = √3, e^{−jωT} = (1 − j√3)/2, so T* = π/(3√3)
    delay = next(r for q, r in rows.items() if q.startswith("critical delay"))
    lo, hi = (float(x) for x in delay["recomputed"].strip("[]").split(","))
    assert lo <= math.pi / (3 * math.sqrt(3)) <= hi and hi - lo < 1e-5
    assert delay["verdict"] == "differs" and "π/(3√3)" in delay["note"]


def _row(source: str, quantity_starts: str) -> dict[str, str]:
    (row,) = [r for r in SEED_001_ROWS if r["source"].startswith(f"seed 001, {source}")
              and r["quantity"].startswith(quantity_starts)]
    return row


def _enclosure(text: str) -> tuple[float, float]:
    lo, hi = (float(x) for x in text.strip("[]").split(","))
    return lo, hi


def test_the_tolerance_rule_propagates_the_inputs_rounding():
    # 1/3 = 0.33333…: within 0.0005 of 0.333, not of 0.334
    assert follows(lambda: Fraction(1, 3), (), Printed("0.333"))(None)[1] == "reproduced"
    assert follows(lambda: Fraction(1, 3), (), Printed("0.334"))(None)[1] == "differs"
    # 3x with x printed as 0.1, i.e. in [0.05, 0.15]: 3x in [0.15, 0.45] meets 0.4 ± 0.05, though 3·0.1 = 0.3
    assert follows(lambda x: 3 * x, (Printed("0.1"),), Printed("0.4"))(None)[1] == "reproduced"
    assert follows(lambda x: 3 * x, (Printed("0.1"),), Printed("0.6"))(None)[1] == "differs"


# Seed 001 Table 1 (lines ~1000–1030), transcribed here independently of certify/reproduce.py:
# α1, α2, β1, β2, γ, p*, ε*
TABLE_1 = {
    "region 1": ("0.4030772", "0.1532493", "37.0494662", "13.8329242", "512.5024606", "0.7281392",
                 "0.0002399"),
    "region 2": ("0.1740433", "0.0237532", "87.7230993", "33.4230647", "2931.9748298", "0.72410959",
                 "0.0000012"),
}
TABLE_2 = {"region 1": ("0.0014541", "0.0160932"), "region 2": ("0.0097079", "0.0347817")}


class Box:
    """Naive interval arithmetic on positive intervals: an enclosure (wider than the exact range
    when a variable occurs twice), a second method beside the code's exact corner ranges."""

    def __init__(self, lo: Fraction, hi: Fraction):
        self.lo, self.hi = lo, hi

    @classmethod
    def printed(cls, text: str) -> Box:
        half = Fraction(1, 2 * 10 ** len(text.partition(".")[2]))
        return cls(Fraction(text) - half, Fraction(text) + half)

    def __add__(self, other: Box) -> Box:
        return Box(self.lo + other.lo, self.hi + other.hi)

    def __mul__(self, other: Box) -> Box:
        return Box(self.lo * other.lo, self.hi * other.hi)

    def __truediv__(self, other: Box) -> Box:
        return Box(self.lo / other.hi, self.hi / other.lo)


def _expected(center: Fraction, enclosure: Box, printed: str) -> str:
    """The verdict of the tolerance rule, decided by a margin: reproduced when the value of the printed
    inputs is already within half a unit of the printed digit, differs when even a (wider) enclosure
    over the inputs' rounding misses it."""
    shown = Box.printed(printed)
    if shown.lo <= center <= shown.hi:
        return "reproduced"
    assert enclosure.hi < shown.lo or enclosure.lo > shown.hi, "the data do not decide the verdict"
    return "differs"


@pytest.mark.parametrize("region", ["region 1", "region 2"])
def test_table_1_p_star_and_eps_star_against_the_printed_constants(region):
    a1, a2, b1, b2, g, p, e = TABLE_1[region]
    x = {k: Fraction(v) for k, v in zip(("a1", "a2", "b1", "b2", "g"), (a1, a2, b1, b2, g), strict=True)}
    box = {k: Box.printed(v) for k, v in zip(("a1", "a2", "b1", "b2", "g"), (a1, a2, b1, b2, g), strict=True)}
    p_center = x["b1"] / (x["b1"] + x["b2"])
    e_center = x["a1"] * x["a2"] / (x["a1"] * x["g"] + x["b1"] * x["b2"])
    p_row = _row(f"Example 2, Table 1, {region}", "p* = β1/(β1 + β2)")
    e_row = _row(f"Example 2, Table 1, {region}", "ε* = α1α2/(α1γ + β1β2)")
    assert p_row["published"] == p and e_row["published"] == e
    assert p_row["verdict"] == _expected(p_center, box["b1"] / (box["b1"] + box["b2"]), p)
    assert e_row["verdict"] == _expected(
        e_center, box["a1"] * box["a2"] / (box["a1"] * box["g"] + box["b1"] * box["b2"]), e)
    for row, center in ((p_row, p_center), (e_row, e_center)):
        lo, hi = _enclosure(row["recomputed"])
        assert lo <= center <= hi and hi - lo < 1e-8


def test_table_1_hand_verdicts():
    # region 1: 37.0494662/50.8823904 = 0.72813926…, which rounds to 0.7281393 (the table prints 0.7281392);
    # ε* = 0.0617714/719.08 ≈ 8.59e-5, against the printed 2.399e-4. Region 2: 0.7241095913 and 1.2010e-6.
    assert _row("Example 2, Table 1, region 1", "p* = ")["verdict"] == "differs"
    assert "truncated" in _row("Example 2, Table 1, region 1", "p* = ")["note"]
    assert _row("Example 2, Table 1, region 1", "ε* = ")["verdict"] == "differs"
    assert _row("Example 2, Table 1, region 2", "p* = ")["verdict"] == "reproduced"
    assert _row("Example 2, Table 1, region 2", "ε* = ")["verdict"] == "reproduced"


@pytest.mark.parametrize("region", ["region 1", "region 2"])
def test_table_1_gamma_beside_beta1_beta2(region):
    _, _, b1, b2, g, _, _ = TABLE_1[region]
    h = Fraction(1, 2 * 10**7)
    # over the rounding box, β1β2 moves by at most h(β1 + β2) + h²; γ by h
    gap = abs(Fraction(g) - Fraction(b1) * Fraction(b2))
    within = gap <= h * (Fraction(b1) + Fraction(b2)) + h * h + h
    note = _row(f"Example 2, Table 1, {region}", "γ, certified")["note"]
    assert ("equals β1·β2" in note) == within and ("more than their rounding allows" in note) == (not within)
    assert gap / Fraction(g) < Fraction(1, 10**8)  # what the note calls near-equality: 9 digits agree


def test_every_published_number_of_tables_1_and_2_is_listed():
    for region, values in TABLE_1.items():
        rows = [r for r in SEED_001_ROWS if r["source"].startswith(f"seed 001, Example 2, Table 1, {region}")
                and "certified" in r["quantity"]]
        assert [r["published"] for r in rows] == list(values)
        assert all(r["verdict"] == "not_reproduced" and r["note"] for r in rows)
    for region, values in TABLE_2.items():
        rows = [r for r in SEED_001_ROWS if r["source"].startswith(f"seed 001, Example 2, Table 2, {region}")]
        assert [r["published"] for r in rows] == list(values)
        assert all(r["verdict"] == "not_reproduced" and r["note"] for r in rows)


def test_example_1_constants_against_hand_arithmetic():
    # 0.88² = 0.7744: 2(2 + 0.7744) = 5.5488, which rounds to 5.55; 4(2 + 0.7744) = 11.0976, which rounds
    # to 11.10, not 11.09
    for symbol in ("γ", "β2"):
        row = _row("Example 1, constants", f"{symbol} = 2(2 + 0.88²)")
        assert (row["recomputed"], row["verdict"]) == ("5.5488", "reproduced")
    row = _row("Example 1, constants", "4(2 + 0.88²)")
    assert (row["recomputed"], row["verdict"]) == ("11.0976", "differs") and "11.10" in row["note"]
    # 0.88⁴ = 0.59969536: sup over |u| ≤ 0.88 of 2(2 + u⁴) is 5.19939072 < 5.5488, a valid bound, not tight
    for symbol in ("γ", "β2"):
        row = _row("Example 1, constants", f"{symbol} bounds")
        assert row["recomputed"].endswith("= 5.19939072") and row["verdict"] == "reproduced"
        assert row["note"].startswith("valid, not tight")
    # ε*/α2 = α1/(α1·2k + 2·2k) with k = 2 + 0.88² is 1/(4k) iff 4α1 = 2α1 + 4, i.e. α1 = 2; α1 is not legible
    row = _row("Example 1, constants", "ε*(α2)")
    assert row["verdict"] == "not_reproduced" and row["note"].endswith("exactly when α1 = 2")
    row = _row("Example 1, constants", "the number printed after")
    assert (row["published"], row["verdict"]) == ("0.2649", "not_reproduced")


def test_section_5_text_against_table_1():
    # Table 1's ε* = 0.0002399 s is 0.2399 ms (the text: 0.23 ms); 0.0000012 s is 1.2 µs (the text: 1.2 µs)
    row = _row("Example 2, §5 text", "ε* of region 1")
    assert row["verdict"] == "differs" and "0.24" in row["note"]
    assert _row("Example 2, §5 text", "ε* of region 2")["verdict"] == "reproduced"


def test_table_1_alpha2_fails_condition_37_where_theta1_wraps_around() -> None:
    # By hand (l1 = l2 = 1, θ3 = π/2, rates 0): the position is (cos θ1 − sin θ1, sin θ1 + cos θ1), so at
    # θ1 = −π + δ and θ̂1 = π − δ, A(θ̂) − A(θ) = (−2 sin δ, 0, 2 sin δ, 0) while θ̂ − θ = (2π − 2δ, 0, 0, 0):
    # (37) needs α2 ≤ 2·8 sin²δ/(2π − 2δ)² = 4 sin²δ/(π − δ)².
    delta = 1e-3
    bound = 4 * math.sin(delta) ** 2 / (math.pi - delta) ** 2
    for region, values in TABLE_1.items():
        row = _row(f"Example 2, Table 1, {region}", "α2 in condition (37)")
        assert row["published"] == values[1] and float(values[1]) > bound
        assert row["verdict"] == "differs" and "wraps around" in row["note"]
        recomputed = float(row["recomputed"].removeprefix("α2 ≤ "))
        assert bound <= recomputed <= bound * (1 + 1e-3)
