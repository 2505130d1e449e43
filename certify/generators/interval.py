"""Region-of-attraction certificates for non-polynomial systems by interval branch and bound.

V = (x − x*)ᵀP(x − x*) with P solving the linearization's Lyapunov equation (exactly). For a level c,
the region's box is bisected until every leaf box is ``outside`` ({V ≤ c} misses it), ``decrease``
(V̇ < 0 on all of it) or ``linear`` (it contains x* and J(box)ᵀP + P·J(box) ≺ 0, so V̇ < 0 on it minus
x* by the mean-value theorem). The largest c whose cover closes is found by bisection. The kernel
re-evaluates every leaf of the recorded cover; it never searches.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import sympy
from flint import arb

from certify.dsl import CertificateRequest, System, to_kernel
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    balls_positive_definite,
    closed_loop,
    equilibrium_state,
    exact_jacobian,
    fraction_matrix,
    lyapunov_equation,
    option,
    request_error,
)
from certify.generators.roa import THEOREM
from certify.kernel import evaluate, jacobian_at, parse_expression
from certify.simulate import CertifiedSet

#: Limits of one cover search (the kernel accepts depth ≤ 40 and ≤ 200 000 leaves).
MAX_DEPTH, MAX_LEAVES = 30, 20_000

Box = list[tuple[Fraction, Fraction]]


class _Search:
    """Leaf tests for one system, V and level, evaluated with python-flint balls."""

    def __init__(self, names: list[str], f: list[Any], p: list[list[Fraction]], x_star: list[float],
                 level: Fraction) -> None:
        self.names, self.f, self.x_star, self.level = names, f, x_star, level
        self.p = [[arb(x.numerator) / x.denominator for x in row] for row in p]
        self.leaves = 0

    def _env(self, box: Box) -> dict[str, arb]:
        return {n: arb((lo + hi) / 2) + arb(0, (hi - lo) / 2) for n, (lo, hi) in
                zip(self.names, ((float(lo), float(hi)) for lo, hi in box), strict=True)}

    def _v(self, y: list[arb]) -> arb:
        n = len(y)
        return sum((y[i] * self.p[i][j] * y[j] for i in range(n) for j in range(n)), arb(0))

    def label(self, box: Box) -> str | None:
        """The first leaf label that holds on the box (with a small safety margin), else None."""
        env = self._env(box)
        y = [env[n] - x for n, x in zip(self.names, self.x_star, strict=True)]
        if self._v(y) > float(self.level) * (1 + 1e-9):
            return "outside"
        contains = all(lo <= x <= hi for (lo, hi), x in zip(box, self.x_star, strict=True))
        if not contains:
            fx = [arb(evaluate(e, env)) for e in self.f]
            n = len(y)
            vdot = sum((2 * y[i] * self.p[i][j] * fx[j] for i in range(n) for j in range(n)), arb(0))
            return "decrease" if vdot < -1e-12 else None
        jac = [[arb(v) for v in row] for row in jacobian_at(self.f, env, self.names)]
        n = len(y)
        m = [[-sum((jac[k][i] * self.p[k][j] + self.p[i][k] * jac[k][j] for k in range(n)), arb(0))
              for j in range(n)] for i in range(n)]
        return "linear" if balls_positive_definite(m, margin=1e-12) else None

    def cover(self, box: Box, depth: int = 0) -> Any:
        """A bisection tree whose leaves all carry labels, or None when the search gives up."""
        label = self.label(box)
        if label is not None:
            self.leaves += 1
            return label if self.leaves <= MAX_LEAVES else None
        if depth >= MAX_DEPTH:
            return None
        d = max(range(len(box)), key=lambda i: box[i][1] - box[i][0])
        lo, hi = box[d]
        mid = (lo + hi) / 2
        left = self.cover([*box[:d], (lo, mid), *box[d + 1:]], depth + 1)
        if left is None:
            return None
        right = self.cover([*box[:d], (mid, hi), *box[d + 1:]], depth + 1)
        return None if right is None else [d, left, right]


def generate(system: System, request: CertificateRequest) -> Generated:
    """The largest level set of V certified by an interval cover of the requested region."""
    region_name = option(request, "region", None)
    if region_name not in system.regions:
        raise request_error(request, "'interval_lyapunov' needs option region = \"NAME\" of a declared "
                                     "region")
    states = list(system.states)
    values = system.parameter_values()
    region = system.regions[region_name]
    if set(region.bounds) != {s.name for s in states}:
        raise request_error(request, f"region '{region_name}' must bound every state")
    f = closed_loop(system, request)
    x_star = equilibrium_state(system, request)
    a = exact_jacobian(f, states, x_star)
    if not all(e.is_Rational for e in a):
        raise GenerationFailed("the linearization is not rational; no exact Lyapunov equation to solve")
    p_matrix = lyapunov_equation(a)
    p = [[Fraction(int(e.p), int(e.q)) for e in row] for row in p_matrix.tolist()]
    bounds = [[b.xreplace(values) for b in region.bounds[s.name]] for s in states]
    if not all(b.is_Rational for pair in bounds for b in pair):
        raise request_error(request, f"region '{region_name}' needs rational bounds for an interval cover")
    box = [(Fraction(int(lo.p), int(lo.q)), Fraction(int(hi.p), int(hi.q))) for lo, hi in bounds]
    star = [float(x_star[s]) for s in states]
    p_inv = p_matrix.inv()
    # {V ≤ c} lies in the box iff c·(P⁻¹)_ii ≤ (distance from x*_i to each face)² for every i.
    c_max = min(min(star[i] - float(lo), float(hi) - star[i]) ** 2 / float(p_inv[i, i])
                for i, (lo, hi) in enumerate(box))
    f_exprs = [parse_expression(to_kernel(e)) for e in f]
    names = [s.name for s in states]

    def attempt(level: Fraction) -> Any:
        return _Search(names, f_exprs, p, star, level).cover(box)

    best = None
    lo_c, hi_c = 0.0, c_max
    for step in range(int(option(request, "bisections", 12))):
        trial = _round_down(hi_c * (1 - 1e-6) if step == 0 else 0.5 * (lo_c + hi_c))
        cover = attempt(trial)
        if cover is not None:
            lo_c, best = float(trial), (trial, cover)
            if step == 0:
                break
        else:
            hi_c = float(trial)
    if best is None:
        raise GenerationFailed("no level gave a closed interval cover of the region")
    level, cover = best
    p_strings = fraction_matrix(p)
    at = request.at
    certificate = {
        "id": certificate_id(request),
        "kind": "interval_lyapunov",
        "theorem": THEOREM,
        "instantiation": {"equilibrium": at, "P": p_strings, "level": str(level), "region": region_name,
                          "cover": cover},
        "claims": {"P": p_strings, "level": str(level), "region": region_name},
        "obligations": [{"name": n, "method": m, "hint": {}} for n, m in (
            ("equilibrium", "exact"), ("P_positive_definite", "exact"), ("level_in_region", "exact"),
            ("cover", "rigorous"))],
    }
    shift = sympy.Matrix([s - x_star[s] for s in states])
    v = (shift.T * p_matrix * shift)[0, 0]
    evidence = {"level_upper_bound_from_region": c_max, "leaves": _count(cover)}
    certified = CertifiedSet(V=v, equilibrium=x_star, box=None,
                             level=sympy.Rational(level.numerator, level.denominator))
    return Generated(certificate, evidence, certified)


def _round_down(x: float) -> Fraction:
    """A rational ≤ x with four significant digits."""
    scale = 10 ** max(0, 3 - math.floor(math.log10(x)))
    return Fraction(math.floor(x * scale), scale)


def _count(tree: Any) -> int:
    return 1 if isinstance(tree, str) else _count(tree[1]) + _count(tree[2])
