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

Plots (``{"title", "svg"}``, from certify.simulate) are the one place where markup passes
through: `clean_svg` admits only a well-formed SVG made of drawing elements, with no scripts,
event handlers, foreign content or external references, and prefixes its ids so several plots
can share a page. A plot that fails is shown as a note instead.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from typing import Any

VERDICTS = ("verified", "rejected", "inconclusive")

_TOKEN = re.compile(r"\d+|[A-Za-z_][A-Za-z0-9_]*|\S")
_ADDITIVE = {"+", "-"}
_BEFORE_UNARY = {"+", "-", "*", "/", "^", "("}
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")

#: Elements a plot may contain (SVG drawing elements; matplotlib uses a subset).
_SVG_ELEMENTS = frozenset({
    "svg", "g", "defs", "path", "use", "clipPath", "rect", "circle", "ellipse", "line", "polyline",
    "polygon", "text", "tspan", "style", "title", "desc", "linearGradient", "radialGradient", "stop",
    "pattern", "mask", "symbol", "marker",
})
_SVG_NS = "{http://www.w3.org/2000/svg}"
_SVG_PROLOG = re.compile(r'\A\s*(<\?xml[^>]*\?>\s*)?(<!DOCTYPE svg PUBLIC "[^"<>]*"\s*"[^"<>]*"\s*>\s*)?')
_SVG_ROOT_ATTRIBUTES = frozenset({"width", "height", "viewBox", "version", "preserveAspectRatio"})
#: The only style sheet a plot may carry (matplotlib's): stroke defaults for every element.
_SVG_STYLE = re.compile(r"\s*\*\s*\{\s*(stroke-[a-z]+\s*:\s*[a-z]+\s*;?\s*)*\}\s*")
_SVG_BAD_TEXT = re.compile(r"@import|url\((?!#)|expression\(|javascript:|<!(?!--)", re.I)
MAX_SVG_CHARS = 4_000_000
#: At most this many counterexamples are listed in a card (the count says how many there are).
MAX_COUNTEREXAMPLES = 20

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


def _certificate_view(cert: dict[str, Any], index: int = 0) -> dict[str, Any]:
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
        "simulation": _simulation_view(cert.get("simulation"), cert.get("verdict")),
        "plots": _plots_view(cert.get("plots"), f"c{index}p"),
    }


def clean_svg(svg: Any, prefix: str) -> str | None:
    """Return ``svg`` ready to inline (prolog removed, ids prefixed), or ``None`` if it is unsafe.

    Admitted: a well-formed document whose root is ``<svg>`` (size attributes only), whose
    elements are all in `_SVG_ELEMENTS`, with no ``on*`` attribute, no reference that is not a
    local ``#id``, no style sheet but matplotlib's stroke defaults (an inline ``<style>`` would
    restyle the whole page), and no ``@import``, ``javascript:``, non-local ``url(...)`` or
    ``<!`` declaration anywhere in it.

    Parameters
    ----------
    svg : str
        The SVG text (matplotlib's output, XML prolog and DOCTYPE allowed).
    prefix : str
        Prepended to every ``id`` and local reference; letters, digits and ``-`` only.
    """
    if not isinstance(svg, str) or len(svg) > MAX_SVG_CHARS:
        return None
    body = _SVG_PROLOG.sub("", svg, count=1)
    if _SVG_BAD_TEXT.search(body):
        return None
    try:
        root = ET.fromstring(body)
    except ET.ParseError:
        return None
    for element in root.iter():
        tag = element.tag if isinstance(element.tag, str) else ""
        local = tag.removeprefix(_SVG_NS)
        if local not in _SVG_ELEMENTS or (tag.startswith("{") and not tag.startswith(_SVG_NS)):
            return None
        if local == "style" and (len(element) or not _SVG_STYLE.fullmatch(element.text or "")):
            return None
        for name, value in element.attrib.items():
            local_name = name.rsplit("}", 1)[-1].lower()
            if local_name.startswith("on") or (local_name == "href" and not value.startswith("#")):
                return None
    if root.tag not in ("svg", _SVG_NS + "svg") or not set(root.attrib) <= _SVG_ROOT_ATTRIBUTES:
        return None
    body = re.sub(r'(\sid=")', rf"\g<1>{prefix}", body)
    body = re.sub(r'(href="#|url\(#)', rf"\g<1>{prefix}", body)
    return body.strip()


def _plots_view(plots: Any, prefix: str) -> list[dict[str, Any]]:
    """``[{"title", "svg", "ok"}, ...]``: ``svg`` is the cleaned image, or ``""`` if rejected."""
    out = []
    for k, plot in enumerate(plots or []):
        plot = plot if isinstance(plot, dict) else {}
        svg = clean_svg(plot.get("svg"), f"{prefix}{k}-")
        out.append({"title": str(plot.get("title") or ""), "svg": svg or "", "ok": svg is not None})
    return out


def _simulation_view(simulation: Any, verdict: Any) -> dict[str, Any] | None:
    """The simulation section of a card: evidence rows, counterexamples, and the alarm flag.

    ``alarm`` is set when the kernel said verified and a simulation contradicts it: that is a bug.
    """
    if not isinstance(simulation, dict):
        return None
    sim = dict(simulation)
    found = [c if isinstance(c, dict) else {"reason": c} for c in sim.pop("counterexamples", None) or []]
    warnings = sim.pop("warnings", None) or []
    contradicts = bool(found) or bool(sim.pop("contradicts", False))
    counterexamples = [
        {"index": scalar_text(c.get("index", "")), "x0": scalar_text(c.get("x0", "")),
         "t": scalar_text(c.get("t", "")), "reason": str(c.get("reason") or "")}
        for c in found[:MAX_COUNTEREXAMPLES]
    ]
    return {
        "rows": [[str(k), value_view(v)] for k, v in sim.items()],
        "samples": scalar_text(sim.get("samples", "")),
        "counterexamples": counterexamples,
        "count": str(len(found)),
        "more": str(max(len(found) - MAX_COUNTEREXAMPLES, 0)),
        "warnings": [scalar_text(w) for w in warnings],
        "contradicts": contradicts,
        "alarm": contradicts and verdict == "verified",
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
        The CLI's report dict (``system``, ``verdict``, ``certificates``, ``scenarios``,
        ``provenance``); any part may be missing or empty. A certificate may carry ``plots``
        (``[{"title", "svg"}]``) and ``simulation`` (the evidence of certify.simulate).

    Returns
    -------
    dict
        ``system``, ``verdict``, ``class`` (its style class), ``summary`` (certificates per
        verdict, in words), ``certificates``, ``scenarios`` (plots), ``contradicted`` (ids of
        the certificates a simulation contradicts), ``provenance`` rows and ``version``; all of
        it JSON-serialisable, with strings and flags as the only scalars.
    """
    certificates = [_certificate_view(c, k) for k, c in enumerate(report.get("certificates") or [])]
    counts = {v: sum(c["class"] == v for c in certificates) for v in (*VERDICTS, "unknown")}
    summary = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    plural = "" if len(certificates) == 1 else "s"
    return {
        "system": _system_view(report.get("system") or {}),
        "verdict": str(report.get("verdict") or "unknown"),
        "class": verdict_class(report.get("verdict")),
        "summary": f"{len(certificates)} certificate{plural}" + (f": {summary}" if summary else ""),
        "certificates": certificates,
        "scenarios": _plots_view(report.get("scenarios"), "s"),
        "contradicted": [c["id"] for c in certificates if c["simulation"] and c["simulation"]["contradicts"]],
        "provenance": _provenance_rows(report.get("provenance") or {}),
        "version": str((report.get("provenance") or {}).get("certify_version") or ""),
    }
