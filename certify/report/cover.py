"""Interval covers (bisection trees) shown to a person: a summary and a plot, never the tree.

A cover of a box (docs/formats.md, *Covers*) is a leaf label, or ``[d, left, right]``: the box split at
the midpoint of coordinate ``d``. The kernel checks every leaf; a report only needs what a reader can
take in: how many leaves of each kind, how deep the bisection went, the smallest box, and a picture
of the leaves over the box (the full tree stays in the certificate file, for machines).

Everything here walks the tree with an explicit stack, so the work is linear in its size and no
recursion depth (Python's, Jinja's or typst's) grows with the data.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any
from xml.sax.saxutils import escape

import numpy as np

#: Fill colour of each leaf label; any other label is drawn in `OTHER_COLOUR`.
LEAF_COLOURS = {
    "outside": "#d0d7de",
    "decrease": "#4ac26b",
    "positive": "#4ac26b",
    "linear": "#54aeff",
}
OTHER_COLOUR = "#d4a72c"
MIXED_COLOUR = "#8c959f"
#: Plot geometry in SVG user units (the plot scales to its container).
PLOT_SIDE, MARGIN_LEFT, MARGIN_BOTTOM, MARGIN_TOP, MARGIN_RIGHT = 300.0, 50.0, 44.0, 10.0, 14.0
FONT_SIZE = 14
#: A subtree whose box is below this size (in plot units, both ways) is drawn as one rectangle.
MIN_DRAWN = 0.75
ELLIPSE_POINTS = 96
#: Depth beyond which a tree is malformed (the kernel's limit is 40).
MAX_COVER_DEPTH = 64


class MalformedCover(ValueError):
    """The tree is not a cover: it names the JSON path of the first bad node."""


def is_cover_key(key: str) -> bool:
    """Whether an instantiation entry holds a cover (``cover``, ``S_cover``, ``..._cover``)."""
    return key == "cover" or key.endswith("_cover")


def _fmt(x: float) -> str:
    """A plot coordinate: two decimals, no trailing zeros, no ``-0``."""
    text = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _label(x: float) -> str:
    """A tick label: 4 significant digits."""
    return f"{x:.4g}"


def _walk(tree: Any, dim: int) -> list[tuple[str, list[float], list[float], int]]:
    """Every leaf as ``(label, lo, hi, depth)``, depth first, left first; boxes in the unit box.

    Raises
    ------
    MalformedCover
        For a node that is neither a label nor ``[d, left, right]`` with an integer ``d``, or that
        lies deeper than `MAX_COVER_DEPTH`.
    """
    leaves = []
    stack: list[tuple[Any, list[float], list[float], int, str]] = [(tree, [0.0] * dim, [1.0] * dim, 0, "")]
    while stack:
        node, lo, hi, depth, path = stack.pop()
        if isinstance(node, str):
            leaves.append((node, lo, hi, depth))
            continue
        if not (isinstance(node, list) and len(node) == 3 and type(node[0]) is int
                and 0 <= node[0] < dim and depth < MAX_COVER_DEPTH):
            raise MalformedCover(f"cover{path} is not a label or [d, left, right] with 0 <= d < {dim} "
                                 f"(or lies deeper than {MAX_COVER_DEPTH})")
        d = node[0]
        mid = (lo[d] + hi[d]) / 2
        right_lo, left_hi = [*lo], [*hi]
        right_lo[d], left_hi[d] = mid, mid
        stack.append((node[2], right_lo, hi, depth + 1, f"{path}[2]"))
        stack.append((node[1], lo, left_hi, depth + 1, f"{path}[1]"))
    return leaves


def _dimension(tree: Any) -> int:
    """The dimension a frameless cover implies: its largest split coordinate plus one (at least 1)."""
    dim, stack = 1, [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, list) and len(node) == 3 and type(node[0]) is int and node[0] >= 0:
            dim = max(dim, node[0] + 1)
            stack.extend((node[1], node[2]))
    return dim


def cover_view(tree: Any, frame: dict[str, Any] | None) -> dict[str, Any]:
    """Summarise a cover and plot its leaves.

    Parameters
    ----------
    tree : Any
        The cover, as in the certificate file.
    frame : dict, optional
        What the cover is a cover of: ``names`` (one per coordinate), ``box`` (``[[lo, hi], ...]``,
        floats) and optionally ``ellipsoid`` (``center``, ``P``, ``level``: the set {(x − c)ᵀP(x − c)
        ≤ level} the cover certifies, drawn over the leaves). Without it the unit box is used.

    Returns
    -------
    dict
        ``{"type": "cover", "leaves", "depth", "kinds": [[label, count, colour], ...], "smallest",
        "projection", "ellipse", "svg"}`` (strings and a flag; no plot for a single leaf), or a
        scalar view naming the malformed node.
    """
    frame = frame or {}
    names = [str(n) for n in frame.get("names") or []]
    box = [(float(lo), float(hi)) for lo, hi in frame.get("box") or []]
    dim = len(box) if box and len(box) == len(names) else _dimension(tree)
    if len(box) != dim or not all(math.isfinite(lo) and math.isfinite(hi) and lo < hi for lo, hi in box):
        box = [(0.0, 1.0)] * dim
    if len(names) != dim:
        names = [f"x{k + 1}" for k in range(dim)]
    try:
        leaves = _walk(tree, dim)
    except MalformedCover as bad:
        return {"type": "scalar", "text": f"malformed cover (the kernel rejects it): {bad}"}
    counts = Counter(label for label, *_ in leaves)
    def volume(leaf: tuple[str, list[float], list[float], int]) -> float:
        return math.prod(h - lw for lw, h in zip(leaf[1], leaf[2], strict=True))

    _, lo, hi, _ = min(leaves, key=volume)
    widths = [(h - lw) * (b - a) for lw, h, (a, b) in zip(lo, hi, box, strict=True)]
    smallest = " × ".join(f"{_label(w)} in {n}" for n, w in zip(names, widths, strict=True))
    return {
        "type": "cover",
        "leaves": str(len(leaves)),
        "depth": str(max(depth for *_, depth in leaves)),
        "kinds": [[k, str(n), LEAF_COLOURS.get(k, OTHER_COLOUR)] for k, n in sorted(counts.items())],
        "smallest": smallest,
        "projection": "" if dim <= 2 else f"projected onto ({names[0]}, {names[1]})",
        "ellipse": bool(frame.get("ellipsoid")) and dim >= 2 and len(leaves) > 1,
        "svg": _plot(leaves, names, box, frame.get("ellipsoid")) if len(leaves) > 1 else "",
    }


def _text(x: float, y: float, content: str, anchor: str = "start") -> str:
    """One SVG label in the plot's font."""
    return (f'<text x="{_fmt(x)}" y="{_fmt(y)}" text-anchor="{anchor}" font-family="DejaVu Sans Mono, '
            f'monospace" font-size="{FONT_SIZE}" fill="#1f2328">{escape(content)}</text>')


def _cells(leaves: list[tuple[str, list[float], list[float], int]], flat: bool, width: float,
           height: float) -> dict[tuple[str, str, str, str], str]:
    """Rectangles ``(x, y, w, h)`` in plot units (y down, from the top left), each with its colour.

    Leaves that project onto one rectangle are drawn once; leaves smaller than `MIN_DRAWN` both ways
    snap to a `MIN_DRAWN` grid, so the picture has a bounded number of rectangles; a rectangle whose
    leaves disagree is drawn in `MIXED_COLOUR`.
    """
    cells: dict[tuple[str, str, str, str], str] = {}
    for label, lo, hi, _ in leaves:
        ylo, yhi = (0.0, 1.0) if flat else (lo[1], hi[1])
        x, y, w, h = lo[0] * width, (1 - yhi) * height, (hi[0] - lo[0]) * width, (yhi - ylo) * height
        if w < MIN_DRAWN and h < MIN_DRAWN:
            x, y = round(x / MIN_DRAWN) * MIN_DRAWN, round(y / MIN_DRAWN) * MIN_DRAWN
            w = h = MIN_DRAWN
        key = (_fmt(MARGIN_LEFT + x), _fmt(MARGIN_TOP + y), _fmt(w), _fmt(h))
        colour = LEAF_COLOURS.get(label, OTHER_COLOUR)
        cells[key] = colour if cells.get(key, colour) == colour else MIXED_COLOUR
    return cells


def _plot(leaves: list[tuple[str, list[float], list[float], int]], names: list[str],
          box: list[tuple[float, float]], ellipsoid: dict[str, Any] | None) -> str:
    """An SVG of the leaves over the box (first two coordinates; a strip for one), deterministic."""
    flat = len(box) == 1
    (x0, x1), (y0, y1) = box[0], (box[1] if not flat else (0.0, 1.0))
    aspect = 0.12 if flat else min(max((y1 - y0) / (x1 - x0), 0.5), 2.0)
    width, height = PLOT_SIDE, PLOT_SIDE * aspect
    total_w, total_h = MARGIN_LEFT + width + MARGIN_RIGHT, MARGIN_TOP + height + MARGIN_BOTTOM

    def px(u: float) -> float:
        return MARGIN_LEFT + u * width

    def py(v: float) -> float:
        return MARGIN_TOP + (1 - v) * height

    cells = _cells(leaves, flat, width, height)
    groups: dict[str, list[str]] = {}
    for (x, y, w, h), colour in cells.items():
        groups.setdefault(colour, []).append(f'<rect x="{x}" y="{y}" width="{w}" height="{h}"/>')
    stroke = 0.3 if len(cells) < 4000 else 0
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{_fmt(total_w)}pt" height="{_fmt(total_h)}pt" '
             f'viewBox="0 0 {_fmt(total_w)} {_fmt(total_h)}" version="1.1">']
    parts += [f'<g fill="{colour}" stroke="#ffffff" stroke-width="{stroke}">{"".join(groups[colour])}</g>'
              for colour in sorted(groups)]
    if ellipsoid and not flat:
        parts.append(_ellipse(ellipsoid, box, px, py))
    parts.append(f'<rect x="{_fmt(px(0))}" y="{_fmt(py(1))}" width="{_fmt(width)}" height="{_fmt(height)}" '
                 'fill="none" stroke="#1f2328" stroke-width="1"/>')
    base = py(0) + FONT_SIZE + 2
    parts += [_text(px(0), base, _label(x0)), _text(px(1), base, _label(x1), "end"),
              _text(px(0.5), base + FONT_SIZE + 2, names[0], "middle")]
    if not flat:
        left, shift = px(0) - 4, FONT_SIZE / 3
        parts += [_text(left, py(0) + shift, _label(y0), "end"),
                  _text(left, py(1) + shift, _label(y1), "end"),
                  _text(left, py(0.5) + shift, names[1], "end")]
    parts.append("</svg>")
    return "".join(parts)


def _ellipse(ellipsoid: dict[str, Any], box: list[tuple[float, float]], px: Any, py: Any) -> str:
    """The boundary of {(x − c)ᵀP(x − c) ≤ level} projected on the first two coordinates, as a path.

    The projection of the ellipsoid is {y : yᵀ S⁻¹ y ≤ level} with S the leading 2×2 block of P⁻¹,
    whose boundary is c + √level · R·(cos t, sin t) for the Cholesky factor S = R Rᵀ.
    """
    try:
        p = np.array(ellipsoid["P"], dtype=float)
        s = np.linalg.inv(p)[:2, :2]
        r = np.linalg.cholesky(s)
        level = float(ellipsoid["level"])
        center = [float(c) for c in ellipsoid["center"][:2]]
    except (KeyError, TypeError, ValueError, IndexError, np.linalg.LinAlgError):
        return ""
    if not (level > 0 and math.isfinite(level)):
        return ""
    (x0, x1), (y0, y1) = box[0], box[1]
    points = []
    for k in range(ELLIPSE_POINTS):
        t = 2 * math.pi * k / ELLIPSE_POINTS
        dx, dy = math.sqrt(level) * (r @ np.array([math.cos(t), math.sin(t)]))
        u, v = (center[0] + dx - x0) / (x1 - x0), (center[1] + dy - y0) / (y1 - y0)
        points.append(f"{_fmt(px(u))} {_fmt(py(v))}")
    return (f'<path d="M {" L ".join(points)} Z" fill="none" stroke="#1f2328" stroke-width="1.2" '
            'stroke-dasharray="4 2"/>')


__all__ = ["LEAF_COLOURS", "MalformedCover", "cover_view", "is_cover_key"]
