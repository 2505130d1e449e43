"""HTML report: one self-contained page (inline CSS, no scripts, no external resources)."""

from __future__ import annotations

from functools import cache
from typing import Any

import jinja2

from certify.report.model import build_view


@cache
def environment() -> jinja2.Environment:
    """The Jinja2 environment for the package's templates, autoescaping everything."""
    return jinja2.Environment(
        loader=jinja2.PackageLoader("certify.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


def render_html(report: dict[str, Any]) -> str:
    """Render the HTML report of a system.

    Parameters
    ----------
    report : dict
        The CLI's report dict (see `certify.report.model.build_view`).

    Returns
    -------
    str
        A complete HTML document that works offline.
    """
    return environment().get_template("report.html.j2").render(**build_view(report))
