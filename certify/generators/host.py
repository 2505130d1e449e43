"""Higher-order super-twisting certificates (``host``): Theorem 1 of Laghrouche et al. (seed 002, §4.2.1,
appendix C re-derived) for the homogeneous pair (u0, V1) named by the options, as the kernel states it
(:mod:`certify.kernel.host`).

The gains k_P, k_I are read off ż_r = k_P·u0 + k_I·ξ; the constants c, Z1, Z2, Zm and Zξ are the extreme
values of the kernel's own enclosures (:func:`certify.kernel.host.z_enclosures`,
:func:`~certify.kernel.host.zxi_enclosures`) over covers of the homogeneous unit sphere's faces, rounded
outwards: uniform covers, finer until c > 0, then split where each constant's bound is attained
(``ROUNDS`` rounds), so that the constants come close to their sampled extremes; then
A = min(c/(2(k_P²Z2/(2k_I) + k_I·Z1)), 1/(2Zm)) (the former chain's choice; the kernel needs A·Zm ≤ 1/2
only). d and δ*, which the kernel checks leaf by leaf (Ẇ ≤ −d·W^(2/3), and Ẇ + δ*·|∂_ξW| ≤ −(d/2)·W^(2/3)
with |∂_ξW|'s own enclosure on the leaf), are searched down from the least value at the leaves' midpoints: the
(z, ξ) cover is split where each is worst until every leaf allows ``TARGET`` of that value (at most ``SPLITS``
splits), and the least allowed value is rounded down (each leaf's comparison is linear in the constant: no
bisection is needed). Zξ (reported; settled before d, whose search its splits serve) is the extreme on that
final cover.
"""

from __future__ import annotations

import heapq
import math
import random
from fractions import Fraction
from functools import partial
from typing import Any

import sympy
from flint import fmpq

from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import number
from certify.generators.base import Generated, GenerationFailed, certificate_id, read_back
from certify.generators.closed_loop import closed_loop, request_error
from certify.generators.composite import WorstFirst
from certify.generators.exact import rational_string, rounded
from certify.kernel import host
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.errors import DomainError, Undecidable
from certify.kernel.statements import HOST

CITATION = ("S. Laghrouche, M. Harmouche, Y. Chitour, 'Higher order super-twisting for perturbed chains of "
            "integrators', IEEE TAC 62(7), 2017, Theorem 1 (seed 002, §4.2.1 and appendix C): with "
            "V = V1 + ξ²/2 and W = V^(3/2) − A·z_r·ξ, Ẇ ≤ −d·W^(2/3); the constants A and d re-derived here "
            "from bounds on the homogeneous unit sphere (appendix C's (C.14)–(C.52) do not hold as printed)")
#: Cuts of each face's uniform cover tried in turn, then rounds of splits where a constant is attained.
LEVELS, ROUNDS = (4, 6, 8, 10), 200
#: On the (z, ξ)-sphere, rounds in steps of STEP until a constant moves by less than SETTLED (relative), or a
#: leaf is DEPTH cuts deep (the kernel reads covers up to 40).
STEP, SETTLED, DEPTH = 10, 1e-5, 32
#: d and δ*: at most SPLITS splits, until every leaf allows TARGET of the least value at a leaf's midpoint.
TARGET, SPLITS = 0.98, 2000


def check_request(system: System, request: CertificateRequest) -> tuple[Any, ...]:
    """Read a ``host`` request (checked before anything runs): the chain, ξ, the weights, I, e, u0, k_P, k_I.

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line: a missing option, a root that is not a positive rational, an
        integral that is not a state, weights that are not rationals, or dynamics that are not the HOST
        loop.
    """
    for key in ("inner", "root", "u0", "integral", "weights"):
        if key not in request.options or isinstance(request.options[key], str):
            raise request_error(request, f"'host' needs {key} = … (an expression)")
    values = system.parameter_values()
    states = list(system.states)
    xi = request.options["integral"]
    if xi not in states:
        raise request_error(request, "option integral must name a state (the HOST integral state ξ)")
    chain = [x for x in states if x != xi]
    if not chain:
        raise request_error(request, "'host' needs a chain of integrators besides the integral state")
    f = list(closed_loop(system, request))
    for z, z_next in zip(chain, chain[1:], strict=False):
        if sympy.expand(f[states.index(z)] - z_next) != 0:
            raise request_error(request, f"'host' needs a chain of integrators: der {z} = {z_next}")
    inner = sympy.sympify(request.options["inner"]).xreplace(values)
    root = sympy.sympify(request.options["root"]).xreplace(values)
    if not (root.is_Rational and root > 0):
        raise request_error(request, "option root must be a positive rational e (V1 = inner^e)")
    u0 = sympy.sympify(request.options["u0"]).xreplace(values)
    weights = request.options["weights"]
    if not isinstance(weights, sympy.MatrixBase) or len(weights) != len(chain) + 1 or \
            not all(sympy.sympify(w).xreplace(values).is_Rational for w in weights):
        raise request_error(request, f"option weights must be a vector of {len(chain) + 1} rationals "
                                     "(p_1, …, p_(r+1))")
    rate = sympy.expand(f[states.index(chain[-1])])
    k_i = sympy.diff(rate, xi)
    k_p = _ratio(rate - k_i * xi, u0, chain) if k_i.is_Rational and k_i > 0 else None
    if k_p is None or sympy.expand(rate - k_i * xi - k_p * u0) != 0:
        raise request_error(request, f"'host' needs der {chain[-1]} = kP*u0 + kI*{xi} with rational "
                                     "kP, kI > 0")
    return chain, xi, [Fraction(str(sympy.sympify(w).xreplace(values))) for w in weights], inner, \
        Fraction(str(root)), u0, Fraction(str(k_p)), Fraction(str(k_i))


def _ratio(a: sympy.Expr, b: sympy.Expr, chain: list[sympy.Symbol]) -> sympy.Rational | None:
    """The rational constant a/b, from sampled points (the kernel checks the identity exactly)."""
    if (a.free_symbols | b.free_symbols) - set(chain):
        return None  # a or b depends on something else than the chain: not the HOST loop
    fa, fb = sympy.lambdify(chain, a, "math"), sympy.lambdify(chain, b, "math")
    rng = random.Random(0)
    ratios = []
    for _ in range(8):
        point = [rng.uniform(-2, 2) for _ in chain]
        try:
            den = fb(*point)
            if abs(den) > 1e-6:
                ratios.append(fa(*point) / den)
        except (ArithmeticError, TypeError, ValueError):
            return None
    if not ratios or max(ratios) - min(ratios) > 1e-9 * max(1.0, abs(ratios[0])):
        return None
    return sympy.nsimplify(ratios[0], tolerance=1e-12, rational=True)


def _allowed(pairs: dict[str, tuple[Any, Any]]) -> dict[str, float]:
    """Per constant, the value the kernel's leaf comparison of the enclosures ``pairs`` of one box allows: the
    least −left/right for c, d and δ* (−V̇1/V1^(1/2), −Ẇ⁺/W^(2/3), …), the largest left/right ratio for the
    Z's."""
    out = {}
    for key, (left, right) in pairs.items():
        lo_r, hi_r = nb.bounds(right)
        lo_l, hi_l = nb.bounds(left)
        if key in host.RATES:  # left + k·right ≤ 0 needs k ≤ −hi(left)/hi(right)
            out[key] = float(-hi_l / hi_r) if hi_r > 0 else -math.inf
        else:  # left ≤ Z·right needs Z ≥ hi(left)/lo(right)
            out[key] = float(hi_l / lo_r) if lo_r > 0 else math.inf
    return out


class _Ranked(WorstFirst):
    """A :class:`WorstFirst` cover that keeps, per key, a heap of its leaves by value: ``extremes`` and
    ``refine`` find the worst leaf without a pass over every leaf (the same leaf ``max`` over the cover picks:
    of the worst, the first in the cover's order), so a search of thousands of single splits is not
    quadratic. ``depth`` is the deepest leaf's number of cuts."""

    def __init__(self, boxes: list[Any], levels: int, values: Any, lower: tuple[str, ...] = ()) -> None:
        super().__init__(boxes, levels, values, lower)
        self.order = {leaf: n for n, leaf in enumerate(self.leaves)}  # the cover's (insertion) order
        self.heaps: dict[str, list[tuple[float, int, tuple[int, tuple[int, ...]]]]] = {}
        self.depth = max(len(path) for _, path in self.leaves)

    def forget(self) -> None:
        super().forget()
        self.heaps = {}

    def _entry(self, leaf: tuple[int, tuple[int, ...]], key: str) -> tuple[float, int, Any]:
        return -self._badness(leaf, key), self.order[leaf], leaf

    def _worst(self, key: str) -> tuple[int, tuple[int, ...]]:
        if key not in self.heaps:
            self.heaps[key] = [self._entry(leaf, key) for leaf in self.leaves]
            heapq.heapify(self.heaps[key])
        heap = self.heaps[key]
        while heap[0][2] not in self.leaves:  # split since it was pushed
            heapq.heappop(heap)
        return heap[0][2]

    def _added(self, leaf: tuple[int, tuple[int, ...]]) -> None:
        self.order[leaf] = len(self.order)
        for key, heap in self.heaps.items():
            heapq.heappush(heap, self._entry(leaf, key))
        self.depth = max(self.depth, len(leaf[1]))


def _midpoint(cover: WorstFirst, i: int, box: Any, key: str) -> float:
    """``key``'s value at the midpoint of the box (as a degenerate box), +inf where it is not evaluated."""
    mid = [(nb.div(nb.add(lo, hi), fmpq(2)),) * 2 for lo, hi in box]
    values = cover.values(i, mid)
    return math.inf if values is None else values[key]


def _least_midpoint(cover: _Ranked, key: str) -> float:
    """The least value of the rate ``key`` at the leaves' midpoints: the leaves taken in the order of their
    boxes' values, up to one whose box allows as much as the least found already (a box's value bounds its
    midpoint's from below)."""
    best = math.inf
    for leaf in sorted(cover.leaves, key=partial(cover.value, key=key)):
        if cover.value(leaf, key) >= best:
            break
        best = min(best, _midpoint(cover, leaf[0], cover.leaves[leaf], key))
    return best


def _fmpq(x: Fraction) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``host`` certificate of Theorem 1 for the pair (u0, V1 = I^e) of the options."""
    chain, xi, weights, inner, root, u0, k_p, k_i = check_request(system, request)
    inst: dict[str, Any] = {
        "chain": [z.name for z in chain], "integral": xi.name,
        "weights": [rational_string(w) for w in weights],
        "gains": {"kP": rational_string(k_p), "kI": rational_string(k_i)}, "inner": to_kernel(inner),
        "root": rational_string(root), "u0": to_kernel(u0),
        "constants": {k: "1" for k in host.CONSTANTS}, "z_covers": [], "zxi_covers": []}
    cert = {"id": certificate_id(request), "kind": "host", "name": request.name,
            "theorem": {"name": HOST, "citation": CITATION}, "instantiation": inst, "claims": {},
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in host.ORDER]}
    canonical = sc.read_system(system.canonical())
    st = read_back(host.instantiate, cert, canonical)
    start = int(number(system, request, "bisections"))
    evidence: dict[str, Any] = {}
    faces = {with_xi: host.faces(st, with_xi) for with_xi in (False, True)}
    parts: dict[tuple[int, tuple[Any, ...]], Any] = {}  # a (z, ξ) box's zxi_parts (None: not evaluable)

    def allowed(with_xi: bool, k: dict[str, fmpq], i: int, box: Any) -> dict[str, float] | None:
        """The values ``_allowed`` on the i-th face's ``box``, its parts on the (z, ξ)-sphere computed once
        for every value of the constants."""
        face, key = faces[with_xi][i], (i, tuple(box))
        try:
            with nb.working_precision():
                if not with_xi:
                    return _allowed(host.z_enclosures(st, face, box))
                if key not in parts:
                    try:
                        parts[key] = host.zxi_parts(st, face, box)
                    except (Undecidable, DomainError):
                        parts[key] = None
                q = parts[key]
                return None if q is None else _allowed(host.zxi_enclosures(st, face, box, k, q))
        except (Undecidable, DomainError):
            return None

    def cover(with_xi: bool, levels: int, k: dict[str, fmpq]) -> _Ranked:
        boxes = [host.face_box(face[1], face[3], with_xi) for face in faces[with_xi]]
        return _Ranked(boxes, levels, partial(allowed, with_xi, k), lower=host.RATES)

    for levels in [lv for lv in LEVELS if lv >= start] or [start]:
        z_cover = cover(False, levels, {})
        z = z_cover.extremes(("c", "Z2", "Z1"))
        if z["c"] > 0:
            break
    else:
        raise GenerationFailed(f"V̇1 ≤ −c·V1^(1/2) with c > 0 is not proved on the z-sphere (least "
                               f"−V̇1/V1^(1/2) found: {z['c']:.6g}): u0 does not make V1 decrease fast enough")
    z_cover.refine(("c", "Z2", "Z1"), ROUNDS)
    z = z_cover.extremes(("c", "Z2", "Z1"))
    c = rounded(z["c"] * (1 - 1e-6), up=False)
    z1, z2 = (rounded(z[k] * (1 + 1e-6), up=True) for k in ("Z1", "Z2"))
    known = {"c": _fmpq(c), "Z1": _fmpq(z1), "Z2": _fmpq(z2), "A": fmpq(0), "d": fmpq(0)}
    for zxi_levels in [lv for lv in LEVELS if lv >= levels] or [levels]:
        zxi_cover = cover(True, zxi_levels, known)
        zm_only = zxi_cover.extremes(("Zm", "Zxi"))
        if math.isfinite(zm_only["Zm"]) and math.isfinite(zm_only["Zxi"]):
            break
    else:
        raise GenerationFailed("V = V1 + ξ²/2 is not bounded away from 0 on the (z, ξ)-sphere's covers")

    valued_with = dict(known)  # the constants the (z, ξ) cover's values were computed with

    def revalue() -> None:
        """Drop the (z, ξ) cover's values if a constant they depend on was settled since."""
        if valued_with != known:
            zxi_cover.forget()
            valued_with.update(known)

    def settle(key: str) -> float:
        """The extreme of ``key`` once the cover is refined where it is attained (its values depend on the
        constants settled before it): up to ``ROUNDS`` rounds, in steps of ``STEP``, until a step changes it
        by less than ``SETTLED`` (relative) or the cover nears the kernel's depth limit."""
        revalue()
        best = zxi_cover.extremes((key,))[key]
        for _ in range(ROUNDS // STEP):
            zxi_cover.refine((key,), STEP)
            now = zxi_cover.extremes((key,))[key]
            if abs(now - best) <= SETTLED * abs(now) or zxi_cover.depth >= DEPTH:
                return now
            best = now
        return best

    def reach(key: str) -> float:
        """For a rate (d, δ*): the least value at the leaves' midpoints (what sampling suggests is possible),
        then the cover split where the rate is worst until every leaf allows ``TARGET`` of it (or ``SPLITS``
        splits, or the depth limit): the extreme then."""
        revalue()
        best = _least_midpoint(zxi_cover, key)
        for _ in range(SPLITS):
            if zxi_cover.extremes((key,))[key] >= TARGET * best or zxi_cover.depth >= DEPTH:
                break
            zxi_cover.refine((key,), 1)
        return zxi_cover.extremes((key,))[key]

    zm = rounded(settle("Zm") * (1 + 1e-6), up=True)
    a = rounded(min(float(c) / (2 * float(k_p ** 2 * z2 / (2 * k_i) + k_i * z1)), 1 / (2 * float(zm)))
                * (1 - 1e-6), up=False)
    known["A"] = _fmpq(a)
    settle("Zxi")  # its splits serve the search for d too; Zξ itself is read off the final cover
    d = rounded(reach("d") * (1 - 1e-6), up=False)
    if d <= 0:
        raise GenerationFailed(f"Ẇ ≤ −d·W^(2/3) with d > 0 is not proved on the (z, ξ)-sphere (A = {a})")
    known["d"] = _fmpq(d)
    delta_star = rounded(reach("delta_star") * (1 - 1e-6), up=False)
    if delta_star <= 0:
        raise GenerationFailed(f"no δ* > 0 is proved on the (z, ξ)-sphere (d = {d})")
    zx = zxi_cover.extremes(("Zm", "Zxi"))  # its cover is finer, no worse
    zm = max(zm, rounded(zx["Zm"] * (1 + 1e-6), up=True))
    zeta = rounded(zx["Zxi"] * (1 + 1e-6), up=True)  # reported: δ* is checked against |∂_ξW| itself
    z_trees, zxi_trees = z_cover.trees(), zxi_cover.trees()
    constants = {"c": c, "Z1": z1, "Z2": z2, "Zm": zm, "Zxi": zeta, "A": a, "d": d, "delta_star": delta_star}
    inst.update(constants={k: rational_string(v) for k, v in constants.items()}, z_covers=z_trees,
                zxi_covers=zxi_trees)
    cert["claims"] = dict(inst["constants"])
    evidence.update(z_cuts=levels, zxi_cuts=zxi_levels, extremes={**z, **zx})
    return Generated(cert, evidence, None)  # not simulated: report/data.py NOT_SIMULATED["host"]
