"""Nonlinear singular-perturbation certificates (``singular_perturbation_lyapunov``): the composite
Lyapunov function ν = (1 − d)V + d|q|² of Theorem 2 of seed 001 (Khalil, Theorem 11.3).

Two modes, as the kernel has (:mod:`certify.kernel.composite`). For rational models sympy finds the exact
factors the kernel re-checks as identities, f ≡ F·p + R·q and ∇_z q·g ≡ S·q (p = x − x*). For models with
sin/cos and an explicit error q = z − h(x), or a declared slow manifold (the option ``manifold = [h_1, …]``,
used as given: the error is then z − h(x) unless one is given), only f(x, h(x)) ≡ F·p is exact and R, S
are the kernel's mean-value enclosures of ∇_z f, ∇_z g on each box ("mean_value").

The constants come from the kernel's own enclosures (:func:`certify.kernel.composite.leaf_matrices`: in
mean-value mode, R's first-order model at its vertices) on a uniform partition of the region — bounds on the
eigenvalues and norms of interval matrices (Weyl: midpoint ± the radius's Frobenius norm) — rounded outwards,
then accepted only when the kernel's leaf test (:func:`~certify.kernel.composite.bounds_leaf`) passes on every
box; else a margin, then a finer partition, is tried. Sampled point values (as the seed's local nonlinear
programming gave its constants) are kept as evidence beside them. When F depends on the state (a nonlinear
reduced system, such as F = 1 − 2·sin(x)/x), its enclosures lose most on a coarse partition, and the constants
are then tightened to within 10⁻⁴ (else 10⁻³, 10⁻²) of the sampled ones, each no worse than the uniform
partition's, on a cover refined where the kernel's leaf test fails. Otherwise, in mean-value mode, β1 and γ
are set to 1.22 (else 1.3, 1.5) times the sampled ones, on a cover that cuts each box failing the leaf test
along the coordinate whose generators in the kernel's models of R and U are the widest balls
(:func:`_model_cover`). Each constant is then bisected towards its sampled value on the cover found
(:func:`_tightened`). The level c: first the sampled best (the
largest c with ν > c sampled on the kernel's faces, by bisection), then fractions of it, from 0.8 up while the
kernel's adaptive face covers close (:func:`~certify.kernel.composite.nu_enclosures`,
:func:`~certify.kernel.composite.manifold_bound`), else down; the sampled best is kept as evidence beside it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from fractions import Fraction
from functools import partial
from typing import Any

import numpy as np
import sympy
from flint import arb_mat, fmpq, fmpq_mat

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import NUMBERS, number
from certify.generators.base import Generated, GenerationFailed, certificate_id, read_back
from certify.generators.closed_loop import (
    closed_loop,
    equilibrium_state,
    request_error,
    requested_region,
)
from certify.generators.exact import rational_string, rounded
from certify.kernel import composite, covers
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.errors import DomainError, Undecidable
from certify.kernel.obligations import Outcome
from certify.kernel.statements import COMPOSITE

THEOREM = {
    "name": COMPOSITE,
    "citation": "If, on a box B, the reduced system, the boundary layer and their interconnection satisfy "
    "∇V·f ≤ −α1ψ² + β1ψφ, ∇_z W·g ≤ −α2φ² and ∇_x W·f ≤ γφ² + β2ψφ, then for 0 < d < 1 the composite "
    "function ν = (1 − d)V + dW decreases along ẋ = f, εż = g for every ε < ε_d = α1α2/(α1γ + "
    "((1 − d)β1 + dβ2)²/(4d(1 − d))), largest (ε*) at d = β1/(β1 + β2) (A. Saberi, H. K. Khalil, IEEE "
    "TAC 29(6), 1984; H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 11.3; seed 001, Theorem 2); here "
    "ψ = |x − x*|, φ = |q|, W = |q|², and the constants are proved box by box by interval arithmetic",
}
#: Relative margins tried in turn on the constants (0: the enclosures rounded outwards).
MARGINS = (0.0, 1e-4, 1e-3, 1e-2, 1e-1)
#: Partition levels tried (each halves every box once more), and the limits of a face cover.
#: The most cuts of the region's partition (the range of the option bisections, in the request table).
MAX_LEVELS = int(NUMBERS["singular_perturbation_lyapunov"]["bisections"].high)
MAX_FACE_DEPTH, MAX_FACE_LEAVES, MAX_FACE_EVALUATIONS = 40, 200, 600
#: For a factor F that depends on the state (a nonlinear reduced system): the relative distances from the
#: sampled constants tried in turn on an adaptive cover, and the most leaves it may have.
TOLERANCES, MAX_REFINED_LEAVES = (1e-4, 1e-3, 1e-2), 2000
#: Where R has a first-order model (mean-value mode): β1 and γ tried in turn at these multiples of the
#: sampled ones, on a cover cut where the model's remainder is widest (:func:`_model_cover`), of at most so
#: many boxes tried.
MODEL_GOALS, MAX_MODEL_BOXES = (1.22, 1.3, 1.5), 400
#: Halvings of each constant's bisection from the proved value towards the sampled one, on the same cover.
CONSTANT_HALVINGS = 12
#: The levels tried, as fractions of the sampled best (:func:`_sampled_level`): from the first, up while
#: the face covers close, else down (a cover closes faster with a wider margin).
LEVELS_UP, LEVELS_DOWN = (0.8, 0.9, 0.99, 0.999), (0.6, 0.4, 0.2, 0.1, 0.01, 0.001)
#: Halvings of the sampled best's bisection, the sampled points that start a local search for ν's minimum
#: on a face, and that search's steps and points per step.
LEVEL_HALVINGS, LOCAL_STARTS, POLISH_STEPS, POLISH_POINTS = 16, 2, 60, 300
DIGITS = 6
TRANSCENDENTAL = (sympy.sin, sympy.cos, sympy.tan, sympy.exp, sympy.log)


def _vector(value: object, what: str, request: CertificateRequest) -> list[sympy.Expr]:
    if isinstance(value, sympy.MatrixBase):
        return list(value)
    if isinstance(value, sympy.Basic):
        return [value]
    raise request_error(request, f"option {what} must be an expression or a vector [e1, e2, …]")


def _integral_jacobian(f: sympy.Matrix, variables: list[sympy.Symbol], base: dict[sympy.Symbol, sympy.Expr]
                       ) -> sympy.Matrix:
    """∫₀¹ ∂f/∂v (base + s(v − base)) ds: f(v) − f(base) = M·(v − base) exactly (polynomial f)."""
    s = sympy.Dummy("s")
    jac = f.jacobian(variables)
    point = {v: base[v] + s * (v - base[v]) for v in variables}
    return jac.applyfunc(lambda e: sympy.expand(sympy.integrate(sympy.expand(e.xreplace(point)), (s, 0, 1))))


def explicit(q: sympy.Matrix, z: list[sympy.Symbol]) -> bool:
    """Whether q = z − h(x): ∇_z q = I and z − q free of z."""
    h = [zi - qi for zi, qi in zip(z, q, strict=True)]
    return q.jacobian(z) == sympy.eye(len(z)) and not any(e.has(*z) for e in h)


def _linear_factor(fr: sympy.Matrix, x: list[sympy.Symbol], xstar: dict[sympy.Symbol, Any]) -> sympy.Matrix:
    """F with f_r ≡ F·(x − x*): by division (one slow state), the integral of the Jacobian (polynomial),
    or the constant Jacobian of an f_r that is affine once simplified (trigonometric models)."""
    p = sympy.Matrix([xi - xstar[xi] for xi in x])
    if len(x) == 1:
        return sympy.Matrix([[sympy.cancel(fr[0] / p[0])]])
    if not any(e.has(*TRANSCENDENTAL) for e in fr):
        return _integral_jacobian(fr, x, xstar)
    simple = fr.applyfunc(lambda e: sympy.cancel(sympy.expand(e)))
    jac = simple.jacobian(x)
    if any(e.free_symbols & set(x) for e in jac) or any(sympy.simplify(e) != 0 for e in simple - jac * p):
        raise GenerationFailed("the reduced system f(x, h(x)) is not affine in x: no exact factor F with "
                               "f(x, h(x)) ≡ F·(x − x*) was found")
    return jac


def factors(f: sympy.Matrix, x: list[sympy.Symbol], z: list[sympy.Symbol], xstar: dict[sympy.Symbol, Any],
            q: sympy.Matrix, reduced: sympy.Matrix | None, estimates: list[sympy.Symbol] | None = None,
            manifold: list[sympy.Expr] | None = None
            ) -> tuple[sympy.Matrix, Any, Any, list[sympy.Expr] | None]:
    """F, R, S and the manifold h for the kernel. For a model with sin/cos: R = "mean_value" (and S too,
    unless q is the residual of the system's Newton flow, where ∇_z q·g ≡ −q), with h the declared
    ``manifold``, else z − q or, for a Newton flow that estimates slow states (``estimates``), h = those
    states. Else exact matrices with f_x ≡ F·(x − x*) + R·q and ∇_z q·g ≡ S·q, and the declared manifold
    (None when there is none); with a declared manifold and no exact factor, the mean-value enclosures
    too. GenerationFailed when none is found."""
    fx = f[:len(x), :]
    h = {zi: zi - qi for zi, qi in zip(z, q, strict=True)}
    if manifold is not None:
        h = dict(zip(z, manifold, strict=True))
    elif estimates is not None and not explicit(q, z):
        h = dict(zip(z, estimates, strict=True))
    if any(e.has(*TRANSCENDENTAL) for e in list(f) + list(q)):
        if not explicit(q, z) and estimates is None and manifold is None:
            raise GenerationFailed("a model with sin/cos needs an error z − h(x), a manifold = [h(x)], or "
                                   "the residual of a Newton flow that estimates slow states (the kernel "
                                   "then bounds R by mean-value enclosures)")
        return _mean_value_factors(fx, x, xstar, h, reduced, estimates is not None)
    try:
        f_mat, r_mat, s_mat = _exact_factors(f, x, z, xstar, q, reduced, None if manifold is None else h)
    except GenerationFailed:
        if manifold is None:
            raise
        return _mean_value_factors(fx, x, xstar, h, reduced, estimates is not None)
    return f_mat, r_mat, s_mat, manifold


def _mean_value_factors(fx: sympy.Matrix, x: list[sympy.Symbol], xstar: dict[sympy.Symbol, Any],
                        h: dict[sympy.Symbol, sympy.Expr], reduced: sympy.Matrix | None, newton: bool
                        ) -> tuple[sympy.Matrix, Any, Any, list[sympy.Expr]]:
    """F with f(x, h(x)) ≡ F·(x − x*), R = "mean_value", and S = −I for the residual of a Newton flow
    that estimates slow states (∇_z q·g ≡ −q), else "mean_value"."""
    f_mat = _linear_factor(fx.xreplace(h) if reduced is None else reduced, x, xstar)
    return f_mat, "mean_value", -sympy.eye(len(h)) if newton else "mean_value", list(h.values())


def _exact_factors(f: sympy.Matrix, x: list[sympy.Symbol], z: list[sympy.Symbol],
                   xstar: dict[sympy.Symbol, Any], q: sympy.Matrix, reduced: sympy.Matrix | None,
                   manifold: dict[sympy.Symbol, sympy.Expr] | None
                   ) -> tuple[sympy.Matrix, sympy.Matrix, sympy.Matrix]:
    """Exact F, R, S with f_x ≡ F·(x − x*) + R·q and ∇_z q·g ≡ S·q (GenerationFailed when none is found);
    the reduced system is f_x on the declared ``manifold`` when there is one."""
    n, m = len(x), len(z)
    fx, g = f[:n, :], f[n:, :]
    h = {zi: zi - qi for zi, qi in zip(z, q, strict=True)}
    jz = q.jacobian(z)
    jg = (jz * g).applyfunc(sympy.cancel)
    if all(sympy.cancel(e) == 0 for e in jg + q):
        s_mat = -sympy.eye(m)
    elif m == 1:
        s_mat = sympy.Matrix([[sympy.cancel(jg[0] / q[0])]])
    elif explicit(q, z):
        s_mat = _integral_jacobian(g, z, h)
    else:
        raise GenerationFailed("no exact factor S with ∇_z q·g ≡ S·q: for several fast states the error "
                               "must be z − h(x) or the residual of a Newton flow")
    if reduced is None and manifold is not None:
        reduced = fx.xreplace(manifold)
    elif reduced is None and explicit(q, z):
        reduced = fx.xreplace(h)
    elif reduced is None:  # f − ∇_z f·(∇_z q)⁻¹·q, when it does not depend on z (a residual of f − f_r)
        guess = (fx - fx.jacobian(z) * jz.inv() * q).applyfunc(sympy.cancel)
        if any(e.has(*z) for e in guess):
            raise GenerationFailed("the reduced system is needed: give 'reduced = …' (ẋ on the slow "
                                   "manifold)")
        reduced = guess
    if m == 1:
        r_mat = (fx - reduced).applyfunc(lambda e: sympy.cancel(e / q[0]))
    elif explicit(q, z):
        r_mat = _integral_jacobian(fx, z, h)
    else:
        raise GenerationFailed("no exact factor R with f − f_r ≡ R·q for a vector residual")
    f_mat = _linear_factor(reduced, x, xstar)
    if any(e.has(sympy.zoo, sympy.nan) for e in list(f_mat) + list(r_mat) + list(s_mat)):
        raise GenerationFailed("a factor F, R or S is undefined")
    return f_mat, r_mat, s_mat


def _samples(box: list[tuple[float, float]], count: int = 4000) -> np.ndarray:
    """Corners, a grid and seeded random points of the box."""
    dims = len(box)
    per = max(2, int(round(count ** (1 / dims))))
    axes = [np.linspace(lo, hi, per) for lo, hi in box]
    grid = np.array(list(itertools.product(*axes))) if per**dims <= 4 * count else np.empty((0, dims))
    rng = np.random.default_rng(0)
    lows, widths = np.array([lo for lo, _ in box]), np.array([hi - lo for lo, hi in box])
    return np.vstack([grid, lows + rng.random((count, dims)) * widths])


def _sampled(matrices: list[Any], p: np.ndarray, points: np.ndarray) -> dict[str, float]:
    """The five constants at sample points (floating point, evidence): ``matrices`` evaluate F, R, S and
    ∇_x q at a point."""
    out = {"alpha1": math.inf, "beta1": 0.0, "alpha2": math.inf, "beta2": 0.0, "gamma": 0.0}
    for pt in points:
        with np.errstate(divide="ignore", invalid="ignore"):
            fm, rm, sm, jq = (np.atleast_2d(np.array(h(*pt), dtype=float)) for h in matrices)
        if not all(np.all(np.isfinite(m)) for m in (fm, rm, sm, jq)):
            continue  # a removable singularity of a factor (F = 1 − 2·sin(x)/x at x = 0)
        pf, u = p @ fm, jq @ rm
        out["alpha1"] = min(out["alpha1"], float(np.linalg.eigvalsh(-(pf + pf.T)).min()))
        out["beta1"] = max(out["beta1"], float(np.linalg.norm(2 * p @ rm, 2)))
        out["alpha2"] = min(out["alpha2"], float(np.linalg.eigvalsh(-(sm + sm.T)).min()))
        out["beta2"] = max(out["beta2"], float(np.linalg.norm(2 * jq @ fm, 2)))
        out["gamma"] = max(out["gamma"], float(np.linalg.eigvalsh(u + u.T).max()))
    return out


def _mid_rad(m: fmpq_mat | arb_mat) -> tuple[np.ndarray, float]:
    """The midpoint matrix and the Frobenius norm of the radii (0 for an exact matrix)."""
    rows, cols = m.nrows(), m.ncols()
    if isinstance(m, fmpq_mat):
        return np.array([[float(m[i, j]) for j in range(cols)] for i in range(rows)]), 0.0
    mid = np.array([[float(m[i, j].mid()) for j in range(cols)] for i in range(rows)])
    rad = math.sqrt(sum(float(m[i, j].rad()) ** 2 for i in range(rows) for j in range(cols)))
    return mid, rad


def _enclosed(st: composite.Instance, boxes: list[Any], known: dict[tuple[Any, ...], Any] | None = None
              ) -> dict[str, float]:
    """Bounds of the constants from the kernel's enclosures on ``boxes`` (Weyl: an eigenvalue or norm of
    a matrix in the balls is within the radii's Frobenius norm of the midpoint's); the leaf matrices are
    kept in ``known`` (:func:`_box_key`) when it is given."""
    out = {"alpha1": math.inf, "beta1": 0.0, "alpha2": math.inf, "beta2": 0.0, "gamma": 0.0}
    for box in boxes:
        with nb.working_precision():
            mats = composite.leaf_matrices(st, box)
        if known is not None:
            known[_box_key(box)] = mats
        for key, listed in mats.items():
            for m in listed if isinstance(listed, list) else [listed]:
                mid, rad = _mid_rad(m)
                if key.startswith("alpha"):
                    out[key] = min(out[key], float(np.linalg.eigvalsh(mid).min()) - rad)
                elif key == "gamma":
                    out[key] = max(out[key], float(np.linalg.eigvalsh(mid).max()) + rad)
                else:
                    out[key] = max(out[key], float(np.linalg.norm(mid, 2)) + rad)
    return out


def _box_key(box: list[Any]) -> tuple[Any, ...]:
    """A box's endpoints exactly: p, q of a rational, mantissa and exponent of a ball's midpoint and
    radius."""
    return tuple((v.p, v.q) if isinstance(v, fmpq) else
                 (nb.to_arb(v).mid().man_exp(), nb.to_arb(v).rad().man_exp()) for pair in box for v in pair)


def _widened(est: dict[str, float], margin: float) -> dict[str, Fraction]:
    """α's rounded down, β's and γ rounded up (β > 0 as the kernel requires), with a relative margin."""
    return {k: rounded(v * (1 - margin), up=False) if k.startswith("alpha") else
            rounded(max(v, 1e-9) * (1 + margin), up=True) for k, v in est.items()}


def uniform_cover(box: list[tuple[Any, Any]], levels: int) -> tuple[Any, list[Any]]:
    """A cover of ``box`` cut ``levels`` times, every leaf along the same coordinate at each level (the
    widest relative to the region), and its leaves in walk order."""
    if not box:  # a point (a face of a 1-D sphere): one leaf
        return "bounds", [box]
    widths = [float(nb.to_arb(nb.sub(hi, lo)).mid()) for lo, hi in box]
    cuts, current = [], list(widths)
    for _ in range(levels):
        d = max(range(len(box)), key=lambda i: current[i] / widths[i] if widths[i] > 0 else -1.0)
        if widths[d] == 0:
            break
        cuts.append(d)
        current[d] /= 2

    def build(b: list[tuple[Any, Any]], level: int) -> tuple[Any, list[Any]]:
        if level == len(cuts):
            return "bounds", [b]
        d = cuts[level]
        left, right = (build(half, level + 1) for half in _halves(b, d))
        return [d, left[0], right[0]], left[1] + right[1]

    return build(box, 0)


class WorstFirst:
    """Covers of several boxes refined where a bound is attained: each round splits, for each key, the leaf
    whose value of it is the worst, across its widest side. ``values(i, box)`` gives a leaf's values (None
    where the box cannot be evaluated: the worst); for the keys in ``lower`` a smaller value is worse."""

    def __init__(self, boxes: list[Any], levels: int, values: Callable[[int, Any], dict[str, float] | None],
                 lower: tuple[str, ...] = ()) -> None:
        self.values, self.lower = values, lower
        self.splits: dict[tuple[int, tuple[int, ...]], int] = {}
        self.leaves: dict[tuple[int, tuple[int, ...]], Any] = {}  # (box index, path) → box
        self.known: dict[tuple[int, tuple[int, ...]], dict[str, float] | None] = {}
        for i, box in enumerate(boxes):
            self._grow(i, box, (), uniform_cover(box, levels)[0])

    def _grow(self, i: int, box: Any, path: tuple[int, ...], tree: Any) -> None:
        if isinstance(tree, str):
            self.leaves[i, path] = box
            return
        self.splits[i, path] = tree[0]
        for side, half in zip((1, 2), _halves(box, tree[0]), strict=True):
            self._grow(i, half, (*path, side), tree[side])

    def forget(self) -> None:
        """Drop the values computed (what they depend on changed)."""
        self.known = {}

    def _badness(self, leaf: tuple[int, tuple[int, ...]], key: str) -> float:
        if leaf not in self.known:
            self.known[leaf] = self.values(leaf[0], self.leaves[leaf])
        v = self.known[leaf]
        if v is None:
            return math.inf
        return -v.get(key, -math.inf) if key in self.lower else v.get(key, math.inf)

    def _worst(self, key: str) -> tuple[int, tuple[int, ...]]:
        """The leaf where ``key`` is worst (of several, the first in the cover's order)."""
        return max(self.leaves, key=partial(self._badness, key=key))

    def _added(self, leaf: tuple[int, tuple[int, ...]]) -> None:
        """Called for each leaf a split adds (for covers that index their leaves)."""

    def value(self, leaf: tuple[int, tuple[int, ...]], key: str) -> float:
        """``key``'s value on ``leaf`` (-inf or +inf, the worst, where it is not evaluated)."""
        badness = self._badness(leaf, key)
        return -badness if key in self.lower else badness

    def extremes(self, keys: Sequence[str]) -> dict[str, float]:
        """The worst value of each key over the leaves."""
        return {k: self.value(self._worst(k), k) for k in keys}

    def refine(self, keys: Sequence[str], rounds: int) -> None:
        """``rounds`` rounds of splits of the leaves where the ``keys`` are worst (a point is not cut)."""
        for _ in range(rounds):
            for leaf in {self._worst(k) for k in keys}:
                if not self.leaves[leaf]:
                    continue
                box = self.leaves.pop(leaf)
                self.known.pop(leaf, None)
                widths = [float(nb.to_arb(nb.sub(hi, lo)).mid()) for lo, hi in box]
                d = widths.index(max(widths))
                self.splits[leaf] = d
                for side, half in zip((1, 2), _halves(box, d), strict=True):
                    self.leaves[leaf[0], (*leaf[1], side)] = half
                    self._added((leaf[0], (*leaf[1], side)))

    def trees(self) -> list[Any]:
        """The covers, one per box, in the kernel's format."""
        def build(i: int, path: tuple[int, ...]) -> Any:
            if (i, path) not in self.splits:
                return "bounds"
            return [self.splits[i, path], build(i, (*path, 1)), build(i, (*path, 2))]

        return [build(i, ()) for i in sorted({i for i, _ in self.leaves})]


def _halves(box: list[tuple[Any, Any]], d: int) -> tuple[list[tuple[Any, Any]], list[tuple[Any, Any]]]:
    """``box`` cut in two at the midpoint of side ``d`` (as the kernel's walk cuts it)."""
    lo, hi = box[d]
    mid = nb.div(nb.add(lo, hi), fmpq(2))
    return box[:d] + [(lo, mid)] + box[d + 1:], box[:d] + [(mid, hi)] + box[d + 1:]


def _passes(check: Any) -> bool:
    """Whether a kernel leaf check accepts (a rejection or an undecided box: no)."""
    try:
        with nb.working_precision():
            check()
        return True
    except (Outcome, Undecidable, DomainError):
        return False


def _face_cover(st: composite.Instance, face: list[tuple[Any, Any]], k: int, depth: int = 0,
                count: list[int] | None = None) -> Any:
    """A cover of one face (the k-th fast state at a bound) with ν > c on every leaf, cutting where the
    worse half gains most (when no cut gains, the side widest relative to the region); None when it
    gives up (beyond ``MAX_FACE_LEAVES`` leaves, ``MAX_FACE_DEPTH`` cuts or ``MAX_FACE_EVALUATIONS``
    enclosures)."""
    count = [0, 0] if count is None else count  # leaves, and enclosures evaluated
    level = st.d["level"]

    def lower(b: list[tuple[Any, Any]]) -> float:
        count[1] += 1
        try:
            with nb.working_precision():
                bounds = [*composite.nu_enclosures(st, b), composite.manifold_bound(st, k, b)]
                return max(float(nb.to_arb(nb.sub(e, level)).lower()) for e in bounds if e is not None)
        except (Undecidable, DomainError):
            return -math.inf

    here = lower(face)
    if here > 0:
        count[0] += 1
        return "above" if count[0] <= MAX_FACE_LEAVES else None
    if depth >= MAX_FACE_DEPTH or count[1] > MAX_FACE_EVALUATIONS:
        return None
    region, best, chosen = st.box(), (-math.inf, -math.inf), None
    for d, (lo, hi) in enumerate(face):
        if nb.sign(nb.sub(hi, lo)) != 1:
            continue
        halves = _halves(face, d)
        worst = min(lower(h) for h in halves)
        score = (worst, 0.0) if worst > here else (  # no gain: the side widest relative to the region
            -math.inf, float(nb.to_arb(nb.div(nb.sub(hi, lo), nb.sub(region[d][1], region[d][0]))).mid()))
        if chosen is None or score > best:
            best, chosen = score, (d, halves)
    if chosen is None:
        return None
    d, (left, right) = chosen
    first = _face_cover(st, left, k, depth + 1, count)
    second = None if first is None else _face_cover(st, right, k, depth + 1, count)
    return None if second is None else [d, first, second]


def _polished(f: Any, box: list[tuple[float, float]], start: np.ndarray) -> float:
    """The least value of the vectorised ``f`` found from ``start`` by a seeded random search in ``box``
    whose steps shrink geometrically (from half the box to 10⁻⁶ of it), keeping the best point."""
    rng, lows, highs = np.random.default_rng(0), *np.array(box).T
    best, value = start, float(f(*start))
    for scale in np.geomspace(0.5, 1e-6, POLISH_STEPS):
        trial = np.clip(best + scale * (highs - lows) * rng.standard_normal((POLISH_POINTS, len(box))),
                        lows, highs)
        values = np.broadcast_to(f(*trial.T), len(trial))
        if values.min() < value:
            best, value = trial[values.argmin()], float(values.min())
    return value


def _sampled_level(st: composite.Instance, states: list[Any], nu: sympy.Expr) -> float:
    """The sampled best level (floating point, evidence): the largest c whose {(1 − d)V ≤ c} fits in the
    region with ν > c sampled on the faces where a fast state is at a bound and the slow states in that
    set's range (the kernel's faces, :func:`~certify.kernel.composite.fast_faces`), by bisection from the
    least sampled on the whole faces (a level that the faces allow for any slow range) upwards; ν's
    minimum on a face is the least of seeded samples, the lowest polished (:func:`_polished`)."""
    box, n = st.box(), len(st.slow)
    p = np.array([[float(st.d["P"][i, j]) for j in range(n)] for i in range(n)])
    fbox = [(float(nb.to_arb(lo).mid()), float(nb.to_arb(hi).mid())) for lo, hi in box]
    xstar = [float(nb.to_arb(v).mid()) for v in st.c.xstar()]
    pinv, d = np.diag(np.linalg.inv(p)), float(Fraction(str(st.d["weight"])))
    fits = min(min(xstar[j] - fbox[j][0], fbox[j][1] - xstar[j]) ** 2 / pinv[i]
               for i, j in enumerate(st.slow)) * (1 - d)
    nu_f = sympy.lambdify(list(states), nu, "numpy")
    unit = _samples([(0.0, 1.0)] * len(states), 2000)

    def below(c: float) -> bool:  # ν ≤ c found on a face of E(c)'s box
        for j, r in zip(st.slow, np.sqrt(c * pinv / (1 - d)), strict=True):
            fbox[j] = (xstar[j] - r, xstar[j] + r)
        for k, end in itertools.product(st.fast, (0, 1)):
            face = fbox[:k] + [(fbox[k][end], fbox[k][end])] + fbox[k + 1:]
            lows = np.array([lo for lo, _ in face])
            points = lows + unit * np.array([hi - lo for lo, hi in face])
            values = np.broadcast_to(nu_f(*points.T), len(points))
            if values.min() <= c or any(_polished(nu_f, face, x0) <= c
                                       for x0 in points[np.argsort(values)[:LOCAL_STARTS]]):
                return True
        return False

    faces = [fbox[:k] + [(fbox[k][end], fbox[k][end])] + fbox[k + 1:] for k in st.fast for end in (0, 1)]
    low = min([fits] + [float(np.min(nu_f(*_samples(face, 2000).T))) for face in faces])  # whole faces
    low, high = (0.0, low) if below(low) else (low, fits)
    for _ in range(LEVEL_HALVINGS):
        mid = (low + high) / 2
        low, high = (low, mid) if below(mid) else (mid, high)
    return float(low)


def _level(st: composite.Instance, lowest: float) -> tuple[Fraction, list[Any]]:
    """The level c and the covers of the fast faces: fractions of the sampled best ``lowest``, up from the
    first while the kernel's adaptive covers close, else down until they do; then bisected up towards the
    fraction that failed, on the covers found (so that c is tight for its covers)."""

    def attempt(fraction: float) -> tuple[Fraction, list[Any]] | None:
        level = rounded(lowest * fraction, up=False)
        st.d["level"] = fmpq(level.numerator, level.denominator)
        try:
            with nb.working_precision():
                faces = composite.fast_faces(st, composite.level_box(st))
        except (Outcome, Undecidable):
            return None
        trees = []
        for i, face in enumerate(faces):
            tree = _face_cover(st, face, i // 2)
            if tree is None:
                return None
            trees.append(tree)
        return level, trees

    def holds(level: Fraction, trees: list[Any]) -> bool:  # the same covers at another level
        st.d["level"] = fmpq(level.numerator, level.denominator)
        try:
            with nb.working_precision():
                faces = composite.fast_faces(st, composite.level_box(st))
                for i, (tree, face) in enumerate(zip(trees, faces, strict=True)):
                    covers.walk(tree, "", face, ("above",), partial(composite.face_leaf, st, i // 2))
        except (Outcome, Undecidable, DomainError):
            return False
        return True

    best, above = None, 1.0
    for fraction in LEVELS_UP:
        found = attempt(fraction)
        if found is None:
            above = fraction
            break
        best = found
    for fraction in () if best is not None else LEVELS_DOWN:
        best = attempt(fraction)
        if best is not None:
            break
        above = fraction
    if best is not None:  # then up towards the fraction that failed, on the covers found
        level, trees = best
        goal = lowest * above
        for _ in range(LEVEL_HALVINGS):
            mid = rounded((float(level) + goal) / 2, up=False)
            if mid == level:
                break
            level, goal = (mid, goal) if holds(mid, trees) else (level, float(mid))
        st.d["level"] = fmpq(level.numerator, level.denominator)
        return level, trees
    raise GenerationFailed("no level c could be proved: {(1 − d)V ≤ c} inside the region and ν > c where a "
                           "fast state is at a bound of the region")


def _constants(cert: dict[str, Any], canonical: sc.System, levels: int, weight: Any
               ) -> tuple[composite.Instance, dict[str, float], float, int]:
    """Constants that the kernel's leaf test accepts on a partition of the region, and the partition:
    the instance, the enclosure bounds, the margin and the number of levels used."""
    inst = cert["instantiation"]
    inst.update(constants={k: "1" for k in composite.CONSTANTS}, weight="1/2", level="1", cover="bounds",
                faces=["above"] * (2 * len(canonical.fast)))
    st = read_back(composite.instantiate, cert, canonical)
    for level in range(levels, MAX_LEVELS + 1):
        tree, boxes = uniform_cover(st.box(), level)
        known: dict[tuple[Any, ...], Any] = {}
        try:
            est = _enclosed(st, boxes, known)
        except (Outcome, Undecidable, DomainError):
            continue  # a box where f, g or a factor cannot be evaluated (too wide, or a singular manifold)
        if est["alpha1"] <= 0 or est["alpha2"] <= 0:
            continue
        for margin in MARGINS:
            k = _widened(est, margin)
            d = k["beta1"] / (k["beta1"] + k["beta2"]) if weight is None else Fraction(str(weight))
            inst.update(constants={c: rational_string(v) for c, v in k.items()}, weight=rational_string(d),
                        cover=tree)
            st = read_back(composite.instantiate, cert, canonical)
            if all(_passes(partial(composite.bounds_hold, st.d["constants"], known[_box_key(b)], ""))
                   for b in boxes):
                return st, est, margin, level
    raise GenerationFailed(f"the theorem's constants could not be proved on region '{inst['region']}' "
                           f"with α1, α2 > 0, on partitions of up to 2^{MAX_LEVELS} boxes: the region may be "
                           "too large for the boundary layer or the reduced system to contract on all of it")


def _slack(st: composite.Instance, box: list[Any]) -> float:
    """How far the kernel's enclosures on ``box`` are inside the instance's constants, relatively (the
    least over the five; < 0 where a constant is not met, −∞ where the box cannot be evaluated)."""
    try:
        est = _enclosed(st, [box])
    except (Outcome, Undecidable, DomainError):
        return -math.inf
    k = {c: float(Fraction(str(v))) for c, v in st.d["constants"].items()}
    return min((est[c] - k[c]) / k[c] if c.startswith("alpha") else (k[c] - est[c]) / max(k[c], 1e-9)
               for c in composite.CONSTANTS)


def _adaptive_cover(st: composite.Instance, box: list[Any], count: list[int], depth: int = 0) -> Any:
    """A cover of ``box`` whose every leaf passes the kernel's leaf test for the instance's constants,
    cutting a failing box where the better half gains most (then the worse: a cut along a coordinate the
    bounds do not depend on gains nothing), or, when no cut gains, along the coordinate cut least; None
    beyond ``MAX_REFINED_LEAVES`` leaves or ``MAX_FACE_DEPTH`` cuts."""
    if _passes(partial(composite.bounds_leaf, st, "bounds", box, "cover")):
        count[0] += 1
        return "bounds" if count[0] <= MAX_REFINED_LEAVES else None
    if depth >= MAX_FACE_DEPTH:
        return None
    region, here = st.box(), _slack(st, box)
    best, chosen = (-math.inf, -math.inf), None
    for d, (lo, hi) in enumerate(box):
        if nb.sign(nb.sub(hi, lo)) != 1:
            continue
        halves = _halves(box, d)
        slacks = [_slack(st, h) for h in halves]
        score = (max(slacks), min(slacks))
        if score[0] <= here:  # no gain: the coordinate least cut so far, relative to the region
            score = (-math.inf, -float(nb.to_arb(nb.sub(region[d][1], region[d][0])).mid()) /
                     float(nb.to_arb(nb.sub(hi, lo)).mid()))
        if chosen is None or score > best:
            best, chosen = score, (d, halves)
    if chosen is None:
        return None
    d, (left, right) = chosen
    first = _adaptive_cover(st, left, count, depth + 1)
    second = None if first is None else _adaptive_cover(st, right, count, depth + 1)
    return None if second is None else [d, first, second]


def _widest_ball(st: composite.Instance, box: list[Any]) -> int:
    """The coordinate to cut a box along where R has a first-order model: the one whose generators in the
    models of R and U (:func:`~certify.kernel.composite.slope_models`, 2PR and U as the kernel bounds them)
    are the widest balls, which a cut shrinks most; else the box's widest side, relative to the region."""
    env = {**st.c.params(), **dict(zip(st.states, covers.balls(box), strict=True))}
    try:
        with nb.working_precision():
            (_, rs, _), (_, us, _) = composite.slope_models(st, env)
        p2 = arb_mat(st.d["P"]) * 2
        spread = [_radius(p2 * r) + _radius(u) for r, u in zip(rs, us, strict=True)]
    except (Undecidable, DomainError):
        spread = []
    if spread and max(spread) > 0:
        return spread.index(max(spread))
    region = st.box()
    return max(range(len(box)), key=lambda d: float(nb.to_arb(
        nb.div(nb.sub(box[d][1], box[d][0]), nb.sub(region[d][1], region[d][0]))).mid()))


def _radius(m: arb_mat) -> float:
    """The Frobenius norm of the radii of a ball matrix."""
    return math.sqrt(sum(float(x.rad()) ** 2 for x in m.entries()))


def _model_cover(st: composite.Instance, box: list[Any], count: list[int], known: dict[tuple[Any, ...], Any],
                 depth: int = 0) -> Any:
    """A cover of ``box`` whose every leaf passes the kernel's leaf test for the instance's constants,
    cutting a failing box along :func:`_widest_ball`; None beyond ``MAX_MODEL_BOXES`` boxes tried or
    ``MAX_FACE_DEPTH`` cuts. The leaf matrices of the leaves are kept in ``known`` (:func:`_box_key`)."""
    count[0] += 1
    if count[0] > MAX_MODEL_BOXES:
        return None
    try:
        with nb.working_precision():
            mats = composite.leaf_matrices(st, box)
            composite.bounds_hold(st.d["constants"], mats, "")
        known[_box_key(box)] = mats
        return "bounds"
    except (Outcome, Undecidable, DomainError):
        pass
    if depth >= MAX_FACE_DEPTH:
        return None
    d = _widest_ball(st, box)
    left, right = _halves(box, d)
    first = _model_cover(st, left, count, known, depth + 1)
    second = None if first is None else _model_cover(st, right, count, known, depth + 1)
    return None if second is None else [d, first, second]


def _refined(cert: dict[str, Any], canonical: sc.System, st: composite.Instance, weight: Any,
             targets: Sequence[tuple[float, dict[str, Fraction]]], cover: Callable[..., Any]
             ) -> tuple[composite.Instance, float] | None:
    """The first of the ``targets`` (label, constants; each clipped to be no worse than the instance's)
    that closes on a ``cover`` of the region (:func:`_adaptive_cover`, :func:`_model_cover`), and its label;
    None when none does (the instantiation is then as it was)."""
    inst = cert["instantiation"]
    before = {key: inst[key] for key in ("constants", "weight", "cover")}
    current = {c: Fraction(str(v)) for c, v in st.d["constants"].items()}
    for label, target in targets:
        k = {c: max(v, current[c]) if c.startswith("alpha") else min(v, current[c])
             for c, v in target.items()}
        if k == current:
            break
        d = k["beta1"] / (k["beta1"] + k["beta2"]) if weight is None else Fraction(str(weight))
        inst.update(constants={c: rational_string(v) for c, v in k.items()}, weight=rational_string(d),
                    cover="bounds")
        trial = read_back(composite.instantiate, cert, canonical)
        tree = cover(trial, trial.box(), [0])
        if tree is not None:
            inst.update(cover=tree)
            return read_back(composite.instantiate, cert, canonical), label
    inst.update(before)
    return None


def _tightened(cert: dict[str, Any], canonical: sc.System, st: composite.Instance, sampled: dict[str, float],
               weight: Any, known: dict[tuple[Any, ...], Any]) -> composite.Instance:
    """Each constant bisected on rationals from the proved value towards the sampled one (the α's up, the
    β's and γ down) while the kernel's bound (:func:`~certify.kernel.composite.bounds_hold`) holds on every
    leaf of the instance's cover, the leaf matrices computed once (or taken from ``known``, by
    :func:`_box_key`: they do not depend on the constants); then the weight d = β1/(β1 + β2)."""
    boxes: list[Any] = []
    covers.walk(st.d["cover"], "cover", st.box(), ("bounds",), lambda label, box, path: boxes.append(box))
    with nb.working_precision():
        mats = [known.get(_box_key(box)) or composite.leaf_matrices(st, box) for box in boxes]
    k = dict(st.d["constants"])

    def holds(key: str, value: Fraction) -> bool:
        trial = {**k, key: fmpq(value.numerator, value.denominator)}
        return all(_passes(partial(composite.bounds_hold, trial, m, "", (key,))) for m in mats)

    for key in composite.CONSTANTS:
        up = not key.startswith("alpha")  # the side a constant is rounded to
        good, goal = float(Fraction(int(k[key].p), int(k[key].q))), sampled[key]
        for _ in range(CONSTANT_HALVINGS):
            mid = rounded((good + goal) / 2, up=up)
            if float(mid) == good or (up and mid <= 0):
                break
            if holds(key, mid):
                good, k[key] = float(mid), fmpq(mid.numerator, mid.denominator)
            else:
                goal = float(mid)
    inst = cert["instantiation"]
    values = {c: Fraction(int(v.p), int(v.q)) for c, v in k.items()}
    d = values["beta1"] / (values["beta1"] + values["beta2"]) if weight is None else Fraction(str(weight))
    inst.update(constants={c: rational_string(v) for c, v in values.items()}, weight=rational_string(d))
    return read_back(composite.instantiate, cert, canonical)


def _leaf_count(tree: Any) -> int:
    return 1 if isinstance(tree, str) else _leaf_count(tree[1]) + _leaf_count(tree[2])


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``singular_perturbation_lyapunov`` certificate at the requested equilibrium on a region."""
    if request.at is None:
        raise request_error(request, "'singular_perturbation_lyapunov' needs 'at EQUILIBRIUM'")
    region = requested_region(system, request)
    region_name = region.name
    states = list(system.states)
    fast_names = {s.name for s in system.fast}
    x = [s for s in states if s.name not in fast_names]
    z = [s for s in states if s.name in fast_names]
    values = system.parameter_values()
    f_all = closed_loop(system, request)
    f = sympy.Matrix([f_all[states.index(s)] for s in x + z])
    star = equilibrium_state(system, request)
    declared = _declared_manifold(request, z, values)
    error, estimates = request.options.get("error"), None
    if error is None and system.newton:
        q = sympy.Matrix([e for b in system.newton for e in b.residual]).xreplace(values)
        if all(b.estimates is not None for b in system.newton) and \
                [s for b in system.newton for s in b.states] == z:
            estimates = [s for b in system.newton for s in b.estimates]
    elif error is None and declared is not None:
        q = sympy.Matrix([zi - hi for zi, hi in zip(z, declared, strict=True)])
    elif error is None:
        raise request_error(request, "'singular_perturbation_lyapunov' needs error = … (0 on the slow "
                                     "manifold: z − h(x), or the residual a Newton flow solves), "
                                     "manifold = [h(x)] (then the error is z − h(x)), or a 'newton' block")
    else:
        q = sympy.Matrix(_vector(error, "error", request)).xreplace(values)
    if len(q) != len(z):
        raise request_error(request, f"the error has {len(q)} component(s), but there are {len(z)} fast "
                                     "states")
    reduced = request.options.get("reduced")
    red = None if reduced is None else sympy.Matrix(_vector(reduced, "reduced", request)).xreplace(values)
    if red is not None and len(red) != len(x):
        raise request_error(request, f"reduced has {len(red)} component(s), but there are {len(x)} slow "
                                     "states")
    p_shift = sympy.Matrix([xi - star[xi] for xi in x])
    p_mat = _quadratic_form(request, x, star, p_shift, values)
    weight = number(system, request, "weight")
    f_mat, r_mat, s_mat, manifold = factors(f, x, z, star, q, red, estimates, declared)
    mean_value = r_mat == "mean_value"
    canonical = sc.read_system(system.canonical())

    def text(m: Any) -> Any:
        if isinstance(m, str):
            return m
        return [[to_kernel(m[i, j]) for j in range(m.cols)] for i in range(m.rows)]

    inst: dict[str, Any] = {
        "equilibrium": request.at, "region": region_name, "error": [to_kernel(e) for e in q],
        "manifold": None if manifold is None else [to_kernel(e) for e in manifold],
        "P": [[rational_string(e) for e in row] for row in p_mat.tolist()],
        "F": text(f_mat), "R": text(r_mat), "S": text(s_mat)}
    cert = {"id": certificate_id(request), "kind": "singular_perturbation_lyapunov", "name": request.name,
            "theorem": THEOREM, "instantiation": inst, "claims": {},
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in composite.ORDER]}
    start = int(number(system, request, "bisections"))
    st, enclosed, margin, levels = _constants(cert, canonical, start, weight)
    points = _point_factors(f, x, z, q, values, f_mat, (r_mat, s_mat), manifold)
    box_f = [(float(sympy.N(region.bounds[s.name][0].xreplace(values))),
              float(sympy.N(region.bounds[s.name][1].xreplace(values)))) for s in x + z]
    sampled = _sampled(points, np.array(p_mat.evalf(), dtype=float), _samples(box_f))
    refined, current = None, {c: Fraction(str(v)) for c, v in st.d["constants"].items()}
    known: dict[tuple[Any, ...], Any] = {}  # the leaf matrices of the model's cover, by box
    if any(e.free_symbols & set(x) for e in f_mat):  # a nonlinear reduced system: tighten α1 and β2
        refined = _refined(cert, canonical, st, weight, [(tol, _widened(sampled, tol)) for tol in TOLERANCES],
                           _adaptive_cover)
    elif mean_value:  # R's first-order model: β1 and γ near the sampled ones, where the model is cut finer
        refined = _refined(cert, canonical, st, weight, [
            (goal, {**current, **{c: rounded(sampled[c] * goal, up=True) for c in ("beta1", "gamma")}})
            for goal in MODEL_GOALS], partial(_model_cover, known=known))
    if refined is not None:
        st = refined[0]
    st = _tightened(cert, canonical, st, sampled, weight, known)
    d = Fraction(inst["weight"])
    nu = (1 - d) * (p_shift.T * p_mat * p_shift)[0, 0] + d * sum(e**2 for e in q)
    sampled_level = _sampled_level(st, states, nu)
    level, faces = _level(st, sampled_level)
    inst.update(level=rational_string(level), faces=faces)
    exact = composite.bounds_of(read_back(composite.instantiate, cert, canonical))
    claims = {k: inst["constants"][k] for k in composite.CONSTANTS}
    claims.update({k: str(exact[k]) for k in ("p_star", "eps_star", "eps_d")}, weight=inst["weight"],
                  level=inst["level"])
    cert["claims"] = claims
    evidence = {"sampled_constants": sampled, "sampled_level": sampled_level, "enclosed_constants": enclosed,
                "partition_boxes": 2**levels if refined is None else _leaf_count(inst["cover"]),
                "margin": margin, "mode": "mean_value" if mean_value else "identity"}
    if refined is not None:
        evidence["refined"] = {"goal" if mean_value else "tolerance": refined[1], "uniform_boxes": 2**levels}
    ratios = {k: float(Fraction(inst["constants"][k])) / sampled[k]
              for k in composite.CONSTANTS if sampled[k] > 0}
    evidence["certified_over_sampled"] = {"level": float(level) / sampled_level, **ratios}
    eps_d = Fraction(int(exact["eps_d"].p), int(exact["eps_d"].q))
    certified = CertifiedSet(V=nu, equilibrium=star, claim="sublevel",
                             level=sympy.Rational(level.numerator, level.denominator),
                             epsilon=sympy.Rational(eps_d.numerator, eps_d.denominator) / 2)
    return Generated(cert, evidence, certified)


def _point_factors(f: sympy.Matrix, x: list[sympy.Symbol], z: list[sympy.Symbol], q: sympy.Matrix,
                   values: dict[Any, Any], f_mat: sympy.Matrix, rs: tuple[Any, Any],
                   manifold: list[sympy.Expr] | None) -> list[Any]:
    """F, R, S and ∇_x q as functions of a point, for the sampled evidence: R and S in mean-value mode
    are their pointwise values ∇_z f·(∇_z q)⁻¹ and ∇_z q·∇_z g·(∇_z q)⁻¹ (numerically, per point)."""
    def numeric(m: sympy.Matrix) -> Any:
        return sympy.lambdify(x + z, m.xreplace(values), "numpy")

    n = len(x)
    jq, dz, gz = (numeric(m) for m in (q.jacobian(z), f[:n, :].jacobian(z), f[n:, :].jacobian(z)))

    def at(h: Any, *pt: float) -> np.ndarray:
        return np.atleast_2d(np.array(h(*pt), dtype=float))

    def r_at(*pt: float) -> np.ndarray:
        return at(dz, *pt) @ np.linalg.inv(at(jq, *pt))

    def s_at(*pt: float) -> np.ndarray:
        return at(jq, *pt) @ at(gz, *pt) @ np.linalg.inv(at(jq, *pt))

    r_mat, s_mat = rs
    to_h = {} if manifold is None else dict(zip(z, manifold, strict=True))
    return [numeric(f_mat.xreplace(to_h)), r_at if isinstance(r_mat, str) else numeric(r_mat),
            s_at if isinstance(s_mat, str) else numeric(s_mat), numeric(q.jacobian(x))]


def _declared_manifold(request: CertificateRequest, z: list[sympy.Symbol], values: dict[Any, Any]
                       ) -> list[sympy.Expr] | None:
    """The option manifold = [h_1, …] (z = h(x), parameters substituted), or None; the request table
    (:mod:`certify.dsl.requests`) has checked that it has one expression of the slow states and parameters
    per fast state, and that g(x, h(x)) vanishes where it tried."""
    value = request.options.get("manifold")
    if value is None:
        return None
    h = [e.xreplace(values) for e in _vector(value, "manifold", request)]
    if len(h) != len(z):
        raise request_error(request, f"option manifold has {len(h)} component(s), but there are {len(z)} "
                                     "fast state(s)", "manifold")
    return h


def _quadratic_form(request: CertificateRequest, x: list[sympy.Symbol], star: dict[sympy.Symbol, Any],
                    p_shift: sympy.Matrix, values: dict[Any, Any]) -> sympy.Matrix:
    """P of the option V = (x − x*)ᵀP(x − x*) (default I)."""
    v_opt = request.options.get("V")
    if v_opt is None:
        return sympy.eye(len(x))
    v = sympy.expand(sympy.sympify(v_opt).xreplace(values))
    p_mat = sympy.hessian(v, x).xreplace({xi: star[xi] for xi in x}) / 2
    if sympy.expand(v - (p_shift.T * p_mat * p_shift)[0, 0]) != 0 or not all(e.is_Rational for e in p_mat):
        raise request_error(request, "V must be a quadratic form (x − x*)ᵀP(x − x*) in the slow states with "
                                     "rational P")
    return p_mat
