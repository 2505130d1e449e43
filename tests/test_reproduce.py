"""`certify reproduce`: the seeds' published numbers recomputed, with a verdict per number."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import pytest
from helpers import reproduced, reproduced_rows, run_here

from certify.reproduce import CLAIMS
from certify.reproduce.claim import Printed, follows


def test_every_claim_gets_a_verdict():
    rows = reproduced()
    assert len(rows) == len(CLAIMS)
    assert {r["verdict"] for r in rows} <= {"reproduced", "differs", "not_reproduced"}


def test_seed_000_values_match_hand_derivations():
    rows = {(r["source"].rsplit(", ", 1)[1], r["quantity"]): r for r in reproduced()}
    # Hand derivations: Ex. 2.10, C = [B, AB] with B = e2, AB = e1; Ex. 2.11, B = AB = e1.
    assert rows["Ex. 2.10", "controllability matrix C = [B AB]"]["recomputed"] == "[[0, 1], [1, 0]]"
    assert rows["Ex. 2.10", "det(C)"]["recomputed"] == "-1"
    assert rows["Ex. 2.11", "controllability matrix C = [B AB]"]["recomputed"] == "[[1, 1], [0, 0]]"
    assert rows["Ex. 2.11", "rank(C)"]["recomputed"] == "1"


def test_a_wrong_published_number_is_reported_as_differing(monkeypatch):
    import certify.reproduce as reproduce
    from certify.reproduce.claim import SEED_000, Claim, equal
    from certify.reproduce.seed_000 import controllability

    wrong = Claim(SEED_000, "Ex. 2.10", "det(C)", "1", equal(lambda c: str(controllability(c).det()), "1"))
    monkeypatch.setattr(reproduce, "CLAIMS", [wrong])
    assert reproduce.reproduce_all()[0]["verdict"] == "differs"


def test_cli_json_is_only_json(capfd):
    proc = run_here(capfd, "reproduce", "--json")
    assert proc.returncode == 1, proc.stderr  # seed 001 publishes a critical delay that differs
    claims = json.loads(proc.stdout)["claims"]
    assert all(set(c) == {"source", "quantity", "published", "recomputed", "verdict", "note"} for c in claims)
    assert all(c["note"] for c in claims if c["verdict"] != "reproduced")
    assert {"differs", "not_reproduced"} <= {c["verdict"] for c in claims}


def test_seed_001_example_1_against_hand_derivations():
    sources = {"seed 001, Example 1", "seed 001, Example 1, delay model (28)"}
    rows = {r["quantity"]: r for r in reproduced_rows("001") if r["source"] in sources}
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
    (row,) = [r for r in reproduced_rows("001") if r["source"].startswith(f"seed 001, {source}")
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


# Seed 001 Table 1 (lines ~1000–1030), transcribed here independently of certify/reproduce/seed_001.py:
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
        rows = [r for r in reproduced_rows(f"001, Example 2, Table 1, {region}")
                if "certified" in r["quantity"]]
        assert [r["published"] for r in rows] == list(values)
        assert all(r["verdict"] == "not_reproduced" and r["note"] for r in rows)
    for region, values in TABLE_2.items():
        rows = reproduced_rows(f"001, Example 2, Table 2, {region}")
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


# Seed 002 §4 and appendices C–D. Hand facts for sta.sys's gains α1 = 3, α2 = 2 and smc_dynamic.sys's
# (z1, ω) block A = [[−1, −1], [1, −2]], B = (1, 0).
def _row_002(source: str, quantity_starts: str = "") -> dict[str, str]:
    (row,) = [r for r in reproduced_rows("002") if r["source"] == f"seed 002, {source}"
              and r["quantity"].startswith(quantity_starts)]
    return row


def _lyapunov_residual(a: list[list[Fraction]], p: list[list[Fraction]]) -> list[list[Fraction]]:
    """AᵀP + PA + I, by hand-written loops over Fractions."""
    n = len(a)
    return [[sum(a[k][i] * p[k][j] + p[i][k] * a[k][j] for k in range(n)) + (i == j) for j in range(n)]
            for i in range(n)]


def _p_s_closed_form(a1: Fraction, a2: Fraction) -> list[list[Fraction]]:
    return [[(a2 + 1) / a1, Fraction(-1)], [Fraction(-1), (a1**2 + a2 + 1) / (a1 * a2)]]


@pytest.mark.parametrize("a1, a2", [(3, 2), (1, 1), (Fraction(1, 3), 7), (5, Fraction(1, 2))])
def test_seed_002_p_s_closed_form_solves_the_lyapunov_equation(a1, a2):
    a1, a2 = Fraction(a1), Fraction(a2)
    a_s = [[-a1 / 2, Fraction(1, 2)], [-a2 / 2, Fraction(0)]]
    p = _p_s_closed_form(a1, a2)
    assert _lyapunov_residual(a_s, p) == [[0, 0], [0, 0]]
    assert p[0][0] > 0 and p[0][0] * p[1][1] - 1 > 0
    from certify.reproduce.sliding import ALPHA1, ALPHA2, p_s
    assert p_s().subs({ALPHA1: a1, ALPHA2: a2}).tolist() == p


def test_seed_002_p_s_row():
    row = _row_002("§4.2.3, (4.29)")
    assert row["verdict"] == "reproduced" and "p12 = -1" in row["recomputed"]
    assert "p11 = (α2 + 1)/α1" in row["recomputed"] and "p22 = (α1^2 + α2 + 1)/(α1*α2)" in row["recomputed"]


def test_seed_002_s_max_is_c():
    # P_s = [[1, −1], [−1, 2]] at (3, 2): det 1, k(1) = 1/2, P_s⁻¹ = [[2, 1], [1, 1]], max ζ1² = k·2 = 1
    row = _row_002("§4.2.3, (4.32)–(4.33), sta.sys")
    assert row["verdict"] == "reproduced" and row["recomputed"] == "k = 1/2, max |s| = k·(P_s⁻¹)_11 = 1"


@pytest.mark.parametrize("c, mu", [(Fraction(1, 4), Fraction(1, 4)), (Fraction(1, 4), Fraction(1)),
                                   (Fraction(1), Fraction(1, 4)), (Fraction(1), Fraction(1)),
                                   (Fraction(4), Fraction(1, 4)), (Fraction(4), Fraction(1))])
def test_seed_002_printed_v_bound_against_the_ellipse(c, mu):
    # p11/p22 = 1/2: the printed bound is sqrt(1/2)·c/μ; the true max of ζ2 on ζᵀP_sζ = k = c/2 is
    # sqrt(k·(P_s⁻¹)_22) = sqrt(c/2), so max |v| = sqrt(c/2)/μ: at c = 1/4, sqrt(1/2)/4 < sqrt(1/8)
    printed, true = math.sqrt(0.5) * float(c) / float(mu), math.sqrt(float(c) / 2) / float(mu)
    # a second method: sample the boundary ζ = sqrt(k)·L⁻ᵀ(cos θ, sin θ), P_s = LLᵀ (Cholesky by hand)
    k = float(c) / 2
    l11, l21, l22 = 1.0, -1.0, 1.0  # [[1, −1], [−1, 2]] = [[1, 0], [−1, 1]]·[[1, −1], [0, 1]]
    sampled = 0.0
    for i in range(20000):
        u, w = math.cos(2 * math.pi * i / 20000), math.sin(2 * math.pi * i / 20000)
        z2 = w / l22
        z1 = (u - l21 * z2) / l11
        assert abs(z1 * z1 - 2 * z1 * z2 + 2 * z2 * z2 - 1) < 1e-12
        sampled = max(sampled, math.sqrt(k) * abs(z2) / float(mu))
    assert abs(sampled - true) < 1e-6 * true
    (row,) = [r for r in reproduced_rows("002")
              if r["quantity"] == f"|v| over Γ_{{c,μ}} at c = {c}, μ = {mu}"]
    lo, hi = _enclosure(row["recomputed"].split(" ∈ ")[1].split(";")[0])
    assert lo <= true <= hi
    if c < 1:
        assert printed < true and row["verdict"] == "differs" and "not an upper bound" in row["note"]
    elif c == 1:
        assert row["verdict"] == "reproduced" and abs(printed - true) < 1e-15
    else:
        assert printed > true and row["verdict"] == "reproduced"
        assert row["note"].startswith("valid, not tight")


# (z1, ω) block: AᵀP + PA = −I gives P = [[4/9, −1/18], [−1/18, 5/18]] (solved by hand: the (2, 2) entry
# reads −2b... the three equations −2a + 2b = −1, −a − 3b + d = 0 ... checked below by the residual)
P_SMC = [[Fraction(4, 9), Fraction(-1, 18)], [Fraction(-1, 18), Fraction(5, 18)]]
A_SMC = [[Fraction(-1), Fraction(-1)], [Fraction(1), Fraction(-2)]]


def _smc_numbers() -> tuple[float, float, list[float]]:
    p = [[float(x) for x in row] for row in P_SMC]
    tr, det = p[0][0] + p[1][1], p[0][0] * p[1][1] - p[0][1] ** 2
    lam_min, lam_max = (tr - math.sqrt(tr * tr - 4 * det)) / 2, (tr + math.sqrt(tr * tr - 4 * det)) / 2
    return lam_min, lam_max, [p[0][0], p[1][0]]  # PB = first column


def _max_vdot_on_level(level: float, c: float) -> float:
    """max of V̇ = −|y|² + 2yᵀPB·s over the ellipse yᵀPy = level and s = ±c, by sampling."""
    _, _, pb = _smc_numbers()
    p = [[float(x) for x in row] for row in P_SMC]
    best = -math.inf
    for i in range(20000):
        th = 2 * math.pi * i / 20000
        d = (math.cos(th), math.sin(th))
        t = math.sqrt(level / (p[0][0] * d[0] ** 2 + 2 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] ** 2))
        y = (t * d[0], t * d[1])
        best = max(best, -(y[0] ** 2 + y[1] ** 2) + 2 * abs(y[0] * pb[0] + y[1] * pb[1]) * c)
    return best


def test_seed_002_smc_block_p():
    assert _lyapunov_residual(A_SMC, P_SMC) == [[0, 0], [0, 0]]
    from certify.reproduce.sliding import iss_block
    assert iss_block()[2].tolist() == P_SMC


@pytest.mark.parametrize("c", [Fraction(1, 4), Fraction(1), Fraction(4)])
def test_seed_002_a_of_4_23_is_too_small_and_4_34_suffices(c):
    lam_min, lam_max, pb = _smc_numbers()
    norm = math.hypot(*pb)
    a_23, a_34 = 2 * lam_min * norm, 2 * math.sqrt(lam_max) * norm
    assert _max_vdot_on_level((a_23 * float(c)) ** 2, float(c)) > 0.01 * float(c) ** 2  # V̇ > 0 somewhere
    assert _max_vdot_on_level((a_34 * float(c)) ** 2, float(c)) < 0  # V̇ < 0 on the whole boundary
    row = _row_002("§4.2.2, (4.23), smc_dynamic.sys")
    assert row["verdict"] == "differs"
    lo, hi = _enclosure(row["recomputed"].split(";")[0].removeprefix("a = "))
    assert lo <= a_23 <= hi
    # the witness y = t·PB, s = c: V̇ = t(2c − t)|PB|² > 0 for t < 2c, t = a·c/sqrt(PBᵀP·PB)
    p = [[float(x) for x in r] for r in P_SMC]
    ppb = [p[0][0] * pb[0] + p[0][1] * pb[1], p[1][0] * pb[0] + p[1][1] * pb[1]]
    t = a_23 / math.sqrt(pb[0] * ppb[0] + pb[1] * ppb[1])
    assert 0 < t < 2
    lo, hi = _enclosure(row["recomputed"].split("t = ")[1].split("·c")[0])
    assert lo <= t <= hi
    row = _row_002("§4.2.3, (4.34), smc_dynamic.sys")
    assert row["verdict"] == "reproduced"
    lo, hi = _enclosure(row["recomputed"].split(" (")[0].removeprefix("a = "))
    assert lo <= a_34 <= hi


def test_seed_002_d7_needs_the_a_of_4_34():
    lam_min, lam_max, pb = _smc_numbers()
    # λmin ≈ 0.261 < λmax^(1/2) ≈ 0.679: λmax^(−1/2)·2λmin‖PB‖ < 2‖PB‖
    assert lam_min < math.sqrt(lam_max)
    row = _row_002("appendix D, (D.7)–(D.8), smc_dynamic.sys")
    assert row["verdict"] == "differs"
    lo, hi = _enclosure(row["recomputed"].split("= ")[-1])
    assert lo <= 2 * lam_min * math.hypot(*pb) / math.sqrt(lam_max) <= hi


def _stand_in(mu_max: Fraction | None = None):
    import sympy

    from certify.reproduce.sliding import StaData
    # |Δ| ≤ 1/2 + 1/5 + 1/10, |∂_eΔ·f_e| = |e2|/2 ≤ 1/2, |∂_zΔ| ≤ 1/5 on the oscillator's unit circle
    constants = {"delta": Fraction(4, 5), "delta_t": Fraction(1, 2), "delta_z": Fraction(1, 5)}
    return StaData(Fraction(3), Fraction(2), Fraction(1, 5), Fraction(1), sympy.Matrix(A_SMC),
                   sympy.Matrix(P_SMC), None, constants, mu_max, "test")


def _hand_gains() -> tuple[float, float, float]:
    """U_max, μ0 and μ1 by hand for α = (3, 2), c = 1, δ = 4/5, δ_t = 1/2, δ_z = 1/5, c_ω² = 4λmax(P)‖PB‖²."""
    # P_s = [[1, −1], [−1, 2]], ‖P_sB_s‖ = √5, λmin(P_s) = (3 − √5)/2, k = 1/2, p11/p22 = 1/2
    _, lam_max, pb = _smc_numbers()
    level = 4 * lam_max * (pb[0] ** 2 + pb[1] ** 2)
    # U_max = max |s − z1 − ω| + |−s + 3ω| over |s| ≤ 1, yᵀPy ≤ level: sample the boundary (s = ±1)
    p = [[float(x) for x in r] for r in P_SMC]
    u_max = 0.0
    for i in range(20000):
        th = 2 * math.pi * i / 20000
        d = (math.cos(th), math.sin(th))
        t = math.sqrt(level / (p[0][0] * d[0] ** 2 + 2 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] ** 2))
        z1, w = t * d[0], t * d[1]
        for s in (-1.0, 1.0):
            u_max = max(u_max, abs(s - z1 - w) + abs(-s + 3 * w))
    mu0 = math.sqrt(0.5 / ((3 - math.sqrt(5)) / 2)) / (0.8 * math.sqrt(5))
    gamma = mu0 * (0.5 + 0.2 * u_max + 0.2 * 0.8) + 0.2 * (3 + math.sqrt(0.5))
    return u_max, mu0, 1 / (2 * gamma * math.sqrt(5))


def test_seed_002_mu_conditions_against_hand_arithmetic(monkeypatch):
    import certify.reproduce.sliding as sliding

    monkeypatch.setattr(sliding, "sta_data", _stand_in)
    u_max, mu0, mu1 = _hand_gains()
    shown, verdict, _ = sliding.u_max_row()
    lo, hi = _enclosure(shown.split(" with ")[0].removeprefix("U_max = "))
    assert abs(u_max - (lo + hi) / 2) < 1e-4 and verdict == "reproduced"
    shown, verdict, note = sliding.mu0_row()
    assert verdict == "not_reproduced" and "P0B0 is not defined" in note
    lo, hi = _enclosure(shown.split(" with")[0].removeprefix("μ0 = "))
    assert lo <= mu0 <= hi
    shown, verdict, note = sliding.theorem_4_row()
    lo, hi = _enclosure(shown.split(" (")[0].removeprefix("min(μ0, μ1) = "))
    assert abs(min(mu0, mu1) - (lo + hi) / 2) < 1e-4 and mu1 < mu0
    assert verdict == "not_reproduced" and "no μ_max" in note
    # μ1 ≈ 0.109 < 1/5: sta.sys's μ is outside the seed's condition
    assert min(mu0, mu1) < 0.2 and "μ = 1/5 does not satisfy" in note


@pytest.mark.parametrize("mu_max, verdict",
                         [(Fraction(1, 20), "not_reproduced"), (Fraction(1, 5), "reproduced")])
def test_seed_002_theorem_4_beside_the_certified_mu_max(monkeypatch, mu_max, verdict):
    import certify.reproduce.sliding as sliding

    monkeypatch.setattr(sliding, "sta_data", lambda: _stand_in(mu_max))
    _, _, mu1 = _hand_gains()  # ≈ 0.109: above 1/20, below 1/5
    assert mu_max < mu1 if verdict == "not_reproduced" else mu1 < mu_max
    _, got, note = sliding.theorem_4_row()
    assert got == verdict
    assert ("not certified" in note) == (verdict == "not_reproduced")


def test_seed_002_appendix_c_against_hand_facts():
    # (C.9): d/dt(−A z_r ξ) = −A(ż_r ξ + z_r ξ̇); at A = k_p = k_I = 1, u0 = z_r = ∂_rV1 = 0, ξ = 1 it is −1,
    # the printed terms give −1/2
    assert _row_002("appendix C, (C.9)")["verdict"] == "differs"
    # (C.14): x² + xy + ½y² = (x + y/2)² + y²/4 ≥ 0 (true); ½x² + xy + ½y² = ½(x + y)² is the sharp form
    # (C = 1/2), and x² + xy + ¼y² = (x + y/2)² (ξ² coefficient −3/4)
    row = _row_002("appendix C, (C.14)")
    assert row["verdict"] == "reproduced" and "can be 1/2" in row["note"] and "−3/4·A·k_I·ξ²" in row["note"]
    assert (0.49 - 1 + 0.5) < 0  # C = 0.49 fails at x = 1, y = −1: 1/2 is sharp
    # (C.48): (3/2)^(2/3) ≈ 1.31 < 3/2, so (3/2)V ≤ (3/2)^(2/3)V is false for V > 0
    assert 1.5 ** (2 / 3) < 1.5 and _row_002("appendix C, (C.48)")["verdict"] == "differs"
    # (C.50), (C.52): best d/(A k_I) = (2/3)^(2/3) ≈ 0.7631; 2/3 and 1/4 are below it
    best = (2 / 3) ** (2 / 3)
    for source, d in (("appendix C, (C.50)", 2 / 3), ("appendix C, (C.46), (C.52)", 1 / 4)):
        row = _row_002(source)
        assert row["verdict"] == "reproduced" and row["note"].startswith("valid, not tight")
        lo, hi = _enclosure(row["recomputed"].split(" ∈ ")[1].split("·")[0])
        assert lo <= best <= hi
        lo, hi = _enclosure(row["note"].split("which is ")[1].split(" times")[0])
        assert lo <= best / d <= hi
    assert _row_002("appendix C, (C.22)")["verdict"] == "not_reproduced"


def test_seed_002_rows_say_when_a_system_file_does_not_load(tmp_path, monkeypatch):
    import certify.reproduce.sliding as sliding

    (tmp_path / "sta.sys").write_text("system sta\nstate x,\n")
    monkeypatch.setattr(sliding, "SYSTEMS_DIR", tmp_path)
    monkeypatch.setattr(sliding, "STA_PROOF", tmp_path / "sta.cert.json")  # no proof: the file decides
    caches = (sliding.parameters, sliding.iss_block, sliding.sta_data)
    for cached in caches:
        cached.cache_clear()
    try:
        rows = [c.evaluate(None) for c in CLAIMS if c.source == "seed 002" and "sta.sys" in c.example]
    finally:
        for cached in caches:
            cached.cache_clear()
    assert rows and all(v == "not_reproduced" for _, v, _ in rows)
    assert all("sta.sys" in note and "\n" not in note for _, _, note in rows)


def test_seed_002_time_scaling_and_homogeneity_degrees():
    # (4.12) by hand: y_r(t) = z_r(t/λ) (D_λ's last entry is 1), so ẏ_r = ż_r(t/λ)/λ = (u_λ + Δ_λ)/λ; with
    # D_λ = diag(λ^r, …, λ), y_r = λz_r(t/λ) and ẏ_r = u_λ + Δ_λ
    row = _row_002("§4.2.1, (4.12)")
    assert row["verdict"] == "differs" and row["recomputed"].endswith("ẏ_r = (Δ_λ + u_λ)/λ")
    assert "diag(λ^r, …, λ) instead, (4.12) holds" in row["note"]
    # p + (r + 1)κ = 0: p_(r+1) = p + rκ = −κ, p_r = −2κ. α = 1 + κ/(−2κ) = 1/2; deg ∂_rV1 = 2p_(r+1) − p_r
    # = p + (r + 1)κ identically; deg W = 3p_(r+1) = −3κ = p_r + p_(r+1), but not identically: at p = 1,
    # κ = −1/4, r = 2, 3(1 − 1/2) = 3/2 ≠ (1 − 1/4) + (1 − 1/2) = 5/4
    assert _row_002("§4.2.1, §4.3.1")["verdict"] == "reproduced"
    assert _row_002("§4.2.1", "degree of ∂_rV1")["recomputed"].endswith("identically")
    assert _row_002("§4.2.1, (4.16)")["verdict"] == "reproduced"
    row = _row_002("appendix C, (C.8)")
    assert row["verdict"] == "reproduced" and row["recomputed"].endswith("when p = −(r + 1)κ")
    from certify.reproduce.sliding import R, degrees, weight
    assert degrees(weight(R), weight(R + 1), True)[1] == "differs"  # p_r ≠ p_(r+1) since κ ≠ 0


def test_seed_002_least_a_of_the_iss_block_by_sampling():
    # V̇ > 0 exactly inside the disks |y ∓ PB| < ‖PB‖ (c = 1): the least level is the maximum of yᵀPy on
    # their boundary, sampled here; it lies between (4.23)'s a² and (4.34)'s a²
    lam_min, lam_max, pb = _smc_numbers()
    p = [[float(x) for x in r] for r in P_SMC]
    radius = math.hypot(*pb)
    best = 0.0
    for i in range(200000):
        th = 2 * math.pi * i / 200000
        y = (pb[0] + radius * math.cos(th), pb[1] + radius * math.sin(th))
        best = max(best, p[0][0] * y[0] ** 2 + 2 * p[0][1] * y[0] * y[1] + p[1][1] * y[1] ** 2)
    least = math.sqrt(best)
    assert 2 * lam_min * radius < least < 2 * math.sqrt(lam_max) * radius
    # just below the least level, the sampled boundary has V̇ > 0; at it, V̇ ≤ 0 (to sampling accuracy)
    assert _max_vdot_on_level(0.99 * best, 1.0) > 0 and _max_vdot_on_level(1.01 * best, 1.0) < 0
    note = _row_002("§4.2.3, (4.34), smc_dynamic.sys")["note"]
    lo, hi = _enclosure(note.split("exactly when a ≥ ")[1])
    assert lo - 1e-9 <= least <= hi + 1e-9 and hi - lo < 1e-5


def test_seed_002_d3_lacks_the_factor_s():
    # d/dt s²/2 = s·ṡ = −ρ|s| + sΔ; the printed −ρ|s| + Δ at s = 1/2, Δ = δ is −ρ/2 + δ > −(ρ − δ)/2
    row = _row_002("appendix D, (D.3)")
    assert row["verdict"] == "differs" and "by δ/2" in row["note"]


def test_seed_002_reads_only_a_verified_sliding_mode_certificate(tmp_path):
    from certify.reproduce.claim import verified

    assert verified(tmp_path / "sta.cert.json") == (None, "sta.cert.json is not generated yet")
    (tmp_path / "bad.cert.json").write_text("{")
    cert, why = verified(tmp_path / "bad.cert.json")
    assert cert is None and why.startswith("bad.cert.json: ") and "\n" not in why
    proofs = Path(__file__).resolve().parents[1] / "proofs"
    (tmp_path / "other.cert.json").write_text((proofs / "double_integrator.cert.json").read_text())
    assert verified(tmp_path / "other.cert.json") == (None, "other.cert.json has no verified sliding_mode "
                                                              "certificate")


def test_seed_002_theorem_5_gain_needs_more_than_k_p_at_least_1():
    # ξ_max·δ̄ = 1, |V_Umax| = 1: the bound 1 − 1/(k_p − 1) is −1 at k_p = 3/2 ≥ 1, positive only for k_p > 2
    assert 1 - 1 / (1.5 - 1) < 0 and 1 - 1 / (2.5 - 1) > 0
    row = _row_002("§4.3.1, Theorem 5, (4.60)")
    assert row["verdict"] == "differs" and "k_p > 1 + ξ_max·δ̄/|V_Umax|" in row["note"]


def _hand_gains_from(constants: dict[str, float], level: float) -> tuple[float, float]:
    """μ0 and μ1 by hand (floats) for α = (3, 2), c = 1 and the (z1, ω) set {yᵀP_SMC y ≤ level}."""
    p = [[float(x) for x in r] for r in P_SMC]
    u_max = 0.0  # |s − z1 − ω| + |−s + 3ω| on |s| = 1 and the ellipse's boundary, sampled
    for i in range(20000):
        th = 2 * math.pi * i / 20000
        d = (math.cos(th), math.sin(th))
        t = math.sqrt(level / (p[0][0] * d[0] ** 2 + 2 * p[0][1] * d[0] * d[1] + p[1][1] * d[1] ** 2))
        for s in (-1.0, 1.0):
            u_max = max(u_max, abs(s - t * d[0] - t * d[1]) + abs(-s + 3 * t * d[1]))
    delta, delta_t, delta_z = constants["delta"], constants["delta_t"], constants["delta_z"]
    mu0 = math.sqrt(0.5 / ((3 - math.sqrt(5)) / 2)) / (delta * math.sqrt(5))
    gamma = mu0 * (delta_t + delta_z * u_max + delta_z * delta) + delta_z * (3 + math.sqrt(0.5))
    return mu0, 1 / (2 * gamma * math.sqrt(5))


def test_seed_002_theorem_4_with_sta_s_verified_certificate(tmp_path, monkeypatch, capfd):
    import certify.reproduce.sliding as sliding

    proc = run_here(capfd, "check", "systems/sta.sys", "--proofs", str(tmp_path), "--no-reports", "--samples",
                    "0", "--json")
    assert proc.returncode == 0, proc.stderr
    proof = tmp_path / "sta.cert.json"
    (cert,) = json.loads(proof.read_text())["certificates"]
    inst, claims = cert["instantiation"], cert["claims"]
    assert inst["gains"]["alpha1"] == "3" and inst["gains"]["alpha2"] == "2" and inst["level"] == "1"
    assert inst["iss"][0]["P"] == [[str(x) for x in r] for r in P_SMC]
    constants = {k: float(Fraction(claims[k])) for k in ("delta", "delta_t", "delta_z")}
    mu0, mu1 = _hand_gains_from(constants, float(Fraction(inst["iss"][0]["level"])))
    mu_max = float(Fraction(claims["mu_max"]))
    assert abs(min(mu0, mu1) - mu_max) > 1e-3  # the data decide the verdict
    monkeypatch.setattr(sliding, "STA_PROOF", proof)
    sliding.sta_data.cache_clear()
    try:
        shown, verdict, note = sliding.theorem_4_row()
        assert verdict == ("reproduced" if min(mu0, mu1) < mu_max else "not_reproduced")
        assert "verified by the kernel" in note
        lo, hi = _enclosure(shown.split(" (")[0].removeprefix("min(μ0, μ1) = "))
        assert abs(min(mu0, mu1) - (lo + hi) / 2) < 1e-4
        # a tampered claim is rejected by the kernel, and the row falls back to the stand-ins
        claims["mu_max"] = "1/2"
        proof.write_text(json.dumps({**json.loads(proof.read_text()), "certificates": [cert]}))
        sliding.sta_data.cache_clear()
        assert "has no verified sliding_mode certificate" in sliding.theorem_4_row()[2]
    finally:
        sliding.sta_data.cache_clear()


def test_seed_002_host_theorem_1_row_reads_the_verified_r2_certificate():
    row = _row_002("§4.2.1, Theorem 1, host_r2.sys")
    proof = Path(__file__).parent.parent / "proofs" / "host_r2.cert.json"
    claims = json.loads(proof.read_text())["certificates"][0]["claims"]
    a, d, c = (Fraction(claims[k]) for k in ("A", "d", "c"))
    # at z = 0, |ξ| = 1 (k_I = 1, host_r2.sys): Ẇ = −A·k_I·ξ², W^(2/3) = 1/2, so d ≤ 2·A·k_I; c ≤ 2/3 by hand
    assert 0 < d <= 2 * a and c <= Fraction(2, 3) and f"2·A·k_I = {float(2 * a):.6g}" in row["note"]
    assert row["verdict"] == "reproduced" and f"A = {float(a):.6g}" in row["recomputed"]
    assert f"A·k_I/4 = {float(a / 4):.6g}" in row["note"]
