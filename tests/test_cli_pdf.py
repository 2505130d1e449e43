"""The PDF report ``certify check`` writes is a valid PDF (issue 18.12), checked by qpdf.

poppler's ``pdfinfo`` (up to 25.11) prints ``Syntax Error: Suspects object is wrong type (boolean)``
for every PDF typst writes: the catalog's ``/MarkInfo`` holds ``/Suspects false``, which ISO 32000-1
§14.7.1 (Table 321) defines as a boolean, so the message is poppler's bug (typst issue #7140), not a
broken file. qpdf checks the file's syntax, cross-reference table and streams instead.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
from helpers import SYSTEMS, run

QPDF = shutil.which("qpdf")
pytestmark = pytest.mark.skipif(QPDF is None, reason="no qpdf found: install Debian's qpdf (.ci/run does)")


@pytest.fixture(scope="module")
def pdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report of the uncontrollable pair, written by ``certify check`` (no simulation)."""
    work = tmp_path_factory.mktemp("pdf")
    proc = run("check", str(SYSTEMS / "uncontrollable.sys"), "--samples", "0", cwd=work)
    assert proc.returncode == 0, proc.stderr
    return work / "reports" / "uncontrollable.pdf"


def test_qpdf_finds_no_error(pdf: Path) -> None:
    proc = subprocess.run([QPDF, "--check", str(pdf)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr  # 2: errors, 3: warnings
    assert "No syntax or stream encoding errors found" in proc.stdout


def _dictionaries(value: object):
    """Every dictionary in a qpdf JSON value, nested ones included."""
    if isinstance(value, dict):
        yield value
        for inner in value.values():
            yield from _dictionaries(inner)
    elif isinstance(value, list):
        for inner in value:
            yield from _dictionaries(inner)


def test_suspects_is_the_boolean_false_that_poppler_misreports(pdf: Path) -> None:
    proc = subprocess.run([QPDF, "--json", "--json-key=qpdf", str(pdf)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    objects = json.loads(proc.stdout)["qpdf"][1]
    suspects = [d["/Suspects"] for d in _dictionaries(objects) if "/Suspects" in d]
    assert suspects == [False]  # a boolean, as the standard says: legal, and what pdfinfo complains of
