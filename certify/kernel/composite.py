"""Nonlinear singular-perturbation certificates (docs/formats.md, ``singular_perturbation_lyapunov``):
the composite Lyapunov function of Saberi and Khalil (Khalil, *Nonlinear Systems*, Theorem 11.3; seed 001,
Theorem 2), with constants checked over a box and the ε bounds computed exactly from them.

Slow states x, fast states z: ẋ = f(x, z), ε ż = g(x, z), inputs replaced by their feedback laws. The
certificate names an error q(x, z) (M expressions, 0 on the slow manifold: z − h(x), or the residual h of
a Newton flow), V = pᵀPp with p = x − x*, W = |q|², and matrices of expressions F, R, S with, as exact
identities of rational-trigonometric functions,

    f ≡ F·p + R·q        (slow identity)        ∇_z q · g ≡ S·q        (fast identity).

For trigonometric models, where no exact factor exists, R or S may be ``"mean_value"``: the certificate
then declares the slow manifold z = h(x) (``manifold``, with q(x, h(x)) ≡ 0 exactly), the identities
become f(x, h(x)) ≡ F·p and g(x, h(x)) ≡ 0 (z replaced by h), and on a leaf box X × Z the mean-value
theorem gives q = Q̄·(z − h), f(x, z) − f(x, h(x)) = D̄·(z − h) and g = Ḡ·(z − h), with Q̄, D̄, Ḡ in the
enclosures of ∇_z q, ∇_z f, ∇_z g over X × hull(Z ∪ h(X)); so R = D̄·Q̄⁻¹ and S = ∇_z q·Ḡ·Q̄⁻¹ are
enclosed by ball arithmetic (Q̄ regular on the box, or the box is undecided). F·p ≡ f(x, h(x)) may then
have no F defined at x* (F = 1 − 2·sin(x)/x): on a box holding x* where F is not defined, F is enclosed
by ∇_x f(x, h(x)) over the box instead (mean value along the segment from x*, with f(x*, h(x*)) = 0).
D̄ and Q̄ multiplied as if independent lose what ∇_z f and ∇_z q share (for the arm, both turn with θ1), so
unless D̄·Q̄⁻¹ is exact R is enclosed by a first-order model instead (:func:`slope_models`): the means D, Q
of ∇_z f, ∇_z q along the segment from h(x) to z give R = D·Q⁻¹ exactly, and R ∈ A₀ + Σⱼ tⱼAⱼ + Rem on the
box for some t ∈ [−1, 1]^J (the box's coordinates, scaled), by the mean-value theorem with second
derivatives (:func:`covers.derivative`), with Q⁻¹ and the products D·Q⁻¹ and U = ∇_x q·R carried in the
same form, their second-order terms bounded pair by pair (:func:`_model_product`); the norm of 2PR is convex
in R and the largest eigenvalue of U + Uᵀ in U, so their bounds below are checked at the vertices of the
models of R and U (:func:`_vertices`).

Then ∇V·f = pᵀ(PF + FᵀP)p + 2pᵀPRq, ∇_z W·g = qᵀ(S + Sᵀ)q and ∇_x W·f = qᵀ(2∇_x q F)p + qᵀ(U + Uᵀ)q
with U = ∇_x q·R, so the theorem's conditions with ψ = |p| and φ = |q| follow from five matrix bounds that
a cover of the region B checks on every leaf box, in ball arithmetic (f and g evaluated there too, so B
holds no point of a singular manifold):

    −(PF + FᵀP) ⪰ α1·I,   ‖2PR‖ ≤ β1,   −(S + Sᵀ) ⪰ α2·I,   ‖2∇_x q·F‖ ≤ β2,   U + Uᵀ ⪯ γ·I.

For ν = (1 − d)V + dW and ε > 0 they give ν̇ ≤ −(ψ, φ)Λ(ψ, φ)ᵀ with Λ = [[(1 − d)α1, −k], [−k,
d(α2/ε − γ)]], k = ((1 − d)β1 + dβ2)/2, and Λ ≻ 0 exactly when ε < ε_d = α1α2/(α1γ + k²/(d(1 − d))); ε_d is
largest at d = p* = β1/(β1 + β2), where it is ε* = α1α2/(α1γ + β1β2). With ∇_z q(x*, ·) regular on the
box's z-range, q(x*, z) = 0 only at z*, so ν > 0 and ν̇ < 0 on B except at (x*, z*). On {ν ≤ c} the slow
states lie in E = {(1 − d)V ≤ c}; with E strictly inside B's x-range (exact bounds of the ellipsoid) and
ν > c where a fast state is at a bound of B and x in E's range (covers of those faces), the connected
component of {ν ≤ c} that holds (x*, z*) does not meet ∂B: it is compact, positively invariant and in the
region of attraction, for every ε in (0, ε_d). On a face z_k = b, with a declared manifold whose h_k is
affine, q = Q̄·(z − h) also bounds ν below by a quadratic in x alone, minimised exactly
(:func:`manifold_bound`): the fast coordinates then need no cuts.

A fast state the system declares an angle (``angle z``) must enter q and every rate through sin and cos of
integer multiples only (checked on the syntax, else ``constants`` is rejected): then q, f and g do not change
when z moves by a whole turn, and the mean-value step above runs from h(x) to the representative of z
nearest it, so a box may span the circle without the hull of Z ∪ h(X) spanning it too.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property, partial
from typing import Any

from flint import arb, arb_mat, fmpq, fmpq_mat

from certify.kernel import covers, domain, linalg
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo
from certify.kernel.closedloop import ClosedLoop, check_equilibrium, closed_loop, identity, time_scales
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate, jacobian_at
from certify.kernel.expr import Expr, Num, substitute
from certify.kernel.linalg import Matrix, charge_elimination, charge_product, matrices, scaled_identity
from certify.kernel.numbers import Value
from certify.kernel.obligations import Outcome, reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import COMPOSITE, equilibrium, fill, number

#: The parts of the segment from h(x) to z in the first-order model of R (:func:`slope_models`), and the
#: directions of its vertices (:func:`_vertices`).
PIECES, VERTICES = 2, 4
CONSTANTS = ("alpha1", "alpha2", "beta1", "beta2", "gamma")
KEYS = ("equilibrium", "region", "error", "manifold", "P", "F", "R", "S", "constants", "weight", "level",
        "cover", "faces")
CLAIMS = (*CONSTANTS, "p_star", "eps_star", "weight", "eps_d", "level")
ORDER = ("equilibrium", "error_vanishes", "P_positive_definite", "slow_identity", "fast_identity",
         "root_unique", "constants", "composite", "level_in_region")


def _derivatives(exprs: Sequence[Expr], variables: Sequence[str]) -> list[list[Expr]] | None:
    """The matrix of derivative expressions ∂eᵢ/∂vⱼ (:func:`covers.derivative`), or None."""
    try:
        return [[covers.derivative(e, v) or Num(0) for v in variables] for e in exprs]
    except Undecidable:
        return None


@dataclass
class Instance:
    """One certificate as read: the closed loop, slow/fast indices and the instantiation."""

    c: ClosedLoop
    slow: list[int]
    fast: list[int]
    d: dict[str, Any]

    @property
    def states(self) -> tuple[str, ...]:
        return self.c.system.states

    def names(self, indices: Sequence[int]) -> list[str]:
        return [self.states[i] for i in indices]

    def mean_value(self, key: str) -> bool:
        """Whether R or S is enclosed on each box rather than given."""
        return bool(self.d[key] == "mean_value")

    def on_manifold(self, e: Expr) -> Expr:
        """``e`` with each fast state z_k replaced by h_k(x) of the declared manifold."""
        return substitute(e, dict(zip(self.names(self.fast), self.d["manifold"], strict=True)))

    def factor(self) -> list[list[Expr]]:
        """F as expressions, on the manifold when R is enclosed."""
        rows: list[list[Expr]] = self.d["F"]
        return [[self.on_manifold(e) for e in row] for row in rows] if self.mean_value("R") else rows

    @cached_property
    def slopes(self) -> list[list[Expr]] | None:
        """∂e/∂z for e the slow rates, then q (rows), z the fast states (columns), as expressions; None when
        one has none (:func:`covers.derivative`)."""
        return _derivatives([self.c.f[j] for j in self.slow] + self.d["error"], self.names(self.fast))

    @cached_property
    def error_slopes(self) -> list[list[Expr]] | None:
        """∂q/∂x (rows: q, columns: the slow states) as expressions, or None (:func:`covers.derivative`)."""
        return _derivatives(self.d["error"], self.names(self.slow))

    @cached_property
    def algebra(self) -> Algebra:
        exprs = list(self.c.f) + self.d["error"] + [e for row in self.d["F"] for e in row]
        exprs += [e for k in "RS" if not self.mean_value(k) for row in self.d[k] for e in row]
        if self.d["manifold"] is not None:
            exprs = exprs + [self.on_manifold(e) for e in exprs]
        return Algebra(self.states, self.c.params(), exprs)

    def box(self) -> covers.Box:
        return covers.region_box(self.c.system, self.d["region"], self.states, self.c.params())


def _equilibrium(st: Instance) -> tuple[str, str]:
    method, detail = check_equilibrium(st.c)
    for x, v, (lo, hi) in zip(st.states, st.c.xstar(), st.box(), strict=True):
        covers.at_most(lo, v, f"lo ≤ {x}*")
        covers.at_most(v, hi, f"{x}* ≤ hi")
    return method, detail + f"; x* is in region '{st.d['region']}'"


def _error_vanishes(st: Instance) -> tuple[str, str]:
    env = st.c.env()
    values = [evaluate(e, env) for e in st.d["error"]]
    method = ob.vanish([f"q_{i + 1}" for i in range(len(values))], values, "x*")
    if st.d["manifold"] is None:
        return method, "q(x*, z*) = 0: the equilibrium is on the slow manifold"
    alg = st.algebra
    for k, e in enumerate(st.d["error"]):
        identity(alg, alg.convert(st.on_manifold(e)), f"q_{k + 1}(x, h(x)) ≡ 0")
    return method, "q(x*, z*) = 0, and q(x, h(x)) ≡ 0 on the declared manifold z = h(x) (exact)"


def _p_positive_definite(st: Instance) -> tuple[str, str]:
    return covers.positive_definite(st.d["P"], "P"), "exact LDLᵀ of P: every pivot > 0, so P ≻ 0"


def _combination(alg: Algebra, rows: list[list[Expr]], v: list[Quo]) -> list[Quo]:
    """M·v in the algebra, M given as expressions."""
    m = [[alg.convert(e) for e in row] for row in rows]
    return [alg.sum(alg.mul(a, b) for a, b in zip(row, v, strict=True)) for row in m]


def _slow_identity(st: Instance) -> tuple[str, str]:
    alg, xs = st.algebra, st.c.xstar()
    p = [alg.q(alg.x(j) - alg.const(xs[j])) for j in st.slow]
    fp = _combination(alg, st.factor(), p)
    if st.mean_value("R"):
        for i, j in enumerate(st.slow):
            residual = alg.add(alg.convert(st.on_manifold(st.c.f[j])), alg.neg(fp[i]))
            identity(alg, residual, f"f_{st.states[j]}(x, h(x)) ≡ (F·p)_{i + 1}")
        return "exact", ("f(x, h(x)) ≡ F·(x − x*) on the declared manifold, as rational-trigonometric "
                         "functions (exact normal forms)")
    q = [alg.convert(e) for e in st.d["error"]]
    rq = _combination(alg, st.d["R"], q)
    for i, j in enumerate(st.slow):
        residual = alg.add(alg.convert(st.c.f[j]), alg.neg(alg.add(fp[i], rq[i])))
        identity(alg, residual, f"f_{st.states[j]} ≡ (F·p + R·q)_{i + 1}")
    return "exact", "f ≡ F·(x − x*) + R·q as rational-trigonometric functions (exact normal forms)"


def _fast_identity(st: Instance) -> tuple[str, str]:
    alg = st.algebra
    q = [alg.convert(e) for e in st.d["error"]]
    if st.mean_value("S"):
        for j in st.fast:
            identity(alg, alg.convert(st.on_manifold(st.c.f[j])), f"g_{st.states[j]}(x, h(x)) ≡ 0")
        return "exact", "g(x, h(x)) ≡ 0 on the declared manifold (exact normal forms)"
    g = [alg.convert(st.c.f[j]) for j in st.fast]
    sq = _combination(alg, st.d["S"], q)
    for k, qk in enumerate(q):
        lhs = alg.sum(alg.mul(alg.derivative(qk, j), gj) for j, gj in zip(st.fast, g, strict=True))
        identity(alg, alg.add(lhs, alg.neg(sq[k])), f"(∇_z q·g)_{k + 1} ≡ (S·q)_{k + 1}")
    return "exact", "∇_z q·g ≡ S·q as rational-trigonometric functions (exact normal forms)"


def _root_unique(st: Instance) -> tuple[str, str]:
    balls, env = covers.balls(st.box()), st.c.env()
    env.update({st.states[j]: balls[j] for j in st.fast})
    jz = matrices(jacobian_at(st.d["error"], env, st.names(st.fast)))[0]
    charge_elimination(jz)
    det = jz.det()
    if nb.sign(det) == 0:
        raise reject("det ∇_z q(x*, z) = 0 on all of B_z")
    why = ("every mean-value Jacobian of q(x*, ·) on the box's z-range is regular, so q(x*, ·) vanishes only "
           "at z*")
    if nb.sign(det) is not None:
        return ob.method_of([det]), f"det ∇_z q(x*, z) ∈ {nb.show(det)} ≠ 0 for every z there: {why}"
    assert isinstance(jz, arb_mat)  # an exact determinant has a sign
    mid = arb_mat([[arb(jz[i, j].mid()) for j in range(jz.ncols())] for i in range(jz.nrows())])
    try:
        c = mid.inv()  # a preconditioner: ‖I − C·J‖∞ < 1 for every J in the balls makes every J regular
    except ZeroDivisionError:
        raise undecided(f"det ∇_z q(x*, B_z) ∈ {nb.show(det)} is not proved ≠ 0") from None
    charge_product(c, jz)
    e = arb_mat(scaled_identity(jz.nrows(), fmpq(1))) - c * jz
    norm = max(sum((abs(e[i, j]) for j in range(e.ncols())), arb(0)) for i in range(e.nrows()))
    if not norm < 1:
        raise undecided(f"det ∇_z q(x*, B_z) ∈ {nb.show(det)} is not proved ≠ 0, and ‖I − C·∇_z q‖∞ ∈ "
                        f"{nb.show(norm)} (C the inverse of the midpoint) is not proved < 1")
    return "rigorous", f"‖I − C·∇_z q(x*, B_z)‖∞ ∈ {nb.show(norm)} < 1 with C the midpoint's inverse: {why}"


def _same(a: Matrix, b: Matrix) -> tuple[Matrix, Matrix]:
    """Both exact, or both balls."""
    return (a, b) if isinstance(a, fmpq_mat) and isinstance(b, fmpq_mat) else (arb_mat(a), arb_mat(b))


def _product(a: Matrix, b: Matrix) -> Matrix:
    a, b = _same(a, b)
    charge_product(a, b)
    return a * b


def _inverse(m: Matrix) -> Matrix:
    """m⁻¹, exact, or holding the inverse of each matrix in the balls (Undecidable if one may be singular)."""
    charge_elimination(m)
    try:
        inverse: Matrix = m.inv()
    except ZeroDivisionError:
        if isinstance(m, fmpq_mat):
            raise reject("∇_z q is singular on a box") from None
        raise Undecidable("∇_z q may be singular on the box (its enclosure is not regular)") from None
    return inverse


def _sym(a: Matrix) -> Matrix:
    return a + a.transpose()


def _slow_factor(st: Instance, box: covers.Box, env: dict[str, Value]) -> Matrix:
    """F on the box; with R enclosed, on a box holding x* where F is not defined (F = 1 − 2·sin(x)/x), the
    enclosure of ∇_x f(x, h(x)) there instead (the module docstring: F is used only through F·p)."""
    try:
        return matrices([[evaluate(e, env) for e in row] for row in st.factor()])[0]
    except (Undecidable, DomainError):
        xs = st.c.xstar()
        if not st.mean_value("R") or any(nb.sign(nb.sub(xs[j], box[j][0])) not in (0, 1) or
                                         nb.sign(nb.sub(box[j][1], xs[j])) not in (0, 1) for j in st.slow):
            raise
    reduced = [st.on_manifold(st.c.f[j]) for j in st.slow]
    try:
        if any(nb.sign(evaluate(e, st.c.env())) != 0 for e in reduced):
            raise Undecidable("F is not defined on a box holding x*, and f(x*, h(x*)) is not proved 0")
        return matrices(jacobian_at(reduced, env, st.names(st.slow)))[0]
    except DomainError as e:  # a fallback that fails leaves the box undecided, as F did
        raise Undecidable(f"F is not defined on a box holding x*, nor ∇_x f(x, h(x)): {e}") from e


def _ends(st: Instance, env: dict[str, Value], circle: bool = True) -> dict[str, tuple[Value, Value]]:
    """h(X) and Z for each fast state of ``env``; with ``circle``, an angle's ball Z moved by a whole turn
    towards h(X) (:func:`covers.nearest_turn`), which q, f and g, 2π-periodic in it (:func:`_constants`), do
    not see: the mean-value steps below run along the circle."""
    ends = {}
    for z, h in zip(st.names(st.fast), st.d["manifold"], strict=True):
        hz = evaluate(h, env)
        ends[z] = hz, covers.nearest_turn(env[z], hz) if circle and z in st.c.system.angles else env[z]
    return ends


def _hull(st: Instance, env: dict[str, Value], circle: bool = True, pieces: int = 1, k: int = 0
          ) -> dict[str, Value]:
    """``env`` with each fast state's ball Z replaced by the points h(x) + s·(z − h(x)), s in the k-th of
    ``pieces`` equal parts of [0, 1] (:func:`_ends`): per coordinate the hull of (1 − s)·h(X) + s·Z at the
    part's two ends, which are linear in s (one part: X × hull(Z ∪ h(X)))."""
    hull = dict(env)
    for z, (hz, zz) in _ends(st, env, circle).items():
        lo, hi = (nb.add(nb.mul(1 - s, hz), nb.mul(s, zz)) for s in (fmpq(k, pieces), fmpq(k + 1, pieces)))
        hull[z] = nb.to_arb(lo).union(nb.to_arb(hi))
    return hull


def _mid(m: Matrix) -> arb_mat:
    """The midpoint matrix of ``m``, exact balls."""
    return arb_mat([[arb(nb.to_arb(m[i, j]).mid()) for j in range(m.ncols())] for i in range(m.nrows())])


def _rows(m: arb_mat, lo: int, hi: int) -> arb_mat:
    """Rows lo … hi − 1 of ``m``."""
    return arb_mat([[m[i, j] for j in range(m.ncols())] for i in range(lo, hi)])


#: A first-order matrix model: X ∈ x₀ + Σⱼ tⱼ·xⱼ + Rem for some t ∈ [−1, 1]^J (balls: for each point, some
#: member of each), t the box's coordinates scaled to [−1, 1] (:func:`_centre`).
Model = tuple[arb_mat, list[arb_mat], arb_mat]


def _span(gens: list[arb_mat], rest: arb_mat) -> arb_mat:
    """Rem + Σⱼ [±1]·xⱼ: a model's variation about x₀."""
    return sum((g * arb(0, 1) for g in gens), rest)


def _model_product(x: Model, y: Model) -> Model:
    """The model of X·Y: x₀y₀ + Σⱼ tⱼ(x₀yⱼ + xⱼy₀) + Rem, Rem ∋ x₀·Rem_y + Rem_x·Y + (X − x₀ − Rem_x)·Rem_y +
    Σⱼₖ tⱼtₖ·xⱼyₖ, the last pair by pair (tⱼ² ∈ [0, 1], tⱼtₖ ∈ [−1, 1] with xⱼyₖ + xₖyⱼ for j < k)."""
    (x0, xs, rx), (y0, ys, ry) = x, y
    rest = x0 * ry + rx * (y0 + _span(ys, ry)) + _span(xs, arb_mat(x0.nrows(), x0.ncols())) * ry
    for j, k in itertools.combinations_with_replacement(range(len(xs)), 2):
        rest += (xs[j] * ys[j] * arb(fmpq(1, 2), fmpq(1, 2)) if j == k else
                 (xs[j] * ys[k] + xs[k] * ys[j]) * arb(0, 1))
    return x0 * y0, [x0 * yj + xj * y0 for xj, yj in zip(xs, ys, strict=True)], rest


def _inverse_model(q0: arb_mat, qs: list[arb_mat], rest: arb_mat) -> Model:
    """The model of Q⁻¹ for Q ∈ (q₀, qs, rest) with q₀ exact: Q = q₀(I + K), K = q₀⁻¹(Q − q₀), so Q⁻¹ = q₀⁻¹ −
    K·q₀⁻¹ + K²(I + K)⁻¹·q₀⁻¹ (Undecidable where I + K may be singular)."""
    inv = arb_mat(_inverse(q0))
    k = (arb_mat(q0.nrows(), q0.ncols()), [inv * g for g in qs], inv * rest)
    square = _model_product(k, k)[2]  # K's centre is 0: K² is all remainder
    whole = _span(k[1], k[2])
    second = square * arb_mat(_inverse(arb_mat(scaled_identity(q0.nrows(), fmpq(1))) + whole)) * inv
    return inv, [-inv * g * inv for g in qs], second - inv * rest * inv


def slope_models(st: Instance, env: dict[str, Value]) -> tuple[Model, Model]:
    """First-order models of R and of U = ∇_x q·R on the box B (midpoint m, half-widths r, tⱼ = (yⱼ −
    mⱼ)/rⱼ, y = (x, z)), for R = D·Q⁻¹ where D, Q are the means over s ∈ [0, 1] of ∇_z f, ∇_z q at (x, γ),
    γ = h(x) + s·(z − h(x)), so that f(x, z) − f(x, h) = D·(z − h) and q = Q·(z − h).

    For any Rₘ (here the value at m), R = Rₘ + E·Q⁻¹ with E = D − Rₘ·Q, the mean over s of Φ = L·∇_z(f; q),
    L = [I, −Rₘ]. By the mean-value theorem E(y) = E(m) + Σⱼ ∂ⱼE(ξ)·(yⱼ − mⱼ); with N = ``PIECES`` parts Sₖ
    of [0, 1] (centres sₖ), H the enclosures of ∂ᵥ(L·∇_z(f; q)) on X × γ(B, Sₖ) (forward mode on
    :func:`covers.derivative`) and the chain rule (∂ₓγ = (1 − s)·∇h, ∂_zγ = s, ∂ₛγ = z − h), the mean over s
    of a positive weight times H is in the weight's mean times H: ∂ⱼE(B) ⊂ (1/N)·Σₖ [H_xⱼ + (1 − sₖ)·Σₗ
    ∂ⱼhₗ·H_zₗ] (j slow), (1/N)·Σₖ sₖ·H_zⱼ (j fast), and E(m) ∈ (1/N)·Σₖ [Φ(m, sₖ) + Σₗ H_zₗ·(zₗ −
    hₗ)(m)·[±1/(4N)]] (∫_{Sₖ}|s − sₖ| ds = 1/(4N²)). So E ∈ (E(m), rⱼ·∂ⱼE(B), 0), Q ∈ (mid Q(m), rⱼ·∂ⱼQ(B),
    Q(m) − mid Q(m)) (the rows of q), Q⁻¹ by :func:`_inverse_model`, R = Rₘ + E·Q⁻¹ and ∇_x q ∈ (∇_x q(m),
    rⱼ·∂ⱼ∇_x q(B), 0), both by :func:`_model_product`. Undecidable without derivative expressions."""
    fast, slow, slopes, second = st.names(st.fast), st.names(st.slow), st.slopes, st.error_slopes
    if slopes is None or second is None:
        raise Undecidable("an expression has no derivative expression")
    exprs, n, m = [st.c.f[j] for j in st.slow] + st.d["error"], len(slow), len(fast)
    mid, turned, radii = _centre(st, env)
    jx = matrices(jacobian_at(st.d["error"], mid, slow))[0]  # before mid's fast states move along the segment
    jxs = jacobian_at([e for row in second for e in row], turned, slow + fast)
    h_mid, z_mid = [evaluate(h, mid) for h in st.d["manifold"]], [mid[z] for z in fast]
    at_mid = []
    for k in range(PIECES):
        sk = fmpq(2 * k + 1, 2 * PIECES)
        mid.update({z: nb.add(h, nb.mul(sk, nb.sub(c, h)))
                    for z, h, c in zip(fast, h_mid, z_mid, strict=True)})
        at_mid.append(matrices(jacobian_at(exprs, mid, fast))[0])
    mean = _mid(sum(at_mid[1:], at_mid[0]))  # N times the values at m: their quotient is Rₘ
    q_inv = _inverse(arb_mat([[mean[n + i, j] for j in range(m)] for i in range(m)]))
    rm = _product(arb_mat([[mean[i, j] for j in range(m)] for i in range(n)]), q_inv)
    lm = arb_mat([[arb(int(i == j)) for j in range(n + m)] for i in range(n + m)])  # [[I, −Rₘ], [0, I]]
    for i, j in itertools.product(range(n), range(m)):
        lm[i, n + j] = nb.to_arb(nb.neg(rm[i, j]))
    dh = jacobian_at(st.d["manifold"], env, slow)
    gap = [nb.sub(c, h) for c, h in zip(z_mid, h_mid, strict=True)]
    at_m, grads = arb_mat(n + m, m), [arb_mat(n + m, m) for _ in range(n + m)]
    for k in range(PIECES):
        sk, part = fmpq(2 * k + 1, 2 * PIECES), _hull(st, env, pieces=PIECES, k=k)
        hess = jacobian_at([d for row in slopes for d in row], part, slow + fast)
        lh = [arb_mat(_product(lm, matrices([[hess[r * m + c][v] for c in range(m)]
                                             for r in range(n + m)])[0])) for v in range(n + m)]
        along = [sum((lh[n + i] * nb.to_arb(w) for i, w in enumerate(ws)), arb_mat(n + m, m))
                 for ws in [gap, *([row[j] for row in dh] for j in range(n))]]  # Σₗ wₗ·L·∂_zₗ∇_z(f; q)
        at_m += arb_mat(_product(lm, at_mid[k])) + along[0] * arb(0, fmpq(1, 4 * PIECES))
        for j in range(n):
            grads[j] += lh[j] + along[1 + j] * arb(1 - sk)
        for i in range(m):
            grads[n + i] += lh[n + i] * arb(sk)
    scale = arb(fmpq(1, PIECES))
    at_m = at_m * scale
    g = [gj * scale * r for gj, r in zip(grads, radii, strict=True)]
    e_m, q_c = _rows(at_m, 0, n), _rows(at_m, n, n + m)
    zero = arb_mat(n, m)
    model = _model_product((e_m, [_rows(gj, 0, n) for gj in g], zero),
                           _inverse_model(_mid(q_c), [_rows(gj, n, n + m) for gj in g], q_c - _mid(q_c)))
    r_model = (model[0] + rm, model[1], model[2])
    j_model = (arb_mat(jx), [arb_mat([[nb.to_arb(jxs[i * n + c][v]) * r for c in range(n)] for i in range(m)])
                            for v, r in enumerate(radii)], arb_mat(m, n))
    return r_model, _model_product(j_model, r_model)


def _centre(st: Instance, env: dict[str, Value]) -> tuple[dict[str, Value], dict[str, Value], list[arb]]:
    """The box's midpoint m, the box with each fast angle moved by a turn towards h(X) (:func:`_ends`), and
    the half-widths r (y = (x, z): slow states, then fast)."""
    ends, fast, slow = _ends(st, env), st.names(st.fast), st.names(st.slow)
    turned = {**env, **{z: ends[z][1] for z in fast}}
    mid = {**env, **{y: arb(nb.to_arb(turned[y]).mid()) for y in slow + fast}}
    return mid, turned, [arb(abs(nb.to_arb(nb.sub(turned[y], mid[y]))).upper()) for y in slow + fast]


def _vertices(a0: arb_mat, a: list[arb_mat], rest: arb_mat) -> list[Matrix]:
    """A₀ + Σⱼ tⱼ·Aⱼ + Rem at the vertices t ∈ {−1, 1} of the ``VERTICES`` largest Aⱼ (Frobenius norm of
    their midpoints), every other Aⱼ in Rem as [±1]·Aⱼ: a function convex in the modelled matrix is largest
    over the model at one of them."""
    size = [sum(float(x.mid()) ** 2 for x in aj.entries()) for aj in a]
    order = sorted(range(len(a)), key=lambda j: -size[j])
    top, rest = order[:VERTICES], sum((a[j] * arb(0, 1) for j in order[VERTICES:]), rest)
    out: list[Matrix] = [a0 + rest]
    for j in top:
        out = [v + s * a[j] for v in out for s in (1, -1)]
    return out


def _periodic(st: Instance) -> None:
    """Reject unless q and every rate are 2π-periodic (:func:`covers.periodic`) in each fast angle."""
    exprs = {**{f"the rate of {x}": f for x, f in zip(st.states, st.c.f, strict=True)},
             **{f"q_{i + 1}": e for i, e in enumerate(st.d["error"])}}
    for z in (z for z in st.names(st.fast) if z in st.c.system.angles):
        for label, e in exprs.items():
            if not covers.periodic(e, z):
                raise reject(f"{label} is not 2π-periodic in the angle {z}: {z} occurs outside sin and cos "
                             f"of sums of its integer multiples")


def leaf_matrices(st: Instance, box: covers.Box) -> dict[str, Matrix | list[Matrix]]:
    """On one box: −(PF + FᵀP), 2PR, −(S + Sᵀ), 2∇_x q·F and U + Uᵀ (U = ∇_x q·R), exact or balls that
    hold every value on the box (f and g are evaluated there first: no singular manifold meets it); 2PR and
    U + Uᵀ as lists, one per vertex of the first-order models of R and U when R is enclosed
    (:func:`slope_models`, :func:`_vertices`: the norm and the largest eigenvalue are convex), else one."""
    env = {**st.c.params(), **dict(zip(st.states, covers.balls(box), strict=True))}
    domain.defined_on({f"the rate of {x}": f for x, f in zip(st.states, st.c.f, strict=True)}, env,
                      f"the box {covers.show_box(box)}")
    fm = _slow_factor(st, box, env)
    rm, sm = (None if st.mean_value(key) else
              matrices([[evaluate(e, env) for e in row] for row in st.d[key]])[0] for key in "RS")
    models = None
    if rm is None or sm is None:  # the mean-value enclosures over X × hull(Z ∪ h(X))
        hull, fast = _hull(st, env), st.names(st.fast)
        qbar = _inverse(matrices(jacobian_at(st.d["error"], hull, fast))[0])
        if rm is None:
            rs = [_product(matrices(jacobian_at([st.c.f[j] for j in st.slow], hull, fast))[0], qbar)]
            try:  # an exact R needs no model
                models = None if isinstance(rs[0], fmpq_mat) else slope_models(st, env)
            except (Undecidable, DomainError):
                pass  # the enclosure over the hull alone
        if sm is None:
            gbar = matrices(jacobian_at([st.c.f[j] for j in st.fast], hull, fast))[0]
            sm = _product(_product(matrices(jacobian_at(st.d["error"], env, fast))[0], gbar), qbar)
    jqx, p = matrices(jacobian_at(st.d["error"], env, st.names(st.slow)))[0], st.d["P"]
    rs = [rm] if rm is not None else rs
    us = [_product(jqx, r) for r in rs]
    if models is not None:
        rs, us = (_vertices(*model) for model in models)
    return {"alpha1": -_sym(_product(p, fm)), "beta1": [_product(p * 2, r) for r in rs], "alpha2": -_sym(sm),
            "beta2": _product(jqx * 2, fm), "gamma": [_sym(u) for u in us]}


def bounds_hold(k: Mapping[str, fmpq], mats: Mapping[str, Any], where: str,
                keys: Sequence[str] = CONSTANTS) -> None:
    """The bounds ``keys`` of the constants ``k`` on one box's :func:`leaf_matrices` (rejected or undecided
    naming the first that fails, after ``where``; for β1 and γ, on every matrix of their lists)."""
    n, m = mats["alpha1"].nrows(), mats["alpha2"].nrows()
    b2 = mats["beta2"]
    checks: dict[str, Callable[[], list[tuple[Matrix, Matrix, str]]]] = {
        "alpha1": lambda: [(mats["alpha1"], scaled_identity(n, k["alpha1"]), "−(PF + FᵀP) ⪰ α1·I")],
        "beta1": lambda: [(scaled_identity(m, k["beta1"] ** 2), _product(b1.transpose(), b1),
                           "(2PR)ᵀ(2PR) ⪯ β1²·I") for b1 in mats["beta1"]],
        "alpha2": lambda: [(mats["alpha2"], scaled_identity(m, k["alpha2"]), "−(S + Sᵀ) ⪰ α2·I")],
        "beta2": lambda: [(scaled_identity(n, k["beta2"] ** 2), _product(b2.transpose(), b2),
                           "(2∇_x q·F)ᵀ(2∇_x q·F) ⪯ β2²·I")],
        "gamma": lambda: [(scaled_identity(m, k["gamma"]), u, "U + Uᵀ ⪯ γ·I (U = ∇_x q·R)")
                          for u in mats["gamma"]]}
    for key in keys:
        listed = checks[key]()
        for big, small, what in listed:
            a, b = _same(big, small)
            try:
                covers.definite(a - b, f"{where}: {what} fails", semidefinite=True)
            except Outcome as o:  # a vertex of R's model is not a point of the box: not proved, not false
                if o.verdict != "rejected" or len(listed) == 1:
                    raise
                raise undecided(f"{o.detail}, at a vertex of R's first-order model") from None


def bounds_leaf(st: Instance, label: str, box: covers.Box, path: str) -> None:
    """The check of one leaf of the ``constants`` cover (label ``bounds``)."""
    bounds_hold(st.d["constants"], leaf_matrices(st, box), f"{path}: on the box {covers.show_box(box)}")


def _constants(st: Instance) -> tuple[str, str]:
    _periodic(st)
    leaves = covers.walk(st.d["cover"], "cover", st.box(), ("bounds",), partial(bounds_leaf, st))
    return "rigorous", (f"on each of the {leaves} leaf boxes of region '{st.d['region']}' f and g are "
                        "defined and −(PF + FᵀP) ⪰ α1·I, ‖2PR‖ ≤ β1, −(S + Sᵀ) ⪰ α2·I, ‖2∇_x q·F‖ ≤ β2, "
                        "U + Uᵀ ⪯ γ·I (arb): the theorem's conditions hold on the region with ψ = |x − x*|, "
                        "φ = |q|")


def bounds_of(st: Instance) -> dict[str, fmpq]:
    """The exact ε bounds of the constants: p*, ε*, ε_d at the weight d (rejected if out of range)."""
    k, d = st.d["constants"], st.d["weight"]
    for key in ("alpha1", "alpha2", "beta1", "beta2"):
        if not k[key] > 0:
            raise reject(f"{key} = {k[key]} is not > 0")
    if k["gamma"] < 0 or not 0 < d < 1:
        raise reject(f"expected γ ≥ 0 and 0 < d < 1, found γ = {k['gamma']}, d = {d}")
    a1, a2, b1, b2, g = (k[c] for c in CONSTANTS)
    half = ((1 - d) * b1 + d * b2) / 2
    return {"p_star": b1 / (b1 + b2), "eps_star": a1 * a2 / (a1 * g + b1 * b2),
            "eps_d": a1 * a2 / (a1 * g + half**2 / (d * (1 - d)))}


def _composite(st: Instance) -> tuple[str, str]:
    b, d = bounds_of(st), st.d["weight"]
    return "exact", (f"with d = {number(d)}, Λ(ε) ≻ 0 exactly when ε < ε_d = α1α2/(α1γ + ((1 − d)β1 + dβ2)²/"
                     f"(4d(1 − d))) = {number(b['eps_d'])}, so ν̇ ≤ −(ψ, φ)Λ(ψ, φ)ᵀ < 0 off x*; the "
                     f"largest bound, at d = p* = {number(b['p_star'])}, is ε* = {number(b['eps_star'])}")


def _nu(st: Instance, xs: Sequence[Value]) -> Value:
    """ν = (1 − d)·pᵀPp + d·|q|² at the states ``xs`` (pᵀPp as the sum of squares Σ dₖ(Up)ₖ²)."""
    env, xstar, d = {**st.c.params(), **dict(zip(st.states, xs, strict=True))}, st.c.xstar(), st.d["weight"]
    v = covers.quadratic(st.d["P"], [nb.sub(xs[j], xstar[j]) for j in st.slow])
    wq: Value = fmpq(0)
    for e in st.d["error"]:
        wq = nb.add(wq, nb.power(evaluate(e, env), fmpq(2)))
    return nb.add(nb.mul(1 - d, v), nb.mul(d, wq))


def nu_enclosures(st: Instance, box: covers.Box) -> tuple[Value, Value]:
    """Two enclosures of ν on a box: direct, and the centred form (:func:`covers.centred`) with
    ∇ν = (2(1 − d)·Pp, 0) + 2d·∇qᵀq (tight where θ and θ̂ of q = A(θ̂) − A(θ) vary together)."""
    xs, d, p = covers.balls(box), st.d["weight"], st.d["P"]
    env = {**st.c.params(), **dict(zip(st.states, xs, strict=True))}
    q = [evaluate(e, env) for e in st.d["error"]]
    jq = jacobian_at(st.d["error"], env, st.states)
    w = [nb.sub(xs[j], st.c.xstar()[j]) for j in st.slow]
    grad = [nb.mul(2 * d, covers.dot([row[k] for row in jq], q)) for k in range(len(xs))]
    for i, j in enumerate(st.slow):
        grad[j] = nb.add(grad[j], nb.mul(2 * (1 - d), covers.dot([p[i, c] for c in range(p.ncols())], w)))
    return _nu(st, xs), covers.centred(partial(_nu, st), grad, xs)


def manifold_bound(st: Instance, k: int, box: covers.Box) -> Value | None:
    """A lower bound of ν on a box of a face where the k-th fast state is at its bound b, from the declared
    manifold when h_k is affine (∇_x h_k = g exact over the hull of the box and x*): q = Q̄·(z − h) (module
    docstring) gives |b − h_k(x)| ≤ r·|q| with r² ≥ |row k of Q̄⁻¹|², and b − h_k(x) = w − gᵀp with
    w = b − h_k(x*), so ν ≥ (1 − d)pᵀPp + d(w − gᵀp)²/r², at least w²/(gᵀP⁻¹g/(1 − d) + r²/d) for every p.
    None without a manifold, or for an h_k that is not affine."""
    if st.d["manifold"] is None:
        return None
    xs, xstar, d, j = covers.balls(box), st.c.xstar(), st.d["weight"], st.fast[k]
    env = {**st.c.params(), **dict(zip(st.states, xs, strict=True))}
    around = {**env, **{st.states[i]: nb.to_arb(xstar[i]).union(xs[i]) for i in st.slow}}
    h = st.d["manifold"][k]
    try:
        g = jacobian_at([h], around, st.names(st.slow))[0]
        w = nb.sub(box[j][0], evaluate(h, st.c.env()))
        inverse = _inverse(matrices(jacobian_at(st.d["error"], _hull(st, env, False), st.names(st.fast)))[0])
    except DomainError:
        return None
    if not all(isinstance(v, fmpq) for v in g):
        return None
    row = [inverse[k, i] for i in range(inverse.ncols())]
    spread = nb.div(covers.quadratic(st.d["P"].inv(), g), 1 - d)
    return nb.div(nb.power(w, fmpq(2)), nb.add(spread, nb.div(covers.dot(row, row), d)))


def face_leaf(st: Instance, k: int, label: str, box: covers.Box, path: str) -> None:
    """The check of one leaf of a cover of a face where the k-th fast state is at a bound (label
    ``above``): ν > c on the box, by either enclosure or by the manifold's lower bound
    (:func:`manifold_bound`)."""
    enclosures = nu_enclosures(st, box)
    signs = [nb.sign(nb.sub(nu, st.d["level"])) for nu in enclosures]
    where = f"{path}: on the box {covers.show_box(box)}"
    if any(s is not None and s <= 0 for s in signs):
        raise reject(f"{where} ν ≤ {st.d['level']} everywhere", "rigorous")
    if 1 in signs:
        return
    bound = manifold_bound(st, k, box)
    if bound is None or nb.sign(nb.sub(bound, st.d["level"])) != 1:
        raise undecided(f"{where} ν ∈ {nb.show(enclosures[0])} is not proved > {st.d['level']}")


def level_box(st: Instance) -> covers.Box:
    """The box around {ν ≤ c}: each slow coordinate its range on E = {(1 − d)·V ≤ c}, x*_i ± √(c·(P⁻¹)ᵢᵢ/
    (1 − d)), which must lie strictly inside the region's; each fast coordinate the region's range."""
    box, xstar, p = st.box(), st.c.xstar(), st.d["P"]
    if linalg.ldlt_failing_pivot(p) is not None or not 0 < st.d["weight"] < 1:
        raise undecided("not checked: P is not positive definite, or the weight is not in (0, 1)", "exact")
    squares = covers.extents(p, st.d["level"] / (1 - st.d["weight"]))
    for i, j in enumerate(st.slow):
        r = nb.apply("sqrt", squares[i])
        lo, hi = nb.sub(xstar[j], r), nb.add(xstar[j], r)
        gaps = ((nb.sub(lo, box[j][0]), "above the lower"), (nb.sub(box[j][1], hi), "below the upper"))
        for gap, what in gaps:
            s = nb.sign(gap)
            if s != 1:
                message = (f"the range of {st.states[j]} on {{(1 − d)·V ≤ c}}, {nb.show(lo)} … "
                           f"{nb.show(hi)}, is not strictly {what} bound of region '{st.d['region']}'")
                raise undecided(message) if s is None else reject(message, "rigorous")
        box[j] = (lo, hi)
    return box


def fast_faces(st: Instance, box: covers.Box) -> list[covers.Box]:
    """The 2m faces of ``box`` where a fast state is at a bound: entry 2k is the k-th fast state at its lower
    bound, 2k + 1 at its upper bound."""
    return [box[:j] + [(box[j][end], box[j][end])] + box[j + 1:] for j in st.fast for end in (0, 1)]


def _level_in_region(st: Instance) -> tuple[str, str]:
    c = st.d["level"]
    if not c > 0:
        raise reject(f"level = {c} is not > 0")
    faces = fast_faces(st, level_box(st))
    trees, total = sc.array(st.d["faces"], "faces", len(faces), len(faces)), 0
    for i, (tree, face) in enumerate(zip(trees, faces, strict=True)):
        total += covers.walk(tree, f"faces[{i}]", face, ("above",), partial(face_leaf, st, i // 2))
    return "rigorous", (
        f"on {{ν ≤ {number(c)}}} the slow states lie in {{(1 − d)·V ≤ {number(c)}}}, strictly inside region "
        f"'{st.d['region']}', and ν > {number(c)} on the {len(faces)} faces where a fast state is at a bound "
        f"(slow states over that set's range; {total} leaf boxes, arb): the component of {{ν ≤ {number(c)}}} "
        "holding x* does not meet the region's boundary")


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "equilibrium": _equilibrium, "error_vanishes": _error_vanishes,
    "P_positive_definite": _p_positive_definite, "slow_identity": _slow_identity,
    "fast_identity": _fast_identity, "root_unique": _root_unique, "constants": _constants,
    "composite": _composite, "level_in_region": _level_in_region}


_CLAIMS = ob.Claims(lambda st: {**st.d["constants"], **bounds_of(st), "weight": st.d["weight"],
                                 "level": st.d["level"]}, dict.fromkeys(CLAIMS, sc.rational),
                     f"the claims {list(CLAIMS)} are the instantiation's constants and their exact ε bounds")


def _statement(st: Instance) -> tuple[str, str]:
    system, b, p = st.c.system, bounds_of(st), st.d["P"]
    fast = ", ".join(st.names(st.fast))
    rows = "; ".join(", ".join(str(p[i, j]) for j in range(p.ncols())) for i in range(p.nrows()))
    values = {**equilibrium(system, st.d["equilibrium"]), "fast": f"{system.perturbation}·der {fast} = g",
              "eps_d": number(b["eps_d"]), "eps_star": number(b["eps_star"]), "p_star": number(b["p_star"]),
              "weight": number(st.d["weight"]), "level": number(st.d["level"]), "region": st.d["region"],
              "slow": ", ".join(st.names(st.slow)), "P": f"[{rows}]", "error": ", ".join(st.d["error_text"]),
              "constants": ", ".join(f"{c} = {number(st.d['constants'][c])}" for c in CONSTANTS)}
    return fill("singular_perturbation_lyapunov", COMPOSITE, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    """The certificate's instantiation as read (FormatError names the first problem)."""
    inst = sc.fields(cert["instantiation"], join(path, "instantiation"), KEYS)
    slow, fast = time_scales(system, "singular_perturbation_lyapunov")
    ip = join(path, "instantiation")
    eq = sc.identifier(inst["equilibrium"], join(ip, "equilibrium"))
    c = ClosedLoop("singular_perturbation_lyapunov", system, False, {"equilibrium": eq}, closed_loop(system))
    n, m, params = len(slow), len(fast), [name for name, _ in system.parameters]
    allowed, slow_names = params + list(system.states), params + [system.states[j] for j in slow]

    mp = join(ip, "manifold")
    manifold = None if inst["manifold"] is None else [
        sc.expression(e, join(mp, i), slow_names) for i, e in enumerate(sc.array(inst["manifold"], mp, m, m))]

    def exprs(key: str, rows: int, cols: int) -> list[list[Expr]] | str:
        if key in "RS" and inst[key] == "mean_value":
            if manifold is None:
                raise FormatError(f"{join(ip, key)}: 'mean_value' needs the manifold z = h(x) declared")
            return "mean_value"
        return sc.grid(inst[key], join(ip, key), rows, cols, lambda v, p: sc.expression(v, p, allowed))

    ep = join(ip, "error")
    error_text = [sc.string(e, join(ep, i)) for i, e in enumerate(sc.array(inst["error"], ep, m, m))]
    constants = sc.rational_fields(inst["constants"], join(ip, "constants"), CONSTANTS)
    pm = sc.symmetric(inst["P"], join(ip, "P"), n)
    d = {"equilibrium": eq, "region": sc.identifier(inst["region"], join(ip, "region")), "P": pm,
         "error": [sc.expression(e, join(ep, i), allowed) for i, e in enumerate(error_text)],
         "error_text": error_text, "manifold": manifold, "F": exprs("F", n, n), "R": exprs("R", n, m),
         "S": exprs("S", m, m), "constants": {k: constants[k] for k in CONSTANTS},
         "weight": sc.rational(inst["weight"], join(ip, "weight")), "cover": inst["cover"],
         "level": sc.rational(inst["level"], join(ip, "level")), "faces": inst["faces"]}
    return Instance(c, slow, fast, d)


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
