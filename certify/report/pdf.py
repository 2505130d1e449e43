"""PDF report, typeset by typst (bundled with the ``typst`` package, with its embedded fonts)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typst

from certify.report.model import build_view

TEMPLATE = Path(__file__).parent / "templates" / "report.typ"


def render_pdf(report: dict[str, Any]) -> bytes:
    """Render the PDF report of a system.

    The view data goes to the template as JSON in ``sys.inputs``, so no user text is ever read
    as typst markup. Only typst's embedded fonts are used, so the output does not depend on the
    fonts installed on the machine.

    Parameters
    ----------
    report : dict
        The CLI's report dict (see `certify.report.model.build_view`).

    Returns
    -------
    bytes
        An A4 PDF document.
    """
    payload = json.dumps(build_view(report), ensure_ascii=False)
    return typst.compile(str(TEMPLATE), root=str(TEMPLATE.parent), sys_inputs={"report": payload},
                         ignore_system_fonts=True)
