"""The view of a generic value: instantiation entries, claims, evidence and provenance become tagged
dicts that the HTML and PDF templates lay out without formatting numbers or recursing:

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
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

from certify.report.text import shorten

#: Limits of what a page shows of generic data (the certificate file has all of it).
MAX_ITEMS, MAX_INLINE_ITEMS, MAX_NESTING, MAX_TEXT = 12, 24, 4, 1500
#: An inline mapping longer than this (keys and texts) is collapsed to one line in HTML, cut short in the PDF.
MAX_INLINE_CHARS = 500
#: The largest matrix shown entry by entry: rows, columns, characters in its widest row.
MAX_MATRIX_ROWS, MAX_MATRIX_COLUMNS, MAX_MATRIX_CHARS = 8, 8, 60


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
