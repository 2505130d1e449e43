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
