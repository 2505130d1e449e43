"""Clean a plot's SVG for inlining in a report.

Plots (``{"title", "svg"}``, from certify.simulate) are the one place where markup passes
through: `clean_svg` admits only a well-formed SVG made of drawing elements, with no scripts,
event handlers, foreign content or external references, and prefixes its ids so several plots
can share a page. A plot that fails is shown as a note instead.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import Any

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
