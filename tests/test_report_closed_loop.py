"""What a new user needs from a report (issue 18.2–18.5): the closed loop, summaries of nested data, the
system's own names on cover tables, and why an expected failure failed.

The facts asserted come from elsewhere than the report code: the ``feedback`` lines as the system files
write them (read here with a regular expression), the certificates in proofs/ (the crane's law is
recombined from its factored form and evaluated by the kernel against the certified text), the box the
sliding-mode kernel covers (docs/formats.md), and the order of the HOST faces (docs/formats.md).
"""

from __future__ import annotations

import json
import random
import re
from fractions import Fraction
from types import SimpleNamespace
from typing import Any

import pytest
from flint import arb, fmpq
from helpers import ROOT, parse_html, pdf_text, squeeze

from certify.dsl import load
from certify.kernel import evaluate, parse_expression
from certify.report import render_html, render_index, render_pdf
from certify.report.data import _cover_frames, system_data
from certify.report.law import factor, skeleton
from certify.report.model import build_view
from certify.report.source import statements

FEEDBACK = re.compile(r"^feedback\s+(\w+)\s*=\s*([^#\n]+)", re.M)
WITH_FEEDBACK = sorted(p.name for p in (ROOT / "systems").glob("*.sys") if FEEDBACK.search(p.read_text()))


def system_report(name: str, certificates: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """A report of ``systems/NAME.sys`` with its system part as the pipeline builds it."""
    system = load(str(ROOT / "systems" / name))
    return {"system": system_data(system, system.canonical()), "verdict": "verified",
            "certificates": certificates or []}


def written(text: str) -> str:
    """An expression as the report's text shows it: no spaces, no ``^`` (exponents are superscripts)."""
    return squeeze(text).replace("^", "")


def test_every_system_with_feedback_has_some() -> None:
    assert len(WITH_FEEDBACK) >= 5 and "arm_ik.sys" in WITH_FEEDBACK


@pytest.mark.parametrize("name", WITH_FEEDBACK)
def test_closed_loop_shows_the_laws_as_the_file_writes_them(name: str) -> None:
    report = system_report(name)
    laws = FEEDBACK.findall((ROOT / "systems" / name).read_text())
    root = parse_html(render_html(report))
    section = root.find("div", "closed-loop")
    shown = {li.attrs["data-input"]: li for li in section.find_all("li", "law")}
    assert set(shown) == {u for u, _ in laws}
    for u, law in laws:
        line = shown[u].text()
        assert written(law) in written(line), (u, law, line)
        assert f"{name}:" in line  # where it is written
    pdf = squeeze(pdf_text(render_pdf(report))).replace("?", "")  # the text of a superscript's run
    for u, law in laws:
        assert written(f"{u} = {law}") in pdf


def test_a_law_built_from_lets_shows_them_and_the_expanded_form_collapsed() -> None:
    report = system_report("arm_ik.sys")
    root = parse_html(render_html(report))
    u1 = root.find("li", "law", data_input="u1")
    expanded = u1.find("details", "expanded")
    assert "open" not in expanded.attrs
    # What the kernel reads: the canonical law, every let inlined (no let name left).
    canonical = dict(load(str(ROOT / "systems" / "arm_ik.sys")).canonical()["feedback"])["u1"]
    assert written(canonical) in written(expanded.text())
    assert not re.search(r"\bH11h\b|\bv1\b", expanded.find("p", "formula").text())
    lets = root.find("details", "lets")
    names = [li.find("span", "lhs").text() for li in lets.find_all("li")]
    for name in ("hh", "G1h", "H11h", "H13h", "v1", "v3", "H11", "H13", "H33", "h", "G1", "G3"):
        assert name in names  # the law's lets, and the plant's lets they use
    assert "Hdelta" in names  # used by the written der lines of the plant


def test_newton_flow_is_its_line_not_a_page_of_formula() -> None:
    view = build_view(system_report("arm_ik.sys"))
    newton = [e for e in view["system"]["dynamics"] if e["kind"] == "newton"]
    assert len(newton) == 1
    assert newton[0]["lhs"] == "eps·d/dt (theta1h, theta2h, theta3h, theta4h)"
    assert "".join(s.get("text", "") for s in newton[0]["written"]) == "Ah - A"
    html = render_html(system_report("arm_ik.sys"))
    li = parse_html(html).find("li", "newton")
    assert "open" not in li.find("details", "expanded").attrs


def _value(text: str, env: dict[str, Any]) -> Any:
    return evaluate(parse_expression(text), env)


def _recombined(form: str, parts: list[tuple[str, str]]) -> str:
    """The kernel-grammar text of a factored form: each named part put back in parentheses."""
    text = form.replace("·", "*")
    for name, part in sorted(parts, key=lambda p: -len(p[0])):
        text = re.sub(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", f"({part})", text)
    return text


def test_crane_law_factored_form_is_the_certified_law() -> None:
    # The report regroups the certificate's terms; multiplied out at random points the factored form and
    # the certified text agree (kernel arithmetic, balls of rational points).
    doc = json.loads((ROOT / "proofs" / "crane.cert.json").read_text())
    inst = next(c for c in doc["certificates"] if c["kind"] == "linearizing_law")["instantiation"]
    inputs = inst["law"]["inputs"]
    rows = [(f"{j + 1}", u, inputs) for j, u in enumerate(inst["law"]["u"])]
    rows.append(("ψ", inst["extension"]["law"], ["u1", "u2", "nu"]))
    names = {n for text in [u for _, u, _ in rows] for n in re.findall(r"[A-Za-z_]\w*", text)} - \
        {"sin", "cos", "pi"}
    rng = random.Random(18)
    factored = 0
    for tag, text, variables in rows:
        f = factor(text, variables)
        if f is None:
            assert text == "v3"
            continue
        factored += 1
        form, parts = skeleton(f, tag, variables)
        assert len(form) < 80 and all(re.fullmatch(rf"[cbd]{tag}\d*", p) for p, _ in parts)
        for _ in range(3):
            # sorted: the same points in every process (a set's order follows the hash seed)
            env = {n: fmpq(rng.randint(-9, 9), rng.randint(1, 7)) for n in sorted(names)}
            env["l"] = fmpq(rng.randint(1, 9), 2)
            ours, theirs = _value(_recombined(form, parts), env), _value(text, env)
            gap, size = arb(ours - theirs), arb(theirs)  # exact (fmpq) where no ball enters: sin(0), cos(0)
            assert abs(float(gap.mid())) < 1e-9 * (1 + abs(float(size.mid()))), (tag, form)
    assert factored == 3


def test_crane_report_shows_the_generated_law_collapsed_with_anchors() -> None:
    doc = json.loads((ROOT / "proofs" / "crane.cert.json").read_text())
    certs = [{**c, "verdict": "verified"} for c in doc["certificates"]]
    report = system_report("crane.sys", certs)
    html = render_html(report)
    root = parse_html(html)
    section = root.find("div", "closed-loop")
    rows = {li.attrs["id"]: li for li in section.find_all("li", "law")}
    assert set(rows) == {"law-3-psi", "law-3-1", "law-3-2", "law-3-3"}
    for anchor in ("law-3-psi", "law-3-1", "law-3-2"):
        details = rows[anchor].find("details", "law-parts")
        assert "open" not in details.attrs
        full = details.find("details", "expanded").find("p", "formula").text()
        assert len(squeeze(full)) > 300
    assert squeeze(rows["law-3-3"].text()) == "w3=v3"
    law = next(c for c in doc["certificates"] if c["kind"] == "linearizing_law")["instantiation"]["law"]
    u1 = law["u"][0]
    assert written(u1) == written(rows["law-3-1"].find("details", "expanded").find("p", "formula").text())
    assert len(u1) > 1400
    # The card links to it instead of printing 2 009 characters.
    links = root.find("article", "cert", data_id="linearizing_law@hanging").find_all("a", "see")
    assert sorted(a.attrs["href"] for a in links) == ["#law-3-1", "#law-3-psi"]
    pdf = squeeze(pdf_text(render_pdf(report)))
    assert "u1=(c11·v1+c13·v3+b1)/" in pdf and "instantiation.law.u[0]" in pdf
    assert written(u1) not in pdf.replace("^", "")  # shortened, with the pointer


def test_statements_follow_the_dsl_line_rules() -> None:
    text = ('let A = [l1*cos(t1),  # a comment, and the statement goes on\n'
            '         l1*sin(t1)]\n'
            'der x = a +\n'
            'feedback u = -k*x   # "quoted # is a comment here"\n'
            'der [p, q] = [q,\n\n  -p]\n'
            'newton z: z - x\n')
    found = statements("f.sys", text)
    assert [(s.keyword, s.names, s.where) for s in found] == [
        ("let", ("A",), "f.sys:1"), ("der", ("x",), "f.sys:3"), ("feedback", ("u",), "f.sys:4"),
        ("der", ("p", "q"), "f.sys:5"), ("newton", ("z",), "f.sys:8")]
    assert found[0].rhs == "[l1*cos(t1), l1*sin(t1)]"
    assert found[1].rhs == "a +" and found[2].rhs == "-k*x" and found[3].rhs == "[q, -p]"


def proved(name: str, kind: str) -> dict[str, Any]:
    """The report of ``systems/NAME.sys`` with its committed certificate of ``kind`` (verified), with the
    cover frames the pipeline gives it."""
    doc = json.loads((ROOT / "proofs" / f"{name}.cert.json").read_text())
    cert = next(c for c in doc["certificates"] if c["kind"] == kind)
    system = load(str(ROOT / "systems" / f"{name}.sys"))
    frames = _cover_frames(system, SimpleNamespace(kind=kind, instantiation=cert["instantiation"]))
    return {**system_report(f"{name}.sys"),
            "certificates": [{**cert, "verdict": "verified", "cover_frames": frames}]}


def test_sliding_cover_is_named_by_the_states_it_covers() -> None:
    # docs/formats.md: the cover's coordinates are the block states in state order, then s, then ζ2, over
    # [−b, b], [−c, c], [−W̄, W̄].
    report = proved("sta", "sliding_mode")
    inst = report["certificates"][0]["instantiation"]
    view = dict(build_view(report)["certificates"][0]["instantiation"])["cover"]
    blocks = {x: b for blk in inst["exogenous"] + inst["iss"]
              for x, b in zip(blk["states"], blk["bounds"], strict=True)}
    states = [s for s in load(str(ROOT / "systems" / "sta.sys")).canonical()["states"] if s in blocks]
    assert [row[0] for row in view["coordinates"]] == [*states, "s", "ζ2"]
    for name, text, _ in view["coordinates"][:len(states)]:
        b = float(Fraction(blocks[name]))
        assert text == f"[{-b:.4g}, {b:.4g}]"
    assert "x6" not in view["smallest"] and " in ζ2" in view["smallest"]
    assert view["svg"] == ""  # one label over six coordinates: a uniform square says nothing


def test_host_covers_are_one_row_per_face_and_orthant() -> None:
    card = parse_html(render_html(proved("host_r2", "host"))).find("article", "cert")
    z, zxi = (card.find("div", "field", data_key=key).find("table", "family")
              for key in ("z_covers", "zxi_covers"))
    z_rows = [tr.find_all("td")[0].text() for tr in z.find("tbody").find_all("tr")]
    # r = 2: faces |z1| = 1, |z2| = 1, each in the 4 orthants of (z1, z2) in the order of
    # itertools.product((1, -1), repeat=2); then for the (z, xi)-sphere xi = 1, -1 per orthant.
    assert z_rows[0] == "|z1| = 1; z1 ≥ 0, z2 ≥ 0" and z_rows[1] == "|z1| = 1; z1 ≥ 0, z2 ≤ 0"
    assert z_rows[4].startswith("|z2| = 1") and len(z_rows) == 8
    zxi_rows = [tr.find_all("td")[0].text() for tr in zxi.find("tbody").find_all("tr")]
    # 16 covers (|z1| = 1 and |z2| = 1, then xi = 1, -1, per orthant): the report lists the eight that needed
    # the most leaves (the xi faces here: 421 to 1158 leaves against 256), in their order, and counts all 16.
    assert len(zxi_rows) == 8 and zxi_rows[0] == "xi = 1; z1 ≥ 0, z2 ≥ 0"
    assert zxi_rows[1].startswith("xi = -1")
    field = " ".join(card.find("div", "field", data_key="zxi_covers").text().split())
    assert "… and 8 more covers (those with fewer leaves) in the certificate file" in field
    assert "16 covers, " in field
    assert not card.find_all("ul", "values")  # no tree of bullets
    assert "nested" not in card.text()


def test_index_says_why_an_expected_failure_failed() -> None:
    detail = ("ρ = 1/2 is not above |Δ|: at the point z1 = 0.6966, om = -0.2937, e1 = 0.75, e2 = -0.25 "
              + "of Λ, " * 60 + "|Δ| = 0.87")
    entry = {"name": "smc_too_strong", "file": "systems/expected_failures/smc_too_strong.sys",
             "verdict": "inconclusive", "headline": "expected failure, not verified (as expected)",
             "certificates": [{"id": "sliding_mode", "kind": "sliding_mode", "verdict": "inconclusive",
                               "statement": "", "obligations": [
                                   {"name": "schema", "method": "exact", "verdict": "verified",
                                    "detail": "ok"},
                                   {"name": "generate", "method": "none", "verdict": "inconclusive",
                                    "detail": detail}]}],
             "report_error": None}
    li = parse_html(render_index([entry])).find("li", "certificate")
    text = li.text()
    assert "not proved (inconclusive)" in text and "generate: ρ = 1/2 is not above |Δ|" in text
    assert len(text) < 400 and text.rstrip().endswith("…")


def test_index_says_what_was_proved_in_the_kernels_short_words() -> None:
    entry = {"name": "pendulum", "file": "systems/pendulum.sys", "verdict": "verified",
             "headline": "1 certificate verified",
             "certificates": [{"id": "lyapunov_lmi@down", "kind": "lyapunov_lmi", "verdict": "verified",
                               "statement": "the linearization at 'down' is Hurwitz: " + "P = … " * 80,
                               "conclusion": "'down' locally exponentially stable", "obligations": []}],
             "report_error": None}
    li = parse_html(render_index([entry])).find("li", "certificate")
    assert li.text().endswith("lyapunov_lmi@down: proved: 'down' locally exponentially stable")
