"""Reports of real systems: what was proved at a glance, truthful labels, byte-for-byte determinism."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
from helpers import ROOT, kalman_report, parse_html, pdf_text, squeeze

from certify.dsl import load
from certify.generators import OPTIONS
from certify.pipeline import check
from certify.report import render_html, render_pdf, write_reports
from certify.report.data import TRUSTED
from certify.results import CheckResult


@pytest.fixture(scope="module")
def uncontrollable() -> CheckResult:
    return check(load(str(ROOT / "systems" / "uncontrollable.sys")), samples=0)


def test_uncontrollable_headline_says_not_controllable(uncontrollable: CheckResult,
                                                       tmp_path: Path) -> None:
    statement = uncontrollable.certificates[0].statement
    assert "not controllable" in statement  # the kernel's words (certify.kernel.statements)
    html_path, pdf_path = write_reports(uncontrollable.report, tmp_path, "proofs/uncontrollable.cert.json")
    root = parse_html(html_path.read_text(encoding="utf-8"))
    assert "not controllable" in root.find("p", "headline", id="headline").text()
    card = root.find("article", "cert")
    assert card.find("h3", "headline").text() == f"proved: {statement}"
    assert card.find("span", "badge").text() == "kernel: verified"
    assert "not controllable" not in card.find("p", "theorem").text()  # the citation is only a reference
    assert card.find("span", "citation").text().startswith("Reference: ")
    text = squeeze(pdf_text(pdf_path.read_bytes()))
    assert squeeze(f"proved: {statement}") in text
    assert squeeze("not controllable") in squeeze(uncontrollable.report["headline"])
    assert text.index(squeeze(uncontrollable.report["headline"])) < text.index("uncontrollable_modes")


def test_headlines_are_composed_when_the_report_has_none() -> None:
    report = copy.deepcopy(kalman_report())
    report["certificates"][0]["statement"] = "the pair (A, B) is controllable (rank 2 of 2)"
    report["certificates"].append({"id": "lyapunov_lmi", "kind": "lyapunov_lmi", "verdict": "inconclusive",
                                   "statement": "the LMI margin was too large"})
    root = parse_html(render_html(report))
    assert root.find("p", "headline", id="headline").text() == (
        "2 certificates: 1 verified, 1 inconclusive; proved: the pair (A, B) is controllable (rank 2 of 2)")
    assert [h.text() for h in root.find_all("h3", "headline")] == [
        "proved: the pair (A, B) is controllable (rank 2 of 2)",
        "not proved (inconclusive): the LMI margin was too large"]


def test_every_kind_says_what_is_trusted_and_what_is_checked() -> None:
    assert set(OPTIONS) <= set(TRUSTED)
    for kind, (trusted, checked) in TRUSTED.items():
        assert trusted and checked, kind
        assert not trusted.lower().startswith("trusted") and not checked.lower().startswith("checked"), kind
    assert "branch-and-bound" in TRUSTED["interval_lyapunov"][1] and "ball" in TRUSTED["interval_lyapunov"][1]


def test_kalman_card_is_not_simulated_and_says_why(uncontrollable: CheckResult) -> None:
    cert = uncontrollable.report["certificates"][0]
    assert cert["simulation"] == {"skipped": "a rank condition certifies no set of states to sample "
                                             "trajectories from"}
    card = parse_html(render_html(uncontrollable.report)).find("article", "cert")
    section = card.find("div", "simulation")
    assert section.find("p", "not-simulated").text().startswith("Not simulated: a rank condition")
    assert "No counterexample" not in card.text()
    trusted = card.find("div", "trusted").text()
    assert "Trusted, not checked: the Kalman rank theorem" in trusted and "Trusted: " not in trusted
    text = squeeze(pdf_text(render_pdf(uncontrollable.report)))
    assert squeeze("Not simulated: a rank condition") in text and "Nocounterexample" not in text


def _rendered(report: dict[str, Any], out: Path) -> tuple[bytes, bytes]:
    html, pdf = write_reports(report, out, "proofs/cubic_roa.cert.json")
    return html.read_bytes(), pdf.read_bytes()


def test_reports_are_byte_for_byte_deterministic(tmp_path: Path) -> None:
    system = load(str(ROOT / "systems" / "cubic_roa.sys"))
    first, second = check(system, samples=6), check(system, samples=6)
    assert first.certificates[0].plots  # the simulation's SVG plots are part of what must not change
    a, b = _rendered(first.report, tmp_path / "a"), _rendered(second.report, tmp_path / "b")
    assert a == b
    assert a == _rendered(first.report, tmp_path / "a")
    provenance = first.report["provenance"]
    assert "generated" not in provenance and "timings" not in provenance
    cert = first.report["certificates"][0]
    assert not [k for k in (*cert["simulation"], *cert["evidence"]) if k.endswith("seconds")]
    html = a[0].decode()
    assert not re.search(r"\d{4}-\d{2}-\d{2}T\d{2}:\d{2}", html) and "timings" not in html
    assert b"/CreationDate" not in a[1] and b"/ModDate" not in a[1]


@pytest.mark.slow
def test_pendulum_pdf_has_few_pages_and_summarises_its_cover(tmp_path: Path) -> None:
    result = check(load(str(ROOT / "systems" / "pendulum.sys")))
    _, pdf_path = write_reports(result.report, tmp_path, "proofs/pendulum.cert.json")
    pdf = pdf_path.read_bytes()
    assert len(re.findall(rb"/Type\s*/Page\b", pdf)) < 6
    leaves = result.certificates[1].evidence["leaves"]
    text = squeeze(pdf_text(pdf))
    assert f"leaves{leaves}" in text and "outside" in text and "bisectionsatmost" in text


def test_a_scenario_sweep_is_shown_as_evidence() -> None:
    from certify.report.simulation import sweep_note

    evidence = {"epsilon_sweep": {"critical_epsilon": 0.1, "first_failure": {
        "epsilon": 0.2, "outcome": "singular", "stopped": "hit the singular manifold 1 + 4*u^3*x = 0"}}}
    assert sweep_note(evidence) == ("ε sweep (evidence, not proof): converged for every grid ε ≤ 0.1; at "
                                     "ε = 0.2: hit the singular manifold 1 + 4*u^3*x = 0")
    assert sweep_note({}) == "" and sweep_note({"epsilon_sweep": {"critical_epsilon": None}}).endswith(
        "no grid ε converged")
