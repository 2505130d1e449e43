"""The index of a run: one table linking every system's report with its verdict and headlines."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from certify.atomic import write_atomic
from certify.report.html import environment
from certify.report.model import report_name, verdict_class
from certify.results import headline


def _entry_view(entry: dict[str, Any]) -> dict[str, Any]:
    """One row: the system, its links (unless its report failed), verdict and headlines."""
    try:
        name = report_name({"system": {"name": entry.get("name")}})
    except ValueError:
        name = ""
    error = str(entry.get("report_error") or "")
    certificates = [
        {"id": str(c.get("id") or ""), "verdict": str(c.get("verdict") or "unknown"),
         "class": verdict_class(c.get("verdict")),
         "headline": str(c.get("headline") or headline(str(c.get("verdict") or "unknown"),
                                                                   str(c.get("statement") or "")))}
        for c in entry.get("certificates") or []
    ]
    return {"name": str(entry.get("name") or ""), "file": str(entry.get("file") or ""),
            "link": name if name and not error else "", "error": error,
            "verdict": str(entry.get("verdict") or "unknown"), "class": verdict_class(entry.get("verdict")),
            "headline": str(entry.get("headline") or ""), "certificates": certificates}


def render_index(entries: list[dict[str, Any]]) -> str:
    """Render the index page of a run.

    Parameters
    ----------
    entries : list of dict
        ``CheckResult.summary()`` dicts (``name``, ``file``, ``verdict``, ``headline``,
        ``certificates`` with ``id``, ``verdict``, ``statement``, ``headline``), each with
        ``report_error``: None, or the one-line reason its report could not be rendered (shown
        instead of the links). Rows keep the order of ``entries``.

    Returns
    -------
    str
        A self-contained HTML page linking ``NAME.html`` and ``NAME.pdf`` beside it.
    """
    return environment().get_template("index.html.j2").render(entries=[_entry_view(e) for e in entries])


def write_index(entries: list[dict[str, Any]], out_dir: Path) -> Path:
    """Write ``out_dir/index.html`` (atomically) for the reports of a run; see `render_index`.

    Returns
    -------
    Path
        The index's path.
    """
    return write_atomic(Path(out_dir) / "index.html", render_index(entries))
