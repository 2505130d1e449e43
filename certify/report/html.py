"""HTML report: one self-contained page (inline CSS, no scripts, no external resources)."""

from __future__ import annotations

from functools import cache
from typing import Any

import jinja2
from markupsafe import Markup, escape

from certify.report.model import build_view


def breakable(text: object) -> Markup:
    """``text`` escaped, with a line-break opportunity after each ``_``: a long key such as
    ``condition_number_over_nonzero_singular_values`` wraps between its parts, never inside a word."""
    return Markup(str(escape(str(text))).replace("_", "_<wbr>"))


@cache
def environment() -> jinja2.Environment:
    """The Jinja2 environment for the package's templates, autoescaping everything."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("certify.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )
    env.filters["breakable"] = breakable
    return env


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
