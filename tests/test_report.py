"""Tests of certify.report: HTML structure, PDF text, escaping and atomic writing."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import pytest
from helpers import Node, kalman_report, page_streams, parse_html, pdf_text, squeeze

import certify.report
from certify.report import render_html, render_pdf, write_reports
from certify.report.model import build_view, report_name
from certify.report.text import expression_segments
from certify.report.values import value_view

HOSTILE_TYPST = 'Evil #set text(red) $x^2$ *bold* _em_ ] [ \\ `raw` @ref <lbl> // c /* d'


def uncontrollable_report() -> dict[str, Any]:
    """A system with an uncontrollable mode 2, an interval entry and a rejected obligation."""
    report = kalman_report()
    report["system"].update(name="decoupled", title="Decoupled pair")
    report["verdict"] = "rejected"
    report["certificates"] = [{
        "id": "kalman@origin", "kind": "kalman", "theorem": "Kalman rank condition",
        "citation": "seed 000, Theorem 2.5", "verdict": "rejected",
        "instantiation": {"equilibrium": None, "A": [["2", "0"], [["1414/1000", "1415/1000"], "-1"]],
                          "B": [["0"], ["1"]]},
        "claims": {"n": 2, "rank": 1, "controllable": False, "uncontrollable_modes": ["2"]},
        "obligations": [
            {"name": "rank_lower_bound", "method": "exact", "verdict": "verified", "detail": "minor = 1"},
            {"name": "uncontrollable_modes", "method": "exact", "verdict": "rejected",
             "detail": "w^T B != 0 for mode 2"},
        ],
        "evidence": {"float_rank": 1, "singular_values": [1.0, 3.1e-17],
                     "warnings": ["rank is tolerance-dependent"]},
        "trusted": "The PBH test (theorem, cited).",
    }]
    return report


# ---------------------------------------------------------------- reading a card (helpers.parse_html)

def matrix_cells(card: Node, name: str) -> list[list[str]]:
    table = card.find("table", "matrix", data_name=name)
    return [[td.text() for td in tr.find_all("td")] for tr in table.find_all("tr")]


def claims(card: Node) -> dict[str, str]:
    return {field.attrs["data-claim"]: field.find("dd").text() for field in card.find_all("div", "claim")}


def fields(card: Node, cls: str = "instantiation") -> dict[str, str]:
    """A card's ``dl.fields`` as ``{key: text}``."""
    return {f.find("dt").text(): f.find("dd").text() for f in card.find("dl", cls).find_all("div", "field")}


# ---------------------------------------------------------------- model

def test_expression_segments_superscripts_and_spacing() -> None:
    assert expression_segments("u-g*q^2") == [{"text": "u - g*q"}, {"sup": [{"text": "2"}]}]
    assert expression_segments("x^(n-1)+y^-1") == [
        {"text": "x"}, {"sup": [{"text": "n - 1"}]}, {"text": " + y"}, {"sup": [{"text": "-1"}]}]
    assert expression_segments("a^b^c") == [{"text": "a"}, {"sup": [{"text": "b"}, {"sup": [{"text": "c"}]}]}]
    assert expression_segments("sin(q)^2") == [{"text": "sin(q)"}, {"sup": [{"text": "2"}]}]
    assert expression_segments("-3/4") == [{"text": "-3/4"}]
    assert expression_segments("x^") == [{"text": "x^"}]


def test_value_view_classifies_generic_values() -> None:
    assert value_view([["0", "1"], ["2", "3"]]) == {"type": "matrix", "mode": "exact", "shape": "2 × 2",
                                                    "rows": [["0", "1"], ["2", "3"]], "note": ""}
    assert value_view([[["1/2", "3/4"]]])["rows"] == [["[1/2, 3/4]"]]
    assert value_view([]) == {"type": "list", "items": [], "inline": True, "more": "0"}
    items = [{"type": "scalar", "text": "2"}, {"type": "scalar", "text": "0.5"}]
    assert value_view(["2", 0.5]) == {"type": "list", "items": items, "inline": True, "more": "0"}
    assert value_view([{"a": 1}]) == {"type": "records", "columns": ["a"], "more": "0",
                                      "rows": [[{"type": "scalar", "text": "1"}]]}
    assert value_view({"k": True}) == {"type": "mapping", "rows": [["k", {"type": "scalar", "text": "true"}]],
                                       "more": "0", "inline": True, "collapsed": ""}
    assert value_view({"k": [1, [2]]})["inline"] is False
    assert value_view(None) == {"type": "scalar", "text": "null"}
    assert value_view(float("inf")) == {"type": "scalar", "text": "inf"}


def test_report_name_rejects_paths() -> None:
    assert report_name(kalman_report()) == "double_integrator"
    for bad in ("../evil", "a/b", ".hidden", "", None):
        with pytest.raises(ValueError):
            report_name({"system": {"name": bad}})


def test_view_tolerates_missing_parts() -> None:
    view = build_view({"system": {"name": "bare"}, "certificates": [{}]})
    assert view["class"] == "unknown"
    assert view["system"]["title"] == "bare"
    assert view["certificates"][0]["class"] == "unknown"
    assert view["summary"] == "1 certificate: 1 unknown"


# ---------------------------------------------------------------- HTML

def test_html_header_model_and_provenance() -> None:
    html = render_html(kalman_report())
    root = parse_html(html)
    assert root.find("h1").text() == "Double integrator"
    badge = root.find("div", "badge", id="verdict")
    assert badge.text() == "verified" and "verdict-verified" in badge.classes()
    assert "seed 000, Example 2.10" in root.find("p", "meta").text()
    equations = [li.text() for li in root.find("ul", "equations").find_all("li")]
    assert equations == ["d/dt q = v", "d/dt v = u - g*q2"]
    assert root.find("ul", "equations").find("sup").text() == "2"
    rows = root.find("table", "equilibria").find("tbody").find_all("tr")
    assert [[td.text() for td in tr.find_all("td")] for tr in rows] == [["origin", "q = 0, v = 0", "u = 0"]]
    table = root.find("table", "provenance")
    provenance = {tr.find("th").text(): tr.find("td").text() for tr in table.children if isinstance(tr, Node)}
    assert provenance["certify version"] == "0.1.0"
    assert provenance["system hash"] == "sha256:" + "ab" * 32
    assert provenance["dependencies"] == "python-flint 0.9.0, sympy 1.14.0"
    assert list(provenance)[-1] == "system hash"


def test_html_is_self_contained() -> None:
    html = render_html(kalman_report())
    assert "<style>" in html
    assert not re.search(r"<script|<link|https?://|@import|url\(", html)


def test_html_certificate_card() -> None:
    root = parse_html(render_html(kalman_report()))
    cards = root.find_all("article", "cert")
    assert [c.attrs["data-id"] for c in cards] == ["kalman@origin"]
    card = cards[0]
    assert card.attrs["data-verdict"] == "verified" and "verdict-verified" in card.classes()
    assert card.find("p", "theorem").find("strong").text() == "Kalman rank condition"
    assert "Theorem 2.5" in card.find("span", "citation").text()
    assert matrix_cells(card, "A") == [["0", "1"], ["0", "0"]]
    assert matrix_cells(card, "B") == [["0"], ["1"]]
    assert card.find("table", "matrix", data_name="A").attrs["data-shape"] == "2x2"
    assert claims(card) == {"n": "2", "rank": "2", "controllable": "true", "uncontrollable_modes": "none"}
    rows = card.find("table", "obligations").find("tbody").find_all("tr", "obligation")
    assert [[td.text() for td in tr.find_all("td")] for tr in rows] == [
        ["equilibrium", "exact", "verified", "f(x*, u*) = 0"],
        ["linearization", "exact", "verified", "A, B match"],
        ["rank_lower_bound", "exact", "verified", "minor rows [0, 1] cols [0, 1] = -1"],
    ]
    evidence = card.find("div", "evidence")
    assert evidence.find("h4").text() == "Evidence — observed, not proved"
    assert "[1, 1]" in evidence.text()
    assert "The Kalman rank condition (theorem, cited)." in card.find("div", "trusted").text()


def test_html_uncontrollable_rejected() -> None:
    root = parse_html(render_html(uncontrollable_report()))
    assert "verdict-rejected" in root.find("div", "badge", id="verdict").classes()
    card = root.find("article", "cert")
    assert card.attrs["data-verdict"] == "rejected"
    assert matrix_cells(card, "A") == [["2", "0"], ["[1414/1000, 1415/1000]", "-1"]]
    assert claims(card) == {"n": "2", "rank": "1", "controllable": "false", "uncontrollable_modes": "[2]"}
    assert [tr.attrs["data-verdict"] for tr in card.find_all("tr", "obligation")] == ["verified", "rejected"]
    rejected = card.find("tr", "obligation", data_verdict="rejected")
    assert "verdict-rejected" in rejected.find("span", "badge").classes()
    assert [li.text() for li in card.find("ul", "warnings").find_all("li")] == ["rank is tolerance-dependent"]
    assert fields(card)["equilibrium"] == "null"


def test_html_generic_instantiation_values() -> None:
    report = kalman_report()
    report["certificates"][0]["instantiation"] = {
        "P": [["2", "-1/2"], ["-1/2", "1"]], "x0": ["1/2", "0"], "c": "7/5",
        "region": {"box": [["-1", "1"]], "depth": 3}, "pieces": [{"lo": "0"}],
    }
    card = parse_html(render_html(report)).find("article", "cert")
    assert matrix_cells(card, "P") == [["2", "-1/2"], ["-1/2", "1"]]
    assert matrix_cells(card, "box") == [["-1", "1"]]
    given = fields(card)
    assert given["x0"] == "[1/2, 0]" and given["c"] == "7/5" and "depth" in given["region"]
    pieces = card.find("dl", "instantiation").find("table", "records")
    assert [th.text() for th in pieces.find_all("th")] == ["lo"] and pieces.find("td").text() == "0"
    assert card.find("table", "mapping").find("th").text() == "box"


def test_html_escapes_hostile_text() -> None:
    report = kalman_report()
    report["system"]["title"] = '<script>alert("x")</script><b onclick=1>'
    report["certificates"][0]["obligations"][0]["detail"] = "<img src=x onerror=alert(1)>"
    report["certificates"][0]["id"] = 'a" onmouseover="x'
    html = render_html(report)
    root = parse_html(html)
    assert not root.find_all("script") and not root.find_all("img") and not root.find_all("b")
    assert root.find("h1").text() == '<script>alert("x")</script><b onclick=1>'
    assert "&lt;script&gt;" in html
    assert root.find("article", "cert").attrs["data-id"] == 'a" onmouseover="x'


def test_html_without_certificates_or_equilibria() -> None:
    report = kalman_report()
    report.update(certificates=[], provenance={})
    report["system"]["equilibria"] = []
    root = parse_html(render_html(report))
    assert not root.find_all("article")
    assert "No certificates" in root.find("section", id="certificates").text()
    assert "none declared" in root.find("section", id="model").text()


# ---------------------------------------------------------------- PDF

def test_pdf_text() -> None:
    pdf = render_pdf(kalman_report())
    assert pdf.startswith(b"%PDF")
    text = squeeze(pdf_text(pdf))
    expected_texts = ("Double integrator", "double_integrator", "kalman@origin", "Kalman rank condition",
                      "rank_lower_bound", "d/dt q = v", "evidence — observed, not proved",
                      "sha256:" + "ab" * 32)
    for expected in expected_texts:
        assert squeeze(expected).lower() in text.lower(), expected
    assert text.count("VERIFIED") == 5  # the report, the certificate, three obligations


def test_pdf_rejected_verdicts() -> None:
    text = squeeze(pdf_text(render_pdf(uncontrollable_report())))
    assert "decoupled" in text and "kalman@origin" in text
    assert text.count("REJECTED") == 3  # the report, the certificate, one obligation
    assert text.count("VERIFIED") == 1
    assert "[1414/1000,1415/1000]" in text


def test_pdf_hostile_title_is_data_not_markup() -> None:
    report = kalman_report()
    report["system"]["title"] = HOSTILE_TYPST
    report["certificates"][0]["obligations"][0]["detail"] = '#panic("boom")'
    text = squeeze(pdf_text(render_pdf(report)))
    assert squeeze(HOSTILE_TYPST) in text
    assert '#panic("boom")' in text


# ---------------------------------------------------------------- writing

def test_write_reports(tmp_path: Path) -> None:
    certificate = str(tmp_path / "elsewhere" / "di.cert.json")
    html_path, pdf_path = write_reports(kalman_report(), tmp_path / "reports", certificate)
    assert html_path == tmp_path / "reports" / "double_integrator.html"
    assert pdf_path == tmp_path / "reports" / "double_integrator.pdf"
    root = parse_html(html_path.read_text(encoding="utf-8"))
    row = next(tr for tr in root.find("table", "provenance").find_all("tr")
               if tr.find("th").text() == "certificate file")
    assert row.find("td").text() == certificate
    assert row.find("a").attrs["href"] == "../elsewhere/di.cert.json"
    assert squeeze(certificate) in squeeze(pdf_text(pdf_path.read_bytes()))
    assert pdf_path.read_bytes().startswith(b"%PDF")
    assert sorted(p.name for p in (tmp_path / "reports").iterdir()) == ["double_integrator.html",
                                                                        "double_integrator.pdf"]


def test_write_reports_failure_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    old_html = tmp_path / "double_integrator.html"
    old_html.write_text("old report", encoding="utf-8")

    def boom(report: dict[str, Any]) -> bytes:
        raise RuntimeError("typst failed")

    monkeypatch.setattr(certify.report, "render_pdf", boom)
    with pytest.raises(RuntimeError, match="typst failed"):
        write_reports(kalman_report(), tmp_path, "proofs/double_integrator.cert.json")
    assert old_html.read_text(encoding="utf-8") == "old report"
    assert [p.name for p in tmp_path.iterdir()] == ["double_integrator.html"]


def test_write_reports_rejects_unsafe_name(tmp_path: Path) -> None:
    report = copy.deepcopy(kalman_report())
    report["system"]["name"] = "../escape"
    with pytest.raises(ValueError):
        write_reports(report, tmp_path / "out", "proofs/escape.cert.json")
    assert not (tmp_path / "out").exists() and not (tmp_path / "escape.html").exists()


# ---------------------------------------------------------------- simulation evidence and plots

PLOT_SVG = """<?xml version="1.0" encoding="utf-8" standalone="no"?>
<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN"
  "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">
<svg xmlns:xlink="http://www.w3.org/1999/xlink" width="120pt" height="90pt" viewBox="0 0 120 90" \
xmlns="http://www.w3.org/2000/svg" version="1.1">
 <defs>
  <style type="text/css">*{stroke-linejoin: round; stroke-linecap: butt}</style>
  <clipPath id="p1"><rect x="10" y="5" width="100" height="80"/></clipPath>
  <path id="m1" d="M 0 0 L 0 3" style="stroke: #000000"/>
 </defs>
 <g id="figure_1">
  <path d="M 10 80 L 40 30 L 110 10" clip-path="url(#p1)" style="fill: none; stroke: #2f6db5"/>
  <use xlink:href="#m1" x="10" y="80"/>
 </g>
</svg>
"""


def simulation_report(counterexamples: int = 0) -> dict[str, Any]:
    """The Kalman report with simulation evidence, two plots and a scenario."""
    report = kalman_report()
    cert = report["certificates"][0]
    cert["simulation"] = {
        "samples": 48, "horizon": 20.0, "method": "LSODA, analytic Jacobian",
        "max_relative_V_increase": 0.0, "left_set": 0, "converged": 48 - counterexamples,
        "counterexamples": [{"index": k, "x0": [1.25 + k, -0.5], "reason": f"V increases (case {k})",
                             "t": 0.125} for k in range(counterexamples)],
        "seconds": 0.5,
    }
    cert["plots"] = [{"title": "q, v: phase plane, level curve V = c", "svg": PLOT_SVG},
                     {"title": "V(x(t))/V(x(0)) along 48 sampled trajectories", "svg": PLOT_SVG}]
    report["scenarios"] = [{"title": "scenario step: from q = 1, v = 0 for 10", "svg": PLOT_SVG}]
    return report


def test_html_simulation_section_in_card() -> None:
    html = render_html(simulation_report())
    card = parse_html(html).find("article", "cert")
    section = card.find("div", "simulation")
    assert section.find("h4").text() == "Simulation — evidence, not proof"
    assert "contradicted" not in section.classes()
    pairs = section.find("dl", "simulation-evidence").find_all("div", "pair")
    rows = {pair.find("dt").text(): pair.find("dd").text() for pair in pairs}
    assert rows["samples"] == "48" and rows["horizon"] == "20"
    assert rows["method"] == "LSODA, analytic Jacobian"
    assert "counterexamples" not in rows
    assert section.find("p", "no-counterexample").text() == "No counterexample in 48 sampled trajectories."
    figures = card.find("div", "observed").find_all("figure", "plot")
    assert [f.find("figcaption").text() for f in figures] == [
        "q, v: phase plane, level curve V = c", "V(x(t))/V(x(0)) along 48 sampled trajectories"]
    for figure in figures:
        svg = figure.find("svg")
        assert svg.find_all("path") and svg.find("use")
    assert not parse_html(html).find_all("p", "alarm")
    assert "<?xml" not in html and "<!DOCTYPE svg" not in html


def test_html_counterexamples_in_red() -> None:
    report = simulation_report(counterexamples=3)
    report["certificates"][0]["verdict"] = "rejected"
    root = parse_html(render_html(report))
    section = root.find("article", "cert").find("div", "simulation")
    assert "contradicted" in section.classes()
    rows = section.find("table", "counterexamples").find("tbody").find_all("tr", "counterexample")
    assert [[td.text() for td in tr.find_all("td")] for tr in rows] == [
        [str(k), f"[{1.25 + k:g}, -0.5]", "0.125", f"V increases (case {k})"] for k in range(3)]
    assert "3 counterexamples" in section.text()
    assert not section.find_all("p", "no-counterexample")
    assert "region" not in root.find("p", "alarm", id="contradicted").text()
    assert "kalman@origin" in root.find("p", "alarm", id="contradicted").text()
    assert not section.find_all("p", "alarm")  # the kernel rejected it too: no contradiction between them


def test_html_kernel_verified_but_simulation_contradicts_is_loud() -> None:
    section = parse_html(render_html(simulation_report(counterexamples=1))).find("div", "simulation")
    assert "this is a bug to report" in section.find("p", "alarm").text()
    assert "1 counterexample" in section.text() and "1 counterexamples" not in section.text()


def test_html_counterexample_list_is_capped() -> None:
    section = parse_html(render_html(simulation_report(counterexamples=25))).find("div", "simulation")
    assert len(section.find_all("tr", "counterexample")) == 20
    assert "and 5 more" in section.text() and "25 counterexamples" in section.text()


def test_html_scenarios_section_and_unique_ids() -> None:
    html = render_html(simulation_report())
    root = parse_html(html)
    scenarios = root.find("section", id="scenarios")
    assert scenarios.find("h2").text() == "Scenarios — simulated, not proved"
    figure = scenarios.find("figure", "plot")
    assert figure.find("figcaption").text() == "scenario step: from q = 1, v = 0 for 10"
    assert figure.find("svg").find_all("path")
    ids = re.findall(r'\sid="([^"]+)"', html)
    assert len(ids) == len(set(ids))  # three copies of one SVG, ids prefixed per plot
    for ref in re.findall(r'(?:href="#|url\(#)([^")]+)', html):
        assert ref in ids
    assert not re.search(r"<script|<link|@import|url\((?!#)|(?:src|href)=\"(?!#)", html)


def test_html_without_simulation_has_no_section() -> None:
    root = parse_html(render_html(kalman_report()))
    assert not root.find_all("div", "simulation") and not root.find_all("section", id="scenarios")
    assert not root.find_all("svg")


HOSTILE_SVGS = [
    '<svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg" onload="alert(1)"><path d="M 0 0"/></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0" onclick="alert(1)"/></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink">'
    '<use xlink:href="http://evil.example/x.svg#a"/></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg"><foreignObject><div>x</div></foreignObject></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg"><style>.verdict-rejected{display:none}</style></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg"><path style="fill: url(http://evil.example/)" d="M 0 0"/></svg>',
    '<svg xmlns="http://www.w3.org/2000/svg" style="position: fixed"><path d="M 0 0"/></svg>',
    '<!DOCTYPE svg [<!ENTITY a "b">]><svg xmlns="http://www.w3.org/2000/svg">&a;</svg>',
    '<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0">',
    "<html><body>not svg</body></html>",
    None,
]


@pytest.mark.parametrize("svg", HOSTILE_SVGS)
def test_unsafe_svg_is_not_inlined(svg: str | None) -> None:
    report = kalman_report()
    report["certificates"][0]["plots"] = [{"title": "<b>plot</b>", "svg": svg}]
    html = render_html(report)
    figure = parse_html(html).find("article", "cert").find("figure", "plot")
    assert not figure.find_all("svg")
    assert "plot omitted" in figure.text()
    assert figure.find("figcaption").text() == "<b>plot</b>"
    assert "alert(" not in html and "evil.example" not in html and "foreignObject" not in html


def test_view_of_plots_and_simulation() -> None:
    view = build_view(simulation_report(counterexamples=2))
    cert = view["certificates"][0]
    assert [p["ok"] for p in cert["plots"]] == [True, True]
    assert cert["plots"][0]["svg"].startswith("<svg") and 'id="c0p0-p1"' in cert["plots"][0]["svg"]
    assert 'url(#c0p1-p1)' in cert["plots"][1]["svg"]
    assert cert["simulation"]["count"] == "2" and cert["simulation"]["alarm"] is True
    assert view["contradicted"] == ["kalman@origin"]
    assert view["scenarios"][0]["svg"].count('id="s0-') == 3
    assert build_view(kalman_report())["certificates"][0]["simulation"] is None


def test_pdf_with_plots_and_simulation() -> None:
    pdf = render_pdf(simulation_report(counterexamples=2))
    assert pdf.startswith(b"%PDF")
    text = squeeze(pdf_text(pdf))
    for expected in ("Simulation — evidence, not proof", "q, v: phase plane, level curve V = c",
                     "V(x(t))/V(x(0)) along 48 sampled trajectories", "2 counterexamples",
                     "V increases (case 1)", "[2.25, -0.5]", "Scenarios — simulated, not proved",
                     "scenario step: from q = 1, v = 0 for 10", "this is a bug to report"):
        assert squeeze(expected).lower() in text.lower(), expected
    # The SVG is drawn as vector graphics: its stroke colour #2f6db5 is set in the page content.
    assert b"0.18431373 0.42745098 0.70980394" in page_streams(pdf)
    assert b"0.18431373 0.42745098 0.70980394" not in page_streams(render_pdf(kalman_report()))


def test_pdf_without_counterexample_and_rejected_plot() -> None:
    report = simulation_report()
    report["certificates"][0]["plots"].append({"title": "hostile", "svg": HOSTILE_SVGS[0]})
    text = squeeze(pdf_text(render_pdf(report)))
    assert squeeze("No counterexample in 48 sampled trajectories.") in text
    assert squeeze("plot omitted") in text and "alert" not in text


def test_a_long_family_of_covers_lists_the_most_refined_ones_in_order() -> None:
    """Ten covers, cover k split k times along coordinate 0 (k + 1 leaves): the report lists the eight with
    the most leaves in their order and says how many more there are."""
    from certify.report.cover import MAX_FAMILY_ROWS, family_view

    def split(times: int) -> object:
        return "ok" if times == 0 else [0, "ok", split(times - 1)]

    trees = [split(k) for k in range(10)]
    frames = [{"label": f"face {k}", "names": ["x"], "box": [[0.0, 1.0]]} for k in range(10)]
    view = family_view(trees, frames, "")
    assert MAX_FAMILY_ROWS == 8
    assert [row[0] for row in view["rows"]] == [f"face {k}" for k in range(2, 10)]
    assert [row[1] for row in view["rows"]] == [str(k + 1) for k in range(2, 10)]
    assert (view["count"], view["more"], view["leaves"]) == ("10", "2", str(sum(k + 1 for k in range(10))))
