"""Relative-degree certificates (docs/formats.md, ``relative_degree``): Lie derivatives of outputs along a
control-affine system, recomputed exactly.

For ẋ = f(x, u) affine in the inputs, f = f0(x) + Σ_j g_j(x)·u_j (f0 = f at u = 0, g_j = ∂f/∂u_j, and
∂²f/∂u_j∂u_k ≡ 0 checked), and outputs y_i = h_i(x), the kernel computes L_{f0}^k h_i and
L_{g_j}L_{f0}^k h_i in the exact rational-trigonometric algebra and checks, as identities,
L_{g_j}L_{f0}^k h_i ≡ 0 for every j and k < r_i − 1. The decoupling matrix A_ij(x) = L_{g_j}L_{f0}^{r_i−1}h_i
then has: rank ≥ ρ at the certificate's point x° (a ρ×ρ minor whose ball excludes 0), rank ≤ ρ everywhere
(every (ρ+1)×(ρ+1) minor ≡ 0, when ρ < m), and, when A is square, det A(x) ≡ the certificate's expression D.

Conclusion: y_i^{(k)} = L_{f0}^k h_i for k < r_i and y_i^{(r_i)} = L_{f0}^{r_i}h_i + Σ_j A_ij(x)u_j wherever
f is defined, and no row of A is identically 0 (r_i is the least such order). When ρ = m = the number of
outputs, the vector relative degree is (r_1, …, r_m) at every
x with D(x) ≠ 0 (an open set holding x°), and nowhere on {D = 0}: it is not defined there. When ρ < m, the
decoupling matrix is singular everywhere (the relative degree is not defined anywhere) and has rank ρ at
x° — the witness that a dynamic extension is needed.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from flint import fmpq

from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo
from certify.kernel.closedloop import identity
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import evaluate_parameters
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import DEFINED, RELATIVE_DEGREE, fill, number
from certify.kernel.verdict import CertificateVerdict

KEYS = ("outputs", "relative_degree", "point", "rank", "determinant")
CLAIMS = ("relative_degree", "rank")
ORDER = ("control_affine", "lower_orders", "rank_at_point", "rank_everywhere", "determinant")
MAX_OUTPUTS, MAX_ORDER = 6, 8


@dataclass
class Instance:
    system: System
    d: dict[str, Any]
    cache: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.system.states)

    def algebra(self) -> Algebra:
        """The exact algebra over the states, the inputs and ``d["variables"]`` (names a kind adds, with
        ``d["expressions"]`` the expressions it converts)."""
        if "algebra" not in self.cache:
            exprs = [*self.system.dynamics, *self.d["outputs"], *self.d.get("expressions", ())]
            if self.d["determinant"] is not None:
                exprs.append(self.d["determinant"])
            params = evaluate_parameters(self.system.parameters)
            names = (*self.system.states, *self.system.inputs, *self.d.get("variables", ()))
            self.cache["algebra"] = Algebra(names, params, exprs)
        alg: Algebra = self.cache["algebra"]
        return alg

    def fields(self) -> tuple[list[Quo], list[list[Quo]]]:
        """f0 = f at u = 0 and g_j = ∂f/∂u_j (checked constant in u by ``control_affine``)."""
        if "fields" not in self.cache:
            alg, n = self.algebra(), self.n
            f = [alg.convert(e) for e in self.system.dynamics]
            g = [[alg.derivative(fi, n + j) for fi in f] for j in range(len(self.system.inputs))]
            us = [alg.q(alg.x(n + j)) for j in range(len(self.system.inputs))]
            f0 = [alg.add(fi, alg.neg(alg.sum(alg.mul(g[j][i], u) for j, u in enumerate(us))))
                  for i, fi in enumerate(f)]
            self.cache["fields"] = (f0, g)
        out: tuple[list[Quo], list[list[Quo]]] = self.cache["fields"]
        return out

    def lie_f0(self, i: int, k: int) -> Quo:
        """L_{f0}^k h_i."""
        key = f"L {i} {k}"
        if key not in self.cache:
            alg = self.algebra()
            if k == 0:
                self.cache[key] = alg.convert(self.d["outputs"][i])
            else:
                f0 = self.fields()[0]
                self.cache[key] = alg.sum(alg.mul(alg.derivative(self.lie_f0(i, k - 1), s), f0[s])
                                          for s in range(self.n))
        q: Quo = self.cache[key]
        return q

    def lie_g(self, i: int, j: int, k: int) -> Quo:
        """L_{g_j}L_{f0}^k h_i."""
        alg, g = self.algebra(), self.fields()[1]
        h = self.lie_f0(i, k)
        return alg.sum(alg.mul(alg.derivative(h, s), g[j][s]) for s in range(self.n))

    def decoupling(self) -> list[list[Quo]]:
        if "A" not in self.cache:
            r = self.d["relative_degree"]
            self.cache["A"] = [[self.lie_g(i, j, r[i] - 1) for j in range(len(self.system.inputs))]
                               for i in range(len(r))]
        a: list[list[Quo]] = self.cache["A"]
        return a


def _control_affine(st: Instance) -> tuple[str, str]:
    alg, n, m = st.algebra(), st.n, len(st.system.inputs)
    if not m:
        raise reject("the system has no input")
    g = st.fields()[1]
    for j in range(m):
        for k in range(m):
            for i in range(n):
                identity(alg, alg.derivative(g[j][i], n + k), f"∂²f_{i + 1}/∂u_{j + 1}∂u_{k + 1} ≡ 0")
    for i, h in enumerate(st.d["outputs"]):
        q = alg.convert(h)
        for k in range(m):
            identity(alg, alg.derivative(q, n + k), f"∂h_{i + 1}/∂u_{k + 1} ≡ 0")
    return "exact", f"f = f0(x) + Σ g_j(x)·u_j exactly ({m} input(s)), and the outputs do not depend on u"


def _lower_orders(st: Instance) -> tuple[str, str]:
    alg, r = st.algebra(), st.d["relative_degree"]
    for i, ri in enumerate(r):
        for k in range(ri - 1):
            for j in range(len(st.system.inputs)):
                identity(alg, st.lie_g(i, j, k), f"L_g{j + 1} L_f0^{k} h_{i + 1} ≡ 0")
        zero = [alg.zero(q) for q in st.decoupling()[i]]
        if all(z is True for z in zero):
            raise reject(f"row {i + 1} of A (L_g L_f0^{ri - 1} h_{i + 1}) is identically 0: r_{i + 1} = {ri} "
                         "is not the relative degree of that output")
        if False not in zero:
            raise undecided(f"row {i + 1} of A is not proved not identically 0")
    return "exact", ("L_{g_j} L_{f0}^k h_i ≡ 0 for every j and k < r_i − 1 (exact identities), and no row "
                     "of A is identically 0")


def _point(st: Instance) -> list[Any]:
    alg = st.algebra()
    values = [st.d["point"][x] for x in st.system.states] + [fmpq(0)] * (len(alg.states) - st.n)
    return alg.point(values)


def _value(st: Instance, q: Quo, point: list[Any]) -> Any:
    alg = st.algebra()
    return nb.div(alg.value(q[0], point), alg.value(q[1], point))


def _minors(a: list[list[Quo]], size: int) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    return [(rows, cols) for rows in itertools.combinations(range(len(a)), size)
            for cols in itertools.combinations(range(len(a[0])), size)]


def _det(alg: Algebra, m: list[list[Quo]]) -> Quo:
    """The determinant by cofactors (matrices up to 6×6)."""
    if len(m) == 1:
        return m[0][0]
    terms = []
    for c in range(len(m)):
        sub = [row[:c] + row[c + 1:] for row in m[1:]]
        term = alg.mul(m[0][c], _det(alg, sub))
        terms.append(term if c % 2 == 0 else alg.neg(term))
    return alg.sum(terms)


def _sub(a: list[list[Quo]], rows: tuple[int, ...], cols: tuple[int, ...]) -> list[list[Quo]]:
    return [[a[i][j] for j in cols] for i in rows]


def defined_at_point(st: Instance) -> None:
    """Reject (exactly 0) or leave undecided (a ball holding 0) unless every denominator written in f, the
    outputs, D and the kind's expressions is non-zero at the point: the written expressions, not their
    reduced quotients (x/x is undefined at 0, and sin(2x) − 2·sin(x)·cos(x) is 0 everywhere)."""
    alg = st.algebra()
    determinant = [] if st.d["determinant"] is None else [st.d["determinant"]]
    for e in [*st.system.dynamics, *st.d["outputs"], *determinant, *st.d.get("expressions", ())]:
        alg.convert(e)
    point = _point(st)
    for den in alg.dens:
        v = alg.value(den, point)
        if nb.sign(v) == 0:
            raise reject(f"the denominator {alg.show(den)} is 0 at the point: the expressions are not "
                         "defined there")
        if nb.sign(v) is None:
            raise undecided(f"the denominator {alg.show(den)} is not proved non-zero at the point "
                            f"({nb.show(v)})")


def _rank_at_point(st: Instance) -> tuple[str, str]:
    defined_at_point(st)
    alg, a, rank = st.algebra(), st.decoupling(), st.d["rank"]
    if not 0 <= rank <= min(len(a), len(a[0])):
        raise reject(f"rank {rank} is not between 0 and {min(len(a), len(a[0]))}")
    if rank == 0:
        return "exact", "rank ≥ 0 at the point (nothing to show)"
    point = _point(st)
    for rows, cols in _minors(a, rank):
        v = _value(st, _det(alg, _sub(a, rows, cols)), point)
        if nb.sign(v) not in (0, None):
            where = ", ".join(f"{x} = {number(st.d['point'][x])}" for x in st.system.states)
            return ob.method_of([v]), (f"the minor of rows {[i + 1 for i in rows]}, columns "
                                       f"{[j + 1 for j in cols]} of A is {nb.show(v)} ≠ 0 at {where}")
    raise undecided(f"no {rank}×{rank} minor of A is proved non-zero at the point")


def _rank_everywhere(st: Instance) -> tuple[str, str]:
    alg, a, rank = st.algebra(), st.decoupling(), st.d["rank"]
    if rank == min(len(a), len(a[0])):
        return "exact", "A has full rank at the point: no upper bound is needed"
    for rows, cols in _minors(a, rank + 1):
        identity(alg, _det(alg, _sub(a, rows, cols)), f"the minor of rows {[i + 1 for i in rows]}, columns "
                 f"{[j + 1 for j in cols]} of A ≡ 0")
    return "exact", f"every {rank + 1}×{rank + 1} minor of A ≡ 0: rank A(x) ≤ {rank} at every x"


def _determinant(st: Instance) -> tuple[str, str]:
    alg, a, d = st.algebra(), st.decoupling(), st.d["determinant"]
    if d is None:
        if len(a) == len(a[0]) and st.d["rank"] == len(a):
            raise reject("A is square and of full rank at the point: its determinant must be given")
        return "exact", "no determinant claimed (A is not square or not of full rank)"
    if len(a) != len(a[0]):
        raise reject("a determinant is claimed, but A is not square")
    identity(alg, alg.add(_det(alg, a), alg.neg(alg.convert(d))), "det A(x) ≡ D(x)")
    return "exact", f"det A(x) ≡ D(x) = {st.d['determinant_text']} (exact identity)"


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "control_affine": _control_affine, "lower_orders": _lower_orders, "rank_at_point": _rank_at_point,
    "rank_everywhere": _rank_everywhere, "determinant": _determinant}


def _claims(st: Instance, claims: dict[str, object], path: str) -> tuple[str, str]:
    rp = join(path, "relative_degree")
    r = [sc.integer(x, join(rp, i), 1, MAX_ORDER)
         for i, x in enumerate(sc.array(claims["relative_degree"], rp, MAX_OUTPUTS))]
    if r != st.d["relative_degree"]:
        raise reject(f"claims.relative_degree: claimed {r}, but the instantiation gives "
                     f"{st.d['relative_degree']}")
    if sc.integer(claims["rank"], join(path, "rank"), 0, MAX_OUTPUTS) != st.d["rank"]:
        raise reject(f"claims.rank: not the instantiation's {st.d['rank']}")
    return "exact", "the claims are the instantiation's relative degree and rank"


def _constant_determinant(st: Instance) -> bool:
    n, d = st.algebra().convert(st.d["determinant"])
    return bool(n.is_constant() and d.is_constant())


def has_poles(st: Instance) -> bool:
    """Whether an expression as written (f, the outputs, D, and a kind's own: a law, ψ, a witness) divides by
    a non-constant denominator, so that a statement over the states holds only where they are defined
    (each is converted here: the statement does not depend on which obligations ran)."""
    alg = st.algebra()
    determinant = [] if st.d["determinant"] is None else [st.d["determinant"]]
    for e in [*st.system.dynamics, *st.d["outputs"], *determinant, *st.d.get("expressions", ())]:
        alg.convert(e)
    return bool(alg.dens)


def where_defined(st: Instance, joiner: str) -> tuple[str, str]:
    """``joiner`` + "(the expressions are) defined" as a (short, long) pair when the expressions have a pole,
    else empty: "at every state" + where_defined(st, " where")."""
    return (f"{joiner} {DEFINED.short}", f"{joiner} {DEFINED.long}") if has_poles(st) else ("", "")


def regular_set(st: Instance) -> tuple[str, str]:
    """Where the verified det A ≡ D is not 0, as a scope (short, long): every state when D is a (non-zero)
    constant, and only where the expressions are defined when one has a denominator that is not a
    constant."""
    text = st.d["determinant_text"]
    if _constant_determinant(st):
        short, long = where_defined(st, " where")
        return f"at every state{short}", f"at every state{long} (det A(x) ≡ {text})"
    short, long = where_defined(st, " and")
    return f"where det A(x) ≠ 0{short}", f"at every state where det A(x) = {text} is not 0{long}"


def _statement(st: Instance) -> tuple[str, str]:
    d = st.d
    m = len(d["outputs"])
    where = ", ".join(f"{x} = {number(d['point'][x])}" for x in st.system.states)
    if d["rank"] == m and d["determinant_text"] is not None:
        short, long = regular_set(st)
        if not _constant_determinant(st):
            long += f" (an open set holding the point {where}), and at no state of its zero set"
    elif d["rank"] == m:
        defined = where_defined(st, " and")
        short = f"where A(x) has rank {m}{defined[0]}"
        long = f"at every state where A(x) has rank {m}{defined[1]} (an open set holding the point {where})"
    else:
        defined = where_defined(st, " where")
        short = f"nowhere: decoupling matrix of rank at most {d['rank']} at every x{defined[0]}"
        long = (f"nowhere: A(x) has rank at most {d['rank']} at every x{defined[1]} (rank {d['rank']} at "
                f"{where}), so the decoupling matrix is singular and a dynamic extension is needed")
    values: dict[str, str | tuple[str, str]] = {
        "outputs": ", ".join(d["outputs_text"]), "r": ", ".join(str(x) for x in d["relative_degree"]),
        "extent": (short, long), "rank": str(d["rank"])}
    return fill("relative_degree", RELATIVE_DEGREE, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    if system.fast:
        raise FormatError("relative_degree is about an ordinary system, not a singularly perturbed one")
    allowed = [name for name, _ in system.parameters] + list(system.states)
    op = join(ip, "outputs")
    texts = [sc.string(e, join(op, i)) for i, e in enumerate(sc.array(inst["outputs"], op, MAX_OUTPUTS))]
    if not texts or not system.inputs:
        raise FormatError(f"{op}: relative_degree needs at least one output and one input")
    rp = join(ip, "relative_degree")
    r = [sc.integer(x, join(rp, i), 1, MAX_ORDER)
         for i, x in enumerate(sc.array(inst["relative_degree"], rp, MAX_OUTPUTS, len(texts)))]
    pp = join(ip, "point")
    point = {x: sc.rational(v, join(pp, x)) for x, v in sc.fields(inst["point"], pp, system.states).items()}
    dp = join(ip, "determinant")
    det_text = None if inst["determinant"] is None else sc.string(inst["determinant"], dp)
    d: dict[str, Any] = {
        "outputs": [sc.expression(t, join(op, i), allowed) for i, t in enumerate(texts)],
        "outputs_text": texts, "relative_degree": r, "point": point,
        "rank": sc.integer(inst["rank"], join(ip, "rank"), 0, MAX_OUTPUTS), "determinant_text": det_text,
        "determinant": None if det_text is None else sc.expression(det_text, dp, allowed)}
    return Instance(system, d)


def check(cert: Mapping[str, object], system: System, path: str) -> CertificateVerdict:
    """Check one ``relative_degree`` certificate found at JSON ``path``."""
    return ob.check_kind(cert, path, (KEYS, CLAIMS, ORDER), partial(instantiate, cert, system, path), _CHECKS,
                         _claims, _statement)
