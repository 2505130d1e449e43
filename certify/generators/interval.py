"""Region-of-attraction certificates for non-polynomial systems by interval branch and bound.

V = (x − x*)ᵀP(x − x*) with P solving the linearization's Lyapunov equation (exactly). For a level c,
the region's box is bisected until every leaf box is ``outside`` ({V ≤ c} misses it), ``decrease``
(V̇ < 0 on all of it) or ``linear`` (it contains x* and J(box)ᵀP + P·J(box) ≺ 0, so V̇ < 0 on it minus
x* by the mean-value theorem). The largest c whose cover closes is found by bisection. The kernel
re-evaluates every leaf of the recorded cover; it never searches.

Boxes are kept in the kernel's numbers (:mod:`certify.kernel.numbers`: exact rationals, exact multiples
of π, else balls) and bisected exactly as the kernel's walk bisects them, so a region with irrational
bounds (``th in [pi - 1, pi + 1]``) is searched on the very boxes the kernel will check. A box whose
face passes through x* in a coordinate the balls cannot compare exactly (x* = π on the cut π) can never
be labelled, so the search does not cut there.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import arb, fmpq

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import number
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import (
    balls_positive_definite,
    closed_loop,
    equilibrium_state,
    exact_jacobian,
    fraction_matrix,
    lyapunov_matrix,
    requested_region,
)
from certify.generators.roa import THEOREM as ROA_THEOREM
from certify.kernel import PiMultiple, Value, evaluate, jacobian_at, parse_expression
from certify.kernel import numbers as nb

THEOREM = {
    "name": ROA_THEOREM["name"],
    "citation": "If V is positive definite and V̇ < 0 on {V ≤ c} minus the equilibrium, the compact set "
    "{V ≤ c} is positively invariant and inside the region of attraction (H. K. Khalil, Nonlinear "
    "Systems, 3rd ed., §8.2); V̇ < 0 proved box by box by interval arithmetic with the mean-value "
    "(centered) form (R. E. Moore, Interval Analysis, Prentice-Hall 1966), and on the boxes around the "
    "equilibrium by the mean-value theorem with J(box)ᵀP + P·J(box) ≺ 0 (interval LDLᵀ); the boxes form "
    "a bisection cover of the region (branch and bound)",
}

#: Limits of one cover search (the kernel accepts depth ≤ 40 and ≤ 200 000 leaves).
MAX_DEPTH, MAX_LEAVES = 30, 20_000

Box = list[tuple[Value, Value]]


def _midpoint(lo: Value, hi: Value) -> Value:
    """The cut the kernel's walk makes (certify.kernel.covers.walk): (lo + hi)/2 in its numbers."""
    return nb.div(nb.add(lo, hi), fmpq(2))


def _position(x: Value, lo: Value, hi: Value) -> bool | None:
    """Whether lo ≤ x ≤ hi, as the kernel would decide it; ``None`` when its balls cannot tell."""
    signs = nb.sign(nb.sub(x, lo)), nb.sign(nb.sub(hi, x))
    if any(s is not None and s < 0 for s in signs):
        return False
    return None if None in signs else True


class _Search:
    """Leaf tests for one system, V and level, evaluated with python-flint balls as the kernel does."""

    def __init__(self, names: list[str], f: list[Any], p: list[list[Fraction]], x_star: list[Value],
                 level: Fraction) -> None:
        self.names, self.f, self.x_star, self.level = names, f, x_star, level
        self.centre = [nb.to_arb(x) for x in x_star]
        self.p = [[arb(x.numerator) / x.denominator for x in row] for row in p]
        self.leaves = 0

    def _v(self, y: list[arb]) -> arb:
        n = len(y)
        return sum((y[i] * self.p[i][j] * y[j] for i in range(n) for j in range(n)), arb(0))

    def label(self, box: Box, contains: bool) -> str | None:
        """The first leaf label that holds on the box (with a small safety margin), else None."""
        env = {n: nb.to_arb(lo).union(nb.to_arb(hi)) for n, (lo, hi) in zip(self.names, box, strict=True)}
        y = [env[n] - x for n, x in zip(self.names, self.centre, strict=True)]
        if self._v(y) > float(self.level) * (1 + 1e-9):
            return "outside"
        n = len(y)
        if not contains:
            fx = [nb.to_arb(evaluate(e, env)) for e in self.f]
            vdot = sum((2 * y[i] * self.p[i][j] * fx[j] for i in range(n) for j in range(n)), arb(0))
            return "decrease" if vdot < -1e-12 else None
        jac = [[nb.to_arb(v) for v in row] for row in jacobian_at(self.f, env, self.names)]
        m = [[-sum((jac[k][i] * self.p[k][j] + self.p[i][k] * jac[k][j] for k in range(n)), arb(0))
              for j in range(n)] for i in range(n)]
        return "linear" if balls_positive_definite(m, margin=1e-12) else None

    def _halves(self, box: Box, d: int) -> tuple[Box, Box, list[bool | None]]:
        lo, hi = box[d]
        mid = _midpoint(lo, hi)
        left, right = [*box[:d], (lo, mid), *box[d + 1:]], [*box[:d], (mid, hi), *box[d + 1:]]
        return left, right, [self._contains(half) for half in (left, right)]

    def _contains(self, box: Box) -> bool | None:
        inside = [_position(x, lo, hi) for x, (lo, hi) in zip(self.x_star, box, strict=True)]
        return False if False in inside else None if None in inside else True

    def cover(self, box: Box, contains: bool, depth: int = 0) -> Any:
        """A bisection tree whose leaves all carry labels, or None when the search gives up.

        ``contains`` says whether x* lies in the box. Boxes are cut along their widest side, except
        that a cut leaving x* undecidably on a face (an irrational coordinate of x* on the cut) is
        never made: such a box could not be labelled.
        """
        label = self.label(box, contains)
        if label is not None:
            self.leaves += 1
            return label if self.leaves <= MAX_LEAVES else None
        if depth >= MAX_DEPTH:
            return None
        widths = [float(nb.to_arb(nb.sub(hi, lo)).mid()) for lo, hi in box]
        for d in sorted(range(len(box)), key=lambda i: -widths[i]):
            left, right, inside = self._halves(box, d)
            if None in inside:
                continue
            first = self.cover(left, bool(inside[0]), depth + 1)
            if first is None:
                return None
            second = self.cover(right, bool(inside[1]), depth + 1)
            return None if second is None else [d, first, second]
        return None


def _value(expr: sympy.Expr) -> Value:
    """An exact real number (parameters substituted) in the kernel's numbers."""
    return evaluate(parse_expression(to_kernel(expr)), {})


def generate(system: System, request: CertificateRequest) -> Generated:
    """The largest level set of V certified by an interval cover of the requested region."""
    region = requested_region(system, request)
    region_name = region.name
    states = list(system.states)
    values = system.parameter_values()
    f = closed_loop(system, request)
    x_star = equilibrium_state(system, request)
    a = exact_jacobian(f, states, x_star)
    p_matrix = lyapunov_matrix(a, request)
    p = [[Fraction(int(e.p), int(e.q)) for e in row] for row in p_matrix.tolist()]
    with nb.working_precision():
        box = [(_value(lo.xreplace(values)), _value(hi.xreplace(values)))
               for lo, hi in (region.bounds[s.name] for s in states)]
        star = [_value(x_star[s]) for s in states]
        if not all(_position(x, lo, hi) for x, (lo, hi) in zip(star, box, strict=True)):
            raise GenerationFailed(f"the equilibrium is not inside region '{region_name}'")
        # {V ≤ c} lies in the box iff c·(P⁻¹)_ii ≤ (distance from x*_i to each face)² for every i.
        p_inv = np.linalg.inv(np.array(p_matrix.evalf(), dtype=float))
        gaps = [min(float(nb.to_arb(nb.sub(x, lo)).lower()), float(nb.to_arb(nb.sub(hi, x)).lower()))
                for x, (lo, hi) in zip(star, box, strict=True)]
        c_max = min(gap**2 / p_inv[i, i] for i, gap in enumerate(gaps))
        if not c_max > 0:
            raise GenerationFailed(f"the equilibrium lies on the boundary of region '{region_name}', so no "
                                   "level set of V fits inside it")
        f_exprs = [parse_expression(to_kernel(e)) for e in f]
        names = [s.name for s in states]

        def attempt(level: Fraction) -> Any:
            return _Search(names, f_exprs, p, star, level).cover(box, True)

        best = None
        lo_c, hi_c = 0.0, c_max
        for step in range(int(number(system, request, "bisections"))):
            trial = _round_down(hi_c * (1 - 1e-6) if step == 0 else 0.5 * (lo_c + hi_c))
            cover = attempt(trial)
            if cover is not None:
                lo_c, best = float(trial), (trial, cover)
                if step == 0:
                    break
            else:
                hi_c = float(trial)
    if best is None:
        raise GenerationFailed(f"no level of V gave a closed interval cover of region '{region_name}' (depth "
                               f"≤ {MAX_DEPTH}, ≤ {MAX_LEAVES} leaves): V̇ < 0 could not be shown on any "
                               "sublevel set inside it")
    level, cover = best
    exact_box = all(isinstance(v, (fmpq, PiMultiple)) for v in [*star, *(b for pair in box for b in pair)])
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
            ("equilibrium", "exact"), ("P_positive_definite", "exact"),
            ("level_in_region", "exact" if exact_box else "rigorous"),
            ("cover", "rigorous"))],
    }
    shift = sympy.Matrix([s - x_star[s] for s in states])
    v = (shift.T * p_matrix * shift)[0, 0]
    evidence = {"level_upper_bound_from_region": c_max, "leaves": _count(cover)}
    certified = CertifiedSet(V=v, equilibrium=x_star, claim="sublevel",
                             level=sympy.Rational(level.numerator, level.denominator))
    return Generated(certificate, evidence, certified)


def _round_down(x: float) -> Fraction:
    """A rational ≤ x with four significant digits."""
    scale = 10 ** max(0, 3 - math.floor(math.log10(x)))
    return Fraction(math.floor(x * scale), scale)


def _count(tree: Any) -> int:
    return 1 if isinstance(tree, str) else _count(tree[1]) + _count(tree[2])
