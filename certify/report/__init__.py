"""Reports: what was proved, under which theorem, and what was only observed.

``write_reports`` renders a system's report as a self-contained HTML page (`render_html`) and an
A4 PDF (`render_pdf`) from the dict `certify.report.data.report_data` builds (system, verdict,
certificates, provenance); `certify.report.model` prepares the view data both formats share.
``write_index`` writes the page that links the reports of a run. Reports are deterministic: the
same inputs give the same bytes, so committed reports stay unchanged when nothing changed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from certify.atomic import write_atomic
from certify.report.html import render_html
from certify.report.index import render_index, write_index
from certify.report.model import report_name
from certify.report.pdf import render_pdf

__all__ = ["render_html", "render_index", "render_pdf", "write_index", "write_reports"]


def write_reports(report: dict[str, Any], out_dir: Path, certificate_file: str,
                  root: Path = Path()) -> tuple[Path, Path]:
    """Write ``out_dir/NAME.html`` and ``out_dir/NAME.pdf`` for one system.

    Both documents are rendered in memory before either file is touched, so a rendering failure
    writes nothing and leaves older reports as they were; each file is then replaced atomically.

    Parameters
    ----------
    report : dict
        The report dict (`certify.report.data.report_data`); ``report["system"]["name"]`` names
        the files.
    out_dir : Path
        Destination folder, created if missing.
    certificate_file : str
        The certificate file the reports stand for, as written (e.g. ``proofs/NAME.cert.json``):
        shown in the provenance, and linked from the HTML by its path relative to ``out_dir``.
    root : Path
        The folder a relative ``out_dir`` and ``certificate_file`` are in (default: the working folder).

    Returns
    -------
    tuple of Path
        The HTML and PDF paths, in ``root``.

    Raises
    ------
    ValueError
        If the system name is not a safe file name.
    """
    name = report_name(report)
    out = Path(out_dir)
    provenance = {**(report.get("provenance") or {}), "certificate_file": certificate_file}
    report = {**report, "provenance": provenance,
              "certificate_href": Path(os.path.relpath(certificate_file, out)).as_posix()}
    html = render_html(report)
    pdf = render_pdf(report)
    return write_atomic(root / out / f"{name}.html", html), write_atomic(root / out / f"{name}.pdf", pdf)
