"""Large certificate data is summarised for people (issues 7.3, 8.1): covers, matrices, lists, nesting."""

from __future__ import annotations

import copy
import re
from typing import Any

from helpers import VANDERPOL_GRAM, kalman_report, parse_html, pdf_text, squeeze

from certify.report import render_html, render_pdf
from certify.report.cover import LEAF_COLOURS, cover_view
from certify.report.values import MAX_INLINE_ITEMS, value_view


def full_tree(depth: int, labels: tuple[str, ...] = ("decrease", "outside", "linear")) -> Any:
    """A complete bisection tree of 2**depth leaves, built bottom up (no recursion), splits alternating."""
    level: list[Any] = [labels[k % len(labels)] for k in range(2 ** depth)]
    axis = (depth - 1) % 2
    while len(level) > 1:
        level = [[axis, level[i], level[i + 1]] for i in range(0, len(level), 2)]
        axis = 1 - axis
    return level[0]


#: The box's outline in a cover plot: x, y, width, height.
OUTLINE = re.compile(r'<rect x="([\d.]+)" y="([\d.]+)" width="([\d.]+)" height="([\d.]+)" fill="none"')


def pdf_pages(pdf: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page\b", pdf))


def cover_report(cover: Any) -> dict[str, Any]:
    """The Kalman report with an interval cover of the box [-2, 2] × [0, 1] in its instantiation."""
    report = copy.deepcopy(kalman_report())
    cert = report["certificates"][0]
    cert["instantiation"]["cover"] = cover
    cert["cover_frames"] = {"cover": {"names": ["q", "v"], "box": [[-2.0, 2.0], [0.0, 1.0]]}}
    return report


# ---------------------------------------------------------------- covers

def test_cover_summary_of_a_hand_built_tree() -> None:
    # Split q at 0: the left half [-2, 0] × [0, 1] is outside; the right half is split along v at 1/2
    # into [0, 2] × [0, 1/2] (decrease) and [0, 2] × [1/2, 1] (linear).
    view = cover_view([0, "outside", [1, "decrease", "linear"]],
                      {"names": ["q", "v"], "box": [[-2, 2], [0, 1]]})
    assert view["type"] == "cover"
    assert view["leaves"] == "3" and view["depth"] == "2"
    assert [k[:2] for k in view["kinds"]] == [["decrease", "1"], ["linear", "1"], ["outside", "1"]]
    assert view["smallest"] == "2 in q × 0.5 in v"
    svg = view["svg"]
    assert svg.count("<rect") == 3 + 1  # three leaves and the box's outline
    for colour in (LEAF_COLOURS["outside"], LEAF_COLOURS["decrease"], LEAF_COLOURS["linear"]):
        assert f'fill="{colour}"' in svg
    # The outside leaf is the left half of the plot: it starts at the box's left edge, half as wide.
    outside = re.search(rf'fill="{LEAF_COLOURS["outside"]}"[^>]*><rect x="([\d.]+)" y="([\d.]+)" '
                        r'width="([\d.]+)" height="([\d.]+)"', svg)
    assert outside is not None
    frame = OUTLINE.search(svg)
    assert frame is not None
    assert outside[1] == frame[1] and float(outside[3]) * 2 == float(frame[3])
    assert float(outside[4]) == float(frame[4])


def test_malformed_cover_names_the_node() -> None:
    view = cover_view([0, "outside", [5, "a", "b"]], {"names": ["q", "v"], "box": [[0, 1], [0, 1]]})
    assert view["type"] == "scalar" and "cover[2]" in view["text"] and "malformed" in view["text"]


def test_cover_plot_draws_the_certified_ellipse_inside_the_box() -> None:
    # {x² + y² ≤ 1} in the box [-1, 1]²: the ellipse touches the middle of each side of the box.
    frame = {"names": ["x", "y"], "box": [[-1, 1], [-1, 1]],
             "ellipsoid": {"center": [0, 0], "P": [[1, 0], [0, 1]], "level": 1}}
    view = cover_view([0, "decrease", "decrease"], frame)
    assert view["ellipse"] is True
    box = OUTLINE.search(view["svg"])
    path = re.search(r'<path d="M ([^"]*) Z"', view["svg"])
    assert box is not None and path is not None
    points = [tuple(map(float, p.split())) for p in path[1].split(" L ")]
    x0, y0, w, h = map(float, box.groups())
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    assert abs(min(xs) - x0) < 0.01 and abs(max(xs) - (x0 + w)) < 0.01
    assert abs(min(ys) - y0) < 0.01 and abs(max(ys) - (y0 + h)) < 0.01


def test_cover_in_html_is_a_plot_and_a_summary_not_a_tree() -> None:
    html = render_html(cover_report(full_tree(6)))
    field = parse_html(html).find("div", "field", data_key="cover")
    assert field.find("td", "leaves").text() == "64"
    kinds = {tr.attrs["data-kind"]: tr.find("td").text() for tr in field.find_all("tr", "leaf-kind")}
    assert kinds == {"decrease": "22", "outside": "21", "linear": "21"}  # k mod 3 over 64 leaves
    assert field.find("figure", "cover-plot").find("svg")
    assert not field.find_all("ul") and "certificate file" in field.text()


def test_ten_thousand_leaf_cover_renders_in_html_and_pdf() -> None:
    # 8192 + 2048 leaves, depth 14: typst once failed on such covers ("maximum show rule depth exceeded").
    cover = [0, full_tree(13), full_tree(11)]
    report = cover_report(cover)
    html = render_html(report)
    assert html.count("<li") < 20  # no leaf is a list item
    field = parse_html(html).find("div", "field", data_key="cover")
    assert field.find("td", "leaves").text() == str(2 ** 13 + 2 ** 11)
    svg = field.find("figure", "cover-plot").find("svg")
    assert len(svg.find_all("rect")) < 2 ** 13 + 2 ** 11 + 10
    pdf = render_pdf(report)
    assert pdf_pages(pdf) <= 3
    assert squeeze("10240") in squeeze(pdf_text(pdf))


def test_deep_nesting_is_cut_not_recursed() -> None:
    deep: Any = "deepest-leaf"
    for _ in range(300):
        deep = [deep, "x"]
    report = copy.deepcopy(kalman_report())
    report["certificates"][0]["instantiation"]["nested"] = deep
    report["certificates"][0]["evidence"]["nested"] = {"a": {"b": {"c": {"d": {"e": 1}}}}}
    html = render_html(report)
    # One line each, saying what the value is, never a tree of bullets.
    assert "deepest-leaf" not in html and "a list of 2 entries, more than 63 levels deep" in html
    assert "a mapping of 1 mappings, 5 levels deep" in html
    assert parse_html(html).find("article", "cert").find_all("li") == []
    assert "morethan63levelsdeep" in squeeze(pdf_text(render_pdf(report)))


# ---------------------------------------------------------------- matrices and lists


def test_wide_rational_matrix_is_approximated_with_its_range() -> None:
    view = value_view(VANDERPOL_GRAM)
    assert view["mode"] == "approx" and view["shape"] == "5 × 5"
    # 2693679/4194304 = 0.642232..., -52453123/100663296 = -0.521075...
    assert view["rows"][2][2] == "0.6422" and view["rows"][2][4] == "-0.5211"
    assert view["rows"][0][2] == "0"
    assert "symmetric" in view["note"] and "from -0.5211 to 0.6422" in view["note"]
    assert "13 nonzero" in view["note"]


def test_small_matrix_stays_exact_and_huge_one_is_summarised() -> None:
    assert value_view([["1/2", "0"], ["0", "1"]])["mode"] == "exact"
    huge = [[str(i - j) for j in range(20)] for i in range(20)]
    view = value_view(huge)
    assert view["mode"] == "summary" and view["rows"] == []
    assert "20 × 20" in view["note"] and "from -19 to 19" in view["note"] and "symmetric" not in view["note"]
    symbolic = [["cos(q1) + sin(q2)*cos(q3)"] * 4 for _ in range(4)]
    assert value_view(symbolic)["mode"] == "rows"


def test_long_lists_and_texts_are_cut_and_say_so() -> None:
    view = value_view(list(range(100)))
    assert len(view["items"]) == MAX_INLINE_ITEMS and view["more"] == str(100 - MAX_INLINE_ITEMS)
    assert value_view("x" * 10_000)["text"].endswith("(10000 characters: see the certificate file)")
    report = copy.deepcopy(kalman_report())
    report["certificates"][0]["evidence"]["samples"] = list(range(100))
    html = render_html(report)
    assert f"and {100 - MAX_INLINE_ITEMS} more items" in html
    assert "99" not in re.sub(r"<[^>]+>", "", html).split("samples")[1][:400]


def test_matrix_in_pdf_is_readable_not_shrunk() -> None:
    report = copy.deepcopy(kalman_report())
    report["certificates"][0]["instantiation"]["gram"] = VANDERPOL_GRAM
    text = squeeze(pdf_text(render_pdf(report)))
    assert "0.6422" in text and "-0.5211" in text.replace("−", "-")
    assert "2693679/4194304" not in text
