"""Kalman generator facts beyond the demo systems: float and exact ranks that disagree, irrational entries."""

from __future__ import annotations

from fractions import Fraction

from certify.dsl import parse
from certify.pipeline import check

NEARLY_UNCONTROLLABLE = """
system nearly
parameter d = 1/100000000000000000000
state x1, x2
input u
der x1 = x1 + u
der x2 = (1 + d)*x2 + u
certificate kalman
"""

IRRATIONAL = """
system irrational
parameter k = sqrt(2)
state q, v
input u
der q = v
der v = k*u
certificate kalman
"""


def test_float_rank_disagreement_is_a_warning_not_a_verdict():
    # Hand derivation: C = [[1, 1], [1, 1 + d]], det C = d = 1e-20 ≠ 0, so rank 2 exactly;
    # in double precision 1 + d == 1 and the SVD sees rank 1.
    [cert] = check(parse(NEARLY_UNCONTROLLABLE, "nearly.sys"), samples=0).certificates
    assert cert.verdict == "verified" and cert.claims["rank"] == 2
    assert cert.evidence["float_rank"] == 1
    assert any("disagrees" in w for w in cert.evidence["warnings"])


def test_irrational_entries_are_checked_with_balls():
    # C = [[0, √2], [√2, 0]], det C = −2: the minor is proved non-zero by arb, not by rationals.
    [cert] = check(parse(IRRATIONAL, "irrational.sys"), samples=0).certificates
    assert cert.verdict == "verified" and cert.claims["rank"] == 2
    minor = next(o for o in cert.obligations if o["name"] == "rank_lower_bound")
    assert minor["method"] == "rigorous"
    b = cert.instantiation["B"][1][0]
    assert isinstance(b, list) and 0 < Fraction(b[0]) and Fraction(b[0]) ** 2 < 2 < Fraction(b[1]) ** 2


UNCONTROLLABLE_PAIR = """
system pair
state x1, x2
input u
der x1 = x1 + u
der x2 = x2 + u
certificate kalman
"""


def test_condition_number_of_a_rank_deficient_pair_is_infinite():
    # Hand derivation: A = I, B = [1, 1]ᵀ, so C = [[1, 1], [1, 1]]: rank 1, singular values 2 and 0.
    # Its condition number σ₁/σ₂ is infinite; σ₁/σ₁ over the one non-zero singular value is 1.
    [cert] = check(parse(UNCONTROLLABLE_PAIR, "pair.sys"), samples=0).certificates
    assert cert.claims["rank"] == 1
    evidence = cert.evidence
    assert evidence["singular_values"][0] == 2.0 and abs(evidence["singular_values"][1]) < 1e-12
    assert evidence["condition_number"] == "infinite (exact rank 1 < 2)"
    assert evidence["condition_number_over_nonzero_singular_values"] == 1.0


def test_condition_number_of_a_controllable_pair():
    # q'' = u: C = [[0, 1], [1, 0]], a permutation, so both singular values are 1 and the ratio is 1.
    text = "system di\nstate q, v\ninput u\nder q = v\nder v = u\ncertificate kalman\n"
    [cert] = check(parse(text, "di.sys"), samples=0).certificates
    assert cert.claims["rank"] == 2 and cert.evidence["condition_number"] == 1.0
    assert "condition_number_over_nonzero_singular_values" not in cert.evidence


def _modes(text: str) -> list[str]:
    [cert] = check(parse(text, "modes.sys"), samples=0).certificates
    assert cert.verdict == "verified" and cert.claims["modes_complete"] is True, cert.obligations
    return list(cert.claims["uncontrollable_modes"])


def test_irrational_and_complex_modes_are_named_exactly():
    # x1' = −x1 + u; (x2, x3, x4) is the chain x2''' = 2·x2, untouched by u: its modes are the roots of
    # s³ − 2, one real (2^(1/3) = 1.2599210…) and two complex (2^(1/3)·e^(±2πi/3) = −0.6299605 ± 1.0911236i)
    modes = _modes("system cube\nstate x1, x2, x3, x4\ninput u\nder x1 = -x1 + u\nder x2 = x3\nder x3 = x4\n"
                   "der x4 = 2*x2\ncertificate kalman\n")
    assert sorted(modes) == sorted(["root of s^3 - 2 ≈ 1.259921", "root of s^3 - 2 ≈ -0.6299605 + 1.091124i",
                                    "root of s^3 - 2 ≈ -0.6299605 - 1.091124i"])
    # x2'' = a·x2 + b·x2', untouched by u, has the modes s² − b·s − a = 0: s² + s − 2 = (s − 1)(s + 2),
    # s² − 2 (±√2), s² + 2s + 5 (−1 ± 2i, by the quadratic formula)
    for rhs, expected in (("2*x2 - x3", ["1", "-2"]), ("2*x2", ["sqrt(2)", "-sqrt(2)"]),
                          ("-5*x2 - 2*x3", ["-1 + 2*i", "-1 - 2*i"])):
        text = (f"system q\nstate x1, x2, x3\ninput u\nder x1 = u\nder x2 = x3\nder x3 = {rhs}\n"
                "certificate kalman\n")
        assert sorted(_modes(text)) == sorted(expected), rhs


def test_a_defective_mode_is_counted_twice():
    # x1' = 2·x1 + x2, x2' = 2·x2, x3' = u: a 2×2 Jordan block at 2 with one eigenvector, both uncontrollable
    text = ("system j\nstate x1, x2, x3\ninput u\nder x1 = 2*x1 + x2\nder x2 = 2*x2\nder x3 = u\n"
            "certificate kalman\n")
    assert _modes(text) == ["2", "2"]
