"""Clearance-tube certificates (``clearance_tube``): the closed loop's A = ∂f_cl/∂x at x* (exact; the
kernel checks f_cl ≡ A(x − x*) as an identity), P from AᵀP + PA = −I, the start box X0 = the scenario's
start ± the widths, and the covers the kernel replays, found best first.

The hint is fcl's least clearance along the trajectories from the vertices of X0 (floats, evidence). The
cover of [0, T] × [0, 1] × X0 is refined where it is weakest: the leaf with the smallest lower bound (the
kernel's own :meth:`~certify.kernel.clearance_tube.Instance.bounds`) is split along the axis whose halves
have the larger smaller bound, until every leaf's bound is within ``TOLERANCE`` of the hint. The
certified d is the weakest bound rounded down to ``DIGITS`` decimals, so d is within TOLERANCE (and the
rounding) of the sampled clearance, which is at least the true least clearance over X0 × [0, T]; each
body/obstacle pair's clearance is its least bound over the leaves, rounded down the same way. The tail's
cover (of [0, 1] × the box of {V ≤ c}) is refined the same way until it clears d.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import sympy
from flint import arb, fmpq

from certify.dsl import CertificateRequest, System
from certify.dsl.requests import number, numbers, request_error, string_option
from certify.generators.base import Generated, GenerationFailed, certificate_id, read_back
from certify.generators.closed_loop import closed_loop, equilibrium_state, exact_jacobian, lyapunov_matrix
from certify.generators.exact import rational_string, rounded
from certify.kernel import clearance_tube, covers
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.statements import CLEARANCE_TUBE

CITATION = ("the solution x(t) = x* + e^(At)(x(0) − x*) of ẋ = A(x − x*); Lyapunov's theorem for linear "
            "systems (V = (x − x*)ᵀP(x − x*) never increases when AᵀP + PA ⪯ 0); the distance of "
            "axis-aligned boxes")
TOLERANCE, DIGITS, MAX_SPLITS = 1 / 1000, 4, 6000
GRID, MAX_VERTICES = 2001, 64
SLACK = Fraction(1, 10**(DIGITS + 2))  # below a float bound, so that d is below its ball


def check_request(system: System, request: CertificateRequest) -> None:
    """Refuse, before any work, a request that cannot be answered as written (an InputError on its line)."""
    if not system.bodies or not system.obstacles:
        raise request_error(request, "'clearance_tube' needs 'body' and 'obstacle' lines")
    _scenario(system, request)
    widths = numbers(system, request, "width") or []
    if len(widths) not in (1, len(system.states)):
        raise request_error(request, f"width has {len(widths)} half-widths: it needs one, or one per state "
                                     f"({len(system.states)})", "width")


def _scenario(system: System, request: CertificateRequest) -> Any:
    name = string_option(request, "start")
    found = [s for s in system.scenarios if s.name == name]
    if not found:
        names = ", ".join(f"'{s.name}'" for s in system.scenarios) or "none"
        raise request_error(request, f"start = \"{name}\" names no 'simulate' line (the scenarios: {names})",
                            "start")
    return found[0]


def _start(system: System, request: CertificateRequest) -> list[tuple[Fraction, Fraction]]:
    """X0: the scenario's start ± the widths, as rationals."""
    scenario, values = _scenario(system, request), system.parameter_values()
    widths = numbers(system, request, "width") or []
    widths = widths * len(system.states) if len(widths) == 1 else widths
    box = []
    for x, w in zip(system.states, widths, strict=True):
        c = sympy.nsimplify(sympy.sympify(scenario.initial.get(x.name, 0)).xreplace(values))
        if not c.is_Rational:
            raise request_error(request, f"the start of '{scenario.name}' has {x.name} = {c}, not a "
                                         "rational: X0 needs rational bounds", "start")
        c = Fraction(int(c.p), int(c.q))
        box.append((c - w, c + w))
    return box


Pairs = dict[tuple[str, str], float]  # (body, obstacle) → a lower bound of their distance on a leaf


class _Refiner:
    """Best-first refinement of one cover: leaves in a heap by their least bound, with every pair's."""

    def __init__(self, bound: Callable[[covers.Box], Pairs], box: covers.Box, axes: list[int]) -> None:
        self.bound, self.axes, self.count = bound, axes, itertools.count()
        self.root: list[Any] = [None]
        self.heap: list[tuple[float, int, covers.Box, list[Any], Pairs, int]] = []
        self.splits = 0
        self._push(bound(box), box, self.root, 0)

    def _push(self, pairs: Pairs, box: covers.Box, node: list[Any], depth: int) -> None:
        heapq.heappush(self.heap, (min(pairs.values()), next(self.count), box, node, pairs, depth))

    def worst(self) -> float:
        return self.heap[0][0]

    def split(self) -> None:
        """Split the weakest leaf along the axis whose halves' smaller bound is the largest."""
        _, _, box, node, _, depth = heapq.heappop(self.heap)
        best = None
        for axis in self.axes:
            lo, hi = box[axis]
            mid = nb.div(nb.add(lo, hi), fmpq(2))
            halves = (box[:axis] + [(lo, mid)] + box[axis + 1:], box[:axis] + [(mid, hi)] + box[axis + 1:])
            values = tuple(self.bound(h) for h in halves)
            if best is None or min(min(v.values()) for v in values) > min(min(v.values()) for v in best[1]):
                best = (axis, values, halves)
        assert best is not None
        axis, values, halves = best
        node[:] = [axis, [None], [None]]
        for child, value, half in zip(node[1:], values, halves, strict=True):
            self._push(value, half, child, depth + 1)
        self.splits += 1

    def refine(self, enough: float) -> None:
        """Split until the weakest bound reaches ``enough``, or MAX_SPLITS, or the weakest leaf is as deep as
        the kernel reads a cover."""
        while self.splits < MAX_SPLITS and self.worst() < enough and self.heap[0][5] < covers.MAX_DEPTH:
            self.split()

    def least(self) -> Pairs:
        """Every pair's least bound over the leaves."""
        return {k: min(leaf[4][k] for leaf in self.heap) for k in self.heap[0][4]}

    def tree(self, node: list[Any] | None = None) -> object:
        node = self.root if node is None else node
        return clearance_tube.LEAF if node[0] is None else [node[0], self.tree(node[1]), self.tree(node[2])]


def _hint(system: System, a: sympy.Matrix, x_star: dict[sympy.Symbol, sympy.Expr],
          start: list[tuple[Fraction, Fraction]], horizon: Fraction) -> float:
    """fcl's least clearance along x* + e^(At)(x0 − x*) on a grid of [0, T], over the vertices x0 of X0
    (at most MAX_VERTICES of them): evidence, and the refinement's target."""
    import numpy as np
    import scipy.linalg

    from certify.simulate.clearance import kinematics, obstacle
    from certify.simulate.geometry import Scene, dense_motion

    kin, values = kinematics(system), system.parameter_values()
    am = np.array(a.evalf(), dtype=float)
    xs = np.array([float(x_star[x]) for x in system.states])
    ts = np.linspace(0, float(horizon), GRID)
    flows = scipy.linalg.expm(am[None] * ts[:, None, None])  # e^(At) at every t, stacked: one call
    vertices = list(itertools.product(*[sorted({float(lo), float(hi)}) for lo, hi in start]))
    if len(vertices) > MAX_VERTICES:
        vertices = [vertices[i] for i in np.random.default_rng(0).choice(len(vertices), MAX_VERTICES, False)]
    least = math.inf
    for x0 in vertices:
        x = xs[None, :] + flows @ (np.array(x0) - xs)
        scene = Scene(kin.bodies(x[0]), [obstacle(o, values) for o in system.obstacles])
        motion = dense_motion(lambda t, x=x: x.T[:, np.searchsorted(ts, t)], kin.poses)
        least = min(least, min(c.value for c in scene.along(motion, ts)))
    return least


def _pairs(bounds: list[tuple[str, str, arb]]) -> Pairs:
    return {(body, obstacle): float(lb.lower()) for body, obstacle, lb in bounds}


def _below(bound: float) -> Fraction:
    """Rounded down to DIGITS decimals, strictly below the bound: a float is its ball's nearest, and a
    clearance equal to a bound's ball decides nothing."""
    return Fraction(math.floor((Fraction(bound) - SLACK) * 10**DIGITS), 10**DIGITS)


def generate(system: System, request: CertificateRequest) -> Generated:
    began = time.perf_counter()
    x_star = equilibrium_state(system, request)
    a = exact_jacobian(closed_loop(system, request), system.states, x_star)
    p = lyapunov_matrix(a, request)
    start = _start(system, request)
    horizon = number(system, request, "horizon")
    if horizon is None:
        t = sympy.nsimplify(sympy.sympify(_scenario(system, request).horizon).xreplace(
            system.parameter_values()))
        horizon = Fraction(int(t.p), int(t.q)) if t.is_Rational and t > 0 else Fraction(10)
    n = len(system.states)
    inst: dict[str, Any] = {
        "equilibrium": request.at, "A": [[rational_string(a[i, j]) for j in range(n)] for i in range(n)],
        "P": [[rational_string(p[i, j]) for j in range(n)] for i in range(n)],
        "start": {x.name: [rational_string(lo), rational_string(hi)]
                  for x, (lo, hi) in zip(system.states, start, strict=True)},
        "horizon": rational_string(horizon), "level": "0",
        "clearances": {b.name: {o.name: "0" for o in system.obstacles} for b in system.bodies},
        "cover": clearance_tube.LEAF, "tail": clearance_tube.LEAF}
    cert = {"id": certificate_id(request), "kind": "clearance_tube", "name": request.name,
            "theorem": {"name": CLEARANCE_TUBE, "citation": CITATION}, "instantiation": inst,
            "claims": {},
            "obligations": [{"name": o, "method": "exact" if i < 3 else "rigorous", "hint": {}}
                            for i, o in enumerate(clearance_tube.ORDER)]}
    st = read_back(clearance_tube.instantiate, cert, sc.read_system(system.canonical()))
    hint = _hint(system, a, x_star, start, horizon)
    if hint <= 0:
        raise GenerationFailed(f"fcl finds a contact along a trajectory from a vertex of X0 (clearance "
                               f"{hint:.4g}): no clearance to certify")
    segments = any(b.kind == "capsule" for b in system.bodies)
    with nb.working_precision():
        def on_tube(box: covers.Box) -> Pairs:
            return _pairs(st.bounds(st.tube(box), covers.balls([box[1]])[0]))

        def on_tail(box: covers.Box) -> Pairs:
            return _pairs(st.bounds(covers.balls(box[1:]), covers.balls([box[0]])[0]))

        box = [(fmpq(0), st.d["horizon"]), (fmpq(0), fmpq(1)), *st.d["start"]]
        axes = [0, *([1] if segments else []), *(2 + i for i, (lo, hi) in enumerate(start) if hi > lo)]
        cover = _Refiner(on_tube, box, axes)
        # the target rounded to DIGITS decimals (the same cover on a machine whose fcl and expm differ in the
        # last digits), and a little above it, so that d rounded down from the weakest bound is the target
        target = Fraction(math.floor((hint - TOLERANCE) * 10**DIGITS), 10**DIGITS)
        cover.refine(float(target + 2 * SLACK))
        low = cover.worst()
        at_t = st.tube([(st.d["horizon"], st.d["horizon"]), *box[1:]])
        v = covers.quadratic(st.d["P"], [nb.sub(x, c) for x, c in zip(at_t, st.xstar, strict=True)])
        level = rounded(float(nb.bounds(v)[1]) * 1.01 + 1e-300, up=True, digits=3)
        st.d["level"] = fmpq(level.numerator, level.denominator)
        tail = _Refiner(on_tail, [(fmpq(0), fmpq(1)), *st.tail_box], [*([0] if segments else []),
                                                                      *range(1, n + 1)])
        tail.refine(low)
        least = {k: min(v, tail.least()[k]) for k, v in cover.least().items()}
        low = min(least.values())
    if low <= 0:
        raise GenerationFailed(f"no positive clearance is proved: the weakest cell's bound is {low:.4g} (a "
                               "body meets an obstacle, or nearly, somewhere in the tube)")
    pairs = {k: _below(v) for k, v in least.items()}
    if min(pairs.values()) <= 0:
        raise GenerationFailed(f"the clearance proved, {low:.3g}, rounds to 0 at {DIGITS} decimals")
    clearances = {b.name: {o.name: rational_string(pairs[b.name, o.name]) for o in system.obstacles}
                  for b in system.bodies}
    inst.update(level=rational_string(level), clearances=clearances, cover=cover.tree(), tail=tail.tree())
    cert["claims"] = {"clearance": rational_string(min(pairs.values())), "clearances": clearances}
    evidence = {"cover_leaves": cover.splits + 1, "tail_leaves": tail.splits + 1, "weakest_bound": low,
                "fcl_least_clearance_at_vertices": hint, "refined_to_tolerance": cover.splits < MAX_SPLITS,
                "seconds": round(time.perf_counter() - began, 2)}
    return Generated(cert, evidence)
