"""The index of a run: one table linking every system's report with its verdict and headlines."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from certify.atomic import write_atomic
from certify.report.html import environment
from certify.report.model import report_name
from certify.report.text import shorten, verdict_class
from certify.results import headline

#: The reason a certificate is not verified is cut to this many characters in the index.
MAX_REASON = 240


def _certificate_line(c: dict[str, Any]) -> tuple[str, str]:
    """What the index says of one certificate: what it proved (the kernel's short conclusion when there is
    one, else its headline), and for one not verified the reason the CLI prints, its first failing
    obligation (``name: detail``, shortened), or ``""``."""
    verdict = str(c.get("verdict") or "unknown")
    obligations = [o for o in c.get("obligations") or [] if isinstance(o, dict)]
    if verdict == "verified":
        # The kernel's conclusion is its statement shortened (never strengthened): one line per certificate.
        if c.get("conclusion"):
            return f"proved: {c['conclusion']}", ""
        return str(c.get("headline") or headline(verdict, str(c.get("statement") or ""))), ""
    failing = next((o for o in obligations if o.get("verdict") == verdict), None) or \
        next((o for o in obligations if o.get("verdict") != "verified"), None)
    if failing is None:
        text = str(c.get("headline") or headline(verdict, str(c.get("statement") or "")))
        return shorten(text, MAX_REASON), ""
    reason = f"{failing.get('name') or 'obligation'}: {failing.get('detail') or 'no detail recorded'}"
    return f"not proved ({verdict})", shorten(reason, MAX_REASON)


def _entry_view(entry: dict[str, Any]) -> dict[str, Any]:
    """One row: the system, its links (unless its report failed), verdict and headlines."""
    try:
        name = report_name({"system": {"name": entry.get("name")}})
    except ValueError:
        name = ""
    error = str(entry.get("report_error") or "")
    certificates = []
    for c in entry.get("certificates") or []:
        line, reason = _certificate_line(c)
        certificates.append({"id": str(c.get("id") or ""), "verdict": str(c.get("verdict") or "unknown"),
                             "class": verdict_class(c.get("verdict")), "headline": line, "reason": reason})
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
        ``certificates`` with ``id``, ``verdict``, ``statement``, ``headline``, ``obligations``: a
        certificate not verified is shown with its first failing obligation, shortened), each with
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
