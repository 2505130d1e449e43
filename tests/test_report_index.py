"""The index page of a run (issue 7.8): every system's report, verdict and headlines, or why it is missing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from helpers import parse_html

from certify.report import render_index, write_index


def entries() -> list[dict[str, Any]]:
    """Two systems as CheckResult.summary() gives them; the second one's report failed to render."""
    return [
        {"name": "uncontrollable", "file": "systems/uncontrollable.sys", "verdict": "verified",
         "headline": "1 certificate verified; proved: not controllable",
         "certificates": [{"id": "kalman", "kind": "kalman", "verdict": "verified",
                           "statement": "the pair is not controllable (rank 1 of 2)",
                           "headline": "proved: the pair is not controllable (rank 1 of 2)"}],
         "report_error": None},
        {"name": "bigcover", "file": "systems/bigcover.sys", "verdict": "inconclusive",
         "headline": "1 certificate inconclusive",
         "certificates": [{"id": "interval_lyapunov@origin", "kind": "interval_lyapunov",
                           "verdict": "inconclusive", "statement": ""}],
         "report_error": "typst: maximum show rule depth exceeded"},
    ]


def test_index_links_reports_with_verdicts_and_headlines(tmp_path: Path) -> None:
    path = write_index(entries(), tmp_path / "reports")
    assert path == tmp_path / "reports" / "index.html"
    assert [p.name for p in path.parent.iterdir()] == ["index.html"]  # written atomically, no leftovers
    root = parse_html(path.read_text(encoding="utf-8"))
    rows = root.find("table", "index").find("tbody").find_all("tr", "system")
    assert [r.attrs["data-name"] for r in rows] == ["uncontrollable", "bigcover"]
    first, second = rows
    assert [a.attrs["href"] for a in first.find_all("a")] == ["uncontrollable.html", "uncontrollable.pdf"]
    assert first.find("span", "badge").text() == "verified"
    assert "proved: not controllable" in first.find("span", "system-headline").text()
    assert first.find("li", "certificate", data_id="kalman").text().endswith(
        "kalman: proved: the pair is not controllable (rank 1 of 2)")
    assert not second.find_all("a")
    error = second.find("p", "report-error").text()
    assert error == "report not rendered: typst: maximum show rule depth exceeded"
    assert second.find("li", "certificate").text().endswith("nothing proved (inconclusive)")


def test_index_is_deterministic_and_escapes_names() -> None:
    assert render_index(entries()) == render_index(entries())
    hostile = entries()[:1]
    hostile[0].update(name="../x<script>", headline="<b>bold</b>")
    root = parse_html(render_index(hostile))
    row = root.find("tr", "system")
    assert not row.find_all("a") and not root.find_all("script") and not root.find_all("b")
    assert row.find("span", "system-headline").text() == "<b>bold</b>"
    assert "No systems were checked." in parse_html(render_index([])).text()
