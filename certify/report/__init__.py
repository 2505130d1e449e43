"""Reports: what was proved, under which theorem, and what was only observed.

``write_reports`` renders a system's report as a self-contained HTML page (`render_html`) and an
A4 PDF (`render_pdf`) from the dict the CLI builds (system, verdict, certificates, provenance);
`certify.report.model` prepares the view data both formats share.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from certify.atomic import write_atomic
from certify.report.html import render_html
from certify.report.model import report_name
from certify.report.pdf import render_pdf

__all__ = ["render_html", "render_pdf", "write_reports"]


def write_reports(report: dict[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """Write ``out_dir/NAME.html`` and ``out_dir/NAME.pdf`` for one system.

    Both documents are rendered in memory before either file is touched, so a rendering failure
    writes nothing and leaves older reports as they were; each file is then replaced atomically.

    Parameters
    ----------
    report : dict
        The CLI's report dict; ``report["system"]["name"]`` names the files.
    out_dir : Path
        Destination folder, created if missing.

    Returns
    -------
    tuple of Path
        The HTML and PDF paths.

    Raises
    ------
    ValueError
        If the system name is not a safe file name.
    """
    name = report_name(report)
    html = render_html(report)
    pdf = render_pdf(report)
    out = Path(out_dir)
    return write_atomic(out / f"{name}.html", html), write_atomic(out / f"{name}.pdf", pdf)
