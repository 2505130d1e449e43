"""Deterministic sampling of initial states inside a certified set.

- quadratic V with a positive definite Hessian, no box: exactly uniform in the ellipsoid
  ``{V <= c}``; boundary samples exactly on ``{V = 0.99 c}``;
- any other V: along random rays from x* (the part of the set star-shaped about x*, so a point in
  another connected component of ``{V <= c}`` is never drawn), radius ``r(d) * U^(1/n)``, boundary
  samples at ``V = 0.99 c`` by bisection on the ray; a box, if given, caps the rays;
- a global claim (no level): uniform in the box, a quarter of the samples on its faces;
- a local claim (:func:`ball`): uniform in a small ball about x*, a quarter on its sphere.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import sympy

Field = Callable[[np.ndarray], np.ndarray]

#: Fraction of samples placed near the boundary of the set (V = 0.99 c) or on the box faces.
BOUNDARY_FRACTION = 0.25
BOUNDARY_LEVEL = 0.99
#: Rays are searched out to this many times max(1, |x*|) when neither V nor a box bounds them.
RAY_CAP = 1e3


@dataclass
class Quadratic:
    """``V(x) = (x - centre)^T P (x - centre) + minimum`` with ``P`` positive definite."""

    P: np.ndarray
    centre: np.ndarray
    minimum: float

    def bounds(self, level: float) -> np.ndarray:
        """The exact bounding box of ``{V <= level}``: rows ``[lo, hi]`` per state."""
        half = np.sqrt(max(level - self.minimum, 0.0) * np.diag(np.linalg.inv(self.P)))
        return np.stack([self.centre - half, self.centre + half], axis=1)


def quadratic(V: sympy.Expr, states: list[sympy.Symbol]) -> Quadratic | None:
    """``V`` as a positive definite quadratic form, or ``None`` if it is not one."""
    try:
        poly = sympy.Poly(V, *states)
    except sympy.PolynomialError:
        return None
    if poly.total_degree() > 2 or any(not c.is_number for c in poly.coeffs()):
        return None
    n = len(states)
    H = np.array([[float(poly.diff(a).diff(b).as_expr()) for b in states] for a in states]) / 2
    g = np.array([float(poly.diff(a).as_expr().xreplace(dict.fromkeys(states, 0))) for a in states])
    d = float(poly.as_expr().xreplace(dict.fromkeys(states, 0)))
    if n == 0 or np.linalg.eigvalsh((H + H.T) / 2).min() <= 0:
        return None
    centre = -np.linalg.solve(H, g) / 2
    return Quadratic(P=H, centre=centre, minimum=float(d + g @ centre / 2))


@dataclass
class Samples:
    """Initial states ``x0`` (rows), how many are boundary samples, plot bounds and warnings."""

    x0: np.ndarray
    boundary: int
    bounds: np.ndarray
    warnings: list[str] = field(default_factory=list)


def directions(rng: np.random.Generator, n: int, m: int) -> np.ndarray:
    """``m`` directions uniform on the unit sphere in R^n (rows)."""
    d = rng.standard_normal((m, n))
    return np.asarray(d / np.linalg.norm(d, axis=1, keepdims=True))


def box_cap(xstar: np.ndarray, box: np.ndarray | None, dirs: np.ndarray) -> np.ndarray:
    """Distance from x* along each direction to the box boundary (``inf`` where unbounded)."""
    if box is None:
        return np.full(len(dirs), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        hi = np.where(dirs > 0, (box[:, 1] - xstar) / dirs, np.inf)
        lo = np.where(dirs < 0, (box[:, 0] - xstar) / dirs, np.inf)
    return np.asarray(np.nan_to_num(np.minimum(hi, lo).min(axis=1), nan=np.inf, posinf=np.inf))


def ball(xstar: np.ndarray, radius: float, count: int, seed: int) -> Samples:
    """``count`` states uniform in the ball ``|x - x*| <= radius``, a quarter on its sphere."""
    rng = np.random.default_rng(seed)
    n = len(xstar)
    boundary = int(round(count * BOUNDARY_FRACTION)) if count > 1 else 0
    interior = count - boundary
    dirs = directions(rng, n, count)
    radii = radius * np.concatenate([rng.random(interior) ** (1 / n), np.ones(boundary)])
    return Samples(x0=xstar + dirs * radii[:, None], boundary=boundary,
                   bounds=np.stack([xstar - radius, xstar + radius], axis=1))


def ray_radii(V: Field, xstar: np.ndarray, dirs: np.ndarray, level: float,
              cap: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Largest ``s <= cap`` with ``V(x* + sigma d) <= level`` for every grid ``sigma <= s``.

    A geometric grid of 400 radii finds the first exit, then 50 bisection steps refine it.

    Returns
    -------
    tuple of ndarray
        The radii and a flag per ray: ``True`` where the ray reached ``cap`` without leaving.
    """
    m, n = dirs.shape
    cap = np.broadcast_to(np.asarray(cap, dtype=float), (m,))
    step = max(1, 2_000_000 // (401 * max(n, 1)))
    if m > step:
        parts = [ray_radii(V, xstar, dirs[i:i + step], level, cap[i:i + step]) for i in range(0, m, step)]
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    fractions = np.concatenate([[0.0], np.geomspace(1e-9, 1.0, 400)])
    pts = xstar[:, None, None] + dirs.T[:, :, None] * (cap[:, None] * fractions)[None]
    inside = V(pts.reshape(n, -1)).reshape(m, -1) <= level
    exits = np.where(inside.all(axis=1), -1, np.argmax(~inside, axis=1))
    lo = np.where(exits < 0, 1.0, fractions[np.maximum(exits - 1, 0)]) * cap
    hi = np.where(exits < 0, 1.0, fractions[np.maximum(exits, 0)]) * cap
    open_ = exits < 0
    for _ in range(50):
        mid = (lo + hi) / 2
        ok = V(xstar[:, None] + dirs.T * mid) <= level
        lo = np.where(ok | open_, np.where(open_, lo, mid), lo)
        hi = np.where(ok | open_, hi, mid)
    return lo, open_


def level_point(V: Field, xstar: np.ndarray, dirs: np.ndarray, radii: np.ndarray,
                 target: float) -> np.ndarray:
    """Points on each ray (within its radius) where V is ``target``, by bisection."""
    lo, hi = np.zeros(len(dirs)), radii.copy()
    for _ in range(60):
        mid = (lo + hi) / 2
        below = V(xstar[:, None] + dirs.T * mid) <= target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return xstar + dirs * lo[:, None]


def sample(V: Field, quad: Quadratic | None, xstar: np.ndarray, level: float | None,
           box: np.ndarray | None, count: int, seed: int) -> Samples:
    """Draw ``count`` initial states inside ``{V <= level}`` (or the box, for a global claim).

    Parameters
    ----------
    V : callable
        Vectorised V, ``(n, m)`` points to ``(m,)`` values.
    quad : Quadratic or None
        V as a positive definite quadratic form, if it is one.
    xstar : ndarray
        The equilibrium.
    level : float or None
        The level c; ``None`` for a global claim.
    box : ndarray or None
        Rows ``[lo, hi]`` per state (``±inf`` where unbounded); required when ``level`` is None.
    count : int
        Number of samples.
    seed : int
        Seed of ``numpy.random.default_rng``; equal seeds give equal samples.

    Returns
    -------
    Samples

    Raises
    ------
    ValueError
        If x* is not in the set, or the set is empty.
    """
    rng = np.random.default_rng(seed)
    n = len(xstar)
    boundary = int(round(count * BOUNDARY_FRACTION)) if count > 1 else 0
    interior = count - boundary
    warnings: list[str] = []
    if level is None:
        assert box is not None
        lo, hi = box[:, 0], box[:, 1]
        x0 = lo + (hi - lo) * rng.random((count, n))
        faces = rng.integers(0, n, boundary)
        sides = rng.integers(0, 2, boundary)
        x0[interior + np.arange(boundary), faces] = np.where(sides == 1, hi[faces], lo[faces])
        return Samples(x0=x0, boundary=boundary, bounds=box.copy())
    v_star = float(V(xstar[:, None])[0])
    if v_star > level:
        raise ValueError(f"simulate: x* is not in the set: V(x*) = {v_star:.6g} > c = {level:.6g}")
    if quad is not None and box is None:
        if level <= quad.minimum:
            raise ValueError("simulate: the set {V <= c} is empty or a single point")
        L = np.linalg.cholesky(quad.P)
        u = rng.standard_normal((count, n))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        radius = np.concatenate([rng.random(interior) ** (1 / n) * np.sqrt(level - quad.minimum),
                                 np.full(boundary, np.sqrt(max(BOUNDARY_LEVEL * level - quad.minimum,
                                                               0.0)))])
        x0 = quad.centre + np.linalg.solve(L.T, (u * radius[:, None]).T).T
        return Samples(x0=x0, boundary=boundary, bounds=quad.bounds(level))

    cap_default = RAY_CAP * max(1.0, float(np.abs(xstar).max(initial=0.0)))
    chosen: list[np.ndarray] = []
    unbounded = False
    attempts = 0
    while sum(len(c) for c in chosen) < interior and attempts < 20:
        attempts += 1
        dirs = directions(rng, n, max(2 * interior, 8))
        cap = np.minimum(box_cap(xstar, box, dirs), cap_default)
        radii, open_ = ray_radii(V, xstar, dirs, level, cap)
        unbounded |= bool(np.any(open_ & (cap >= cap_default)))
        pts = xstar + dirs * (radii * rng.random(len(dirs)) ** (1 / n))[:, None]
        chosen.append(pts[V(pts.T) <= level])
    x_in = np.concatenate(chosen)[:interior] if chosen else np.zeros((0, n))
    if len(x_in) < interior:
        raise ValueError("simulate: could not draw enough samples inside {V <= c}")
    dirs = directions(rng, n, boundary)
    cap = np.minimum(box_cap(xstar, box, dirs), cap_default)
    radii, open_ = ray_radii(V, xstar, dirs, level, cap)
    x_b = level_point(V, xstar, dirs, radii, v_star + BOUNDARY_LEVEL * (level - v_star))
    x0 = np.concatenate([x_in, x_b])
    if unbounded:
        warnings.append(f"the set {{V <= c}} reaches the search cap {cap_default:.6g} along some rays")
    dirs = np.concatenate([np.eye(n), -np.eye(n), directions(rng, n, min(64 * n, 256))])
    radii, _ = ray_radii(V, xstar, dirs, level, np.minimum(box_cap(xstar, box, dirs), cap_default))
    ends = xstar + dirs * radii[:, None]
    bounds = np.stack([np.minimum(ends.min(axis=0), x0.min(axis=0)),
                       np.maximum(ends.max(axis=0), x0.max(axis=0))], axis=1)
    return Samples(x0=x0, boundary=boundary, bounds=bounds, warnings=warnings)
