"""Turn the CLI's report dict into view data shared by the HTML and PDF renderers.

Every scalar in the view is a string or a flag (no floats, no ``None``), so the HTML
template and the typst template only lay text out and never format numbers themselves, and the
view serialises to JSON that typst reads as data (never as markup).

Generic values (instantiation entries, claims, evidence, provenance) become tagged dicts:

- ``{"type": "scalar", "text": str}``
- ``{"type": "matrix", "mode", "rows", "shape", "note"}``: a non-empty list of equally long non-empty
  lists whose entries are scalars or ``["lo", "hi"]`` intervals (shown as ``[lo, hi]``); ``mode`` is
  ``exact`` (every entry as written), ``approx`` (too wide for a page: 4 significant digits), ``rows``
  (too wide, not numeric: one wrapping line per row) or ``summary`` (too big: ``note`` only)
- ``{"type": "list", "items": [value, ...], "inline": bool, "more": str}``: any other list of flat
  values; ``inline`` when every item is a scalar (shown as ``[a, b]`` rather than as a bulleted list);
  ``more`` counts the items left out
- ``{"type": "mapping", "rows": [[key, value], ...], "more": str, "inline": bool}``: a dict whose values
  are flat (or mappings of flat values); ``inline`` when every value is a scalar (one wrapping line)
- ``{"type": "records", "columns": [key, ...], "rows": [[value, ...], ...], "more"}``: a list of dicts
  (the blocks of a sliding mode, the designs of a linearizing law) as one table
- ``{"type": "summary", "text"}``: anything nested deeper, as one line saying what it is (the
  certificate file has it); never a generic tree
- ``{"type": "cover", ...}`` and ``{"type": "cover_family", ...}``: an interval cover, or a list of
  covers (one per face or orthant), summarised (`certify.report.cover`)
- ``{"type": "gram", "monomials", "gram"}``: a sum-of-squares hint, its basis as monomials of the states
- ``{"type": "link", "text", "href"}``: an entry shown elsewhere in the report (a generated law under
  *Closed loop*)

"Flat" is a scalar, a matrix, or an inline list or mapping.

A list of two rational strings reads ``[a, b]`` whether it is an interval or a vector, so the
interval/vector ambiguity of the formats never changes what is shown.

Large data is for machines: a report shows at most `MAX_ITEMS` items of a list, matrices that fit
a page, structure two levels deep and texts of at most `MAX_TEXT` characters, and says
what it left out (the certificate file has everything). So no template recursion, and no page count,
grows with the size of a certificate.

Plots (``{"title", "svg"}``, from certify.simulate) are the one place where markup passes
through: `clean_svg` admits only a well-formed SVG made of drawing elements, with no scripts,
event handlers, foreign content or external references, and prefixes its ids so several plots
can share a page. A plot that fails is shown as a note instead.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from fractions import Fraction
from typing import Any

from certify.report.closed_loop import closed_loop_view, dynamics_view
from certify.report.cover import cover_view, family_view, is_cover_key, is_family_key
from certify.report.text import VERDICTS, expression_segments, shorten, verdict_class
from certify.results import headline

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
#: Limits of what a page shows of generic data (the certificate file has all of it).
MAX_ITEMS, MAX_INLINE_ITEMS, MAX_NESTING, MAX_TEXT = 12, 24, 4, 1500
#: An inline mapping longer than this (keys and texts) is collapsed to one line in HTML, cut short in the PDF.
MAX_INLINE_CHARS = 500
#: A headline of a certificate that is not verified is cut to this many characters.
MAX_HEADLINE = 320
#: The largest matrix shown entry by entry: rows, columns, characters in its widest row.
MAX_MATRIX_ROWS, MAX_MATRIX_COLUMNS, MAX_MATRIX_CHARS = 8, 8, 60

_PROVENANCE_LABELS = {
    "certify_version": "certify version",
    "python": "Python",
    "dependencies": "dependencies",
    "certificate_file": "certificate file",
    "certificate_hash": "certificate hash",
    "system_hash": "system hash",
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


def _number(entry: Any) -> float | None:
    """A matrix entry as a float (an interval by its midpoint), or None if it is not a number.

    Strings are read with `fractions.Fraction` (``"p/q"``, decimals), never evaluated.
    """
    if isinstance(entry, list | tuple):
        lo, hi = (_number(e) for e in entry)
        return None if lo is None or hi is None else (lo + hi) / 2
    if isinstance(entry, bool) or entry is None:
        return None
    if isinstance(entry, int | float):
        return float(entry) if math.isfinite(entry) else None
    try:
        return float(Fraction(str(entry).strip()))
    except (ValueError, ZeroDivisionError, OverflowError):
        return None


def _matrix_view(rows: list[list[Any]]) -> dict[str, Any]:
    """A matrix as it fits a page: exact, approximated, one line per row, or a summary."""
    text = [[scalar_text(e) for e in r] for r in rows]
    n, m = len(rows), len(rows[0])
    shape = f"{n} × {m}"
    widest = max(sum(len(t) for t in r) + 3 * (m - 1) for r in text)
    if n <= MAX_MATRIX_ROWS and m <= MAX_MATRIX_COLUMNS and widest <= MAX_MATRIX_CHARS:
        return {"type": "matrix", "mode": "exact", "rows": text, "shape": shape, "note": ""}
    numbers = [[_number(e) for e in r] for r in rows]
    symmetric = n == m and all(text[i][j] == text[j][i] for i in range(n) for j in range(i))
    facts = [shape] + (["symmetric"] if symmetric else [])
    if all(x is not None for r in numbers for x in r):
        flat = [x for r in numbers for x in r if x is not None]
        facts.append(f"entries from {min(flat):.4g} to {max(flat):.4g}")
        facts.append(f"{sum(x != 0 for x in flat)} nonzero")
        if n <= MAX_MATRIX_ROWS and m <= MAX_MATRIX_COLUMNS:
            approx = [[f"{x:.4g}" for x in r if x is not None] for r in numbers]
            note = "; ".join(facts) + "; shown to 4 significant digits, exact in the certificate file"
            return {"type": "matrix", "mode": "approx", "rows": approx, "shape": shape, "note": note}
    elif n <= MAX_MATRIX_ROWS and m <= MAX_MATRIX_COLUMNS:
        return {"type": "matrix", "mode": "rows", "rows": text, "shape": shape, "note": ""}
    note = "; ".join(facts) + "; too large to show, every entry is in the certificate file"
    return {"type": "matrix", "mode": "summary", "rows": [], "shape": shape, "note": note}


def _flat(view: dict[str, Any]) -> bool:
    """Whether a view reads on one line or as one small block: a scalar, a matrix, an inline list or
    mapping."""
    return view["type"] in ("scalar", "matrix") or (view["type"] in ("list", "mapping") and view["inline"])


def _shape_words(value: Any) -> str:
    """What a nested value is, in a few words: ``a list of 16 lists, 9 levels deep``."""
    levels, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        levels = max(levels, d)
        if d < 64 and isinstance(v, dict):
            stack += [(x, d + 1) for x in v.values()]
        elif d < 64 and isinstance(v, list | tuple):
            stack += [(x, d + 1) for x in v]
    kind = "mapping" if isinstance(value, dict) else "list"
    items = list(value.values()) if isinstance(value, dict) else list(value)
    inner = {("mappings" if isinstance(x, dict) else "lists" if isinstance(x, list | tuple) else "values")
             for x in items}
    what = f"{len(items)} {inner.pop()}" if len(inner) == 1 else f"{len(items)} entries"
    deep = f"more than {levels - 1}" if levels >= 64 else str(levels)
    return f"a {kind} of {what}, {deep} levels deep"


def _records(rows: list[Any], depth: int) -> dict[str, Any] | None:
    """A list of mappings as one table (a column per key, a row per mapping), or None when a cell
    would not be flat."""
    if not rows or not all(isinstance(r, dict) and r for r in rows):
        return None
    columns: list[str] = []
    for r in rows:
        columns += [str(k) for k in r if str(k) not in columns]
    shown = rows[:MAX_ITEMS]
    cells = [[value_view(r[c], depth + 2) if c in r else {"type": "scalar", "text": "—"} for c in columns]
             for r in shown]
    if not all(_flat(v) for row in cells for v in row):
        return None
    return {"type": "records", "columns": columns, "rows": cells, "more": str(max(len(rows) - MAX_ITEMS, 0))}


def value_view(value: Any, depth: int = 0) -> dict[str, Any]:
    """Classify ``value`` as a scalar, matrix, list, mapping or records view (see the module docstring).

    Structure is shown two levels deep at most and never as a generic tree: a list of scalars or a
    mapping of scalars reads on one line, a list of mappings with the same keys is a table
    (``records``), a mapping is a table of its entries (each flat, or a mapping of flat values), a list
    a bulleted list of flat items; anything deeper is one line saying what it is (``summary``), since
    the certificate file has it all. Lists and mappings keep at most `MAX_ITEMS` items
    (`MAX_INLINE_ITEMS` for a list of scalars); long texts are cut at `MAX_TEXT`.
    """
    nested = isinstance(value, dict | list | tuple)
    summary = {"type": "summary", "text": _shape_words(value) if nested else ""}
    if isinstance(value, dict | list | tuple) and depth >= MAX_NESTING:
        return summary
    if isinstance(value, dict):
        rows: list[list[Any]] = [[str(k), value_view(v, depth + 1)]
                                 for k, v in list(value.items())[:MAX_ITEMS]]
        inline = all(v["type"] == "scalar" for _, v in rows)
        ok = all(_flat(v) or v["type"] in ("list", "records")
                 or (v["type"] == "mapping" and all(_flat(x) for _, x in v["rows"])) for _, v in rows)
        if not ok:
            return summary
        view = {"type": "mapping", "rows": rows, "more": str(max(len(value) - MAX_ITEMS, 0)),
                "inline": inline, "collapsed": ""}
        chars = sum(len(k) + len(v.get("text", "")) for k, v in rows)
        if inline and chars > MAX_INLINE_CHARS:
            # Long texts side by side (the Hurwitz determinants of an ε sweep): one line until opened; the
            # PDF shows each cut short.
            keys = ", ".join(k for k, _ in rows[:4]) + (", …" if len(rows) > 4 else "")
            count = f"{chars:,}".replace(",", " ")
            view["collapsed"] = f"{len(value)} entries ({keys}), {count} characters"
            view["short"] = [[k, {"type": "scalar", "text": shorten(v["text"], 90)}] for k, v in rows]
        return view
    if isinstance(value, list | tuple):
        elements = list(value)
        if elements and all(isinstance(r, list | tuple) and r for r in elements):
            width = len(elements[0])
            if all(len(r) == width and all(_is_entry(e) for e in r) for r in elements):
                return _matrix_view(elements)
        records = _records(elements, depth)
        if records is not None:
            return records
        inline = not any(isinstance(v, list | tuple | dict) for v in elements)
        keep = MAX_INLINE_ITEMS if inline else MAX_ITEMS
        items = [value_view(v, depth + 1) for v in elements[:keep]]
        if not all(_flat(v) for v in items):
            return summary
        return {"type": "list", "items": items, "inline": inline, "more": str(max(len(elements) - keep, 0))}
    text = scalar_text(value)
    if len(text) > MAX_TEXT:
        text = text[:MAX_TEXT] + f"… ({len(text)} characters: see the certificate file)"
    return {"type": "scalar", "text": text}


def _pairs(items: Any) -> list[list[Any]]:
    """``[[name, expr], ...]`` as ``[[name, segments], ...]``."""
    return [[str(name), expression_segments(str(expr))] for name, expr in items or []]


def _system_view(system: dict[str, Any], certificates: list[dict[str, Any]]) -> dict[str, Any]:
    """The model section: identification, variables, parameters, equations, closed loop, equilibria."""
    equilibria = [
        {"name": str(eq.get("name") or "—"), "state": _pairs(eq.get("state")),
         "input": _pairs(eq.get("input"))}
        for eq in system.get("equilibria") or []
    ]
    dynamics = dynamics_view(system)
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
        "dynamics": dynamics["entries"],
        "lets": dynamics["lets"],
        "closed_loop": closed_loop_view(system, certificates),
        "equilibria": equilibria,
    }


def _monomial(exponents: Any, names: list[str]) -> str:
    """A basis monomial ``[2, 1]`` over the states as ``x1^2*x2`` (``1`` for the constant)."""
    factors = [n if e == 1 else f"{n}^{e}" for n, e in zip(names, exponents, strict=False)
               if isinstance(e, int) and e > 0]
    return "*".join(factors) or "1"


def _instantiation_entry(key: str, value: Any, frames: dict[str, Any], kind: str, index: int,
                         states: list[str]) -> dict[str, Any]:
    """An instantiation value's view: covers are summarised (one, or a list of them, over their frames),
    a Gram hint names its monomials, a generated law points to the closed loop where it is shown."""
    frame = frames.get(key)
    if is_cover_key(key) and isinstance(value, list | str):
        return cover_view(value, frame)
    if is_family_key(key) and isinstance(value, list):
        family = frame if isinstance(frame, dict) else {}
        return family_view(value, family.get("family"), str(family.get("what") or ""))
    if kind == "linearizing_law" and key in ("law", "extension") and isinstance(value, dict):
        if key == "law":
            chars = sum(len(str(u)) for u in value.get("u") or [])
            count = f"{chars:,}".replace(",", " ")
            text = (f"u = α(x, v) with new inputs {', '.join(str(v) for v in value.get('inputs') or [])} "
                    f"({count} characters): shown in its factored form under Closed loop")
            return {"type": "link", "text": text, "href": f"#law-{index + 1}-1"}
        states = [str(x) for x in value.get("states") or []] or ["ν"]
        text = (f"{value.get('input')} = ψ, solved from y{value.get('output')}^({value.get('order')}) = "
                f"{states[0]}, with the chain {', '.join(states)} → {value.get('input_name')} (a new input): "
                "shown under Closed loop")
        return {"type": "link", "text": text, "href": f"#law-{index + 1}-psi"}
    if isinstance(value, dict) and set(value) == {"basis", "gram"} and isinstance(value["basis"], list):
        monomials = [expression_segments(_monomial(e, states)) for e in value["basis"][:MAX_INLINE_ITEMS]]
        left = max(len(value["basis"]) - MAX_INLINE_ITEMS, 0)
        return {"type": "gram", "monomials": monomials, "more": str(left),
                "gram": value_view(value["gram"], 1)}
    return value_view(value)


def _certificate_view(cert: dict[str, Any], index: int = 0,
                      states: list[str] | None = None) -> dict[str, Any]:
    """One certificate card; ``theorem`` may be a name or the file's ``{"name", "citation"}``.

    ``cert["cover_frames"]`` (optional) maps an instantiation key holding a cover to the box it
    covers (see `certify.report.cover.cover_view`). A claim equal to the instantiation's entry of
    the same name is listed in ``claims_as_instantiated`` rather than shown twice.
    """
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
    verdict = str(cert.get("verdict") or "unknown")
    statement = str(cert.get("statement") or "")
    frames = cert.get("cover_frames") or {}
    instantiation = cert.get("instantiation") or {}
    claims = cert.get("claims") or {}
    as_instantiated = [str(k) for k, v in claims.items() if k in instantiation and instantiation[k] == v]
    return {
        "id": str(cert.get("id") or ""),
        "kind": str(cert.get("kind") or ""),
        "theorem": str(theorem or ""),
        "citation": str(citation or ""),
        "verdict": verdict,
        "class": verdict_class(verdict),
        "statement": statement,
        "headline": _card_headline(cert, verdict, statement),
        "instantiation": [[str(k), _instantiation_entry(str(k), v, frames, str(cert.get("kind") or ""), index,
                                                         states or [])]
                          for k, v in instantiation.items()],
        "claims": [[str(k), value_view(v)] for k, v in claims.items() if k not in as_instantiated],
        "claims_as_instantiated": as_instantiated,
        "obligations": obligations,
        "evidence": [[str(k), value_view(v)] for k, v in evidence.items()],
        "warnings": [scalar_text(w) for w in warnings],
        "trusted": str(cert.get("trusted") or ""),
        "checked": str(cert.get("checked") or ""),
        "simulation": _simulation_view(cert.get("simulation"), cert.get("verdict")),
        "plots": _plots_view(cert.get("plots"), f"c{index}p"),
    }


def _card_headline(cert: dict[str, Any], verdict: str, statement: str) -> str:
    """The card's headline; when not verified, the first failing hypothesis cut to `MAX_HEADLINE` characters
    (the obligations table below has its whole detail)."""
    text = str(cert.get("headline") or headline(verdict, statement, cert.get("obligations") or []))
    if verdict == "verified":
        return text
    return shorten(text, MAX_HEADLINE, " (the obligations below have it all)")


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


def _sweep_note(evidence: Any) -> str:
    """One line on a scenario's ε sweep (singularly perturbed systems), or ``""`` when there is none."""
    sweep = evidence.get("epsilon_sweep") if isinstance(evidence, dict) else None
    if not isinstance(sweep, dict) or "critical_epsilon" not in sweep:
        return ""
    critical, failure = sweep.get("critical_epsilon"), sweep.get("first_failure")
    text = (f"ε sweep (evidence, not proof): converged for every grid ε ≤ {critical:g}"
            if isinstance(critical, int | float) else "ε sweep (evidence, not proof): no grid ε converged")
    if isinstance(failure, dict) and isinstance(failure.get("epsilon"), int | float):
        what = failure.get("stopped") or failure.get("observed") or failure.get("outcome")
        text += f"; at ε = {failure['epsilon']:g}: {what}"
        if failure.get("outcome") == "not converged":
            text += " (one start and a finite horizon: not a counterexample)"
    return text


def _newton_note(evidence: Any) -> str:
    """Where a scenario's Newton estimators ended (systems with ``newton`` lines), or ``""``."""
    blocks = evidence.get("newton") if isinstance(evidence, dict) else None
    if not isinstance(blocks, list):
        return ""
    return "; ".join(str(b["note"]) for b in blocks if isinstance(b, dict) and isinstance(b.get("note"), str))


def _plots_view(plots: Any, prefix: str) -> list[dict[str, Any]]:
    """``[{"title", "svg", "ok", "note"}, ...]``: ``svg`` is the cleaned image, or ``""`` if rejected;
    ``note`` a line of evidence under the plot (an ε sweep, where Newton estimators ended), or ``""``."""
    out = []
    for k, plot in enumerate(plots or []):
        plot = plot if isinstance(plot, dict) else {}
        svg = clean_svg(plot.get("svg"), f"{prefix}{k}-")
        out.append({"title": str(plot.get("title") or ""), "svg": svg or "", "ok": svg is not None,
                    "note": ". ".join(n for n in (_sweep_note(plot.get("evidence")),
                                                  _newton_note(plot.get("evidence"))) if n)})
    return out


def _simulation_view(simulation: Any, verdict: Any) -> dict[str, Any] | None:
    """The simulation section of a card: evidence rows, counterexamples, and the alarm flag.

    ``alarm`` is set when the kernel said verified and a simulation contradicts it: that is a bug.
    An empty dict, or one with only ``skipped`` (the reason), means nothing was simulated: then
    ``skipped`` holds the reason and nothing else is shown.
    """
    if not isinstance(simulation, dict):
        return None
    sim = dict(simulation)
    skipped = str(sim.pop("skipped", "") or "")
    if not sim:
        return {"skipped": skipped or "no simulation was run", "rows": [], "samples": "", "set": "",
                "counterexamples": [], "count": "0", "more": "0", "warnings": [], "contradicts": False,
                "alarm": False}
    found = [c if isinstance(c, dict) else {"reason": c} for c in sim.pop("counterexamples", None) or []]
    warnings = sim.pop("warnings", None) or []
    contradicts = bool(found) or bool(sim.pop("contradicts", False))
    counterexamples = [
        {"index": scalar_text(c.get("index", "")), "x0": scalar_text(c.get("x0", "")),
         "t": scalar_text(c.get("t", "")), "reason": str(c.get("reason") or "")}
        for c in found[:MAX_COUNTEREXAMPLES]
    ]
    return {
        "skipped": "",
        "rows": [[str(k), value_view(v)] for k, v in sim.items()],
        "samples": scalar_text(sim.get("samples", "")),
        "set": scalar_text(sim.get("set", "")),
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
        ``provenance``, optionally ``headline`` and ``certificate_href``); any part may be missing
        or empty. A certificate may carry ``statement``, ``headline``, ``plots`` (``[{"title",
        "svg"}]``), ``simulation`` (the evidence of certify.simulate, or ``{"skipped": reason}``)
        and ``cover_frames``.

    Returns
    -------
    dict
        ``system`` (with ``dynamics``, ``lets`` and ``closed_loop``: `certify.report.closed_loop`),
        ``verdict``, ``class`` (its style class), ``summary`` (certificates per
        verdict, in words), ``headline`` (``report["headline"]``, else the summary and what was
        proved), ``certificate_file`` and ``certificate_href`` (a link to it), ``certificates``,
        ``scenarios`` (plots), ``contradicted`` (ids of the certificates a simulation contradicts),
        ``provenance`` rows and ``version``; all of it JSON-serialisable, with strings and flags
        as the only scalars.
    """
    system = report.get("system") or {}
    states = [str(x) for x in system.get("states") or []]
    raw = [c if isinstance(c, dict) else {} for c in report.get("certificates") or []]
    certificates = [_certificate_view(c, k, states) for k, c in enumerate(raw)]
    counts = {v: sum(c["class"] == v for c in certificates) for v in (*VERDICTS, "unknown")}
    summary = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    plural = "" if len(certificates) == 1 else "s"
    summary = f"{len(certificates)} certificate{plural}" + (f": {summary}" if summary else "")
    provenance = report.get("provenance") or {}
    return {
        "system": _system_view(system, raw),
        "verdict": str(report.get("verdict") or "unknown"),
        "class": verdict_class(report.get("verdict")),
        "summary": summary,
        "headline": str(report.get("headline") or _system_headline(summary, certificates)),
        "certificate_file": str(provenance.get("certificate_file") or ""),
        "certificate_href": str(report.get("certificate_href") or ""),
        "certificates": certificates,
        "scenarios": _plots_view(report.get("scenarios"), "s"),
        "contradicted": [c["id"] for c in certificates if c["simulation"] and c["simulation"]["contradicts"]],
        "provenance": _provenance_rows(provenance),
        "version": str(provenance.get("certify_version") or ""),
    }


def _system_headline(summary: str, certificates: list[dict[str, Any]]) -> str:
    """The system's summary line when the report has none: the counts, then what was proved."""
    proved = [c["statement"] for c in certificates if c["verdict"] == "verified" and c["statement"]]
    return summary + (f"; proved: {'; '.join(proved)}" if proved else "")
