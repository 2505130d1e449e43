"""Reports as a person sees them (issue 7.3): laid out by a real headless browser at 1280 px.

The page is measured by a small script added to a copy of the report (the report itself has none);
``chromium --dump-dom`` prints the page after the script ran. Skipped where no chromium is installed.
"""

from __future__ import annotations

import copy
import json
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from test_report import kalman_report
from test_report_large import VANDERPOL_GRAM

from certify.dsl import load
from certify.pipeline import check
from certify.report import render_html, write_reports

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium found: install Debian's chromium "
                                                         "(apt-get install chromium) to run the layout tests")

#: Reports the page height and every table, matrix, plot or card wider than the card it is in.
MEASURE = """<script>
window.addEventListener("load", () => {
  const out = {height: document.documentElement.scrollHeight, overflows: []};
  if (document.documentElement.scrollWidth > document.documentElement.clientWidth) out.overflows.push("page");
  for (const card of document.querySelectorAll("article.card")) {
    if (card.scrollWidth > card.clientWidth) out.overflows.push(card.id + " scrolls");
    const right = card.getBoundingClientRect().right;
    for (const el of card.querySelectorAll("table, svg, dl, pre, code")) {
      if (el.getBoundingClientRect().right > right + 0.5) out.overflows.push(card.id + " " + el.tagName);
    }
  }
  const pre = document.createElement("pre");
  pre.id = "measured";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def measure(html: str, tmp_path: Path) -> dict[str, Any]:
    """Lay ``html`` out in chromium at 1280 px wide; its height and overflowing elements."""
    page = tmp_path / "measured.html"
    page.write_text(html.replace("</body>", MEASURE + "</body>"), encoding="utf-8")
    assert CHROMIUM is not None
    dom = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                          "--window-size=1280,800", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    found = re.search(r'<pre id="measured">(.*?)</pre>', dom)
    assert found, "chromium printed no measurement"
    return json.loads(found[1].replace("&quot;", '"'))


@pytest.mark.slow
def test_pendulum_report_fits_a_few_screens(tmp_path: Path) -> None:
    result = check(load(str(ROOT / "systems" / "pendulum.sys")))
    html, _ = write_reports(result.report, tmp_path, "proofs/pendulum.cert.json")
    measured = measure(html.read_text(encoding="utf-8"), tmp_path)
    assert measured["height"] < 4000, measured
    assert measured["overflows"] == []


def test_wide_matrices_and_long_texts_stay_inside_their_cards(tmp_path: Path) -> None:
    report = copy.deepcopy(kalman_report())
    cert = report["certificates"][0]
    cert["instantiation"].update(gram=VANDERPOL_GRAM, wide=[[f"{k}1234567/89101112" for k in range(8)]] * 3,
                                 V=" + ".join(f"{k}/7*x1^{k}*x2^{k}" for k in range(60)),
                                 name="x" * 300, S=[["cos(q1)*sin(q2) + 1/2*cos(q3)^2"] * 5] * 5)
    cert["claims"]["modes"] = [f"{k}/3 + {k}/5*i" for k in range(40)]
    cert["evidence"]["singular_values"] = [1.0 / (k + 1) for k in range(30)]
    cert["obligations"][0]["detail"] = "y" * 400
    measured = measure(render_html(report), tmp_path)
    assert measured["overflows"] == []
