"""clearance_tube certificates written by hand: distances computed by hand (box–box, sphere–sphere, a segment
and a box), the decaying scalar ẋ = −x whose sphere's least distance is at t = 0 from X0's far end, and
tampered certificates rejected at the obligation that fails, with its message."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
from flint import arb, ctx
from helpers import assert_rejected, assert_verified, failing, lyapunov_system, tamper

from certify.kernel import clearance_tube, verify_document
from certify.kernel.statements import CLEARANCE_TUBE

Doc = dict[str, Any]
BALL = {"name": "ball", "shape": "sphere", "points": [["x", "0", "0"]], "size": ["1/10"]}
BLOCK = {"name": "block", "shape": "box", "points": [["3", "0", "0"]], "size": ["2", "2", "2"]}


def tube(dynamics: str = "-x", a: str = "-1", p: str = "1", start: tuple[str, str] = ("1/2", "1"),
         d: str = "89/100", level: str = "14/100", bodies: list[Doc] | None = None,
         obstacles: list[Doc] | None = None, cover: object = "clear", tail: object = "clear") -> Doc:
    """ẋ = −x from x ∈ [1/2, 1] on [0, 1]: the sphere at (x, 0, 0) of radius 1/10 is nearest the box
    [2, 4] × [−1, 1]² at t = 0 from x = 1, at 2 − 1 − 1/10 = 9/10; V(x(1)) = x(1)² ≤ e^(−2) < 14/100."""
    system, bodies, obstacles = lyapunov_system(["x"], [dynamics]), bodies or [BALL], obstacles or [BLOCK]
    system["geometry"] = {"bodies": bodies, "obstacles": obstacles}  # the system's, which its hash covers
    pairs = {b["name"]: {o["name"]: d for o in obstacles} for b in bodies}
    cert = {"id": "clearance_tube", "kind": "clearance_tube", "name": None,
            "theorem": {"name": CLEARANCE_TUBE, "citation": "by hand"},
            "instantiation": {"equilibrium": None, "A": [[a]], "P": [[p]], "start": {"x": list(start)},
                              "horizon": "1", "level": level, "clearances": pairs, "cover": cover,
                              "tail": tail},
            "claims": {"clearance": d, "clearances": {b: dict(row) for b, row in pairs.items()}},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in clearance_tube.ORDER]}
    return tamper({"format": "certify-certificate", "version": 2, "source": None, "system_hash": "",
                   "system": system, "certificates": [cert]}, lambda doc: None)


def _uniform(axis: int, depth: int) -> object:
    """The cover that halves coordinate ``axis`` ``depth`` times (2^depth leaves)."""
    return "clear" if depth == 0 else [axis, _uniform(axis, depth - 1), _uniform(axis, depth - 1)]


def _box(lo: list[float], hi: list[float]) -> clearance_tube.Interval:
    return [(arb(a), arb(b)) for a, b in zip(lo, hi, strict=True)]


def test_the_distance_of_two_boxes_is_the_norm_of_the_gaps() -> None:
    # [0, 1]³ and [3, 4] × [5, 6] × [0, 1]: gaps 2, 4, 0, distance √20; overlapping boxes: 0
    assert clearance_tube.separation(_box([0, 0, 0], [1, 1, 1]), _box([3, 5, 0], [4, 6, 1])).overlaps(
        arb(20).sqrt())
    assert clearance_tube.separation(_box([0, 0, 0], [2, 2, 2]), _box([1, 1, 1], [3, 3, 3])) == 0


def test_the_decaying_scalar_clears_by_its_hand_distance() -> None:
    assert_verified(tube())
    # 9/10 itself is the exact least distance: a ball bound containing it decides nothing either way
    assert_rejected(tube(d="91/100"),
                    "cover: instantiation.cover: the distance of ball to block ≥ 0.91 fails")


def test_sphere_to_sphere_is_the_centres_distance_minus_both_radii() -> None:
    # a fixed sphere of radius 1 at (3, 4, 0) and one of radius 1 at the origin: 5 − 2 = 3
    fixed = {"name": "bead", "shape": "sphere", "points": [["3", "4", "0"]], "size": ["1"]}
    origin = {"name": "post", "shape": "sphere", "points": [["0", "0", "0"]], "size": ["1"]}
    assert_verified(tube(d="2999999/1000000", bodies=[fixed], obstacles=[origin]))
    assert_rejected(tube(d="3000001/1000000", bodies=[fixed], obstacles=[origin]), "cover:", "bead to post")


def test_a_segment_and_a_box_by_hand_within_the_covers_width() -> None:
    # the segment (2s, 2s, 0), s ∈ [0, 1], and the box [2, 4] × [−1, 1] × [−1, 1]: for s ≥ 1/2 the gaps
    # are 2 − 2s and 2s − 1, nearest at s = 3/4 with both 1/2: distance √2/2, minus the radius 1/100
    rod = {"name": "rod", "shape": "capsule", "points": [["0", "0", "0"], ["2", "2", "0"]], "size": ["1/100"]}
    exact = math.sqrt(2) / 2 - 1 / 100  # 0.6971
    fine = _uniform(1, 9)  # 512 cells of s: a cell's points span 2/512 in x and y, so its bound is within the
    assert exact - math.sqrt(2) * 2 / 512 > 0.69  # cell's diagonal of the distance: 0.69 is proved
    assert_verified(tube(d="69/100", bodies=[rod], cover=fine, tail=_uniform(0, 9)))
    assert exact < 0.70
    assert_rejected(tube(d="70/100", bodies=[rod], cover=fine, tail=_uniform(0, 9)), "cover:", "rod to block")
    # 64 cells are too coarse (the cell at s ∈ [47/64, 3/4] bounds 0.684), and one cell's hull [0, 2]² meets
    # the box: each is a cell whose bound is below d, rejected where the cover names it
    assert_rejected(tube(d="69/100", bodies=[rod], cover=_uniform(1, 6), tail=_uniform(0, 9)),
                    "cover: instantiation.cover[2][1][2][2][1][2]: the distance of rod to block ≥ 0.69 fails")
    assert_rejected(tube(d="69/100", bodies=[rod], tail=_uniform(0, 9)), "cover: instantiation.cover:",
                    "rod to block ≥ 0.69 fails")


def test_a_tampered_A_is_rejected_at_the_identity() -> None:
    assert_rejected(tube(a="-2"), "closed_loop: f_cl,x ≡ (A(x − x*))_1 fails")


def test_a_tampered_P_is_rejected_at_lyapunov() -> None:
    assert_rejected(tube(p="-1"), "lyapunov: P is not positive definite")


def test_a_growing_V_is_rejected_at_lyapunov() -> None:
    # ẋ = x: the identity holds with A = 1, but AᵀP + PA = 2 > 0
    assert_rejected(tube(dynamics="x", a="1"), "lyapunov: AᵀP + PA ⪯ 0 fails")


def test_a_wider_start_box_is_rejected_at_the_cover() -> None:
    # from x = 3/2 the sphere is 2 − 3/2 − 1/10 = 2/5 from the box
    assert_rejected(tube(start=("1/2", "3/2")), "cover:", "ball to block")


def test_a_removed_cell_is_rejected_at_the_cover() -> None:
    assert_rejected(tube(cover=[0, "clear"]),
                    "cover: instantiation.cover: expected a leaf label or [d, left, right]")


def test_the_tail_level_is_checked_both_ways() -> None:
    # below V(x(1)) = e^(−2)·x0² (at most 0.135): rejected; far above, the box of {V ≤ c} reaches the block
    assert_rejected(tube(level="1/100"), "tail: V(x(T)) ≤ c over the enclosure of x(T) fails")
    assert_rejected(tube(level="100"), "tail: instantiation.tail:", "ball to block ≥ 0.89 fails")


def test_a_claim_that_differs_from_the_instantiation_is_rejected() -> None:
    doc = tube()
    doc["certificates"][0]["claims"]["clearance"] = "1"
    assert_rejected(doc, "claims.clearance: claimed 1, but the instantiation gives 89/100")
    doc = tube()
    doc["certificates"][0]["claims"]["clearances"]["ball"]["block"] = "1"
    assert_rejected(doc, "claims.clearances: claimed")


def test_each_pair_is_held_to_its_own_clearance() -> None:
    # a second obstacle, a sphere of radius 1/10 at (0, 2, 0): the ball's centre (x, 0, 0) is √(x² + 4) > 2
    # from it, so the pair's distances have the infimum 2 − 1/5 = 9/5 (as x → 0), each pair its own bound
    post = {"name": "post", "shape": "sphere", "points": [["0", "2", "0"]], "size": ["1/10"]}
    doc = tube(obstacles=[BLOCK, post])
    assert_verified(doc)

    def more(d: Doc) -> None:  # 1.81 > 1.8: no cover proves it
        for where in (d["certificates"][0]["instantiation"], d["certificates"][0]["claims"]):
            where["clearances"]["ball"]["post"] = "181/100"
    assert_rejected(tamper(doc, more), "cover:", "ball to post ≥ 1.81 fails")


def test_a_shape_that_uses_the_states_as_an_obstacle_is_rejected_at_schema() -> None:
    moving = {**BLOCK, "points": [["3 + x", "0", "0"]]}
    verdict, bad = failing(tube(obstacles=[moving]))
    assert verdict == "rejected" and bad[0].name == "schema" and "unknown name 'x'" in bad[0].detail


def test_the_statement_names_the_start_box_and_the_shapes() -> None:
    from certify.kernel import verify_document

    (c,) = verify_document(tube()).certificates
    assert "X0 = x ∈ [0.5, 1]" in c.statement and "at least 0.89" in c.statement
    assert "(ball to block ≥ 0.89)" in c.statement
    assert "ball: sphere at [x, 0, 0] radius 0.1" in c.statement and "block: box at [3, 0, 0]" in c.statement
    assert c.conclusion.startswith("from every start in X0, every body at least 0.89")


@pytest.fixture(autouse=True)
def _precision() -> Any:
    old = ctx.prec
    yield
    ctx.prec = old


def test_an_equilibrium_where_the_closed_loop_is_undefined_is_rejected() -> None:
    # −x·(x/x) is A(x − x*) as a rational function, but undefined at x* = 0 itself: the tube would be about
    # a point where the system is not defined
    verdict, bad = failing(tube(dynamics="-x*(x/x)"))
    assert verdict == "rejected" and bad[0].name == "equilibrium", bad


def test_the_geometry_is_the_systems_so_a_moved_obstacle_changes_the_hash() -> None:
    # the bodies and obstacles live in the canonical system: an attacker who moves the block and keeps the
    # hash is rejected as a different system; one who rehashes has a certificate about another system
    doc = tube()

    kept = copy.deepcopy(doc)
    kept["system"]["geometry"]["obstacles"][0]["points"] = [["30", "0", "0"]]
    verdict = verify_document(kept)
    assert verdict.verdict == "rejected" and "system_hash" in verdict.error, verdict.error
    verdict, bad = failing(tamper(doc, lambda d: d["system"].pop("geometry")))
    assert verdict == "rejected" and "declares no bodies and obstacles" in bad[0].detail, bad
