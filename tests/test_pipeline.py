"""The pipeline's promises: a proof is never lost to a report, one bad request never costs the others, and
no generator failure reaches the user as a traceback."""

from __future__ import annotations

import hashlib
import json
from fractions import Fraction
from pathlib import Path

import pytest

import certify
import certify.generators
import certify.report
from certify.dsl import parse
from certify.kernel import verify_file
from certify.pipeline import check, write_outputs

TWO = """system two
state x1, x2
input u
der x1 = u
der x2 = -x2
equilibrium origin: x1 = 0, x2 = 0, u = 0
certificate kalman at origin
certificate kalman
"""


def test_a_failing_generator_is_an_inconclusive_entry_naming_the_exception(monkeypatch) -> None:
    def broken(system, request):
        raise ZeroDivisionError("division by zero")

    generators = dict(certify.generators.GENERATORS, kalman=broken)
    monkeypatch.setattr("certify.pipeline.GENERATORS", generators)
    result = check(parse(TWO, "two.sys"), samples=0)
    assert [c.verdict for c in result.certificates] == ["inconclusive", "inconclusive"]
    detail = result.certificates[0].obligations[0]["detail"]
    assert "ZeroDivisionError: division by zero" in detail
    assert result.certificates[0].headline.startswith(  # the first failing hypothesis heads it
        "not proved (inconclusive): the generator failed (ZeroDivisionError: division by zero)")


def test_one_bad_request_keeps_the_others(monkeypatch) -> None:
    # x2' = −x2 is not driven by u: rank 1 of 2 (the second row of [B AB] = [[1, 0], [0, 0]] is zero)
    real = certify.generators.GENERATORS["kalman"]
    calls = []

    def first_fails(system, request):
        calls.append(request.at)
        if request.at is not None:
            raise RuntimeError("boom")
        return real(system, request)

    generators = dict(certify.generators.GENERATORS, kalman=first_fails)
    monkeypatch.setattr("certify.pipeline.GENERATORS", generators)
    result = check(parse(TWO, "two.sys"), samples=0)
    assert calls == ["origin", None]
    failed, kept = result.certificates
    assert failed.verdict == "inconclusive" and "RuntimeError: boom" in failed.obligations[0]["detail"]
    assert kept.verdict == "verified" and kept.claims["rank"] == 1
    assert "not controllable (rank 1 of 2)" in kept.statement and kept.headline.startswith("proved: ")
    assert result.headline.startswith("1 of 2 certificates verified, 1 inconclusive; proved: ")


def test_a_report_failure_never_costs_the_proof(tmp_path: Path, monkeypatch) -> None:
    result = check(parse(TWO, "two.sys"), samples=0)

    def render_fails(*args, **kwargs):
        raise RuntimeError("typst: maximum show rule depth exceeded\n(details)")

    monkeypatch.setattr(certify.report, "write_reports", render_fails)
    written = write_outputs(result, tmp_path / "proofs", tmp_path / "reports")
    assert written.proof == tmp_path / "proofs" / "two.cert.json" and written.reports == []
    assert written.report_error == ("the report of two failed (RuntimeError: typst: maximum show rule depth "
                                    "exceeded)")
    assert verify_file(written.proof).verdict == "verified"
    document = json.loads(written.proof.read_text())
    assert [c["id"] for c in document["certificates"]] == ["kalman@origin", "kalman"]
    assert not (tmp_path / "reports").exists()


def test_source_file_is_recorded(tmp_path: Path) -> None:
    path = tmp_path / "two.sys"
    path.write_text(TWO)
    result = check(certify.load(str(path)), samples=0)
    assert result.document["source"] == {"file": "two.sys",
                                         "sha256": "sha256:" + hashlib.sha256(TWO.encode()).hexdigest()}


def test_negative_samples_are_refused() -> None:
    with pytest.raises(ValueError, match="samples"):
        check(parse(TWO, "two.sys"), samples=-1)


def test_a_local_claim_is_never_called_a_bug() -> None:
    # Vannelli–Vidyasagar type: ẋ1 = −x1 + 20000·x1²·x2, ẋ2 = −x2 is locally exponentially stable at 0
    # (A = −I), but V = |x|² rises on parts of a ±0.05 box (V̇ = −2|x|² + 80000·x1³x2 > 0 at x = (0.05,
    # 0.05)): the old fixed-box campaign called the verified certificate a BUG
    system = parse("system vv\nstate x1, x2\nder x1 = -x1 + 20000*x1^2*x2\nder x2 = -x2\n"
                   "equilibrium origin: x1 = 0, x2 = 0\ncertificate lyapunov_lmi at origin\n", "vv.sys")
    result = check(system, samples=16)
    (cert,) = result.certificates
    assert cert.verdict == "verified" and not cert.contradicted
    assert "locally exponentially stable" in cert.statement
    assert not any("BUG" in w for w in result.warnings)
    assert cert.evidence["simulation"]["claim"] == "local"


def test_several_requests_of_one_kind_all_verify() -> None:
    # ẋ1 = −x1 + x1³, ẋ2 = −x2: x1² + x2² ≤ c lies in the region of attraction for every c < 1
    # (|x1| < 1 there, so ẋ1·x1 = −x1²(1 − x1²) < 0); V = x1² + 2x2² for c < 1 likewise
    text = ("system two_v\nstate x1, x2\nder x1 = -x1 + x1^3\nder x2 = -x2\n"
            "equilibrium origin: x1 = 0, x2 = 0\n"
            "certificate region_of_attraction at origin\n"
            "certificate region_of_attraction at origin with V = x1^2 + x2^2\n"
            "certificate region_of_attraction at origin with V = x1^2 + 2*x2^2 as wide\n")
    result = check(parse(text, "two_v.sys"), samples=0)
    assert [c.id for c in result.certificates] == [
        "region_of_attraction@origin", "region_of_attraction@origin:2", "region_of_attraction@origin:wide"]
    assert [c.verdict for c in result.certificates] == ["verified"] * 3
    assert all(0.99 < float(Fraction(c.claims["level"])) <= 1 for c in result.certificates[1:])
