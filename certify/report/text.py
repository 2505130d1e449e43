"""Text helpers the report views share: verdict classes and expressions split for superscripts."""

from __future__ import annotations

import re
from typing import Any

VERDICTS = ("verified", "rejected", "inconclusive")

_TOKEN = re.compile(r"\d+|[A-Za-z_][A-Za-z0-9_]*|\S")
_ADDITIVE = {"+", "-"}
_BEFORE_UNARY = {"+", "-", "*", "/", "^", "(", "[", ",", "="}
#: Separators written with a space after them (a vector's entries, a substitution's assignments).
_SPACED = {",": ", ", "=": " = "}


def verdict_class(verdict: Any) -> str:
    """Return the style class of a verdict: one of `VERDICTS`, or ``"unknown"``."""
    return verdict if verdict in VERDICTS else "unknown"


def shorten(text: str, limit: int, tail: str = "") -> str:
    """``text`` cut to about ``limit`` characters at a space, with ``…`` and ``tail`` after the cut."""
    text = " ".join(text.split())
    if len(text) <= limit:
        return text
    cut = text.rfind(" ", limit // 2, limit)
    return text[:cut if cut > 0 else limit].rstrip(",;: ") + " …" + tail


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
        if text and (text[-1].isalnum() or text[-1] == "_") and (tok[0].isalnum() or tok[0] == "_"):
            text += " "  # two words side by side (``expr with x = a``): keep them apart
        text += f" {tok} " if binary else _SPACED.get(tok, tok)
        i += 1
    if text:
        out.append({"text": text})
    return out, i



__all__ = ["VERDICTS", "expression_segments", "shorten", "verdict_class"]
