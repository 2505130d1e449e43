"""Turn the CLI's report dict into view data shared by the HTML and PDF renderers.

Every scalar in the view is a string or a flag (no floats, no ``None``), so the HTML
template and the typst template only lay text out and never format numbers themselves, and the
view serialises to JSON that typst reads as data (never as markup).

Generic values (instantiation entries, claims, evidence, provenance) become tagged dicts:

- ``{"type": "scalar", "text": str}``
- ``{"type": "matrix", "rows": [[str, ...], ...]}``: a non-empty list of equally long non-empty
  lists whose entries are scalars or ``["lo", "hi"]`` intervals (shown as ``[lo, hi]``)
- ``{"type": "list", "items": [value, ...], "inline": bool}``: any other list; ``inline`` when
  every item is a scalar (shown as ``[a, b]`` rather than as a bulleted list)
- ``{"type": "mapping", "rows": [[key, value], ...]}``: a dict

A list of two rational strings reads ``[a, b]`` whether it is an interval or a vector, so the
interval/vector ambiguity of the formats never changes what is shown.
"""

from __future__ import annotations

import math
import re
from typing import Any

VERDICTS = ("verified", "rejected", "inconclusive")

_TOKEN = re.compile(r"\d+|[A-Za-z_][A-Za-z0-9_]*|\S")
_ADDITIVE = {"+", "-"}
_BEFORE_UNARY = {"+", "-", "*", "/", "^", "("}
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")

_PROVENANCE_LABELS = {
    "certify_version": "certify version",
    "python": "Python",
    "dependencies": "dependencies",
    "certificate_file": "certificate file",
    "certificate_hash": "certificate hash",
    "system_hash": "system hash",
    "generated": "generated",
    "timings": "timings (s)",
}


def report_name(report: dict[str, Any]) -> str:
    """Return the system name used for the report file names.

    Parameters
    ----------
    report : dict
        The CLI's report dict.

    Returns
    -------
    str
        ``report["system"]["name"]``.

    Raises
    ------
    ValueError
        If the name is missing or could leave the output folder (a path separator, a leading dot).
    """
    name = str((report.get("system") or {}).get("name") or "")
    if not _SAFE_NAME.fullmatch(name):
        raise ValueError(f"report: system name {name!r} is not a safe file name")
    return name


def verdict_class(verdict: Any) -> str:
    """Return the style class of a verdict: one of `VERDICTS`, or ``"unknown"``."""
    return verdict if verdict in VERDICTS else "unknown"


def scalar_text(value: Any) -> str:
    """Format one scalar (or an ``["lo", "hi"]`` interval) as display text.

    Floats (evidence only) get 6 significant digits; booleans read ``true``/``false`` as in JSON.
    """
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(scalar_text(v) for v in value) + "]"
    return str(value)


def _is_entry(value: Any) -> bool:
    """Whether ``value`` is a matrix entry: a scalar or a two-element interval of scalars."""
    if isinstance(value, list | tuple):
        return len(value) == 2 and not any(isinstance(v, list | tuple | dict) for v in value)
    return not isinstance(value, dict)


def value_view(value: Any) -> dict[str, Any]:
    """Classify ``value`` as a scalar, matrix, list or mapping view (see the module docstring)."""
    if isinstance(value, dict):
        return {"type": "mapping", "rows": [[str(k), value_view(v)] for k, v in value.items()]}
    if isinstance(value, list | tuple):
        rows = list(value)
        if rows and all(isinstance(r, list | tuple) and r for r in rows):
            width = len(rows[0])
            if all(len(r) == width and all(_is_entry(e) for e in r) for r in rows):
                return {"type": "matrix", "rows": [[scalar_text(e) for e in r] for r in rows]}
        items = [value_view(v) for v in rows]
        return {"type": "list", "items": items, "inline": all(i["type"] == "scalar" for i in items)}
    return {"type": "scalar", "text": scalar_text(value)}


def expression_segments(expr: str) -> list[dict[str, Any]]:
    """Split a kernel-grammar expression into text and superscript segments for display.

    ``x^2`` becomes ``[{"text": "x"}, {"sup": [{"text": "2"}]}]``; the exponent is the grammar's
    ``unary`` (signs, then one atom; a parenthesised exponent loses its parentheses) and is split
    recursively. Binary ``+`` and ``-`` get spaces around them. Text outside the grammar is kept
    as it is.

    Parameters
    ----------
    expr : str
        An expression string.

    Returns
    -------
    list of dict
        Each segment is ``{"text": str}`` or ``{"sup": [segment, ...]}``.
    """
    tokens = _TOKEN.findall(expr)
    segments, end = _segments(tokens, 0, len(tokens))
    return segments if end == len(tokens) else [{"text": expr}]


def _atom_end(tokens: list[str], i: int, stop: int) -> int:
    """Index after the atom starting at ``tokens[i]`` (a name with its call, or a parenthesis)."""
    if i >= stop:
        return i
    j = i + 1
    opens = tokens[i] == "("
    if tokens[i][0].isalpha() or tokens[i][0] == "_":
        opens = j < stop and tokens[j] == "("
        j += opens
    if not opens:
        return j
    depth = 1
    while j < stop and depth:
        depth += {"(": 1, ")": -1}.get(tokens[j], 0)
        j += 1
    return j


def _unary_end(tokens: list[str], i: int, stop: int) -> int:
    """Index after the grammar's ``unary`` starting at ``tokens[i]`` (signs, atom, ``^ unary``)."""
    start = i
    while i < stop and tokens[i] == "-":
        i += 1
    end = _atom_end(tokens, i, stop)
    if end == i:
        return start
    return _unary_end(tokens, end + 1, stop) if end < stop and tokens[end] == "^" else end


def _segments(tokens: list[str], start: int, stop: int) -> tuple[list[dict[str, Any]], int]:
    """Segments for ``tokens[start:stop]``; also returns the index where splitting stopped."""
    out: list[dict[str, Any]] = []
    text = ""
    i = start
    while i < stop:
        tok = tokens[i]
        if tok == "^":
            lo, end = i + 1, _unary_end(tokens, i + 1, stop)
            if end <= lo or end > stop:
                return out, i
            hi = end
            if tokens[lo] == "(" and _atom_end(tokens, lo, stop) == end:
                lo, hi = lo + 1, hi - 1
            sup, reached = _segments(tokens, lo, hi)
            if reached != hi:
                return out, i
            if text:
                out.append({"text": text})
                text = ""
            out.append({"sup": sup})
            i = end
            continue
        binary = tok in _ADDITIVE and i > start and tokens[i - 1] not in _BEFORE_UNARY
        text += f" {tok} " if binary else tok
        i += 1
    if text:
        out.append({"text": text})
    return out, i


def _pairs(items: Any) -> list[list[Any]]:
    """``[[name, expr], ...]`` as ``[[name, segments], ...]``."""
    return [[str(name), expression_segments(str(expr))] for name, expr in items or []]


def _system_view(system: dict[str, Any]) -> dict[str, Any]:
    """The model section: identification, variables, parameters, equations, equilibria."""
    equilibria = [
        {"name": str(eq.get("name") or "—"), "state": _pairs(eq.get("state")),
         "input": _pairs(eq.get("input"))}
        for eq in system.get("equilibria") or []
    ]
    return {
        "name": str(system.get("name") or ""),
        "title": str(system.get("title") or system.get("name") or "untitled system"),
        "source": str(system.get("source") or ""),
        "file": str(system.get("file") or ""),
        "hash": str(system.get("hash") or ""),
        "states": [str(s) for s in system.get("states") or []],
        "inputs": [str(u) for u in system.get("inputs") or []],
        "parameters": _pairs(system.get("parameters")),
        "equations": _pairs(system.get("equations")),
        "equilibria": equilibria,
    }


def _certificate_view(cert: dict[str, Any]) -> dict[str, Any]:
    """One certificate card; ``theorem`` may be a name or the file's ``{"name", "citation"}``."""
    theorem = cert.get("theorem")
    citation = cert.get("citation")
    if isinstance(theorem, dict):
        citation = citation or theorem.get("citation")
        theorem = theorem.get("name")
    evidence = dict(cert.get("evidence") or {})
    warnings = evidence.pop("warnings", None) or []
    obligations = [
        {"name": str(ob.get("name") or ""), "method": str(ob.get("method") or ""),
         "verdict": str(ob.get("verdict") or "unknown"), "class": verdict_class(ob.get("verdict")),
         "detail": str(ob.get("detail") or "")}
        for ob in cert.get("obligations") or []
    ]
    return {
        "id": str(cert.get("id") or ""),
        "kind": str(cert.get("kind") or ""),
        "theorem": str(theorem or ""),
        "citation": str(citation or ""),
        "verdict": str(cert.get("verdict") or "unknown"),
        "class": verdict_class(cert.get("verdict")),
        "instantiation": [[str(k), value_view(v)] for k, v in (cert.get("instantiation") or {}).items()],
        "claims": [[str(k), value_view(v)] for k, v in (cert.get("claims") or {}).items()],
        "obligations": obligations,
        "evidence": [[str(k), value_view(v)] for k, v in evidence.items()],
        "warnings": [scalar_text(w) for w in warnings],
        "trusted": str(cert.get("trusted") or ""),
    }


def _provenance_rows(provenance: dict[str, Any]) -> list[list[Any]]:
    """Provenance as ``[label, value]`` rows: known keys first, in a fixed order, then the rest."""
    keys = [k for k in _PROVENANCE_LABELS if k in provenance]
    keys += [k for k in provenance if k not in _PROVENANCE_LABELS]
    return [[_PROVENANCE_LABELS.get(k, str(k)), value_view(provenance[k])] for k in keys]


def build_view(report: dict[str, Any]) -> dict[str, Any]:
    """Prepare the view data of a report.

    Parameters
    ----------
    report : dict
        The CLI's report dict (``system``, ``verdict``, ``certificates``, ``provenance``); any
        part may be missing or empty.

    Returns
    -------
    dict
        ``system``, ``verdict``, ``class`` (its style class), ``summary`` (certificates per
        verdict, in words), ``certificates``, ``provenance`` rows and ``version``; all of it
        JSON-serialisable, with strings and flags as the only scalars.
    """
    certificates = [_certificate_view(c) for c in report.get("certificates") or []]
    counts = {v: sum(c["class"] == v for c in certificates) for v in (*VERDICTS, "unknown")}
    summary = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    plural = "" if len(certificates) == 1 else "s"
    return {
        "system": _system_view(report.get("system") or {}),
        "verdict": str(report.get("verdict") or "unknown"),
        "class": verdict_class(report.get("verdict")),
        "summary": f"{len(certificates)} certificate{plural}" + (f": {summary}" if summary else ""),
        "certificates": certificates,
        "provenance": _provenance_rows(report.get("provenance") or {}),
        "version": str((report.get("provenance") or {}).get("certify_version") or ""),
    }
