"""Nonlinear singular-perturbation certificates (``singular_perturbation_lyapunov``): the composite
Lyapunov function ν = (1 − d)V + d|q|² of Theorem 2 of seed 001 (Khalil, Theorem 11.3).

The generator finds, with sympy, the exact factors the kernel re-checks as identities — f ≡ F·p + R·q and
∇_z q·g ≡ S·q, p = x − x* — then estimates the five constants by sampling the region in floating point
(evidence, as the seed's local nonlinear programming was), widens them by a small margin and bisects the
region until the kernel's own leaf test (:func:`certify.kernel.composite.bounds_leaf`) accepts every box;
a rejected box widens the constants and starts again. The level c is the sampled minimum of ν over the
region's faces, shrunk until covers of the faces close (:func:`certify.kernel.composite.face_leaf`).
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from functools import partial
from typing import Any

import numpy as np
import sympy
from flint import fmpq

from certify.dsl import CertificateRequest, System, to_kernel
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import closed_loop, equilibrium_state, option, request_error
from certify.generators.exact import rational_string
from certify.kernel import composite
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.obligations import Outcome
from certify.kernel.statements import COMPOSITE
from certify.simulate import CertifiedSet

THEOREM = {
    "name": COMPOSITE,
    "citation": "If, on a box B, the reduced system, the boundary layer and their interconnection satisfy "
    "∇V·f ≤ −α1ψ² + β1ψφ, ∇_z W·g ≤ −α2φ² and ∇_x W·f ≤ γφ² + β2ψφ, then for 0 < d < 1 the composite "
    "function ν = (1 − d)V + dW decreases along ẋ = f, εż = g for every ε < ε_d = α1α2/(α1γ + "
    "((1 − d)β1 + dβ2)²/(4d(1 − d))), largest (ε*) at d = β1/(β1 + β2) (A. Saberi, H. K. Khalil, IEEE "
    "TAC 29(6), 1984; H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 11.3; seed 001, Theorem 2); here "
    "ψ = |x − x*|, φ = |q|, W = |q|², and the constants are proved box by box by interval arithmetic",
}
OPTIONS = frozenset({"region", "V", "error", "reduced", "weight"})
#: Relative margins tried in turn on the sampled constants (0: the samples rounded outwards).
MARGINS = (0.0, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)
MAX_DEPTH, MAX_LEAVES = 24, 4000
DIGITS = 6


def _vector(value: object, what: str, request: CertificateRequest) -> list[sympy.Expr]:
    if isinstance(value, sympy.MatrixBase):
        return list(value)
    if isinstance(value, sympy.Basic):
        return [value]
    raise request_error(request, f"option {what} must be an expression or a vector [e1, e2, …]")


def _rational(x: float, up: bool) -> Fraction:
    """A rational with ``DIGITS`` significant digits, rounded up or down."""
    if x == 0:
        return Fraction(0)
    scale = Fraction(10) ** (DIGITS - 1 - math.floor(math.log10(abs(x))))
    y = Fraction(x) * scale
    return Fraction(math.ceil(y) if up else math.floor(y)) / scale


def _integral_jacobian(f: sympy.Matrix, variables: list[sympy.Symbol], base: dict[sympy.Symbol, sympy.Expr]
                       ) -> sympy.Matrix:
    """∫₀¹ ∂f/∂v (base + s(v − base)) ds: f(v) − f(base) = M·(v − base) exactly (polynomial f)."""
    s = sympy.Dummy("s")
    jac = f.jacobian(variables)
    point = {v: base[v] + s * (v - base[v]) for v in variables}
    return jac.applyfunc(lambda e: sympy.expand(sympy.integrate(sympy.expand(e.xreplace(point)), (s, 0, 1))))


def factors(f: sympy.Matrix, x: list[sympy.Symbol], z: list[sympy.Symbol], xstar: dict[sympy.Symbol, Any],
            q: sympy.Matrix, reduced: sympy.Matrix | None) -> tuple[sympy.Matrix, sympy.Matrix, sympy.Matrix]:
    """F, R, S with f_x ≡ F·(x − x*) + R·q and ∇_z q·g ≡ S·q (g = f_z), or GenerationFailed."""
    n, m = len(x), len(z)
    fx, g = f[:n, :], f[n:, :]
    jz = q.jacobian(z)
    jg = (jz * g).applyfunc(sympy.cancel)
    if all(sympy.cancel(e) == 0 for e in jg + q):
        s_mat = -sympy.eye(m)
    elif m == 1:
        s_mat = sympy.Matrix([[sympy.cancel(jg[0] / q[0])]])
    else:
        h = {zi: zi - qi for zi, qi in zip(z, q, strict=True)}
        if jz != sympy.eye(m) or any(e.has(*z) for e in h.values()):
            raise GenerationFailed("no exact factor S with ∇_z q·g ≡ S·q: for several fast states the error "
                                   "must be z − h(x) or the residual of a Newton flow")
        s_mat = _integral_jacobian(g, z, h)
    explicit = jz == sympy.eye(m) and not any((zi - qi).has(*z) for zi, qi in zip(z, q, strict=True))
    if reduced is None and explicit:
        reduced = fx.xreplace({zi: zi - qi for zi, qi in zip(z, q, strict=True)})
    elif reduced is None:  # f − ∇_z f·(∇_z q)⁻¹·q, when it does not depend on z (a residual of f − f_r)
        guess = (fx - fx.jacobian(z) * jz.inv() * q).applyfunc(sympy.cancel)
        if any(e.has(*z) for e in guess):
            raise GenerationFailed("the reduced system is needed: give 'reduced = …' (ẋ on the slow "
                                   "manifold)")
        reduced = guess
    if m == 1:
        r_mat = (fx - reduced).applyfunc(lambda e: sympy.cancel(e / q[0]))
    elif explicit:
        r_mat = _integral_jacobian(fx, z, {zi: zi - qi for zi, qi in zip(z, q, strict=True)})
    else:
        raise GenerationFailed("no exact factor R with f − f_r ≡ R·q for a vector residual")
    if n == 1:
        f_mat = sympy.Matrix([[sympy.cancel(reduced[0] / (x[0] - xstar[x[0]]))]])
    else:
        f_mat = _integral_jacobian(reduced, x, xstar)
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
    random = lows + rng.random((count, dims)) * widths
    return np.vstack([grid, random])


def _estimates(fn: Any, rn: Any, sn: Any, jn: Any, p: np.ndarray, points: np.ndarray) -> dict[str, float]:
    """The five constants over the sample points (floating point, evidence)."""
    a1, b1, a2, b2, g = math.inf, 0.0, math.inf, 0.0, -math.inf
    for pt in points:
        fm, rm, sm, jq = (np.atleast_2d(np.array(h(*pt), dtype=float)) for h in (fn, rn, sn, jn))
        pf = p @ fm
        a1 = min(a1, float(np.linalg.eigvalsh(-(pf + pf.T)).min()))
        b1 = max(b1, float(np.linalg.norm(2 * p @ rm, 2)))
        a2 = min(a2, float(np.linalg.eigvalsh(-(sm + sm.T)).min()))
        b2 = max(b2, float(np.linalg.norm(2 * jq @ fm, 2)))
        u = jq @ rm
        g = max(g, float(np.linalg.eigvalsh(u + u.T).max()))
    return {"alpha1": a1, "alpha2": a2, "beta1": b1, "beta2": b2, "gamma": max(g, 0.0)}


def _widened(est: dict[str, float], margin: float) -> dict[str, Fraction]:
    out = {}
    for k, v in est.items():
        if k.startswith("alpha"):
            out[k] = _rational(v * (1 - margin), up=False)
        else:
            out[k] = _rational(max(v, 1e-9) * (1 + margin), up=True)
    return out


def _cover(test: Any, box: list[tuple[Any, Any]], widths: list[float], depth: int = 0,
           count: list[int] | None = None) -> Any:
    """A bisection tree over ``box`` whose leaves ``test`` accepts ("ok"), None when it gives up, or raises
    Outcome (rejected) when a box fails outright."""
    count = [0] if count is None else count
    verdict = test(box)
    if verdict:
        count[0] += 1
        return "leaf" if count[0] <= MAX_LEAVES else None
    if depth >= MAX_DEPTH:
        return None
    rel = [float(nb.to_arb(nb.sub(hi, lo)).mid()) / w if w > 0 else 0.0
           for (lo, hi), w in zip(box, widths, strict=True)]
    d = max(range(len(box)), key=lambda i: rel[i])
    if rel[d] == 0:
        return None
    lo, hi = box[d]
    mid = nb.div(nb.add(lo, hi), fmpq(2))
    left = _cover(test, box[:d] + [(lo, mid)] + box[d + 1:], widths, depth + 1, count)
    if left is None:
        return None
    right = _cover(test, box[:d] + [(mid, hi)] + box[d + 1:], widths, depth + 1, count)
    return None if right is None else [d, left, right]


def _labelled(tree: Any, label: str) -> Any:
    return label if isinstance(tree, str) else [tree[0], _labelled(tree[1], label), _labelled(tree[2], label)]


def _accepts(leaf: Any) -> Any:
    def test(box: list[tuple[Any, Any]]) -> bool:
        try:
            with nb.working_precision():
                leaf(box)
            return True
        except Outcome as o:
            if o.verdict == "rejected":
                raise
            return False
        except (Undecidable, DomainError):
            return False
    return test


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``singular_perturbation_lyapunov`` certificate at the requested equilibrium on a region."""
    if request.at is None:
        raise request_error(request, "'singular_perturbation_lyapunov' needs 'at EQUILIBRIUM'")
    region_name = option(request, "region", None)
    if not isinstance(region_name, str) or region_name not in system.regions:
        raise request_error(request, "'singular_perturbation_lyapunov' needs region = \"NAME\" of a declared "
                                     "region bounding every state")
    states = list(system.states)
    fast_names = {s.name for s in system.fast}
    x = [s for s in states if s.name not in fast_names]
    z = [s for s in states if s.name in fast_names]
    values = system.parameter_values()
    f_all = closed_loop(system, request)
    order = [states.index(s) for s in states if s.name not in fast_names] + \
        [states.index(s) for s in states if s.name in fast_names]
    f = sympy.Matrix([f_all[i] for i in order])
    star = equilibrium_state(system, request)
    error = request.options.get("error")
    newton = list(system.newton)
    if error is None and newton:
        q = sympy.Matrix([e for b in newton for e in b.residual]).xreplace(values)
    elif error is None:
        raise request_error(request, "'singular_perturbation_lyapunov' needs error = … (0 on the slow "
                                     "manifold: z − h(x), or the residual a Newton flow solves), or a "
                                     "'newton' block")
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
    v_opt = request.options.get("V")
    p_shift = sympy.Matrix([xi - star[xi] for xi in x])
    if v_opt is None:
        p_mat = sympy.eye(len(x))
    else:
        v = sympy.expand(sympy.sympify(v_opt).xreplace(values))
        p_mat = sympy.hessian(v, x).xreplace({xi: star[xi] for xi in x}) / 2
        quadratic = sympy.expand(v - (p_shift.T * p_mat * p_shift)[0, 0]) == 0
        if not quadratic or not all(e.is_Rational for e in p_mat):
            raise request_error(request, "V must be a quadratic form (x − x*)ᵀP(x − x*) in the slow states "
                                         "with rational P")
    weight = request.options.get("weight")
    if weight is not None and not (isinstance(weight, sympy.Rational) and 0 < weight < 1):
        raise request_error(request, "option weight must be a rational number d with 0 < d < 1 (the weight "
                                     "of W in ν = (1 − d)V + dW; default p*, which makes ε_d = ε*)")
    f_mat, r_mat, s_mat = factors(f, x, z, star, q, red)
    canonical = sc.read_system(system.canonical())
    kernel_order = list(canonical.states)
    region = system.regions[region_name]
    missing = [s.name for s in states if s.name not in region.bounds]
    if missing:
        raise request_error(request, f"region '{region_name}' must bound every state (missing: "
                                     f"{', '.join(missing)})")

    def text(m: sympy.Matrix) -> list[list[str]]:
        return [[to_kernel(m[i, j]) for j in range(m.cols)] for i in range(m.rows)]

    inst: dict[str, Any] = {
        "equilibrium": request.at, "region": region_name, "error": [to_kernel(e) for e in q],
        "P": [[rational_string(e) for e in row] for row in p_mat.tolist()],
        "F": text(f_mat), "R": text(r_mat), "S": text(s_mat)}
    lam = [sympy.lambdify(x + z, m.xreplace(values), "numpy") for m in (f_mat, r_mat, s_mat, q.jacobian(x))]
    bounds_f = [(float(sympy.N(region.bounds[s.name][0].xreplace(values))),
                 float(sympy.N(region.bounds[s.name][1].xreplace(values)))) for s in states]
    box_f = [bounds_f[i] for i in order]
    est = _estimates(*lam, np.array(p_mat.evalf(), dtype=float), _samples(box_f))
    if est["alpha1"] <= 0 or est["alpha2"] <= 0:
        raise GenerationFailed(f"on region '{region_name}' α1 ≈ {est['alpha1']:.4g} and α2 ≈ "
                               f"{est['alpha2']:.4g} (sampled): both must be > 0 for the theorem")
    cert = {"id": certificate_id(request), "kind": "singular_perturbation_lyapunov", "name": request.name,
            "theorem": THEOREM, "instantiation": inst, "claims": {},
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in composite.ORDER]}
    st, cover = None, None
    for margin in MARGINS:
        constants = _widened(est, margin)
        p_star = constants["beta1"] / (constants["beta1"] + constants["beta2"])
        inst.update(constants={k: rational_string(v) for k, v in constants.items()},
                    weight=rational_string(p_star if weight is None else weight), level="1",
                    cover="bounds", faces=["above"] * (2 * len(states)))
        st = _state(cert, canonical)
        box = st.box()
        widths = [float(nb.to_arb(nb.sub(hi, lo)).mid()) for lo, hi in box]
        leaf = partial(composite.bounds_leaf, st, "bounds", path="cover")
        try:
            cover = _cover(_accepts(lambda b, leaf=leaf: leaf(b)), box, widths)
        except Outcome:
            cover = None
        if cover is not None:
            break
    if cover is None or st is None:
        raise GenerationFailed(f"the constants could not be proved on region '{region_name}' by a cover of "
                               f"≤ {MAX_LEAVES} boxes, depth ≤ {MAX_DEPTH}")
    inst["cover"] = _labelled(cover, "bounds")
    d = Fraction(inst["weight"])
    nu = (1 - d) * (p_shift.T * p_mat * p_shift)[0, 0] + d * sum(e**2 for e in q)
    level, faces = _level(st, states, box, nu)
    inst.update(level=rational_string(level), faces=faces)
    st = _state(cert, canonical)
    exact = composite.bounds_of(st)
    claims = {k: inst["constants"][k] for k in composite.CONSTANTS}
    claims.update({k: str(exact[k]) for k in ("p_star", "eps_star", "eps_d")},
                  weight=inst["weight"], level=inst["level"])
    cert["claims"] = claims
    eps_d = Fraction(int(exact["eps_d"].p), int(exact["eps_d"].q))
    evidence = {"sampled_constants": est, "leaves": _count(inst["cover"]), "margin": margin,
                "kernel_state_order": kernel_order}
    certified = CertifiedSet(V=nu, equilibrium=star, claim="sublevel",
                             level=sympy.Rational(level.numerator, level.denominator),
                             epsilon=sympy.Rational(eps_d.numerator, eps_d.denominator) / 2)
    return Generated(cert, evidence, certified)


def _state(cert: dict[str, Any], canonical: sc.System) -> composite.Instance:
    """The kernel's reading of the certificate (its leaf checks are the generator's tests)."""
    try:
        return composite.instantiate(cert, canonical, "certificate")
    except FormatError as e:
        raise GenerationFailed(f"the certificate does not read back: {e}") from None


def _level(st: composite.Instance, states: list[Any], box: list[tuple[Any, Any]], nu: sympy.Expr
           ) -> tuple[Fraction, list[Any]]:
    """The level c (sampled minimum of ν on the faces, shrunk until the face covers close)."""
    nu_f = sympy.lambdify(list(states), nu, "numpy")
    fbox = [(float(nb.to_arb(lo).mid()), float(nb.to_arb(hi).mid())) for lo, hi in box]
    lowest = math.inf
    for i in range(2 * len(box)):
        s, end = divmod(i, 2)
        face = [(fbox[s][end], fbox[s][end]) if j == s else fbox[j] for j in range(len(box))]
        pts = _samples(face, 2000)
        lowest = min(lowest, float(np.min(nu_f(*pts.T))))
    level = _rational(lowest * (1 - 1e-3), up=False)
    widths = [float(nb.to_arb(nb.sub(hi, lo)).mid()) for lo, hi in box]
    for _ in range(8):
        st.d["level"] = fmpq(level.numerator, level.denominator)
        faces = []
        for i in range(2 * len(box)):
            s, end = divmod(i, 2)
            fixed = box[s][end]
            face = box[:s] + [(fixed, fixed)] + box[s + 1:]
            try:
                tree = _cover(_accepts(lambda b: composite.face_leaf(st, "above", b, "faces")), face, widths)
            except Outcome:
                tree = None
            if tree is None:
                break
            faces.append(_labelled(tree, "above"))
        if len(faces) == 2 * len(box):
            return level, faces
        level = _rational(float(level) * 0.8, up=False)
    raise GenerationFailed("no level c with ν > c on every face of the region could be proved")


def _count(tree: Any) -> int:
    return 1 if isinstance(tree, str) else _count(tree[1]) + _count(tree[2])

