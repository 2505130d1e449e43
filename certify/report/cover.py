"""Interval covers (bisection trees) shown to a person: a summary and a plot, never the tree.

A cover of a box (docs/formats.md, *Covers*) is a leaf label, or ``[d, left, right]``: the box split at
the midpoint of coordinate ``d``. The kernel checks every leaf; a report only needs what a reader can
take in: how many leaves of each kind, how deep the bisection went, the smallest box, how often each
coordinate was halved, and a picture of the leaves over the box where it shows something (the full tree
stays in the certificate file, for machines). A list of covers (one per face of a box or a sphere, per
orthant) is one table row per cover (`family_view`).

Everything here walks the tree with an explicit stack, so the work is linear in its size and no
recursion depth (Python's, Jinja's or typst's) grows with the data.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any
from xml.sax.saxutils import escape

import numpy as np

#: The most covers of a family a report lists (one screen); the others are in the certificate file.
MAX_FAMILY_ROWS = 8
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


def is_family_key(key: str) -> bool:
    """Whether an instantiation entry holds a list of covers (``faces``, ``..._covers``)."""
    return key == "faces" or key.endswith("_covers")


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


def _frame(tree: Any, frame: dict[str, Any] | None) -> tuple[list[str], list[tuple[float, float]], bool]:
    """The coordinates' names and the box of a cover (the unit box and x1, x2, ... when unknown).

    The third value says whether the box is the real one. A degenerate coordinate (lo = hi: a face of
    a box) is allowed.
    """
    frame = frame or {}
    names = [str(n) for n in frame.get("names") or []]
    box = [(float(lo), float(hi)) for lo, hi in frame.get("box") or []]
    dim = len(box) if box and len(box) == len(names) else _dimension(tree)
    known = len(box) == dim and all(math.isfinite(lo) and math.isfinite(hi) and lo <= hi for lo, hi in box)
    if not known:
        box = [(0.0, 1.0)] * dim
    if len(names) != dim:
        names = [f"x{k + 1}" for k in range(dim)]
    return names, box, known


def _stats(leaves: list[tuple[str, list[float], list[float], int]], names: list[str],
           box: list[tuple[float, float]]) -> dict[str, Any]:
    """Leaf counts per label, depth, the smallest box (widths in the box's units) and, per coordinate,
    how often a leaf's side was halved (fewest to most)."""
    counts = Counter(label for label, *_ in leaves)

    def volume(leaf: tuple[str, list[float], list[float], int]) -> float:
        return math.prod(max(h - lw, 0.0) for lw, h in zip(leaf[1], leaf[2], strict=True))

    _, lo, hi, _ = min(leaves, key=volume)
    widths = [(h - lw) * (b - a) for lw, h, (a, b) in zip(lo, hi, box, strict=True)]
    # The smallest box by its sides that were halved; a side of the whole range (or a face's fixed
    # coordinate) goes without saying when others were halved.
    split = [(n, w) for n, w, lw, h, (a, b) in zip(names, widths, lo, hi, box, strict=True)
             if b > a and h - lw < 1]
    whole = len(split) < sum(b > a for a, b in box)
    smallest = " × ".join(f"{_label(w)} in {n}" for n, w in split) or "the whole box"
    if split and whole:
        smallest += " (the other sides whole)"
    halvings = []
    for k in range(len(box)):
        ks = [round(-math.log2(max(hi[k] - lo[k], 2.0 ** -MAX_COVER_DEPTH))) for _, lo, hi, _ in leaves]
        halvings.append((min(ks), max(ks)))
    return {
        "leaves": str(len(leaves)),
        "depth": str(max(depth for *_, depth in leaves)),
        "kinds": [[k, str(n), LEAF_COLOURS.get(k, OTHER_COLOUR)] for k, n in sorted(counts.items())],
        "smallest": smallest,
        "halvings": halvings,
    }


def _halved(low: int, high: int) -> str:
    """``2`` or ``1 to 3``: how often a leaf's side along one coordinate was halved."""
    return str(low) if low == high else f"{low} to {high}"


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
        "coordinates": [[name, range, halvings], ...], "projection", "ellipse", "svg"}`` (strings and
        a flag), or a scalar view naming the malformed node. The plot is drawn only where it shows
        something: a cover of one or two coordinates, or one whose leaves have several labels or
        carry the certified ellipse; a cover of more coordinates with one label would project onto a
        uniform square, so its coordinates table says how it was split instead.
    """
    read = _read(tree, frame, "")
    if isinstance(read, dict):
        return read
    names, box, known, leaves, stats = read
    dim = len(box)
    ellipse = bool((frame or {}).get("ellipsoid")) and dim >= 2 and len(leaves) > 1
    telling = dim <= 2 or len(stats["kinds"]) > 1 or ellipse
    draw = len(leaves) > 1 and telling and all(b > a for a, b in box[:2])
    coordinates = [[n, f"[{_label(a)}, {_label(b)}]" if known else "unknown", _halved(*h)]
                   for n, (a, b), h in zip(names, box, stats["halvings"], strict=True)]
    return {
        "type": "cover",
        "leaves": stats["leaves"],
        "depth": stats["depth"],
        "kinds": stats["kinds"],
        "smallest": stats["smallest"],
        "coordinates": coordinates if dim > 1 else [],
        "projection": "" if dim <= 2 or not draw else f"projected onto ({names[0]}, {names[1]})",
        "ellipse": ellipse and draw,
        "svg": _plot(leaves, names, box, (frame or {}).get("ellipsoid")) if draw else "",
    }


Read = tuple[list[str], list[tuple[float, float]], bool, Any, dict[str, Any]]


def _read(tree: Any, frame: dict[str, Any] | None, where: str) -> Read | dict[str, str]:
    """A cover's coordinate names, box, whether the box is known, leaves and statistics; or the scalar view
    naming why it is malformed (``where`` says which cover of a list)."""
    names, box, known = _frame(tree, frame)
    try:
        leaves = _walk(tree, len(box))
    except MalformedCover as bad:
        return {"type": "scalar", "text": f"malformed cover{where} (the kernel rejects it): {bad}"}
    return names, box, known, leaves, _stats(leaves, names, box)


def family_view(trees: Any, frames: list[dict[str, Any]] | None, what: str) -> dict[str, Any]:
    """Summarise a list of covers (one per face, orthant, ...) as one table row each: at most
    :data:`MAX_FAMILY_ROWS`, those with the most leaves (where the cover had to refine), in their order.

    Parameters
    ----------
    trees : list
        The covers, as in the certificate file.
    frames : list of dict, optional
        Per cover: ``label`` (which face it covers), ``names`` and ``box`` (as for `cover_view`).
        Missing frames read ``cover 1``, ``cover 2``, ... over the unit box.
    what : str
        One sentence on what the covers cover, shown above the table (may be empty).

    Returns
    -------
    dict
        ``{"type": "cover_family", "rows": [[label, leaves, depth, kinds, smallest], ...], "count",
        "leaves", "more" (the rows not shown), "kinds", "note"}``, or a scalar view naming the first
        malformed cover.
    """
    if not isinstance(trees, list):
        return {"type": "scalar", "text": "malformed list of covers (the kernel rejects it): not a list"}
    frames = frames if isinstance(frames, list) and len(frames) == len(trees) else [{} for _ in trees]
    rows, total = [], Counter[str]()
    for k, (tree, frame) in enumerate(zip(trees, frames, strict=True)):
        read = _read(tree, frame, f" [{k}]")
        if isinstance(read, dict):
            return read
        stats = read[4]
        total.update({kind: int(n) for kind, n, _ in stats["kinds"]})
        kinds = ", ".join(f"{n} {kind}" for kind, n, _ in stats["kinds"])
        rows.append([str(frame.get("label") or f"cover {k + 1}"), stats["leaves"], stats["depth"], kinds,
                     stats["smallest"]])
    shown = sorted(sorted(range(len(rows)), key=lambda k: -int(rows[k][1]))[:MAX_FAMILY_ROWS])
    return {"type": "cover_family", "rows": [rows[k] for k in shown], "count": str(len(rows)),
            "leaves": str(sum(total.values())), "more": str(len(rows) - len(shown)),
            "kinds": ", ".join(f"{n} {kind}" for kind, n in sorted(total.items())), "note": what}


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


__all__ = ["LEAF_COLOURS", "MalformedCover", "cover_view", "family_view", "is_cover_key", "is_family_key"]
