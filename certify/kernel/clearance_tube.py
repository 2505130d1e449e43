"""Certified clearance tubes (docs/formats.md, ``clearance_tube``): every solution of a closed loop that is
exactly linear, from every start in a box X0, keeps every body at least d from every obstacle for all t ≥ 0.

The theorem. If f_cl is defined at x* and 0 there (``equilibrium``) and f_cl(x) ≡ A(x − x*) exactly
(``closed_loop``), the solution from x0 is
x(t) = x* + e^(At)(x0 − x*) while it stays where f_cl is defined. If P ≻ 0 and AᵀP + PA ⪯ 0 (``lyapunov``),
V = (x − x*)ᵀP(x − x*) never increases. On [0, T] (``cover``): a bisection cover of [0, T] × [0, 1] × X0
(time, the parameter s along a capsule's segment, the start) whose every leaf [t0, t1] × S × B has
x(t) ∈ x* + e^(A·t0)·e^(A·[0, t1 − t0])·(B − x*) (arb_mat exponentials), the bodies' points evaluated over
that box in balls, and the distance of each body's enclosure to each obstacle's at least d. For t ≥ T
(``tail``): V(x(T)) ≤ c over the enclosure of x(T), so x(t) stays in {V ≤ c} ⊂ x* ± sqrt(c·(P⁻¹)ᵢᵢ), and
a cover of [0, 1] × that box gives the same bound.

The distance lower bound: a body's enclosure is a box of balls — a sphere's or box's centre (a box widened
by its half sides), a capsule's points (1 − s)·a + s·b for s in the leaf's segment cell — with a radius;
an obstacle's is its centre (a sphere, a box widened by its half sides) or the hull of its segment (a
capsule). The distance of two axis-aligned boxes is sqrt(Σᵢ max(0, gapᵢ)²), so a body's clearance is at
least that minus both radii.

Trusted: the solution formula of a linear ODE and uniqueness of solutions, arb's enclosures (exponential
of a ball matrix included). The bodies and obstacles are the system's (its ``geometry``, which its hash
covers), and the statement quotes them."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import Any

from flint import arb, arb_mat, fmpq

from certify.kernel import covers, linalg
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.closedloop import ClosedLoop, check_equilibrium, closed_loop, identity, require_ordinary
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import evaluate
from certify.kernel.expr import Expr
from certify.kernel.numbers import Value
from certify.kernel.schema import System, join
from certify.kernel.statements import CLEARANCE_TUBE, equilibrium, fill, number

KEYS = ("equilibrium", "A", "P", "start", "horizon", "level", "clearances", "cover", "tail")
CLAIMS = ("clearance", "clearances")
ORDER = ("equilibrium", "closed_loop", "lyapunov", "cover", "tail")
SHAPES = {"sphere": (1, 1), "capsule": (2, 1), "box": (1, 3)}  # shape → (points, sizes)
MAX_SHAPES, LEAF = 32, "clear"
Interval = list[tuple[arb, arb]]  # per coordinate, exact lower and upper ends


@dataclass(frozen=True)
class Shape:
    """A body (its points may use the states) or an obstacle, as the certificate lists it."""

    name: str
    kind: str
    points: tuple[tuple[Expr, ...], ...]
    size: tuple[fmpq, ...]
    text: str

    def enclosure(self, env: Mapping[str, Value], s: arb | None) -> tuple[Interval, arb]:
        """A box holding the shape's core — its centre, or the points (1 − s)·a + s·b of its segment for s
        in ``s`` (in the centred form, which keeps the width near |s|·|b − a|), the whole segment's hull
        when ``s`` is None — when the names take the values of ``env`` (balls), and the radius to add."""
        pts = [[nb.to_arb(evaluate(c, env)) for c in p] for p in self.points]
        core, ends = pts[0], zip(*pts, strict=True)
        if self.kind == "capsule" and s is None:
            core = [x.union(y) for x, y in ends]
        elif self.kind == "capsule" and s is not None:
            m = arb(s.mid())
            core = [(1 - m) * x + m * y + (s - m) * (y - x) for x, y in ends]
        half = [arb(h) / 2 for h in self.size] if self.kind == "box" else [arb(0)] * 3
        box = [((c - w).lower(), (c + w).upper()) for c, w in zip(core, half, strict=True)]
        return box, arb(0) if self.kind == "box" else arb(self.size[0])


def separation(a: Interval, b: Interval) -> arb:
    """A lower bound of the distance between two axis-aligned boxes: sqrt(Σᵢ max(0, gapᵢ)²)."""
    total = arb(0)
    for (alo, ahi), (blo, bhi) in zip(a, b, strict=True):
        gap = max(arb(0), (blo - ahi).lower(), (alo - bhi).lower())  # exact ends: decided comparisons
        total += gap * gap
    return total.sqrt()


@dataclass
class Instance:
    """A clearance_tube certificate as read, with what its obligations compute once."""

    system: System
    loop: ClosedLoop
    d: dict[str, Any]
    cache: dict[Any, Any] = field(default_factory=dict)

    @cached_property
    def xstar(self) -> list[arb]:
        return [nb.to_arb(v) for v in self.loop.xstar()]

    @cached_property
    def obstacles(self) -> list[tuple[Shape, Interval, arb]]:
        env = self.loop.params()
        return [(o, *o.enclosure(env, None)) for o in self.d["obstacles"]]

    def flow(self, t0: fmpq, h: fmpq) -> arb_mat:
        """e^(A·t0)·e^(A·[0, h]): every e^(At) for t in [t0, t0 + h]."""
        a, n = self.d["A"], self.loop.n
        for key, t in ((("at", t0), arb(t0)), (("over", h), arb(0).union(arb(h)))):
            if key not in self.cache:
                nb.charge(nb.STEP * n**3)
                self.cache[key] = (arb_mat(a) * t).exp()
        out: arb_mat = self.cache["at", t0] * self.cache["over", h]
        return out

    def bounds(self, states: Sequence[arb], s: arb) -> list[tuple[str, str, arb]]:
        """(body, obstacle, lower bound of their distance) for the states in the balls ``states`` and s in
        ``s`` along each capsule."""
        env = {**self.loop.params(), **dict(zip(self.system.states, states, strict=True))}
        out = []
        for body in self.d["bodies"]:
            box, radius = body.enclosure(env, s)
            for o, obox, oradius in self.obstacles:
                nb.charge(nb.STEP * 9)
                out.append((body.name, o.name, separation(box, obox) - radius - oradius))
        return out

    def tube(self, box: covers.Box) -> list[arb]:
        """The states on a leaf [t0, t1] × S × B of the cover: x* + e^(A·[t0, t1])·(B − x*)."""
        (t0, t1), start = box[0], covers.balls(box[2:])
        assert isinstance(t0, fmpq) and isinstance(t1, fmpq)
        e = self.flow(t0, t1 - t0) * arb_mat([[x - c] for x, c in zip(start, self.xstar, strict=True)])
        nb.charge(nb.STEP * self.loop.n**2)
        return [c + e[i, 0] for i, c in enumerate(self.xstar)]

    @cached_property
    def tail_box(self) -> covers.Box:
        """x* ± sqrt(c·(P⁻¹)ᵢᵢ), which holds {V ≤ c}."""
        return [(nb.sub(x, h), nb.add(x, h)) for x, h in
                zip(self.xstar, (arb(w).sqrt() for w in covers.extents(self.d["P"], self.d["level"])),
                    strict=True)]


def _closed_loop(st: Instance) -> tuple[str, str]:
    alg, a, states = st.loop.algebra, st.d["A"], st.system.states
    for i, f in enumerate(st.loop.f):
        target = alg.sum(alg.mul(alg.num(a[i, j]), st.loop.shift(x)) for j, x in enumerate(states)
                         if a[i, j] != 0)
        identity(alg, alg.add(alg.convert(f), alg.neg(target)), f"f_cl,{states[i]} ≡ (A(x − x*))_{i + 1}")
    return "exact", "f_cl(x) ≡ A(x − x*) exactly, one identity per state"


def _lyapunov(st: Instance) -> tuple[str, str]:
    a, p = st.d["A"], st.d["P"]
    linalg.charge_product(a, p)
    covers.positive_definite(p, "P")
    covers.definite(-(a.transpose() * p + p * a), "AᵀP + PA ⪯ 0 fails: −(AᵀP + PA)", semidefinite=True,
                    after=" < 0")
    return "exact", "exact LDLᵀ: P ≻ 0 and AᵀP + PA ⪯ 0, so V = (x − x*)ᵀP(x − x*) never increases"


States = Callable[[covers.Box], list[arb]]  # a leaf's box → the states on it, as balls


def _leaf(st: Instance, states_of: States, s_axis: int, found: list[arb], label: str, box: covers.Box,
          path: str) -> None:
    """Every body at least d from every obstacle on one leaf; ``found`` keeps the smallest bound."""
    key = box[:s_axis] + box[s_axis + 1:]
    last = st.cache.get("leaf")
    if last is None or len(last[0]) != len(key) or not all(x is y for x, y in zip(last[0], key, strict=True)):
        st.cache["leaf"] = last = (key, states_of(box))
    (s,) = covers.balls([box[s_axis]])
    for body, obstacle, lb in st.bounds(last[1], s):
        d = st.d["clearances"][body][obstacle]
        covers.at_most(d, lb, f"{path}: the distance of {body} to {obstacle} ≥ {number(d)}")
        if not found or lb < found[0]:
            found[:] = [lb]


def _walk(st: Instance, key: str, box: covers.Box, states_of: States, s_axis: int) -> tuple[int, arb]:
    """Walk the cover ``key`` of ``box`` (s, the segment parameter, at ``s_axis``): its leaves and the
    smallest bound."""
    found: list[arb] = []
    leaves = covers.walk(st.d[key], f"instantiation.{key}", box, (LEAF,),
                         partial(_leaf, st, states_of, s_axis, found))
    return leaves, found[0]


def _cover(st: Instance) -> tuple[str, str]:
    box = [(fmpq(0), st.d["horizon"]), (fmpq(0), fmpq(1)), *st.d["start"]]
    leaves, low = _walk(st, "cover", box, st.tube, 1)
    return "rigorous", (f"{leaves} leaves of [0, {number(st.d['horizon'])}] × [0, 1] × X0, each with every "
                        f"body at least its clearance from every obstacle (the smallest bound "
                        f"{low.str(6, radius=False)})")


def _tail(st: Instance) -> tuple[str, str]:
    at_t = st.tube([(st.d["horizon"], st.d["horizon"]), (fmpq(0), fmpq(1)), *st.d["start"]])
    v = covers.quadratic(st.d["P"], [nb.sub(x, c) for x, c in zip(at_t, st.xstar, strict=True)])
    covers.at_most(v, st.d["level"], "V(x(T)) ≤ c over the enclosure of x(T)")
    leaves, low = _walk(st, "tail", [(fmpq(0), fmpq(1)), *st.tail_box], lambda b: covers.balls(b[1:]), 0)
    return "rigorous", (f"V(x(T)) ≤ c = {number(st.d['level'])}, and {leaves} leaves of [0, 1] × the box of "
                        f"{{V ≤ c}} clear by the clearances (the smallest bound {low.str(6, radius=False)})")


_CHECKS = {"equilibrium": lambda st: check_equilibrium(st.loop), "closed_loop": _closed_loop,
           "lyapunov": _lyapunov, "cover": _cover, "tail": _tail}

def _pairs(x: object, path: str, bodies: Sequence[str] | None = None,
           obstacles: Sequence[str] | None = None) -> dict[str, dict[str, fmpq]]:
    """``{body: {obstacle: "d"}}``: every pair's clearance (the names as given when they are not)."""
    def names(v: object) -> Sequence[str]:
        return list(v) if isinstance(v, dict) else []
    rows = sc.fields(x, path, names(x) if bodies is None else bodies)
    return {b: sc.rational_fields(v, join(path, b), names(v) if obstacles is None else obstacles)
            for b, v in rows.items()}


_CLAIMS = ob.Claims(lambda st: {"clearance": st.d["clearance"], "clearances": st.d["clearances"]},
                    {"clearance": sc.rational, "clearances": _pairs},
                    "the claims are the least of the instantiation's clearances, d, and the clearances")


def _statement(st: Instance) -> tuple[str, str]:
    d, states = st.d, st.system.states
    start = " × ".join(f"{x} ∈ [{number(lo)}, {number(hi)}]" for x, (lo, hi) in zip(states, d["start"],
                                                                                    strict=True))
    along = ((" while defined", ", while it stays where the expressions are defined,")
             if st.loop.algebra.dens else ("", ","))
    values: dict[str, str | tuple[str, str]] = {
        **equilibrium(st.system, d["equilibrium"]), "d": number(d["clearance"]), "start": start,
        "T": number(d["horizon"]), "level": number(d["level"]), "along": along,
        "bodies": "; ".join(b.text for b in d["bodies"]),
        "pairs": ", ".join(f"{b} to {o} ≥ {number(v)}" for b, row in d["clearances"].items()
                           for o, v in row.items()),
        "obstacles": "; ".join(o.text for o in d["obstacles"])}
    return fill("clearance_tube", CLEARANCE_TUBE, values)


def _shape(x: object, path: str, allowed: Sequence[str]) -> Shape:
    f = sc.fields(x, path, ("name", "shape", "points", "size"))
    name, kind = sc.identifier(f["name"], join(path, "name")), sc.string(f["shape"], join(path, "shape"))
    if kind not in SHAPES:
        raise FormatError(f"{join(path, 'shape')}: expected one of {sorted(SHAPES)}, found '{kind[:40]}'")
    npts, nsize = SHAPES[kind]
    pp, zp = join(path, "points"), join(path, "size")
    texts = [[sc.string(c, join(join(pp, i), j)) for j, c in enumerate(sc.array(p, join(pp, i), 3, 3))]
             for i, p in enumerate(sc.array(f["points"], pp, npts, npts))]
    points = tuple(tuple(sc.expression(c, join(join(pp, i), j), allowed) for j, c in enumerate(p))
                   for i, p in enumerate(texts))
    size = tuple(sc.rational(v, join(zp, i)) for i, v in enumerate(sc.array(f["size"], zp, nsize, nsize)))
    if any(v <= 0 for v in size):
        raise FormatError(f"{zp}: sizes must be > 0")
    where = " to ".join(f"[{', '.join(' '.join(c.split()) for c in p)}]" for p in texts)
    extent = f"size [{', '.join(number(v) for v in size)}]" if kind == "box" else f"radius {number(size[0])}"
    text = f"{name}: {kind} {'from' if kind == 'capsule' else 'at'} {where} {extent}"
    return Shape(name, kind, points, size, text)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "clearance_tube")
    if set(system.feedback) != set(system.inputs):
        raise FormatError(f"{ip}: clearance_tube is about the closed loop: every input needs a feedback law")
    n, params = len(system.states), [name for name, _ in system.parameters]
    eq = None if inst["equilibrium"] is None else sc.identifier(inst["equilibrium"], join(ip, "equilibrium"))
    if eq is not None and eq not in system.equilibria:
        raise FormatError(f"{join(ip, 'equilibrium')}: no equilibrium '{eq}'")
    sp = join(ip, "start")
    start = sc.fields(inst["start"], sp, system.states)
    box = [sc.pair(start[x], join(sp, x)) for x in system.states]
    if any(lo > hi for lo, hi in box):
        raise FormatError(f"{sp}: an interval with lo > hi")
    horizon = sc.rational(inst["horizon"], join(ip, "horizon"))
    if horizon <= 0:
        raise FormatError(f"{join(ip, 'horizon')}: T must be > 0")
    if system.geometry is None:
        raise FormatError(f"{ip}: the system declares no bodies and obstacles (system.geometry)")
    gp, shapes = "system.geometry", []
    geometry = sc.fields(system.geometry, gp, ("bodies", "obstacles"))
    for key, allowed in (("bodies", [*params, *system.states]), ("obstacles", params)):
        kp = join(gp, key)
        shapes.append([_shape(x, join(kp, i), allowed)
                       for i, x in enumerate(sc.array(geometry[key], kp, MAX_SHAPES))])
    names = [s.name for group in shapes for s in group]
    if len(set(names)) < len(names) or not all(shapes):
        raise FormatError(f"{gp}: needs at least one body and one obstacle, with distinct names")
    pairs = _pairs(inst["clearances"], join(ip, "clearances"), *([s.name for s in group] for group in shapes))
    d = {"equilibrium": eq, "A": sc.rationals(inst["A"], join(ip, "A"), n, n),
         "P": sc.symmetric(inst["P"], join(ip, "P"), n), "start": box, "horizon": horizon,
         "level": sc.rational(inst["level"], join(ip, "level")), "clearances": pairs,
         "clearance": min(v for row in pairs.values() for v in row.values()),
         "bodies": shapes[0], "obstacles": shapes[1], "cover": inst["cover"], "tail": inst["tail"]}
    return Instance(system, ClosedLoop("clearance_tube", system, False, {"equilibrium": eq},
                                       closed_loop(system)), d)


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
