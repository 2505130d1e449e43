"""Collision geometry: clearance between moving bodies and static obstacles, at one pose and along a motion.

The one module of certify that uses python-fcl (imported when a :class:`Scene` is built, not when this
module is). Bodies are the convex primitives :class:`Box`, :class:`Sphere` and :class:`Capsule` (fcl's,
centred on their local origin; a capsule's axis is its local z), each with a pose: a rotation matrix and
a translation, local to world. A :class:`Scene` builds one fcl ``CollisionObject`` per body once; a
moving body's pose is updated in place (``setTransform``) at every step, obstacles never move. A moving
capsule whose length follows the motion (a motion may give lengths too) gets a new fcl object only when
its length changes (:meth:`Scene.set_lengths`).

**Clearance of a pair** (:meth:`Scene.clearance`): the signed distance. Apart: fcl's distance request
(GJK), whose value and nearest points are points of the two bodies, so the value is an *upper* bound
of the true distance up to rounding (fcl's GJK stops at a tolerance: about 1e-7 typically, up to ~1e-3
on some box pairs). The *lower* bound ``lower`` is the separating-axis bound along fcl's direction
``n = (p_obstacle - p_body)/|…|``: ``n·(c_obstacle - c_body) - e_body(n) - e_obstacle(n)`` with the
closed-form support extents (sphere r; box ``Σ h_i |n·R_i|``; capsule ``r + (l/2)|n·R_z|``), valid for
any unit n, so ``lower ≤ distance ≤ value``. In contact: fcl's collision request, value ``-depth``
(fcl's penetration depth, an estimate) and the contact position as both nearest points. Over a
scene's pairs, a pair whose bounding spheres, or whose separating axis along its last fcl direction,
already put it farther than the best value found is not evaluated: it cannot attain the minimum.

**Along a motion** (:meth:`Scene.sweep`): conservative advancement with a speed bound. ``v_max`` bounds
the speed of every point of every moving body (obstacles are static), so the clearance d(t) is
``v_max``-Lipschitz. Between samples a < b with lower bounds l_a, l_b it is at least
``max((l_a + l_b - v_max (b - a))/2, max(l_a, l_b) - v_max (b - a))`` (the better of the two cones
from the ends); in particular ``l_a > v_max (b - a) + margin`` proves the clearance stays above
``margin`` on [a, b], whatever the thickness of an obstacle. An interval that is not proved is
bisected (breadth first, all of a round's midpoints in one call of the motion) until it is or its
width is at most ``tol``; a sample whose clearance is at most ``margin`` (0: touching or penetrating)
ends the sweep at the first such time. So no contact between samples can be missed, given ``v_max``;
a grazing interval narrower than ``tol`` that is neither proved nor in contact is reported in
``unresolved``. Intervals whose bound is below the smallest sampled clearance by more than
``accuracy`` are bisected too, so ``lower_bound`` is within ``accuracy`` of ``minimum``, which a
bounded Brent search around the best sample then polishes. The bound is rigorous given ``v_max``
(the lower bounds are, up to the rounding slack); ``minimum`` is fcl's value at a sampled time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

#: Relative slack on the separating-axis bound, far above its floating-point error (a few ulps).
ROUNDING = 1e-12

#: How far the clearances may contradict the speed bound before :meth:`Scene.sweep` refuses it: fcl's
#: distance and collision tests agree only to their tolerances near touching.
CONSISTENCY = 1e-6

#: How much a capsule's length may change before :meth:`Scene.set_lengths` rebuilds its fcl object.
LENGTH_RTOL = 1e-9

#: A motion: times ``(m,)`` → rotations ``(m, M, 3, 3)`` and translations ``(m, M, 3)`` of the M moving
#: bodies (local to world), and optionally their lengths ``(m, M)`` (a capsule's segment; ignored for the
#: other bodies), for capsules whose length follows the state.
Motion = Callable[[np.ndarray], "tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, np.ndarray]"]


def _fcl() -> Any:
    import fcl  # noqa: PLC0415 - the only import of fcl in certify, deferred to the first scene

    return fcl


def _rotation(value: Any) -> np.ndarray:
    rot = np.eye(3) if value is None else np.array(value, dtype=float)
    if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) <= 0:
        raise ValueError(f"a body's rotation must be a 3x3 rotation matrix, got {value!r}")
    return rot


def _translation(value: Any) -> np.ndarray:
    vec = np.zeros(3) if value is None else np.array(value, dtype=float)
    if vec.shape != (3,) or not np.isfinite(vec).all():
        raise ValueError(f"a body's translation must be 3 finite numbers, got {value!r}")
    return vec


class _Body:
    """A convex primitive centred on its local origin, with its pose (local to world) and a name.

    Its support function is ``rho + Σ_i h_i |n·R_i|`` (a box: rho = 0, h its half extents; a sphere:
    rho = r, h = 0; a capsule: rho = r, h = (0, 0, length/2)): a Minkowski sum of a box and a ball.
    """

    def __init__(self, name: str, rotation: Any, translation: Any, rho: float,
                 h: tuple[float, float, float]) -> None:
        self.name = name
        self.rotation = _rotation(rotation)
        self.translation = _translation(translation)
        self.rho = rho
        self.h = np.array(h, dtype=float)

    def _shape(self, fcl: Any) -> Any:
        raise NotImplementedError

    @property
    def reach(self) -> float:
        """The radius of the smallest ball about the local origin that contains the body."""
        return self.rho + float(np.linalg.norm(self.h))

    def extent(self, n_local: np.ndarray) -> float:
        """``max n·x`` over the body centred at the origin, for a unit n in its local frame."""
        return self.rho + float(self.h @ np.abs(n_local))

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self._size()}, name={self.name!r}, "
                f"translation={self.translation.tolist()})")

    def _size(self) -> str:
        raise NotImplementedError


def _positive(value: float, what: str, kind: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"a {kind}'s {what} must be a positive number, got {value!r}")
    return value


class Box(_Body):
    """A box ``|x_i| ≤ h_i`` in its local frame; ``half_extents`` (h_x, h_y, h_z)."""

    def __init__(self, half_extents: Sequence[float], name: str = "", *, rotation: Any = None,
                 translation: Any = None) -> None:
        h = tuple(_positive(v, "half extents", "box") for v in half_extents)
        if len(h) != 3:
            raise ValueError(f"a box needs 3 half extents, got {len(h)}")
        self.half_extents = h
        super().__init__(name, rotation, translation, 0.0, h)

    def _shape(self, fcl: Any) -> Any:
        return fcl.Box(*(2 * h for h in self.half_extents))

    def _size(self) -> str:
        return f"half_extents={list(self.half_extents)}"


class Sphere(_Body):
    """A ball of radius ``radius`` about its local origin."""

    def __init__(self, radius: float, name: str = "", *, rotation: Any = None,
                 translation: Any = None) -> None:
        self.radius = _positive(radius, "radius", "sphere")
        super().__init__(name, rotation, translation, self.radius, (0.0, 0.0, 0.0))

    def _shape(self, fcl: Any) -> Any:
        return fcl.Sphere(self.radius)

    def _size(self) -> str:
        return f"radius={self.radius}"


class Capsule(_Body):
    """The points within ``radius`` of the segment from (0, 0, -length/2) to (0, 0, length/2) (fcl's
    capsule: ``length`` is the segment's, the capsule's overall length is ``length + 2 radius``)."""

    def __init__(self, radius: float, length: float, name: str = "", *, rotation: Any = None,
                 translation: Any = None) -> None:
        self.radius = _positive(radius, "radius", "capsule")
        self.length = _positive(length, "length", "capsule")
        super().__init__(name, rotation, translation, self.radius, (0.0, 0.0, self.length / 2))

    def _shape(self, fcl: Any) -> Any:
        return fcl.Capsule(self.radius, self.length)

    def _size(self) -> str:
        return f"radius={self.radius}, length={self.length}"


Body = Box | Sphere | Capsule


@dataclass(frozen=True, eq=False)
class Clearance:
    """The clearance of one moving body to one obstacle (or the smallest over a scene's pairs).

    ``value``: the signed distance (fcl's distance when apart, an upper bound; ``-depth`` when in
    contact); ``lower``: a lower bound of the true distance (the separating-axis bound along fcl's
    direction; equal to ``value`` in contact); ``nearest``: ``(2, 3)``, the nearest points on the body
    and on the obstacle (in contact, fcl's contact position twice), in world coordinates.
    """

    value: float
    lower: float
    body: str
    obstacle: str
    nearest: np.ndarray

    @property
    def in_contact(self) -> bool:
        """Touching or penetrating."""
        return self.value <= 0

    @property
    def place(self) -> np.ndarray:
        """The midpoint of the nearest points (the contact position when in contact)."""
        return np.asarray(self.nearest.mean(axis=0))


@dataclass(frozen=True, eq=False)
class Contact:
    """The first time a sweep found the clearance at most its margin (0: touching or penetrating).

    The clearance is proved above the margin on ``[start, clear_before]`` (given the speed bound) and is
    at most the margin at ``time``, with ``time - clear_before ≤ tol`` (unless the sweep's evaluation
    budget ran out first); ``clearance`` is that pair's at ``time`` (negative: fcl's penetration depth).
    """

    time: float
    clear_before: float
    body: str
    obstacle: str
    place: np.ndarray
    clearance: float


@dataclass(frozen=True, eq=False)
class Sweep:
    """A motion checked against a scene by :meth:`Scene.sweep`.

    ``minimum``: the smallest clearance sampled on ``[start, end]`` (the contact's when there is one) and
    ``time`` where; ``lower_bound``: a lower bound of the clearance over ``[start, end]`` (up to the
    contact's ``clear_before``), given ``v_max``; ``contact``: the first contact or ``None``; ``end``: the
    contact time or the last time; ``unresolved``: intervals ``(a, b, bound)`` narrower than ``tol``
    where the clearance could neither be proved above the margin nor found at or below it;
    ``evaluations``: clearance evaluations (the grid's, the bisection's and the polish's).
    """

    minimum: Clearance
    time: float
    lower_bound: float
    contact: Contact | None
    start: float
    end: float
    margin: float
    evaluations: int
    unresolved: tuple[tuple[float, float, float], ...] = ()

    @property
    def clear(self) -> bool:
        """Proved clear: no contact, nothing unresolved, and the lower bound above the margin."""
        return self.contact is None and not self.unresolved and self.lower_bound > self.margin


def _bound(la: float, lb: float, span: float) -> float:
    """The smallest clearance on an interval of length ``span`` between lower bounds ``la`` and ``lb`` at
    its ends, for a clearance that changes at most ``span`` (= v_max · width) across it."""
    return max((la + lb - span) / 2, max(la, lb) - span)


def _support(body: _Body) -> tuple[float, list[tuple[int, float]]]:
    return body.rho, [(k, float(h)) for k, h in enumerate(body.h) if h > 0]


def _extent(n: list[float], rotation: list[list[float]], support: tuple[float, list[tuple[int, float]]]
            ) -> float:
    """``rho + Σ h_k |n·R_k|`` with plain floats (R_k the k-th column of the rotation)."""
    rho, axes = support
    r0, r1, r2 = rotation
    for k, h in axes:
        rho += h * abs(n[0] * r0[k] + n[1] * r1[k] + n[2] * r2[k])
    return rho


def _unit(v: list[float]) -> list[float]:
    norm = math.sqrt(sum(x * x for x in v))
    return [x / norm for x in v] if norm > 0 else [1.0, 0.0, 0.0]


def _consistent(a: float, ca: Clearance, b: float, cb: Clearance, v_max: float) -> None:
    """Refuse a speed bound that the clearances at a and b contradict: the true clearance at one end is
    at least the other's lower bound minus ``v_max (b - a)``, and at most its value (at most 0 in
    contact, whatever fcl's depth estimate)."""
    span = v_max * (b - a)
    for (t, lo), (s, c) in (((a, ca.lower), (b, cb)), ((b, cb.lower), (a, ca))):
        top = max(c.value, 0.0)
        if lo - span > top + CONSISTENCY * (1.0 + abs(lo) + abs(top)):
            raise ValueError(f"v_max = {v_max:.6g} is not a speed bound of the motion: the clearance is at "
                             f"least {lo:.6g} at t = {t:.9g} and at most {top:.6g} at t = {s:.9g}")


class Scene:
    """Moving bodies and static obstacles, one fcl object per body, built once.

    ``moving`` start at their own poses; :meth:`set_poses` moves them. Names default to
    ``"<kind> <index>"`` (``"sphere 0"``) and must be distinct.
    """

    def __init__(self, moving: Sequence[Body], obstacles: Sequence[Body]) -> None:
        if not moving or not obstacles:
            raise ValueError("a scene needs at least one moving body and one obstacle")
        fcl = _fcl()
        self._fcl = fcl
        self.moving = tuple(moving)
        self.obstacles = tuple(obstacles)
        self.moving_names = tuple(b.name or f"{type(b).__name__.lower()} {i}" for i, b in enumerate(moving))
        self.obstacle_names = tuple(b.name or f"obstacle {type(b).__name__.lower()} {j}"
                                    for j, b in enumerate(obstacles))
        names = self.moving_names + self.obstacle_names
        if len(set(names)) != len(names):
            raise ValueError(f"body names must be distinct, got {list(names)}")
        self._tf = [fcl.Transform() for _ in moving]
        self._objects = [fcl.CollisionObject(b._shape(fcl), fcl.Transform(b.rotation, b.translation))
                         for b in moving]
        self._fixed = [fcl.CollisionObject(b._shape(fcl), fcl.Transform(b.rotation, b.translation))
                       for b in obstacles]
        self._distance = fcl.DistanceRequest(enable_nearest_points=True)
        self._collision = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
        self.rotations = np.array([b.rotation for b in moving])
        self.translations = np.array([b.translation for b in moving])
        # plain floats for the per-pair bounds (a pair is a few dozen flops: numpy's call overhead would
        # dominate): support (rho, [(axis, h_axis), ...]) per body, obstacles' poses as lists
        self._support = [_support(b) for b in moving]
        self._obstacle_support = [_support(b) for b in obstacles]
        self._obstacle_r = [b.rotation.tolist() for b in obstacles]
        self._obstacle_c = [b.translation.tolist() for b in obstacles]
        self._reach = [b.reach for b in moving]
        self._obstacle_reach = [b.reach for b in obstacles]
        self._r = [b.rotation.tolist() for b in moving]
        self._c = [b.translation.tolist() for b in moving]
        # per pair, the last separating direction fcl gave (body to obstacle): the next pose's bound
        self._directions = [[_unit([q - p for p, q in zip(self._c[i], c, strict=True)])
                             for c in self._obstacle_c] for i in range(len(moving))]
        self._last = (0, 0)
        #: How many times :meth:`set_lengths` rebuilt a capsule's fcl object.
        self.rebuilt = 0

    def set_poses(self, rotations: np.ndarray, translations: np.ndarray) -> None:
        """Move the moving bodies: ``rotations`` ``(M, 3, 3)`` and ``translations`` ``(M, 3)``."""
        rotations = np.asarray(rotations, dtype=float)
        translations = np.asarray(translations, dtype=float)
        m = len(self.moving)
        if rotations.shape != (m, 3, 3) or translations.shape != (m, 3):
            raise ValueError(f"poses of {m} moving bodies need rotations of shape ({m}, 3, 3) and "
                             f"translations ({m}, 3), got {rotations.shape} and {translations.shape}")
        for tf, obj, rot, vec in zip(self._tf, self._objects, rotations, translations, strict=True):
            tf.setRotation(rot)
            tf.setTranslation(vec)
            obj.setTransform(tf)
        self.rotations = rotations
        self.translations = translations
        self._r = rotations.tolist()
        self._c = translations.tolist()

    def set_lengths(self, lengths: Sequence[float]) -> None:
        """Give each moving capsule the segment length in ``lengths`` (one entry per moving body, the others'
        ignored): its fcl object is rebuilt only when the length changed by more than ``LENGTH_RTOL``."""
        for i, (body, length) in enumerate(zip(self.moving, lengths, strict=True)):
            if not isinstance(body, Capsule) or abs(float(length) - body.length) <= LENGTH_RTOL * body.length:
                continue
            new = Capsule(body.radius, float(length), body.name, rotation=self.rotations[i],
                          translation=self.translations[i])
            self.moving = (*self.moving[:i], new, *self.moving[i + 1:])
            self._objects[i] = self._fcl.CollisionObject(new._shape(self._fcl), self._tf[i])
            self._support[i] = _support(new)
            self._reach[i] = new.reach
            self.rebuilt += 1

    def _sphere_bound(self, i: int, j: int) -> float:
        """Pair (i, j)'s bounding-sphere lower bound."""
        c, d = self._c[i], self._obstacle_c[j]
        g0, g1, g2 = d[0] - c[0], d[1] - c[1], d[2] - c[2]
        return math.sqrt(g0 * g0 + g1 * g1 + g2 * g2) - self._reach[i] - self._obstacle_reach[j]

    def _separation(self, n: list[float], i: int, j: int) -> float:
        """Pair (i, j)'s separating-axis lower bound along the unit direction ``n``, less the rounding
        slack."""
        c, d = self._c[i], self._obstacle_c[j]
        g0, g1, g2 = d[0] - c[0], d[1] - c[1], d[2] - c[2]
        extent = _extent(n, self._r[i], self._support[i]) + _extent(n, self._obstacle_r[j],
                                                                    self._obstacle_support[j])
        scale = abs(g0) + abs(g1) + abs(g2) + 2 * (abs(c[0]) + abs(c[1]) + abs(c[2])) + extent + 1.0
        return n[0] * g0 + n[1] * g1 + n[2] * g2 - extent - ROUNDING * scale

    def pair(self, i: int, j: int) -> Clearance:
        """The clearance of moving body ``i`` to obstacle ``j`` at the current poses."""
        fcl = self._fcl
        result = fcl.DistanceResult()
        value = fcl.distance(self._objects[i], self._fixed[j], self._distance, result)
        body, obstacle = self.moving_names[i], self.obstacle_names[j]
        if value > 0:
            p, q = result.nearest_points
            gap = q - p
            norm = float(np.sqrt(gap @ gap))
            lower = 0.0
            if norm > 0:
                n = (gap / norm).tolist()
                self._directions[i][j] = n
                lower = min(self._separation(n, i, j), float(value))
            return Clearance(float(value), lower, body, obstacle, np.array([p, q]))
        hit = fcl.CollisionResult()
        fcl.collide(self._objects[i], self._fixed[j], self._collision, hit)
        if hit.contacts:
            deepest = max(hit.contacts, key=lambda c: c.penetration_depth)
            depth, pos = max(float(deepest.penetration_depth), 0.0), np.asarray(deepest.pos, dtype=float)
        else:  # touching to fcl's distance, not to its collision test: the signed distance's points
            signed = fcl.DistanceResult()
            depth = -min(float(fcl.distance(self._objects[i], self._fixed[j],
                                            fcl.DistanceRequest(True, True), signed)), 0.0)
            pos = (signed.nearest_points[0] + signed.nearest_points[1]) / 2
        return Clearance(-depth, -depth, body, obstacle, np.array([pos, pos]))

    def clearances(self) -> list[Clearance]:
        """Every pair's clearance at the current poses, moving body by moving body."""
        return [self.pair(i, j) for i in range(len(self.moving)) for j in range(len(self.obstacles))]

    def clearance(self) -> Clearance:
        """The smallest clearance over all pairs at the current poses; ``lower`` bounds every pair's.

        The pair that was nearest last time is evaluated by fcl first; every other pair gets two cheap
        lower bounds, its bounding spheres' distance and the separating axis along the direction fcl
        gave it last time (poses change little from one step to the next, so this is nearly its
        distance), and is evaluated only if they do not exceed the best value so far (else neither its
        distance nor its bound can be the smallest).
        """
        i0, j0 = self._last
        best = self.pair(i0, j0)
        lower = best.lower
        for i in range(len(self.moving)):
            for j in range(len(self.obstacles)):
                if (i, j) == (i0, j0):
                    continue
                if (self._sphere_bound(i, j) > best.value
                        or self._separation(self._directions[i][j], i, j) > best.value):
                    continue
                c = self.pair(i, j)
                lower = min(lower, c.lower)
                if c.value < best.value:
                    best, self._last = c, (i, j)
        assert best is not None
        return Clearance(best.value, float(lower), best.body, best.obstacle, best.nearest)

    def along(self, motion: Motion, times: Sequence[float] | np.ndarray) -> list[Clearance]:
        """The scene's clearance at each of ``times`` along ``motion`` (one call of it)."""
        return self._along(motion, np.asarray(times, dtype=float))

    def _along(self, motion: Motion, times: np.ndarray, stop: float | None = None) -> list[Clearance]:
        """The clearances at ``times`` (one call of ``motion``); with ``stop``, up to the first at most it."""
        rotations, translations, *lengths = motion(times)
        rotations, translations = np.asarray(rotations, dtype=float), np.asarray(translations, dtype=float)
        m, n = len(self.moving), times.size
        if rotations.shape != (n, m, 3, 3) or translations.shape != (n, m, 3):
            raise ValueError(f"motion on {n} times must give rotations ({n}, {m}, 3, 3) and translations "
                             f"({n}, {m}, 3), got {rotations.shape} and {translations.shape}")
        sizes = np.asarray(lengths[0], dtype=float).reshape(n, m) if lengths else None
        out = []
        for k, (rot, vec) in enumerate(zip(rotations, translations, strict=True)):
            if sizes is not None:
                self.set_lengths(sizes[k])
            self.set_poses(rot, vec)
            out.append(self.clearance())
            if stop is not None and out[-1].value <= stop:
                break
        return out

    def sweep(self, motion: Motion, times: Sequence[float] | np.ndarray, v_max: float, *, margin: float = 0.0,
              tol: float = 1e-9, accuracy: float = 1e-4, max_evaluations: int = 100_000) -> Sweep:
        """Check a motion over ``[times[0], times[-1]]``: its smallest clearance and its first contact.

        ``motion`` maps times ``(m,)`` to the moving bodies' rotations ``(m, M, 3, 3)`` and translations
        ``(m, M, 3)`` (see :func:`dense_motion` for an integrator's dense output); it is called on the
        grid ``times``, then once per round of bisection on all the round's midpoints, then on single
        times by the polish. ``v_max`` bounds the speed of every point of every moving body over the
        span: the sweep is conservative advancement with that bound (module docstring), sound only if
        the bound holds; clearances that contradict it raise ``ValueError``. ``margin``: the clearance
        to keep (a sample at or below it is a contact); ``tol``: the width at which bisection stops;
        ``accuracy``: how far ``lower_bound`` may stay below the smallest sampled clearance (``inf``:
        only prove no contact: ``minimum`` is then the smallest sample, not polished);
        ``max_evaluations`` caps the bisection (intervals left when it runs out are ``unresolved``).

        The grid need not resolve anything: ``[t0, T]`` alone is enough, the bisection places the samples
        (at most about ``(clearance - margin)/v_max`` apart), and a coarse grid is usually cheaper than
        the integrator's steps. Bisection is breadth first: every interval not yet proved is halved in
        the same round, and an interval after a sample already at or below the margin is dropped (it
        cannot hold the first contact), so the first contact is the earliest contact leaf.
        """
        grid = np.asarray(times, dtype=float)
        if grid.ndim != 1 or grid.size < 2 or not np.all(np.diff(grid) > 0) or not np.isfinite(grid).all():
            raise ValueError("times must be at least two finite, strictly increasing numbers")
        v_max = float(v_max)
        if not (np.isfinite(v_max) and v_max >= 0):
            raise ValueError(f"v_max must be a finite speed bound >= 0, got {v_max!r}")
        samples = self._along(motion, grid, stop=margin)
        evaluations = len(samples)
        k_best = min(range(len(samples)), key=lambda k: samples[k].value)
        best, t_best = samples[k_best], float(grid[k_best])
        bracket = (float(grid[max(k_best - 1, 0)]), float(grid[min(k_best + 1, grid.size - 1)]))
        start = float(grid[0])
        if samples[0].value <= margin:
            c = samples[0]
            at_start = Contact(start, start, c.body, c.obstacle, c.place, c.value)
            return Sweep(c, start, c.value, at_start, start, start, margin, evaluations)
        first = float(grid[len(samples) - 1]) if samples[-1].value <= margin else np.inf
        pending = [(float(grid[k]), samples[k], float(grid[k + 1]), samples[k + 1])
                   for k in range(len(samples) - 1)]
        lower_bound = np.inf
        unresolved: list[tuple[float, float, float]] = []
        hits: list[tuple[float, float, Clearance]] = []
        while pending:
            split = []
            for a, ca, b, cb in pending:
                if a >= first:
                    continue
                _consistent(a, ca, b, cb, v_max)
                bound = _bound(ca.lower, cb.lower, v_max * (b - a))
                if bound > margin and bound >= best.value - accuracy:
                    lower_bound = min(lower_bound, bound)
                elif b - a <= tol or evaluations + len(split) >= max_evaluations:
                    if cb.value <= margin:
                        hits.append((b, a, cb))
                    else:
                        lower_bound = min(lower_bound, bound)
                        if bound <= margin:
                            unresolved.append((a, b, bound))
                else:
                    split.append((a, ca, b, cb))
            if not split:
                break
            mids = np.array([a + (b - a) / 2 for a, _, b, _ in split])
            found = self._along(motion, mids)
            evaluations += len(found)
            pending = []
            for (a, ca, b, cb), mid, cm in zip(split, mids, found, strict=True):
                mid = float(mid)
                if cm.value < best.value:
                    best, t_best, bracket = cm, mid, (a, b)
                if cm.value <= margin:
                    first = min(first, mid)
                pending += [(a, ca, mid, cm), (mid, cm, b, cb)]
        if hits:
            t, before, c = min(hits, key=lambda h: h[0])
            unresolved = [u for u in unresolved if u[0] < t]
            return Sweep(c, t, float(lower_bound) if np.isfinite(lower_bound) else c.value,
                         Contact(t, before, c.body, c.obstacle, c.place, c.value), start, t, margin,
                         evaluations, tuple(unresolved))
        if np.isfinite(accuracy) and bracket[1] > bracket[0] and evaluations < max_evaluations:
            polish: list[tuple[float, Clearance]] = []

            def value(t: float) -> float:
                polish.append((t, self._along(motion, np.array([t]))[0]))
                return polish[-1][1].value

            xatol = max(tol, 1e-12 * max(abs(bracket[0]), abs(bracket[1])))
            minimize_scalar(value, bounds=bracket, method="bounded", options={"xatol": xatol})
            evaluations += len(polish)
            for t, c in polish:
                if c.value < best.value:
                    best, t_best = c, t
        lower_bound = float(min(lower_bound, best.lower))
        return Sweep(best, t_best, lower_bound, None, start, float(grid[-1]), margin, evaluations,
                     tuple(unresolved))


def dense_motion(dense: Callable[[np.ndarray], np.ndarray], kinematics: Motion) -> Motion:
    """A :data:`Motion` from an integrator's dense output and the bodies' kinematics.

    ``dense`` maps times ``(m,)`` to states ``(n, m)`` (scipy's ``OdeSolution``, ``sol.sol`` of
    ``solve_ivp(..., dense_output=True)``); ``kinematics`` maps states ``(n, m)`` to the moving bodies'
    rotations ``(m, M, 3, 3)`` and translations ``(m, M, 3)`` (and, for capsules whose length follows
    the state, their lengths ``(m, M)``).
    """
    def motion(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, np.ndarray]:
        return kinematics(np.asarray(dense(np.asarray(ts, dtype=float))).reshape(-1, len(ts)))

    return motion
